//! [`BagReader`]: reads rosbag2 bags (camrl's and `ros2 bag record`'s; MCAP or sqlite3
//! storage, optionally zstd-compressed by rosbag2) and hands out their messages in log-time
//! order, decoded into the typed mirrors by schema name.
//!
//! How a bag is opened ([`BagReader::open_with`]):
//! 1. the storage files and how each is stored (`layout.rs`): a directory with
//!    `metadata.yaml` → its `relative_file_paths`, storage plugin and compression; without
//!    → every `*.mcap` / `*.db3` (`.zstd`: file-compressed) in it, by name; a file → that
//!    file; another plugin, compression format or mode is [`BagError::Unsupported`];
//! 2. a file-compressed file is decompressed first (`decompress.rs`: bounded, streamed, into
//!    a temporary file);
//! 3. an MCAP file is read record by record from its start, one record in memory at a time
//!    (`scan.rs`; the summary section
//!    is not needed, so bags without one still read): every record's bounds are checked
//!    against the file length before it is parsed (a truncated file is a
//!    [`BagError::Truncated`] naming the offset), chunks are decompressed and CRC-checked by
//!    the `mcap` crate, schemas and channels are linked, messages stored with their location;
//!    a sqlite3 file is read by two queries (`sqlite.rs`: layout checked, topics, messages
//!    in timestamp order), messages located by row id; per-message zstd data is
//!    decompressed as it is read;
//! 4. the messages of all files are sorted by log time (stable: equal times keep file order).
//!
//! Robustness: nothing in a corrupt file can panic the caller. Bounds are checked first, an
//! implausible chunk size or decompressed size is rejected before anything is allocated for
//! it, SQLite checks its own file format, and a panic inside a third-party parser is caught
//! and reported as [`BagError::Corrupt`].
//!
//! Memory: files are streamed (MCAP record by record, sqlite3 row by row), but every message is
//! kept as bytes, decoded lazily ([`MessageView`] borrows the reader): about the size of the
//! bag's uncompressed messages, since a replay sorts them by log time across files before it
//! starts. An hours-long bag would need an owning message iterator over the summary's chunk
//! indexes instead (not done).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::decode::BagMessage;
use super::layout::{bag_files, Compression, Storage, StorageFile};
use super::metadata::BagMetadata;
use super::scan::{ChannelInfo, Scan, StoredMessage};
use super::{decompress, sqlite, BagError, MessageLocation};
use crate::ros::{from_cdr, RosMessage};

/// How strictly a bag is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReadOptions {
    /// Keep the messages before the damage when a file is truncated (a recording that was
    /// killed), instead of failing (default: `false`). Other corruption always fails.
    pub allow_truncated: bool,
}

/// A topic of a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// Fully qualified name.
    pub name: String,
    /// ROS type (`pkg/msg/Type`, the schema name; empty without schema).
    pub type_name: String,
    /// Message encoding (`cdr`).
    pub encoding: String,
    /// Messages read.
    pub message_count: u64,
    /// The channel's `offered_qos_profiles` YAML.
    pub offered_qos_profiles: String,
    /// The channel's `topic_type_hash` (RIHS01), else `metadata.yaml`'s for the topic; empty
    /// when neither has one.
    pub type_hash: String,
}

/// Where and why a truncated file stopped being read ([`ReadOptions::allow_truncated`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Truncation {
    /// The file.
    pub file: PathBuf,
    /// The offset of the incomplete record, bytes.
    pub offset: u64,
}

/// An opened bag: topics, metadata and every message, in log-time order.
#[derive(Debug)]
pub struct BagReader {
    path: PathBuf,
    metadata: Option<BagMetadata>,
    files: Vec<PathBuf>,
    channels: Vec<ChannelInfo>,
    messages: Vec<StoredMessage>,
    truncations: Vec<Truncation>,
}

/// One message of a [`BagReader`], not yet decoded.
#[derive(Debug, Clone, Copy)]
pub struct MessageView<'a> {
    reader: &'a BagReader,
    msg: &'a StoredMessage,
}

