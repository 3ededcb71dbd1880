//! Bags end to end: a simulated episode recorded as a rosbag2 MCAP bag, read back message by
//! message against the simulation, replayed through the navigator (ORCA reproduces its own
//! commands), damaged in every way a file can be, and cross-checked by rosbags.

use std::path::{Path, PathBuf};
use std::process::Command as Process;

use camrl::bag::{
    BagError, BagMessage, BagReader, BagWriter, ChunkCompression, ReadOptions, WriterOptions,
};
use camrl::geometry::Vec2;
use camrl::nav::{NavConfig, Navigator};
use camrl::nodes::crowd_sim::{record_episode, RecordConfig, RecordSummary};
use camrl::nodes::nav::{replay, ReplayConfig};
use camrl::ros::msgs::builtin_interfaces::Time;
use camrl::ros::msgs::camrl_msgs::TrackedHumanArray;
use camrl::ros::msgs::geometry_msgs::{Point, Pose, PoseStamped, Quaternion, Twist};
use camrl::ros::msgs::nav_msgs::Odometry;
use camrl::ros::msgs::std_msgs::Header;
use camrl::ros::qos;
use camrl::sim::{
    case_seed, run_episode, scenario, OrcaRobot, Outcome, Phase, ScenarioKind, SimConfig,
    Trajectory, World,
};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// The sample bag committed under `bagfiles/` (`camrl record-sim --out
/// bagfiles/circle5_orca_case0 --scenario circle --humans 5 --case 0`).
const SAMPLE_BAG: &str = "bagfiles/circle5_orca_case0";

fn world() -> (SimConfig, World, u64) {
    let cfg = SimConfig::default();
    let seed = case_seed(Phase::Test, 0);
    let world = scenario::generate(ScenarioKind::Circle, &cfg, 5, seed);
    (cfg, world, seed)
}

/// Records test case 0 (circle, 5 humans, ORCA) into `dir/bag`; also returns the trajectory
/// of the same episode run without recording.
fn record(dir: &Path) -> (PathBuf, RecordSummary, Trajectory) {
    let (cfg, world, seed) = world();
    let mut plain = world.clone();
    let mut orca = OrcaRobot::new(cfg.orca);
    let (plain_rec, traj) = run_episode(&mut plain, &cfg, &mut orca, 0, seed, true).unwrap();
    let bag = dir.join("bag");
    let mut recorded = world;
    let mut orca = OrcaRobot::new(cfg.orca);
    let rec = record_episode(
        &bag,
        &mut recorded,
        &cfg,
        &mut orca,
        0,
        seed,
        &RecordConfig::default(),
    )
    .unwrap();
    assert_eq!(
        rec.episode, plain_rec,
        "recording must not change the episode"
    );
    (bag, rec, traj.unwrap())
}

fn loose_nav() -> NavConfig {
    // Loose limits: ORCA's velocity changes are not accel-limited in the simulator.
    NavConfig {
        max_accel: 100.0,
        max_speed: 10.0,
        ..NavConfig::default()
    }
}

fn close(a: Vec2, x: f64, y: f64) -> bool {
    (a.x - x).abs() < 1e-12 && (a.y - y).abs() < 1e-12
}

