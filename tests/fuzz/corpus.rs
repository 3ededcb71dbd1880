//! The committed corpus (`tests/data/fuzz/<target>/`) and the code that wrote it.
//!
//! A seed's file name says what the target must do with it, and
//! `corpus_seeds_get_the_verdict_their_names_promise` checks it:
//! `valid_*` is accepted, `bad_*` is rejected with a clear error, `edge_*` and
//! `regression_*` (inputs that once broke an entry point) may go either way but must not
//! panic. Seeds are valid encodings of each input plus hand-made damage; the mutator starts
//! from them.
//!
//! Rewrite with `CAMRL_FUZZ_WRITE_CORPUS=1 cargo test --release --test integration
//! fuzz::corpus::write_corpus -- --ignored --exact` (regression seeds are kept: only
//! generated names are overwritten).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use camrl::bag::{BagWriter, ChunkCompression, TopicHandle, WriterOptions};
use camrl::policy::nets::{CadrlConfig, CamRlConfig, LstmRlConfig, NetConfig, SarlConfig};
use camrl::policy::{ModelMetadata, ValueModel};
use camrl::ros::msgs::builtin_interfaces::Time;
use camrl::ros::msgs::camrl_msgs::{TrackedHuman, TrackedHumanArray};
use camrl::ros::msgs::geometry_msgs::{
    Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Twist, TwistStamped,
    TwistWithCovariance, Vector3,
};
use camrl::ros::msgs::nav_msgs::Odometry;
use camrl::ros::msgs::people_msgs::{People, Person};
use camrl::ros::msgs::rosgraph_msgs::Clock;
use camrl::ros::msgs::std_msgs::Header;
use camrl::ros::{qos, to_cdr, RosMessage};
use camrl::sim::{Preset, ScenarioKind};
use safetensors::tensor::{Dtype, SafeTensors, TensorView};

/// The corpus folder of `target`.
pub fn dir(target: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz")
        .join(target)
}

/// `(file name, bytes)` of every seed of `target`, sorted by name.
pub fn load(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = dir(target);
    let entries = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("fuzz corpus {} missing: {e}", dir.display()));
    let mut seeds: Vec<(String, Vec<u8>)> = entries
        .map(|e| {
            let path = e
                .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
                .path();
            let bytes = std::fs::read(&path)
                .unwrap_or_else(|e| panic!("cannot read seed {}: {e}", path.display()));
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            (name.unwrap_or_default(), bytes)
        })
        .collect();
    seeds.sort();
    seeds
}

/// A seed: file name and bytes.
type Seed = (String, Vec<u8>);
/// The generated seeds of one target.
type TargetSeeds = (&'static str, Vec<Seed>);

fn stamp(sec: i32) -> Time {
    Time {
        sec,
        nanosec: 500_000_000,
    }
}

fn header(sec: i32, frame: &str) -> Header {
    Header::new(stamp(sec), frame)
}

fn cdr<T: RosMessage>(msg: &T) -> Vec<u8> {
    to_cdr(msg).unwrap_or_else(|e| panic!("cannot encode a seed: {e}"))
}

fn tracked(id: u64, x: f64, y: f64, vx: f64, radius: f32) -> TrackedHuman {
    TrackedHuman {
        id,
        position: Point::new(x, y, 0.0),
        velocity: Vector3::new(vx, 0.0, 0.0),
        radius,
        confidence: 0.9,
        is_occluded: false,
    }
}

fn humans(frame: &str, list: Vec<TrackedHuman>) -> Vec<u8> {
    cdr(&TrackedHumanArray {
        header: header(100, frame),
        humans: list,
    })
}

fn odometry(frame: &str, child: &str, x: f64, vx: f64) -> Odometry {
    Odometry {
        header: header(100, frame),
        child_frame_id: child.into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point::new(x, 0.5, 0.0),
                orientation: Quaternion::from_yaw(0.4),
            },
            ..PoseWithCovariance::default()
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: Vector3::new(vx, 0.1, 0.0),
                angular: Vector3::new(0.0, 0.0, 0.2),
            },
            ..TwistWithCovariance::default()
        },
    }
}

fn goal(frame: &str, x: f64) -> PoseStamped {
    PoseStamped {
        header: header(100, frame),
        pose: Pose {
            position: Point::new(x, 2.0, 0.0),
            orientation: Quaternion::IDENTITY,
        },
    }
}

fn twist(vx: f64) -> Twist {
    Twist {
        linear: Vector3::new(vx, -0.2, 0.0),
        angular: Vector3::new(0.0, 0.0, 0.1),
    }
}

