//! The `camrl_nav` node over loopback DDS: in-process nodes fed by a test participant
//! (watchdog, goal, invalid input, stamped output, a model file, `people` input, names), the
//! `camrl_nav` binary as a subprocess (`--ros-args`, parameter files, remapping, namespaces,
//! error exits, SIGTERM), the managed-node lifecycle (`lifecycle.rs`, domain 30), the
//! `navigate_to_pose` action (`navigate_action.rs`, domains 31–32), faults (`faults.rs`,
//! 44–46), the command property under random input sequences (`live_property.rs`, 61),
//! the parameter services in both service mappings (`params.rs`, 23) and the parameter
//! docs. Domain ids 10–23, 30–32, 44–46 and 61, one per test: below 102,
//! so that their RTPS ports (7400 + 250·id + …) stay below Linux's ephemeral port range
//! (32768–60999), where another socket of the test binary could hold one. Every wait is
//! bounded (≤ 10 s). Run inside a loopback-only network namespace (DESIGN §8).
//!
//! `policy: orca` keeps these tests independent of a trained model; one test writes a tiny
//! random CAM-RL model file.

mod binary;
mod faults;
mod harness;
mod lifecycle;
mod live_property;
mod navigate_action;
mod params;

use std::time::{Duration, Instant};

use camrl::nodes::nav::NavNodeSetup;
use camrl::ros::msgs::builtin_interfaces::Time;
use camrl::ros::msgs::camrl_msgs::TrackedHumanArray;
use camrl::ros::msgs::diagnostic_msgs::DiagnosticStatus;
use camrl::ros::msgs::geometry_msgs::{Point, PoseStamped, Twist, TwistStamped};
use camrl::ros::msgs::nav_msgs::Odometry;
use camrl::ros::msgs::people_msgs::{People, Person};
use camrl::ros::msgs::std_msgs::Header;
use camrl::ros::{qos, RosArgs, RosMessage};

use harness::{
    b, count_nonzero, d, fast, fast_one_shot_goal, goal, header, humans, is_zero, odometry, s,
    speed, Collected, Feeder, Rig, Scene, SLACK, WAIT,
};

