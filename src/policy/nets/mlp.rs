//! Shared building blocks of the value networks: a multi-layer perceptron, the per-human
//! pairwise input `[δr ; δh_m]`, and the masked reductions over the humans axis.
//!
//! Owns nothing network-specific: every architecture (SARL, LSTM-RL, CADRL, CAM-RL) composes
//! these. Data flow inside a baseline:
//! 1. [`robot_human_pairs`] broadcasts `δr` over the humans: `[B, N, 12]`;
//! 2. an [`Mlp`] maps each pair (its last axis) to features;
//! 3. [`masked_mean`] / [`masked_softmax`] reduce over the humans, ignoring padding.

use super::StateBatch;
use tch::{nn, Kind, Tensor};

/// A stack of linear layers with ReLU between them (and, optionally, after the last one).
///
/// Variables are named `<path>.<i>.weight` and `<path>.<i>.bias`, `i = 0, 1, ...`, with tch's
/// default initialisation (Kaiming-uniform weights, `U(±1/√fan_in)` biases, as PyTorch).
#[derive(Debug)]
pub struct Mlp {
    layers: Vec<nn::Linear>,
    relu_last: bool,
}

impl Mlp {
    /// Creates `dims.len() - 1` layers `dims[0] → dims[1] → … → dims[last]` under `p`.
    ///
    /// `relu_last` adds a ReLU after the last layer (SARL's `mlp1`/`mlp2` have it, value heads
    /// do not). `dims` must hold at least two positive sizes (configs are validated first, see
    /// [`super::NetConfig::validate`]).
    pub fn new(p: &nn::Path, dims: &[i64], relu_last: bool) -> Mlp {
        let layers = dims
            .windows(2)
            .enumerate()
            .map(|(i, w)| nn::linear(p / i.to_string(), w[0], w[1], Default::default()))
            .collect();
        Mlp { layers, relu_last }
    }

    /// Number of linear layers.
    pub fn depth(&self) -> usize {
        self.layers.len()
    }
}

impl super::backward::DenseLayers for Mlp {
    fn dense_layers(&self) -> Option<Vec<(&Tensor, &Tensor)>> {
        self.layers
            .iter()
            .map(|l| Some((&l.ws, l.bs.as_ref()?)))
            .collect()
    }

    fn relu_last(&self) -> bool {
        self.relu_last
    }
}

impl nn::Module for Mlp {
    fn forward(&self, xs: &Tensor) -> Tensor {
        let last = self.layers.len().saturating_sub(1);
        let mut x = xs.shallow_clone();
        for (i, layer) in self.layers.iter().enumerate() {
            x = x.apply(layer);
            if i < last || self.relu_last {
                x = x.relu();
            }
        }
        x
    }
}

/// `dims = [input, hidden..., output]` as one vector (helper for the configs' hidden lists).
pub fn layer_dims(input: i64, hidden: &[i64], output: Option<i64>) -> Vec<i64> {
    let mut dims = Vec::with_capacity(hidden.len() + 2);
    dims.push(input);
    dims.extend_from_slice(hidden);
    dims.extend(output);
    dims
}

/// The baselines' per-human input `[δr ; δh_m]`: `[B, N, 5 + 7]` (robot state broadcast over the
/// humans axis). Padded slots get `[δr ; 0⁷]`; callers mask them.
pub fn robot_human_pairs(batch: &StateBatch) -> Tensor {
    let (b, n) = humans_shape(batch);
    let robot = batch
        .robot
        .unsqueeze(1)
        .expand([b, n, batch.robot.size()[1]], false);
    Tensor::cat(&[robot, batch.humans.shallow_clone()], 2)
}

/// `(B, N)` of a batch, read from its mask (`[B, N]`).
pub fn humans_shape(batch: &StateBatch) -> (i64, i64) {
    let size = batch.mask.size();
    // INVARIANT: `StateBatch::mask` is `[B, N]` by the layout contract of `nets`.
    assert_eq!(
        size.len(),
        2,
        "StateBatch::mask must be [B, N], got {size:?}"
    );
    (size[0], size[1])
}

