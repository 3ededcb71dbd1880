//! The `camrl_nav` binary as a subprocess (`--ros-args`, parameter files, remapping,
//! namespaces, exit codes, SIGTERM) and the parameter docs and example file.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use camrl::nodes::nav::NAV_PARAMS;
use camrl::ros::msgs::geometry_msgs::Twist;
use camrl::ros::msgs::visualization_msgs::MarkerArray;
use camrl::ros::{markdown_table, qos, ParamSet};

use super::harness::{count_nonzero, is_zero, root, speed, Collected, Feeder, Peer, Scene, WAIT};

/// Runs `camrl_nav` with `args` to completion (≤ `WAIT`), returning status and stderr.
fn run_bin(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_camrl_nav"))
        .args(args)
        .current_dir(root())
        .env("RUST_LOG", "warn")
        .output()
        .expect("run camrl_nav");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_parameters_exit_with_status_2_and_name_the_parameter() {
    let (code, _, err) = run_bin(&["--ros-args", "-p", "max_speed:=-1"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("max_speed") && err.contains("(0, 10]"),
        "{err}"
    );
    let (code, _, err) = run_bin(&["--ros-args", "-p", "input_format:=lidar"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("input_format") && err.contains("tracked_humans"),
        "{err}"
    );
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("bad.yaml");
    std::fs::write(&file, "camrl_nav:\n  ros__parameters:\n    max_humans: 0\n").expect("w");
    let (code, _, err) = run_bin(&["--ros-args", "--params-file", file.to_str().expect("p")]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("max_humans") && err.contains("bad.yaml"),
        "{err}"
    );
    let (code, _, err) = run_bin(&["--ros-args", "-p", "model_path:=/nonexistent/m.safetensors"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("/nonexistent/m.safetensors"), "{err}");
    let (code, _, err) = run_bin(&["--ros-args", "--bogus"]);
    assert_eq!(code, Some(2), "{err}");
}

#[test]
fn params_file_and_overrides_merge_end_to_end() {
    let (code, out, err) = run_bin(&[
        "--print-params",
        "--ros-args",
        "-r",
        "__ns:=/robot1",
        "--params-file",
        "params/camrl_nav.yaml",
        "-p",
        "max_speed:=0.5",
        "-p",
        "goal_timeout:=2.0",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.starts_with("/robot1/camrl_nav:\n  ros__parameters:\n"),
        "{out}"
    );
    assert!(out.contains("    max_speed: 0.5\n"), "{out}");
    assert!(out.contains("    goal_timeout: 2.0\n"), "{out}");
    assert!(out.contains("    control_period: 0.25\n"), "{out}");
    let (code, table, _) = run_bin(&["--print-param-table"]);
    assert_eq!(code, Some(0));
    assert_eq!(table, markdown_table(NAV_PARAMS));
}

/// The `camrl_nav` process, killed however the test ends.
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_binary_runs_with_ros_args_remaps_and_stops_cleanly_on_sigterm() {
    signal_while_driving("TERM", 18, "/robot1", "/base/cmd").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_binary_sends_a_final_zero_on_sigint() {
    signal_while_driving("INT", 20, "/robot2", "/robot2/cmd_vel").await;
}

/// `rcl_interfaces/msg/Log`, as `/rosout` carries it: the test's own mirror.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct RosoutLog {
    stamp: camrl::ros::msgs::builtin_interfaces::Time,
    level: u8,
    name: String,
    msg: String,
    file: String,
    function: String,
    line: u32,
}

impl ros2_client::Message for RosoutLog {}

impl camrl::ros::RosMessage for RosoutLog {
    const PACKAGE: &'static str = "rcl_interfaces";
    const NAME: &'static str = "Log";
    fn own_definition() -> &'static str {
        ""
    }
    fn definition() -> &'static str {
        ""
    }
}

/// Runs the binary in `ns` (`cmd_vel` remapped to `cmd_topic` unless that is the default),
/// feeds it until it commands, sends `SIG<signal>` while still feeding, and checks: a clean
/// exit (status 0), and a zero `cmd_vel` after the signal — the node's last word, although its
/// inputs are fresh (so the zero is the clean stop's, not the watchdog's).
async fn signal_while_driving(signal: &str, domain: u16, ns: &str, cmd_topic: &str) {
    let ns_arg = format!("__ns:={ns}");
    let cmd_arg = format!("cmd_vel:={cmd_topic}");
    let mut args = vec!["--ros-args", "-r", ns_arg.as_str()];
    if cmd_topic != format!("{ns}/cmd_vel") {
        args.extend(["-r", cmd_arg.as_str()]);
    }
    args.extend([
        "--params-file",
        "params/camrl_nav.yaml",
        "-p",
        "policy:=orca",
        "-p",
        "max_speed:=0.5",
        "-p",
        "control_period:=0.1",
    ]);
    let child = Command::new(env!("CARGO_BIN_EXE_camrl_nav"))
        .args(&args)
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("RUST_LOG", "info,rustdds=warn,ros2_client=warn")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start camrl_nav");
    let mut proc = Proc(child);
    // Read stderr as it comes, so that a full pipe can never block the node.
    let stderr = proc.0.stderr.take().expect("stderr");
    let log_reader = std::thread::spawn(move || {
        use std::io::Read;
        let mut log = String::new();
        let mut stderr = stderr;
        let _ = stderr.read_to_string(&mut log);
        log
    });
    let mut peer = Peer::new(domain);
    let cmds = Collected::start(peer.subscription::<Twist>(cmd_topic, &qos::COMMAND));
    let markers = Collected::start(
        peer.subscription::<MarkerArray>(&format!("{ns}/camrl_nav/markers"), &qos::RELIABLE),
    );
    let rosout = Collected::start(peer.subscription::<RosoutLog>("/rosout", &qos::RELIABLE));
    let feeder = Feeder::start(&mut peer, ns, Scene::crossing());
    peer.spin();
    let t0 = Instant::now();
    assert!(
        cmds.wait_since(t0, |c| count_nonzero(c) >= 3).await,
        "nothing on {cmd_topic}"
    );
    assert!(
        markers.wait_since(t0, |m| !m.is_empty()).await,
        "no markers"
    );
    for (_, c) in cmds.all() {
        assert!(speed(&c) <= 0.5 + 1e-9, "max_speed:=0.5 not applied: {c:?}");
    }
    // Still driving (the start-up's zero for missing inputs is long past): the inputs keep
    // coming while the signal is sent.
    assert!(
        cmds.all().last().is_some_and(|(_, c)| !is_zero(c)),
        "{:?}",
        cmds.all()
    );
    let pid = proc.0.id().to_string();
    let signalled = Instant::now();
    let killed = Command::new("kill")
        .args([format!("-{signal}"), pid])
        .status()
        .expect("kill");
    assert!(killed.success());
    let end = Instant::now() + WAIT;
    let status = loop {
        if let Some(status) = proc.0.try_wait().expect("wait") {
            break Some(status);
        }
        if Instant::now() > end {
            break None;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    if status.is_none() {
        let _ = proc.0.kill();
    }
    drop(feeder);
    let log = log_reader.join().unwrap_or_default();
    assert_eq!(
        status.and_then(|s| s.code()),
        Some(0),
        "no clean exit on SIG{signal}:\n{log}"
    );
    // Delivery of the last sample may trail the exit by a few ms on the test's side.
    let after = cmds.since(signalled);
    let got_zero = cmds
        .wait_since(signalled, |c| c.last().is_some_and(|(_, t)| is_zero(t)))
        .await;
    assert!(
        got_zero,
        "no final zero after SIG{signal}: {after:?}\n{log}"
    );
    assert!(
        log.contains("max_speed = 0.5 (-p override)"),
        "config not logged:\n{log}"
    );
    assert!(log.contains(&format!("SIG{signal}")), "{log}");
    assert!(log.contains("final zero cmd_vel sent"), "{log}");
    // The node's own records reach /rosout too (rcl's default), named as rclcpp names them.
    let logger = format!("{}.camrl_nav", ns.trim_start_matches('/'));
    let on_rosout = rosout
        .wait_since(t0, |r| {
            r.iter().any(|(_, l)| {
                l.name == logger && l.level == 20 && l.msg.contains("final zero cmd_vel sent")
            })
        })
        .await;
    assert!(
        on_rosout,
        "no INFO record of {logger} on /rosout: {:?}",
        rosout
            .all()
            .iter()
            .map(|(_, l)| (&l.name, l.level, &l.msg))
            .collect::<Vec<_>>()
    );
    peer.shutdown().await;
}

// ---------------------------------------------------------------------------------------
// Documentation and example files.

#[test]
fn docs_parameter_tables_equal_the_generated_one() {
    // The README and docs/ros.md both carry the table; neither may drift from the code.
    for file in ["README.md", "docs/ros.md"] {
        let docs = std::fs::read_to_string(root().join(file)).expect(file);
        let begin = "<!-- camrl_nav params begin -->\n";
        let end = "<!-- camrl_nav params end -->";
        let start = docs
            .find(begin)
            .unwrap_or_else(|| panic!("{file}: no begin marker"))
            + begin.len();
        let stop = docs[start..]
            .find(end)
            .unwrap_or_else(|| panic!("{file}: no end marker"))
            + start;
        assert_eq!(
            &docs[start..stop],
            markdown_table(NAV_PARAMS),
            "{file} is stale: regenerate with `camrl_nav --print-param-table`"
        );
    }
}

#[test]
fn the_example_parameter_file_lists_every_parameter_at_its_default() {
    let path = root().join("params/camrl_nav.yaml");
    let set = ParamSet::load(NAV_PARAMS, "/camrl_nav", &[path], &[]).expect("load");
    let defaults = ParamSet::new(NAV_PARAMS).expect("defaults");
    assert_eq!(
        set.iter().collect::<Vec<_>>(),
        defaults.iter().collect::<Vec<_>>()
    );
    let text = std::fs::read_to_string(root().join("params/camrl_nav.yaml")).expect("read");
    for spec in NAV_PARAMS {
        assert!(
            text.contains(&format!("    {}:", spec.name)),
            "{} missing",
            spec.name
        );
    }
}

#[test]
fn the_rviz_config_shows_the_odom_frame_markers_robot_and_goal() {
    use serde_yaml_ng::Value;
    let text = std::fs::read_to_string(root().join("params/camrl.rviz")).expect("camrl.rviz");
    let rviz: Value = serde_yaml_ng::from_str(&text).expect("camrl.rviz is YAML");
    let manager = &rviz["Visualization Manager"];
    assert_eq!(
        manager["Global Options"]["Fixed Frame"].as_str(),
        Some("odom")
    );
    let displays = manager["Displays"].as_sequence().expect("displays");
    let by_class = |class: &str| {
        displays
            .iter()
            .find(|d| d["Class"].as_str() == Some(class))
            .unwrap_or_else(|| panic!("no {class} display"))
    };
    let markers = by_class("rviz_default_plugins/MarkerArray");
    assert_eq!(
        markers["Topic"]["Value"].as_str(),
        Some("/camrl_nav/markers")
    );
    for ns in ["humans", "attention", "robot", "velocity", "goal"] {
        assert_eq!(markers["Namespaces"][ns].as_bool(), Some(true), "{ns}");
    }
    assert_eq!(
        by_class("rviz_default_plugins/Odometry")["Topic"]["Value"].as_str(),
        Some("/odom")
    );
    assert_eq!(
        by_class("rviz_default_plugins/TF")["Enabled"].as_bool(),
        Some(true)
    );
    let tools = manager["Tools"].as_sequence().expect("tools");
    assert!(tools.iter().any(
        |t| t["Class"].as_str() == Some("rviz_default_plugins/SetGoal")
            && t["Topic"]["Value"].as_str() == Some("/goal_pose")
    ));
}
