//! Layer `bag`: the rosbag2 (Jazzy) file format — writing MCAP bags, reading MCAP and
//! sqlite3 bags (rosbag2 zstd compression per file or per message included), and decoding
//! messages by schema name (DESIGN §1, §7).
//!
//! Owns: the bag directory format (`<name>_0.mcap` or `.db3` + `metadata.yaml`,
//! [`BagMetadata`]), the MCAP writer, the reader of both storage plugins, and decoding by
//! schema name ([`BagMessage`]). Does not own: message mirrors and CDR
//! ([`crate::ros::msgs`]), or what an application records or replays: the simulator's
//! episode recording and the live recorder are in [`crate::nodes::crowd_sim`], the replay
//! through the navigator in [`crate::nodes::nav`].
//!
//! Data flow:
//! 1. [`BagWriter`] creates a bag directory (MCAP storage only), takes topics
//!    ([`BagWriter::add_topic`]: type name, definition and offered QoS from the mirror) and
//!    messages stamped with log times, and writes `metadata.yaml` on [`BagWriter::finish`];
//! 2. [`BagReader`] opens a bag (ours, or one from `ros2 bag record` on a robot): `layout.rs`
//!    finds the storage files and how they are stored, `decompress.rs` undoes rosbag2's
//!    zstd compression, `scan.rs` walks an MCAP file and `sqlite.rs` queries a `.db3` file,
//!    both into one list of topics and messages; it hands out messages in log-time order
//!    ([`MessageView`]), decoded on demand. Storage plugins, compression formats or modes
//!    and sqlite3 layouts it does not know are [`BagError::Unsupported`], naming them.
//!
//! ```
//! use camrl::bag::{BagReader, BagWriter, WriterOptions};
//! use camrl::ros::msgs::geometry_msgs::{Twist, Vector3};
//! use camrl::ros::qos;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let dir = std::env::temp_dir().join(format!("camrl_doc_bag_{}", std::process::id()));
//! # let _ = std::fs::remove_dir_all(&dir);
//! let mut bag = BagWriter::create(&dir, &WriterOptions::default())?;
//! let cmd_vel = bag.add_topic::<Twist>("/cmd_vel", &qos::COMMAND)?;
//! let twist = Twist { linear: Vector3::new(0.5, 0.0, 0.0), angular: Vector3::default() };
//! bag.write(cmd_vel, 1_000_000_000, &twist)?;
//! bag.finish()?;
//! let bag = BagReader::open(&dir)?;
//! let msgs: Vec<Twist> = bag
//!     .messages(&["/cmd_vel"])?
//!     .iter()
//!     .map(|m| m.decode_as::<Twist>())
//!     .collect::<Result<_, _>>()?;
//! assert_eq!(msgs, [twist]);
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok(()) }
//! ```

mod decode;
mod decompress;
mod layout;
mod metadata;
mod reader;
mod scan;
mod sqlite;
mod writer;

use std::fmt;
use std::path::PathBuf;

pub use decode::{known_types, BagMessage};
pub use metadata::{
    qos_yaml, BagMetadata, FileInformation, Nanoseconds, NanosecondsSinceEpoch, QosDict, QosTime,
    TopicMetadata, TopicWithMessageCount, METADATA_FILE, METADATA_VERSION,
};
pub use reader::{BagReader, MessageView, ReadOptions, TopicInfo, Truncation};
pub use writer::{BagWriter, ChunkCompression, TopicHandle, WriterOptions};

/// Where a message is stored in a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MessageLocation {
    /// The storage file.
    pub file: PathBuf,
    /// Byte offset of the message record, or of the chunk that holds it (MCAP; 0 in sqlite3
    /// storage). In a file-compressed bag, the offset in the decompressed file.
    pub offset: u64,
    /// Index of the record inside its chunk, when chunked.
    pub chunk_record: Option<usize>,
    /// The row id in the `messages` table (sqlite3 storage), which has no byte offsets.
    pub row: Option<i64>,
}

impl fmt::Display for MessageLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(row) = self.row {
            return write!(f, "{} row {row} of table messages", self.file.display());
        }
        write!(f, "{} byte {}", self.file.display(), self.offset)?;
        if let Some(i) = self.chunk_record {
            write!(f, " (record {i} of the chunk)")?;
        }
        Ok(())
    }
}