/// The rosbags-generated samples of `tests/data/cdr/<type>.json` (a second encoder).
fn rosbags_samples(type_name: &str) -> Vec<(String, Vec<u8>)> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/cdr")
        .join(format!("{}.json", type_name.replace('/', "__")));
    let text = std::fs::read_to_string(&file)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", file.display()));
    let json: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("bad JSON {}: {e}", file.display()));
    let samples = json["samples"].as_array().cloned().unwrap_or_default();
    samples
        .iter()
        .map(|s| {
            let hex = s["cdr_hex"].as_str().unwrap_or("");
            let bytes = (0..hex.len() / 2)
                .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap_or(0))
                .collect();
            (
                format!(
                    "edge_rosbags_{}.bin",
                    s["name"].as_str().unwrap_or("sample")
                ),
                bytes,
            )
        })
        .collect()
}

/// The same bytes with the encapsulation header replaced by XCDR2 (unsupported).
fn with_header(mut bytes: Vec<u8>, header: [u8; 4]) -> Vec<u8> {
    bytes[..4].copy_from_slice(&header);
    bytes
}

fn cdr_seeds() -> Vec<TargetSeeds> {
    let n = |s: &str| s.to_string();
    let two = vec![
        tracked(1, 2.0, 0.5, -0.5, 0.3),
        tracked(2, -1.0, 3.0, 0.0, 0.0),
    ];
    let many: Vec<_> = (0..100)
        .map(|i| tracked(i, f64::from(i as u32) * 0.2 - 10.0, 1.5, 0.3, 0.25))
        .collect();
    let valid_humans = humans("odom", two.clone());
    let mut tracked_seeds = vec![
        (n("valid_empty.bin"), humans("", vec![])),
        (n("valid_two.bin"), valid_humans.clone()),
        (n("valid_100.bin"), humans("odom", many)),
        (
            n("valid_duplicate_ids.bin"),
            humans(
                "odom",
                vec![
                    tracked(7, 1.0, 1.0, 0.0, 0.3),
                    tracked(7, 1.0, 1.0, 0.0, 0.3),
                ],
            ),
        ),
        (
            n("valid_huge_coordinates.bin"),
            humans("odom", vec![tracked(1, 1e300, -1e300, 0.0, 0.3)]),
        ),
        // a bad track is dropped (and counted), the message is used
        (
            n("valid_dropped_nan_position.bin"),
            humans("odom", vec![tracked(1, f64::NAN, 0.0, 0.0, 0.3)]),
        ),
        (
            n("valid_dropped_infinite_velocity.bin"),
            humans("odom", vec![tracked(1, 0.0, 0.0, f64::INFINITY, 0.3)]),
        ),
        (
            n("valid_dropped_radius_1e6.bin"),
            humans("odom", vec![tracked(1, 0.0, 0.0, 0.0, 1e6)]),
        ),
        (n("bad_frame_map.bin"), humans("map", two)),
        (
            n("bad_xcdr2_header.bin"),
            with_header(valid_humans.clone(), [0x00, 0x07, 0x00, 0x00]),
        ),
        (
            n("bad_truncated.bin"),
            valid_humans[..valid_humans.len() - 9].to_vec(),
        ),
        (n("bad_header_only.bin"), vec![0x00, 0x01, 0x00, 0x00]),
        (n("bad_empty.bin"), vec![]),
    ];
    // The humans count field (after the header's stamp and frame) says 10 000, with 2 there.
    let mut lying = valid_humans;
    let count_at = 4 + 8 + 4 + "odom\0".len().next_multiple_of(4);
    lying[count_at..count_at + 4].copy_from_slice(&10_000u32.to_le_bytes());
    tracked_seeds.push((n("bad_count_past_end.bin"), lying));
    tracked_seeds.extend(rosbags_samples(&TrackedHumanArray::type_name()));

    let person = |name: &str, x: f64| Person {
        name: name.into(),
        position: Point::new(x, 1.0, 0.0),
        velocity: Point::new(0.2, 0.0, 0.0),
        reliability: 0.8,
        tagnames: vec!["a".into()],
        tags: vec!["b".into()],
    };
    let people = |frame: &str, list: Vec<Person>| {
        cdr(&People {
            header: header(100, frame),
            people: list,
        })
    };
    let mut people_seeds = vec![
        (n("valid_empty.bin"), people("odom", vec![])),
        (
            n("valid_two.bin"),
            people("odom", vec![person("12", 1.0), person("alice", -2.0)]),
        ),
        (
            n("valid_duplicate_names.bin"),
            people("odom", vec![person("bob", 1.0), person("bob", 1.5)]),
        ),
        // a bad person is dropped (and counted), the message is used
        (
            n("valid_dropped_nan.bin"),
            people("odom", vec![person("x", f64::NAN)]),
        ),
        (
            n("bad_frame.bin"),
            people("base_link", vec![person("x", 1.0)]),
        ),
    ];
    people_seeds.extend(rosbags_samples(&People::type_name()));

    let good_odom = cdr(&odometry("odom", "base_link", 1.0, 0.3));
    let mut odom_seeds = vec![
        (n("valid_message.bin"), good_odom.clone()),
        (
            n("valid_empty_frames.bin"),
            cdr(&odometry("", "", -3.0, 0.0)),
        ),
        (
            n("bad_child_frame.bin"),
            cdr(&odometry("odom", "laser", 1.0, 0.3)),
        ),
        (
            n("bad_nan_velocity.bin"),
            cdr(&odometry("odom", "base_link", 1.0, f64::NAN)),
        ),
        (
            n("bad_truncated.bin"),
            good_odom[..good_odom.len() / 2].to_vec(),
        ),
        (
            n("bad_big_endian_of_le_bytes.bin"),
            with_header(good_odom, [0x00, 0x00, 0x00, 0x00]),
        ),
    ];
    odom_seeds.extend(rosbags_samples(&Odometry::type_name()));

    let mut goal_seeds = vec![
        (n("valid_message.bin"), cdr(&goal("odom", 4.0))),
        (n("valid_huge.bin"), cdr(&goal("odom", 1e300))),
        (n("bad_inf.bin"), cdr(&goal("odom", f64::INFINITY))),
        (n("bad_frame.bin"), cdr(&goal("map", 4.0))),
    ];
    goal_seeds.extend(rosbags_samples(&PoseStamped::type_name()));

    let mut clock_seeds = vec![
        (n("valid_message.bin"), cdr(&Clock { clock: stamp(42) })),
        (
            n("valid_negative.bin"),
            cdr(&Clock {
                clock: Time {
                    sec: i32::MIN,
                    nanosec: u32::MAX,
                },
            }),
        ),
        (n("bad_short.bin"), vec![0x00, 0x01, 0x00, 0x00, 0x01]),
    ];
    clock_seeds.extend(rosbags_samples(&Clock::type_name()));

    let mut twist_seeds = vec![
        (n("valid_message.bin"), cdr(&twist(0.5))),
        (n("valid_nan_is_replaced.bin"), cdr(&twist(f64::NAN))),
        (n("valid_huge.bin"), cdr(&twist(1e300))),
        (n("bad_short.bin"), cdr(&twist(0.5))[..20].to_vec()),
    ];
    twist_seeds.extend(rosbags_samples(&Twist::type_name()));
    let stamped = |vx| {
        cdr(&TwistStamped {
            header: header(100, "base_link"),
            twist: twist(vx),
        })
    };
    let mut stamped_seeds = vec![
        (n("valid_message.bin"), stamped(0.5)),
        (n("valid_inf_is_replaced.bin"), stamped(f64::INFINITY)),
        (n("bad_short.bin"), stamped(0.5)[..30].to_vec()),
    ];
    stamped_seeds.extend(rosbags_samples(&TwistStamped::type_name()));

    vec![
        ("cdr_tracked_human_array", tracked_seeds),
        ("cdr_people", people_seeds),
        ("cdr_odometry", odom_seeds),
        ("cdr_pose_stamped", goal_seeds),
        ("cdr_clock", clock_seeds),
        ("cdr_twist", twist_seeds),
        ("cdr_twist_stamped", stamped_seeds),
        ("cdr_tf_message", tf_seeds()),
    ]
}

