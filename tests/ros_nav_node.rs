//! The `camrl_nav` node over loopback DDS: in-process nodes fed by a test participant
//! (watchdog, goal, invalid input, stamped output, a model file, `people` input, names), the
//! `camrl_nav` binary as a subprocess (`--ros-args`, parameter files, remapping, namespaces,
//! error exits, SIGTERM), and the parameter docs. Domain ids 100–119, one per test; every
//! wait is bounded (≤ 10 s). Run inside a loopback-only network namespace (DESIGN §8).
//!
//! `policy: orca` keeps these tests independent of a trained model; one test writes a tiny
//! random CAM-RL model file.

use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use camrl::ros::msgs::builtin_interfaces::Time;
use camrl::ros::msgs::camrl_msgs::{TrackedHuman, TrackedHumanArray};
use camrl::ros::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus};
use camrl::ros::msgs::geometry_msgs::{
    Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Twist, TwistStamped,
    TwistWithCovariance, Vector3,
};
use camrl::ros::msgs::nav_msgs::Odometry;
use camrl::ros::msgs::people_msgs::{People, Person};
use camrl::ros::msgs::std_msgs::Header;
use camrl::ros::msgs::visualization_msgs::MarkerArray;
use camrl::ros::nav_params::NAV_PARAMS;
use camrl::ros::nodes::nav_node::{NavNode, NavNodeSetup};
use camrl::ros::{
    create_publisher, create_subscription, markdown_table, new_node, qos, DdsConfig, NodeIdentity,
    ParamSet, ParamValue, RosArgs, RosMessage, TopicName,
};
use ros2_client::{Context, Node, NodeOptions, Publisher, Subscription};
use serde::de::DeserializeOwned;
use tokio::task::JoinHandle;

/// Longest any single wait in these tests may take.
pub(crate) const WAIT: Duration = Duration::from_secs(8);

fn root() -> &'static std::path::Path {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn s(v: &str) -> ParamValue {
    ParamValue::String(v.to_string())
}

fn d(v: f64) -> ParamValue {
    ParamValue::Double(v)
}

fn b(v: bool) -> ParamValue {
    ParamValue::Bool(v)
}

// ---------------------------------------------------------------------------------------
// The test's own participant: publishers of the inputs, collectors of the outputs.

/// A test-side node on its own loopback participant.
pub(crate) struct Peer {
    ctx: Context,
    node: Option<Node>,
    spin: Option<JoinHandle<()>>,
}

impl Peer {
    pub(crate) fn new(domain: u16) -> Self {
        let ctx = DdsConfig::loopback(domain).context().expect("peer context");
        let id = NodeIdentity::new("/", "nav_test_peer").expect("id");
        let node = new_node(&ctx, &id, NodeOptions::new().enable_rosout(false)).expect("node");
        Peer {
            ctx,
            node: Some(node),
            spin: None,
        }
    }

    fn node(&mut self) -> &mut Node {
        self.node.as_mut().expect("node alive")
    }

    pub(crate) fn publisher<T: RosMessage + serde::Serialize>(
        &mut self,
        topic: &str,
        qos: &ros2_client::QosProfile,
    ) -> Publisher<T> {
        let name = TopicName::new(topic).expect("topic");
        create_publisher::<T>(self.node(), &name, qos).expect("publisher")
    }

    pub(crate) fn subscription<T: RosMessage + DeserializeOwned>(
        &mut self,
        topic: &str,
        qos: &ros2_client::QosProfile,
    ) -> Subscription<T> {
        let name = TopicName::new(topic).expect("topic");
        create_subscription::<T>(self.node(), &name, qos).expect("subscription")
    }

    /// Spawns the spinner (after every endpoint is created).
    pub(crate) fn spin(&mut self) {
        let spinner = self.node().spinner().expect("spinner");
        self.spin = Some(tokio::spawn(async move {
            let _ = spinner.spin().await;
        }));
    }

    pub(crate) async fn shutdown(mut self) {
        drop(self.node.take());
        if let Some(spin) = self.spin.take() {
            let _ = tokio::time::timeout(Duration::from_secs(2), spin).await;
        }
        drop(self.ctx);
    }
}

