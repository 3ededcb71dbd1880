//! Faults with the real processes over loopback DDS (domain 60): `camrl_nav` (ORCA,
//! decisions every 0.1 s, inputs stale after 0.3 s) driven by a free-running
//! `camrl_crowd_sim` that records a bag and a report.
//! 1. the simulator is killed (SIGKILL) mid-episode: `camrl_nav` sends exactly one zero within
//!    `input_timeout` + one period (+ delivery slack), then nothing; the killed simulator's bag
//!    is cleanly truncated (a strict read names the file, a tolerant read gives the messages
//!    before the cut, each decodable), and it left no report, not half a one;
//! 2. a new simulator starts: `camrl_nav` drives again;
//! 3. that simulator is stopped with SIGTERM mid-episode (what `ros2 launch` sends): it exits
//!    with status 130 and its bag is complete (strict read, `metadata.yaml` counts match);
//!    `camrl_nav` stops the robot again, and exits with status 0 on its own SIGTERM.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use camrl::bag::{BagReader, ReadOptions};
use camrl::ros::msgs::geometry_msgs::Twist;
use camrl::ros::{create_subscription, new_node, qos, DdsConfig, NodeIdentity, TopicName};
use ros2_client::NodeOptions;

/// Below 102: RTPS ports 7400 + 250·d + … stay out of the ephemeral range (32768–60999), where
/// another socket of the test binary could hold one and block discovery.
const DOMAIN: u16 = 60;
/// `input_timeout` + `control_period` of the node below, s.
const DEADLINE: f64 = 0.3 + 0.1;
/// Delivery and scheduling slack on a loaded 2-core machine, s.
const SLACK: f64 = 0.25;
const WAIT: Duration = Duration::from_secs(30);

/// A child process, killed however the test ends.
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Proc {
    fn signal(&self, sig: &str) {
        let ok = Command::new("kill")
            .args([&format!("-{sig}"), &self.0.id().to_string()])
            .status()
            .expect("kill");
        assert!(ok.success(), "kill -{sig}");
    }

    /// The exit status within `limit` (`None`: still running).
    fn wait_exit(&mut self, limit: Duration) -> Option<i32> {
        let end = Instant::now() + limit;
        while Instant::now() < end {
            if let Some(s) = self.0.try_wait().expect("try_wait") {
                return Some(s.code().unwrap_or(-1));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }
}

fn spawn(bin: &str, args: &[String], log: &Path) -> Proc {
    let child = Command::new(bin)
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("ROS_DOMAIN_ID", DOMAIN.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("RUST_LOG", "info,rustdds=warn,ros2_client=warn")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(log).expect("log"))
        .spawn()
        .unwrap_or_else(|e| panic!("{bin}: {e}"));
    Proc(child)
}

fn sim(dir: &Path, tag: &str) -> Proc {
    let args: Vec<String> = [
        "--ros-args".to_string(),
        "--params-file".into(),
        "params/camrl_crowd_sim.yaml".into(),
        "-p".into(),
        "lockstep:=false".into(),
        "-p".into(),
        "humans:=5".into(),
        "-p".into(),
        "episodes:=1".into(),
        "-p".into(),
        format!("record_bag:={}", dir.join(format!("bag_{tag}")).display()),
        "-p".into(),
        format!(
            "results_json:={}",
            dir.join(format!("{tag}.json")).display()
        ),
    ]
    .into();
    spawn(
        env!("CARGO_BIN_EXE_camrl_crowd_sim"),
        &args,
        &dir.join(format!("sim_{tag}.log")),
    )
}

fn tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(25)..].join("\n")
}

fn is_zero(t: &Twist) -> bool {
    t.linear.x == 0.0 && t.linear.y == 0.0 && t.angular.z == 0.0
}

type Log = std::sync::Arc<std::sync::Mutex<Vec<(Instant, Twist)>>>;

fn since(cmds: &Log, t: Instant) -> Vec<(Instant, Twist)> {
    let all = cmds.lock().expect("lock").clone();
    all.into_iter().filter(|(at, _)| *at >= t).collect()
}

