//! Model files: a value network's variables plus the metadata that says how to rebuild it.
//!
//! Owns [`ValueModel`] (a CPU `VarStore` and the network built in it) and its file format; the
//! trainer's checkpoints (optimizer state, replay memory) are not here. A model file is a
//! safetensors file:
//! 1. every variable as `F32`, under its `VarStore` name (e.g. `value.0.weight`);
//! 2. the header's `__metadata__` holds one key, `camrl`, whose value is the JSON of a
//!    [`ModelMetadata`] (architecture and dimensions, preset, training config, commit, episodes,
//!    validation metrics).
//!
//! Saving writes a temporary file beside the target, syncs it and renames it over the target,
//! so a crash never leaves half a file. Loading parses the header, rebuilds the architecture
//! from the metadata, and checks every tensor (missing, unexpected, dtype, shape, non-finite
//! values) before copying it in; every failure is a [`ModelError`] naming the file and tensor.

mod error;
mod file;
#[cfg(test)]
mod tests;

pub use error::ModelError;

use super::nets::{self, NetConfig, NetKind, StateBatch, ValueNet};
use crate::sim::{Preset, ScenarioKind};
use file::json;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;
use std::sync::{Mutex, PoisonError};
use tch::{nn, Device, Tensor};

/// Version of the model file layout written by this build (and the newest it reads).
pub const MODEL_FORMAT_VERSION: u32 = 1;

/// Key of the `__metadata__` entry that holds the [`ModelMetadata`] JSON.
pub const METADATA_KEY: &str = "camrl";

/// libtorch's generator is process-global: hold this while seeding and drawing initial weights
/// so that two models built at once in one process cannot interleave their draws.
static INIT_LOCK: Mutex<()> = Mutex::new(());

/// What a model file records beside its weights (the `camrl` header entry, as JSON).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelMetadata {
    /// File layout version ([`MODEL_FORMAT_VERSION`] when written by this build).
    pub format_version: u32,
    /// The architecture (must equal `net_config`'s).
    pub architecture: NetKind,
    /// Architecture and dimensions: what [`ValueModel::load`] rebuilds.
    pub net_config: NetConfig,
    /// Simulator preset trained on.
    pub preset: Preset,
    /// Scenario trained on.
    pub scenario: ScenarioKind,
    /// Number of humans trained with.
    pub n_humans: usize,
    /// The full training configuration, as the trainer serialises it (`null` when unknown).
    pub training: serde_json::Value,
    /// `git` commit of the code that trained the model (empty when unknown).
    pub git_commit: String,
    /// Imitation-learning episodes run.
    pub il_episodes: u64,
    /// RL episodes run.
    pub rl_episodes: u64,
    /// Final validation metrics, if validated.
    #[serde(default)]
    pub validation: Option<serde_json::Value>,
    /// Creation time, seconds since the Unix epoch.
    pub created_unix: u64,
    /// Free-form notes.
    #[serde(default)]
    pub notes: String,
    /// The lookahead the network was trained with (γ, reward reading), which a policy built
    /// from this file must use; `None` in files written before it was recorded: then the
    /// preset's ([`ModelMetadata::lookahead_config`]).
    #[serde(default)]
    pub lookahead: Option<crate::policy::LookaheadConfig>,
}

impl ModelMetadata {
    /// Metadata for a network of `net_config` trained on `preset`/`scenario` with `n_humans`,
    /// created now; training details empty (fill the public fields in).
    pub fn new(
        net_config: &NetConfig,
        preset: Preset,
        scenario: ScenarioKind,
        n_humans: usize,
    ) -> Self {
        let created_unix = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        ModelMetadata {
            format_version: MODEL_FORMAT_VERSION,
            architecture: net_config.kind(),
            net_config: net_config.clone(),
            preset,
            scenario,
            n_humans,
            training: serde_json::Value::Null,
            git_commit: String::new(),
            il_episodes: 0,
            rl_episodes: 0,
            validation: None,
            created_unix,
            notes: String::new(),
            lookahead: None,
        }
    }

    /// The lookahead a policy built from this file uses: the recorded one, or for older files
    /// the default with the reward of the preset trained on.
    pub fn lookahead_config(&self) -> crate::policy::LookaheadConfig {
        self.lookahead.clone().unwrap_or_else(|| {
            crate::policy::LookaheadConfig::for_sim(&crate::sim::SimConfig::preset(self.preset))
        })
    }

    /// Reads the metadata of a model file without building the network (the file's structure
    /// is still checked).
    pub fn read(path: impl AsRef<Path>) -> Result<ModelMetadata, ModelError> {
        let path = path.as_ref();
        let bytes = file::read_bytes(path)?;
        file::parse_header(path, &bytes).map(|(_, meta)| meta)
    }
}

/// A value network with its variables: what the trainer trains, the navigator runs and model
/// files hold. Always on the CPU.
pub struct ValueModel {
    vs: nn::VarStore,
    net: Box<dyn ValueNet>,
    config: NetConfig,
}

impl fmt::Debug for ValueModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ValueModel")
            .field("config", &self.config)
            .field("parameters", &self.num_parameters())
            .finish()
    }
}