/// Failures of the bag layer. Every variant names the file, topic or offset involved.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BagError {
    /// A file system operation failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The bag directory exists already (rosbag2 never writes into an existing one).
    #[error("{}: already exists; choose another name or remove it", path.display())]
    AlreadyExists {
        /// The directory.
        path: PathBuf,
    },
    /// The MCAP writer failed.
    #[error("{}: cannot write: {reason}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// What failed.
        reason: String,
    },
    /// A topic name is not a valid fully qualified ROS name.
    #[error("bad topic name `{topic}`: {reason}")]
    BadTopicName {
        /// The name.
        topic: String,
        /// Why.
        reason: String,
    },
    /// The topic was added to the writer twice.
    #[error("topic {topic} was added twice")]
    DuplicateTopic {
        /// The topic.
        topic: String,
    },
    /// A [`TopicHandle`] from another writer.
    #[error("topic handle {index} does not belong to this writer")]
    UnknownHandle {
        /// The handle's index.
        index: usize,
    },
    /// A message of another type than the topic's.
    #[error("topic {topic} has type `{actual}`, not `{expected}`")]
    TypeMismatch {
        /// The topic.
        topic: String,
        /// The type asked for.
        expected: String,
        /// The topic's type.
        actual: String,
    },
    /// A message could not be encoded.
    #[error("topic {topic}: {source}")]
    Encode {
        /// The topic.
        topic: String,
        /// The codec's error.
        source: Box<crate::ros::MsgError>,
    },
    /// Not an MCAP file (bad magic bytes).
    #[error("{}: not an MCAP file", path.display())]
    NotMcap {
        /// The file.
        path: PathBuf,
    },
    /// A directory with neither `metadata.yaml` nor `.mcap` files.
    #[error("{}: not a bag (no metadata.yaml, no .mcap file)", path.display())]
    NotABag {
        /// The directory.
        path: PathBuf,
    },
    /// The file ends inside a record, or without footer (a recording that was killed).
    #[error(
        "{}: truncated at byte {offset}: the {what} needs {needed} bytes, {available} left",
        path.display()
    )]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Offset of the incomplete record, bytes.
        offset: u64,
        /// What is incomplete.
        what: String,
        /// Bytes it needs.
        needed: u64,
        /// Bytes left in the file.
        available: u64,
    },
    /// A record is malformed (bad chunk CRC, unknown channel, undecodable record…).
    #[error("{}: corrupt record at byte {offset}: {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Offset of the record, bytes.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// `metadata.yaml` does not parse.
    #[error("{}: bad rosbag2 metadata: {reason}", path.display())]
    Metadata {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// A sqlite3 storage file cannot be read (not a database, malformed, a value of the wrong
    /// type…).
    #[error("{}: cannot read sqlite3 storage: {reason}", path.display())]
    Sqlite {
        /// The file.
        path: PathBuf,
        /// What failed (the query and SQLite's message).
        reason: String,
    },
    /// A zstd-compressed storage file or message does not decompress.
    #[error("{}: cannot decompress ({what}): {reason}", path.display())]
    Decompress {
        /// The file.
        path: PathBuf,
        /// What was decompressed (the file, or a message and its location).
        what: String,
        /// The decoder's message.
        reason: String,
    },
    /// A bag feature camrl does not read (another storage plugin, compression format or mode,
    /// an unknown sqlite3 table layout…).
    #[error("{}: unsupported {what}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What.
        what: String,
    },
    /// The bag has no such topic.
    #[error("{}: no topic {topic}", path.display())]
    MissingTopic {
        /// The topic.
        topic: String,
        /// The bag.
        path: PathBuf,
    },
    /// A topic's type has no message mirror in camrl.
    #[error("{}: topic {topic}: no message mirror for type `{type_name}`", path.display())]
    UnknownType {
        /// The bag.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Its type.
        type_name: String,
    },
    /// A topic's message encoding is not CDR.
    #[error("{}: topic {topic}: message encoding `{encoding}` is not cdr", path.display())]
    Encoding {
        /// The bag.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Its encoding.
        encoding: String,
    },
    /// A message's CDR bytes do not decode as its type.
    #[error("topic {topic}: bad message at {location} (log time {log_time} ns): {source}")]
    Decode {
        /// The topic.
        topic: String,
        /// Where the message is.
        location: MessageLocation,
        /// Its log time, ns.
        log_time: u64,
        /// The codec's error.
        source: Box<crate::ros::MsgError>,
    },
    /// A time that cannot be a bag timestamp (negative or non-finite), s.
    #[error("time {time} s cannot be a bag timestamp (must be finite and ≥ 0)")]
    BadTime {
        /// The time, s.
        time: f64,
    },
}
