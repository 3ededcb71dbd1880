//! Layer `train`: imitation learning from ORCA, then TD learning, with a replay memory, a
//! target network, the ε schedule, validation, checkpoints and a CSV log.
//!
//! Entry point: [`train`] with a [`TrainConfig`] (YAML in `params/train_<model>.yaml`).

mod checkpoint;
mod config;
mod explorer;
mod imitation;
mod log;
mod optimizer;
mod relabel;
mod replay;
mod schedule;
mod trainer;

pub use config::{
    ConfigError, Demonstrator, ImitationConfig, OptimizerKind, RlConfig, TargetKind, TrainConfig,
    TrainSimConfig,
};
pub use explorer::{
    mc_targets, return_targets, sample_episode, td_targets, EpisodeError, GreedyBackup,
    SampledEpisode, TimeoutTarget,
};
pub use log::{read_log, LogRow};
pub use optimizer::Optimizer;
pub use replay::ReplayMemory;
pub use schedule::{derive_seed, epsilon};
pub use trainer::{train, RunOptions, TrainSummary};

use crate::policy::nets::NetConfig;
use crate::policy::{LookaheadConfigError, ModelError};
use std::path::PathBuf;

/// Errors of the training layer: each keeps its source, so a failed run says which file,
/// setting or episode, and why.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// The configuration is invalid.
    #[error("invalid training configuration: {0}")]
    Config(#[from] ConfigError),
    /// The lookahead the configuration describes is invalid.
    #[error("invalid lookahead: {0}")]
    Lookahead(#[from] LookaheadConfigError),
    /// A network could not be built, copied or saved.
    #[error("model: {0}")]
    Model(Box<ModelError>),
    /// Weights could not be copied between networks.
    #[error("copying network weights: {0}")]
    Weights(#[from] tch::TchError),
    /// `imitation.from_model` could not be loaded.
    #[error("imitation.from_model {}: {source}", path.display())]
    FromModel {
        /// The model file.
        path: PathBuf,
        /// Why it could not be loaded.
        source: Box<ModelError>,
    },
    /// `imitation.from_model` holds another architecture than the configuration asks for.
    #[error("imitation.from_model {}: the file holds {found:?}, the configuration asks for {expected:?}", path.display())]
    FromModelMismatch {
        /// The model file.
        path: PathBuf,
        /// Its network configuration.
        found: Box<NetConfig>,
        /// The configuration's.
        expected: Box<NetConfig>,
    },
    /// An episode (demonstration, RL or validation) failed.
    #[error("episode: {0}")]
    Episode(#[from] EpisodeError),
    /// A checkpoint could not be written or read.
    #[error("checkpoint {}: {source}", path.display())]
    Checkpoint {
        /// The checkpoint path.
        path: PathBuf,
        /// What went wrong.
        source: BoxError,
    },
    /// No checkpoint to resume from.
    #[error("no checkpoint to resume from in {}", path.display())]
    NoCheckpoint {
        /// The checkpoint directory looked for.
        path: PathBuf,
    },
    /// The log could not be written or read.
    #[error("log {}: {source}", path.display())]
    Log {
        /// The log file.
        path: PathBuf,
        /// What went wrong.
        source: BoxError,
    },
    /// Another file could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
    /// The configuration could not be written out as YAML.
    #[error("writing the configuration: {0}")]
    Yaml(#[from] serde_yaml_ng::Error),
}

impl From<ModelError> for TrainError {
    fn from(e: ModelError) -> Self {
        TrainError::Model(Box::new(e))
    }
}

/// A boxed error source (file formats and I/O mixed).
pub type BoxError = Box<dyn std::error::Error + Send + Sync>;