#[test]
fn recorded_episode_reads_back_with_types_counts_order_and_values() {
    let tmp = tempfile::tempdir().unwrap();
    let (bag_dir, rec, traj) = record(tmp.path());
    let steps = rec.episode.steps;
    let bag = BagReader::open(&bag_dir).unwrap();
    let expected = [
        ("/clock", "rosgraph_msgs/msg/Clock", steps + 1),
        ("/cmd_vel", "geometry_msgs/msg/Twist", steps),
        ("/goal_pose", "geometry_msgs/msg/PoseStamped", steps + 1),
        ("/humans", "camrl_msgs/msg/TrackedHumanArray", steps + 1),
        ("/odom", "nav_msgs/msg/Odometry", steps + 1),
        ("/tf", "tf2_msgs/msg/TFMessage", steps + 1),
    ];
    let topics = bag.topics();
    assert_eq!(topics.len(), expected.len());
    let meta = bag.metadata().expect("metadata.yaml");
    assert_eq!(
        (meta.version, meta.storage_identifier.as_str()),
        (9, "mcap")
    );
    assert_eq!(meta.ros_distro, "jazzy");
    assert_eq!(meta.message_count as usize, bag.message_count());
    let outcome = rec.episode.outcome.to_string();
    assert_eq!(meta.custom("camrl.outcome"), Some(outcome.as_str()));
    for ((name, type_name, count), t) in expected.iter().zip(&topics) {
        assert_eq!((t.name.as_str(), t.type_name.as_str()), (*name, *type_name));
        assert_eq!(t.message_count as usize, *count, "{name}");
        assert_eq!(meta.topic_count(name) as usize, *count, "{name}");
        assert_eq!(t.encoding, "cdr");
        assert!(t.type_hash.starts_with("RIHS01_"), "{name}");
        assert!(t.offered_qos_profiles.starts_with("- history: keep_last"));
    }
    let dt = SimConfig::default().time_step;
    let mut last = 0;
    let (mut odom_k, mut humans_k, mut cmd_k) = (0, 0, 0);
    for m in bag.all_messages() {
        assert!(m.log_time() >= last, "log time order");
        last = m.log_time();
        let t = m.log_time_secs();
        match m.decode().unwrap() {
            BagMessage::Odometry(o) => {
                assert_eq!(o.header.stamp.to_nanos() as u64, m.log_time());
                let p = &o.pose.pose.position;
                assert!(close(traj.robot[odom_k], p.x, p.y), "odom {odom_k}");
                assert!((t - odom_k as f64 * dt).abs() < 1e-9);
                assert_eq!(
                    (o.header.frame_id.as_str(), o.child_frame_id.as_str()),
                    ("odom", "base_link")
                );
                odom_k += 1;
            }
            BagMessage::TrackedHumans(h) => {
                assert_eq!(h.humans.len(), 5);
                for (i, th) in h.humans.iter().enumerate() {
                    assert_eq!(th.id, i as u64);
                    assert!(close(
                        traj.humans[humans_k][i],
                        th.position.x,
                        th.position.y
                    ));
                }
                humans_k += 1;
            }
            BagMessage::Twist(tw) => {
                // Base yaw 0: the base frame is the odom frame; the command moved the robot.
                let moved = (traj.robot[cmd_k + 1] - traj.robot[cmd_k]) / dt;
                assert!(close(moved, tw.linear.x, tw.linear.y), "cmd {cmd_k}");
                assert_eq!(tw.angular.z, 0.0);
                cmd_k += 1;
            }
            BagMessage::PoseStamped(g) => {
                assert_eq!((g.pose.position.x, g.pose.position.y), (0.0, 8.0));
            }
            BagMessage::Clock(c) => assert_eq!(c.clock.to_nanos() as u64, m.log_time()),
            BagMessage::Tf(tf) => assert_eq!(tf.transforms.len(), 1),
            other => panic!("unexpected message {other:?}"),
        }
    }
    assert_eq!((odom_k, humans_k, cmd_k), (steps + 1, steps + 1, steps));
    // Typed decoding checks the type; selection keeps time order.
    let cmds = bag.messages(&["/cmd_vel"]).unwrap();
    assert!(cmds[0].decode_as::<Twist>().is_ok());
    assert!(matches!(
        cmds[0].decode_as::<Odometry>(),
        Err(BagError::TypeMismatch { .. })
    ));
    assert!(matches!(
        bag.messages(&["/scan"]),
        Err(BagError::MissingTopic { .. })
    ));
}

#[test]
fn replaying_the_orca_episode_reproduces_its_commands() {
    let tmp = tempfile::tempdir().unwrap();
    let (bag_dir, rec, _) = record(tmp.path());
    let bag = BagReader::open(&bag_dir).unwrap();
    let cfg = SimConfig::default();
    let mut nav = Navigator::new(loose_nav(), Box::new(OrcaRobot::new(cfg.orca))).unwrap();
    let config = ReplayConfig {
        keep_ticks: true,
        ..ReplayConfig::default()
    };
    let s = replay(&bag, &mut nav, &config).unwrap();
    assert!(s.sim_clock);
    let steps = rec.episode.steps;
    assert_eq!(s.ticks, steps + 1);
    assert_eq!(s.recorded_commands, steps);
    assert_eq!(s.compared, steps);
    assert_eq!(s.recorded_only, 0);
    // The final state has no recorded command: at the goal the navigator sends its one
    // zero; after a collision or a timeout (which it cannot know of) it drives on.
    assert_eq!(s.replayed_only, 1);
    if rec.episode.outcome == Outcome::Success {
        assert_eq!((s.commands, s.zero_commands), (steps, 1));
        assert_eq!(s.stops_by_reason.get("goal_reached"), Some(&1));
    } else {
        assert_eq!((s.commands, s.zero_commands), (steps + 1, 0));
        assert!(s.stops_by_reason.is_empty());
    }
    assert!(s.rejected.is_empty());
    let max = s.max_delta.unwrap();
    assert!(max < 1e-6, "max |Δcmd| {max} (float32 radii only)\n{s}");
    assert_eq!(s.tick_log.len(), s.ticks);
    let table = s.to_string();
    assert!(table.contains("| compared commands |"), "{table}");

    // With the node's default limits the replay runs through and obeys them.
    let mut nav = Navigator::new(NavConfig::default(), Box::new(OrcaRobot::new(cfg.orca))).unwrap();
    let s = replay(&bag, &mut nav, &config).unwrap();
    for t in &s.tick_log {
        if let Some(c) = t.action_command() {
            assert!(c.vx.hypot(c.vy) <= 1.0 + 1e-12);
        }
    }
}

