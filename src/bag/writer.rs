//! [`BagWriter`]: writes a rosbag2 bag directory (Jazzy layout: one MCAP file plus
//! `metadata.yaml`) that `ros2 bag info/play`, rosbags and Foxglove read.
//!
//! What goes into the MCAP file (DESIGN §7):
//! 1. header: profile `ros2`, library `camrl <version> (mcap-rust)`;
//! 2. one schema per message type: name `pkg/msg/Type`, encoding `ros2msg`, data = the `.msg`
//!    text with every dependency after a line of 80 `=` and `MSG: pkg/Type`
//!    ([`RosMessage::definition`]);
//! 3. one channel per topic: message encoding `cdr`, metadata `offered_qos_profiles` (YAML
//!    list of QoS dictionaries, [`qos_yaml`]) and `topic_type_hash` (RIHS01) as rosbag2's
//!    MCAP plugin writes them;
//! 4. messages: the 4-byte encapsulation header `00 01 00 00` + little-endian CDR, log and
//!    publish time in nanoseconds, a per-channel sequence number;
//! 5. at [`BagWriter::finish`]: a metadata record `rosbag2` (`serialized_metadata`,
//!    `ROS_DISTRO`), the summary section, and `metadata.yaml` beside the file (written to a
//!    temporary name, then renamed, so a bag directory with a `metadata.yaml` is complete).

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use ros2_client::qos::QosProfile;

use super::metadata::{
    qos_yaml, BagMetadata, FileInformation, Nanoseconds, NanosecondsSinceEpoch, QosDict,
    TopicMetadata, TopicWithMessageCount, METADATA_FILE, METADATA_VERSION,
};
use super::BagError;
use crate::ros::{to_cdr, validate_full_topic_name, RosMessage};

/// Chunk compression of the MCAP file (inside the storage; `metadata.yaml` still says no
/// rosbag2-level compression, as for Jazzy's own `zstd_fast` storage preset).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChunkCompression {
    /// Uncompressed chunks (default): every reader opens them, and small bags diff well.
    #[default]
    None,
    /// Zstandard chunks.
    Zstd,
    /// LZ4 chunks.
    Lz4,
}

/// How a bag is written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriterOptions {
    /// Chunk compression (default: [`ChunkCompression::None`]).
    pub compression: ChunkCompression,
    /// Target uncompressed chunk size, bytes (default: `786_432` = rosbag2's 768 KiB).
    pub chunk_size: u64,
    /// `ros_distro` of the metadata (default: `jazzy`).
    pub ros_distro: String,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            compression: ChunkCompression::None,
            chunk_size: 786_432,
            ros_distro: "jazzy".into(),
        }
    }
}

/// A topic added to a [`BagWriter`]; pass it to [`BagWriter::write`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicHandle(usize);

#[derive(Debug)]
struct WriterTopic {
    name: String,
    type_name: String,
    qos: Vec<QosDict>,
    hash: String,
    channel_id: u16,
    count: u64,
}

/// Writes one rosbag2 MCAP bag directory. Create, add topics, write messages in any order
/// (readers sort by log time), then [`BagWriter::finish`]; a writer dropped without
/// `finish` leaves a readable `.mcap` but no `metadata.yaml`.
///
/// ```
/// use camrl::bag::{BagReader, BagWriter, WriterOptions};
/// use camrl::ros::msgs::geometry_msgs::Twist;
/// use camrl::ros::qos;
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let dir = std::env::temp_dir().join(format!("camrl_doc_bag_{}", std::process::id()));
/// # let _ = std::fs::remove_dir_all(&dir);
/// let mut bag = BagWriter::create(&dir, &WriterOptions::default())?;
/// let cmd = bag.add_topic::<Twist>("/cmd_vel", &qos::COMMAND)?;
/// bag.write(cmd, 250_000_000, &Twist::default())?;
/// let meta = bag.finish()?;
/// assert_eq!(meta.message_count, 1);
/// let reader = BagReader::open(&dir)?;
/// assert_eq!(reader.messages(&["/cmd_vel"])?.len(), 1);
/// # std::fs::remove_dir_all(&dir)?;
/// # Ok(()) }
/// ```
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    mcap_path: PathBuf,
    mcap: mcap::Writer<BufWriter<File>>,
    topics: Vec<WriterTopic>,
    schemas: HashMap<String, u16>,
    /// (first, last) log time, ns.
    bounds: Option<(u64, u64)>,
    message_count: u64,
    custom_data: BTreeMap<String, String>,
    ros_distro: String,
}

impl std::fmt::Debug for BagWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BagWriter")
            .field("mcap_path", &self.mcap_path)
            .field("topics", &self.topics)
            .field("message_count", &self.message_count)
            .finish_non_exhaustive()
    }
}

