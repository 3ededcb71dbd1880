//! Checks every mirror against CDR vectors written by an independent implementation
//! (rosbags, `scripts/gen_cdr_vectors.py`, `tests/data/cdr/*.json`): decode the bytes and
//! compare every field, encode the fields and compare the bytes exactly, and compare the
//! full definition and the RIHS01 hash.

use std::collections::BTreeSet;
use std::path::PathBuf;

use serde::Serialize;
use serde_json::Value;

use super::*;

/// Runs the checks for one vector file whose `type` is `T`'s.
fn check<T>(doc: &Value)
where
    T: RosMessage + Serialize + std::fmt::Debug,
{
    let type_name = T::type_name();
    assert_eq!(doc["type"], type_name.as_str());
    let samples = doc["samples"].as_array().expect("samples");
    assert!(samples.len() >= 2, "{type_name}: want 2+ samples");
    for sample in samples {
        let name = sample["name"].as_str().expect("sample name");
        let bytes = hex(sample["cdr_hex"].as_str().expect("cdr_hex"));
        let fields = &sample["fields"];
        assert_eq!(bytes[..4], CDR_LE_HEADER, "{type_name}/{name}");
        // Decode theirs, compare every field (as JSON, so names and nesting count too).
        let decoded: T = from_cdr(&bytes).unwrap_or_else(|e| panic!("{type_name}/{name}: {e}"));
        let ours = serde_json::to_value(&decoded).expect("to json");
        assert_eq!(&ours, fields, "{type_name}/{name}: decoded fields differ");
        // Encode ours from the fields, compare the bytes.
        let built: T = serde_json::from_value(fields.clone())
            .unwrap_or_else(|e| panic!("{type_name}/{name}: fields do not fit: {e}"));
        let encoded = to_cdr(&built).expect("encode");
        assert_eq!(
            hex_of(&encoded),
            hex_of(&bytes),
            "{type_name}/{name}: bytes"
        );
    }
    let theirs = doc["definition"].as_str().expect("definition");
    if T::PACKAGE == "camrl_msgs" {
        // Ours keep their comments; rosbags drops them.
        assert_eq!(
            strip_comments(T::definition()),
            strip_comments(theirs),
            "{type_name}"
        );
    } else {
        assert_eq!(T::definition(), theirs, "{type_name}: definition");
    }
    assert_eq!(
        T::type_hash(),
        doc["type_hash"].as_str(),
        "{type_name}: hash"
    );
}

fn strip_comments(text: &str) -> String {
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim_end())
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("\n")
}

fn hex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex"))
        .collect()
}

fn hex_of(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// `(type name, check)` for every mirrored type.
macro_rules! checks {
    ($($ty:ty),* $(,)?) => {
        vec![$((<$ty as RosMessage>::type_name(), check::<$ty> as Check)),*]
    };
}

/// A check of one vector file.
type Check = fn(&Value);

fn all_checks() -> Vec<(String, Check)> {
    checks![
        builtin_interfaces::Time,
        builtin_interfaces::Duration,
        std_msgs::Header,
        std_msgs::ColorRGBA,
        geometry_msgs::Point,
        geometry_msgs::Vector3,
        geometry_msgs::Quaternion,
        geometry_msgs::Pose,
        geometry_msgs::PoseStamped,
        geometry_msgs::PoseWithCovariance,
        geometry_msgs::Twist,
        geometry_msgs::TwistStamped,
        geometry_msgs::TwistWithCovariance,
        geometry_msgs::Transform,
        geometry_msgs::TransformStamped,
        nav_msgs::Odometry,
        rosgraph_msgs::Clock,
        tf2_msgs::TFMessage,
        sensor_msgs::CompressedImage,
        visualization_msgs::UVCoordinate,
        visualization_msgs::MeshFile,
        visualization_msgs::Marker,
        visualization_msgs::MarkerArray,
        diagnostic_msgs::KeyValue,
        diagnostic_msgs::DiagnosticStatus,
        diagnostic_msgs::DiagnosticArray,
        people_msgs::Person,
        people_msgs::People,
        lifecycle_msgs::State,
        lifecycle_msgs::Transition,
        lifecycle_msgs::TransitionDescription,
        lifecycle_msgs::TransitionEvent,
        camrl_msgs::TrackedHuman,
        camrl_msgs::TrackedHumanArray,
    ]
}

fn vector_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/cdr")
}