/// Everything received on one subscription, with its arrival time.
pub(crate) struct Collected<T> {
    items: Arc<Mutex<Vec<(Instant, T)>>>,
    task: JoinHandle<()>,
}

impl<T: Clone + Send + Sync + 'static> Collected<T> {
    pub(crate) fn start(sub: Subscription<T>) -> Self
    where
        T: DeserializeOwned,
    {
        let items = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&items);
        let task = tokio::spawn(async move {
            loop {
                match sub.async_take().await {
                    Ok((msg, _)) => sink.lock().expect("lock").push((Instant::now(), msg)),
                    Err(ros2_client::ReadError::Closed) => return,
                    Err(e) => eprintln!("collector read error: {e}"),
                }
            }
        });
        Collected { items, task }
    }

    pub(crate) fn all(&self) -> Vec<(Instant, T)> {
        self.items.lock().expect("lock").clone()
    }

    pub(crate) fn since(&self, t: Instant) -> Vec<(Instant, T)> {
        self.all().into_iter().filter(|(at, _)| *at >= t).collect()
    }

    /// Waits (≤ `WAIT`) until `done` holds for everything received since `t`.
    pub(crate) async fn wait_since(
        &self,
        t: Instant,
        done: impl Fn(&[(Instant, T)]) -> bool,
    ) -> bool {
        let end = Instant::now() + WAIT;
        while Instant::now() < end {
            if done(&self.since(t)) {
                return true;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        done(&self.since(t))
    }
}

impl<T> Drop for Collected<T> {
    fn drop(&mut self) {
        self.task.abort();
    }
}

/// What the feeder publishes every 50 ms (odom frame, m).
#[derive(Clone, Debug)]
pub(crate) struct Scene {
    pub robot: (f64, f64),
    pub goal: (f64, f64),
    pub humans: Vec<(f64, f64)>,
    /// Make the first human's position NaN.
    pub nan_human: bool,
    /// Publish the humans message (odometry and goal always).
    pub publish_humans: bool,
}

impl Scene {
    pub(crate) fn crossing() -> Self {
        Scene {
            robot: (0.0, 0.0),
            goal: (0.0, 6.0),
            humans: vec![(2.0, 3.0)],
            nan_human: false,
            publish_humans: true,
        }
    }
}

pub(crate) fn header(stamp: Time, frame: &str) -> Header {
    Header::new(stamp, frame)
}

pub(crate) fn odometry(stamp: Time, (x, y): (f64, f64)) -> Odometry {
    Odometry {
        header: header(stamp, "odom"),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point::new(x, y, 0.0),
                orientation: Quaternion::from_yaw(std::f64::consts::FRAC_PI_2),
            },
            covariance: [0.0; 36],
        },
        twist: TwistWithCovariance::default(),
    }
}

pub(crate) fn humans(stamp: Time, scene: &Scene) -> TrackedHumanArray {
    TrackedHumanArray {
        header: header(stamp, "odom"),
        humans: scene
            .humans
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| TrackedHuman {
                id: 10 + i as u64,
                position: Point::new(
                    if i == 0 && scene.nan_human {
                        f64::NAN
                    } else {
                        x
                    },
                    y,
                    0.0,
                ),
                velocity: Vector3::new(0.0, -0.5, 0.0),
                radius: 0.3,
                confidence: 1.0,
                is_occluded: false,
            })
            .collect(),
    }
}

pub(crate) fn goal(stamp: Time, (x, y): (f64, f64)) -> PoseStamped {
    PoseStamped {
        header: header(stamp, "odom"),
        pose: Pose {
            position: Point::new(x, y, 0.0),
            orientation: Quaternion::IDENTITY,
        },
    }
}

/// Publishes the current scene (or nothing while `None`) every 50 ms on `<ns>/odom`,
/// `<ns>/humans` and `<ns>/goal_pose`, stamped with the system time.
pub(crate) struct Feeder {
    pub scene: Arc<Mutex<Option<Scene>>>,
    task: JoinHandle<()>,
}

