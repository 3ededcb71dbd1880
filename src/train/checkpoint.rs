//! Checkpoints: everything a stopped run needs to continue exactly where it stopped.
//!
//! A checkpoint is a directory `<run>/checkpoint/` holding the value and target networks,
//! the optimiser state, the replay memory and `state.json` (progress counters, the CSV log's
//! length). It is written to `checkpoint.tmp/` and swapped in by renames, so a kill at any
//! moment leaves either the old or the new checkpoint whole. Randomness needs no saving: every
//! episode's seeds derive from (run seed, episode) ([`super::schedule::derive_seed`]).

use super::optimizer::Optimizer;
use super::replay::ReplayMemory;
use super::TrainError;
use crate::policy::{ModelMetadata, ValueModel};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use tch::Tensor;

/// Progress counters of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Whether the imitation phase has finished.
    pub imitation_done: bool,
    /// RL episodes finished.
    pub rl_episodes_done: usize,
    /// Bytes of `log.csv` that belong to the checkpointed progress (the rest is cut on resume).
    pub log_bytes: u64,
    /// Best validation success rate so far and the episode it was reached at.
    pub best_validation: Option<(f64, usize)>,
    /// Last validation metrics (JSON).
    pub last_validation: Option<serde_json::Value>,
    /// Seconds of training so far, across resumes.
    pub elapsed_s: f64,
}

/// The checkpoint directory of a run.
pub fn checkpoint_dir(run_dir: &Path) -> PathBuf {
    run_dir.join("checkpoint")
}

fn io(path: &Path, e: impl Into<super::BoxError>) -> TrainError {
    TrainError::Checkpoint {
        path: path.to_path_buf(),
        source: e.into(),
    }
}

/// Writes a checkpoint atomically.
pub fn save(
    run_dir: &Path,
    model: &ValueModel,
    target: &ValueModel,
    optimizer: &Optimizer,
    memory: &ReplayMemory,
    progress: &Progress,
    meta: &ModelMetadata,
) -> Result<(), TrainError> {
    let tmp = run_dir.join("checkpoint.tmp");
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|e| io(&tmp, e))?;
    }
    std::fs::create_dir_all(&tmp).map_err(|e| io(&tmp, e))?;
    model
        .save(tmp.join("model.safetensors"), meta)
        .map_err(|e| io(&tmp, e))?;
    target
        .save(tmp.join("target.safetensors"), meta)
        .map_err(|e| io(&tmp, e))?;
    write_tensors(&tmp.join("optimizer.safetensors"), optimizer.state())?;
    write_tensors(&tmp.join("replay.safetensors"), memory.to_named_tensors())?;
    let state = serde_json::to_string_pretty(progress).map_err(|e| io(&tmp, e))?;
    std::fs::write(tmp.join("state.json"), state).map_err(|e| io(&tmp, e))?;
    let dir = checkpoint_dir(run_dir);
    let old = run_dir.join("checkpoint.old");
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(|e| io(&old, e))?;
    }
    if dir.exists() {
        std::fs::rename(&dir, &old).map_err(|e| io(&dir, e))?;
    }
    std::fs::rename(&tmp, &dir).map_err(|e| io(&dir, e))?;
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(|e| io(&old, e))?;
    }
    Ok(())
}

/// What [`load`] restores.
pub struct Restored {
    /// The value network.
    pub model: ValueModel,
    /// The target network.
    pub target: ValueModel,
    /// Optimiser state tensors (apply with [`Optimizer::load_state`]).
    pub optimizer_state: Vec<(String, Tensor)>,
    /// The replay memory.
    pub memory: ReplayMemory,
    /// Progress counters.
    pub progress: Progress,
}

/// Reads the checkpoint of `run_dir`, or `None` when there is none. A checkpoint that is
/// missing only because a swap was interrupted is recovered from `checkpoint.old`.
pub fn load(run_dir: &Path) -> Result<Option<Restored>, TrainError> {
    let mut dir = checkpoint_dir(run_dir);
    if !dir.exists() {
        let old = run_dir.join("checkpoint.old");
        if old.exists() {
            dir = old;
        } else {
            return Ok(None);
        }
    }
    let (model, _) = ValueModel::load(dir.join("model.safetensors")).map_err(|e| io(&dir, e))?;
    let (target, _) = ValueModel::load(dir.join("target.safetensors")).map_err(|e| io(&dir, e))?;
    let optimizer_state = read_tensors(&dir.join("optimizer.safetensors"))?;
    let memory = ReplayMemory::from_named_tensors(read_tensors(&dir.join("replay.safetensors"))?)
        .map_err(|e| io(&dir, e))?;
    let state_path = dir.join("state.json");
    let text = std::fs::read_to_string(&state_path).map_err(|e| io(&state_path, e))?;
    let progress: Progress = serde_json::from_str(&text).map_err(|e| io(&state_path, e))?;
    Ok(Some(Restored {
        model,
        target,
        optimizer_state,
        memory,
        progress,
    }))
}

fn write_tensors(path: &Path, tensors: Vec<(String, Tensor)>) -> Result<(), TrainError> {
    let refs: Vec<(&str, &Tensor)> = tensors.iter().map(|(n, t)| (n.as_str(), t)).collect();
    Tensor::write_safetensors(&refs, path).map_err(|e| io(path, e))
}

fn read_tensors(path: &Path) -> Result<Vec<(String, Tensor)>, TrainError> {
    Tensor::read_safetensors(path).map_err(|e| io(path, e))
}