/// `/tf` and `/tf_static` messages: the robot's chain, a localisation correction, damage.
fn tf_seeds() -> Vec<Seed> {
    use camrl::ros::msgs::geometry_msgs::{Transform, TransformStamped};
    use camrl::ros::msgs::tf2_msgs::TFMessage;
    let n = |s: &str| s.to_string();
    let edge =
        |sec: i32, parent: &str, child: &str, x: f64, y: f64, q: Quaternion| TransformStamped {
            header: header(sec, parent),
            child_frame_id: child.into(),
            transform: Transform {
                translation: Vector3::new(x, y, 0.0),
                rotation: q,
            },
        };
    let yaw = Quaternion::from_yaw;
    let tf = |transforms: Vec<TransformStamped>| cdr(&TFMessage { transforms });
    let robot = tf(vec![edge(5, "odom", "base_link", 1.0, 2.0, yaw(0.5))]);
    let chain = tf(vec![
        edge(5, "map", "odom", 0.3, -0.2, yaw(0.1)),
        edge(5, "odom", "base_link", 1.0, 2.0, yaw(0.5)),
        edge(5, "base_link", "camera", 0.2, 0.0, yaw(0.0)),
    ]);
    let zero_q = Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 0.0,
    };
    vec![
        (n("valid_odom_base_link.bin"), robot.clone()),
        (n("valid_map_odom_base_camera.bin"), chain.clone()),
        (n("bad_empty_message.bin"), tf(vec![])),
        (
            n("bad_nan_translation.bin"),
            tf(vec![edge(5, "odom", "base_link", f64::NAN, 0.0, yaw(0.0))]),
        ),
        (
            n("bad_zero_rotation.bin"),
            tf(vec![edge(5, "odom", "base_link", 0.0, 0.0, zero_q)]),
        ),
        (
            n("bad_self_loop.bin"),
            tf(vec![edge(5, "odom", "odom", 1.0, 0.0, yaw(0.0))]),
        ),
        (
            n("edge_huge_translation.bin"),
            tf(vec![
                edge(5, "map", "odom", 1e308, 1e308, yaw(0.0)),
                edge(5, "odom", "base_link", 1e308, -1e308, yaw(3.0)),
            ]),
        ),
        (n("bad_truncated.bin"), chain[..chain.len() - 7].to_vec()),
        (
            n("bad_xcdr2_header.bin"),
            with_header(robot, [0x00, 0x07, 0x00, 0x00]),
        ),
    ]
}

