//! Value networks behind one trait: CAM-RL (the paper's) and the baselines SARL, LSTM-RL, CADRL.
//!
//! Every network maps a batch of agent-centric joint states to one value per state. The batch
//! layout is shared so that the lookahead and the trainer never care which network they drive:
//! - `robot`: `[B, 5]` = δr = [d_g, v_pref, v_x, v_y, r] (eq. 4);
//! - `humans`: `[B, N, 7]` = δh = [p_x, p_y, v_x, v_y, r_m, d_m, r_m + r], sorted by
//!   decreasing distance (closest last); padded slots are zeros;
//! - `mask`: `[B, N]`, 1.0 for a real human, 0.0 for padding. `N` may be 0.

pub(crate) mod backward;
pub mod cadrl;
pub mod cam_rl;
pub mod gru;
pub mod lstm_rl;
pub mod mlp;
pub mod sarl;

use crate::range::{Range, RangeError};
use serde::{Deserialize, Serialize};
use tch::{nn, TchError, Tensor};

pub use cadrl::{Cadrl, CadrlConfig};
pub use cam_rl::{CamRl, CamRlConfig};
pub use lstm_rl::{LstmRl, LstmRlConfig};
pub use sarl::{Sarl, SarlConfig};

/// Length of the robot state δr.
pub const ROBOT_DIM: i64 = 5;
/// Length of one human state δh.
pub const HUMAN_DIM: i64 = 7;

/// A batch of joint states (see the module docs for the layout). All tensors are `f32`, CPU.
#[derive(Debug)]
pub struct StateBatch {
    /// `[B, 5]` robot states.
    pub robot: Tensor,
    /// `[B, N, 7]` human states, closest last.
    pub humans: Tensor,
    /// `[B, N]` 1.0 for real humans, 0.0 for padding.
    pub mask: Tensor,
}

/// Which architecture a network is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NetKind {
    /// The paper's network: Bi-GRU over humans, robot GRU, κ = h ⊙ r, MLP interactions, softmax attention.
    CamRl,
    /// Social attention (Chen et al. 2019).
    Sarl,
    /// LSTM over humans sorted by distance (Everett et al. 2018).
    LstmRl,
    /// MLP on the robot and one human, value = min over humans (Chen et al. 2017).
    Cadrl,
}

/// A value network: joint states in, one value per state out.
pub trait ValueNet: Send {
    /// The architecture.
    fn kind(&self) -> NetKind;
    /// Values `[B]` of the batch (training mode: gradients flow).
    fn forward(&self, batch: &StateBatch) -> Tensor;
    /// Values `[B]` and, where the network has one, attention `[B, N]` over humans summing to
    /// one over the real humans of each state (for markers and plots).
    fn forward_with_attention(&self, batch: &StateBatch) -> (Tensor, Option<Tensor>) {
        (self.forward(batch), None)
    }
    /// Values `[B]` computed with plain tch ops only, whatever the grad mode: what
    /// [`ValueNet::forward`] computes, without the fused no-grad path of networks that have one
    /// (CAM-RL's `CamRl::infer`). The yardstick of `camrl bench`; the default is `forward`.
    fn forward_unfused(&self, batch: &StateBatch) -> Tensor {
        self.forward(batch)
    }
    /// A fused training step, where the network has one: the loss mean((V − targets)²) of
    /// the batch (`targets` `[B]`, V = [`ValueNet::forward`]) with its gradient
    /// **accumulated** into every parameter's `.grad()` exactly as `loss.backward()` would
    /// (call the optimiser's `zero_grad` first, as for autograd). `None`: not available for
    /// this network or input; the caller then runs autograd. Faster than autograd because the
    /// backward is written by hand (CAM-RL: `cam_rl/backward.rs`, SARL: `sarl/backward.rs`;
    /// shared pieces in `backward.rs`).
    fn mse_backward(
        &self,
        _batch: &StateBatch,
        _targets: &Tensor,
    ) -> Option<Result<f64, TchError>> {
        None
    }
}

