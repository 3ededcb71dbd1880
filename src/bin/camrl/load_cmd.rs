//! `camrl load`: the `camrl_nav` process under input load (issue 11), over loopback DDS.
//!
//! For each load `RATExHUMANS` a fresh `camrl_nav` child runs with the given parameter file;
//! this process publishes odometry (50 Hz), a goal and, after a warm-up at the nominal rate,
//! humans messages of `HUMANS` tracks at `RATE` Hz for `--seconds`, and records every
//! `cmd_vel` and `/diagnostics` message. Reported per load: humans messages sent and what
//! the node received and dropped (its `received_messages` / `dropped_messages` counters over
//! the load window), the achieved control period (intervals between `cmd_vel` arrivals:
//! p50 / p99 / max, against the configured `control_period`), whether every command was
//! finite and within `max_speed` / `max_accel`, the node's RSS at the start and end of the
//! load and its peak (VmHWM), and its exit after SIGTERM (status 0, final zero received).
//! The first load is the yardstick the others are compared with: run nothing else meanwhile.
//!
//! Network safety (DESIGN §8): this process's participant is loopback-only
//! ([`DdsConfig::loopback`]) and the child is started with
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`; run it inside `unshare -n` as
//! `scripts/load.sh` does.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{bail, ensure, Context, Result};
use camrl::geometry::Vec2;
use camrl::nodes::crowd_sim::{goal_msg, odometry_msg};
use camrl::nodes::nav::{NavNodeSetup, NavTopics};
use camrl::nodes::{BASE_FRAME, ODOM_FRAME};
use camrl::ros::msgs::builtin_interfaces::Time;
use camrl::ros::msgs::camrl_msgs::{TrackedHuman, TrackedHumanArray};
use camrl::ros::msgs::diagnostic_msgs::DiagnosticArray;
use camrl::ros::msgs::geometry_msgs::{Point, PoseStamped, Twist, Vector3};
use camrl::ros::msgs::nav_msgs::Odometry;
use camrl::ros::msgs::std_msgs::Header;
use camrl::ros::{
    create_publisher, create_subscription, new_node, qos, DdsConfig, NodeIdentity, RosArgs,
    RosMessage,
};
use camrl::sim::AgentState;
use clap::Args;
use ros2_client::{NodeOptions, Publisher, Subscription};
use serde::{Deserialize, Serialize};

use crate::bench::{logical_cpus, percentile, print_load_average, LoadAvg};

/// Arguments of `camrl load`.
#[derive(Args, Debug)]
pub struct LoadArgs {
    /// A load, `RATExHUMANS` (humans messages per second × tracks per message); repeat for
    /// several, each on a fresh node. The first is the yardstick.
    #[arg(long = "load", value_name = "HZxN", default_values_t = [
        LoadSpec { rate_hz: 20.0, humans: 10 },
        LoadSpec { rate_hz: 1000.0, humans: 100 },
        LoadSpec { rate_hz: 30.0, humans: 1000 },
    ])]
    loads: Vec<LoadSpec>,
    /// Seconds each load lasts (after a warm-up at the nominal 20 Hz × 10 humans).
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// The node's parameter file.
    #[arg(long, default_value = "params/camrl_nav.yaml")]
    params_file: PathBuf,
    /// Further node parameters, `NAME:=VALUE` (as `--ros-args -p`).
    #[arg(short = 'p', long = "param", value_name = "NAME:=VALUE")]
    params: Vec<String>,
    /// The `camrl_nav` binary (default: beside this one).
    #[arg(long, value_name = "FILE")]
    nav_bin: Option<PathBuf>,
    /// DDS domain of the first load (the next loads take the next ids; loopback only).
    #[arg(long, default_value_t = 70, value_parser = clap::value_parser!(u16).range(0..=200))]
    domain: u16,
    /// Also write the reports as JSON to this file.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

/// One load: humans messages per second and tracks per message.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoadSpec {
    pub rate_hz: f64,
    pub humans: usize,
}

impl std::str::FromStr for LoadSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (rate, humans) = s
            .split_once('x')
            .ok_or_else(|| format!("{s:?}: want RATExHUMANS, e.g. 1000x100"))?;
        let rate_hz: f64 = rate
            .parse()
            .map_err(|_| format!("{s:?}: rate {rate:?} is not a number"))?;
        let humans: usize = humans
            .parse()
            .map_err(|_| format!("{s:?}: humans {humans:?} is not a count"))?;
        if !(rate_hz > 0.0 && rate_hz <= 10_000.0) {
            return Err(format!("{s:?}: rate must be in (0, 10000] Hz"));
        }
        if humans > 100_000 {
            return Err(format!("{s:?}: at most 100000 humans"));
        }
        Ok(LoadSpec { rate_hz, humans })
    }
}

impl std::fmt::Display for LoadSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.rate_hz, self.humans)
    }
}

/// What one load gave.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LoadReport {
    pub load: LoadSpec,
    pub seconds: f64,
    /// Humans messages published during the load, and their CDR size.
    pub humans_sent: u64,
    pub humans_message_bytes: usize,
    /// Between the node's last diagnostics report before the load and its first after it
    /// (the load runs on until then): input messages of every kind published (humans,
    /// odometry, goal), and the node's counters of those it took from DDS, dropped from its
    /// full queue and rejected. Sent − received is what the readers' keep-last histories
    /// overwrote (best effort, depth 5) or the wire lost.
    pub inputs_sent: u64,
    pub received_messages: u64,
    /// Since the node started, up to its report after the load: input messages published
    /// (until that report arrived) and taken by the node (as the report says). Unlike the
    /// window figures above — off by the messages in flight at either report — these bound
    /// each other exactly: the node cannot take more than was sent.
    pub inputs_sent_total: u64,
    pub received_total: u64,
    pub dropped_messages: u64,
    pub rejected_messages: u64,
    /// `cmd_vel` messages received during the load, and how many the period promises.
    pub commands: usize,
    pub commands_expected: f64,
    pub control_period_ms: f64,
    pub period_p50_ms: f64,
    pub period_p99_ms: f64,
    pub period_max_ms: f64,
    /// Every command finite, within `max_speed` and each step within `max_accel · period`.
    pub commands_within_limits: bool,
    /// The node's resident memory at the start and end of the load, and its peak, KiB.
    pub rss_start_kib: u64,
    pub rss_end_kib: u64,
    pub rss_peak_kib: u64,
    /// The node's own figures at the end (`/diagnostics`).
    pub humans_to_cmd_ms: Option<f64>,
    pub planning_ms_max: Option<f64>,
    /// SIGTERM after the load: exit status, and whether a zero `cmd_vel` came after it.
    pub exit_status: Option<i32>,
    pub final_zero: bool,
}

/// Runs `camrl load`.
pub fn run(a: LoadArgs) -> Result<()> {
    ensure!(
        a.seconds > 0.0 && a.seconds <= 600.0,
        "--seconds must be in (0, 600]"
    );
    ensure!(!a.loads.is_empty(), "no --load given");
    let nav_bin = match &a.nav_bin {
        Some(p) => p.clone(),
        None => std::env::current_exe()
            .context("locating this executable")?
            .with_file_name("camrl_nav"),
    };
    ensure!(
        nav_bin.is_file(),
        "{}: no camrl_nav binary (build it, or give --nav-bin)",
        nav_bin.display()
    );
    let ros_args = node_args(&a.params_file, &a.params);
    let argv = std::iter::once("camrl_nav".to_string()).chain(ros_args.iter().cloned());
    let parsed = RosArgs::parse(argv).context("the node's --ros-args")?;
    let setup = NavNodeSetup::from_ros_args(&parsed)
        .with_context(|| format!("the node's parameters ({})", a.params_file.display()))?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("tokio runtime")?;
    println!(
        "camrl load: camrl_nav ({}), control_period {} s, max_speed {} m/s, {} s per load, domain {} (loopback)",
        a.params_file.display(),
        setup.config.nav.control_period,
        setup.config.nav.max_speed,
        a.seconds,
        a.domain
    );
    let cpus = logical_cpus();
    let load_start = LoadAvg::read();
    print_load_average("start", &load_start, cpus);
    let mut reports = Vec::new();
    for (k, &load) in a.loads.iter().enumerate() {
        // A fresh domain per load: nothing of the previous node lingers in discovery.
        let domain = a.domain + k as u16;
        let report = runtime.block_on(one_load(
            &nav_bin, &ros_args, &setup, load, a.seconds, domain,
        ))?;
        print_report(&report, reports.first());
        reports.push(report);
    }
    let load_end = LoadAvg::read();
    print_load_average("end", &load_end, cpus);
    if let Some(path) = &a.json {
        let doc = serde_json::json!({
            "cpus": cpus,
            "load_average_start": load_start,
            "load_average_end": load_end,
            "params_file": a.params_file,
            "params": a.params,
            "loads": reports,
        });
        std::fs::write(path, serde_json::to_string_pretty(&doc)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

fn node_args(params_file: &Path, params: &[String]) -> Vec<String> {
    let mut v = vec![
        "--ros-args".to_string(),
        "--params-file".to_string(),
        params_file.display().to_string(),
    ];
    for p in params {
        v.push("-p".into());
        v.push(p.clone());
    }
    v
}

fn print_report(r: &LoadReport, yardstick: Option<&LoadReport>) {
    let ratio = |v: f64, y: Option<f64>| match y {
        Some(y) if y > 0.0 => format!(" ({:.2}× the yardstick's)", v / y),
        _ => String::new(),
    };
    println!(
        "load {} for {:.1} s: sent {} humans messages ({} B each, {:.0}/s); between reports {} inputs sent, node received {}, dropped {}, rejected {}",
        r.load,
        r.seconds,
        r.humans_sent,
        r.humans_message_bytes,
        r.humans_sent as f64 / r.seconds,
        r.inputs_sent,
        r.received_messages,
        r.dropped_messages,
        r.rejected_messages
    );
    println!(
        "  cmd_vel: {} of {:.0} expected; period p50 {:.1} ms, p99 {:.1} ms{}, max {:.1} ms (configured {:.0} ms); within limits: {}",
        r.commands,
        r.commands_expected,
        r.period_p50_ms,
        r.period_p99_ms,
        ratio(r.period_p99_ms, yardstick.map(|y| y.period_p99_ms)),
        r.period_max_ms,
        r.control_period_ms,
        r.commands_within_limits
    );
    println!(
        "  node RSS: {:.1} MiB at the start, {:.1} MiB at the end, peak {:.1} MiB{}; humans→cmd {} ms, planning max {} ms; SIGTERM: status {:?}, final zero {}",
        r.rss_start_kib as f64 / 1024.0,
        r.rss_end_kib as f64 / 1024.0,
        r.rss_peak_kib as f64 / 1024.0,
        ratio(
            r.rss_peak_kib as f64,
            yardstick.map(|y| y.rss_peak_kib as f64)
        ),
        r.humans_to_cmd_ms
            .map_or_else(|| "none".to_string(), |v| format!("{v:.2}")),
        r.planning_ms_max
            .map_or_else(|| "none".to_string(), |v| format!("{v:.2}")),
        r.exit_status,
        r.final_zero
    );
}

/// The `camrl_nav` child with its log file, killed however this process leaves.
struct NavProcess {
    child: Child,
    log: PathBuf,
    _dir: tempfile::TempDir,
}

impl NavProcess {
    /// Starts `nav_bin` with `ros_args` on `domain`, loopback only, its stderr to a log.
    fn spawn(nav_bin: &Path, ros_args: &[String], domain: u16) -> Result<Self> {
        let dir = tempfile::tempdir().context("temporary directory")?;
        let log = dir.path().join("camrl_nav.log");
        let log_file = std::fs::File::create(&log).context("node log file")?;
        let child = Command::new(nav_bin)
            .args(ros_args)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env("RUST_LOG", "warn,rustdds=error,ros2_client=error")
            .stdout(Stdio::null())
            .stderr(log_file)
            .spawn()
            .with_context(|| format!("starting {}", nav_bin.display()))?;
        Ok(NavProcess {
            child,
            log,
            _dir: dir,
        })
    }

    fn pid(&self) -> u32 {
        self.child.id()
    }

    fn log_tail(&self) -> String {
        let text = std::fs::read_to_string(&self.log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(20)..].join("\n")
    }

    /// An error if the node has exited.
    fn check_alive(&mut self, when: &str) -> Result<()> {
        if let Some(status) = self.child.try_wait()? {
            bail!(
                "camrl_nav exited {when} ({status}); its log:\n{}",
                self.log_tail()
            );
        }
        Ok(())
    }

    /// SIGTERM, then its exit status within 10 s (`None`: still running).
    async fn terminate(&mut self) -> Result<Option<i32>> {
        let killed = Command::new("kill")
            .args(["-TERM", &self.pid().to_string()])
            .status()
            .context("kill -TERM")?;
        ensure!(killed.success(), "kill -TERM {} failed", self.pid());
        let end = Instant::now() + Duration::from_secs(10);
        while Instant::now() < end {
            if let Some(status) = self.child.try_wait()? {
                return Ok(Some(status.code().unwrap_or(-1)));
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        Ok(None)
    }
}

impl Drop for NavProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Everything received on one subscription (or sent, for `()`), with its time.
type Received<T> = Arc<Mutex<Vec<(Instant, T)>>>;

/// The lock, whether or not a task panicked while holding it.
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

fn collect<T>(sub: Subscription<T>) -> (Received<T>, tokio::task::JoinHandle<()>)
where
    T: RosMessage + serde::de::DeserializeOwned + Send + Sync + 'static,
{
    let items: Received<T> = Arc::new(Mutex::new(Vec::new()));
    let sink = Arc::clone(&items);
    let task = tokio::spawn(async move {
        loop {
            match sub.async_take().await {
                Ok((msg, _)) => lock(&sink).push((Instant::now(), msg)),
                Err(ros2_client::ReadError::Closed) => return,
                Err(e) => log::warn!("camrl load: read error: {e}"),
            }
        }
    });
    (items, task)
}

/// This process's side of a load: a loopback participant publishing the node's inputs
/// (odometry 50 Hz, the goal every 0.5 s, humans at the current [`LoadSpec`]) and collecting
/// its `cmd_vel` and `/diagnostics`.
struct Generator {
    ctx: Option<ros2_client::Context>,
    node: Option<ros2_client::Node>,
    spin: Option<tokio::task::JoinHandle<()>>,
    tasks: Vec<tokio::task::JoinHandle<()>>,
    cmds: Received<Twist>,
    diags: Received<DiagnosticArray>,
    /// When each input message (of every kind) was published.
    sends: Received<()>,
    humans_sent: Arc<AtomicU64>,
    load: Arc<Mutex<LoadSpec>>,
    /// Before anything was published.
    started: Instant,
}

/// The humans rate before the load starts.
const NOMINAL: LoadSpec = LoadSpec {
    rate_hz: 20.0,
    humans: 10,
};

impl Generator {
    fn start(domain: u16, topics: &NavTopics) -> Result<Self> {
        let started = Instant::now();
        let ctx = DdsConfig::loopback(domain)
            .context()
            .context("loopback DDS participant")?;
        let id = NodeIdentity::new("/", "camrl_load").context("node identity")?;
        let mut node = new_node(&ctx, &id, NodeOptions::new().enable_rosout(false))
            .context("load generator node")?;
        let humans_pub: Publisher<TrackedHumanArray> =
            create_publisher(&mut node, &topics.humans, &qos::SENSOR_DATA)?;
        let odom_pub: Publisher<Odometry> =
            create_publisher(&mut node, &topics.odom, &qos::SENSOR_DATA)?;
        let goal_pub: Publisher<PoseStamped> =
            create_publisher(&mut node, &topics.goal_pose, &qos::RELIABLE)?;
        let (cmds, cmd_task) = collect(create_subscription::<Twist>(
            &mut node,
            &topics.cmd_vel,
            &qos::COMMAND,
        )?);
        let (diags, diag_task) = collect(create_subscription::<DiagnosticArray>(
            &mut node,
            &topics.diagnostics,
            &qos::RELIABLE,
        )?);
        let spinner = node
            .spinner()
            .map_err(|e| anyhow::anyhow!("spinner: {e}"))?;
        let spin = tokio::spawn(async move {
            let _ = spinner.spin().await;
        });
        let sends: Received<()> = Arc::new(Mutex::new(Vec::new()));
        let humans_sent = Arc::new(AtomicU64::new(0));
        let load = Arc::new(Mutex::new(NOMINAL));
        let steady = tokio::spawn(publish_steady(odom_pub, goal_pub, Arc::clone(&sends)));
        let humans = tokio::spawn(publish_humans(
            humans_pub,
            Arc::clone(&load),
            Arc::clone(&humans_sent),
            Arc::clone(&sends),
        ));
        Ok(Generator {
            ctx: Some(ctx),
            node: Some(node),
            spin: Some(spin),
            tasks: vec![cmd_task, diag_task, steady, humans],
            cmds,
            diags,
            sends,
            humans_sent,
            load,
            started,
        })
    }

    fn set_load(&self, load: LoadSpec) {
        *lock(&self.load) = load;
    }

    fn humans_sent(&self) -> u64 {
        self.humans_sent.load(Ordering::Relaxed)
    }

    /// Input messages published in `(after, until]`.
    fn inputs_sent(&self, after: Instant, until: Instant) -> u64 {
        lock(&self.sends)
            .iter()
            .filter(|(at, _)| *at > after && *at <= until)
            .count() as u64
    }

    fn commands(&self) -> Vec<(Instant, Twist)> {
        lock(&self.cmds).clone()
    }

    /// The newest diagnostics report, if it came at or after `since` (any: `None`).
    fn last_report(&self, since: Option<Instant>) -> Option<(Instant, DiagnosticArray)> {
        lock(&self.diags)
            .last()
            .filter(|(at, _)| since.is_none_or(|s| *at >= s))
            .cloned()
    }

    async fn shutdown(mut self) {
        for t in &self.tasks {
            t.abort();
        }
        drop(self.node.take());
        if let Some(spin) = self.spin.take() {
            let _ = tokio::time::timeout(Duration::from_secs(2), spin).await;
        }
        drop(self.ctx.take());
    }
}

/// Odometry every 20 ms and the goal every 0.5 s, each send recorded in `sends`.
async fn publish_steady(
    odom_pub: Publisher<Odometry>,
    goal_pub: Publisher<PoseStamped>,
    sends: Received<()>,
) {
    let mut tick = tokio::time::interval(Duration::from_millis(20));
    for k in 0u64.. {
        tick.tick().await;
        let now = Time::now_system();
        let mut n = 0;
        if k.is_multiple_of(25) && goal_pub.publish(goal(now)).is_ok() {
            n += 1;
        }
        if odom_pub.publish(odometry(now)).is_ok() {
            n += 1;
        }
        let at = Instant::now();
        lock(&sends).extend(std::iter::repeat_n((at, ()), n));
    }
}

/// Humans messages at the rate and size `load` says (the newest value, checked every send;
/// a late tick is skipped, not made up).
async fn publish_humans(
    humans_pub: Publisher<TrackedHumanArray>,
    load: Arc<Mutex<LoadSpec>>,
    sent: Arc<AtomicU64>,
    sends: Received<()>,
) {
    let mut current: Option<(LoadSpec, TrackedHumanArray, tokio::time::Interval)> = None;
    loop {
        let want = *lock(&load);
        if current.as_ref().is_none_or(|(spec, _, _)| *spec != want) {
            let mut interval = tokio::time::interval(Duration::from_secs_f64(1.0 / want.rate_hz));
            interval.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
            current = Some((want, crowd(want.humans, Time::now_system()), interval));
        }
        let Some((_, msg, interval)) = current.as_mut() else {
            continue;
        };
        interval.tick().await;
        msg.header.stamp = Time::now_system();
        if humans_pub.publish(msg.clone()).is_ok() {
            sent.fetch_add(1, Ordering::Relaxed);
            lock(&sends).push((Instant::now(), ()));
        }
    }
}

/// The humans of a load: a block of `n` tracks in rows of √n, 0.8 m apart, its nearest row
/// 3 m ahead of the robot, walking slowly across (odom frame).
fn crowd(n: usize, stamp: Time) -> TrackedHumanArray {
    let cols = (n as f64).sqrt().ceil().max(1.0) as usize;
    let humans = (0..n)
        .map(|i| {
            let (row, col) = (i / cols, i % cols);
            TrackedHuman {
                id: i as u64 + 1,
                position: Point::new(
                    (col as f64 - cols as f64 / 2.0) * 0.8,
                    3.0 + row as f64 * 0.8,
                    0.0,
                ),
                velocity: Vector3::new(if row % 2 == 0 { 0.5 } else { -0.5 }, 0.0, 0.0),
                radius: 0.3,
                confidence: 1.0,
                is_occluded: false,
            }
        })
        .collect();
    TrackedHumanArray {
        header: Header::new(stamp, "odom"),
        humans,
    }
}

/// The robot at rest at the origin facing +y, and its goal 12 m ahead (the simulator's
/// message builders, so the node sees what `camrl_crowd_sim` would send).
fn odometry(stamp: Time) -> Odometry {
    let robot = AgentState {
        position: Vec2::new(0.0, 0.0),
        velocity: Vec2::new(0.0, 0.0),
        radius: 0.3,
        goal: GOAL,
        v_pref: 1.0,
        heading: std::f64::consts::FRAC_PI_2,
    };
    odometry_msg(
        &robot,
        std::f64::consts::FRAC_PI_2,
        stamp.as_secs_f64(),
        ODOM_FRAME,
        BASE_FRAME,
    )
}

const GOAL: Vec2 = Vec2::new(0.0, 12.0);

fn goal(stamp: Time) -> PoseStamped {
    goal_msg(GOAL, stamp.as_secs_f64(), ODOM_FRAME)
}

/// A value of the node's `/diagnostics` status.
fn diag_value(msg: &DiagnosticArray, key: &str) -> Option<String> {
    msg.status
        .iter()
        .flat_map(|s| s.values.iter())
        .find(|kv| kv.key == key)
        .map(|kv| kv.value.clone())
}

fn diag_count(msg: &DiagnosticArray, key: &str) -> u64 {
    diag_value(msg, key)
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

fn diag_f64(msg: &DiagnosticArray, key: &str) -> Option<f64> {
    diag_value(msg, key).and_then(|v| v.parse().ok())
}

/// `VmRSS` and `VmHWM` of `/proc/<pid>/status` text, KiB.
fn parse_proc_status(text: &str) -> (Option<u64>, Option<u64>) {
    let field = |name: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|rest| rest.trim().trim_end_matches("kB").trim().parse().ok())
    };
    (field("VmRSS:"), field("VmHWM:"))
}

fn memory_kib(pid: u32) -> (Option<u64>, Option<u64>) {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .map(|t| parse_proc_status(&t))
        .unwrap_or((None, None))
}

/// Intervals between consecutive arrivals, ms.
fn intervals_ms(times: &[Instant]) -> Vec<f64> {
    times
        .windows(2)
        .map(|w| w[1].duration_since(w[0]).as_secs_f64() * 1e3)
        .collect()
}

/// Whether every command is finite, within `max_speed`, and each step from the previous
/// within `max_accel · period` (the first from rest).
fn within_limits(cmds: &[Twist], max_speed: f64, max_step: f64) -> bool {
    let mut prev = (0.0, 0.0);
    let tol = 1e-6;
    cmds.iter().all(|c| {
        let (vx, vy) = (c.linear.x, c.linear.y);
        let finite = vx.is_finite() && vy.is_finite() && c.angular.z.is_finite();
        let step = (vx - prev.0).hypot(vy - prev.1);
        let zero = vx == 0.0 && vy == 0.0;
        prev = (vx, vy);
        // A zero (stop) may come at once; any other change is limited.
        finite && vx.hypot(vy) <= max_speed + tol && (zero || step <= max_step + tol)
    })
}

/// Waits (≤ 30 s) until the node commands on the nominal inputs (a model loads in a second
/// or two) and has reported once.
async fn warm_up(peer: &Generator, proc: &mut NavProcess) -> Result<()> {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(30) {
        if lock(&peer.cmds).len() >= 4 && !lock(&peer.diags).is_empty() {
            return Ok(());
        }
        proc.check_alive("during the warm-up")?;
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    bail!(
        "camrl_nav sent no commands within 30 s of its start; its log:\n{}",
        proc.log_tail()
    )
}

/// Waits (≤ 5 s) for a diagnostics report that came at or after `since`.
async fn report_after(peer: &Generator, since: Instant) -> Result<(Instant, DiagnosticArray)> {
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        if let Some(r) = peer.last_report(Some(since)) {
            return Ok(r);
        }
        ensure!(
            Instant::now() < deadline,
            "no diagnostics within 5 s of the load's end"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// p50, p99 and max of `ms` (NaN when empty).
fn period_stats(mut ms: Vec<f64>) -> (f64, f64, f64) {
    if ms.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let max = ms.iter().copied().fold(0.0, f64::max);
    (percentile(&mut ms, 0.5), percentile(&mut ms, 0.99), max)
}

/// One load on a fresh node (see the module docs).
async fn one_load(
    nav_bin: &Path,
    ros_args: &[String],
    setup: &NavNodeSetup,
    load: LoadSpec,
    seconds: f64,
    domain: u16,
) -> Result<LoadReport> {
    let mut proc = NavProcess::spawn(nav_bin, ros_args, domain)?;
    let peer = Generator::start(domain, &setup.topics)?;
    let result = measure(&peer, &mut proc, setup, load, seconds).await;
    peer.shutdown().await;
    result
}

async fn measure(
    peer: &Generator,
    proc: &mut NavProcess,
    setup: &NavNodeSetup,
    load: LoadSpec,
    seconds: f64,
) -> Result<LoadReport> {
    warm_up(peer, proc).await?;
    let (before_at, before) = peer.last_report(None).context("no diagnostics")?;
    let (rss_start, _) = memory_kib(proc.pid());
    let humans_before = peer.humans_sent();
    peer.set_load(load);
    let t0 = Instant::now();
    let mut rss_peak = rss_start.unwrap_or(0);
    while t0.elapsed().as_secs_f64() < seconds {
        tokio::time::sleep(Duration::from_millis(100)).await;
        if let (Some(rss), _) = memory_kib(proc.pid()) {
            rss_peak = rss_peak.max(rss);
        }
        proc.check_alive("during the load")?;
    }
    let t1 = Instant::now();
    let humans_sent = peer.humans_sent() - humans_before;
    let (rss_end, hwm) = memory_kib(proc.pid());
    // The load goes on until a diagnostics report from after its window has come.
    let (after_at, after) = report_after(peer, t1).await?;
    let cmds = peer.commands();
    // SIGTERM while the load still runs: the node must stop cleanly and send a zero.
    let signalled = Instant::now();
    let exit_status = proc.terminate().await?;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let final_zero = peer
        .commands()
        .iter()
        .any(|(at, c)| *at >= signalled && c.linear.x == 0.0 && c.linear.y == 0.0);

    let window: Vec<Instant> = cmds
        .iter()
        .map(|(at, _)| *at)
        .filter(|at| *at >= t0 && *at <= t1)
        .collect();
    let (p50, p99, max) = period_stats(intervals_ms(&window));
    let nav = &setup.config.nav;
    let delta = |key: &str| diag_count(&after, key).saturating_sub(diag_count(&before, key));
    let all: Vec<Twist> = cmds.iter().map(|(_, c)| *c).collect();
    Ok(LoadReport {
        load,
        seconds: t1.duration_since(t0).as_secs_f64(),
        humans_sent,
        humans_message_bytes: camrl::ros::to_cdr(&crowd(load.humans, Time::now_system()))
            .map(|b| b.len())
            .unwrap_or(0),
        inputs_sent: peer.inputs_sent(before_at, after_at),
        inputs_sent_total: peer.inputs_sent(peer.started, after_at),
        received_total: diag_count(&after, "received_messages"),
        received_messages: delta("received_messages"),
        dropped_messages: delta("dropped_messages"),
        rejected_messages: delta("rejected_messages"),
        commands: window.len(),
        commands_expected: t1.duration_since(t0).as_secs_f64() / nav.control_period,
        control_period_ms: nav.control_period * 1e3,
        period_p50_ms: p50,
        period_p99_ms: p99,
        period_max_ms: max,
        commands_within_limits: within_limits(
            &all,
            nav.max_speed,
            nav.max_accel * nav.control_period,
        ),
        rss_start_kib: rss_start.unwrap_or(0),
        rss_end_kib: rss_end.unwrap_or(0),
        rss_peak_kib: hwm.unwrap_or(rss_peak).max(rss_peak),
        humans_to_cmd_ms: diag_f64(&after, "humans_to_cmd_ms"),
        planning_ms_max: diag_f64(&after, "planning_ms_max"),
        exit_status,
        final_zero,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn load_specs_parse_and_refuse_nonsense() {
        let l: LoadSpec = "1000x100".parse().unwrap();
        assert_eq!(
            l,
            LoadSpec {
                rate_hz: 1000.0,
                humans: 100
            }
        );
        assert_eq!(l.to_string(), "1000x100");
        assert_eq!("0.5x0".parse::<LoadSpec>().unwrap().rate_hz, 0.5);
        for bad in [
            "1000", "x100", "0x10", "-1x10", "NaNx10", "20x-1", "1e9x10", "20x1e6",
        ] {
            assert!(bad.parse::<LoadSpec>().is_err(), "{bad}");
        }
    }

    #[test]
    fn proc_status_gives_rss_and_peak() {
        let text = "Name:\tcamrl_nav\nVmHWM:\t  123456 kB\nVmRSS:\t   98765 kB\nThreads:\t9\n";
        assert_eq!(parse_proc_status(text), (Some(98765), Some(123456)));
        assert_eq!(parse_proc_status("Name: x\n"), (None, None));
    }

    #[test]
    fn limits_catch_speed_jumps_and_nan_but_allow_a_stop() {
        let t = |x: f64, y: f64| Twist {
            linear: Vector3::new(x, y, 0.0),
            angular: Vector3::new(0.0, 0.0, 0.0),
        };
        let ramp = [t(0.5, 0.0), t(1.0, 0.0), t(0.0, 0.0), t(0.4, 0.3)];
        assert!(within_limits(&ramp, 1.0, 0.5));
        assert!(!within_limits(&[t(0.6, 0.0)], 1.0, 0.5), "jump from rest");
        assert!(
            !within_limits(&[t(0.5, 0.0), t(1.0, 0.5)], 1.0, 0.6),
            "over max_speed"
        );
        assert!(!within_limits(&[t(f64::NAN, 0.0)], 1.0, 0.5));
    }

    #[test]
    fn the_crowd_has_its_size_and_distinct_ids() {
        let c = crowd(1000, Time::default());
        assert_eq!(c.humans.len(), 1000);
        let mut ids: Vec<u64> = c.humans.iter().map(|h| h.id).collect();
        ids.dedup();
        assert_eq!(ids.len(), 1000);
        assert!(c.humans.iter().all(|h| h.position.y >= 3.0));
        assert!(crowd(0, Time::default()).humans.is_empty());
        assert_eq!(intervals_ms(&[]), Vec::<f64>::new());
    }
}
