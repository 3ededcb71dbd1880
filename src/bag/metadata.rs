//! The rosbag2 bag metadata (`metadata.yaml`, version 9 as Jazzy writes it) and the QoS
//! profile dictionaries that rosbag2 stores per topic.
//!
//! Owns the serde structs, their YAML text and the mapping from a `ros2-client`
//! [`QosProfile`] to rosbag2's QoS dictionary. Reading is lenient (older versions, a QoS
//! given as a YAML string, missing optional keys); writing produces exactly the Jazzy
//! layout:
//!
//! ```yaml
//! rosbag2_bagfile_information:
//!   version: 9
//!   storage_identifier: mcap
//!   duration: {nanoseconds: …}
//!   starting_time: {nanoseconds_since_epoch: …}
//!   message_count: …
//!   topics_with_message_count: [{topic_metadata: {name, type, serialization_format,
//!     offered_qos_profiles: [QoS dicts], type_description_hash}, message_count}]
//!   compression_format: ""
//!   compression_mode: ""
//!   relative_file_paths: [<bag>_0.mcap]
//!   files: [{path, starting_time, duration, message_count}]
//!   custom_data: {…} or ~
//!   ros_distro: jazzy
//! ```

use std::collections::BTreeMap;

use ros2_client::qos::{Durability, History, Liveliness, QosProfile, Reliability};
use serde::{Deserialize, Serialize};

/// The metadata file name inside a bag directory.
pub const METADATA_FILE: &str = "metadata.yaml";
/// The rosbag2 metadata version written (Jazzy's).
pub const METADATA_VERSION: u32 = 9;

/// `metadata.yaml`'s single top-level key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct MetadataFile {
    pub(crate) rosbag2_bagfile_information: BagMetadata,
}

/// `rosbag2_bagfile_information`: what a bag holds, as `ros2 bag info` shows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BagMetadata {
    /// Metadata format version (9 = Jazzy).
    pub version: u32,
    /// Storage plugin, `mcap` or `sqlite3`.
    pub storage_identifier: String,
    /// Time from the first to the last message.
    pub duration: Nanoseconds,
    /// Log time of the first message.
    pub starting_time: NanosecondsSinceEpoch,
    /// Number of messages in all files.
    pub message_count: u64,
    /// Every topic with its message count.
    pub topics_with_message_count: Vec<TopicWithMessageCount>,
    /// `""` (no rosbag2-level compression) or `zstd`.
    #[serde(default)]
    pub compression_format: String,
    /// `""`, `file` or `message`.
    #[serde(default)]
    pub compression_mode: String,
    /// Storage files, relative to the bag directory.
    pub relative_file_paths: Vec<String>,
    /// Per-file statistics (version ≥ 5).
    #[serde(default)]
    pub files: Vec<FileInformation>,
    /// Free-form key/value pairs (version ≥ 6); `~` when empty.
    #[serde(default)]
    pub custom_data: Option<BTreeMap<String, String>>,
    /// ROS distribution that wrote the bag (version ≥ 8).
    #[serde(default)]
    pub ros_distro: String,
}

/// A duration in nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Nanoseconds {
    /// The duration, ns.
    pub nanoseconds: u64,
}

/// A point in time, nanoseconds since the epoch of the bag's clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct NanosecondsSinceEpoch {
    /// The time, ns.
    pub nanoseconds_since_epoch: u64,
}

/// One topic and how many messages it has.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicWithMessageCount {
    /// The topic.
    pub topic_metadata: TopicMetadata,
    /// Its number of messages.
    pub message_count: u64,
}

/// What rosbag2 knows of a topic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicMetadata {
    /// Fully qualified name, e.g. `/cmd_vel`.
    pub name: String,
    /// ROS type, `pkg/msg/Type`.
    #[serde(rename = "type")]
    pub type_name: String,
    /// Message serialization, `cdr`.
    pub serialization_format: String,
    /// QoS of the publishers: a list of dictionaries (version 9) or a YAML string (older).
    #[serde(default)]
    pub offered_qos_profiles: serde_yaml_ng::Value,
    /// RIHS01 type hash (version ≥ 7; may be empty).
    #[serde(default)]
    pub type_description_hash: String,
}

/// Statistics of one storage file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileInformation {
    /// File name, relative to the bag directory.
    pub path: String,
    /// Log time of its first message.
    pub starting_time: NanosecondsSinceEpoch,
    /// Time from its first to its last message.
    pub duration: Nanoseconds,
    /// Its number of messages.
    pub message_count: u64,
}

/// A QoS time (`{sec, nsec}`), as rosbag2 writes deadlines and lifespans.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosTime {
    /// Seconds.
    pub sec: i64,
    /// Nanoseconds.
    pub nsec: i64,
}

impl QosTime {
    /// `RMW_DURATION_INFINITE` of Jazzy (`{9223372036, 854775807}`): no deadline, no expiry.
    pub const INFINITE: QosTime = QosTime {
        sec: 9_223_372_036,
        nsec: 854_775_807,
    };

    fn from_duration(d: Option<std::time::Duration>) -> Self {
        match d {
            None => Self::INFINITE,
            Some(d) => QosTime {
                sec: i64::try_from(d.as_secs()).unwrap_or(i64::MAX),
                nsec: i64::from(d.subsec_nanos()),
            },
        }
    }
}