#[test]
fn inputs_in_another_frame_without_a_transform_stop_the_replay_and_are_counted() {
    // A bag recorded in `odom`, replayed for a node whose `odom_frame` is `map`: the bag's
    // /tf has no `map`, so nothing may drive on untransformed inputs.
    let tmp = tempfile::tempdir().unwrap();
    let (bag_dir, _, _) = record(tmp.path());
    let bag = BagReader::open(&bag_dir).unwrap();
    let cfg = SimConfig::default();
    let mut nav = Navigator::new(loose_nav(), Box::new(OrcaRobot::new(cfg.orca))).unwrap();
    let config = ReplayConfig {
        odom_frame: "map".into(),
        ..ReplayConfig::default()
    };
    let s = replay(&bag, &mut nav, &config).unwrap();
    assert_eq!(s.commands, 0, "drove on inputs in the wrong frame:\n{s}");
    let fed = |topic: &str| s.inputs.get(topic).copied().unwrap_or(0);
    // Odometry defines the odom frame: in another one it is refused outright.
    let reason = "/odom in frame `odom`, not `map` (odometry defines the odom frame)";
    assert!(fed("/odom") > 0, "{s}");
    assert_eq!(s.rejected.get(reason), Some(&fed("/odom")), "{s}");
    // Humans would be transformed, but `map` ← `odom` is not in the bag.
    assert!(fed("/humans") > 0 && fed("/tf") > 0, "{s}");
    assert_eq!(
        s.rejected.get("transform_unavailable"),
        Some(&fed("/humans")),
        "{s}"
    );
    // The same bag in its own frame drives.
    let mut nav = Navigator::new(loose_nav(), Box::new(OrcaRobot::new(cfg.orca))).unwrap();
    let config = ReplayConfig {
        odom_frame: "odom".into(),
        ..ReplayConfig::default()
    };
    let s = replay(&bag, &mut nav, &config).unwrap();
    assert!(s.commands > 0 && s.rejected.is_empty(), "{s}");
}

/// `bag` rewritten with its humans and goal in `map` (map → odom: a shift of (2, −1) m and a
/// turn of 0.3 rad, on `/tf_static` once at the start); clock, `/tf`, odometry and commands
/// as they were. A node with TF must replay it as it replays `bag`.
fn rewrite_in_map(bag: &BagReader, out: &Path) {
    use camrl::ros::msgs::geometry_msgs::{Transform, TransformStamped, Vector3};
    use camrl::ros::msgs::rosgraph_msgs::Clock;
    use camrl::ros::msgs::tf2_msgs::TFMessage;
    let (yaw, shift) = (0.3_f64, (2.0, -1.0));
    let to_map = |x: f64, y: f64| {
        let (c, s) = (yaw.cos(), yaw.sin());
        (c * x - s * y + shift.0, s * x + c * y + shift.1)
    };
    let turn = |x: f64, y: f64| {
        let (c, s) = (yaw.cos(), yaw.sin());
        (c * x - s * y, s * x + c * y)
    };
    let mut w = BagWriter::create(out, &WriterOptions::default()).unwrap();
    let clock = w.add_topic::<Clock>("/clock", &qos::CLOCK).unwrap();
    let tf = w.add_topic::<TFMessage>("/tf", &qos::TF).unwrap();
    let tf_static = w
        .add_topic::<TFMessage>("/tf_static", &qos::TF_STATIC)
        .unwrap();
    let odom = w.add_topic::<Odometry>("/odom", &qos::SENSOR_DATA).unwrap();
    let humans = w
        .add_topic::<TrackedHumanArray>("/humans", &qos::SENSOR_DATA)
        .unwrap();
    let goal = w
        .add_topic::<PoseStamped>("/goal_pose", &qos::RELIABLE)
        .unwrap();
    let cmd = w.add_topic::<Twist>("/cmd_vel", &qos::COMMAND).unwrap();
    let mut wrote_static = false;
    for m in bag.all_messages() {
        let t = m.log_time();
        if !wrote_static {
            let map_to_odom = TransformStamped {
                header: Header {
                    stamp: Time::from_nanos(0),
                    frame_id: "map".into(),
                },
                child_frame_id: "odom".into(),
                transform: Transform {
                    translation: Vector3 {
                        x: shift.0,
                        y: shift.1,
                        z: 0.0,
                    },
                    rotation: Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: (yaw / 2.0).sin(),
                        w: (yaw / 2.0).cos(),
                    },
                },
            };
            let msg = TFMessage {
                transforms: vec![map_to_odom],
            };
            w.write(tf_static, t, &msg).unwrap();
            wrote_static = true;
        }
        match m.decode().unwrap() {
            BagMessage::Clock(c) => w.write(clock, t, &c).unwrap(),
            BagMessage::Tf(x) => w.write(tf, t, &x).unwrap(),
            BagMessage::Odometry(o) => w.write(odom, t, &*o).unwrap(),
            BagMessage::Twist(x) => w.write(cmd, t, &x).unwrap(),
            BagMessage::TrackedHumans(mut h) => {
                h.header.frame_id = "map".into();
                for p in &mut h.humans {
                    (p.position.x, p.position.y) = to_map(p.position.x, p.position.y);
                    (p.velocity.x, p.velocity.y) = turn(p.velocity.x, p.velocity.y);
                }
                w.write(humans, t, &h).unwrap();
            }
            BagMessage::PoseStamped(mut g) => {
                g.header.frame_id = "map".into();
                let p = &mut g.pose.position;
                (p.x, p.y) = to_map(p.x, p.y);
                w.write(goal, t, &g).unwrap();
            }
            other => panic!("unexpected message in the recorded bag: {other:?}"),
        }
    }
    w.finish().unwrap();
}

