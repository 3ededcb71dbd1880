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

use super::nets::{self, NetConfig, NetConfigError, NetKind, StateBatch, ValueNet};
use crate::sim::{Preset, ScenarioKind};
use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};
use tch::{nn, Device, Kind, TchError, Tensor};

/// Version of the model file layout written by this build (and the newest it reads).
pub const MODEL_FORMAT_VERSION: u32 = 1;

/// Key of the `__metadata__` entry that holds the [`ModelMetadata`] JSON.
pub const METADATA_KEY: &str = "camrl";

/// libtorch's generator is process-global: hold this while seeding and drawing initial weights
/// so that two models built at once in one process cannot interleave their draws.
static INIT_LOCK: Mutex<()> = Mutex::new(());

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
    /// The `camrl` metadata is not a valid [`ModelMetadata`] or is self-contradictory.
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
        /// [`MODEL_FORMAT_VERSION`].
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
    /// The metadata passed to [`ValueModel::save`] does not describe the model.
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
        }
    }

    /// Reads the metadata of a model file without building the network (the file's structure
    /// is still checked).
    pub fn read(path: impl AsRef<Path>) -> Result<ModelMetadata, ModelError> {
        let path = path.as_ref();
        let bytes = read_bytes(path)?;
        parse_header(path, &bytes).map(|(_, meta)| meta)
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
        let _guard = INIT_LOCK.lock().unwrap_or_else(PoisonError::into_inner);
        tch::manual_seed(seed);
        Ok(Self::build(cfg))
    }

    /// Builds `cfg` (validated) in a fresh CPU `VarStore`.
    fn build(cfg: &NetConfig) -> ValueModel {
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
        let mut copy = Self::build(&self.config);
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
        let header = HashMap::from([(METADATA_KEY.to_string(), json(meta))]);
        let tensors = self.f32_tensors(path)?;
        let views = tensors
            .iter()
            .map(|(name, shape, bytes)| {
                TensorView::new(Dtype::F32, shape.clone(), bytes).map(|v| (name.as_str(), v))
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| corrupt(path, e))?;
        let bytes = safetensors::serialize(views, Some(header)).map_err(|e| corrupt(path, e))?;
        write_atomically(path, &bytes)
    }

    /// Reads a model file: rebuilds the architecture of its metadata and loads every tensor,
    /// checking names, dtypes, shapes and values.
    pub fn load(path: impl AsRef<Path>) -> Result<(ValueModel, ModelMetadata), ModelError> {
        let path = path.as_ref();
        let bytes = read_bytes(path)?;
        let (tensors, meta) = parse_header(path, &bytes)?;
        let model = Self::build(&meta.net_config);
        model.load_tensors(path, &tensors)?;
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

    /// `(name, shape, little-endian f32 bytes)` of every variable, sorted by name.
    fn f32_tensors(&self, path: &Path) -> Result<Vec<RawF32>, ModelError> {
        let vars: BTreeMap<String, Tensor> = self.vs.variables().into_iter().collect();
        vars.into_iter()
            .map(|(name, var)| {
                let t = var.detach().to_kind(Kind::Float).contiguous();
                let shape = t.size().iter().map(|&d| d as usize).collect();
                let values =
                    Vec::<f32>::try_from(t.flatten(0, -1)).map_err(|source| ModelError::Torch {
                        context: format!("reading variable `{name}`"),
                        source,
                    })?;
                check_finite(path, &name, &values)?;
                let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
                Ok((name, shape, bytes))
            })
            .collect()
    }

    fn load_tensors(&self, path: &Path, file: &SafeTensors<'_>) -> Result<(), ModelError> {
        let vars: BTreeMap<String, Tensor> = self.vs.variables().into_iter().collect();
        let in_file: BTreeSet<&str> = file.names().into_iter().collect();
        let p = || path.to_path_buf();
        if let Some(name) = vars.keys().find(|n| !in_file.contains(n.as_str())) {
            return Err(ModelError::MissingTensor {
                path: p(),
                name: name.clone(),
            });
        }
        if let Some(name) = in_file.iter().find(|n| !vars.contains_key(**n)) {
            return Err(ModelError::UnexpectedTensor {
                path: p(),
                name: name.to_string(),
            });
        }
        // Check everything before copying anything, so a bad file never leaves a half-loaded
        // model (the model is dropped on error anyway, but keep the order obvious).
        let mut sources = Vec::with_capacity(vars.len());
        for (name, var) in &vars {
            let view = file.tensor(name).map_err(|e| corrupt(path, e))?;
            if view.dtype() != Dtype::F32 {
                return Err(ModelError::WrongDtype {
                    path: p(),
                    name: name.clone(),
                    expected: format!("{:?}", Dtype::F32),
                    found: format!("{:?}", view.dtype()),
                });
            }
            let expected = var.size();
            let found = view.shape().to_vec();
            if found.len() != expected.len()
                || found.iter().zip(&expected).any(|(&f, &e)| f as i64 != e)
            {
                return Err(ModelError::WrongShape {
                    path: p(),
                    name: name.clone(),
                    expected,
                    found,
                });
            }
            let values: Vec<f32> = view
                .data()
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect();
            check_finite(path, name, &values)?;
            sources.push((var, Tensor::from_slice(&values).reshape(&expected)));
        }
        for (var, src) in sources {
            let mut var = var.shallow_clone();
            tch::no_grad(|| var.f_copy_(&src)).map_err(|source| ModelError::Torch {
                context: format!("copying tensors of `{}` into the model", path.display()),
                source,
            })?;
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
}

/// `(name, shape, little-endian f32 bytes)` of one variable.
type RawF32 = (String, Vec<usize>, Vec<u8>);

fn json<T: Serialize>(value: &T) -> String {
    // INVARIANT: our metadata and configs are plain data (string keys, no non-finite floats
    // from us), which serde_json always serialises; the fallback only guards future types.
    serde_json::to_string(value).unwrap_or_else(|e| format!("<unserialisable: {e}>"))
}

fn corrupt(path: &Path, e: impl fmt::Display) -> ModelError {
    ModelError::Corrupt {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

fn check_finite(path: &Path, name: &str, values: &[f32]) -> Result<(), ModelError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(ModelError::NonFinite {
            path: path.to_path_buf(),
            name: name.to_string(),
            index,
            value: values[index],
        }),
    }
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, ModelError> {
    std::fs::read(path).map_err(|source| match source.kind() {
        std::io::ErrorKind::NotFound => ModelError::NotFound {
            path: path.to_path_buf(),
        },
        _ => ModelError::Io {
            path: path.to_path_buf(),
            action: "read",
            source,
        },
    })
}

/// Parses the safetensors structure and the `camrl` metadata, and checks the metadata.
fn parse_header<'a>(
    path: &Path,
    bytes: &'a [u8],
) -> Result<(SafeTensors<'a>, ModelMetadata), ModelError> {
    let (_, header) = SafeTensors::read_metadata(bytes).map_err(|e| corrupt(path, e))?;
    let tensors = SafeTensors::deserialize(bytes).map_err(|e| corrupt(path, e))?;
    let text = header
        .metadata()
        .as_ref()
        .and_then(|m| m.get(METADATA_KEY))
        .ok_or_else(|| ModelError::MissingMetadata {
            path: path.to_path_buf(),
        })?;
    let bad = |reason: String| ModelError::BadMetadata {
        path: path.to_path_buf(),
        reason,
    };
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
    // Check the version before the fields: a newer layout may have changed them.
    let version = value
        .get("format_version")
        .and_then(serde_json::Value::as_u64);
    match version {
        None => {
            return Err(bad(
                "`format_version` is missing or not an integer".to_string()
            ))
        }
        Some(v) if v > u64::from(MODEL_FORMAT_VERSION) => {
            return Err(ModelError::UnsupportedVersion {
                path: path.to_path_buf(),
                found: v,
                supported: MODEL_FORMAT_VERSION,
            })
        }
        Some(_) => {}
    }
    let meta: ModelMetadata = serde_json::from_value(value).map_err(|e| bad(e.to_string()))?;
    if meta.architecture != meta.net_config.kind() {
        return Err(bad(format!(
            "`architecture` is {} but `net_config` is for {}",
            json(&meta.architecture),
            json(&meta.net_config.kind())
        )));
    }
    meta.net_config
        .validate()
        .map_err(|e| bad(format!("`net_config`: {e}")))?;
    Ok((tensors, meta))
}

/// Writes `bytes` to a temporary file beside `path`, syncs it, and renames it over `path`.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ModelError> {
    let io = |action, source| ModelError::Io {
        path: path.to_path_buf(),
        action,
        source,
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}-{nanos}", std::process::id()));
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    if let Err(source) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(io("write", source));
    }
    if let Err(source) = std::fs::rename(&tmp, path) {
        let _ = std::fs::remove_file(&tmp);
        return Err(io("rename", source));
    }
    // Make the rename itself durable; best effort (not every platform can open a directory).
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::nets::mlp::testutil::{assert_close, batch};
    use super::super::nets::{LstmRlConfig, SarlConfig};
    use super::*;

    const ALL: [NetKind; 4] = [
        NetKind::CamRl,
        NetKind::Sarl,
        NetKind::LstmRl,
        NetKind::Cadrl,
    ];

    /// `(name, dtype, shape, raw bytes)` of a tensor in a hand-made file.
    type RawTensor = (String, Dtype, Vec<usize>, Vec<u8>);

    fn meta(cfg: &NetConfig) -> ModelMetadata {
        let mut m = ModelMetadata::new(cfg, Preset::Paper, ScenarioKind::Circle, 5);
        m.training = serde_json::json!({"gamma": 0.9, "rl_lr": 0.001});
        m.git_commit = "abc123".to_string();
        m.il_episodes = 3000;
        m.rl_episodes = 10000;
        m.validation = Some(serde_json::json!({"success_rate": 0.93}));
        m.notes = "unit test".to_string();
        m
    }

    fn bits(t: &Tensor) -> Vec<u32> {
        let v = Vec::<f32>::try_from(t.flatten(0, -1)).unwrap();
        v.into_iter().map(f32::to_bits).collect()
    }

    /// A file with the given tensors (name, dtype, shape, raw bytes) and header metadata.
    fn write_raw(path: &Path, tensors: &[RawTensor], header: Option<String>) {
        let views: Vec<_> = tensors
            .iter()
            .map(|(n, d, s, b)| (n.clone(), TensorView::new(*d, s.clone(), b).unwrap()))
            .collect();
        let header = header.map(|h| HashMap::from([(METADATA_KEY.to_string(), h)]));
        std::fs::write(path, safetensors::serialize(views, header).unwrap()).unwrap();
    }

    /// The raw tensors of a fresh default model, and its metadata JSON.
    fn raw_parts(kind: NetKind) -> (Vec<RawTensor>, String) {
        let cfg = NetConfig::default_for(kind);
        let model = ValueModel::new(&cfg, 1).unwrap();
        let tensors = model
            .f32_tensors(Path::new("mem"))
            .unwrap()
            .into_iter()
            .map(|(n, s, b)| (n, Dtype::F32, s, b))
            .collect();
        (tensors, json(&meta(&cfg)))
    }

    fn load_err(path: &Path) -> (ModelError, String) {
        let err = ValueModel::load(path).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains(&path.display().to_string()),
            "message lacks the path: {msg}"
        );
        (err, msg)
    }

    #[test]
    fn save_then_load_gives_bit_identical_tensors_outputs_and_metadata() {
        let dir = tempfile::tempdir().unwrap();
        let b = batch(4, 6, 21);
        for kind in ALL {
            let cfg = NetConfig::default_for(kind);
            let model = ValueModel::new(&cfg, 42).unwrap();
            let path = dir.path().join(format!("{kind:?}.safetensors"));
            model.save(&path, &meta(&cfg)).unwrap();
            let (loaded, read_meta) = ValueModel::load(&path).unwrap();
            assert_eq!(read_meta, meta(&cfg));
            assert_eq!(ModelMetadata::read(&path).unwrap(), read_meta);
            assert_eq!(loaded.config(), &cfg);
            let (a, b_vars) = (model.variables(), loaded.variables());
            assert_eq!(
                a.keys().collect::<Vec<_>>(),
                b_vars.keys().collect::<Vec<_>>()
            );
            for (name, t) in &a {
                assert_eq!(bits(t), bits(&b_vars[name]), "{kind:?} `{name}`");
            }
            assert_close(&model.forward(&b), &loaded.forward(&b), 0.0);
        }
    }

    #[test]
    fn same_seed_gives_the_same_weights_and_other_seeds_differ() {
        let cfg = NetConfig::default_for(NetKind::Sarl);
        let same = |a: &ValueModel, b: &ValueModel| {
            let (a, b) = (a.variables(), b.variables());
            a.iter().all(|(n, t)| bits(t) == bits(&b[n]))
        };
        // Another test thread drawing from libtorch's global generator in between could make
        // one pair differ; a real seeding bug makes every pair differ.
        let deterministic = (0..3).any(|_| {
            same(
                &ValueModel::new(&cfg, 5).unwrap(),
                &ValueModel::new(&cfg, 5).unwrap(),
            )
        });
        assert!(deterministic);
        assert!(!same(
            &ValueModel::new(&cfg, 5).unwrap(),
            &ValueModel::new(&cfg, 6).unwrap()
        ));
    }

    #[test]
    fn copy_weights_from_makes_a_target_network_equal() {
        let cfg = NetConfig::default_for(NetKind::LstmRl);
        let online = ValueModel::new(&cfg, 1).unwrap();
        let mut target = ValueModel::new(&cfg, 2).unwrap();
        let b = batch(3, 4, 2);
        target.copy_weights_from(&online).unwrap();
        assert_close(&online.forward(&b), &target.forward(&b), 0.0);
        let clone = online.try_clone().unwrap();
        assert_close(&online.forward(&b), &clone.forward(&b), 0.0);
        let other = NetConfig::LstmRl(LstmRlConfig {
            hidden: 8,
            ..Default::default()
        });
        let err = target
            .copy_weights_from(&ValueModel::new(&other, 1).unwrap())
            .unwrap_err();
        assert!(matches!(err, ModelError::ConfigMismatch { .. }), "{err}");
    }

    #[test]
    fn variables_are_a_read_only_snapshot() {
        let model = ValueModel::new(&NetConfig::default_for(NetKind::Cadrl), 3).unwrap();
        let before = bits(&model.variables()["value.0.bias"]);
        let _ = model.variables()["value.0.bias"].shallow_clone().fill_(7.0);
        assert_eq!(bits(&model.variables()["value.0.bias"]), before);
        assert!(model.num_parameters() > 10_000);
    }

    #[test]
    fn save_refuses_metadata_of_another_model_and_nan_weights() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.safetensors");
        let cfg = NetConfig::default_for(NetKind::Cadrl);
        let model = ValueModel::new(&cfg, 1).unwrap();
        let wrong = meta(&NetConfig::default_for(NetKind::Sarl));
        assert!(matches!(
            model.save(&path, &wrong),
            Err(ModelError::MetadataMismatch { .. })
        ));
        let _ = tch::no_grad(|| {
            model.var_store().variables()["value.1.weight"]
                .shallow_clone()
                .fill_(f64::NAN)
        });
        let err = model.save(&path, &meta(&cfg)).unwrap_err();
        assert!(
            matches!(&err, ModelError::NonFinite { name, .. } if name == "value.1.weight"),
            "{err}"
        );
        assert!(!path.exists(), "a refused save must not leave a file");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "no temporary file left"
        );
    }

    #[test]
    fn save_overwrites_atomically_without_leftovers() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.safetensors");
        let cfg = NetConfig::default_for(NetKind::Sarl);
        ValueModel::new(&cfg, 1)
            .unwrap()
            .save(&path, &meta(&cfg))
            .unwrap();
        let second = ValueModel::new(&cfg, 2).unwrap();
        second.save(&path, &meta(&cfg)).unwrap();
        let (loaded, _) = ValueModel::load(&path).unwrap();
        let b = batch(2, 3, 1);
        assert_close(&second.forward(&b), &loaded.forward(&b), 0.0);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn wrong_shape_is_refused_naming_the_tensor_and_shapes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("shape.safetensors");
        let (mut tensors, header) = raw_parts(NetKind::Sarl);
        let t = tensors.iter_mut().find(|t| t.0 == "mlp1.0.weight").unwrap();
        t.2 = vec![150, 11];
        t.3.truncate(150 * 11 * 4);
        write_raw(&path, &tensors, Some(header));
        let (err, msg) = load_err(&path);
        assert!(
            matches!(err, ModelError::WrongShape { ref name, .. } if name == "mlp1.0.weight"),
            "{msg}"
        );
        assert!(
            msg.contains("[150, 11]") && msg.contains("[150, 12]"),
            "{msg}"
        );
    }

    #[test]
    fn missing_and_unexpected_tensors_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("names.safetensors");
        let (tensors, header) = raw_parts(NetKind::Cadrl);
        let fewer: Vec<_> = tensors
            .iter()
            .filter(|t| t.0 != "value.2.bias")
            .cloned()
            .collect();
        write_raw(&path, &fewer, Some(header.clone()));
        let (err, msg) = load_err(&path);
        assert!(
            matches!(err, ModelError::MissingTensor { ref name, .. } if name == "value.2.bias"),
            "{msg}"
        );

        let mut more = tensors.clone();
        more.push((
            "extra.weight".to_string(),
            Dtype::F32,
            vec![1],
            0f32.to_le_bytes().to_vec(),
        ));
        write_raw(&path, &more, Some(header));
        let (err, msg) = load_err(&path);
        assert!(
            matches!(err, ModelError::UnexpectedTensor { ref name, .. } if name == "extra.weight"),
            "{msg}"
        );
    }

    #[test]
    fn wrong_dtype_and_nan_weights_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("values.safetensors");
        let (tensors, header) = raw_parts(NetKind::LstmRl);
        let mut f64s = tensors.clone();
        let t = f64s.iter_mut().find(|t| t.0 == "lstm.bias_hh").unwrap();
        t.1 = Dtype::F64;
        t.3 = vec![0u8; 200 * 8];
        write_raw(&path, &f64s, Some(header.clone()));
        let (err, msg) = load_err(&path);
        assert!(
            matches!(err, ModelError::WrongDtype { ref name, .. } if name == "lstm.bias_hh"),
            "{msg}"
        );
        assert!(msg.contains("F64") && msg.contains("F32"), "{msg}");

        let mut nans = tensors;
        let t = nans.iter_mut().find(|t| t.0 == "value.3.weight").unwrap();
        t.3[8..12].copy_from_slice(&f32::NAN.to_le_bytes());
        write_raw(&path, &nans, Some(header));
        let (err, msg) = load_err(&path);
        assert!(
            matches!(err, ModelError::NonFinite { ref name, index: 2, .. } if name == "value.3.weight"),
            "{msg}"
        );
    }

    #[test]
    fn truncated_garbage_and_missing_files_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.safetensors");
        let cfg = NetConfig::default_for(NetKind::CamRl);
        ValueModel::new(&cfg, 1)
            .unwrap()
            .save(&path, &meta(&cfg))
            .unwrap();
        let full = std::fs::read(&path).unwrap();
        for cut in [full.len() - 7, 100, 5, 0] {
            std::fs::write(&path, &full[..cut]).unwrap();
            let (err, msg) = load_err(&path);
            assert!(
                matches!(err, ModelError::Corrupt { .. }),
                "cut at {cut}: {msg}"
            );
            assert!(msg.contains("truncated or corrupt"), "{msg}");
        }
        std::fs::write(
            &path,
            b"this is not a model file at all, just some text bytes",
        )
        .unwrap();
        assert!(matches!(load_err(&path).0, ModelError::Corrupt { .. }));
        let missing = dir.path().join("nope.safetensors");
        let (err, msg) = load_err(&missing);
        assert!(matches!(err, ModelError::NotFound { .. }), "{msg}");
        assert!(matches!(
            ModelMetadata::read(&missing),
            Err(ModelError::NotFound { .. })
        ));
    }

    #[test]
    fn bad_or_missing_metadata_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("meta.safetensors");
        let (tensors, header) = raw_parts(NetKind::Sarl);
        write_raw(&path, &tensors, None);
        assert!(matches!(
            load_err(&path).0,
            ModelError::MissingMetadata { .. }
        ));
        write_raw(&path, &tensors, Some("{not json".to_string()));
        assert!(matches!(load_err(&path).0, ModelError::BadMetadata { .. }));

        let mut value: serde_json::Value = serde_json::from_str(&header).unwrap();
        value["format_version"] = serde_json::json!(MODEL_FORMAT_VERSION + 1);
        write_raw(&path, &tensors, Some(value.to_string()));
        assert!(matches!(
            load_err(&path).0,
            ModelError::UnsupportedVersion { .. }
        ));

        let mut value: serde_json::Value = serde_json::from_str(&header).unwrap();
        value["architecture"] = serde_json::json!("cadrl");
        write_raw(&path, &tensors, Some(value.to_string()));
        let (err, msg) = load_err(&path);
        assert!(
            matches!(err, ModelError::BadMetadata { .. }) && msg.contains("architecture"),
            "{msg}"
        );

        let mut value: serde_json::Value = serde_json::from_str(&header).unwrap();
        value["net_config"]["mlp1_dims"] = serde_json::json!([150, -3]);
        write_raw(&path, &tensors, Some(value.to_string()));
        let (err, msg) = load_err(&path);
        assert!(
            matches!(err, ModelError::BadMetadata { .. }) && msg.contains("mlp1_dims[1]"),
            "{msg}"
        );

        // Dimensions that differ from the weights: the shape check catches them.
        let small = NetConfig::Sarl(SarlConfig {
            mlp1_dims: vec![150, 99],
            ..Default::default()
        });
        let mut value: serde_json::Value = serde_json::from_str(&header).unwrap();
        value["net_config"] = serde_json::to_value(&small).unwrap();
        write_raw(&path, &tensors, Some(value.to_string()));
        assert!(matches!(load_err(&path).0, ModelError::WrongShape { .. }));
    }
}
