//! rosbag2's sqlite3 storage (`.db3`), read into the same [`Scan`] as an MCAP file, so
//! topics, types, QoS and type hashes come out of [`super::BagReader`] the same way.
//!
//! How a file is read ([`read`]):
//! 1. opened read-only (nothing is created or locked for writing, a `-wal` beside it is not
//!    replayed into the file); SQLite itself checks the file format and page structure;
//! 2. the layout is checked before any query: tables `topics(id, name, type,
//!    serialization_format[, offered_qos_profiles][, type_description_hash])` and
//!    `messages(id, topic_id, timestamp, data)`, every rosbag2 schema version from Foxy
//!    (no QoS column) to Jazzy (schema 4, with hash; `metadata`, `schema` and
//!    `message_definitions` are not needed); anything else is [`BagError::Unsupported`]
//!    naming the missing table or column;
//! 3. each topic becomes a channel with metadata `offered_qos_profiles` and
//!    `topic_type_hash`, as the MCAP plugin stores them;
//! 4. messages are streamed by one query in `timestamp, id` order (rosbag2's
//!    `timestamp_idx` makes it an index walk); each value is type-checked (a NULL or a
//!    negative timestamp is an error naming the row), a message on an unknown topic id is
//!    [`BagError::Corrupt`], and with `compression_mode: message` each data blob is
//!    zstd-decompressed here, so a bad stream fails the open naming its row.
//!
//! sqlite3 storage has no publish time nor sequence number: the publish time is the
//! timestamp, the sequence 0.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use rusqlite::types::ValueRef;
use rusqlite::{Connection, OpenFlags};

use super::decompress;
use super::scan::{ChannelInfo, Scan, StoredMessage};
use super::BagError;

/// The `topics` columns every rosbag2 version has.
const TOPIC_COLUMNS: [&str; 4] = ["id", "name", "type", "serialization_format"];
/// The `messages` columns every rosbag2 version has.
const MESSAGE_COLUMNS: [&str; 4] = ["id", "topic_id", "timestamp", "data"];

/// Where errors point: the file as the bag names it (not a temporary decompressed copy).
struct Ctx<'p> {
    shown: &'p Path,
}

impl Ctx<'_> {
    fn sql(&self, doing: &str) -> impl Fn(rusqlite::Error) -> BagError + '_ {
        let doing = doing.to_string();
        move |e| BagError::Sqlite {
            path: self.shown.to_path_buf(),
            reason: format!("{doing}: {e}"),
        }
    }

    fn unsupported(&self, what: String) -> BagError {
        BagError::Unsupported {
            path: self.shown.to_path_buf(),
            what: format!("sqlite3 layout: {what}"),
        }
    }

    fn corrupt_row(&self, row: i64, reason: impl std::fmt::Display) -> BagError {
        BagError::Sqlite {
            path: self.shown.to_path_buf(),
            reason: format!("row {row} of table messages: {reason}"),
        }
    }
}

/// Reads the sqlite3 file `db` (shown in errors as `shown`) as storage file number `file`;
/// `message_zstd`: each message's data is zstd-compressed.
pub(super) fn read(
    scan: &mut Scan,
    db: &Path,
    shown: &Path,
    file: usize,
    message_zstd: bool,
) -> Result<(), BagError> {
    let ctx = Ctx { shown };
    let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX;
    let conn = Connection::open_with_flags(db, flags).map_err(ctx.sql("opening"))?;
    let tables = tables(&conn, &ctx)?;
    let topic_columns = columns(&conn, &ctx, &tables, "topics", &TOPIC_COLUMNS)?;
    columns(&conn, &ctx, &tables, "messages", &MESSAGE_COLUMNS)?;
    let channels = topics(scan, &conn, &ctx, &topic_columns)?;
    messages(scan, &conn, &ctx, &channels, file, message_zstd)
}

/// The table names (this is also the first read, where SQLite rejects a non-database).
fn tables(conn: &Connection, ctx: &Ctx<'_>) -> Result<Vec<String>, BagError> {
    let doing = "listing the tables";
    let mut stmt = conn
        .prepare("SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")
        .map_err(ctx.sql(doing))?;
    let names = stmt
        .query_map([], |row| row.get::<_, String>(0))
        .map_err(ctx.sql(doing))?
        .collect::<Result<Vec<_>, _>>()
        .map_err(ctx.sql(doing))?;
    Ok(names)
}