impl ValueModel {
    /// Builds the network of `cfg` with weights drawn after `tch::manual_seed(seed)`: the same
    /// `(cfg, seed)` gives the same weights, provided no other thread draws from libtorch's
    /// global generator meanwhile (models built through here are serialised by a lock).
    pub fn new(cfg: &NetConfig, seed: i64) -> Result<ValueModel, ModelError> {
        cfg.validate()?;
        Ok(Self::build(cfg, Some(seed)))
    }

    /// Builds `cfg` (validated) in a fresh CPU `VarStore`, after seeding libtorch if asked.
    fn build(cfg: &NetConfig, seed: Option<i64>) -> ValueModel {
        // Unseeded builds (load, clone) take the lock too: their draws would otherwise land
        // between another thread's seeding and its build.
        let _guard = INIT_LOCK.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(seed) = seed {
            tch::manual_seed(seed);
        }
        let vs = nn::VarStore::new(Device::Cpu);
        let net = nets::build(&vs.root(), cfg);
        ValueModel {
            vs,
            net,
            config: cfg.clone(),
        }
    }

    /// The network.
    pub fn net(&self) -> &dyn ValueNet {
        self.net.as_ref()
    }

    /// Architecture and dimensions.
    pub fn config(&self) -> &NetConfig {
        &self.config
    }

    /// The variables' store (for building an optimizer: `opt.build(model.var_store(), lr)`).
    pub fn var_store(&self) -> &nn::VarStore {
        &self.vs
    }

    /// Stops (`false`) or resumes (`true`) gradient tracking of every variable, e.g. for a
    /// target network.
    pub fn set_trainable(&mut self, trainable: bool) {
        if trainable {
            self.vs.unfreeze();
        } else {
            self.vs.freeze();
        }
    }

    /// A snapshot of every variable by name (detached copies: changing them does not change
    /// the model).
    pub fn variables(&self) -> BTreeMap<String, Tensor> {
        self.vs
            .variables()
            .into_iter()
            .map(|(name, t)| (name, t.detach().copy()))
            .collect()
    }

    /// Number of scalar parameters.
    pub fn num_parameters(&self) -> i64 {
        self.vs
            .variables()
            .values()
            .map(Tensor::numel)
            .map(|n| n as i64)
            .sum()
    }

    /// Copies every weight of `other` into this model (the target-network sync). Both must have
    /// the same configuration.
    pub fn copy_weights_from(&mut self, other: &ValueModel) -> Result<(), ModelError> {
        if self.config != other.config {
            return Err(ModelError::ConfigMismatch {
                source_config: json(&other.config),
                target_config: json(&self.config),
            });
        }
        self.vs.copy(&other.vs).map_err(|source| ModelError::Torch {
            context: "copying weights between models".to_string(),
            source,
        })
    }

    /// A new model with the same configuration and a copy of the weights.
    pub fn try_clone(&self) -> Result<ValueModel, ModelError> {
        let mut copy = Self::build(&self.config, None);
        copy.copy_weights_from(self)?;
        Ok(copy)
    }

    /// Writes the model and `meta` to `path` (atomically: temporary file, sync, rename).
    ///
    /// `meta` must describe this model (`architecture`, `net_config`); non-finite weights are
    /// refused, since such a file could not be loaded.
    pub fn save(&self, path: impl AsRef<Path>, meta: &ModelMetadata) -> Result<(), ModelError> {
        let path = path.as_ref();
        self.check_metadata(path, meta)?;
        let bytes = file::serialize(&self.vs, path, json(meta))?;
        file::write_atomically(path, &bytes)
    }

    /// Reads a model file: rebuilds the architecture of its metadata and loads every tensor,
    /// checking names, dtypes, shapes and values.
    pub fn load(path: impl AsRef<Path>) -> Result<(ValueModel, ModelMetadata), ModelError> {
        let path = path.as_ref();
        let bytes = file::read_bytes(path)?;
        let (tensors, meta) = file::parse_header(path, &bytes)?;
        let model = Self::build(&meta.net_config, None);
        file::load_into(&model.vs, path, &tensors)?;
        Ok((model, meta))
    }

    fn check_metadata(&self, path: &Path, meta: &ModelMetadata) -> Result<(), ModelError> {
        let mismatch = |field, model: String, metadata: String| ModelError::MetadataMismatch {
            path: path.to_path_buf(),
            field,
            model,
            metadata,
        };
        if meta.net_config != self.config {
            return Err(mismatch(
                "net_config",
                json(&self.config),
                json(&meta.net_config),
            ));
        }
        if meta.architecture != self.config.kind() {
            return Err(mismatch(
                "architecture",
                json(&self.config.kind()),
                json(&meta.architecture),
            ));
        }
        Ok(())
    }
}

impl ValueNet for ValueModel {
    fn kind(&self) -> NetKind {
        self.net.kind()
    }

    fn forward(&self, batch: &StateBatch) -> Tensor {
        self.net.forward(batch)
    }

    fn forward_with_attention(&self, batch: &StateBatch) -> (Tensor, Option<Tensor>) {
        self.net.forward_with_attention(batch)
    }

    fn forward_unfused(&self, batch: &StateBatch) -> Tensor {
        self.net.forward_unfused(batch)
    }

    fn mse_backward(
        &self,
        batch: &StateBatch,
        targets: &Tensor,
    ) -> Option<Result<f64, tch::TchError>> {
        self.net.mse_backward(batch, targets)
    }
}