// ---------------------------------------------------------------------------------------
// In-process nodes.

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn watchdog_sends_one_zero_when_inputs_stop_then_silence_then_resumes() {
    const DOMAIN: u16 = 10;
    let mut rig = Rig::start(DOMAIN, &fast(&[]));
    let cmds = rig.cmd_vel();
    let diags = rig.diagnostics();
    let markers = rig.markers("/camrl_nav/markers");
    let feeder = Feeder::start(&mut rig.peer, "", Scene::crossing());
    rig.peer.spin();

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
    assert!(rig.nav.is_running());
    drop(feeder);
    rig.stop().await;
    assert!(ok.is_some());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reaching_the_goal_sends_one_zero_and_then_nothing() {
    const DOMAIN: u16 = 11;
    let mut rig = Rig::start(DOMAIN, &fast(&[]));
    let cmds = rig.cmd_vel();
    let diags = rig.diagnostics();
    let feeder = Feeder::start(&mut rig.peer, "", Scene::crossing());
    rig.peer.spin();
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
    rig.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_goal_sent_once_keeps_the_robot_driving_with_the_default_goal_timeout() {
    const DOMAIN: u16 = 19;
    let mut rig = Rig::start(DOMAIN, &fast_one_shot_goal());
    let cmds = rig.cmd_vel();
    let diags = rig.diagnostics();
    // The goal is re-sent only until it is known to have arrived (the first command:
    // a volatile reliable sample published before matching is lost), then never again.
    let feeder = Feeder::start(&mut rig.peer, "", Scene::crossing());
    rig.peer.spin();
    let t0 = Instant::now();
    assert!(
        cmds.wait_since(t0, |c| count_nonzero(c) >= 1).await,
        "no commands"
    );
    feeder.set(Some(Scene {
        publish_goal: false,
        ..Scene::crossing()
    }));
    let last_goal = Instant::now();
    // Four times the old 0.5 s default, 13 periods of 0.1 s: a command every period.
    tokio::time::sleep(Duration::from_millis(2000)).await;
    let after = cmds.since(last_goal + Duration::from_millis(200));
    assert!(count_nonzero(&after) >= 10, "{after:?}");
    assert!(after.iter().all(|(_, t)| !is_zero(t)), "a stop: {after:?}");
    let goal_age = diags.all().last().and_then(|(_, a)| {
        a.status[0]
            .values
            .iter()
            .find(|kv| kv.key == "goal_age_s")
            .and_then(|kv| kv.value.parse::<f64>().ok())
    });
    assert!(goal_age.is_some_and(|a| a > 0.5), "goal_age_s {goal_age:?}");
    let subscribers = diags.all().last().and_then(|(_, a)| {
        a.status[0]
            .values
            .iter()
            .find(|kv| kv.key == "cmd_vel_subscribers")
            .map(|kv| kv.value.clone())
    });
    assert_eq!(
        subscribers.as_deref(),
        Some("1"),
        "the test's cmd_vel reader"
    );
    // Reached (robot at the goal): one zero, then silence, although no goal comes anymore.
    feeder.set(Some(Scene {
        robot: (0.0, 5.9),
        publish_goal: false,
        ..Scene::crossing()
    }));
    let arrived = Instant::now();
    tokio::time::sleep(Duration::from_millis(1000)).await;
    let after = cmds.since(arrived);
    let zero = after.iter().position(|(_, t)| is_zero(t));
    assert_eq!(zero.map(|i| i + 1), Some(after.len()), "{after:?}");
    drop(feeder);
    rig.stop().await;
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
async fn a_nan_track_is_dropped_and_undecodable_input_stops_the_robot_without_killing_the_node() {
    const DOMAIN: u16 = 12;
    // A long input timeout: a stop within it comes from the rejection, not from staleness.
    let mut rig = Rig::start(
        DOMAIN,
        &fast(&[
            ("input_timeout", d(5.0)),
            ("goal_timeout", d(5.0)),
            ("diagnostics_period", d(0.0)),
        ]),
    );
    let cmds = rig.cmd_vel();
    let diags = rig.diagnostics();
    let bad = rig
        .peer
        .publisher::<TruncatedHumans>("/humans", &qos::SENSOR_DATA);
    let feeder = Feeder::start(&mut rig.peer, "", Scene::crossing());
    rig.peer.spin();
    let t0 = Instant::now();
    assert!(
        cmds.wait_since(t0, |c| count_nonzero(c) >= 2).await,
        "no commands"
    );

    // A NaN track beside a good one: dropped and counted, the robot drives on (no zero).
    let nan_at = Instant::now();
    let two = || Scene {
        humans: vec![(2.0, 3.0), (-2.0, 3.0)],
        ..Scene::crossing()
    };
    feeder.set(Some(Scene {
        nan_human: true,
        ..two()
    }));
    let value = |a: &camrl::ros::msgs::diagnostic_msgs::DiagnosticArray, key: &str| {
        a.status[0]
            .values
            .iter()
            .find(|kv| kv.key == key)
            .map(|kv| kv.value.clone())
    };
    assert!(
        diags
            .wait_since(nan_at, |d| d.iter().any(|(_, a)| {
                value(a, "dropped_tracks_invalid").is_some_and(|v| v != "0")
                    && value(a, "humans").as_deref() == Some("1")
                    && value(a, "state").as_deref() == Some("commanding")
            }))
            .await,
        "no diagnostics counting the dropped track: {:?}",
        diags.since(nan_at).last()
    );
    tokio::time::sleep(Duration::from_millis(500)).await;
    let after = cmds.since(nan_at);
    assert!(count_nonzero(&after) >= 3, "{after:?}");
    assert!(
        after.iter().all(|(_, t)| !is_zero(t)),
        "a stop for one bad track: {after:?}"
    );
    feeder.set(Some(Scene::crossing()));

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
    assert!(rig.nav.is_running());
    let resumed = Instant::now();
    feeder.set(Some(Scene::crossing()));
    assert!(
        cmds.wait_since(resumed, |c| count_nonzero(c) >= 2).await,
        "no resume"
    );
    drop(feeder);
    rig.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn commanding_into_an_unmatched_cmd_vel_is_reported() {
    const DOMAIN: u16 = 21;
    // No one subscribes `/cmd_vel` (as with a wrong remapping): diagnostics say so.
    let mut rig = Rig::start(DOMAIN, &fast(&[("diagnostics_period", d(0.0))]));
    let diags = rig.diagnostics();
    let feeder = Feeder::start(&mut rig.peer, "", Scene::crossing());
    rig.peer.spin();
    let value = |a: &camrl::ros::msgs::diagnostic_msgs::DiagnosticArray, key: &str| {
        a.status[0]
            .values
            .iter()
            .find(|kv| kv.key == key)
            .map(|kv| kv.value.clone())
    };
    let t0 = Instant::now();
    assert!(
        diags
            .wait_since(t0, |d| d.iter().any(|(_, a)| {
                value(a, "state").as_deref() == Some("commanding")
                    && value(a, "cmd_vel_subscribers").as_deref() == Some("0")
            }))
            .await,
        "no diagnostics with cmd_vel_subscribers = 0: {:?}",
        diags.all().last()
    );
    drop(feeder);
    rig.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn humans_in_base_link_and_a_goal_in_map_go_through_tf_and_a_stalled_tf_stops() {
    use camrl::ros::msgs::geometry_msgs::{Quaternion, Transform, TransformStamped, Vector3};
    use camrl::ros::msgs::tf2_msgs::TFMessage;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    const DOMAIN: u16 = 22;
    let mut rig = Rig::start(DOMAIN, &fast(&[("diagnostics_period", d(0.0))]));
    let cmds = rig.cmd_vel();
    let diags = rig.diagnostics();
    let markers = rig.markers("/camrl_nav/markers");
    let odom = rig.peer.publisher::<Odometry>("/odom", &qos::SENSOR_DATA);
    let hum = rig
        .peer
        .publisher::<TrackedHumanArray>("/humans", &qos::SENSOR_DATA);
    let gl = rig
        .peer
        .publisher::<PoseStamped>("/goal_pose", &qos::RELIABLE);
    // A best-effort broadcaster (some drivers): the node's best-effort `/tf` reader matches it.
    let tf = rig.peer.publisher::<TFMessage>("/tf", &qos::SENSOR_DATA);
    let tf_static = rig
        .peer
        .publisher::<TFMessage>("/tf_static", &qos::TF_STATIC);
    rig.peer.spin();
    let edge = |stamp: Time, parent: &str, child: &str, x: f64, yaw: f64| TransformStamped {
        header: header(stamp, parent),
        child_frame_id: child.into(),
        transform: Transform {
            translation: Vector3::new(x, 0.0, 0.0),
            rotation: Quaternion::from_yaw(yaw),
        },
    };
    // map → odom: odom's origin at map (1, 0), published once, latched (transient local).
    let _ = tf_static.publish(TFMessage {
        transforms: vec![edge(Time::now_system(), "map", "odom", 1.0, 0.0)],
    });
    // The robot at odom (0, 0) facing +y; a human 3 m ahead of it, in base_link: odom (0, 3).
    let scene = Scene {
        humans: vec![(3.0, 0.0)],
        ..Scene::crossing()
    };
    let tf_on = Arc::new(AtomicBool::new(true));
    let tf_flag = Arc::clone(&tf_on);
    let feed = tokio::spawn(async move {
        let mut k = 0u64;
        loop {
            let now = Time::now_system();
            let yaw = std::f64::consts::FRAC_PI_2;
            if tf_flag.load(Ordering::Relaxed) {
                let _ = tf.publish(TFMessage {
                    transforms: vec![edge(now, "odom", "base_link", 0.0, yaw)],
                });
            }
            if k.is_multiple_of(10) {
                // The goal, in map: (1, 6) is odom (0, 6); re-sent for discovery.
                let _ = gl.publish(PoseStamped {
                    header: header(now, "map"),
                    ..goal(now, (1.0, 6.0))
                });
            }
            let mut h = humans(now, &scene);
            h.header.frame_id = "base_link".into();
            let _ = hum.publish(h);
            let _ = odom.publish(odometry(now, scene.robot));
            k += 1;
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    });
    let t0 = Instant::now();
    assert!(
        cmds.wait_since(t0, |c| count_nonzero(c) >= 3).await,
        "no commands with TF inputs: {:?}",
        diags.all().last()
    );
    let at =
        |m: &camrl::ros::msgs::visualization_msgs::Marker| (m.pose.position.x, m.pose.position.y);
    let near = |(x, y): (f64, f64), (a, b): (f64, f64)| (x - a).hypot(y - b) < 1e-6;
    assert!(
        markers
            .wait_since(t0, |m| m.iter().any(|(_, a)| {
                let goal = a.markers.iter().find(|m| m.ns == "goal").map(at);
                let human = a.markers.iter().find(|m| m.ns == "humans").map(at);
                goal.is_some_and(|g| near(g, (0.0, 6.0)))
                    && human.is_some_and(|h| (h.0 - 0.0).abs() < 0.2 && (h.1 - 3.0).abs() < 0.2)
            }))
            .await,
        "markers not at the transformed goal (0, 6) and human (0, ≈3): {:?}",
        markers.all().last().map(|(_, a)| a
            .markers
            .iter()
            .map(|m| (m.ns.clone(), at(m)))
            .collect::<Vec<_>>())
    );
    // /tf stalls (inputs go on): one zero, and diagnostics name the frames.
    tf_on.store(false, Ordering::Relaxed);
    let stalled = Instant::now();
    tokio::time::sleep(Duration::from_millis(1000)).await;
    let after = cmds.since(stalled);
    assert_eq!(
        after.iter().filter(|(_, t)| is_zero(t)).count(),
        1,
        "{after:?}"
    );
    assert!(after.last().is_some_and(|(_, t)| is_zero(t)), "{after:?}");
    assert!(
        diags.since(stalled).iter().any(|(_, a)| {
            let m = &a.status[0].message;
            a.status[0].level == DiagnosticStatus::ERROR
                && m.contains("from `base_link` to `odom`")
                && m.contains("too old")
        }),
        "no diagnostics naming the frames: {:?}",
        diags.since(stalled).last()
    );
    // /tf resumes: commands resume.
    tf_on.store(true, Ordering::Relaxed);
    let resumed = Instant::now();
    assert!(
        cmds.wait_since(resumed, |c| count_nonzero(c) >= 2).await,
        "no resume after /tf returned"
    );
    feed.abort();
    rig.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stamped_cmd_vel_carries_the_base_frame_and_the_decision_time() {
    const DOMAIN: u16 = 13;
    let mut rig = Rig::start(DOMAIN, &fast(&[("enable_stamped_cmd_vel", b(true))]));
    let cmds = Collected::start(
        rig.peer
            .subscription::<TwistStamped>("/cmd_vel", &qos::COMMAND),
    );
    let feeder = Feeder::start(&mut rig.peer, "", Scene::crossing());
    rig.peer.spin();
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
    rig.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_model_file_drives_the_node_and_its_attention_reaches_the_markers() {
    use camrl::policy::nets::cam_rl::CamRlConfig;
    use camrl::policy::nets::NetConfig;
    use camrl::policy::{ModelMetadata, ValueModel};
    use camrl::sim::{Preset, ScenarioKind};
    const DOMAIN: u16 = 14;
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

    let mut overrides = fast(&[]);
    overrides.retain(|(n, _)| *n != "policy");
    overrides.push(("policy", s("learned")));
    overrides.push(("model_path", s(path.to_str().expect("utf-8 path"))));
    let mut rig = Rig::start(DOMAIN, &overrides);
    let cmds = rig.cmd_vel();
    let markers = rig.markers("/camrl_nav/markers");
    let diags = rig.diagnostics();
    let scene = Scene {
        humans: vec![(2.0, 3.0), (-1.0, 2.0)],
        ..Scene::crossing()
    };
    let feeder = Feeder::start(&mut rig.peer, "", scene);
    rig.peer.spin();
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
    rig.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn people_msgs_input_drives_the_node() {
    const DOMAIN: u16 = 15;
    let mut rig = Rig::start(DOMAIN, &fast(&[("input_format", s("people"))]));
    assert_eq!(rig.nav.setup().topics.humans.as_str(), "/people");
    let cmds = rig.cmd_vel();
    let people = rig.peer.publisher::<People>("/people", &qos::SENSOR_DATA);
    let odom = rig.peer.publisher::<Odometry>("/odom", &qos::SENSOR_DATA);
    let gl = rig
        .peer
        .publisher::<PoseStamped>("/goal_pose", &qos::RELIABLE);
    rig.peer.spin();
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
    rig.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn namespace_and_remapping_move_every_topic() {
    const DOMAIN: u16 = 16;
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
    let mut rig = Rig::with_setup(DOMAIN, setup);
    let cmds = Collected::start(rig.peer.subscription::<Twist>("/base/cmd", &qos::COMMAND));
    let markers = rig.markers("/robot1/camrl_nav/markers");
    let feeder = Feeder::start(&mut rig.peer, "/robot1", Scene::crossing());
    rig.peer.spin();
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
    rig.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lockstep_decides_exactly_once_per_stamped_pair() {
    const DOMAIN: u16 = 17;
    let mut rig = Rig::start(
        DOMAIN,
        &[
            ("policy", s("orca")),
            ("tick_on_input", b(true)),
            ("use_sim_time", b(true)),
            ("goal_timeout", d(f64::INFINITY)),
        ],
    );
    let cmd_sub = rig.peer.subscription::<Twist>("/cmd_vel", &qos::COMMAND);
    let odom = rig.peer.publisher::<Odometry>("/odom", &qos::SENSOR_DATA);
    let hum = rig
        .peer
        .publisher::<TrackedHumanArray>("/humans", &qos::SENSOR_DATA);
    let gl = rig
        .peer
        .publisher::<PoseStamped>("/goal_pose", &qos::RELIABLE);
    rig.peer.spin();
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
    rig.stop().await;
}