/// "Billion laughs": nine levels of nine aliases (9^9 strings if expanded).
fn alias_bomb() -> Vec<u8> {
    let mut text = String::from("l0: &l0 [a, a, a, a, a, a, a, a, a]\n");
    for i in 1..10 {
        let refs = vec![format!("*l{}", i - 1); 9].join(", ");
        text.push_str(&format!("l{i}: &l{i} [{refs}]\n"));
    }
    text.push_str("camrl_nav:\n  ros__parameters:\n    max_speed: 0.5\n");
    text.into_bytes()
}

/// A parameter value nested 10 000 lists deep.
fn deep_nesting() -> Vec<u8> {
    let depth = 10_000;
    format!(
        "camrl_nav:\n  ros__parameters:\n    x: {}{}\n",
        "[".repeat(depth),
        "]".repeat(depth)
    )
    .into_bytes()
}

fn text_seeds() -> Vec<TargetSeeds> {
    let file = |name: &str, text: &str| (name.to_string(), text.as_bytes().to_vec());
    let repo = |path: &str| {
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join(path))
            .unwrap_or_else(|e| panic!("cannot read {path}: {e}"))
    };
    let params = vec![
        ("valid_camrl_nav.yaml".to_string(), repo("params/camrl_nav.yaml")),
        ("valid_camrl_crowd_sim.yaml".to_string(), repo("params/camrl_crowd_sim.yaml")),
        file("valid_empty.yaml", ""),
        file(
            "valid_wildcard_and_nested.yaml",
            "/**:\n  ros__parameters:\n    use_sim_time: false\n/camrl_nav:\n  ros__parameters:\n    max_speed: 0.8\n    policy: orca\n",
        ),
        file("bad_nan_speed.yaml", "camrl_nav:\n  ros__parameters:\n    max_speed: .nan\n"),
        file("bad_inf_timeout.yaml", "camrl_nav:\n  ros__parameters:\n    input_timeout: .inf\n"),
        file("bad_negative_humans.yaml", "camrl_nav:\n  ros__parameters:\n    max_humans: -1\n"),
        file("bad_huge_int.yaml", "camrl_nav:\n  ros__parameters:\n    max_humans: 99999999999999999999\n"),
        file("bad_wrong_type.yaml", "camrl_nav:\n  ros__parameters:\n    max_speed: [1, 2]\n"),
        file("bad_unknown.yaml", "camrl_nav:\n  ros__parameters:\n    max_sped: 1.0\n"),
        file("bad_syntax.yaml", "camrl_nav:\n  ros__parameters:\n    max_speed: [1\n"),
        file("bad_top_level_list.yaml", "- camrl_nav\n"),
        file("bad_no_node.yaml", "ros__parameters:\n  max_speed: 1.0\n"),
        file("edge_alias.yaml", "a: &a [1, 2]\ncamrl_nav:\n  ros__parameters:\n    odom_frame: odom\n    x: *a\n"),
        ("bad_not_utf8.yaml".to_string(), vec![b'a', b':', b' ', 0xff, 0xfe, b'\n']),
        ("bad_alias_bomb.yaml".to_string(), alias_bomb()),
        ("bad_deep_nesting.yaml".to_string(), deep_nesting()),
    ];
    let args = |name: &str, argv: &[&str]| (name.to_string(), argv.join("\0").into_bytes());
    let ros_args = vec![
        args("valid_none.args", &[]),
        args(
            "valid_namespace.args",
            &[
                "--ros-args",
                "-r",
                "__ns:=/robot1",
                "-r",
                "cmd_vel:=/base/cmd",
            ],
        ),
        args(
            "valid_node_name.args",
            &["--ros-args", "-r", "__node:=nav2", "--log-level", "debug"],
        ),
        args(
            "valid_params_file.args",
            &[
                "--ros-args",
                "--params-file",
                "tests/data/fuzz/params_file/valid_empty.yaml",
            ],
        ),
        args("bad_missing_value.args", &["--ros-args", "-p"]),
        args("bad_nan.args", &["--ros-args", "-p", "max_speed:=.nan"]),
        args("bad_namespace.args", &["--ros-args", "-r", "__ns:=robot 1"]),
        args(
            "bad_missing_file.args",
            &["--ros-args", "--params-file", "nowhere.yaml"],
        ),
        args("bad_unknown_param.args", &["--ros-args", "-p", "nope:=1"]),
        args(
            "edge_program_args.args",
            &["--print-params", "--ros-args", "--", "x"],
        ),
    ];
    vec![("params_file", params), ("ros_args", ros_args)]
}

