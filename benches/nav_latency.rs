//! End-to-end latency of the `camrl_nav` node over loopback DDS: a tracked-humans message
//! arriving → the `cmd_vel` it causes leaving, p50/p99, for 10 and 50 humans, with ORCA and
//! with a default-initialised (random-weight) CAM-RL model (H = 50; a trained one costs the
//! same).
//!
//! How one configuration is measured:
//! 1. an in-process `camrl_nav` (`tick_on_input`: one decision per humans + odometry pair with
//!    equal stamps, `diagnostics_period: 0`, markers on) and a test participant, each on its own
//!    loopback-only DDS participant, so every sample crosses the UDP loopback;
//! 2. per step the peer publishes the humans (all of them moving), then the odometry, with the
//!    step's stamp, and waits for the step's `cmd_vel` (closed loop, one step in flight);
//! 3. *round trip* = peer publishes humans → peer receives `cmd_vel` (two DDS hops + the node);
//!    *node* = the node receives the humans message → it has published `cmd_vel` (its
//!    `humans_to_cmd_ms` diagnostic; includes waiting for the odometry of the pair);
//!    *decision* = `Navigator::tick` alone (`planning_ms`);
//! 4. 20 warm-up steps, then 300 measured steps.
//!
//! Run it inside a loopback-only network namespace (DESIGN §8) — it refuses otherwise:
//! ```sh
//! unshare -n bash -c 'ip link set lo up; ip link set lo multicast on; \
//!   ip route add 224.0.0.0/4 dev lo; cargo bench --bench nav_latency'
//! ```

use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{bail, Context as _, Result};
use camrl::nodes::nav::{NavNode, NavNodeSetup};
use camrl::ros::msgs::builtin_interfaces::Time;
use camrl::ros::msgs::camrl_msgs::{TrackedHuman, TrackedHumanArray};
use camrl::ros::msgs::diagnostic_msgs::DiagnosticArray;
use camrl::ros::msgs::geometry_msgs::{
    Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance, Vector3,
};
use camrl::ros::msgs::nav_msgs::Odometry;
use camrl::ros::msgs::std_msgs::Header;
use camrl::ros::{
    create_publisher, create_subscription, new_node, qos, DdsConfig, NodeIdentity, ParamValue,
    TopicName,
};
use ros2_client::NodeOptions;

const WARMUP: usize = 20;
const STEPS: usize = 300;
const DT: f64 = 0.25;

/// Refuses to run where an interface other than loopback is visible (`/proc/self/net/dev`
/// lists this process's network namespace; `/sys/class/net` would show the host's).
fn check_namespace() -> Result<()> {
    let dev =
        std::fs::read_to_string("/proc/self/net/dev").context("reading /proc/self/net/dev")?;
    let others: Vec<&str> = dev
        .lines()
        .skip(2)
        .filter_map(|l| l.split(':').next())
        .map(str::trim)
        .filter(|name| *name != "lo")
        .collect();
    if !others.is_empty() {
        bail!(
            "interfaces besides lo are visible ({others:?}): run this benchmark inside \
             `unshare -n` (see the file's docs)"
        );
    }
    Ok(())
}

fn header(stamp: Time) -> Header {
    Header::new(stamp, "odom")
}

/// `n` humans on rings of 2–6 m around the robot, walking tangentially at 0.5–1.5 m/s.
fn humans(stamp: Time, n: usize, k: usize) -> TrackedHumanArray {
    let t = k as f64 * DT;
    TrackedHumanArray {
        header: header(stamp),
        humans: (0..n)
            .map(|i| {
                let r = 2.0 + 4.0 * (i as f64 / n as f64);
                let w = (0.5 + (i % 3) as f64 * 0.5) / r;
                let a = i as f64 * 2.399 + w * t;
                TrackedHuman {
                    id: i as u64,
                    position: Point::new(r * a.cos(), r * a.sin(), 0.0),
                    velocity: Vector3::new(-w * r * a.sin(), w * r * a.cos(), 0.0),
                    radius: 0.3,
                    confidence: 1.0,
                    is_occluded: false,
                }
            })
            .collect(),
    }
}