async fn wait_nonzero(cmds: &Log, t: Instant, n: usize, what: &str, logs: &[&Path]) {
    let end = Instant::now() + WAIT;
    while Instant::now() < end {
        if since(cmds, t).iter().filter(|(_, c)| !is_zero(c)).count() >= n {
            return;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let logs: Vec<String> = logs.iter().map(|p| tail(p)).collect();
    panic!(
        "{what}: fewer than {n} commands; logs:\n{}",
        logs.join("\n----\n")
    );
}

/// After the inputs stopped at `at`: exactly one zero within the deadline, then silence.
async fn assert_one_zero_then_silence(cmds: &Log, at: Instant, what: &str) {
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let after = since(cmds, at);
    // A command decided on the last inputs may still arrive just after the kill.
    let zeros: Vec<_> = after.iter().filter(|(_, t)| is_zero(t)).collect();
    assert_eq!(zeros.len(), 1, "{what}: want exactly one zero: {after:?}");
    let t = zeros[0].0.duration_since(at).as_secs_f64();
    assert!(t <= DEADLINE + SLACK, "{what}: zero after {t:.3} s");
    let later = after.iter().filter(|(a, _)| *a > zeros[0].0).count();
    assert_eq!(later, 0, "{what}: commands after the zero: {after:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn camrl_nav_stops_and_recovers_when_the_simulator_process_dies_and_restarts() {
    let dir = tempfile::tempdir().expect("tmp");
    let dir = dir.path();
    let nav_log = dir.join("nav.log");
    let nav_args: Vec<String> = [
        "--ros-args",
        "--params-file",
        "params/camrl_nav.yaml",
        "-p",
        "policy:=orca",
        "-p",
        "control_period:=0.1",
        "-p",
        "input_timeout:=0.3",
        "-p",
        "publish_markers:=false",
        // The simulator stamps with its own clock: while it is gone, /clock stops too and
        // the node must judge staleness by receipt.
        "-p",
        "use_sim_time:=true",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut nav = spawn(env!("CARGO_BIN_EXE_camrl_nav"), &nav_args, &nav_log);

    let ctx = DdsConfig::loopback(DOMAIN).context().expect("ctx");
    let id = NodeIdentity::new("/", "fault_test_peer").expect("id");
    let mut node = new_node(&ctx, &id, NodeOptions::new().enable_rosout(false)).expect("node");
    let sub = create_subscription::<Twist>(
        &mut node,
        &TopicName::new("/cmd_vel").expect("topic"),
        &qos::COMMAND,
    )
    .expect("sub");
    let spinner = node.spinner().expect("spinner");
    let spin = tokio::spawn(async move {
        let _ = spinner.spin().await;
    });
    let cmds: Log = Default::default();
    let sink = std::sync::Arc::clone(&cmds);
    let collector = tokio::spawn(async move {
        while let Ok((msg, _)) = sub.async_take().await {
            sink.lock().expect("lock").push((Instant::now(), msg));
        }
    });

    // 1. The first simulator drives the robot, then is killed.
    let t0 = Instant::now();
    let mut sim_a = sim(dir, "a");
    let sim_a_log = dir.join("sim_a.log");
    wait_nonzero(&cmds, t0, 8, "first simulator", &[&nav_log, &sim_a_log]).await;
    sim_a.signal("KILL");
    let killed = Instant::now();
    assert_eq!(sim_a.wait_exit(Duration::from_secs(5)), Some(-1), "SIGKILL");
    assert_one_zero_then_silence(&cmds, killed, "simulator killed").await;
    let bag_a = dir.join("bag_a");
    let strict = BagReader::open(&bag_a);
    let err = strict.expect_err("a killed recording reads as truncated");
    assert!(
        err.to_string().contains("bag_a"),
        "the error names the bag: {err}"
    );
    let tolerant = BagReader::open_with(
        &bag_a,
        &ReadOptions {
            allow_truncated: true,
        },
    )
    .expect("a killed recording reads up to the cut");
    for m in tolerant.all_messages() {
        m.decode().expect("every message before the cut decodes");
    }
    assert!(
        !dir.join("a.json").exists() && !dir.join("a.json.partial").exists(),
        "a killed simulator wrote a report"
    );

    // 2. A new simulator: the node drives again.
    let t1 = Instant::now();
    let mut sim_b = sim(dir, "b");
    let sim_b_log = dir.join("sim_b.log");
    wait_nonzero(&cmds, t1, 8, "restarted simulator", &[&nav_log, &sim_b_log]).await;

    // 3. SIGTERM mid-episode: status 130, a complete bag; the node stops the robot.
    sim_b.signal("TERM");
    let termed = Instant::now();
    let status = sim_b.wait_exit(Duration::from_secs(10));
    assert_eq!(status, Some(130), "SIGTERM: {}", tail(&sim_b_log));
    assert_one_zero_then_silence(&cmds, termed, "simulator terminated").await;
    let bag_b = BagReader::open(dir.join("bag_b")).expect("a terminated recording is complete");
    assert!(dir.join("bag_b/metadata.yaml").exists());
    assert!(bag_b.message_count() > 0);
    for m in bag_b.all_messages() {
        m.decode().expect("decodes");
    }
    assert!(
        !dir.join("b.json").exists() && !dir.join("b.json.partial").exists(),
        "an interrupted run wrote a report"
    );

    nav.signal("TERM");
    assert_eq!(
        nav.wait_exit(Duration::from_secs(10)),
        Some(0),
        "{}",
        tail(&nav_log)
    );
    collector.abort();
    drop(node);
    let _ = tokio::time::timeout(Duration::from_secs(2), spin).await;
    drop(ctx);
}