/// Boolean `[B, N]`: true where the slot holds a real human.
pub fn real_humans(mask: &Tensor) -> Tensor {
    mask.gt(0.5)
}

/// Mean of `x: [B, N, F]` over the real humans of each state: `[B, F]`; zeros where a state has
/// no human.
pub fn masked_mean(x: &Tensor, mask: &Tensor) -> Tensor {
    let m = mask.to_kind(x.kind()).unsqueeze(-1);
    let sum = (x * &m).sum_dim_intlist(1, false, None::<Kind>);
    let count = m.sum_dim_intlist(1, false, None::<Kind>).clamp_min(1.0);
    sum / count
}

/// Softmax of `scores: [B, N]` (or `[B, N, F]`, per feature) over the humans axis (dim 1), with
/// padding at −∞ and the maximum subtracted first. A state with no human gets all-zero weights
/// (so a weighted sum with them is zero). `N` must be positive.
pub fn masked_softmax(scores: &Tensor, mask: &Tensor) -> Tensor {
    let mut real = real_humans(mask);
    while real.dim() < scores.dim() {
        real = real.unsqueeze(-1);
    }
    let masked = scores.masked_fill(&real.logical_not(), f64::NEG_INFINITY);
    // A row of padding only has max −∞; use 0 there so that exp(−∞ − 0) = 0, not NaN.
    let max = masked.amax(1, true).detach();
    let max = max.masked_fill(&max.isinf(), 0.0);
    let exp = (masked - max).exp() * real.to_kind(scores.kind());
    let sum = exp
        .sum_dim_intlist(1, true, None::<Kind>)
        .clamp_min(f64::from(f32::MIN_POSITIVE));
    exp / sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::nn::Module;
    use tch::Device;

    #[test]
    fn mlp_has_relu_only_where_asked() {
        let vs = nn::VarStore::new(Device::Cpu);
        let with = Mlp::new(&(vs.root() / "a"), &[3, 4, 2], true);
        let without = Mlp::new(&(vs.root() / "b"), &[3, 4, 2], false);
        assert_eq!(with.depth(), 2);
        let x = Tensor::from_slice(&[1.0f32, -2.0, 3.0]).reshape([1, 3]);
        assert!(with.forward(&x).min().double_value(&[]) >= 0.0);
        assert_eq!(without.forward(&x).size(), [1, 2]);
        let names: Vec<String> = vs.variables().into_keys().collect();
        assert!(names.contains(&"a.1.weight".to_string()), "{names:?}");
    }

    #[test]
    fn masked_softmax_ignores_padding_and_handles_empty_rows() {
        let scores = Tensor::from_slice(&[5.0f32, 1.0, 2.0, 9.0, 9.0, 9.0]).reshape([2, 3]);
        let mask = Tensor::from_slice(&[0.0f32, 1.0, 1.0, 0.0, 0.0, 0.0]).reshape([2, 3]);
        let w = masked_softmax(&scores, &mask);
        let w: Vec<f32> = Vec::try_from(w.flatten(0, -1)).unwrap();
        assert_eq!(w[0], 0.0);
        assert!((w[1] + w[2] - 1.0).abs() < 1e-6);
        assert!(w[2] > w[1]);
        assert_eq!(&w[3..], &[0.0, 0.0, 0.0]);
    }

    #[test]
    fn masked_mean_counts_real_humans_only() {
        let x = Tensor::from_slice(&[100.0f32, 2.0, 4.0]).reshape([1, 3, 1]);
        let mask = Tensor::from_slice(&[0.0f32, 1.0, 1.0]).reshape([1, 3]);
        assert_eq!(masked_mean(&x, &mask).double_value(&[0, 0]), 3.0);
    }
}

/// Deterministic batches and assertions shared by the networks' unit tests.
#[cfg(test)]
pub(crate) mod testutil {
    use super::super::{StateBatch, HUMAN_DIM, ROBOT_DIM};
    use rand::{rngs::StdRng, Rng, SeedableRng};
    use tch::{nn::VarStore, Kind, Tensor};

    fn uniform(rng: &mut StdRng, len: usize, lo: f32, hi: f32) -> Vec<f32> {
        (0..len).map(|_| rng.random_range(lo..hi)).collect()
    }

