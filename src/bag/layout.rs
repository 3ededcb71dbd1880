//! Which storage files make up a bag and how each is stored: the storage plugin (MCAP or
//! sqlite3) and rosbag2-level zstd compression (none, per file, per message).
//!
//! Stage 1 of [`super::BagReader::open_with`]:
//! 1. a directory with `metadata.yaml` → its `relative_file_paths`, stored as its
//!    `storage_identifier` (`mcap` or `sqlite3`) and `compression_format` /
//!    `compression_mode` (`zstd` with `file` or `message`) say; anything else is
//!    [`BagError::Unsupported`] naming it;
//! 2. a directory without → every `*.mcap`, `*.db3` (and `*.mcap.zstd`, `*.db3.zstd`,
//!    file-compressed) in it, by name; a file → that file. Without metadata the file name is
//!    all there is: `.db3` is sqlite3, anything else MCAP, a `.zstd` suffix file compression
//!    (per-message compression is only known from `metadata.yaml`).

use std::path::{Path, PathBuf};

use super::metadata::{BagMetadata, METADATA_FILE};
use super::BagError;

/// The storage plugin of a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Storage {
    /// rosbag2's MCAP plugin (Jazzy's default).
    Mcap,
    /// rosbag2's sqlite3 plugin (`.db3`, the default before Iron).
    Sqlite3,
}

/// rosbag2-level compression (always zstd: the only format rosbag2 ships).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Compression {
    /// None.
    None,
    /// The whole storage file (`<name>.<ext>.zstd`).
    File,
    /// Each message's data, one zstd frame per message.
    Message,
}

/// One storage file of a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct StorageFile {
    pub(super) path: PathBuf,
    pub(super) storage: Storage,
    pub(super) compression: Compression,
}

/// The metadata and storage files of `path` (module docs).
pub(super) fn bag_files(path: &Path) -> Result<(Option<BagMetadata>, Vec<StorageFile>), BagError> {
    let io = |source| BagError::Io {
        path: path.to_path_buf(),
        source,
    };
    if !path.is_dir() {
        std::fs::metadata(path).map_err(io)?;
        return Ok((None, vec![by_name(path.to_path_buf())]));
    }
    let meta_path = path.join(METADATA_FILE);
    if meta_path.exists() {
        let text = std::fs::read_to_string(&meta_path).map_err(|source| BagError::Io {
            path: meta_path.clone(),
            source,
        })?;
        let meta = BagMetadata::from_yaml(&text).map_err(|reason| BagError::Metadata {
            path: meta_path.clone(),
            reason,
        })?;
        let unsupported = |what: String| BagError::Unsupported {
            path: meta_path.clone(),
            what,
        };
        let storage = match meta.storage_identifier.as_str() {
            "mcap" => Storage::Mcap,
            "sqlite3" => Storage::Sqlite3,
            other => return Err(unsupported(format!("storage `{other}` (mcap or sqlite3)"))),
        };
        let compression =
            compression(&meta.compression_format, &meta.compression_mode).map_err(unsupported)?;
        // As rosbag2 and rosbags do: only the file name of each entry counts.
        let files = meta
            .relative_file_paths
            .iter()
            .map(|f| StorageFile {
                path: path.join(Path::new(f).file_name().unwrap_or_default()),
                storage,
                compression,
            })
            .collect();
        return Ok((Some(meta), files));
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(io)?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            let name = p.file_name().unwrap_or_default().to_string_lossy();
            [".mcap", ".db3", ".mcap.zstd", ".db3.zstd"]
                .iter()
                .any(|ext| name.ends_with(ext))
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(BagError::NotABag {
            path: path.to_path_buf(),
        });
    }
    Ok((None, files.into_iter().map(by_name).collect()))
}

/// The compression `metadata.yaml` names; the error says what is unsupported.
fn compression(format: &str, mode: &str) -> Result<Compression, String> {
    let mode = mode.to_ascii_lowercase();
    let compression = match mode.as_str() {
        "" | "none" => return Ok(Compression::None),
        "file" => Compression::File,
        "message" => Compression::Message,
        other => {
            return Err(format!(
                "rosbag2 compression mode `{other}` (none, file or message)"
            ))
        }
    };
    if format.eq_ignore_ascii_case("zstd") {
        Ok(compression)
    } else {
        Err(format!(
            "rosbag2 compression format `{format}` with mode `{mode}` (only zstd)"
        ))
    }
}

/// A file without metadata, stored as its name says (module docs, item 2).
fn by_name(path: PathBuf) -> StorageFile {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let (inner, compression) = match name.strip_suffix(".zstd") {
        Some(inner) => (inner.to_string(), Compression::File),
        None => (name.to_string(), Compression::None),
    };
    let storage = if inner.ends_with(".db3") {
        Storage::Sqlite3
    } else {
        Storage::Mcap
    };
    StorageFile {
        path,
        storage,
        compression,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compression_names_map_or_say_what_is_unsupported() {
        assert_eq!(compression("", ""), Ok(Compression::None));
        assert_eq!(compression("zstd", "NONE"), Ok(Compression::None));
        assert_eq!(compression("zstd", "FILE"), Ok(Compression::File));
        assert_eq!(compression("zstd", "message"), Ok(Compression::Message));
        assert!(compression("lz4", "file").unwrap_err().contains("`lz4`"));
        assert!(compression("", "message")
            .unwrap_err()
            .contains("only zstd"));
        assert!(compression("zstd", "storage")
            .unwrap_err()
            .contains("`storage`"));
        let f = by_name(PathBuf::from("/x/bag_0.db3.zstd"));
        assert_eq!(
            (f.storage, f.compression),
            (Storage::Sqlite3, Compression::File)
        );
        let f = by_name(PathBuf::from("/x/bag_0.mcap"));
        assert_eq!(
            (f.storage, f.compression),
            (Storage::Mcap, Compression::None)
        );
    }
}
