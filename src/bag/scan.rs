//! The record walk behind [`super::BagReader`]: one MCAP file, record by record, with every
//! length checked against the bytes that are really there before anything is parsed.
//!
//! How a file is walked ([`Scan::stream`], from the file itself: one record in memory at a
//! time):
//! 1. the start magic, then top-level records `opcode u8 | length u64 | body` until the
//!    footer and the end magic; a record longer than the rest of the file, or a file that
//!    ends before its footer, is [`BagError::Truncated`] at the record's offset;
//! 2. header, schema, channel and message records are parsed by the `mcap` crate; summary
//!    and index records are skipped (the walk needs no index, so unindexed files read too);
//! 3. a chunk's sizes are checked for plausibility, then its records are read by the `mcap`
//!    sans-io reader with a record length limit of the chunk's own size and CRC validation;
//! 4. channels are linked to their schema (type name) and deduplicated across files;
//!    messages are stored with their location.

use std::collections::{BTreeMap, HashMap};
use std::io::Read;
use std::path::Path;

use super::reader::Truncation;
use super::BagError;

/// MCAP magic bytes (start and end of a file).
const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// Largest decompressed chunk accepted, bytes (a larger size field is corruption).
const MAX_CHUNK: u64 = 1 << 30;

#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct ChannelInfo {
    pub(super) topic: String,
    pub(super) type_name: String,
    pub(super) encoding: String,
    pub(super) metadata: BTreeMap<String, String>,
}

#[derive(Debug)]
pub(super) struct StoredMessage {
    pub(super) channel: usize,
    pub(super) file: usize,
    pub(super) offset: u64,
    pub(super) chunk_record: Option<usize>,
    /// Row id in sqlite3 storage (then `offset` is 0).
    pub(super) row: Option<i64>,
    pub(super) sequence: u32,
    pub(super) log_time: u64,
    pub(super) publish_time: u64,
    pub(super) data: Vec<u8>,
}

/// What the walk over the files collects.
#[derive(Default)]
pub(super) struct Scan {
    pub(super) channels: Vec<ChannelInfo>,
    pub(super) messages: Vec<StoredMessage>,
    pub(super) truncations: Vec<Truncation>,
    /// Per file: schema id → (name, encoding).
    schemas: HashMap<u16, String>,
    /// Per file: channel id → index in `channels`.
    channel_ids: HashMap<u16, usize>,
}

/// Where a record is, for errors and [`MessageLocation`].
#[derive(Clone, Copy)]
struct At<'p> {
    path: &'p Path,
    file: usize,
    offset: u64,
    chunk_record: Option<usize>,
}

impl At<'_> {
    fn corrupt(&self, reason: impl std::fmt::Display) -> BagError {
        let inside = match self.chunk_record {
            Some(i) => format!(" (record {i} of its chunk)"),
            None => String::new(),
        };
        BagError::Corrupt {
            path: self.path.to_path_buf(),
            offset: self.offset,
            reason: format!("{reason}{inside}"),
        }
    }
}

/// Reads into `buf` until it is full or the input ends; the bytes read.
fn read_up_to(input: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match input.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

fn truncated(path: &Path, offset: usize, what: &str, needed: u64, available: usize) -> BagError {
    BagError::Truncated {
        path: path.to_path_buf(),
        offset: offset as u64,
        what: what.to_string(),
        needed,
        available: available as u64,
    }
}

fn record_name(op: u8) -> &'static str {
    match op {
        0x01 => "header",
        0x02 => "footer",
        0x03 => "schema",
        0x04 => "channel",
        0x05 => "message",
        0x06 => "chunk",
        0x07 => "message index",
        0x08 => "chunk index",
        0x09 => "attachment",
        0x0A => "attachment index",
        0x0B => "statistics",
        0x0C => "metadata",
        0x0D => "metadata index",
        0x0E => "summary offset",
        0x0F => "data end",
        _ => "record",
    }
}

impl Scan {
    /// The index of `info` in `channels`, added if new: equal channels of several files (or
    /// storage plugins) are one.
    pub(super) fn channel(&mut self, info: ChannelInfo) -> usize {
        match self.channels.iter().position(|x| *x == info) {
            Some(i) => i,
            None => {
                self.channels.push(info);
                self.channels.len() - 1
            }
        }
    }

