//! The safetensors side of model files: encoding variables, parsing and checking the header
//! and tensors, and the atomic write. [`super::ValueModel`] drives it.

use super::{ModelError, ModelMetadata, METADATA_KEY, MODEL_FORMAT_VERSION};
use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt;
use std::io::Write;
use std::path::Path;
use tch::{nn, Kind, Tensor};

/// The safetensors bytes of every variable of `vs` (F32, by name) with `metadata_json` under
/// [`METADATA_KEY`]; non-finite weights are refused.
pub(super) fn serialize(
    vs: &nn::VarStore,
    path: &Path,
    metadata_json: String,
) -> Result<Vec<u8>, ModelError> {
    let header = HashMap::from([(METADATA_KEY.to_string(), metadata_json)]);
    let tensors = encode_variables(vs, path)?;
    let views = tensors
        .iter()
        .map(|(name, shape, bytes)| {
            TensorView::new(Dtype::F32, shape.clone(), bytes).map(|v| (name.as_str(), v))
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| corrupt(path, e))?;
    safetensors::serialize(views, Some(header)).map_err(|e| corrupt(path, e))
}

/// `(name, shape, little-endian f32 bytes)` of every variable, sorted by name.
pub(super) fn encode_variables(vs: &nn::VarStore, path: &Path) -> Result<Vec<RawF32>, ModelError> {
    let vars: BTreeMap<String, Tensor> = vs.variables().into_iter().collect();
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

/// Checks every tensor of `file` against the variables of `vs` (names, dtype, shape, finite
/// values), then copies them in.
pub(super) fn load_into(
    vs: &nn::VarStore,
    path: &Path,
    file: &SafeTensors<'_>,
) -> Result<(), ModelError> {
    let vars: BTreeMap<String, Tensor> = vs.variables().into_iter().collect();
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

/// `(name, shape, little-endian f32 bytes)` of one variable.
pub(super) type RawF32 = (String, Vec<usize>, Vec<u8>);

pub(super) fn json<T: Serialize>(value: &T) -> String {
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

pub(super) fn read_bytes(path: &Path) -> Result<Vec<u8>, ModelError> {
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
pub(super) fn parse_header<'a>(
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
pub(super) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ModelError> {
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