/// Largest layer size a configuration may ask for (the defaults are 50–150). It guards against
/// absurd sizes in a model file's metadata: the network is built before its tensors can be
/// checked, and CAM-RL at H = 1024 already holds about 20 M parameters.
pub const MAX_LAYER_DIM: i64 = 1024;

/// The valid layer sizes, `[1, MAX_LAYER_DIM]`, as the crate's one range type.
pub const LAYER_DIM: Range = Range::closed(1.0, MAX_LAYER_DIM as f64);

/// Most hidden layers one list of a configuration may have (the defaults have 1–3). Same
/// reason: a model file whose metadata listed 160 layers of 1024 made its reader allocate
/// 0.8 GB before refusing the file, 10 000 layers would be 40 GB — a crash of the node, not an
/// error.
pub const MAX_LAYERS: usize = 16;

/// The architecture and dimensions of a value network: what [`build`] needs, and what a model
/// file records. Serialised with the architecture as a tag beside the dimensions, e.g.
/// `{"architecture": "sarl", "mlp1_dims": [150, 100], ...}`; missing dimensions of the
/// baselines take their defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "architecture", rename_all = "snake_case")]
pub enum NetConfig {
    /// The paper's network.
    CamRl(CamRlConfig),
    /// Social attention baseline.
    Sarl(SarlConfig),
    /// LSTM baseline.
    LstmRl(LstmRlConfig),
    /// Pairwise-MLP baseline.
    Cadrl(CadrlConfig),
}

impl Default for NetConfig {
    /// CAM-RL with its default dimensions.
    fn default() -> Self {
        NetConfig::default_for(NetKind::CamRl)
    }
}

/// An invalid [`NetConfig`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NetConfigError {
    /// A layer size is outside [`LAYER_DIM`].
    #[error("{architecture:?}: `{field}` = {} is outside {}", error.value, error.range)]
    DimOutOfRange {
        /// Architecture of the configuration.
        architecture: NetKind,
        /// Field (with index for lists, e.g. `mlp1_dims[1]`).
        field: String,
        /// The value and [`LAYER_DIM`] (named `layer size`).
        error: RangeError,
    },
    /// CAM-RL's own check failed.
    #[error("CamRl: {0}")]
    CamRl(#[from] cam_rl::CamRlConfigError),
    /// A list of layer sizes is longer than [`MAX_LAYERS`].
    #[error("{architecture:?}: `{field}` lists {len} layers, at most {max} are allowed")]
    TooManyLayers {
        /// Architecture of the configuration.
        architecture: NetKind,
        /// Field name.
        field: &'static str,
        /// Its number of layers.
        len: usize,
        /// Upper bound ([`MAX_LAYERS`]).
        max: usize,
    },
    /// A list of layer sizes that must produce features is empty.
    #[error("{architecture:?}: `{field}` must list at least one layer size")]
    EmptyLayers {
        /// Architecture of the configuration.
        architecture: NetKind,
        /// Field name.
        field: &'static str,
    },
}

impl NetConfig {
    /// The configuration's architecture.
    pub fn kind(&self) -> NetKind {
        match self {
            NetConfig::CamRl(_) => NetKind::CamRl,
            NetConfig::Sarl(_) => NetKind::Sarl,
            NetConfig::LstmRl(_) => NetKind::LstmRl,
            NetConfig::Cadrl(_) => NetKind::Cadrl,
        }
    }

    /// The default dimensions (DESIGN §4) of an architecture.
    pub fn default_for(kind: NetKind) -> NetConfig {
        match kind {
            NetKind::CamRl => NetConfig::CamRl(CamRlConfig::default()),
            NetKind::Sarl => NetConfig::Sarl(SarlConfig::default()),
            NetKind::LstmRl => NetConfig::LstmRl(LstmRlConfig::default()),
            NetKind::Cadrl => NetConfig::Cadrl(CadrlConfig::default()),
        }
    }