/// A bag of 8 control periods with every input topic, written by camrl's own writer.
/// The camrl_nav topics of a seed bag, in the order every seed bag declares them: humans,
/// odometry, goal, cmd_vel.
fn nav_topics(bag: &mut BagWriter) -> [TopicHandle; 4] {
    let fail = |e: camrl::bag::BagError| -> ! { panic!("cannot write the seed bag: {e}") };
    [
        bag.add_topic::<TrackedHumanArray>("/humans", &qos::SENSOR_DATA),
        bag.add_topic::<Odometry>("/odom", &qos::SENSOR_DATA),
        bag.add_topic::<PoseStamped>("/goal_pose", &qos::RELIABLE),
        bag.add_topic::<Twist>("/cmd_vel", &qos::COMMAND),
    ]
    .map(|t| t.unwrap_or_else(|e| fail(e)))
}

/// The one MCAP file the writer puts in bag folder `dir` (`<folder name>_0.mcap`).
fn mcap_file(dir: &Path) -> PathBuf {
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    dir.join(format!("{name}_0.mcap"))
}

fn small_bag(dir: &Path, compression: ChunkCompression, chunk_size: u64) -> (Vec<u8>, Vec<u8>) {
    let _ = std::fs::remove_dir_all(dir);
    let options = WriterOptions {
        compression,
        chunk_size,
        ..WriterOptions::default()
    };
    let fail = |e: camrl::bag::BagError| -> ! { panic!("cannot write the seed bag: {e}") };
    let mut bag = BagWriter::create(dir, &options).unwrap_or_else(|e| fail(e));
    let [h, o, g, c] = nav_topics(&mut bag);
    let k = bag
        .add_topic::<Clock>("/clock", &qos::CLOCK)
        .unwrap_or_else(|e| fail(e));
    for step in 0..8u32 {
        let t_ns = 1_000_000_000 + u64::from(step) * 250_000_000;
        let time = Time::from_nanos(t_ns as i64);
        let x = f64::from(step) * 0.1;
        bag.write(k, t_ns, &Clock { clock: time })
            .unwrap_or_else(|e| fail(e));
        let mut g_msg = goal("odom", 4.0);
        g_msg.header.stamp = time;
        bag.write(g, t_ns, &g_msg).unwrap_or_else(|e| fail(e));
        let h_msg = TrackedHumanArray {
            header: Header::new(time, "odom"),
            humans: vec![tracked(1, 2.0 - x, 1.0, -0.4, 0.3)],
        };
        bag.write(h, t_ns, &h_msg).unwrap_or_else(|e| fail(e));
        let mut o_msg = odometry("odom", "base_link", x, 0.4);
        o_msg.header.stamp = time;
        bag.write(o, t_ns, &o_msg).unwrap_or_else(|e| fail(e));
        bag.write(c, t_ns + 10_000_000, &twist(0.4))
            .unwrap_or_else(|e| fail(e));
    }
    bag.finish().unwrap_or_else(|e| fail(e));
    let read = |p: PathBuf| std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    (read(mcap_file(dir)), read(dir.join("metadata.yaml")))
}