impl<'a> MessageView<'a> {
    fn channel(&self) -> &'a ChannelInfo {
        // INVARIANT: `channel` indexes `reader.channels` (both built together by the scan).
        &self.reader.channels[self.msg.channel]
    }

    /// The topic.
    pub fn topic(&self) -> &'a str {
        &self.channel().topic
    }

    /// The ROS type (schema name).
    pub fn type_name(&self) -> &'a str {
        &self.channel().type_name
    }

    /// Log (receive) time, ns.
    pub fn log_time(&self) -> u64 {
        self.msg.log_time
    }

    /// Log time, s.
    pub fn log_time_secs(&self) -> f64 {
        self.msg.log_time as f64 * 1e-9
    }

    /// Publish time, ns.
    pub fn publish_time(&self) -> u64 {
        self.msg.publish_time
    }

    /// The channel's sequence number of the message.
    pub fn sequence(&self) -> u32 {
        self.msg.sequence
    }

    /// The serialized message (CDR with its encapsulation header).
    pub fn data(&self) -> &'a [u8] {
        &self.msg.data
    }

    /// Where the message is stored.
    pub fn location(&self) -> MessageLocation {
        MessageLocation {
            file: self
                .reader
                .files
                .get(self.msg.file)
                .cloned()
                .unwrap_or_default(),
            offset: self.msg.offset,
            chunk_record: self.msg.chunk_record,
            row: self.msg.row,
        }
    }

    fn check_cdr(&self) -> Result<(), BagError> {
        let encoding = &self.channel().encoding;
        if encoding == "cdr" {
            Ok(())
        } else {
            Err(BagError::Encoding {
                path: self.reader.path.clone(),
                topic: self.topic().to_string(),
                encoding: encoding.clone(),
            })
        }
    }

    fn decode_error(&self, source: crate::ros::MsgError) -> BagError {
        BagError::Decode {
            topic: self.topic().to_string(),
            location: self.location(),
            log_time: self.log_time(),
            source: Box::new(source),
        }
    }

    /// Decodes the message by its schema name into a [`BagMessage`].
    pub fn decode(&self) -> Result<BagMessage, BagError> {
        self.check_cdr()?;
        match BagMessage::decode(self.type_name(), self.data()) {
            Some(result) => result.map_err(|e| self.decode_error(e)),
            None => Err(BagError::UnknownType {
                path: self.reader.path.clone(),
                topic: self.topic().to_string(),
                type_name: self.type_name().to_string(),
            }),
        }
    }

    /// Decodes the message as `T`, which must be the channel's type.
    pub fn decode_as<T: RosMessage>(&self) -> Result<T, BagError> {
        self.check_cdr()?;
        if self.type_name() != T::type_name() {
            return Err(BagError::TypeMismatch {
                topic: self.topic().to_string(),
                expected: T::type_name(),
                actual: self.type_name().to_string(),
            });
        }
        from_cdr::<T>(self.data()).map_err(|e| self.decode_error(e))
    }
}

impl BagReader {
    /// Opens a bag directory or `.mcap` file strictly ([`ReadOptions::default`]).
    pub fn open(path: impl AsRef<Path>) -> Result<Self, BagError> {
        Self::open_with(path, &ReadOptions::default())
    }