    /// Checks every layer size against `1..=MAX_LAYER_DIM` and every list against
    /// [`MAX_LAYERS`]. For CAM-RL, whose config lives in
    /// [`cam_rl`], that is [`CamRlConfig::validate`] plus the upper bound on every integer of
    /// its serialised form (including list entries).
    pub fn validate(&self) -> Result<(), NetConfigError> {
        let arch = self.kind();
        let check = |field: String, value: i64| {
            LAYER_DIM
                .check("layer size", value as f64)
                .map_err(|error| NetConfigError::DimOutOfRange {
                    architecture: arch,
                    field,
                    error,
                })
        };
        let check_len = |field: &'static str, dims: &[i64]| {
            if dims.len() > MAX_LAYERS {
                return Err(NetConfigError::TooManyLayers {
                    architecture: arch,
                    field,
                    len: dims.len(),
                    max: MAX_LAYERS,
                });
            }
            Ok(())
        };
        let check_list = |field: &'static str, dims: &[i64], non_empty: bool| {
            check_len(field, dims)?;
            if non_empty && dims.is_empty() {
                return Err(NetConfigError::EmptyLayers {
                    architecture: arch,
                    field,
                });
            }
            dims.iter()
                .enumerate()
                .try_for_each(|(i, &d)| check(format!("{field}[{i}]"), d))
        };
        match self {
            NetConfig::CamRl(c) => {
                check_len("interaction_dims", &c.interaction_dims)?;
                check_len("value_dims", &c.value_dims)?;
                check_len("score_dims", &c.score_dims)?;
                c.validate()?;
                // `CamRlConfig::validate` checks the lower bound; the upper one is ours.
                let json = serde_json::to_value(c).unwrap_or(serde_json::Value::Null);
                check_json_ints(&json, "", &check)
            }
            NetConfig::Sarl(c) => {
                check_list("mlp1_dims", &c.mlp1_dims, true)?;
                check_list("mlp2_dims", &c.mlp2_dims, true)?;
                check_list("attention_hidden", &c.attention_hidden, false)?;
                check_list("value_hidden", &c.value_hidden, false)
            }
            NetConfig::LstmRl(c) => {
                check("hidden".to_string(), c.hidden)?;
                check_list("value_hidden", &c.value_hidden, false)
            }
            NetConfig::Cadrl(c) => check_list("value_hidden", &c.value_hidden, false),
        }
    }
}

/// Applies `check` to every integer inside `value` (the fields of a serialised config).
fn check_json_ints(
    value: &serde_json::Value,
    field: &str,
    check: &dyn Fn(String, i64) -> Result<(), NetConfigError>,
) -> Result<(), NetConfigError> {
    use serde_json::Value;
    match value {
        Value::Number(n) if n.is_i64() || n.is_u64() => {
            check(field.to_string(), n.as_i64().unwrap_or(i64::MAX))
        }
        Value::Array(items) => items
            .iter()
            .enumerate()
            .try_for_each(|(i, v)| check_json_ints(v, &format!("{field}[{i}]"), check)),
        Value::Object(map) => map.iter().try_for_each(|(k, v)| {
            let name = if field.is_empty() {
                k.clone()
            } else {
                format!("{field}.{k}")
            };
            check_json_ints(v, &name, check)
        }),
        _ => Ok(()),
    }
}

