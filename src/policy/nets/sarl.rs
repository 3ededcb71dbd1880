//! SARL, the social-attention baseline (Chen et al. 2019, CrowdNav's `sarl.py`), in the shared
//! batch layout of [`super`].
//!
//! Owns the network only; its training is the trainer's. Forward pass (DESIGN §4):
//! 1. pairs `[δr ; δh_i]` (12) → `mlp1` 12→150→100 (ReLU after every layer) → `e_i`;
//! 2. `e_i` → `mlp2` 100→100→50 (ReLU after every layer) → `h_i`;
//! 3. attention score `s_i` = MLP([e_i ; mean_j e_j]) 200→100→100→1 (ReLU between layers, none
//!    at the end), where the mean runs over the real humans only;
//! 4. `w` = softmax of `s` over the real humans (padding −∞, max subtracted);
//! 5. crowd = Σ_i w_i h_i (50; zero when the state has no human);
//! 6. V = MLP([δr ; crowd]) 55→150→100→100→1.
//!
//! Every step is symmetric in the humans, so the value does not depend on their order.
//!
//! Training: [`ValueNet::mse_backward`] is a fused step with a hand-derived backward
//! (`sarl/backward.rs`), held to autograd by its unit tests.

use super::mlp::{layer_dims, masked_mean, masked_softmax, robot_human_pairs, Mlp};
use super::{NetKind, StateBatch, ValueNet, HUMAN_DIM, ROBOT_DIM};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use tch::nn::{self, Module};
use tch::{Kind, TchError, Tensor};

mod backward;

/// SARL dimensions (DESIGN §4; the CrowdNav defaults).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SarlConfig {
    /// Output sizes of `mlp1` on the 12-value pair (default: `[150, 100]`; each in `1..=1024`,
    /// at least one). ReLU after every layer; the last size is `e_i`'s.
    pub mlp1_dims: Vec<i64>,
    /// Output sizes of `mlp2` on `e_i` (default: `[100, 50]`; each in `1..=1024`, at least
    /// one). ReLU after every layer; the last size is the crowd feature's.
    pub mlp2_dims: Vec<i64>,
    /// Hidden sizes of the attention MLP, which ends in one score (default: `[100, 100]`; each
    /// in `1..=1024`, may be empty).
    pub attention_hidden: Vec<i64>,
    /// Hidden sizes of the value MLP on `[δr ; crowd]`, which ends in one value (default:
    /// `[150, 100, 100]`; each in `1..=1024`, may be empty).
    pub value_hidden: Vec<i64>,
    /// Feed the mean of `e` over the humans to the attention beside `e_i` (default: `true`, as
    /// CrowdNav's `with_global_state`).
    pub with_global_state: bool,
}

impl Default for SarlConfig {
    fn default() -> Self {
        SarlConfig {
            mlp1_dims: vec![150, 100],
            mlp2_dims: vec![100, 50],
            attention_hidden: vec![100, 100],
            value_hidden: vec![150, 100, 100],
            with_global_state: true,
        }
    }
}

/// The SARL value network.
#[derive(Debug)]
pub struct Sarl {
    mlp1: Mlp,
    mlp2: Mlp,
    attention: Mlp,
    value: Mlp,
    crowd_dim: i64,
    with_global_state: bool,
    /// Tape and buffers of the fused training step (`sarl/backward.rs`), reused between calls.
    train: RefCell<backward::Train>,
}

impl Sarl {
    /// Creates the network's variables under `p` (`mlp1.…`, `mlp2.…`, `attention.…`,
    /// `value.…`). `cfg` must be valid ([`super::NetConfig::validate`]).
    pub fn new(p: &nn::Path, cfg: &SarlConfig) -> Self {
        let pair = ROBOT_DIM + HUMAN_DIM;
        let e_dim = last_or(&cfg.mlp1_dims, pair);
        let crowd_dim = last_or(&cfg.mlp2_dims, e_dim);
        let att_in = if cfg.with_global_state {
            2 * e_dim
        } else {
            e_dim
        };
        Sarl {
            mlp1: Mlp::new(&(p / "mlp1"), &layer_dims(pair, &cfg.mlp1_dims, None), true),
            mlp2: Mlp::new(
                &(p / "mlp2"),
                &layer_dims(e_dim, &cfg.mlp2_dims, None),
                true,
            ),
            attention: Mlp::new(
                &(p / "attention"),
                &layer_dims(att_in, &cfg.attention_hidden, Some(1)),
                false,
            ),
            value: Mlp::new(
                &(p / "value"),
                &layer_dims(ROBOT_DIM + crowd_dim, &cfg.value_hidden, Some(1)),
                false,
            ),
            crowd_dim,
            with_global_state: cfg.with_global_state,
            train: RefCell::new(backward::Train::default()),
        }
    }