#[test]
fn humans_and_goal_in_map_replay_through_the_bags_tf_as_in_odom() {
    let tmp = tempfile::tempdir().unwrap();
    let (bag_dir, rec, _) = record(tmp.path());
    let plain = BagReader::open(&bag_dir).unwrap();
    let framed_dir = tmp.path().join("in_map");
    rewrite_in_map(&plain, &framed_dir);
    let framed = BagReader::open(&framed_dir).unwrap();
    let cfg = SimConfig::default();
    for lockstep in [false, true] {
        let config = ReplayConfig {
            lockstep,
            keep_ticks: true,
            ..ReplayConfig::default()
        };
        let run = |bag: &BagReader| {
            let mut nav = Navigator::new(loose_nav(), Box::new(OrcaRobot::new(cfg.orca))).unwrap();
            replay(bag, &mut nav, &config).unwrap()
        };
        let (a, b) = (run(&plain), run(&framed));
        assert!(b.rejected.is_empty(), "lockstep {lockstep}: {b}");
        assert_eq!(b.inputs.get("/tf_static"), Some(&1), "{b}");
        assert_eq!((a.ticks, a.commands), (b.ticks, b.commands), "{a}\n{b}");
        assert_eq!(b.compared, rec.episode.steps, "{b}");
        // The same commands up to the rounding of two rotations (and the recorded ones).
        for (x, y) in a.tick_log.iter().zip(&b.tick_log) {
            let (cx, cy) = (x.action_command(), y.action_command());
            assert_eq!(cx.is_some(), cy.is_some(), "t = {}", x.time);
            if let (Some(cx), Some(cy)) = (cx, cy) {
                let d = (cx.vx - cy.vx).hypot(cx.vy - cy.vy);
                assert!(d < 1e-9, "t = {}: {cx:?} vs {cy:?}", x.time);
            }
        }
        assert!(b.max_delta.unwrap() < 1e-6, "{b}");
    }
}

#[test]
fn replaying_the_orca_episode_in_lockstep_reproduces_its_commands() {
    // The node's `tick_on_input` schedule: one tick per state (odometry + humans with one
    // stamp), the first one after the first goal, each at its state's stamp.
    let tmp = tempfile::tempdir().unwrap();
    let (bag_dir, rec, _) = record(tmp.path());
    let bag = BagReader::open(&bag_dir).unwrap();
    let cfg = SimConfig::default();
    let mut nav = Navigator::new(loose_nav(), Box::new(OrcaRobot::new(cfg.orca))).unwrap();
    let config = ReplayConfig {
        lockstep: true,
        keep_ticks: true,
        ..ReplayConfig::default()
    };
    let s = replay(&bag, &mut nav, &config).unwrap();
    assert!(!s.sim_clock, "lockstep decides at the pair's stamp");
    let steps = rec.episode.steps;
    assert_eq!(s.ticks, steps + 1);
    assert_eq!(
        (s.compared, s.recorded_only, s.replayed_only),
        (steps, 0, 1)
    );
    assert!(s.rejected.is_empty());
    let max = s.max_delta.unwrap();
    assert!(max < 1e-6, "max |Δcmd| {max}\n{s}");
    for (k, t) in s.tick_log.iter().enumerate() {
        assert!(
            (t.stamp - k as f64 * cfg.time_step).abs() < 1e-9,
            "{k}: {t:?}"
        );
        assert_eq!(
            t.stamp, t.time,
            "a recorded episode logs each state at its stamp"
        );
    }
}