/// A bag of one control period's inputs at `t_ns` and a `cmd_vel` at `cmd_ns`: the log
/// times a corrupt recorder could write (`cmd_ns` = 2^63 made `replay` tick for ever).
fn far_log_time_bag(dir: &Path, t_ns: u64, cmd_ns: u64) -> Vec<u8> {
    let _ = std::fs::remove_dir_all(dir);
    let fail = |e: camrl::bag::BagError| -> ! { panic!("cannot write the seed bag: {e}") };
    let mut bag = BagWriter::create(dir, &WriterOptions::default()).unwrap_or_else(|e| fail(e));
    let [h, o, g, c] = nav_topics(&mut bag);
    bag.write(g, t_ns, &goal("odom", 4.0))
        .unwrap_or_else(|e| fail(e));
    bag.write(
        h,
        t_ns,
        &TrackedHumanArray {
            header: header(100, "odom"),
            humans: vec![],
        },
    )
    .unwrap_or_else(|e| fail(e));
    bag.write(o, t_ns, &odometry("odom", "base_link", 0.0, 0.0))
        .unwrap_or_else(|e| fail(e));
    bag.write(c, cmd_ns, &twist(0.1))
        .unwrap_or_else(|e| fail(e));
    bag.finish().unwrap_or_else(|e| fail(e));
    let file = mcap_file(dir);
    std::fs::read(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()))
}

fn bag_seeds() -> Vec<TargetSeeds> {
    let tmp = tempfile::tempdir().unwrap_or_else(|e| panic!("no temp dir: {e}"));
    // The metadata target places its MCAP file as `fuzz_0.mcap`: the bag is named `fuzz`.
    let (small, meta) = small_bag(&tmp.path().join("fuzz"), ChunkCompression::None, 786_432);
    let (zstd, _) = small_bag(&tmp.path().join("z"), ChunkCompression::Zstd, 2_000);
    let (lz4, _) = small_bag(&tmp.path().join("l"), ChunkCompression::Lz4, 2_000);
    let sample = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("bagfiles/circle5_orca_case0/circle5_orca_case0_0.mcap"),
    )
    .unwrap_or_else(|e| panic!("cannot read the sample bag: {e}"));
    let n = |s: &str| s.to_string();
    let mut garbage = small.clone();
    for (i, b) in garbage.iter_mut().enumerate().skip(8) {
        *b = (i as u8).wrapping_mul(31);
    }
    let mcap = vec![
        (n("valid_small.mcap"), small.clone()),
        (n("valid_small_zstd_chunks.mcap"), zstd),
        (n("valid_small_lz4_chunks.mcap"), lz4),
        (n("valid_circle5_orca_case0.mcap"), sample),
        (
            n("edge_truncated_half.mcap"),
            small[..small.len() / 2].to_vec(),
        ),
        (n("bad_garbage_after_magic.mcap"), garbage),
        (n("bad_not_mcap.mcap"), b"not an mcap file at all".to_vec()),
        (n("bad_empty.mcap"), vec![]),
        (
            n("regression_cmd_vel_at_2e63_ns.mcap"),
            far_log_time_bag(&tmp.path().join("far"), 1_000_000_000, 1 << 63),
        ),
        (
            n("regression_all_at_u64_max_ns.mcap"),
            far_log_time_bag(&tmp.path().join("max"), u64::MAX, u64::MAX),
        ),
    ];
    let meta_text = String::from_utf8_lossy(&meta).into_owned();
    let metadata = vec![
        (n("valid_metadata.yaml"), meta.clone()),
        (
            n("bad_sqlite3.yaml"),
            meta_text
                .replace("storage_identifier: mcap", "storage_identifier: sqlite3")
                .into_bytes(),
        ),
        (
            n("bad_missing_file.yaml"),
            meta_text
                .replace("fuzz_0.mcap", "missing_0.mcap")
                .into_bytes(),
        ),
        (
            n("bad_not_yaml.yaml"),
            b"rosbag2_bagfile_information: [".to_vec(),
        ),
        (n("bad_empty.yaml"), vec![]),
        (n("bad_alias_bomb.yaml"), alias_bomb()),
        (n("bad_deep_nesting.yaml"), deep_nesting()),
    ];
    vec![("bag_mcap", mcap), ("bag_metadata", metadata)]
}