fn odometry(stamp: Time) -> Odometry {
    Odometry {
        header: header(stamp),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point::new(0.0, 0.0, 0.0),
                orientation: Quaternion::from_yaw(std::f64::consts::FRAC_PI_2),
            },
            covariance: [0.0; 36],
        },
        twist: TwistWithCovariance::default(),
    }
}

fn goal(stamp: Time) -> PoseStamped {
    PoseStamped {
        header: header(stamp),
        pose: Pose {
            position: Point::new(0.0, 8.0, 0.0),
            orientation: Quaternion::IDENTITY,
        },
    }
}

fn percentile(values: &mut [f64], p: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let i = ((p * values.len() as f64).ceil() as usize).clamp(1, values.len()) - 1;
    values[i]
}

/// p50 and p99 of each measured quantity, ms.
struct Row {
    policy: &'static str,
    humans: usize,
    round_trip: (f64, f64),
    node: (f64, f64),
    decision: (f64, f64),
}

fn value(diag: &DiagnosticArray, key: &str) -> Option<f64> {
    diag.status
        .first()?
        .values
        .iter()
        .find(|kv| kv.key == key)?
        .value
        .parse()
        .ok()
}

async fn measure(domain: u16, policy: &'static str, n: usize, model: &str) -> Result<Row> {
    let mut overrides = vec![
        ("policy", ParamValue::String(policy.into())),
        ("tick_on_input", ParamValue::Bool(true)),
        ("goal_timeout", ParamValue::Double(f64::INFINITY)),
        ("max_humans", ParamValue::Int(n as i64)),
        ("diagnostics_period", ParamValue::Double(0.0)),
    ];
    if policy == "learned" {
        overrides.push(("model_path", ParamValue::String(model.into())));
    }
    let nav_ctx = DdsConfig::loopback(domain).context()?;
    let setup = NavNodeSetup::with_overrides("/", "camrl_nav", &overrides)?;
    let nav = NavNode::start(&nav_ctx, setup)?;

    let peer_ctx = DdsConfig::loopback(domain).context()?;
    let id = NodeIdentity::new("/", "latency_peer")?;
    let mut peer = new_node(&peer_ctx, &id, NodeOptions::new().enable_rosout(false))?;
    let topic = |name: &str| TopicName::new(name);
    let hum_pub =
        create_publisher::<TrackedHumanArray>(&mut peer, &topic("/humans")?, &qos::SENSOR_DATA)?;
    let odom_pub = create_publisher::<Odometry>(&mut peer, &topic("/odom")?, &qos::SENSOR_DATA)?;
    let goal_pub =
        create_publisher::<PoseStamped>(&mut peer, &topic("/goal_pose")?, &qos::RELIABLE)?;
    let cmd_sub = create_subscription::<Twist>(&mut peer, &topic("/cmd_vel")?, &qos::COMMAND)?;
    let diag_sub =
        create_subscription::<DiagnosticArray>(&mut peer, &topic("/diagnostics")?, &qos::RELIABLE)?;
    let spinner = peer.spinner()?;
    let spin = tokio::spawn(async move {
        let _ = spinner.spin().await;
    });
    let diags: Arc<Mutex<Vec<DiagnosticArray>>> = Arc::default();
    let sink = Arc::clone(&diags);
    let diag_task = tokio::spawn(async move {
        while let Ok((d, _)) = diag_sub.async_take().await {
            if let Ok(mut v) = sink.lock() {
                v.push(d);
            }
        }
    });

    // Discovery: repeat step 0 until its command comes back (matching is not delivery).
    let stamp = |k: usize| Time::from_nanos((k as i64 + 1) * 250_000_000);
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let _ = goal_pub.publish(goal(stamp(0)));
        let _ = hum_pub.publish(humans(stamp(0), n, 0));
        let _ = odom_pub.publish(odometry(stamp(0)));
        if tokio::time::timeout(Duration::from_millis(200), cmd_sub.async_take())
            .await
            .is_ok()
        {
            break;
        }
        if Instant::now() > deadline {
            bail!("{policy}/{n}: no cmd_vel within 10 s (discovery)");
        }
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    while cmd_sub.take().ok().flatten().is_some() {}

    let mut round_trip = Vec::with_capacity(STEPS);
    let first_measured = diags.lock().map(|v| v.len()).unwrap_or(0) + WARMUP;
    for k in 1..=WARMUP + STEPS {
        let h = humans(stamp(k), n, k);
        let o = odometry(stamp(k));
        let sent = Instant::now();
        let _ = hum_pub.publish(h);
        let _ = odom_pub.publish(o);
        tokio::time::timeout(Duration::from_secs(2), cmd_sub.async_take())
            .await
            .with_context(|| format!("{policy}/{n}: no cmd_vel for step {k}"))?
            .map_err(|e| anyhow::anyhow!("cmd_vel read: {e}"))?;
        if k > WARMUP {
            round_trip.push(sent.elapsed().as_secs_f64() * 1e3);
        }
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    let (mut node, mut decision) = (Vec::new(), Vec::new());
    if let Ok(v) = diags.lock() {
        for d in v.iter().skip(first_measured) {
            node.extend(value(d, "humans_to_cmd_ms"));
            decision.extend(value(d, "planning_ms"));
            // Every measured step must be a fresh command, not a stop.
            let state = d.status.first().map(|s| s.message.as_str()).unwrap_or("");
            if state != "commanding" {
                bail!("{policy}/{n}: a measured decision did not command: {state:?}");
            }
        }
    }
    if node.len() < STEPS {
        bail!(
            "{policy}/{n}: only {} of {STEPS} diagnostics arrived",
            node.len()
        );
    }
    diag_task.abort();
    nav.shutdown().await;
    drop(peer);
    let _ = tokio::time::timeout(Duration::from_secs(2), spin).await;
    drop(peer_ctx);
    drop(nav_ctx);
    let p = |v: &mut Vec<f64>| (percentile(v, 0.5), percentile(v, 0.99));
    Ok(Row {
        policy,
        humans: n,
        round_trip: p(&mut round_trip),
        node: p(&mut node),
        decision: p(&mut decision),
    })
}

async fn run() -> Result<Vec<Row>> {
    use camrl::policy::nets::NetConfig;
    use camrl::policy::{ModelMetadata, ValueModel};
    use camrl::sim::{Preset, ScenarioKind};
    let dir = tempfile::tempdir()?;
    let model = dir.path().join("cam_rl_default.safetensors");
    let net = NetConfig::default();
    ValueModel::new(&net, 0)?.save(
        &model,
        &ModelMetadata::new(&net, Preset::Paper, ScenarioKind::Circle, 10),
    )?;
    let model = model.to_string_lossy().into_owned();
    let mut rows = Vec::new();
    let mut domain = 140;
    for policy in ["orca", "learned"] {
        for n in [10, 50] {
            rows.push(measure(domain, policy, n, &model).await?);
            domain += 1;
        }
    }
    Ok(rows)
}

fn main() -> ExitCode {
    if let Err(e) = check_namespace() {
        eprintln!("nav_latency: {e:#}");
        return ExitCode::from(2);
    }
    if std::env::var_os("ROS_DISTRO").is_none() {
        std::env::set_var("ROS_DISTRO", "jazzy");
    }
    tch::set_num_threads(1);
    let rt = match tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("nav_latency: {e}");
            return ExitCode::FAILURE;
        }
    };
    match rt.block_on(run()) {
        Ok(rows) => {
            println!(
                "camrl_nav latency over loopback DDS ({STEPS} steps after {WARMUP} warm-up, \
                 tick_on_input, markers and diagnostics on), ms"
            );
            println!(
                "| policy | humans | round trip p50 | p99 | node: humans in → cmd_vel out p50 | p99 | decision p50 | p99 |"
            );
            println!("|---|---|---|---|---|---|---|---|");
            for r in rows {
                println!(
                    "| {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
                    r.policy,
                    r.humans,
                    r.round_trip.0,
                    r.round_trip.1,
                    r.node.0,
                    r.node.1,
                    r.decision.0,
                    r.decision.1
                );
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("nav_latency: {e:#}");
            ExitCode::FAILURE
        }
    }
}