/// Builds the network of `cfg` with its variables under `p`.
///
/// `cfg` should have passed [`NetConfig::validate`]: libtorch panics on a non-positive size.
/// [`crate::policy::ValueModel::new`] validates for you.
pub fn build(p: &nn::Path, cfg: &NetConfig) -> Box<dyn ValueNet> {
    match cfg {
        NetConfig::CamRl(c) => Box::new(CamRl::new(p, c)),
        NetConfig::Sarl(c) => Box::new(Sarl::new(p, c)),
        NetConfig::LstmRl(c) => Box::new(LstmRl::new(p, c)),
        NetConfig::Cadrl(c) => Box::new(Cadrl::new(p, c)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::{nn::VarStore, Device};

    const ALL: [NetKind; 4] = [
        NetKind::CamRl,
        NetKind::Sarl,
        NetKind::LstmRl,
        NetKind::Cadrl,
    ];

    #[test]
    fn net_config_round_trips_through_json_and_yaml_with_its_tag() {
        for kind in ALL {
            let cfg = NetConfig::default_for(kind);
            assert_eq!(cfg.kind(), kind);
            let json = serde_json::to_value(&cfg).unwrap();
            assert_eq!(json["architecture"], serde_json::to_value(kind).unwrap());
            assert_eq!(serde_json::from_value::<NetConfig>(json).unwrap(), cfg);
            let yaml = serde_yaml_ng::to_string(&cfg).unwrap();
            assert_eq!(serde_yaml_ng::from_str::<NetConfig>(&yaml).unwrap(), cfg);
        }
    }

    #[test]
    fn baseline_dimensions_default_when_missing_and_unknown_fields_are_rejected() {
        let cfg: NetConfig =
            serde_yaml_ng::from_str("architecture: lstm_rl\nhidden: 32\n").unwrap();
        assert_eq!(
            cfg,
            NetConfig::LstmRl(LstmRlConfig {
                hidden: 32,
                ..Default::default()
            })
        );
        let bad = serde_yaml_ng::from_str::<NetConfig>("architecture: sarl\nmlp9_dims: [3]\n");
        assert!(bad.unwrap_err().to_string().contains("mlp9_dims"));
        assert!(serde_yaml_ng::from_str::<NetConfig>("architecture: resnet\n").is_err());
    }

    #[test]
    fn validate_names_the_bad_field() {
        let cfg = NetConfig::Sarl(SarlConfig {
            mlp2_dims: vec![100, 0],
            ..Default::default()
        });
        let err = cfg.validate().unwrap_err();
        assert!(err.to_string().contains("mlp2_dims[1]"), "{err}");
        let cfg = NetConfig::Sarl(SarlConfig {
            mlp1_dims: vec![],
            ..Default::default()
        });
        assert!(matches!(
            cfg.validate(),
            Err(NetConfigError::EmptyLayers {
                field: "mlp1_dims",
                ..
            })
        ));
        let cfg = NetConfig::LstmRl(LstmRlConfig {
            hidden: 1 << 20,
            ..Default::default()
        });
        assert!(matches!(
            cfg.validate(),
            Err(NetConfigError::DimOutOfRange { .. })
        ));
        let cfg = NetConfig::Cadrl(CadrlConfig {
            value_hidden: vec![8; MAX_LAYERS + 1],
        });
        let err = cfg.validate().unwrap_err();
        assert!(
            matches!(err, NetConfigError::TooManyLayers { field: "value_hidden", len, .. } if len == MAX_LAYERS + 1),
            "{err}"
        );
        let cfg = NetConfig::CamRl(CamRlConfig {
            value_dims: vec![8; MAX_LAYERS + 1],
            ..Default::default()
        });
        assert!(matches!(
            cfg.validate(),
            Err(NetConfigError::TooManyLayers {
                field: "value_dims",
                ..
            })
        ));
        let cfg = NetConfig::Cadrl(CadrlConfig {
            value_hidden: vec![8; MAX_LAYERS],
        });
        assert!(cfg.validate().is_ok());
        let cam = |hidden| {
            NetConfig::CamRl(CamRlConfig {
                hidden,
                ..Default::default()
            })
        };
        assert!(matches!(cam(0).validate(), Err(NetConfigError::CamRl(_))));
        let err = cam(1 << 20).validate().unwrap_err();
        assert!(
            matches!(&err, NetConfigError::DimOutOfRange { field, .. } if field == "hidden"),
            "{err}"
        );
        for kind in ALL {
            NetConfig::default_for(kind).validate().unwrap();
        }
    }

    #[test]
    fn build_makes_each_architecture() {
        let b = mlp::testutil::batch(3, 4, 1);
        for kind in ALL {
            let vs = VarStore::new(Device::Cpu);
            let net = build(&vs.root(), &NetConfig::default_for(kind));
            assert_eq!(net.kind(), kind);
            assert_eq!(net.forward(&b).size(), [3]);
        }
    }
}