#[test]
fn every_mirror_matches_the_rosbags_cdr_vectors() {
    let checks = all_checks();
    let mut seen = BTreeSet::new();
    for entry in std::fs::read_dir(vector_dir()).expect("tests/data/cdr") {
        let path = entry.expect("dir entry").path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let text = std::fs::read_to_string(&path).expect("read vector");
        let doc: Value = serde_json::from_str(&text).expect("vector JSON");
        let type_name = doc["type"].as_str().expect("type").to_string();
        let (_, check) = checks
            .iter()
            .find(|(t, _)| *t == type_name)
            .unwrap_or_else(|| panic!("{}: no mirror for {type_name}", path.display()));
        check(&doc);
        seen.insert(type_name);
    }
    let mirrored: BTreeSet<String> = checks.iter().map(|(t, _)| t.clone()).collect();
    assert_eq!(
        seen, mirrored,
        "every mirror needs a vector file, and vice versa"
    );
}

#[test]
fn every_standard_mirror_has_a_generated_definition_and_hash() {
    for (type_name, _) in all_checks() {
        assert!(
            own_text(&type_name).is_some_and(|t| !t.is_empty()),
            "{type_name}: no .msg text"
        );
        assert!(
            definitions::TYPE_HASHES
                .iter()
                .any(|(t, _)| *t == type_name),
            "{type_name}: no hash"
        );
    }
}

#[test]
fn dependencies_are_qualified_and_deduplicated() {
    let text = "# c\nstd_msgs/Header header\nTrackedHuman[] a\ngeometry_msgs/msg/Point[3] p\n\
                string<=5 s\nbyte OK=0\nTrackedHuman b\n";
    assert_eq!(
        dependencies("camrl_msgs", text),
        [
            "std_msgs/msg/Header",
            "camrl_msgs/msg/TrackedHuman",
            "geometry_msgs/msg/Point"
        ]
    );
}

#[test]
fn type_names_have_the_ros_and_dds_forms() {
    use geometry_msgs::Twist;
    assert_eq!(Twist::type_name(), "geometry_msgs/msg/Twist");
    assert_eq!(Twist::dds_type_name(), "geometry_msgs::msg::dds_::Twist_");
    assert_eq!(
        Twist::message_type_name().dds_msg_type(),
        "geometry_msgs::msg::dds_::Twist_"
    );
}

#[test]
fn decoding_rejects_short_input_and_other_encapsulations() {
    use geometry_msgs::Point;
    assert!(matches!(
        from_cdr::<Point>(&[0, 1]),
        Err(MsgError::MissingHeader { len: 2 })
    ));
    assert!(matches!(
        from_cdr::<Point>(&[0, 3, 0, 0]),
        Err(MsgError::UnsupportedEncapsulation { header: [0, 3] })
    ));
    assert!(matches!(
        from_cdr::<Point>(&[0, 1, 0, 0, 1, 2]),
        Err(MsgError::Decode { len: 6, .. })
    ));
}

#[test]
fn big_endian_cdr_decodes_too() {
    let mut bytes = vec![0x00, 0x00, 0x00, 0x00];
    for v in [1.5f64, -2.0, 0.25] {
        bytes.extend_from_slice(&v.to_be_bytes());
    }
    let p: geometry_msgs::Point = from_cdr(&bytes).expect("BE point");
    assert_eq!(p, geometry_msgs::Point::new(1.5, -2.0, 0.25));
}
