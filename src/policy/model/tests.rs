//! Model file tests: round trips, and every way a file can be refused.
use super::file::{encode_variables, json};
use super::*;
use crate::policy::nets::mlp::testutil::{assert_close, batch};
use crate::policy::nets::{LstmRlConfig, SarlConfig};
use safetensors::tensor::{Dtype, TensorView};
use std::collections::HashMap;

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
    let tensors = encode_variables(model.var_store(), Path::new("mem"))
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
        // One metadata value: `meta` stamps the current second, which may tick in between.
        let written = meta(&cfg);
        model.save(&path, &written).unwrap();
        let (loaded, read_meta) = ValueModel::load(&path).unwrap();
        assert_eq!(read_meta, written);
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