/// The command a tick published, if any.
trait TickCommand {
    fn action_command(&self) -> Option<camrl::nav::Command>;
}

impl TickCommand for camrl::nodes::nav::ReplayTick {
    fn action_command(&self) -> Option<camrl::nav::Command> {
        match self.action {
            camrl::nav::TickAction::Command(c) | camrl::nav::TickAction::Stop(c) => Some(c),
            camrl::nav::TickAction::Silent => None,
        }
    }
}

/// The MCAP file of a bag directory.
fn mcap_file(dir: &Path) -> PathBuf {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "mcap"))
        .unwrap()
}

/// Offset of the first record with `opcode` (walking top-level records).
fn first_record(bytes: &[u8], opcode: u8) -> usize {
    let mut pos = 8;
    while bytes[pos] != opcode {
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        pos += 9 + len;
    }
    pos
}

#[test]
fn truncated_and_corrupt_bags_give_clear_errors_and_never_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let (bag_dir, _, _) = record(tmp.path());
    let bytes = std::fs::read(mcap_file(&bag_dir)).unwrap();
    let file = tmp.path().join("damaged.mcap");
    let total = BagReader::open(mcap_file(&bag_dir))
        .unwrap()
        .message_count();

    // Every truncation point (dense near the ends, strided in between) is an error.
    let cuts = (0..200)
        .chain((200..bytes.len() - 200).step_by(97))
        .chain(bytes.len() - 200..bytes.len());
    for cut in cuts {
        std::fs::write(&file, &bytes[..cut]).unwrap();
        match BagReader::open(&file) {
            Err(BagError::Truncated { offset, .. }) => assert!(offset <= cut as u64),
            Err(BagError::NotMcap { .. }) => assert!(cut >= 8),
            Err(BagError::Corrupt { .. }) => {}
            other => panic!("cut at {cut}: {other:?}"),
        }
    }
    // A killed recording: the data end is missing; the lenient reader keeps what is there.
    let chunk = first_record(&bytes, 0x06);
    let after_chunk = first_record(&bytes[..], 0x0F);
    std::fs::write(&file, &bytes[..after_chunk]).unwrap();
    let err = BagReader::open(&file).unwrap_err();
    assert!(
        err.to_string()
            .contains(&format!("truncated at byte {after_chunk}")),
        "{err}"
    );
    let lenient = ReadOptions {
        allow_truncated: true,
    };
    let partial = BagReader::open_with(&file, &lenient).unwrap();
    assert_eq!(partial.message_count(), total);
    assert_eq!(partial.truncations()[0].offset, after_chunk as u64);
    std::fs::write(&file, &bytes[..chunk + 100]).unwrap();
    assert_eq!(
        BagReader::open_with(&file, &lenient)
            .unwrap()
            .message_count(),
        0
    );

    // A flipped byte inside the chunk fails its CRC, naming the chunk's offset.
    let mut flipped = bytes.clone();
    flipped[chunk + 9 + 200] ^= 0x5a;
    std::fs::write(&file, &flipped).unwrap();
    match BagReader::open(&file) {
        Err(e @ BagError::Corrupt { .. }) => {
            assert!(e.to_string().contains(&format!("byte {chunk}")), "{e}")
        }
        other => panic!("flipped byte: {other:?}"),
    }
    // Random damage anywhere: errors or (damage in skipped index records) success, no panic.
    for damaged in random_byte_damage(&bytes, 300) {
        std::fs::write(&file, &damaged).unwrap();
        if let Ok(bag) = BagReader::open(&file) {
            for m in bag.all_messages() {
                let _ = m.decode();
            }
        }
    }
    // Not MCAP; not a bag; bad metadata.
    std::fs::write(&file, b"#!/bin/sh\necho not a bag\n").unwrap();
    assert!(matches!(
        BagReader::open(&file),
        Err(BagError::NotMcap { .. })
    ));
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    assert!(matches!(
        BagReader::open(&empty),
        Err(BagError::NotABag { .. })
    ));
    std::fs::write(
        empty.join("metadata.yaml"),
        "rosbag2_bagfile_information: [",
    )
    .unwrap();
    assert!(matches!(
        BagReader::open(&empty),
        Err(BagError::Metadata { .. })
    ));
    assert!(matches!(
        BagReader::open(tmp.path().join("missing")),
        Err(BagError::Io { .. })
    ));
}