    /// Opens a bag directory or `.mcap` file (see the module docs).
    pub fn open_with(path: impl AsRef<Path>, options: &ReadOptions) -> Result<Self, BagError> {
        let path = path.as_ref().to_path_buf();
        let (metadata, files) = bag_files(&path)?;
        let mut scan = Scan::default();
        for (index, file) in files.iter().enumerate() {
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                read_file(&mut scan, file, index)
            }))
            .unwrap_or_else(|panic| {
                let reason = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown".into());
                Err(BagError::Corrupt {
                    path: file.path.clone(),
                    offset: 0,
                    reason: format!("the {:?} reader panicked: {reason}", file.storage),
                })
            });
            match result {
                Ok(()) => {}
                Err(BagError::Truncated { path, offset, .. }) if options.allow_truncated => {
                    log::warn!(
                        "{}: truncated at byte {offset}; keeping the messages before it",
                        path.display()
                    );
                    scan.truncations.push(Truncation { file: path, offset });
                }
                Err(e) => return Err(e),
            }
        }
        scan.messages.sort_by_key(|m| m.log_time);
        Ok(BagReader {
            path,
            metadata,
            files: files.into_iter().map(|f| f.path).collect(),
            channels: scan.channels,
            messages: scan.messages,
            truncations: scan.truncations,
        })
    }

    /// The path opened.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `metadata.yaml`, when the bag has one.
    pub fn metadata(&self) -> Option<&BagMetadata> {
        self.metadata.as_ref()
    }

    /// The storage files read, in order.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// Files that ended early ([`ReadOptions::allow_truncated`]).
    pub fn truncations(&self) -> &[Truncation] {
        &self.truncations
    }

    /// Every topic with its message count, by name. A topic recorded on several channels
    /// (e.g. two QoS) is listed once, with the first channel's type and QoS.
    pub fn topics(&self) -> Vec<TopicInfo> {
        let mut counts = vec![0u64; self.channels.len()];
        for m in &self.messages {
            if let Some(c) = counts.get_mut(m.channel) {
                *c += 1;
            }
        }
        let mut topics: BTreeMap<&str, TopicInfo> = BTreeMap::new();
        for (c, count) in self.channels.iter().zip(counts) {
            let entry = topics.entry(&c.topic).or_insert_with(|| TopicInfo {
                name: c.topic.clone(),
                type_name: c.type_name.clone(),
                encoding: c.encoding.clone(),
                message_count: 0,
                offered_qos_profiles: meta(c, "offered_qos_profiles"),
                type_hash: self.type_hash(c),
            });
            entry.message_count += count;
        }
        topics.into_values().collect()
    }

    /// A channel's RIHS01 type hash: its own `topic_type_hash`, or else the one
    /// `metadata.yaml` lists for its topic (rosbags' MCAP writer puts it only there).
    fn type_hash(&self, c: &ChannelInfo) -> String {
        let own = meta(c, "topic_type_hash");
        if !own.is_empty() {
            return own;
        }
        self.metadata
            .iter()
            .flat_map(|m| &m.topics_with_message_count)
            .find(|t| t.topic_metadata.name == c.topic)
            .map(|t| t.topic_metadata.type_description_hash.clone())
            .unwrap_or_default()
    }

    /// The topic `name`, if the bag has it.
    pub fn topic(&self, name: &str) -> Option<TopicInfo> {
        self.topics().into_iter().find(|t| t.name == name)
    }

    /// Number of messages read.
    pub fn message_count(&self) -> usize {
        self.messages.len()
    }

    /// Every message, in log-time order.
    pub fn all_messages(&self) -> impl Iterator<Item = MessageView<'_>> + '_ {
        self.messages
            .iter()
            .map(move |msg| MessageView { reader: self, msg })
    }

    /// The messages of `topics`, in log-time order; a topic missing from the bag is
    /// [`BagError::MissingTopic`].
    pub fn messages(&self, topics: &[&str]) -> Result<Vec<MessageView<'_>>, BagError> {
        let mut wanted = vec![false; self.channels.len()];
        for topic in topics {
            let mut found = false;
            for (i, c) in self.channels.iter().enumerate() {
                if c.topic == *topic {
                    wanted[i] = true;
                    found = true;
                }
            }
            if !found {
                return Err(BagError::MissingTopic {
                    topic: topic.to_string(),
                    path: self.path.clone(),
                });
            }
        }
        Ok(self
            .all_messages()
            .filter(|m| wanted.get(m.msg.channel).copied().unwrap_or(false))
            .collect())
    }
}

fn meta(c: &ChannelInfo, key: &str) -> String {
    c.metadata.get(key).cloned().unwrap_or_default()
}

/// Reads one storage file into the scan (module docs, stages 2 and 3).
fn read_file(scan: &mut Scan, file: &StorageFile, index: usize) -> Result<(), BagError> {
    let path = &file.path;
    match (file.storage, file.compression) {
        (Storage::Sqlite3, Compression::File) => {
            let temp = decompress::file_to_temp(path)?;
            sqlite::read(scan, temp.path(), path, index, false)
        }
        (Storage::Sqlite3, c) => sqlite::read(scan, path, path, index, c == Compression::Message),
        (Storage::Mcap, c) => {
            // Streamed from the file (a file-compressed one from its decompressed temporary
            // copy), errors naming the bag's own file.
            let temp = if c == Compression::File {
                Some(decompress::file_to_temp(path)?)
            } else {
                None
            };
            let source = temp.as_ref().map_or(path.as_path(), |t| t.path());
            let io = |source| BagError::Io {
                path: path.clone(),
                source,
            };
            let f = std::fs::File::open(source).map_err(io)?;
            let len = f.metadata().map_err(io)?.len();
            let first = scan.messages.len();
            // A truncated file (kept with `allow_truncated`) still has its messages decompressed.
            let result = scan.stream(path, index, std::io::BufReader::new(f), len);
            if c == Compression::Message {
                for m in scan.messages.iter_mut().skip(first) {
                    m.data = decompress::message(&m.data).map_err(|reason| {
                        let at = MessageLocation {
                            file: path.clone(),
                            offset: m.offset,
                            chunk_record: m.chunk_record,
                            row: None,
                        };
                        BagError::Decompress {
                            path: path.clone(),
                            what: format!("zstd message at {at}"),
                            reason,
                        }
                    })?;
                }
            }
            result
        }
    }
}
