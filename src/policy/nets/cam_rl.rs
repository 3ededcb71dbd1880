//! CAM-RL value network (PLACEHOLDER: being written; keep `CamRlConfig`, `CamRl::new` and the
//! `ValueNet` impl signatures).

use super::{NetKind, StateBatch, ValueNet, ROBOT_DIM};
use serde::{Deserialize, Serialize};
use tch::{nn, Tensor};

/// CAM-RL dimensions (DESIGN §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CamRlConfig {
    /// GRU hidden size per direction H (default: `50`).
    pub hidden: i64,
}

impl Default for CamRlConfig {
    fn default() -> Self {
        CamRlConfig { hidden: 50 }
    }
}

/// The CAM-RL value network.
#[derive(Debug)]
pub struct CamRl {
    value: nn::Linear,
}

impl CamRl {
    /// Creates the network's variables under `p`.
    pub fn new(p: &nn::Path, cfg: &CamRlConfig) -> Self {
        let _ = cfg;
        CamRl { value: nn::linear(p / "value", ROBOT_DIM, 1, Default::default()) }
    }
}

impl ValueNet for CamRl {
    fn kind(&self) -> NetKind {
        NetKind::CamRl
    }
    fn forward(&self, batch: &StateBatch) -> Tensor {
        batch.robot.apply(&self.value).squeeze_dim(-1)
    }
}