    /// Walks one file (module docs, stage 2) from `input`, `len` bytes long, one record at a
    /// time: only the record being parsed is in memory (its length checked against what is
    /// left of the file before anything is allocated for it).
    pub(super) fn stream(
        &mut self,
        path: &Path,
        file: usize,
        mut input: impl Read,
        len: u64,
    ) -> Result<(), BagError> {
        self.schemas.clear();
        self.channel_ids.clear();
        let io = |source: std::io::Error| BagError::Io {
            path: path.to_path_buf(),
            source,
        };
        let left = |pos: u64| usize::try_from(len.saturating_sub(pos)).unwrap_or(usize::MAX);
        let mut magic = [0u8; 8];
        let got = read_up_to(&mut input, &mut magic).map_err(io)?;
        if got < MAGIC.len() || magic != *MAGIC {
            if MAGIC.starts_with(&magic[..got]) {
                return Err(truncated(path, 0, "magic", 8, got));
            }
            return Err(BagError::NotMcap {
                path: path.to_path_buf(),
            });
        }
        let mut pos = MAGIC.len() as u64;
        let mut record: Vec<u8> = Vec::new();
        loop {
            let available = left(pos);
            if available < 9 {
                let what = if available == 0 {
                    "footer (the file ends without one)"
                } else {
                    "record header"
                };
                return Err(truncated(path, pos as usize, what, 9, available));
            }
            let mut head = [0u8; 9];
            input.read_exact(&mut head).map_err(io)?;
            let op = head[0];
            let mut len_bytes = [0u8; 8];
            len_bytes.copy_from_slice(&head[1..9]);
            let body_len = u64::from_le_bytes(len_bytes);
            let body_start = pos + 9;
            if body_len > left(body_start) as u64 {
                return Err(truncated(
                    path,
                    pos as usize,
                    record_name(op),
                    body_len,
                    left(body_start),
                ));
            }
            let end = body_start + body_len;
            record.clear();
            record.extend_from_slice(&head);
            record.resize(9 + body_len as usize, 0);
            input.read_exact(&mut record[9..]).map_err(io)?;
            let body = &record[9..];
            let at = At {
                path,
                file,
                offset: pos,
                chunk_record: None,
            };
            if pos == MAGIC.len() as u64 && op != 0x01 {
                return Err(at.corrupt("the first record is not a header"));
            }
            match op {
                0x02 => {
                    let mut end_magic = [0u8; 8];
                    let got = read_up_to(&mut input, &mut end_magic).map_err(io)?;
                    if got < MAGIC.len() {
                        return Err(truncated(path, end as usize, "end magic", 8, got));
                    }
                    if end_magic != *MAGIC {
                        return Err(at.corrupt("bad magic after the footer"));
                    }
                    return Ok(());
                }
                0x01 | 0x03 | 0x04 | 0x05 => {
                    let parsed = mcap::parse_record(op, body).map_err(|e| at.corrupt(e))?;
                    self.record(parsed, at)?;
                }
                0x06 => self.chunk(&record, body, at)?,
                _ => {}
            }
            pos = end;
        }
    }

    /// One chunk: `record` is the whole top-level record, `body` its body.
    fn chunk(&mut self, record: &[u8], body: &[u8], at: At<'_>) -> Result<(), BagError> {
        use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
        let parsed = mcap::parse_record(0x06, body).map_err(|e| at.corrupt(e))?;
        let mcap::records::Record::Chunk { header, data } = parsed else {
            return Err(at.corrupt("not a chunk"));
        };
        let plausible = if header.compression.is_empty() {
            header.uncompressed_size == data.len() as u64
        } else {
            header.uncompressed_size <= MAX_CHUNK
        };
        if !plausible {
            return Err(at.corrupt(format!(
                "chunk claims {} uncompressed bytes for {} stored ({})",
                header.uncompressed_size,
                data.len(),
                if header.compression.is_empty() {
                    "uncompressed"
                } else {
                    &header.compression
                }
            )));
        }
        // NOTE: the record length limit bounds every buffer by the chunk's own (checked)
        // size, so a corrupt length inside a compressed chunk cannot allocate more.
        let options = LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_skip_end_magic(true)
            .with_validate_chunk_crcs(true)
            .with_record_length_limit(header.uncompressed_size.max(64) as usize);
        let mut reader = LinearReader::new_with_options(options);
        let mut input = record;
        let mut index = 0;
        while let Some(event) = reader.next_event() {
            let inner = At {
                chunk_record: Some(index),
                ..at
            };
            match event.map_err(|e| inner.corrupt(e))? {
                LinearReadEvent::ReadRequest(need) => {
                    let n = need.min(input.len());
                    reader.insert(n).copy_from_slice(&input[..n]);
                    reader.notify_read(n);
                    input = &input[n..];
                }
                LinearReadEvent::Record { data, opcode } => {
                    index += 1;
                    if matches!(opcode, 0x03..=0x05) {
                        let parsed = mcap::parse_record(opcode, data)
                            .map_err(|e| inner.corrupt(e))?
                            .into_owned();
                        self.record(parsed, inner)?;
                    }
                }
            }
        }
        Ok(())
    }

