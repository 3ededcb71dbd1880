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
mod replay;
mod schedule;
mod trainer;

pub use config::{
    ConfigError, ImitationConfig, OptimizerKind, RlConfig, TrainConfig, TrainSimConfig,
};
pub use explorer::{
    return_targets, sample_episode, td_targets, GreedyBackup, SampledEpisode, TimeoutTarget,
};
pub use log::{read_log, LogRow};
pub use optimizer::Optimizer;
pub use replay::ReplayMemory;
pub use schedule::{derive_seed, epsilon};
pub use trainer::{train, RunOptions, TrainSummary};

/// Errors of the training layer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// The configuration is invalid.
    #[error("invalid training configuration: {0}")]
    Config(String),
    /// A network could not be built, copied or saved.
    #[error("model: {0}")]
    Model(String),
    /// An episode failed.
    #[error("episode: {0}")]
    Episode(String),
    /// A checkpoint could not be written or read.
    #[error("checkpoint {path}: {reason}")]
    Checkpoint {
        /// The checkpoint path.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// The log could not be written or read.
    #[error("log {path}: {reason}")]
    Log {
        /// The log file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// Another file could not be written.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        reason: String,
    },
}