/// Bags rosbags wrote (`scripts/write_bag.py`, the test venv's Python): sqlite3 storage of
/// metadata versions 9 and 8, and zstd file compression; each with cut and garbage variants.
fn sqlite_seeds() -> Vec<TargetSeeds> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = root.join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run scripts/setup.sh to write the sqlite3 seeds",
        python.display()
    );
    let tmp = tempfile::tempdir().unwrap_or_else(|e| panic!("no temp dir: {e}"));
    let write = |name: &str, compression: &str, version: &str, ext: &str| -> Vec<u8> {
        let out = tmp.path().join(name);
        let status = std::process::Command::new(&python)
            .arg(root.join("scripts/write_bag.py"))
            .arg(&out)
            .args(["--storage", "sqlite3", "--compression", compression])
            .args(["--version", version])
            .stdout(std::process::Stdio::null())
            .status()
            .unwrap_or_else(|e| panic!("write_bag.py: {e}"));
        assert!(status.success(), "write_bag.py {name} failed");
        let file = std::fs::read_dir(&out)
            .unwrap_or_else(|e| panic!("{}: {e}", out.display()))
            .filter_map(Result::ok)
            .map(|e| e.path())
            .find(|p| p.to_string_lossy().ends_with(ext))
            .unwrap_or_else(|| panic!("no *{ext} in {}", out.display()));
        std::fs::read(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()))
    };
    let v9 = write("v9", "none", "9", ".db3");
    let v8 = write("v8", "none", "8", ".db3");
    let zstd = write("z9", "file", "9", ".db3.zstd");
    let n = |s: &str| s.to_string();
    let mut garbage = v9.clone();
    for (i, b) in garbage.iter_mut().enumerate().skip(100) {
        *b = (i as u8).wrapping_mul(37);
    }
    let sqlite = vec![
        (n("valid_rosbags_v9.db3"), v9.clone()),
        (n("valid_rosbags_v8.db3"), v8),
        (n("edge_cut_half.db3"), v9[..v9.len() / 2].to_vec()),
        (n("bad_garbage_after_header.db3"), garbage),
        (n("bad_not_sqlite.db3"), b"not a database at all".to_vec()),
    ];
    let zstd_seeds = vec![
        (n("valid_rosbags_v9.db3.zstd"), zstd.clone()),
        (n("bad_cut_half.db3.zstd"), zstd[..zstd.len() / 2].to_vec()),
        (n("bad_not_zstd.db3.zstd"), b"not a zstd frame".to_vec()),
        (n("bad_plain_sqlite.db3.zstd"), v9),
    ];
    vec![("bag_sqlite", sqlite), ("bag_zstd", zstd_seeds)]
}

/// A tiny model of each architecture (small layers, so the header is most of the file).
fn tiny_configs() -> Vec<(&'static str, NetConfig)> {
    vec![
        (
            "cam_rl",
            NetConfig::CamRl(CamRlConfig {
                hidden: 3,
                interaction_dims: vec![4],
                value_dims: vec![4],
                score_dims: vec![3],
                ..CamRlConfig::default()
            }),
        ),
        (
            "sarl",
            NetConfig::Sarl(SarlConfig {
                mlp1_dims: vec![4, 3],
                mlp2_dims: vec![3],
                attention_hidden: vec![3],
                value_hidden: vec![4],
                ..SarlConfig::default()
            }),
        ),
        (
            "lstm_rl",
            NetConfig::LstmRl(LstmRlConfig {
                hidden: 3,
                value_hidden: vec![4],
            }),
        ),
        (
            "cadrl",
            NetConfig::Cadrl(CadrlConfig {
                value_hidden: vec![4],
            }),
        ),
    ]
}

