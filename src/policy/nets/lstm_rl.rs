//! LSTM-RL, the recurrent baseline (Everett et al. 2018, CrowdNav's `lstm_rl.py`), in the shared
//! batch layout of [`super`].
//!
//! Owns the network only. Forward pass (DESIGN §4):
//! 1. pairs `[δr ; δh_t]` (12) in the batch order: farthest first, the closest last, so the
//!    closest human has the last word on the state;
//! 2. input projection of all steps at once: `X W_ihᵀ + b_ih + b_hh` (one matmul);
//! 3. an LSTM cell (PyTorch's gate order i, f, g, o) from `h = c = 0`; a padded step leaves
//!    `h` and `c` unchanged, so padding (at the front, or anywhere) has no effect;
//! 4. V = MLP([δr ; h_last]) 55→150→100→100→1. Zero humans: `h = 0`.
//!
//! The cell is written on raw ops rather than `nn::lstm` so that the mask can gate each step.

use super::mlp::{layer_dims, robot_human_pairs, Mlp};
use super::{NetKind, StateBatch, ValueNet, HUMAN_DIM, ROBOT_DIM};
use serde::{Deserialize, Serialize};
use tch::nn::{self, Module};
use tch::{Kind, Tensor};

/// LSTM-RL dimensions (DESIGN §4; the CrowdNav defaults).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LstmRlConfig {
    /// LSTM hidden size (default: `50`, range `1..=1024`).
    pub hidden: i64,
    /// Hidden sizes of the value MLP on `[δr ; h]`, which ends in one value (default:
    /// `[150, 100, 100]`; each in `1..=1024`, may be empty).
    pub value_hidden: Vec<i64>,
}

impl Default for LstmRlConfig {
    fn default() -> Self {
        LstmRlConfig {
            hidden: 50,
            value_hidden: vec![150, 100, 100],
        }
    }
}

/// The LSTM-RL value network.
#[derive(Debug)]
pub struct LstmRl {
    /// `[4H, 12]`, gates stacked i, f, g, o (PyTorch layout).
    w_ih: Tensor,
    /// `[4H, H]`.
    w_hh: Tensor,
    /// `[4H]`.
    b_ih: Tensor,
    /// `[4H]`.
    b_hh: Tensor,
    value: Mlp,
    hidden: i64,
}

impl LstmRl {
    /// Creates the network's variables under `p` (`lstm.weight_ih`, `lstm.weight_hh`,
    /// `lstm.bias_ih`, `lstm.bias_hh`, `value.…`), the LSTM initialised as PyTorch's,
    /// `U(±1/√H)`. `cfg` must be valid ([`super::NetConfig::validate`]).
    pub fn new(p: &nn::Path, cfg: &LstmRlConfig) -> Self {
        let h = cfg.hidden;
        let bound = 1.0 / (h as f64).sqrt();
        let init = nn::Init::Uniform {
            lo: -bound,
            up: bound,
        };
        let lstm = p / "lstm";
        LstmRl {
            w_ih: lstm.var("weight_ih", &[4 * h, ROBOT_DIM + HUMAN_DIM], init),
            w_hh: lstm.var("weight_hh", &[4 * h, h], init),
            b_ih: lstm.var("bias_ih", &[4 * h], init),
            b_hh: lstm.var("bias_hh", &[4 * h], init),
            value: Mlp::new(
                &(p / "value"),
                &layer_dims(ROBOT_DIM + h, &cfg.value_hidden, Some(1)),
                false,
            ),
            hidden: h,
        }
    }