#[test]
fn compressed_bags_read_the_same_and_survive_damage() {
    let tmp = tempfile::tempdir().unwrap();
    let (plain, _, _) = record(tmp.path());
    let plain = BagReader::open(plain).unwrap();
    let messages = |bag: &BagReader| -> Vec<(String, u64, Vec<u8>)> {
        bag.all_messages()
            .map(|m| (m.topic().to_string(), m.log_time(), m.data().to_vec()))
            .collect()
    };
    for compression in [ChunkCompression::Zstd, ChunkCompression::Lz4] {
        let (cfg, mut world, seed) = world();
        let dir = tmp.path().join(format!("{compression:?}"));
        let mut config = RecordConfig::default();
        config.writer.compression = compression;
        let mut orca = OrcaRobot::new(cfg.orca);
        record_episode(&dir, &mut world, &cfg, &mut orca, 0, seed, &config).unwrap();
        let bag = BagReader::open(&dir).unwrap();
        assert_eq!(messages(&bag), messages(&plain), "{compression:?}");
        // Damage the compressed stream: errors, never a panic or a runaway allocation.
        let bytes = std::fs::read(mcap_file(&dir)).unwrap();
        let file = tmp.path().join("damaged.mcap");
        let chunk = first_record(&bytes, 0x06);
        for at in (chunk..chunk + 2000.min(bytes.len() - chunk)).step_by(7) {
            let mut damaged = bytes.clone();
            damaged[at] ^= 0xff;
            std::fs::write(&file, &damaged).unwrap();
            if let Ok(bag) = BagReader::open(&file) {
                bag.all_messages().for_each(|m| drop(m.decode()));
            }
        }
        for cut in (0..bytes.len()).step_by(61) {
            std::fs::write(&file, &bytes[..cut]).unwrap();
            assert!(
                BagReader::open(&file).is_err(),
                "{compression:?} cut at {cut}"
            );
        }
    }
}

#[test]
fn bad_cdr_unknown_types_and_other_encodings_name_the_topic_and_offset() {
    let tmp = tempfile::tempdir().unwrap();
    // Garbage CDR on a typed topic.
    let dir = tmp.path().join("bad_cdr");
    let mut w = BagWriter::create(&dir, &WriterOptions::default()).unwrap();
    let odom = w.add_topic::<Odometry>("/odom", &qos::SENSOR_DATA).unwrap();
    w.write_cdr(odom, 5, 5, &[0x00, 0x01, 0x00, 0x00, 1, 2, 3])
        .unwrap();
    assert!(matches!(
        w.write(odom, 6, &Twist::default()),
        Err(BagError::TypeMismatch { .. })
    ));
    assert!(matches!(
        w.add_topic::<Twist>("/odom", &qos::COMMAND),
        Err(BagError::DuplicateTopic { .. })
    ));
    assert!(matches!(
        w.add_topic::<Twist>("no/leading slash", &qos::COMMAND),
        Err(BagError::BadTopicName { .. })
    ));
    w.finish().unwrap();
    assert!(matches!(
        BagWriter::create(&dir, &WriterOptions::default()),
        Err(BagError::AlreadyExists { .. })
    ));
    let bag = BagReader::open(&dir).unwrap();
    let m = bag.messages(&["/odom"]).unwrap();
    let err = m[0].decode().unwrap_err();
    let text = err.to_string();
    assert!(
        matches!(err, BagError::Decode { ref topic, .. } if topic == "/odom"),
        "{text}"
    );
    assert!(
        text.contains("topic /odom") && text.contains("byte ") && text.contains("log time 5 ns"),
        "{text}"
    );

    // A type camrl has no mirror of, and a non-CDR channel, written with the mcap crate.
    let file = tmp.path().join("foreign.mcap");
    {
        let mut w = mcap::WriteOptions::new()
            .profile("ros2")
            .create(std::io::BufWriter::new(
                std::fs::File::create(&file).unwrap(),
            ))
            .unwrap();
        let schema = w
            .add_schema("sensor_msgs/msg/LaserScan", "ros2msg", b"float32 x")
            .unwrap();
        let scan = w
            .add_channel(schema, "/scan", "cdr", &Default::default())
            .unwrap();
        let json = w
            .add_channel(0, "/json", "json", &Default::default())
            .unwrap();
        for (channel, data) in [(scan, &[0u8, 1, 0, 0, 0, 0, 0, 0][..]), (json, b"{}")] {
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: 1,
                log_time: 1,
                publish_time: 1,
            };
            w.write_to_known_channel(&header, data).unwrap();
        }
        w.finish().unwrap();
    }
    let bag = BagReader::open(&file).unwrap();
    let scan = bag.messages(&["/scan"]).unwrap();
    assert!(
        matches!(scan[0].decode(), Err(BagError::UnknownType { ref type_name, .. }) if type_name == "sensor_msgs/msg/LaserScan")
    );
    let json = bag.messages(&["/json"]).unwrap();
    assert!(matches!(json[0].decode(), Err(BagError::Encoding { .. })));
}