    fn record(&mut self, record: mcap::records::Record<'_>, at: At<'_>) -> Result<(), BagError> {
        use mcap::records::Record;
        match record {
            Record::Header(h) if h.profile != "ros2" => {
                log::warn!(
                    "{}: MCAP profile `{}`, not `ros2`",
                    at.path.display(),
                    h.profile
                );
            }
            Record::Schema { header, .. } => {
                if header.id == 0 {
                    return Err(at.corrupt("schema id 0"));
                }
                self.schemas.insert(header.id, header.name);
            }
            Record::Channel(c) => {
                let type_name = match c.schema_id {
                    0 => String::new(),
                    id => self.schemas.get(&id).cloned().ok_or_else(|| {
                        at.corrupt(format!("channel {} on unknown schema {id}", c.topic))
                    })?,
                };
                let info = ChannelInfo {
                    topic: c.topic,
                    type_name,
                    encoding: c.message_encoding,
                    metadata: c.metadata,
                };
                let index = self.channel(info);
                self.channel_ids.insert(c.id, index);
            }
            Record::Message { header, data } => {
                let channel = *self.channel_ids.get(&header.channel_id).ok_or_else(|| {
                    at.corrupt(format!("message on unknown channel {}", header.channel_id))
                })?;
                self.messages.push(StoredMessage {
                    channel,
                    file: at.file,
                    offset: at.offset,
                    chunk_record: at.chunk_record,
                    row: None,
                    sequence: header.sequence,
                    log_time: header.log_time,
                    publish_time: header.publish_time,
                    data: data.into_owned(),
                });
            }
            _ => {}
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reader that hands out at most one byte per call, as a slow pipe might.
    struct Trickle<'a>(&'a [u8]);

    impl Read for Trickle<'_> {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let n = self.0.len().min(buf.len()).min(1);
            buf[..n].copy_from_slice(&self.0[..n]);
            self.0 = &self.0[n..];
            Ok(n)
        }
    }

    #[test]
    fn a_file_streamed_in_single_bytes_reads_as_the_whole_file_and_a_cut_names_its_offset() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("bagfiles/circle5_orca_case0/circle5_orca_case0_0.mcap");
        let data = std::fs::read(&path).unwrap();
        let (mut whole, mut trickled) = (Scan::default(), Scan::default());
        whole
            .stream(&path, 0, &data[..], data.len() as u64)
            .unwrap();
        trickled
            .stream(&path, 0, Trickle(&data), data.len() as u64)
            .unwrap();
        assert!(whole.messages.len() > 100, "{}", whole.messages.len());
        assert_eq!(whole.channels, trickled.channels);
        assert_eq!(whole.messages.len(), trickled.messages.len());
        for (a, b) in whole.messages.iter().zip(&trickled.messages) {
            assert_eq!(
                (a.log_time, a.offset, &a.data),
                (b.log_time, b.offset, &b.data)
            );
        }
        // The same file cut short: the messages before the cut, then a truncation error.
        let cut = &data[..data.len() * 2 / 3];
        let mut partial = Scan::default();
        match partial.stream(&path, 0, cut, cut.len() as u64) {
            Err(BagError::Truncated { offset, .. }) => assert!(offset < cut.len() as u64),
            other => panic!("want Truncated, got {other:?}"),
        }
        assert!(partial.messages.len() < whole.messages.len());
    }
}
