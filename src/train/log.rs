//! The training log: one CSV row per episode (and per validation), readable by `camrl plot`
//! and any spreadsheet. Metric names follow cleanrl's namespacing in the column names.

use super::TrainError;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One row of `log.csv`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LogRow {
    /// `il_epoch`, `rl`, `val` or `val_forecast` (validation with the simulator's forecast).
    pub phase: String,
    /// Epoch (imitation) or RL episode index.
    pub episode: usize,
    /// ε of the episode (empty for imitation/validation).
    pub epsilon: Option<f64>,
    /// Success (1/0) of an RL episode, or the validation success rate.
    pub success: Option<f64>,
    /// Collision (1/0) or validation collision rate.
    pub collision: Option<f64>,
    /// Timeout (1/0) or validation timeout rate.
    pub timeout: Option<f64>,
    /// Discounted return of the episode (mean for validation).
    pub reward: Option<f64>,
    /// Mean mini-batch loss (MSE) of the update that followed.
    pub loss: Option<f64>,
    /// Mean time to goal of successful validation episodes, s.
    pub mean_time: Option<f64>,
    /// Wall-clock seconds since the start of training.
    pub elapsed_s: f64,
}

/// Appends rows to `log.csv`.
pub struct CsvLog {
    path: PathBuf,
    writer: csv_lite::Writer,
}

impl CsvLog {
    /// Opens `path`, cutting it to `keep_bytes` (the part covered by the checkpoint; 0 = start over).
    pub fn open(path: &Path, keep_bytes: u64) -> Result<Self, TrainError> {
        let err = |e: std::io::Error| TrainError::Log {
            path: path.to_path_buf(),
            source: e.into(),
        };
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(path)
            .map_err(err)?;
        file.set_len(keep_bytes).map_err(err)?;
        let mut writer = csv_lite::Writer::new(file, keep_bytes).map_err(err)?;
        if keep_bytes == 0 {
            writer.write_line(HEADER).map_err(err)?;
        }
        Ok(CsvLog {
            path: path.to_path_buf(),
            writer,
        })
    }

    /// Appends a row.
    pub fn write(&mut self, row: &LogRow) -> Result<(), TrainError> {
        let f = |v: Option<f64>| v.map(|x| format!("{x}")).unwrap_or_default();
        let line = format!(
            "{},{},{},{},{},{},{},{},{},{:.1}",
            row.phase,
            row.episode,
            f(row.epsilon),
            f(row.success),
            f(row.collision),
            f(row.timeout),
            f(row.reward),
            f(row.loss),
            f(row.mean_time),
            row.elapsed_s
        );
        // Flushed per row: a background run's progress is visible in the file as it happens.
        self.writer
            .write_line(&line)
            .and_then(|()| self.writer.flush())
            .map_err(|e| TrainError::Log {
                path: self.path.clone(),
                source: e.into(),
            })
    }

    /// Bytes written so far (flushed).
    pub fn bytes(&mut self) -> Result<u64, TrainError> {
        self.writer.flush().map_err(|e| TrainError::Log {
            path: self.path.clone(),
            source: e.into(),
        })?;
        Ok(self.writer.len())
    }
}

/// The header of `log.csv`.
pub const HEADER: &str =
    "phase,episode,epsilon,success,collision,timeout,reward,loss,mean_time,elapsed_s";

/// Reads `log.csv` back.
pub fn read_log(path: &Path) -> Result<Vec<LogRow>, TrainError> {
    let err = |reason: String| TrainError::Log {
        path: path.to_path_buf(),
        source: reason.into(),
    };
    let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        if c.len() != 10 {
            return Err(err(format!(
                "line {}: expected 10 columns, found {}",
                i + 1,
                c.len()
            )));
        }
        let num = |s: &str| -> Result<Option<f64>, TrainError> {
            if s.is_empty() {
                Ok(None)
            } else {
                s.parse()
                    .map(Some)
                    .map_err(|_| err(format!("line {}: `{s}` is not a number", i + 1)))
            }
        };
        rows.push(LogRow {
            phase: c[0].to_string(),
            episode: c[1]
                .parse()
                .map_err(|_| err(format!("line {}: bad episode `{}`", i + 1, c[1])))?,
            epsilon: num(c[2])?,
            success: num(c[3])?,
            collision: num(c[4])?,
            timeout: num(c[5])?,
            reward: num(c[6])?,
            loss: num(c[7])?,
            mean_time: num(c[8])?,
            elapsed_s: num(c[9])?.unwrap_or(0.0),
        });
    }
    Ok(rows)
}

/// A minimal line writer that knows its length (for truncation on resume).
mod csv_lite {
    use std::io::{BufWriter, Seek, SeekFrom, Write};

    pub struct Writer {
        inner: BufWriter<std::fs::File>,
        len: u64,
    }

    impl Writer {
        pub fn new(mut file: std::fs::File, at: u64) -> std::io::Result<Self> {
            file.seek(SeekFrom::Start(at))?;
            Ok(Writer {
                inner: BufWriter::new(file),
                len: at,
            })
        }
        pub fn write_line(&mut self, line: &str) -> std::io::Result<()> {
            self.inner.write_all(line.as_bytes())?;
            self.inner.write_all(b"\n")?;
            self.len += line.len() as u64 + 1;
            Ok(())
        }
        pub fn flush(&mut self) -> std::io::Result<()> {
            self.inner.flush()
        }
        pub fn len(&self) -> u64 {
            self.len
        }
    }
}

impl Drop for CsvLog {
    fn drop(&mut self) {
        let _ = self.writer.flush();
    }
}
