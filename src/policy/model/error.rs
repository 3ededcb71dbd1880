//! [`ModelError`]: every way building, saving or loading a model can fail, each naming the file
//! and, where one is at fault, the tensor.

use super::METADATA_KEY;
use crate::policy::nets::NetConfigError;
use std::path::PathBuf;
use tch::TchError;

/// Errors of model construction and model files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The network configuration is invalid.
    #[error("invalid network configuration: {0}")]
    InvalidConfig(#[from] NetConfigError),
    /// The model file does not exist.
    #[error("model file `{}` not found", path.display())]
    NotFound {
        /// The file.
        path: PathBuf,
    },
    /// Reading or writing the file failed.
    #[error("cannot {action} model file `{}`: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done (`read`, `write`, `rename`).
        action: &'static str,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a valid safetensors file (truncated, corrupt, or not a model at all).
    #[error("model file `{}` is not a valid safetensors file (truncated or corrupt?): {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What the parser reported.
        reason: String,
    },
    /// The header has no `camrl` metadata entry.
    #[error("model file `{}` has no `{METADATA_KEY}` metadata in its header (not a camrl model?)", path.display())]
    MissingMetadata {
        /// The file.
        path: PathBuf,
    },
    /// The `camrl` metadata is not a valid [`ModelMetadata`](crate::policy::ModelMetadata) or is self-contradictory.
    #[error("model file `{}` has invalid `{METADATA_KEY}` metadata: {reason}", path.display())]
    BadMetadata {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The file was written by a newer format.
    #[error("model file `{}` has format version {found}; this build reads up to {supported}", path.display())]
    UnsupportedVersion {
        /// The file.
        path: PathBuf,
        /// Version in the file.
        found: u64,
        /// [`super::MODEL_FORMAT_VERSION`].
        supported: u32,
    },
    /// The architecture needs a tensor the file lacks.
    #[error("model file `{}` lacks tensor `{name}` needed by its architecture", path.display())]
    MissingTensor {
        /// The file.
        path: PathBuf,
        /// Variable name.
        name: String,
    },
    /// The file holds a tensor the architecture does not have.
    #[error("model file `{}` has unexpected tensor `{name}` (not part of its architecture)", path.display())]
    UnexpectedTensor {
        /// The file.
        path: PathBuf,
        /// Tensor name in the file.
        name: String,
    },
    /// A tensor's shape differs from the architecture's.
    #[error("model file `{}`: tensor `{name}` has shape {found:?}, expected {expected:?}", path.display())]
    WrongShape {
        /// The file.
        path: PathBuf,
        /// Tensor name.
        name: String,
        /// Shape the architecture needs.
        expected: Vec<i64>,
        /// Shape in the file.
        found: Vec<usize>,
    },
    /// A tensor is not `F32`.
    #[error("model file `{}`: tensor `{name}` has dtype {found}, expected {expected}", path.display())]
    WrongDtype {
        /// The file.
        path: PathBuf,
        /// Tensor name.
        name: String,
        /// Dtype required (`F32`).
        expected: String,
        /// Dtype in the file.
        found: String,
    },
    /// A tensor holds NaN or infinity (refused when loading and when saving).
    #[error("model file `{}`: tensor `{name}` has non-finite value {value} at flat index {index}", path.display())]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// Tensor name.
        name: String,
        /// Flat index of the first non-finite element.
        index: usize,
        /// The value.
        value: f32,
    },
    /// The metadata passed to [`super::ValueModel::save`] does not describe the model.
    #[error("cannot save `{}`: metadata {field} is {metadata}, but the model's is {model}", path.display())]
    MetadataMismatch {
        /// The file.
        path: PathBuf,
        /// Field that differs (`architecture`, `net_config`).
        field: &'static str,
        /// The model's value (JSON).
        model: String,
        /// The metadata's value (JSON).
        metadata: String,
    },
    /// Two models have different architectures or dimensions.
    #[error("cannot copy weights: source network is {source_config}, target is {target_config}")]
    ConfigMismatch {
        /// Source configuration (JSON).
        source_config: String,
        /// Target configuration (JSON).
        target_config: String,
    },
    /// libtorch failed.
    #[error("libtorch failed while {context}: {source}")]
    Torch {
        /// What was being done.
        context: String,
        /// The libtorch error.
        source: TchError,
    },
}
