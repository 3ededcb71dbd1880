//! rosbag2-level zstd decompression: whole storage files (`compression_mode: file`) and
//! single messages (`compression_mode: message`).
//!
//! Everything is streamed through a bounded reader, so a corrupt or hostile size cannot
//! allocate more than the limits below: a decompression bomb is an error, not an OOM.
//! A file-compressed storage file is decompressed into a temporary file, which SQLite or the
//! MCAP walk then reads as it reads an uncompressed one (from disk, record by record).

use std::fs::File;
use std::io::{BufReader, Read, Write};
use std::path::Path;

use super::BagError;

/// Largest decompressed storage file, bytes.
const MAX_FILE: u64 = 16 << 30;
/// Largest decompressed message, bytes (as the MCAP reader's chunk limit).
const MAX_MESSAGE: u64 = 1 << 30;

fn decompress_error(path: &Path, reason: String) -> BagError {
    BagError::Decompress {
        path: path.to_path_buf(),
        what: "zstd file".into(),
        reason,
    }
}

/// Streams the zstd data of `input` into `out`, at most `limit` bytes.
fn decode_into(
    input: impl std::io::BufRead,
    out: &mut impl Write,
    limit: u64,
) -> Result<(), String> {
    let decoder = zstd::stream::read::Decoder::with_buffer(input).map_err(|e| e.to_string())?;
    let copied = std::io::copy(&mut decoder.take(limit + 1), out).map_err(|e| e.to_string())?;
    if copied > limit {
        return Err(format!("more than {limit} bytes decompressed"));
    }
    Ok(())
}

fn open(path: &Path) -> Result<BufReader<File>, BagError> {
    File::open(path)
        .map(BufReader::new)
        .map_err(|source| BagError::Io {
            path: path.to_path_buf(),
            source,
        })
}

/// A temporary file holding the decompressed storage file (removed when dropped).
pub(super) fn file_to_temp(path: &Path) -> Result<tempfile::NamedTempFile, BagError> {
    let mut temp = tempfile::Builder::new()
        .prefix("camrl_bag_")
        .tempfile()
        .map_err(|source| BagError::Io {
            path: std::env::temp_dir(),
            source,
        })?;
    let input = open(path)?;
    let mut writer = std::io::BufWriter::new(temp.as_file_mut());
    decode_into(input, &mut writer, MAX_FILE)
        .and_then(|()| writer.flush().map_err(|e| e.to_string()))
        .map_err(|r| decompress_error(path, r))?;
    drop(writer);
    Ok(temp)
}

/// One message's decompressed data (`compression_mode: message`); the error says why.
pub(super) fn message(data: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    decode_into(data, &mut out, MAX_MESSAGE)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_round_trip_and_garbage_or_bombs_are_errors() {
        let data = b"hello rosbag2".repeat(10);
        let packed = zstd::bulk::compress(&data, 3).unwrap();
        assert_eq!(message(&packed).unwrap(), data);
        assert!(message(b"not zstd at all").is_err());
        assert!(message(&packed[..packed.len() / 2]).is_err());
        // A bomb: 1 MiB of zeros in a few hundred bytes, with a 1000-byte limit.
        let bomb = zstd::bulk::compress(&vec![0u8; 1 << 20], 1).unwrap();
        assert!(bomb.len() < 1000);
        let mut out = Vec::new();
        let err = decode_into(&bomb[..], &mut out, 1000).unwrap_err();
        assert!(err.contains("more than 1000 bytes"), "{err}");
        assert!(out.len() <= 1001);
    }
}