/// Runs `scripts/check_bag.py --json` on `bags`; the venv is part of the test set-up
/// (`scripts/setup.sh`), so its absence fails loudly.
fn rosbags_check(bags: &[&Path]) -> Vec<serde_json::Value> {
    let python = Path::new(ROOT).join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run scripts/setup.sh (the test command does) — the rosbags cross-check cannot be skipped",
        python.display()
    );
    let out = Process::new(&python)
        .arg(Path::new(ROOT).join("scripts/check_bag.py"))
        .arg("--json")
        .args(bags)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "check_bag.py failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// rosbags' view of a bag agrees with ours: counts, times, decoded values.
fn agrees_with_rosbags(report: &serde_json::Value, bag: &BagReader) {
    assert_eq!(report["problems"].as_array().unwrap().len(), 0, "{report}");
    assert_eq!(
        report["message_count"].as_u64().unwrap() as usize,
        bag.message_count()
    );
    assert_eq!(report["stamps_equal_log_time"], true);
    assert_eq!(report["ros_distro"], "jazzy");
    for t in bag.topics() {
        let r = &report["topics"][&t.name];
        assert_eq!(r["type"], t.type_name.as_str());
        assert_eq!(r["count"].as_u64(), Some(t.message_count), "{}", t.name);
        assert_eq!(r["qos_profiles"].as_u64(), Some(1), "{}", t.name);
    }
    let msgs = bag.messages(&["/odom"]).unwrap();
    let BagMessage::Odometry(last) = msgs.last().unwrap().decode().unwrap() else {
        panic!("odom type")
    };
    let p = last.pose.pose.position;
    assert_eq!(
        report["topics"]["/odom"]["values"]["last_xy"],
        serde_json::json!([p.x, p.y])
    );
    let (mut sx, mut sy) = (0.0, 0.0);
    for m in bag.messages(&["/cmd_vel"]).unwrap() {
        let tw = m.decode_as::<Twist>().unwrap();
        sx += tw.linear.x;
        sy += tw.linear.y;
    }
    let sum = &report["topics"]["/cmd_vel"]["values"]["sum_linear"];
    assert!(
        (sum[0].as_f64().unwrap() - sx).abs() < 1e-9
            && (sum[1].as_f64().unwrap() - sy).abs() < 1e-9
    );
}

#[test]
fn rosbags_reads_every_message_of_our_bags() {
    let tmp = tempfile::tempdir().unwrap();
    let (bag_dir, _, _) = record(tmp.path());
    let sample = Path::new(ROOT).join(SAMPLE_BAG);
    let reports = rosbags_check(&[&bag_dir, &sample]);
    agrees_with_rosbags(&reports[0], &BagReader::open(&bag_dir).unwrap());
    agrees_with_rosbags(&reports[1], &BagReader::open(&sample).unwrap());
}