    /// Values `[B]` and attention weights `[B, N]` (zero on padding and for human-less states).
    fn values_and_weights(&self, batch: &StateBatch) -> (Tensor, Tensor) {
        let size = batch.mask.size();
        let (b, n) = (size[0], size[1]);
        let (crowd, weights) = if n == 0 {
            // No human anywhere in the batch: crowd = 0 (and reductions over an empty axis
            // would fail).
            let crowd = Tensor::zeros([b, self.crowd_dim], (Kind::Float, batch.robot.device()));
            let weights = Tensor::zeros([b, 0], (Kind::Float, batch.robot.device()));
            (crowd, weights)
        } else {
            let e = robot_human_pairs(batch).apply(&self.mlp1);
            let h = e.apply(&self.mlp2);
            let att_in = if self.with_global_state {
                let mean = masked_mean(&e, &batch.mask).unsqueeze(1).expand_as(&e);
                Tensor::cat(&[&e, &mean], 2)
            } else {
                e.shallow_clone()
            };
            let scores = att_in.apply(&self.attention).squeeze_dim(-1);
            let weights = masked_softmax(&scores, &batch.mask);
            let crowd = (weights.unsqueeze(-1) * h).sum_dim_intlist(1, false, None::<Kind>);
            (crowd, weights)
        };
        let joint = Tensor::cat(&[&batch.robot, &crowd], 1);
        (self.value.forward(&joint).squeeze_dim(-1), weights)
    }
}

/// The last element of `dims`, or `fallback` when empty (configs are validated non-empty).
fn last_or(dims: &[i64], fallback: i64) -> i64 {
    dims.last().copied().unwrap_or(fallback)
}

impl ValueNet for Sarl {
    fn kind(&self) -> NetKind {
        NetKind::Sarl
    }

    fn forward(&self, batch: &StateBatch) -> Tensor {
        self.values_and_weights(batch).0
    }

    fn forward_with_attention(&self, batch: &StateBatch) -> (Tensor, Option<Tensor>) {
        let (values, weights) = self.values_and_weights(batch);
        (values, Some(weights))
    }

    /// The fused training step (`sarl/backward.rs`) on the CPU; `None` (autograd) for
    /// anything it does not cover.
    fn mse_backward(&self, batch: &StateBatch, targets: &Tensor) -> Option<Result<f64, TchError>> {
        self.fused_mse_backward(batch, targets)
    }
}

#[cfg(test)]
mod tests {
    use super::super::mlp::testutil::{
        assert_all_grads_nonzero_except, assert_close, batch, emptied_row, padded, permuted,
    };
    use super::*;
    use tch::{nn::VarStore, Device};

    fn net() -> (VarStore, Sarl) {
        let vs = VarStore::new(Device::Cpu);
        let net = Sarl::new(&vs.root(), &SarlConfig::default());
        (vs, net)
    }

    #[test]
    fn output_is_one_value_per_state_for_0_1_and_10_humans() {
        let (_vs, net) = net();
        for n in [0, 1, 10] {
            let b = batch(4, n, 3);
            assert_eq!(net.forward(&b).size(), [4], "n = {n}");
            let (_, att) = net.forward_with_attention(&b);
            assert_eq!(att.unwrap().size(), [4, n]);
        }
    }

    #[test]
    fn zero_humans_means_zero_crowd_feature() {
        let (_vs, net) = net();
        let b = batch(3, 0, 4);
        let crowd = Tensor::zeros([3, 50], (Kind::Float, Device::Cpu));
        let expected = net
            .value
            .forward(&Tensor::cat(&[&b.robot, &crowd], 1))
            .squeeze_dim(-1);
        assert_close(&net.forward(&b), &expected, 0.0);
    }

    #[test]
    fn a_state_without_real_humans_gets_the_zero_human_value() {
        let (_vs, net) = net();
        let b = emptied_row(&padded(&batch(3, 4, 12), 2), 1);
        let (values, att) = net.forward_with_attention(&b);
        let alone = net.forward(&batch(3, 0, 12));
        assert_close(&values.get(1), &alone.get(1), 1e-6);
        assert_eq!(
            att.unwrap().get(1).abs().sum(Kind::Float).double_value(&[]),
            0.0
        );
    }

    #[test]
    fn value_is_invariant_to_permuting_humans() {
        let (_vs, net) = net();
        let b = batch(5, 6, 7);
        assert_close(
            &net.forward(&b),
            &net.forward(&permuted(&b, &[3, 0, 5, 1, 4, 2])),
            1e-5,
        );
    }

    #[test]
    fn attention_sums_to_one_over_real_humans_and_is_zero_on_padding() {
        let (_vs, net) = net();
        let b = padded(&batch(5, 4, 8), 3);
        let (_, att) = net.forward_with_attention(&b);
        let att = att.unwrap();
        let sums = (&att * &b.mask).sum_dim_intlist(1, false, None::<Kind>);
        assert_close(&sums, &Tensor::ones([5], (Kind::Float, Device::Cpu)), 1e-5);
        let on_padding = (&att * (b.mask.ones_like() - &b.mask))
            .abs()
            .max()
            .double_value(&[]);
        assert_eq!(on_padding, 0.0);
    }

    #[test]
    fn padding_does_not_change_the_value() {
        let (_vs, net) = net();
        let b = batch(4, 5, 9);
        assert_close(&net.forward(&b), &net.forward(&padded(&b, 4)), 1e-5);
    }

    #[test]
    fn gradients_reach_every_parameter() {
        let (vs, net) = net();
        // Padding and a state without humans must not poison the gradients with NaN.
        let b = emptied_row(&padded(&batch(6, 5, 10), 2), 0);
        net.forward(&b).sum(Kind::Float).backward();
        // The attention score's last bias shifts every score alike: the softmax cancels it.
        assert_all_grads_nonzero_except(&vs, |name| name == "attention.2.bias");
    }
}