fn mcap_error(path: &Path, e: mcap::McapError) -> BagError {
    BagError::Write {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

impl BagWriter {
    /// Creates the bag directory `dir` (its parent must exist) and `<name>_0.mcap` in it, as
    /// `ros2 bag record -o dir` does. Fails if `dir` exists: a bag is never overwritten.
    pub fn create(dir: impl AsRef<Path>, options: &WriterOptions) -> Result<Self, BagError> {
        let dir = dir.as_ref().to_path_buf();
        if dir.exists() {
            return Err(BagError::AlreadyExists { path: dir });
        }
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| !n.is_empty() && n != "..")
            .ok_or_else(|| BagError::Write {
                path: dir.clone(),
                reason: "a bag directory needs a name".into(),
            })?;
        std::fs::create_dir(&dir).map_err(|source| BagError::Io {
            path: dir.clone(),
            source,
        })?;
        let file_name = format!("{name}_0.mcap");
        let mcap_path = dir.join(&file_name);
        let file = File::create(&mcap_path).map_err(|source| BagError::Io {
            path: mcap_path.clone(),
            source,
        })?;
        let compression = match options.compression {
            ChunkCompression::None => None,
            ChunkCompression::Zstd => Some(mcap::Compression::Zstd),
            ChunkCompression::Lz4 => Some(mcap::Compression::Lz4),
        };
        let mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!("camrl {} (mcap-rust)", env!("CARGO_PKG_VERSION")))
            .compression(compression)
            .chunk_size(Some(options.chunk_size.max(1)))
            .create(BufWriter::new(file))
            .map_err(|e| mcap_error(&mcap_path, e))?;
        Ok(BagWriter {
            dir,
            file_name,
            mcap_path,
            mcap,
            topics: Vec::new(),
            schemas: HashMap::new(),
            bounds: None,
            message_count: 0,
            custom_data: BTreeMap::new(),
            ros_distro: options.ros_distro.clone(),
        })
    }

    /// The bag directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Adds topic `name` (fully qualified, e.g. `/cmd_vel`) of type `T`, offered with `qos`.
    pub fn add_topic<T: RosMessage>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<TopicHandle, BagError> {
        self.add_topic_with::<T>(name, vec![QosDict::from_profile(qos)])
    }

    /// [`BagWriter::add_topic`] with explicit rosbag2 QoS dictionaries (may be empty).
    pub fn add_topic_with<T: RosMessage>(
        &mut self,
        name: &str,
        qos: Vec<QosDict>,
    ) -> Result<TopicHandle, BagError> {
        validate_full_topic_name(name).map_err(|e| BagError::BadTopicName {
            topic: name.to_string(),
            reason: e.to_string(),
        })?;
        if self.topics.iter().any(|t| t.name == name) {
            return Err(BagError::DuplicateTopic {
                topic: name.to_string(),
            });
        }
        let type_name = T::type_name();
        let schema_id = match self.schemas.get(&type_name) {
            Some(&id) => id,
            None => {
                let id = self
                    .mcap
                    .add_schema(&type_name, "ros2msg", T::definition().as_bytes())
                    .map_err(|e| mcap_error(&self.mcap_path, e))?;
                self.schemas.insert(type_name.clone(), id);
                id
            }
        };
        let hash = T::type_hash().unwrap_or_default().to_string();
        let mut metadata = BTreeMap::from([("offered_qos_profiles".to_string(), qos_yaml(&qos))]);
        if !hash.is_empty() {
            metadata.insert("topic_type_hash".into(), hash.clone());
        }
        let channel_id = self
            .mcap
            .add_channel(schema_id, name, "cdr", &metadata)
            .map_err(|e| mcap_error(&self.mcap_path, e))?;
        self.topics.push(WriterTopic {
            name: name.to_string(),
            type_name,
            qos,
            hash,
            channel_id,
            count: 0,
        });
        Ok(TopicHandle(self.topics.len() - 1))
    }

    /// Writes `msg` on `topic` with log and publish time `time_ns` (ns since the epoch of
    /// the recording clock: simulated time for simulated bags).
    pub fn write<T: RosMessage>(
        &mut self,
        topic: TopicHandle,
        time_ns: u64,
        msg: &T,
    ) -> Result<(), BagError> {
        let entry = self.topic(topic)?;
        if entry.type_name != T::type_name() {
            return Err(BagError::TypeMismatch {
                topic: entry.name.clone(),
                expected: entry.type_name.clone(),
                actual: T::type_name(),
            });
        }
        let data = to_cdr(msg).map_err(|source| BagError::Encode {
            topic: entry.name.clone(),
            source: Box::new(source),
        })?;
        self.write_cdr(topic, time_ns, time_ns, &data)
    }

    /// Writes already-encoded CDR bytes (encapsulation header included) on `topic`.
    pub fn write_cdr(
        &mut self,
        topic: TopicHandle,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &[u8],
    ) -> Result<(), BagError> {
        let (channel_id, sequence) = {
            let entry = self.topic_mut(topic)?;
            entry.count += 1;
            // MCAP sequence numbers are 32-bit and may wrap.
            (entry.channel_id, entry.count as u32)
        };
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        self.mcap
            .write_to_known_channel(&header, data)
            .map_err(|e| mcap_error(&self.mcap_path, e))?;
        self.message_count += 1;
        self.bounds = Some(match self.bounds {
            None => (log_time_ns, log_time_ns),
            Some((a, b)) => (a.min(log_time_ns), b.max(log_time_ns)),
        });
        Ok(())
    }

    /// Sets a `custom_data` entry of the metadata (e.g. `camrl.scenario`).
    pub fn set_custom_data(&mut self, key: impl Into<String>, value: impl Into<String>) {
        self.custom_data.insert(key.into(), value.into());
    }

    fn topic(&self, topic: TopicHandle) -> Result<&WriterTopic, BagError> {
        self.topics
            .get(topic.0)
            .ok_or(BagError::UnknownHandle { index: topic.0 })
    }

    fn topic_mut(&mut self, topic: TopicHandle) -> Result<&mut WriterTopic, BagError> {
        self.topics
            .get_mut(topic.0)
            .ok_or(BagError::UnknownHandle { index: topic.0 })
    }

    /// The metadata of what has been written so far.
    pub fn metadata(&self) -> BagMetadata {
        let (start, end) = self.bounds.unwrap_or((0, 0));
        let starting_time = NanosecondsSinceEpoch {
            nanoseconds_since_epoch: start,
        };
        let duration = Nanoseconds {
            nanoseconds: end - start,
        };
        let topics = self
            .topics
            .iter()
            .map(|t| TopicWithMessageCount {
                topic_metadata: TopicMetadata {
                    name: t.name.clone(),
                    type_name: t.type_name.clone(),
                    serialization_format: "cdr".into(),
                    // Serializing plain structs cannot fail.
                    offered_qos_profiles: serde_yaml_ng::to_value(&t.qos).unwrap_or_default(),
                    type_description_hash: t.hash.clone(),
                },
                message_count: t.count,
            })
            .collect();
        BagMetadata {
            version: METADATA_VERSION,
            storage_identifier: "mcap".into(),
            duration,
            starting_time,
            message_count: self.message_count,
            topics_with_message_count: topics,
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec![self.file_name.clone()],
            files: vec![FileInformation {
                path: self.file_name.clone(),
                starting_time,
                duration,
                message_count: self.message_count,
            }],
            custom_data: (!self.custom_data.is_empty()).then(|| self.custom_data.clone()),
            ros_distro: self.ros_distro.clone(),
        }
    }

    /// Completes the MCAP file (metadata record, summary, footer) and writes
    /// `metadata.yaml`; returns the metadata.
    pub fn finish(self) -> Result<BagMetadata, BagError> {
        let meta = self.metadata();
        let yaml = meta.to_yaml();
        let inner = yaml
            .strip_prefix("rosbag2_bagfile_information:\n")
            .map(unindent)
            .unwrap_or_else(|| yaml.clone());
        let record = mcap::records::Metadata {
            name: "rosbag2".into(),
            metadata: BTreeMap::from([
                ("ROS_DISTRO".to_string(), self.ros_distro.clone()),
                ("serialized_metadata".to_string(), inner),
            ]),
        };
        let BagWriter {
            dir,
            mcap_path,
            mut mcap,
            ..
        } = self;
        mcap.write_metadata(&record)
            .map_err(|e| mcap_error(&mcap_path, e))?;
        mcap.finish().map_err(|e| mcap_error(&mcap_path, e))?;
        // NOTE: flush and sync here: a drop would swallow a late write error.
        let file = mcap
            .into_inner()
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|f| f.sync_all().map(|()| f));
        drop(file.map_err(|source| BagError::Io {
            path: mcap_path.clone(),
            source,
        })?);
        let path = dir.join(METADATA_FILE);
        let tmp = dir.join(format!("{METADATA_FILE}.tmp"));
        std::fs::write(&tmp, yaml).map_err(|source| BagError::Io {
            path: tmp.clone(),
            source,
        })?;
        std::fs::rename(&tmp, &path).map_err(|source| BagError::Io { path, source })?;
        Ok(meta)
    }
}

/// Removes two spaces of indentation from every line (the body of the top-level key).
fn unindent(text: &str) -> String {
    text.lines()
        .map(|l| l.strip_prefix("  ").unwrap_or(l))
        .collect::<Vec<_>>()
        .join("\n")
}
