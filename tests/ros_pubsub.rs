//! DDS round trip over loopback: a `geometry_msgs/Twist` published by one participant
//! arrives at another in the same process, on a resolved absolute topic name, with the
//! layer's own participant (domain id 87, bound to 127.0.0.1). Fails after 5 s.
//!
//! Run it inside a loopback-only network namespace (DESIGN §8); RustDDS also finds the
//! peer by unicast to 127.0.0.1 when `lo` has no multicast.

use std::time::Duration;

use camrl::ros::msgs::geometry_msgs::{Twist, Vector3};
use camrl::ros::{
    create_publisher, create_subscription, new_node, qos, DdsConfig, NodeIdentity, ParamSet,
    RosArgs,
};
use ros2_client::NodeOptions;

/// Domain of this test only (each DDS test takes its own).
const DOMAIN_ID: u16 = 87;

fn command() -> Twist {
    Twist {
        linear: Vector3::new(0.5, -0.25, 0.125),
        angular: Vector3::new(0.0625, -0.75, 1.25),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn twist_crosses_two_loopback_participants_on_a_resolved_topic() {
    // Names: the talker lives in /robot1 and publishes relative `cmd_vel`; the listener
    // sits in the root namespace and subscribes the absolute name.
    let args = RosArgs::parse(["talker", "--ros-args", "-r", "__ns:=/robot1"]).expect("args");
    let talker_id = args.node_identity("/", "talker").expect("talker id");
    let topic = args
        .name_resolver(talker_id.clone())
        .resolve("cmd_vel")
        .expect("topic");
    assert_eq!(topic.dds_name(), "rt/robot1/cmd_vel");
    let listener_id = NodeIdentity::new("/", "listener").expect("listener id");

    let config = DdsConfig::loopback(DOMAIN_ID);
    assert!(config.is_loopback_only());
    let talker_ctx = config.context().expect("talker context");
    let listener_ctx = config.context().expect("listener context");
    assert_eq!(talker_ctx.domain_id(), DOMAIN_ID);

    let options = || NodeOptions::new().enable_rosout(false);
    // The talker declares its (here: built-in only) parameters with the table's validator.
    let params = ParamSet::new(&[]).expect("params");
    let mut talker =
        new_node(&talker_ctx, &talker_id, params.declare_on(options())).expect("talker");
    assert_eq!(
        talker.get_parameter("use_sim_time"),
        Some(ros2_client::ParameterValue::Boolean(false))
    );
    let mut listener = new_node(&listener_ctx, &listener_id, options()).expect("listener");
    let publisher = create_publisher::<Twist>(&mut talker, &topic, &qos::COMMAND).expect("pub");
    let subscription =
        create_subscription::<Twist>(&mut listener, &topic, &qos::COMMAND).expect("sub");
    let talker_spin = tokio::spawn(talker.spinner().expect("spinner").spin());
    let listener_spin = tokio::spawn(listener.spinner().expect("spinner").spin());

    // Publish until one arrives: matching only means our side matched (DESIGN §7 (6)),
    // so the first samples may go nowhere.
    let sender = tokio::spawn(async move {
        loop {
            if let Err(e) = publisher.async_publish(command()).await {
                eprintln!("publish not ready yet: {e:?}");
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    });
    let received = tokio::time::timeout(Duration::from_secs(5), subscription.async_take())
        .await
        .expect("no Twist within 5 s")
        .expect("read error");
    assert_eq!(received.0, command());

    // Shutdown: stop publishing, drop the nodes, await the spinners, drop the contexts.
    sender.abort();
    drop(subscription);
    drop(talker);
    drop(listener);
    for spin in [talker_spin, listener_spin] {
        let _ = tokio::time::timeout(Duration::from_secs(2), spin).await;
    }
    drop(talker_ctx);
    drop(listener_ctx);
}

/// A Cyclone DDS publisher (PyPI `cyclonedds`, the RMW many ROS 2 installs use) of
/// `geometry_msgs/Twist` on `rt/robot1/cmd_vel`, domain [`CYCLONE_DOMAIN_ID`], writing
/// [`command`] every 50 ms for 10 s.
const CYCLONE_TALKER: &str = r#"
import sys, time
from dataclasses import dataclass
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64
from cyclonedds.pub import DataWriter
from cyclonedds.topic import Topic
from cyclonedds.util import duration

@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64

@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3

dp = DomainParticipant(int(sys.argv[1]))
qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(1))
writer = DataWriter(dp, Topic(dp, "rt/robot1/cmd_vel", Twist), qos=qos)
msg = Twist(Vector3(0.5, -0.25, 0.125), Vector3(0.0625, -0.75, 1.25))
for _ in range(200):
    writer.write(msg)
    time.sleep(0.05)
"#;

/// Domain of the Cyclone interoperability test.
const CYCLONE_DOMAIN_ID: u16 = 88;

/// Kills the Python peer however the test ends.
struct Peer(std::process::Child);

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn twist_from_cyclone_dds_reaches_a_camrl_subscription() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = root.join(".venv/bin/python");
    let has_cyclone = std::process::Command::new(&python)
        .args(["-c", "import cyclonedds"])
        .output()
        .is_ok_and(|o| o.status.success());
    // The test command installs the peer (scripts/setup.sh); without it this interop check
    // cannot run, which is a failure, not a skip.
    assert!(
        has_cyclone,
        "no cyclonedds in {} — run scripts/setup.sh",
        python.display()
    );
    // Loopback only (DESIGN §8): the repo's Cyclone config unless the caller set one.
    let config = std::env::var("CYCLONEDDS_URI").unwrap_or_else(|_| {
        format!(
            "file://{}",
            root.join("params/cyclone-loopback.xml").display()
        )
    });
    let peer = Peer(
        std::process::Command::new(&python)
            .args(["-c", CYCLONE_TALKER, &CYCLONE_DOMAIN_ID.to_string()])
            .env("CYCLONEDDS_URI", config)
            .spawn()
            .expect("start the Cyclone peer"),
    );

    let id = NodeIdentity::new("/robot1", "listener").expect("id");
    let topic = RosArgs::default()
        .name_resolver(id.clone())
        .resolve("cmd_vel")
        .expect("topic");
    let ctx = DdsConfig::loopback(CYCLONE_DOMAIN_ID)
        .context()
        .expect("context");
    let mut node = new_node(&ctx, &id, NodeOptions::new().enable_rosout(false)).expect("node");
    let subscription = create_subscription::<Twist>(&mut node, &topic, &qos::COMMAND).expect("sub");
    let spin = tokio::spawn(node.spinner().expect("spinner").spin());

    // Python start-up plus discovery take most of the budget; 5 s after the peer started.
    let received = tokio::time::timeout(Duration::from_secs(5), subscription.async_take())
        .await
        .expect("no Twist from Cyclone DDS within 5 s")
        .expect("read error");
    assert_eq!(received.0, command());

    drop(peer);
    drop(subscription);
    drop(node);
    let _ = tokio::time::timeout(Duration::from_secs(2), spin).await;
    drop(ctx);
}