    /// The final hidden state `[B, H]` after the real humans of each state (zeros without any).
    pub fn encode_humans(&self, batch: &StateBatch) -> Tensor {
        let size = batch.mask.size();
        let (b, n) = (size[0], size[1]);
        let opts = (Kind::Float, batch.robot.device());
        let mut h = Tensor::zeros([b, self.hidden], opts);
        let mut c = Tensor::zeros([b, self.hidden], opts);
        if n == 0 {
            return h;
        }
        // One matmul for the input side of every step: [B, N, 4H].
        let x_proj = robot_human_pairs(batch).matmul(&self.w_ih.tr()) + &self.b_ih + &self.b_hh;
        let w_hh_t = self.w_hh.tr();
        for t in 0..n {
            let gates = x_proj.select(1, t) + h.matmul(&w_hh_t);
            let g = gates.chunk(4, 1);
            let (i, f, cand, o) = (g[0].sigmoid(), g[1].sigmoid(), g[2].tanh(), g[3].sigmoid());
            let c_new = f * &c + i * cand;
            let h_new = o * c_new.tanh();
            // Padding keeps the state: s ← s + m·(s' − s).
            let m = batch.mask.select(1, t).unsqueeze(1);
            c = &c + &m * (c_new - &c);
            h = &h + &m * (h_new - &h);
        }
        h
    }
}

impl ValueNet for LstmRl {
    fn kind(&self) -> NetKind {
        NetKind::LstmRl
    }

    fn forward(&self, batch: &StateBatch) -> Tensor {
        let joint = Tensor::cat(&[batch.robot.shallow_clone(), self.encode_humans(batch)], 1);
        self.value.forward(&joint).squeeze_dim(-1)
    }
}

#[cfg(test)]
mod tests {
    use super::super::mlp::testutil::{
        assert_all_grads_nonzero, assert_close, batch, emptied_row, padded, permuted,
    };
    use super::*;
    use tch::{nn::VarStore, Device};

    fn net() -> (VarStore, LstmRl) {
        let vs = VarStore::new(Device::Cpu);
        let net = LstmRl::new(&vs.root(), &LstmRlConfig::default());
        (vs, net)
    }

    #[test]
    fn output_is_one_value_per_state_for_0_1_and_10_humans() {
        let (_vs, net) = net();
        for n in [0, 1, 10] {
            assert_eq!(net.forward(&batch(4, n, 3)).size(), [4], "n = {n}");
        }
        assert_eq!(net.forward(&batch(1, 3, 3)).size(), [1]);
    }

    #[test]
    fn zero_humans_means_zero_hidden_state() {
        let (_vs, net) = net();
        let b = emptied_row(&batch(3, 4, 4), 1);
        let h = net.encode_humans(&b);
        assert_eq!(h.get(1).abs().max().double_value(&[]), 0.0);
        assert!(h.get(0).abs().max().double_value(&[]) > 0.0);
        assert_close(
            &net.encode_humans(&batch(3, 0, 4)),
            &Tensor::zeros([3, 50], (Kind::Float, Device::Cpu)),
            0.0,
        );
    }

    #[test]
    fn matches_torch_lstm_on_real_humans() {
        // Same weights through libtorch's own LSTM: the raw cell must agree with it.
        let vs = VarStore::new(Device::Cpu);
        let net = LstmRl::new(&vs.root(), &LstmRlConfig::default());
        let b = batch(3, 5, 11);
        let x = robot_human_pairs(&b);
        let zeros = Tensor::zeros([1, 3, 50], (Kind::Float, Device::Cpu));
        let hx = [&zeros, &zeros];
        let params = [&net.w_ih, &net.w_hh, &net.b_ih, &net.b_hh];
        let (_, h_n, _) = x.lstm(&hx, &params, true, 1, 0.0, false, false, true);
        assert_close(&net.encode_humans(&b), &h_n.squeeze_dim(0), 1e-5);
    }

    #[test]
    fn order_matters_but_padding_does_not() {
        let (_vs, net) = net();
        let b = batch(4, 5, 9);
        assert_close(&net.forward(&b), &net.forward(&padded(&b, 3)), 1e-5);
        let swapped = net.forward(&permuted(&b, &[4, 1, 2, 3, 0]));
        assert!((net.forward(&b) - swapped).abs().max().double_value(&[]) > 1e-6);
    }

    #[test]
    fn gradients_reach_every_parameter() {
        let (vs, net) = net();
        // Padding and a state without humans must not poison the gradients with NaN.
        let b = emptied_row(&padded(&batch(6, 5, 10), 2), 0);
        net.forward(&b).sum(Kind::Float).backward();
        assert_all_grads_nonzero(&vs);
    }
}
