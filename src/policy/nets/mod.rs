//! Value networks behind one trait: CAM-RL (the paper's) and the baselines SARL, LSTM-RL, CADRL.
//!
//! Every network maps a batch of agent-centric joint states to one value per state. The batch
//! layout is shared so that the lookahead and the trainer never care which network they drive:
//! - `robot`: `[B, 5]` = δr = [d_g, v_pref, v_x, v_y, r] (eq. 4);
//! - `humans`: `[B, N, 7]` = δh = [p_x, p_y, v_x, v_y, r_m, d_m, r_m + r], sorted by
//!   decreasing distance (closest last); padded slots are zeros;
//! - `mask`: `[B, N]`, 1.0 for a real human, 0.0 for padding. `N` may be 0.

pub mod cadrl;
pub mod cam_rl;
pub mod lstm_rl;
pub mod sarl;

use tch::Tensor;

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
}