fn model_bytes(cfg: &NetConfig, dir: &Path, name: &str) -> Vec<u8> {
    let model = ValueModel::new(cfg, 7).unwrap_or_else(|e| panic!("tiny model: {e}"));
    let mut meta = ModelMetadata::new(cfg, Preset::Paper, ScenarioKind::Circle, 5);
    meta.created_unix = 0;
    let path = dir.join(name);
    model
        .save(&path, &meta)
        .unwrap_or_else(|e| panic!("cannot save a tiny model: {e}"));
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Re-serialises `bytes` with `edit` applied to each `(name, dtype, shape, data)` and the
/// header metadata replaced by `metadata` when given.
fn rewrite(
    bytes: &[u8],
    edit: impl Fn(&mut (String, Dtype, Vec<usize>, Vec<u8>)),
    metadata: Option<String>,
) -> Vec<u8> {
    let st = SafeTensors::deserialize(bytes).unwrap_or_else(|e| panic!("seed model: {e}"));
    let (_, header) = SafeTensors::read_metadata(bytes).unwrap_or_else(|e| panic!("{e}"));
    let mut tensors: Vec<(String, Dtype, Vec<usize>, Vec<u8>)> = st
        .tensors()
        .into_iter()
        .map(|(n, v)| (n, v.dtype(), v.shape().to_vec(), v.data().to_vec()))
        .collect();
    tensors.sort_by(|a, b| a.0.cmp(&b.0));
    tensors.iter_mut().for_each(edit);
    let views: Vec<(String, TensorView<'_>)> = tensors
        .iter()
        .map(|(n, d, s, b)| {
            let view = TensorView::new(*d, s.clone(), b).unwrap_or_else(|e| panic!("{e}"));
            (n.clone(), view)
        })
        .collect();
    let meta: Option<HashMap<String, String>> = match metadata {
        Some(m) => Some(HashMap::from([("camrl".to_string(), m)])),
        None => header.metadata().clone(),
    };
    safetensors::serialize(views, meta).unwrap_or_else(|e| panic!("{e}"))
}

fn model_seeds() -> Vec<TargetSeeds> {
    let tmp = tempfile::tempdir().unwrap_or_else(|e| panic!("no temp dir: {e}"));
    let mut seeds = Vec::new();
    let mut files = HashMap::new();
    for (arch, cfg) in tiny_configs() {
        let bytes = model_bytes(&cfg, tmp.path(), &format!("{arch}.safetensors"));
        seeds.push((format!("valid_{arch}_tiny.safetensors"), bytes.clone()));
        files.insert(arch, bytes);
    }
    let cadrl = files["cadrl"].clone();
    let sarl_meta = {
        let st = SafeTensors::read_metadata(&files["sarl"]).unwrap_or_else(|e| panic!("{e}"));
        st.1.metadata()
            .as_ref()
            .and_then(|m| m.get("camrl").cloned())
    };
    // Wrong architecture: CADRL's tensors under SARL's metadata.
    seeds.push((
        "bad_wrong_architecture.safetensors".into(),
        rewrite(&cadrl, |_| {}, sarl_meta),
    ));
    seeds.push((
        "bad_wrong_shape.safetensors".into(),
        rewrite(
            &cadrl,
            |t| {
                if t.2.len() == 2 {
                    t.2 = vec![t.2[1], t.2[0]];
                }
            },
            None,
        ),
    ));
    seeds.push((
        "bad_f16_dtype.safetensors".into(),
        rewrite(
            &cadrl,
            |t| {
                t.1 = Dtype::F16;
                let n = t.3.len() / 2;
                t.3.truncate(n);
                t.2 = vec![n / 2];
            },
            None,
        ),
    ));
    seeds.push((
        "bad_nan_weight.safetensors".into(),
        rewrite(
            &cadrl,
            |t| t.3[..4].copy_from_slice(&f32::NAN.to_le_bytes()),
            None,
        ),
    ));
    seeds.push((
        "bad_no_metadata.safetensors".into(),
        rewrite(&cadrl, |_| {}, Some("{}".into())),
    ));
    // 160 hidden layers of 1024 declared in the metadata: the reader built that network
    // (0.8 GB) before finding the tensors missing; now the metadata is refused first.
    let cadrl_meta = {
        let st = SafeTensors::read_metadata(&cadrl).unwrap_or_else(|e| panic!("{e}"));
        st.1.metadata()
            .as_ref()
            .and_then(|m| m.get("camrl").cloned())
    };
    let mut deep: serde_json::Value =
        serde_json::from_str(&cadrl_meta.unwrap_or_default()).unwrap_or_else(|e| panic!("{e}"));
    deep["net_config"]["value_hidden"] = serde_json::json!(vec![1024; 160]);
    seeds.push((
        "regression_160_layers_of_1024.safetensors".into(),
        rewrite(&cadrl, |_| {}, Some(deep.to_string())),
    ));
    seeds.push((
        "bad_truncated.safetensors".into(),
        cadrl[..cadrl.len() - 7].to_vec(),
    ));
    seeds.push((
        "bad_garbage.safetensors".into(),
        b"\x10\0\0\0\0\0\0\0{not json at all".to_vec(),
    ));
    seeds.push(("bad_empty.safetensors".into(), vec![]));
    vec![("model_file", seeds)]
}

/// Every generated seed, by target.
fn all_seeds() -> Vec<TargetSeeds> {
    let mut all = cdr_seeds();
    all.extend(text_seeds());
    all.extend(bag_seeds());
    all.extend(sqlite_seeds());
    all.extend(model_seeds());
    all
}

/// Writes the generated seeds (see the module docs).
#[test]
#[ignore = "rewrites the committed corpus; run with CAMRL_FUZZ_WRITE_CORPUS=1"]
fn write_corpus() {
    assert_eq!(
        std::env::var("CAMRL_FUZZ_WRITE_CORPUS").as_deref(),
        Ok("1"),
        "set CAMRL_FUZZ_WRITE_CORPUS=1 to rewrite tests/data/fuzz"
    );
    for (target, seeds) in all_seeds() {
        let dir = dir(target);
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        for (name, bytes) in seeds {
            std::fs::write(dir.join(&name), bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
}