impl Feeder {
    pub(crate) fn start(peer: &mut Peer, ns: &str, scene: Scene) -> Self {
        let odom = peer.publisher::<Odometry>(&format!("{ns}/odom"), &qos::SENSOR_DATA);
        let hum = peer.publisher::<TrackedHumanArray>(&format!("{ns}/humans"), &qos::SENSOR_DATA);
        let gl = peer.publisher::<PoseStamped>(&format!("{ns}/goal_pose"), &qos::RELIABLE);
        let current = Arc::new(Mutex::new(Some(scene)));
        let shared = Arc::clone(&current);
        let task = tokio::spawn(async move {
            loop {
                let scene = shared.lock().expect("lock").clone();
                if let Some(scene) = scene {
                    let now = Time::now_system();
                    let _ = gl.publish(goal(now, scene.goal));
                    if scene.publish_humans {
                        let _ = hum.publish(humans(now, &scene));
                    }
                    let _ = odom.publish(odometry(now, scene.robot));
                }
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        });
        Feeder {
            scene: current,
            task,
        }
    }

    pub(crate) fn set(&self, scene: Option<Scene>) {
        *self.scene.lock().expect("lock") = scene;
    }
}

impl Drop for Feeder {
    fn drop(&mut self) {
        self.task.abort();
    }
}

pub(crate) fn is_zero(t: &Twist) -> bool {
    t.linear.x == 0.0 && t.linear.y == 0.0 && t.angular.z == 0.0
}

pub(crate) fn speed(t: &Twist) -> f64 {
    t.linear.x.hypot(t.linear.y)
}

fn count_nonzero(items: &[(Instant, Twist)]) -> usize {
    items.iter().filter(|(_, t)| !is_zero(t)).count()
}

/// An in-process `camrl_nav` in `/` with `overrides` on its own participant.
fn start_nav(ctx: &Context, overrides: &[(&str, ParamValue)]) -> NavNode {
    let setup = NavNodeSetup::with_overrides("/", "camrl_nav", overrides).expect("setup");
    NavNode::start(ctx, setup).expect("start nav")
}

/// Fast timings for the watchdog tests: decide every 0.1 s, stale after 0.3 s.
const FAST: [(&str, f64); 3] = [
    ("control_period", 0.1),
    ("input_timeout", 0.3),
    ("goal_timeout", 0.3),
];

fn fast(extra: &[(&'static str, ParamValue)]) -> Vec<(&'static str, ParamValue)> {
    let mut v: Vec<(&str, ParamValue)> = FAST.iter().map(|(n, x)| (*n, d(*x))).collect();
    v.push(("policy", s("orca")));
    v.extend(extra.iter().cloned());
    v
}

/// Slack on the watchdog deadline for DDS delivery and a loaded 2-core machine, s.
const SLACK: f64 = 0.25;

// ---------------------------------------------------------------------------------------
// In-process nodes.

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn watchdog_sends_one_zero_when_inputs_stop_then_silence_then_resumes() {
    const DOMAIN: u16 = 100;
    let nav_ctx = DdsConfig::loopback(DOMAIN).context().expect("ctx");
    let nav = start_nav(&nav_ctx, &fast(&[]));
    let mut peer = Peer::new(DOMAIN);
    let cmds = Collected::start(peer.subscription::<Twist>("/cmd_vel", &qos::COMMAND));
    let diags =
        Collected::start(peer.subscription::<DiagnosticArray>("/diagnostics", &qos::RELIABLE));
    let markers =
        Collected::start(peer.subscription::<MarkerArray>("/camrl_nav/markers", &qos::RELIABLE));
    let feeder = Feeder::start(&mut peer, "", Scene::crossing());
    peer.spin();

    let t0 = Instant::now();
    assert!(
        cmds.wait_since(t0, |c| count_nonzero(c) >= 3).await,
        "no commands while fed: {:?}",
        cmds.all()
    );
    assert!(cmds.since(t0).iter().all(|(_, t)| speed(t) <= 1.0 + 1e-9));
    assert!(
        markers
            .wait_since(t0, |m| m.iter().any(|(_, a)| {
                a.markers.iter().filter(|m| m.ns == "humans").count() == 1
                    && a.markers.iter().any(|m| m.ns == "velocity")
            }))
            .await,
        "no markers with one human and a velocity arrow"
    );

    // Inputs stop: at most a few fresh commands, then exactly one zero, then nothing.
    feeder.set(None);
    let stopped = Instant::now();
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let after = cmds.since(stopped);
    let zeros: Vec<_> = after.iter().filter(|(_, t)| is_zero(t)).collect();
    assert_eq!(zeros.len(), 1, "want exactly one zero: {after:?}");
    let zero_at = zeros[0].0.duration_since(stopped).as_secs_f64();
    assert!(zero_at <= 0.3 + 0.1 + SLACK, "zero after {zero_at:.3} s");
    let last = after.last().expect("one at least").0;
    assert_eq!(last, zeros[0].0, "nothing may follow the zero: {after:?}");
    assert!(
        diags
            .wait_since(stopped, |d| d.iter().any(|(_, a)| a.status.iter().any(
                |s| { s.level == DiagnosticStatus::ERROR && s.message.contains("stale") }
            )))
            .await,
        "no ERROR diagnostics for stale inputs: {:?}",
        diags.since(stopped)
    );

    // Inputs return: commands resume.
    let resumed = Instant::now();
    feeder.set(Some(Scene::crossing()));
    assert!(
        cmds.wait_since(resumed, |c| count_nonzero(c) >= 2).await,
        "commands did not resume"
    );
    let ok = diags.all().last().map(|(_, a)| a.status[0].level);
    assert!(nav.is_running());
    drop(feeder);
    nav.shutdown().await;
    peer.shutdown().await;
    drop(nav_ctx);
    assert!(ok.is_some());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reaching_the_goal_sends_one_zero_and_then_nothing() {
    const DOMAIN: u16 = 101;
    let nav_ctx = DdsConfig::loopback(DOMAIN).context().expect("ctx");
    let nav = start_nav(&nav_ctx, &fast(&[]));
    let mut peer = Peer::new(DOMAIN);
    let cmds = Collected::start(peer.subscription::<Twist>("/cmd_vel", &qos::COMMAND));
    let diags =
        Collected::start(peer.subscription::<DiagnosticArray>("/diagnostics", &qos::RELIABLE));
    let feeder = Feeder::start(&mut peer, "", Scene::crossing());
    peer.spin();
    let t0 = Instant::now();
    assert!(
        cmds.wait_since(t0, |c| count_nonzero(c) >= 2).await,
        "no commands"
    );

    // The robot arrives (within goal_tolerance 0.3 m of the goal).
    let arrived = Instant::now();
    feeder.set(Some(Scene {
        robot: (0.0, 5.9),
        ..Scene::crossing()
    }));
    tokio::time::sleep(Duration::from_millis(1200)).await;
    let after: Vec<_> = cmds.since(arrived);
    let first_zero = after.iter().position(|(_, t)| is_zero(t));
    let Some(i) = first_zero else {
        panic!("no zero after reaching the goal: {after:?}")
    };
    assert_eq!(i + 1, after.len(), "nothing may follow the zero: {after:?}");
    assert!(diags
        .since(arrived)
        .iter()
        .any(|(_, a)| a.status[0].message.contains("goal reached")
            && a.status[0].level == DiagnosticStatus::OK));
    drop(feeder);
    nav.shutdown().await;
    peer.shutdown().await;
    drop(nav_ctx);
}

/// A message of the humans topic's type name with a shorter layout: the node cannot decode it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct TruncatedHumans {
    header: Header,
}

impl ros2_client::Message for TruncatedHumans {}

impl RosMessage for TruncatedHumans {
    const PACKAGE: &'static str = "camrl_msgs";
    const NAME: &'static str = "TrackedHumanArray";
    fn own_definition() -> &'static str {
        "std_msgs/Header header"
    }
    fn definition() -> &'static str {
        "std_msgs/Header header"
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn nan_and_undecodable_inputs_stop_the_robot_without_killing_the_node() {
    const DOMAIN: u16 = 102;
    let nav_ctx = DdsConfig::loopback(DOMAIN).context().expect("ctx");
    // A long input timeout: a stop within it comes from the rejection, not from staleness.
    let nav = start_nav(
        &nav_ctx,
        &fast(&[
            ("input_timeout", d(5.0)),
            ("goal_timeout", d(5.0)),
            ("diagnostics_period", d(0.0)),
        ]),
    );
    let mut peer = Peer::new(DOMAIN);
    let cmds = Collected::start(peer.subscription::<Twist>("/cmd_vel", &qos::COMMAND));
    let diags =
        Collected::start(peer.subscription::<DiagnosticArray>("/diagnostics", &qos::RELIABLE));
    let bad = peer.publisher::<TruncatedHumans>("/humans", &qos::SENSOR_DATA);
    let feeder = Feeder::start(&mut peer, "", Scene::crossing());
    peer.spin();
    let t0 = Instant::now();
    assert!(
        cmds.wait_since(t0, |c| count_nonzero(c) >= 2).await,
        "no commands"
    );

    // NaN position: exactly one zero, diagnostics name the invalid value.
    let nan_at = Instant::now();
    feeder.set(Some(Scene {
        nan_human: true,
        ..Scene::crossing()
    }));
    tokio::time::sleep(Duration::from_millis(800)).await;
    let after = cmds.since(nan_at);
    assert_eq!(
        after.iter().filter(|(_, t)| is_zero(t)).count(),
        1,
        "{after:?}"
    );
    assert!(after.last().is_some_and(|(_, t)| is_zero(t)), "{after:?}");
    assert!(diags
        .since(nan_at)
        .iter()
        .any(|(_, a)| a.status[0].message.contains("invalid input")
            && a.status[0].level == DiagnosticStatus::ERROR));
    let resumed = Instant::now();
    feeder.set(Some(Scene::crossing()));
    assert!(
        cmds.wait_since(resumed, |c| count_nonzero(c) >= 2).await,
        "no resume after NaN"
    );

    // Undecodable humans messages while odometry and goal go on: the node stops (well
    // within the 5 s input timeout, so by rejection) and stays alive.
    feeder.set(Some(Scene {
        publish_humans: false,
        ..Scene::crossing()
    }));
    let bad_at = Instant::now();
    for _ in 0..10 {
        let _ = bad.publish(TruncatedHumans {
            header: header(Time::now_system(), "odom"),
        });
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let after = cmds.since(bad_at);
    assert_eq!(
        after.iter().filter(|(_, t)| is_zero(t)).count(),
        1,
        "{after:?}"
    );
    let zero_at = after
        .iter()
        .find(|(_, t)| is_zero(t))
        .map(|(at, _)| at.duration_since(bad_at));
    assert!(
        zero_at.is_some_and(|z| z < Duration::from_secs(2)),
        "{zero_at:?}"
    );
    assert!(
        diags
            .since(bad_at)
            .iter()
            .any(|(_, a)| a.status[0].message.contains("undecodable")),
        "diagnostics do not mention the undecodable message: {:?}",
        diags.since(bad_at).last()
    );
    assert!(nav.is_running());
    let resumed = Instant::now();
    feeder.set(Some(Scene::crossing()));
    assert!(
        cmds.wait_since(resumed, |c| count_nonzero(c) >= 2).await,
        "no resume"
    );
    drop(feeder);
    nav.shutdown().await;
    peer.shutdown().await;
    drop(nav_ctx);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stamped_cmd_vel_carries_the_base_frame_and_the_decision_time() {
    const DOMAIN: u16 = 103;
    let nav_ctx = DdsConfig::loopback(DOMAIN).context().expect("ctx");
    let nav = start_nav(&nav_ctx, &fast(&[("enable_stamped_cmd_vel", b(true))]));
    let mut peer = Peer::new(DOMAIN);
    let cmds = Collected::start(peer.subscription::<TwistStamped>("/cmd_vel", &qos::COMMAND));
    let feeder = Feeder::start(&mut peer, "", Scene::crossing());
    peer.spin();
    let t0 = Instant::now();
    assert!(
        cmds.wait_since(t0, |c| c.iter().filter(|(_, t)| !is_zero(&t.twist)).count()
            >= 2)
            .await,
        "no TwistStamped"
    );
    let now = Time::now_system();
    for (_, c) in cmds.all() {
        assert_eq!(c.header.frame_id, "base_link");
        let age = now.seconds_since(c.header.stamp);
        assert!((-0.1..10.0).contains(&age), "stamp {age} s old");
    }
    drop(feeder);
    nav.shutdown().await;
    peer.shutdown().await;
    drop(nav_ctx);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_model_file_drives_the_node_and_its_attention_reaches_the_markers() {
    use camrl::policy::nets::cam_rl::CamRlConfig;
    use camrl::policy::nets::NetConfig;
    use camrl::policy::{ModelMetadata, ValueModel};
    use camrl::sim::{Preset, ScenarioKind};
    const DOMAIN: u16 = 104;
    tch::set_num_threads(1);
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("tiny_cam_rl.safetensors");
    let net = NetConfig::CamRl(CamRlConfig {
        hidden: 8,
        interaction_dims: vec![16],
        value_dims: vec![16],
        ..CamRlConfig::default()
    });
    let model = ValueModel::new(&net, 7).expect("model");
    let meta = ModelMetadata::new(&net, Preset::Paper, ScenarioKind::Circle, 2);
    model.save(&path, &meta).expect("save");

    let nav_ctx = DdsConfig::loopback(DOMAIN).context().expect("ctx");
    let mut overrides = fast(&[]);
    overrides.retain(|(n, _)| *n != "policy");
    overrides.push(("policy", s("learned")));
    overrides.push(("model_path", s(path.to_str().expect("utf-8 path"))));
    let nav = start_nav(&nav_ctx, &overrides);
    let mut peer = Peer::new(DOMAIN);
    let cmds = Collected::start(peer.subscription::<Twist>("/cmd_vel", &qos::COMMAND));
    let markers =
        Collected::start(peer.subscription::<MarkerArray>("/camrl_nav/markers", &qos::RELIABLE));
    let diags =
        Collected::start(peer.subscription::<DiagnosticArray>("/diagnostics", &qos::RELIABLE));
    let scene = Scene {
        humans: vec![(2.0, 3.0), (-1.0, 2.0)],
        ..Scene::crossing()
    };
    let feeder = Feeder::start(&mut peer, "", scene);
    peer.spin();
    let t0 = Instant::now();
    // Random weights may choose the stop action: any fresh command counts.
    assert!(
        diags
            .wait_since(t0, |d| d
                .iter()
                .any(|(_, a)| a.status[0].message == "commanding"))
            .await,
        "the learned policy never commanded: {:?}",
        diags.all().last()
    );
    assert!(!cmds.all().is_empty());
    assert!(
        markers
            .wait_since(t0, |m| m.iter().any(|(_, a)| {
                a.markers.iter().filter(|m| m.ns == "attention").count() == 2
            }))
            .await,
        "no attention markers"
    );
    let policy = diags.all().iter().rev().find_map(|(_, a)| {
        a.status[0]
            .values
            .iter()
            .find(|kv| kv.key == "policy")
            .map(|kv| kv.value.clone())
    });
    assert_eq!(policy.as_deref(), Some("cam_rl"));
    drop(feeder);
    nav.shutdown().await;
    peer.shutdown().await;
    drop(nav_ctx);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn people_msgs_input_drives_the_node() {
    const DOMAIN: u16 = 105;
    let nav_ctx = DdsConfig::loopback(DOMAIN).context().expect("ctx");
    let nav = start_nav(&nav_ctx, &fast(&[("input_format", s("people"))]));
    assert_eq!(nav.setup().topics.humans.as_str(), "/people");
    let mut peer = Peer::new(DOMAIN);
    let cmds = Collected::start(peer.subscription::<Twist>("/cmd_vel", &qos::COMMAND));
    let people = peer.publisher::<People>("/people", &qos::SENSOR_DATA);
    let odom = peer.publisher::<Odometry>("/odom", &qos::SENSOR_DATA);
    let gl = peer.publisher::<PoseStamped>("/goal_pose", &qos::RELIABLE);
    peer.spin();
    let t0 = Instant::now();
    let feed = tokio::spawn(async move {
        loop {
            let now = Time::now_system();
            let _ = gl.publish(goal(now, (0.0, 6.0)));
            let _ = people.publish(People {
                header: header(now, "odom"),
                people: vec![Person {
                    name: "alice".into(),
                    position: Point::new(2.0, 3.0, 0.0),
                    velocity: Point::new(0.0, -0.5, 0.0),
                    reliability: 1.0,
                    tagnames: vec![],
                    tags: vec![],
                }],
            });
            let _ = odom.publish(odometry(now, (0.0, 0.0)));
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    });
    assert!(
        cmds.wait_since(t0, |c| count_nonzero(c) >= 2).await,
        "no commands from people"
    );
    feed.abort();
    nav.shutdown().await;
    peer.shutdown().await;
    drop(nav_ctx);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn namespace_and_remapping_move_every_topic() {
    const DOMAIN: u16 = 106;
    let args = RosArgs::parse([
        "camrl_nav",
        "--ros-args",
        "-r",
        "__ns:=/robot1",
        "-r",
        "cmd_vel:=/base/cmd",
        "-p",
        "policy:=orca",
        "-p",
        "control_period:=0.1",
    ])
    .expect("args");
    let setup = NavNodeSetup::from_ros_args(&args).expect("setup");
    let t = &setup.topics;
    assert_eq!(t.cmd_vel.as_str(), "/base/cmd");
    assert_eq!(t.odom.as_str(), "/robot1/odom");
    assert_eq!(t.humans.as_str(), "/robot1/humans");
    assert_eq!(t.goal_pose.as_str(), "/robot1/goal_pose");
    assert_eq!(t.markers.as_str(), "/robot1/camrl_nav/markers");
    assert_eq!(t.diagnostics.as_str(), "/diagnostics");
    assert_eq!(t.clock.as_str(), "/clock");
    let nav_ctx = DdsConfig::loopback(DOMAIN).context().expect("ctx");
    let nav = NavNode::start(&nav_ctx, setup).expect("start");
    let mut peer = Peer::new(DOMAIN);
    let cmds = Collected::start(peer.subscription::<Twist>("/base/cmd", &qos::COMMAND));
    let markers = Collected::start(
        peer.subscription::<MarkerArray>("/robot1/camrl_nav/markers", &qos::RELIABLE),
    );
    let feeder = Feeder::start(&mut peer, "/robot1", Scene::crossing());
    peer.spin();
    let t0 = Instant::now();
    assert!(
        cmds.wait_since(t0, |c| count_nonzero(c) >= 2).await,
        "nothing on /base/cmd"
    );
    assert!(
        markers.wait_since(t0, |m| !m.is_empty()).await,
        "no markers in /robot1"
    );
    drop(feeder);
    nav.shutdown().await;
    peer.shutdown().await;
    drop(nav_ctx);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lockstep_decides_exactly_once_per_stamped_pair() {
    const DOMAIN: u16 = 107;
    let nav_ctx = DdsConfig::loopback(DOMAIN).context().expect("ctx");
    let nav = start_nav(
        &nav_ctx,
        &[
            ("policy", s("orca")),
            ("tick_on_input", b(true)),
            ("use_sim_time", b(true)),
            ("goal_timeout", d(f64::INFINITY)),
        ],
    );
    let mut peer = Peer::new(DOMAIN);
    let cmd_sub = peer.subscription::<Twist>("/cmd_vel", &qos::COMMAND);
    let odom = peer.publisher::<Odometry>("/odom", &qos::SENSOR_DATA);
    let hum = peer.publisher::<TrackedHumanArray>("/humans", &qos::SENSOR_DATA);
    let gl = peer.publisher::<PoseStamped>("/goal_pose", &qos::RELIABLE);
    peer.spin();
    let scene = Scene::crossing();
    let stamp = |k: i64| Time::from_nanos(k * 250_000_000);
    // Discovery: repeat step 0 until its command comes back (DESIGN §7 (6)).
    let first = tokio::time::timeout(WAIT, async {
        loop {
            let _ = gl.publish(goal(stamp(0), scene.goal));
            let _ = hum.publish(humans(stamp(0), &scene));
            let _ = odom.publish(odometry(stamp(0), scene.robot));
            if let Ok(Ok(c)) =
                tokio::time::timeout(Duration::from_millis(200), cmd_sub.async_take()).await
            {
                return c.0;
            }
        }
    })
    .await
    .expect("no command for step 0");
    let _ = first;
    // Drain late duplicates of step 0, then steps 1..=20: one command each, in order.
    tokio::time::sleep(Duration::from_millis(300)).await;
    while cmd_sub.take().ok().flatten().is_some() {}
    let mut y = 0.0;
    for k in 1..=20 {
        let robot = (0.0, y);
        let _ = hum.publish(humans(stamp(k), &scene));
        // The repeated humans message of the same stamp must not trigger a second decision.
        let _ = hum.publish(humans(stamp(k), &scene));
        let _ = odom.publish(odometry(stamp(k), robot));
        let (cmd, _) = tokio::time::timeout(Duration::from_secs(2), cmd_sub.async_take())
            .await
            .unwrap_or_else(|_| panic!("no command for step {k}"))
            .expect("read");
        // Base frame x = odom +y (yaw 90°): integrate like a lockstep simulator would.
        y += cmd.linear.x * 0.25;
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert!(
        cmd_sub.take().ok().flatten().is_none(),
        "an extra command arrived"
    );
    assert!(y > 1.0, "the robot did not advance: y = {y}");
    nav.shutdown().await;
    peer.shutdown().await;
    drop(nav_ctx);
}

// ---------------------------------------------------------------------------------------
// The binary.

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
        err.contains("max_speed") && err.contains("[0.01, 10]"),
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
        "goal_timeout:=.inf",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.starts_with("/robot1/camrl_nav:\n  ros__parameters:\n"),
        "{out}"
    );
    assert!(out.contains("    max_speed: 0.5\n"), "{out}");
    assert!(out.contains("    goal_timeout: .inf\n"), "{out}");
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
    const DOMAIN: u16 = 108;
    let child = Command::new(env!("CARGO_BIN_EXE_camrl_nav"))
        .args([
            "--ros-args",
            "-r",
            "__ns:=/robot1",
            "-r",
            "cmd_vel:=/base/cmd",
            "--params-file",
            "params/camrl_nav.yaml",
            "-p",
            "policy:=orca",
            "-p",
            "max_speed:=0.5",
            "-p",
            "control_period:=0.1",
        ])
        .current_dir(root())
        .env("ROS_DOMAIN_ID", DOMAIN.to_string())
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
    let mut peer = Peer::new(DOMAIN);
    let cmds = Collected::start(peer.subscription::<Twist>("/base/cmd", &qos::COMMAND));
    let markers = Collected::start(
        peer.subscription::<MarkerArray>("/robot1/camrl_nav/markers", &qos::RELIABLE),
    );
    let feeder = Feeder::start(&mut peer, "/robot1", Scene::crossing());
    peer.spin();
    let t0 = Instant::now();
    assert!(
        cmds.wait_since(t0, |c| count_nonzero(c) >= 3).await,
        "nothing on /base/cmd"
    );
    assert!(
        markers.wait_since(t0, |m| !m.is_empty()).await,
        "no markers"
    );
    for (_, c) in cmds.all() {
        assert!(speed(&c) <= 0.5 + 1e-9, "max_speed:=0.5 not applied: {c:?}");
    }
    drop(feeder);
    let pid = proc.0.id().to_string();
    let killed = Command::new("kill")
        .args(["-TERM", &pid])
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
    let log = log_reader.join().unwrap_or_default();
    assert_eq!(
        status.and_then(|s| s.code()),
        Some(0),
        "no clean exit on SIGTERM:\n{log}"
    );
    assert!(
        log.contains("max_speed = 0.5 (-p override)"),
        "config not logged:\n{log}"
    );
    assert!(log.contains("SIGTERM"), "{log}");
    peer.shutdown().await;
}

// ---------------------------------------------------------------------------------------
// Documentation and example files.

#[test]
fn docs_parameter_table_equals_the_generated_one() {
    let docs = std::fs::read_to_string(root().join("docs/ros.md")).expect("docs/ros.md");
    let begin = "<!-- camrl_nav params begin -->\n";
    let end = "<!-- camrl_nav params end -->";
    let start = docs.find(begin).expect("begin marker") + begin.len();
    let stop = docs[start..].find(end).expect("end marker") + start;
    assert_eq!(
        &docs[start..stop],
        markdown_table(NAV_PARAMS),
        "docs/ros.md is stale: regenerate with `camrl_nav --print-param-table`"
    );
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