#[test]
fn committed_sample_bag_replays_through_the_navigator() {
    let bag = BagReader::open(Path::new(ROOT).join(SAMPLE_BAG)).unwrap();
    let meta = bag.metadata().unwrap();
    assert_eq!(meta.custom("camrl.policy"), Some("orca"));
    assert_eq!(meta.custom("camrl.scenario"), Some("circle"));
    let size: u64 = bag
        .files()
        .iter()
        .map(|f| f.metadata().unwrap().len())
        .sum();
    assert!(size < 400_000, "sample bag too large: {size} bytes");
    let cfg = SimConfig::default();
    let mut nav = Navigator::new(loose_nav(), Box::new(OrcaRobot::new(cfg.orca))).unwrap();
    let s = replay(&bag, &mut nav, &ReplayConfig::default()).unwrap();
    assert_eq!(s.compared, s.recorded_commands);
    let max = s.max_delta.unwrap();
    assert!(
        max < 1e-6,
        "ORCA no longer reproduces the sample bag (max |Δcmd| {max}); if the simulator changed on \
         purpose, re-record it: camrl record-sim --out {SAMPLE_BAG} --scenario circle --humans 5 \
         --case 0 --force\n{s}"
    );
    // Re-recording gives the same bag, message for message.
    let tmp = tempfile::tempdir().unwrap();
    let (fresh, _, _) = record(tmp.path());
    let fresh = BagReader::open(fresh).unwrap();
    let a: Vec<_> = bag
        .all_messages()
        .map(|m| (m.topic(), m.log_time(), m.data()))
        .collect();
    let b: Vec<_> = fresh
        .all_messages()
        .map(|m| (m.topic(), m.log_time(), m.data()))
        .collect();
    assert!(
        a == b,
        "the sample bag differs from a fresh recording of the same case; if the simulator \
         changed on purpose, re-record it: camrl record-sim --out {SAMPLE_BAG} --scenario circle \
         --humans 5 --case 0 --force"
    );
}

/// A bag as a tracker and RViz write it: humans (none) and odometry at 10 Hz for 8 s, and
/// one goal at the start ("2D Goal Pose" publishes once).
fn one_goal_bag(dir: &Path) -> PathBuf {
    let bag_dir = dir.join("one_goal");
    let mut w = BagWriter::create(&bag_dir, &WriterOptions::default()).unwrap();
    let hum = w
        .add_topic::<TrackedHumanArray>("/humans", &qos::SENSOR_DATA)
        .unwrap();
    let odom = w.add_topic::<Odometry>("/odom", &qos::SENSOR_DATA).unwrap();
    let goal = w
        .add_topic::<PoseStamped>("/goal_pose", &qos::RELIABLE)
        .unwrap();
    let t0: i64 = 1_700_000_000_000_000_000;
    let header = |ns: i64| Header::new(Time::from_nanos(ns), "odom");
    let pose = PoseStamped {
        header: header(t0),
        pose: Pose {
            position: Point::new(0.0, 6.0, 0.0),
            orientation: Quaternion::IDENTITY,
        },
    };
    w.write(goal, t0 as u64, &pose).unwrap();
    for k in 0..80 {
        let ns = t0 + k * 100_000_000;
        let humans = TrackedHumanArray {
            header: header(ns),
            humans: vec![],
        };
        w.write(hum, ns as u64, &humans).unwrap();
        let mut o = Odometry {
            header: header(ns),
            child_frame_id: "base_link".into(),
            ..Odometry::default()
        };
        o.pose.pose.orientation = Quaternion::IDENTITY;
        w.write(odom, ns as u64 + 1, &o).unwrap();
    }
    w.finish().unwrap();
    bag_dir
}

#[test]
fn a_bag_with_one_goal_drives_with_the_default_goal_timeout() {
    let tmp = tempfile::tempdir().unwrap();
    let bag = BagReader::open(one_goal_bag(tmp.path())).unwrap();
    let orca = || Box::new(OrcaRobot::new(SimConfig::default().orca));
    let mut nav = Navigator::new(NavConfig::default(), orca()).unwrap();
    let s = replay(&bag, &mut nav, &ReplayConfig::default()).unwrap();
    // 7.9 s of inputs at 0.25 s: every tick commands (the robot stays put in the bag) but the
    // first, at the goal's log time, before the first odometry.
    assert!(s.ticks >= 30, "{s}");
    assert_eq!(s.commands, s.ticks - 1, "{s}");
    assert_eq!(s.stops_by_reason.get("stale_input"), None, "{s}");
    // The old default (the goal stale after 0.5 s) stops after two ticks: the opt-in check.
    let streamed = NavConfig {
        goal_timeout: 0.5,
        ..NavConfig::default()
    };
    let mut nav = Navigator::new(streamed, orca()).unwrap();
    let s = replay(&bag, &mut nav, &ReplayConfig::default()).unwrap();
    assert!(s.commands <= 3, "{s}");
    let stale = s.stops_by_reason.get("stale_input").copied();
    assert_eq!(stale, Some(s.ticks - s.commands - 1), "{s}");
}

/// `count` copies of `bytes`, each with one byte overwritten at a pseudo-random place
/// (xorshift64, fixed seed: the same damage on every run), for the bag damage tests.
pub(super) fn random_byte_damage(bytes: &[u8], count: usize) -> impl Iterator<Item = Vec<u8>> + '_ {
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    (0..count).map(move |_| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let mut damaged = bytes.to_vec();
        let at = (state as usize) % damaged.len();
        damaged[at] = (state >> 32) as u8;
        damaged
    })
}