/// The columns of `table`, which must exist and have `required`.
fn columns(
    conn: &Connection,
    ctx: &Ctx<'_>,
    tables: &[String],
    table: &str,
    required: &[&str],
) -> Result<Vec<String>, BagError> {
    if !tables.iter().any(|t| t == table) {
        return Err(ctx.unsupported(format!(
            "no table `{table}` (tables: {}); not a rosbag2 database?",
            tables.join(", ")
        )));
    }
    let doing = format!("reading the columns of {table}");
    // `table` is one of two constants: no injection.
    let mut stmt = conn
        .prepare(&format!("PRAGMA table_info({table})"))
        .map_err(ctx.sql(&doing))?;
    let names = stmt
        .query_map([], |row| row.get::<_, String>(1))
        .map_err(ctx.sql(&doing))?
        .collect::<Result<Vec<_>, _>>()
        .map_err(ctx.sql(&doing))?;
    for column in required {
        if !names.iter().any(|n| n == column) {
            return Err(ctx.unsupported(format!(
                "table `{table}` has no column `{column}` (columns: {})",
                names.join(", ")
            )));
        }
    }
    Ok(names)
}

/// Reads `topics` into channels; returns topic id → channel index.
fn topics(
    scan: &mut Scan,
    conn: &Connection,
    ctx: &Ctx<'_>,
    columns: &[String],
) -> Result<HashMap<i64, usize>, BagError> {
    let optional = |name: &str| {
        if columns.iter().any(|c| c == name) {
            name.to_string()
        } else {
            "''".to_string()
        }
    };
    // Column names are constants (present ones) or an empty literal: no injection.
    let query = format!(
        "SELECT id, name, type, serialization_format, {}, {} FROM topics ORDER BY id",
        optional("offered_qos_profiles"),
        optional("type_description_hash")
    );
    let doing = "reading table topics";
    let mut stmt = conn.prepare(&query).map_err(ctx.sql(doing))?;
    let rows = stmt
        .query_map([], |row| {
            Ok((
                row.get::<_, i64>(0)?,
                row.get::<_, String>(1)?,
                row.get::<_, String>(2)?,
                row.get::<_, String>(3)?,
                row.get::<_, Option<String>>(4)?.unwrap_or_default(),
                row.get::<_, Option<String>>(5)?.unwrap_or_default(),
            ))
        })
        .map_err(ctx.sql(doing))?;
    let mut channels = HashMap::new();
    for row in rows {
        let (id, topic, type_name, encoding, qos, hash) = row.map_err(ctx.sql(doing))?;
        let mut metadata = BTreeMap::new();
        metadata.insert("offered_qos_profiles".to_string(), qos);
        if !hash.is_empty() {
            metadata.insert("topic_type_hash".to_string(), hash);
        }
        let info = ChannelInfo {
            topic,
            type_name,
            encoding,
            metadata,
        };
        channels.insert(id, scan.channel(info));
    }
    Ok(channels)
}

/// Streams `messages` in time order into the scan.
fn messages(
    scan: &mut Scan,
    conn: &Connection,
    ctx: &Ctx<'_>,
    channels: &HashMap<i64, usize>,
    file: usize,
    message_zstd: bool,
) -> Result<(), BagError> {
    let doing = "reading table messages";
    let mut stmt = conn
        .prepare("SELECT id, topic_id, timestamp, data FROM messages ORDER BY timestamp, id")
        .map_err(ctx.sql(doing))?;
    let mut rows = stmt.query([]).map_err(ctx.sql(doing))?;
    while let Some(row) = rows.next().map_err(ctx.sql(doing))? {
        let id: i64 = row.get(0).map_err(ctx.sql(doing))?;
        let topic_id: i64 = row
            .get(1)
            .map_err(|e| ctx.corrupt_row(id, format!("topic_id: {e}")))?;
        let timestamp: i64 = row
            .get(2)
            .map_err(|e| ctx.corrupt_row(id, format!("timestamp: {e}")))?;
        let log_time = u64::try_from(timestamp)
            .map_err(|_| ctx.corrupt_row(id, format!("negative timestamp {timestamp} ns")))?;
        let channel = *channels.get(&topic_id).ok_or_else(|| BagError::Corrupt {
            path: ctx.shown.to_path_buf(),
            offset: 0,
            reason: format!("row {id} of table messages is on unknown topic id {topic_id}"),
        })?;
        let data = match row
            .get_ref(3)
            .map_err(|e| ctx.corrupt_row(id, format!("data: {e}")))?
        {
            ValueRef::Blob(b) => b,
            other => {
                return Err(
                    ctx.corrupt_row(id, format!("data is {:?}, not a blob", other.data_type()))
                )
            }
        };
        let data = if message_zstd {
            decompress::message(data).map_err(|reason| BagError::Decompress {
                path: ctx.shown.to_path_buf(),
                what: format!("zstd message, row {id} of table messages"),
                reason,
            })?
        } else {
            data.to_vec()
        };
        scan.messages.push(StoredMessage {
            channel,
            file,
            offset: 0,
            chunk_record: None,
            row: Some(id),
            sequence: 0,
            log_time,
            publish_time: log_time,
            data,
        });
    }
    Ok(())
}
