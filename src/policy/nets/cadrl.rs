//! CADRL, the pairwise baseline (Chen et al. 2017), in the shared batch layout of [`super`].
//!
//! Owns the network only. Forward pass (DESIGN §4):
//! 1. pairs `[δr ; δh_i]` (12) for every human;
//! 2. one MLP 12→150→100→100→1 scores each pair (ReLU between layers, none at the end);
//! 3. V = the minimum over the real humans: the most dangerous human decides.
//!
//! Zero humans (decision): V = MLP([δr ; 0⁷]), the value of the robot paired with an all-zero
//! "human". This is what CrowdNav's CADRL sees when its human list is padded with zeros, and it
//! keeps the value defined and differentiable for every state. A state whose slots are all
//! padding gets the same value as one with no slot at all.

use super::mlp::{layer_dims, real_humans, robot_human_pairs, Mlp};
use super::{NetKind, StateBatch, ValueNet, HUMAN_DIM, ROBOT_DIM};
use serde::{Deserialize, Serialize};
use tch::nn::{self, Module};
use tch::{Kind, Tensor};

/// CADRL dimensions (DESIGN §4).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CadrlConfig {
    /// Hidden sizes of the pairwise value MLP, which ends in one value (default:
    /// `[150, 100, 100]`; each in `1..=1024`, may be empty).
    pub value_hidden: Vec<i64>,
}

impl Default for CadrlConfig {
    fn default() -> Self {
        CadrlConfig {
            value_hidden: vec![150, 100, 100],
        }
    }
}

/// The CADRL value network.
#[derive(Debug)]
pub struct Cadrl {
    value: Mlp,
}

impl Cadrl {
    /// Creates the network's variables under `p` (`value.…`). `cfg` must be valid
    /// ([`super::NetConfig::validate`]).
    pub fn new(p: &nn::Path, cfg: &CadrlConfig) -> Self {
        let dims = layer_dims(ROBOT_DIM + HUMAN_DIM, &cfg.value_hidden, Some(1));
        Cadrl {
            value: Mlp::new(&(p / "value"), &dims, false),
        }
    }

    /// `[B]`: the MLP on `[δr ; 0⁷]`, the value of a state without humans.
    fn empty_value(&self, batch: &StateBatch) -> Tensor {
        let b = batch.robot.size()[0];
        let zeros = Tensor::zeros([b, HUMAN_DIM], (Kind::Float, batch.robot.device()));
        self.value
            .forward(&Tensor::cat(&[&batch.robot, &zeros], 1))
            .squeeze_dim(-1)
    }
}

impl ValueNet for Cadrl {
    fn kind(&self) -> NetKind {
        NetKind::Cadrl
    }

    fn forward(&self, batch: &StateBatch) -> Tensor {
        let empty = self.empty_value(batch);
        if batch.mask.size()[1] == 0 {
            return empty;
        }
        let real = real_humans(&batch.mask);
        let pair_values = robot_human_pairs(batch).apply(&self.value).squeeze_dim(-1);
        let min = pair_values
            .masked_fill(&real.logical_not(), f64::INFINITY)
            .amin(1, false);
        // `where_self` routes no gradient to the +∞ of an all-padding row.
        min.where_self(&real.any_dim(1, false), &empty)
    }
}

#[cfg(test)]
mod tests {
    use super::super::mlp::testutil::{
        assert_all_grads_nonzero, assert_close, batch, emptied_row, padded, permuted,
    };
    use super::*;
    use tch::{nn::VarStore, Device};

    fn net() -> (VarStore, Cadrl) {
        let vs = VarStore::new(Device::Cpu);
        let net = Cadrl::new(&vs.root(), &CadrlConfig::default());
        (vs, net)
    }

    #[test]
    fn output_is_one_value_per_state_for_0_1_and_10_humans() {
        let (_vs, net) = net();
        for n in [0, 1, 10] {
            assert_eq!(net.forward(&batch(4, n, 3)).size(), [4], "n = {n}");
        }
    }

    #[test]
    fn value_is_the_minimum_over_humans() {
        let (_vs, net) = net();
        let b = batch(3, 4, 5);
        let pairs = robot_human_pairs(&b).apply(&net.value).squeeze_dim(-1);
        assert_close(&net.forward(&b), &pairs.amin(1, false), 0.0);
    }

    #[test]
    fn zero_humans_pairs_the_robot_with_a_zero_human() {
        let (_vs, net) = net();
        let b = batch(3, 0, 6);
        let expected = net.empty_value(&b);
        assert_close(&net.forward(&b), &expected, 0.0);
        // A state whose slots are all padding gets that same value.
        let full = emptied_row(&batch(3, 4, 6), 2);
        assert_close(&net.forward(&full).get(2), &expected.get(2), 1e-6);
    }

    #[test]
    fn value_is_invariant_to_permuting_humans_and_to_padding() {
        let (_vs, net) = net();
        let b = batch(5, 6, 7);
        assert_close(
            &net.forward(&b),
            &net.forward(&permuted(&b, &[5, 3, 1, 0, 2, 4])),
            1e-5,
        );
        assert_close(&net.forward(&b), &net.forward(&padded(&b, 4)), 1e-5);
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