    /// `b` states with `n` real humans each, values drawn from `seed` (not from libtorch's RNG).
    pub fn batch(b: i64, n: i64, seed: u64) -> StateBatch {
        let mut rng = StdRng::seed_from_u64(seed);
        let robot = uniform(&mut rng, (b * ROBOT_DIM) as usize, -2.0, 2.0);
        let humans = uniform(&mut rng, (b * n * HUMAN_DIM) as usize, -4.0, 4.0);
        StateBatch {
            robot: Tensor::from_slice(&robot).reshape([b, ROBOT_DIM]),
            humans: Tensor::from_slice(&humans).reshape([b, n, HUMAN_DIM]),
            mask: Tensor::ones([b, n], (Kind::Float, tch::Device::Cpu)),
        }
    }

    /// `batch` with `k` padding slots (zeros, mask 0) added at the front.
    pub fn padded(batch: &StateBatch, k: i64) -> StateBatch {
        let size = batch.humans.size();
        let opts = (Kind::Float, tch::Device::Cpu);
        StateBatch {
            robot: batch.robot.copy(),
            humans: Tensor::cat(
                &[&Tensor::zeros([size[0], k, size[2]], opts), &batch.humans],
                1,
            ),
            mask: Tensor::cat(&[&Tensor::zeros([size[0], k], opts), &batch.mask], 1),
        }
    }

    /// `batch` with the humans reordered: slot `i` gets the old slot `perm[i]`.
    pub fn permuted(batch: &StateBatch, perm: &[i64]) -> StateBatch {
        let index = Tensor::from_slice(perm);
        StateBatch {
            robot: batch.robot.copy(),
            humans: batch.humans.index_select(1, &index),
            mask: batch.mask.index_select(1, &index),
        }
    }

    /// `batch` with every human of state `row` turned into padding (mask 0, zeros).
    pub fn emptied_row(batch: &StateBatch, row: i64) -> StateBatch {
        let keep = Tensor::ones_like(&batch.mask);
        let _ = keep.get(row).fill_(0.0);
        StateBatch {
            robot: batch.robot.copy(),
            humans: &batch.humans * keep.unsqueeze(-1),
            mask: &batch.mask * &keep,
        }
    }

    /// Panics unless `a` and `b` have the same shape and differ by at most `tol` anywhere.
    pub fn assert_close(a: &Tensor, b: &Tensor, tol: f64) {
        assert_eq!(a.size(), b.size());
        if a.numel() == 0 {
            return;
        }
        let diff = (a - b).abs().max().double_value(&[]);
        assert!(
            diff <= tol,
            "max |a - b| = {diff} > {tol}\na = {a}\nb = {b}"
        );
    }

    /// Panics unless every variable of `vs` has a gradient with a non-zero entry.
    pub fn assert_all_grads_nonzero(vs: &VarStore) {
        assert_all_grads_nonzero_except(vs, |_| false);
    }

    /// As [`assert_all_grads_nonzero`], but the variables `analytic_zero` names must have a
    /// finite gradient that is zero up to rounding (e.g. the bias of a score that a softmax
    /// shifts away: its exact gradient is 0, its computed one a few ulps either way).
    pub fn assert_all_grads_nonzero_except(vs: &VarStore, analytic_zero: impl Fn(&str) -> bool) {
        let mut vars: Vec<_> = vs.variables().into_iter().collect();
        vars.sort_by(|a, b| a.0.cmp(&b.0));
        for (name, var) in vars {
            let grad = var.grad();
            assert!(grad.defined(), "`{name}` has no gradient");
            let finite = grad.isfinite().all().int64_value(&[]) == 1;
            assert!(finite, "`{name}` has a non-finite gradient");
            let norm = grad.abs().sum(Kind::Float).double_value(&[]);
            if analytic_zero(&name) {
                assert!(
                    norm < 1e-4,
                    "`{name}` should have a zero gradient, has {norm}"
                );
            } else {
                assert!(norm > 0.0, "`{name}` has an all-zero gradient");
            }
        }
    }
}
