//! Shared fixtures of the `camrl_nav` tests: a test-side DDS participant ([`Peer`]), output
//! collectors ([`Collected`]), an input feeder ([`Feeder`]) with its [`Scene`], message
//! builders and parameter helpers.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use camrl::nodes::nav::{NavNode, NavNodeSetup};
use camrl::ros::msgs::builtin_interfaces::Time;
use camrl::ros::msgs::camrl_msgs::{TrackedHuman, TrackedHumanArray};
use camrl::ros::msgs::diagnostic_msgs::DiagnosticArray;
use camrl::ros::msgs::geometry_msgs::{
    Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance, Vector3,
};
use camrl::ros::msgs::nav_msgs::Odometry;
use camrl::ros::msgs::std_msgs::Header;
use camrl::ros::msgs::visualization_msgs::MarkerArray;
use camrl::ros::{
    create_publisher, create_subscription, new_node, qos, DdsConfig, NodeIdentity, ParamValue,
    RosMessage, TopicName,
};
use ros2_client::{Context, Node, NodeOptions, Publisher, Subscription};
use serde::de::DeserializeOwned;
use tokio::task::JoinHandle;

/// Longest any single wait in these tests may take.
pub(crate) const WAIT: Duration = Duration::from_secs(8);

pub(crate) fn root() -> &'static std::path::Path {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
}

pub(crate) fn s(v: &str) -> ParamValue {
    ParamValue::String(v.to_string())
}

pub(crate) fn d(v: f64) -> ParamValue {
    ParamValue::Double(v)
}

pub(crate) fn b(v: bool) -> ParamValue {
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

    pub(crate) fn node(&mut self) -> &mut Node {
        self.node.as_mut().expect("node alive")
    }

    pub(crate) fn node_ref(&self) -> &Node {
        self.node.as_ref().expect("node alive")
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
    /// Publish the humans message (odometry always).
    pub publish_humans: bool,
    /// Publish the goal (every 50 ms, as a streaming planner would).
    pub publish_goal: bool,
}

impl Scene {
    pub(crate) fn crossing() -> Self {
        Scene {
            robot: (0.0, 0.0),
            goal: (0.0, 6.0),
            humans: vec![(2.0, 3.0)],
            nan_human: false,
            publish_humans: true,
            publish_goal: true,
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
                    if scene.publish_goal {
                        let _ = gl.publish(goal(now, scene.goal));
                    }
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

pub(crate) fn count_nonzero(items: &[(Instant, Twist)]) -> usize {
    items.iter().filter(|(_, t)| !is_zero(t)).count()
}

/// An in-process `camrl_nav` in `/` with `overrides` on its own participant.
fn start_nav(ctx: &Context, overrides: &[(&str, ParamValue)]) -> NavNode {
    let setup = NavNodeSetup::with_overrides("/", "camrl_nav", overrides).expect("setup");
    NavNode::start(ctx, setup).expect("start nav")
}

/// One in-process test of the node: the node on its own loopback participant and the test's
/// [`Peer`] on the same domain — the set-up every in-process test starts with.
/// [`Rig::stop`] shuts them down in order (node, peer, then the node's context).
pub(crate) struct Rig {
    pub nav: NavNode,
    pub peer: Peer,
    ctx: Context,
}

impl Rig {
    /// `camrl_nav` in `/` with `overrides` on `domain`, and the peer.
    pub(crate) fn start(domain: u16, overrides: &[(&str, ParamValue)]) -> Self {
        let ctx = DdsConfig::loopback(domain).context().expect("ctx");
        let nav = start_nav(&ctx, overrides);
        Rig {
            nav,
            peer: Peer::new(domain),
            ctx,
        }
    }

    /// The node of `setup` on `domain`, and the peer.
    pub(crate) fn with_setup(domain: u16, setup: NavNodeSetup) -> Self {
        let ctx = DdsConfig::loopback(domain).context().expect("ctx");
        let nav = NavNode::start(&ctx, setup).expect("start");
        Rig {
            nav,
            peer: Peer::new(domain),
            ctx,
        }
    }

    /// Collects `/cmd_vel` as `Twist`.
    pub(crate) fn cmd_vel(&mut self) -> Collected<Twist> {
        Collected::start(self.peer.subscription::<Twist>("/cmd_vel", &qos::COMMAND))
    }

    /// Collects `/diagnostics`.
    pub(crate) fn diagnostics(&mut self) -> Collected<DiagnosticArray> {
        Collected::start(
            self.peer
                .subscription::<DiagnosticArray>("/diagnostics", &qos::RELIABLE),
        )
    }

    /// Collects the markers on `topic`.
    pub(crate) fn markers(&mut self, topic: &str) -> Collected<MarkerArray> {
        Collected::start(self.peer.subscription::<MarkerArray>(topic, &qos::RELIABLE))
    }

    /// Shuts the node, then the peer down, and drops the node's context last.
    pub(crate) async fn stop(self) {
        self.nav.shutdown().await;
        self.peer.shutdown().await;
        drop(self.ctx);
    }
}

/// Fast timings for the watchdog tests: decide every 0.1 s, stale after 0.3 s.
pub(crate) const FAST: [(&str, f64); 3] = [
    ("control_period", 0.1),
    ("input_timeout", 0.3),
    ("goal_timeout", 0.3),
];

pub(crate) fn fast(extra: &[(&'static str, ParamValue)]) -> Vec<(&'static str, ParamValue)> {
    let mut v: Vec<(&str, ParamValue)> = FAST.iter().map(|(n, x)| (*n, d(*x))).collect();
    v.push(("policy", s("orca")));
    v.extend(extra.iter().cloned());
    v
}

/// [`fast`] without `goal_timeout`: the default, a goal valid until reached or replaced.
pub(crate) fn fast_one_shot_goal() -> Vec<(&'static str, ParamValue)> {
    fast(&[])
        .into_iter()
        .filter(|(name, _)| *name != "goal_timeout")
        .collect()
}

/// Slack on the watchdog deadline for DDS delivery and a loaded 2-core machine, s.
pub(crate) const SLACK: f64 = 0.25;