/// One offered QoS profile as rosbag2 (version 9) writes it, names in lower snake case.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosDict {
    /// `keep_last`, `keep_all`, `system_default` or `unknown`.
    pub history: String,
    /// History depth (keep-last), 0 otherwise.
    pub depth: u64,
    /// `reliable` or `best_effort`.
    pub reliability: String,
    /// `volatile` or `transient_local`.
    pub durability: String,
    /// Deadline.
    pub deadline: QosTime,
    /// Lifespan.
    pub lifespan: QosTime,
    /// `automatic` or `manual_by_topic`.
    pub liveliness: String,
    /// Liveliness lease duration.
    pub liveliness_lease_duration: QosTime,
    /// Whether ROS name mangling is off.
    pub avoid_ros_namespace_conventions: bool,
}

impl QosDict {
    /// The rosbag2 dictionary of a `ros2-client` profile (e.g. a [`crate::ros::qos`] preset).
    pub fn from_profile(q: &QosProfile) -> Self {
        let (history, depth) = match q.history {
            History::KeepLast { depth } => ("keep_last", depth as u64),
            History::KeepAll => ("keep_all", 0),
        };
        let reliability = match q.reliability {
            Reliability::Reliable { .. } => "reliable",
            Reliability::BestEffort => "best_effort",
        };
        let durability = match q.durability {
            Durability::Volatile => "volatile",
            Durability::TransientLocal => "transient_local",
        };
        let liveliness = match q.liveliness {
            Liveliness::Automatic => "automatic",
            Liveliness::ManualByTopic => "manual_by_topic",
        };
        QosDict {
            history: history.into(),
            depth,
            reliability: reliability.into(),
            durability: durability.into(),
            deadline: QosTime::from_duration(q.deadline),
            lifespan: QosTime::from_duration(q.lifespan),
            liveliness: liveliness.into(),
            liveliness_lease_duration: QosTime::from_duration(q.liveliness_lease),
            avoid_ros_namespace_conventions: false,
        }
    }
}

/// The YAML text of a list of QoS dictionaries, as the MCAP channel metadata
/// `offered_qos_profiles` holds it (empty list: empty string).
pub fn qos_yaml(profiles: &[QosDict]) -> String {
    if profiles.is_empty() {
        return String::new();
    }
    // Serializing plain structs of strings, integers and bools cannot fail.
    serde_yaml_ng::to_string(profiles)
        .map(|s| s.trim_end().to_string())
        .unwrap_or_default()
}

impl BagMetadata {
    /// The `metadata.yaml` text.
    pub fn to_yaml(&self) -> String {
        let file = MetadataFile {
            rosbag2_bagfile_information: self.clone(),
        };
        // Only strings, integers, maps and sequences: serialization cannot fail.
        serde_yaml_ng::to_string(&file).unwrap_or_default()
    }

    /// Parses a `metadata.yaml` text.
    pub fn from_yaml(text: &str) -> Result<Self, String> {
        serde_yaml_ng::from_str::<MetadataFile>(text)
            .map(|f| f.rosbag2_bagfile_information)
            .map_err(|e| e.to_string())
    }

    /// The message count of `topic` (0 when absent).
    pub fn topic_count(&self, topic: &str) -> u64 {
        self.topics_with_message_count
            .iter()
            .filter(|t| t.topic_metadata.name == topic)
            .map(|t| t.message_count)
            .sum()
    }

    /// A `custom_data` value.
    pub fn custom(&self, key: &str) -> Option<&str> {
        self.custom_data.as_ref()?.get(key).map(String::as_str)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn qos_of_a_best_effort_preset_is_rosbag2_v9_layout() {
        let q = QosDict::from_profile(&crate::ros::qos::SENSOR_DATA);
        assert_eq!(
            (q.history.as_str(), q.depth, q.reliability.as_str()),
            ("keep_last", 5, "best_effort")
        );
        assert_eq!(q.deadline, QosTime::INFINITE);
        let text = qos_yaml(&[q]);
        assert!(text.starts_with("- history: keep_last\n  depth: 5\n  reliability: best_effort\n"));
        assert!(text.contains("  deadline:\n    sec: 9223372036\n    nsec: 854775807\n"));
        assert_eq!(qos_yaml(&[]), "");
    }

    #[test]
    fn rosbag2_metadata_text_parses_including_a_qos_string() {
        let text = r#"
rosbag2_bagfile_information:
  version: 5
  storage_identifier: sqlite3
  duration:
    nanoseconds: 10
  starting_time:
    nanoseconds_since_epoch: 7
  message_count: 3
  topics_with_message_count:
    - topic_metadata:
        name: /chatter
        type: std_msgs/msg/String
        serialization_format: cdr
        offered_qos_profiles: "- history: 3\n  depth: 0\n"
      message_count: 3
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - bag_0.db3
"#;
        let m = BagMetadata::from_yaml(text).unwrap();
        assert_eq!(m.version, 5);
        assert_eq!(m.topic_count("/chatter"), 3);
        assert_eq!(m.custom_data, None);
        assert!(m.files.is_empty());
        assert!(BagMetadata::from_yaml("rosbag2_bagfile_information: 3").is_err());
    }
}
