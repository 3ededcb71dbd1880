//! CAM-RL value network (eq. 9–13 of the paper, literal reading; DESIGN §4, `docs/model.md`).
//!
//! How it works, for a batch of joint states (robot `[B, 5]`, humans `[B, N, 7]` closest last,
//! mask `[B, N]`), with H the GRU size per direction:
//! 1. robot GRU, one step from a zero state on δr, hidden 2H → r_o `[B, 2H]` (eq. 9, fused:
//!    one linear layer plus gates, [`ZeroStateGruCell`]);
//! 2. Bi-GRU over the humans in their sorted order, hidden H per direction → h_o,i `[2H]`
//!    (eq. 9, fused both directions, [`BiGru`]); padded steps leave the state unchanged;
//! 3. κ_i = h_o,i ⊙ r_o (initial human–robot interaction);
//! 4. β_i = ψ_hr(κ_i), MLP 2H → 150 → 2H with ReLU between layers (eq. 10), over all humans of
//!    all states in one matrix product per layer;
//! 5. α = softmax of κ over the humans axis, per feature (eq. 11), padding masked out; the
//!    scalar ablation instead scores each human with an MLP(κ_i) → 1;
//! 6. λ = Σ_i β_i ⊙ α_i (eq. 12), 0 when a state has no humans;
//! 7. V = χ_v([λ ; r_o]), MLP 4H → 150 → 100 → 100 → 1 with ReLU between layers (eq. 13).
//!
//! Two paths compute the same function:
//! - with gradients enabled (training): tensor ops only, so autograd sees everything
//!   ([`BiGru::forward`], ≈ 9 tensor ops per human step);
//! - under `tch::no_grad` on CPU (lookahead, TD targets, evaluation): [`CamRl::infer`] keeps
//!   the matrix products in libtorch but fuses every elementwise stage (GRU gates, κ, the
//!   softmax weights, λ, attention) into single passes over host buffers.
//!
//! They agree within float rounding (tested to 1e-5). Performance note: `benches/decision.rs`
//! measures one 81-action decision.
//!
//! Variable names (the model file's tensor names): `human_gru.{w_ih,w_hh,b_ih,b_hh}_{fwd,bwd}`,
//! `robot_gru.{w_ih,b_ih,b_hh}`, `psi_hr.{i}.{weight,bias}`, `chi_v.{i}.{weight,bias}` and, for
//! the scalar ablation only, `attention_score.{i}.{weight,bias}`.

use super::gru::{BiGru, ZeroStateGruCell};
use super::{NetKind, StateBatch, ValueNet, HUMAN_DIM, ROBOT_DIM};
use crate::range::{Range, RangeError};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use tch::{nn, Kind, TchError, Tensor};

mod backward;
mod fused;

use fused::Host;

/// How the attention weights α are formed (eq. 11).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttentionKind {
    /// The paper's literal reading: softmax of κ over humans, separately per feature (default).
    #[default]
    PerFeature,
    /// Ablation: one score per human, score_i = MLP(κ_i), softmax over humans, shared by all
    /// features.
    Scalar,
}

/// CAM-RL dimensions (DESIGN §4).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CamRlConfig {
    /// GRU hidden size per direction H (default: `50`, range `≥ 1`); the robot GRU has 2H.
    pub hidden: i64,
    /// Hidden layer widths of ψ_hr, whose input and output are 2H (default: `[150]`).
    pub interaction_dims: Vec<i64>,
    /// Hidden layer widths of χ_v, input 4H, output 1 (default: `[150, 100, 100]`).
    pub value_dims: Vec<i64>,
    /// Attention form (default: `per_feature`).
    pub attention: AttentionKind,
    /// Hidden layer widths of the score MLP 2H → … → 1 of the `scalar` ablation (default:
    /// `[100]`; unused by `per_feature`).
    pub score_dims: Vec<i64>,
}

impl Default for CamRlConfig {
    fn default() -> Self {
        CamRlConfig {
            hidden: 50,
            interaction_dims: vec![150],
            value_dims: vec![150, 100, 100],
            attention: AttentionKind::PerFeature,
            score_dims: vec![100],
        }
    }
}

/// An invalid [`CamRlConfig`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CamRlConfigError {
    /// A width below 1 (the crate's one range error; the upper bound is
    /// [`super::NetConfig::validate`]'s).
    #[error("{0} (a layer width)")]
    OutOfRange(#[from] RangeError),
}

impl CamRlConfig {
    /// Checks that every width is positive ([`CamRl::new`] expects a valid config).
    pub fn validate(&self) -> Result<(), CamRlConfigError> {
        let fields: [(&'static str, &[i64]); 4] = [
            ("hidden", std::slice::from_ref(&self.hidden)),
            ("interaction_dims", &self.interaction_dims),
            ("value_dims", &self.value_dims),
            ("score_dims", &self.score_dims),
        ];
        for (name, dims) in fields {
            for &d in dims {
                Range::closed_open(1.0, f64::INFINITY).check(name, d as f64)?;
            }
        }
        Ok(())
    }
}

/// A multilayer perceptron with ReLU between layers (none after the last), applied with one
/// fused `addmm` per layer.
#[derive(Debug)]
struct Mlp {
    /// `(weight [out, in], bias [out])` per layer, named `{i}.weight`, `{i}.bias`.
    layers: Vec<(Tensor, Tensor)>,
}

impl Mlp {
    fn new(p: &nn::Path, input: i64, hidden: &[i64], output: i64) -> Self {
        let mut layers = Vec::with_capacity(hidden.len() + 1);
        let mut fan_in = input;
        for (i, &out) in hidden.iter().chain(std::iter::once(&output)).enumerate() {
            let q = p / i.to_string();
            // Same initialisation as `nn::linear`.
            let bound = 1.0 / (fan_in as f64).sqrt();
            let w = q.var("weight", &[out, fan_in], nn::init::DEFAULT_KAIMING_UNIFORM);
            let b = q.var(
                "bias",
                &[out],
                nn::Init::Uniform {
                    lo: -bound,
                    up: bound,
                },
            );
            layers.push((w, b));
            fan_in = out;
        }
        Mlp { layers }
    }

    /// `[M, in]` → `[M, out]`.
    fn forward(&self, x: &Tensor) -> Tensor {
        let last = self.layers.len().saturating_sub(1);
        let mut y = x.shallow_clone();
        for (i, (w, b)) in self.layers.iter().enumerate() {
            y = b.addmm(&y, &w.tr());
            if i < last {
                let _ = y.relu_();
            }
        }
        y
    }
}

/// The CAM-RL value network.
#[derive(Debug)]
pub struct CamRl {
    config: CamRlConfig,
    human_gru: BiGru,
    robot_gru: ZeroStateGruCell,
    psi_hr: Mlp,
    chi_v: Mlp,
    /// The scalar ablation's score MLP (`None` for per-feature attention).
    score: Option<Mlp>,
    /// Host buffers of the fused no-grad path, reused between calls.
    scratch: RefCell<Host>,
    /// Tape and buffers of the fused training step (`backward.rs`), reused between calls.
    train: RefCell<backward::Train>,
}

/// What the crowd branch produces for a batch with N ≥ 1.
struct Crowd {
    /// `[B, 2H]` λ.
    lambda: Tensor,
    /// `[N, B, F]` unnormalised attention weights (F = 2H per feature, 1 scalar), 0 on padding.
    weights: Tensor,
    /// `[B, F]` Σ_i of `weights` (clamped away from 0).
    total: Tensor,
}

impl Crowd {
    /// α `[N, B, F]`: sums to one over the real humans of each state, per feature.
    #[cfg(test)]
    fn alpha(&self) -> Tensor {
        &self.weights / self.total.unsqueeze(0)
    }

    /// Per-human attention `[B, N]`: the mean of α over its features.
    fn attention(&self) -> Tensor {
        (&self.weights * self.total.reciprocal().unsqueeze(0))
            .mean_dim(-1, false, Kind::Float)
            .transpose(0, 1)
    }
}

/// Fill value of padded scores (scalar ablation) before the max subtraction: a state with only
/// padding keeps a finite maximum (where −∞ would give −∞ − (−∞) = NaN); the mask then zeroes
/// its weights.
const MASKED_LOGIT: f64 = f32::MIN as f64;

impl CamRl {
    /// Creates the network's variables under `p` (see the module docs for their names).
    /// `cfg` should pass [`CamRlConfig::validate`]; non-positive widths make tch panic.
    pub fn new(p: &nn::Path, cfg: &CamRlConfig) -> Self {
        let h = cfg.hidden;
        let score = match cfg.attention {
            AttentionKind::PerFeature => None,
            AttentionKind::Scalar => Some(Mlp::new(
                &(p / "attention_score"),
                2 * h,
                &cfg.score_dims,
                1,
            )),
        };
        CamRl {
            config: cfg.clone(),
            human_gru: BiGru::new(&(p / "human_gru"), HUMAN_DIM, h),
            robot_gru: ZeroStateGruCell::new(&(p / "robot_gru"), ROBOT_DIM, 2 * h),
            psi_hr: Mlp::new(&(p / "psi_hr"), 2 * h, &cfg.interaction_dims, 2 * h),
            chi_v: Mlp::new(&(p / "chi_v"), 4 * h, &cfg.value_dims, 1),
            score,
            scratch: RefCell::new(Host::default()),
            train: RefCell::new(backward::Train::default()),
        }
    }

    /// The configuration it was built with.
    pub fn config(&self) -> &CamRlConfig {
        &self.config
    }

    /// Values `[B]` and, when asked, per-human attention `[B, N]` (mean of α over features).
    fn evaluate(&self, batch: &StateBatch, with_attention: bool) -> (Tensor, Option<Tensor>) {
        let size = batch.humans.size();
        let (b, n) = (size[0], size[1]);
        let opts = (Kind::Float, batch.robot.device());
        let r_o = self.robot_gru.forward(&batch.robot);
        let (lambda, attention) = if n == 0 {
            (
                Tensor::zeros([b, 2 * self.config.hidden], opts),
                with_attention.then(|| Tensor::zeros([b, 0], opts)),
            )
        } else {
            let crowd = self.crowd(batch, &r_o);
            let attention = with_attention.then(|| crowd.attention());
            (crowd.lambda, attention)
        };
        let value = self
            .chi_v
            .forward(&Tensor::cat(&[lambda, r_o], 1))
            .squeeze_dim(-1);
        (value, attention)
    }

    /// Steps 2–6 of the module docs for N ≥ 1.
    fn crowd(&self, batch: &StateBatch, r_o: &Tensor) -> Crowd {
        let size = batch.humans.size();
        let (b, n) = (size[0], size[1]);
        let two_h = 2 * self.config.hidden;
        // Time-major views: the human axis leads, so every later op is per (human, state).
        let seq = batch.humans.transpose(0, 1);
        let mask = batch.mask.transpose(0, 1);
        let padded = has_padding(&batch.mask);
        let h_o = self.human_gru.forward(&seq, padded.then_some(&mask));
        let kappa = h_o * r_o.unsqueeze(0);
        let flat = kappa.view([n * b, two_h]);
        let beta = self.psi_hr.forward(&flat).view([n, b, two_h]);
        // α = w / Σ_i w with w = exp(logit), 0 on padding (masking by multiplication is the
        // −∞ fill, exactly). Per feature, κ ∈ (−1, 1) (both GRU outputs are), so exp cannot
        // overflow and the max subtraction is skipped: the softmax is shift-invariant.
        let weights = match &self.score {
            None => kappa.exp(),
            Some(mlp) => {
                let mut scores = mlp.forward(&flat).view([n, b, 1]);
                if padded {
                    scores = scores.masked_fill(&mask.unsqueeze(-1).le(0.5), MASKED_LOGIT);
                }
                let max = scores.amax(0, true);
                (scores - max).exp()
            }
        };
        let weights = if padded {
            weights * mask.unsqueeze(-1)
        } else {
            weights
        };
        // A state without real humans has Σ w = 0 → λ = 0 / tiny = 0, attention 0.
        let total = weights
            .sum_dim_intlist(0, false, Kind::Float)
            .clamp_min(f64::from(f32::MIN_POSITIVE));
        let lambda = (beta * &weights).sum_dim_intlist(0, false, Kind::Float) / &total;
        Crowd {
            lambda,
            weights,
            total,
        }
    }
}

/// Whether any slot of `mask` is padding (a 0-sized mask has none).
fn has_padding(mask: &Tensor) -> bool {
    if mask.numel() == 0 {
        return false;
    }
    // A failed read is treated as "padded": the masked path is correct in every case.
    f64::try_from(mask.min()).map(|m| m < 0.5).unwrap_or(true)
}

impl ValueNet for CamRl {
    fn kind(&self) -> NetKind {
        NetKind::CamRl
    }

    fn forward(&self, batch: &StateBatch) -> Tensor {
        self.run(batch, false).0
    }

    /// Attention `[B, N]` per human = mean over the 2H features of α; it sums to one over the
    /// real humans of each state (all zeros for a state without real humans).
    fn forward_with_attention(&self, batch: &StateBatch) -> (Tensor, Option<Tensor>) {
        self.run(batch, true)
    }

    /// The tensor path (`CamRl::evaluate`), also under `tch::no_grad`.
    fn forward_unfused(&self, batch: &StateBatch) -> Tensor {
        self.evaluate(batch, false).0
    }

    /// The fused training step (`cam_rl/backward.rs`) for per-feature attention on the CPU;
    /// `None` (autograd) for the scalar ablation and anything else it does not cover.
    fn mse_backward(&self, batch: &StateBatch, targets: &Tensor) -> Option<Result<f64, TchError>> {
        self.fused_mse_backward(batch, targets)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::{nn::VarStore, Device};

    fn net(cfg: &CamRlConfig) -> (VarStore, CamRl) {
        tch::manual_seed(3);
        let vs = VarStore::new(Device::Cpu);
        let net = CamRl::new(&vs.root(), cfg);
        (vs, net)
    }

    /// A random batch: `counts[b]` real humans in state b, padded at the front.
    fn batch(counts: &[i64]) -> StateBatch {
        let b = counts.len() as i64;
        let n = counts.iter().copied().max().unwrap_or(0);
        let robot = Tensor::randn([b, 5], (Kind::Float, Device::Cpu));
        let mut mask = vec![0.0f32; (b * n) as usize];
        for (i, &c) in counts.iter().enumerate() {
            for k in (n - c)..n {
                mask[i * n as usize + k as usize] = 1.0;
            }
        }
        let mask = Tensor::from_slice(&mask).view([b, n]);
        let humans = Tensor::randn([b, n, 7], (Kind::Float, Device::Cpu)) * mask.unsqueeze(-1);
        StateBatch {
            robot,
            humans,
            mask,
        }
    }

    fn sub_batch(batch: &StateBatch, i: i64, keep: i64) -> StateBatch {
        let n = batch.humans.size()[1];
        StateBatch {
            robot: batch.robot.narrow(0, i, 1),
            humans: batch.humans.narrow(0, i, 1).narrow(1, n - keep, keep),
            mask: batch.mask.narrow(0, i, 1).narrow(1, n - keep, keep),
        }
    }

    fn scalar(t: &Tensor) -> f64 {
        f64::try_from(t).unwrap()
    }

    #[test]
    fn default_config_is_the_paper_sizes() {
        let cfg = CamRlConfig::default();
        assert_eq!(
            (
                cfg.hidden,
                cfg.interaction_dims.clone(),
                cfg.value_dims.clone()
            ),
            (50, vec![150], vec![150, 100, 100])
        );
        assert_eq!(cfg.attention, AttentionKind::PerFeature);
        cfg.validate().unwrap();
        let bad = CamRlConfig {
            value_dims: vec![150, 0],
            ..Default::default()
        };
        assert_eq!(
            bad.validate(),
            Err(CamRlConfigError::OutOfRange(RangeError {
                name: "value_dims",
                value: 0.0,
                range: Range::closed_open(1.0, f64::INFINITY),
            }))
        );
        let yaml: CamRlConfig = serde_yaml_ng::from_str("attention: scalar").unwrap();
        assert_eq!(
            yaml,
            CamRlConfig {
                attention: AttentionKind::Scalar,
                ..Default::default()
            }
        );
    }

    #[test]
    fn variables_have_the_documented_names_and_shapes() {
        let (vs, _) = net(&CamRlConfig::default());
        let vars = vs.variables();
        let shape = |name: &str| vars.get(name).map(|t| t.size());
        assert_eq!(shape("human_gru.w_ih_fwd"), Some(vec![150, 7]));
        assert_eq!(shape("human_gru.w_hh_bwd"), Some(vec![150, 50]));
        assert_eq!(shape("robot_gru.w_ih"), Some(vec![300, 5]));
        assert_eq!(shape("robot_gru.b_hh"), Some(vec![300]));
        assert_eq!(shape("psi_hr.0.weight"), Some(vec![150, 100]));
        assert_eq!(shape("psi_hr.1.weight"), Some(vec![100, 150]));
        assert_eq!(shape("chi_v.0.weight"), Some(vec![150, 200]));
        assert_eq!(shape("chi_v.3.weight"), Some(vec![1, 100]));
        assert_eq!(vars.len(), 8 + 3 + 4 + 8);
    }

    #[test]
    fn output_shape_is_b_for_zero_one_ten_humans_and_a_mixed_batch() {
        let (_vs, net) = net(&CamRlConfig::default());
        for counts in [vec![0], vec![1], vec![10], vec![3, 0, 10, 7]] {
            let (v, att) = net.forward_with_attention(&batch(&counts));
            assert_eq!(v.size(), vec![counts.len() as i64]);
            let n = counts.iter().copied().max().unwrap();
            assert_eq!(att.unwrap().size(), vec![counts.len() as i64, n]);
            assert!(scalar(&v.isfinite().all().to_kind(Kind::Float)) == 1.0);
        }
        assert_eq!(net.forward(&batch(&[2, 2])).size(), vec![2]);
    }

    #[test]
    fn attention_sums_to_one_over_real_humans_per_feature_and_per_human() {
        let (_vs, net) = net(&CamRlConfig::default());
        let b = batch(&[4, 10, 1, 0]);
        let r_o = net.robot_gru.forward(&b.robot);
        let crowd = net.crowd(&b, &r_o);
        // [N, B, 2H] summed over humans → 1 for states with humans, 0 for the empty one.
        let sums = crowd.alpha().sum_dim_intlist(0, false, Kind::Float);
        let want = Tensor::from_slice(&[1.0f32, 1.0, 1.0, 0.0])
            .unsqueeze(-1)
            .expand([4, 100], false);
        assert!(sums.allclose(&want, 1e-5, 1e-5, false));
        // No weight on padding.
        let padding: Tensor = 1.0 - b.mask.transpose(0, 1).unsqueeze(-1);
        let on_padding = (&crowd.alpha() * &padding).abs().max();
        assert_eq!(scalar(&on_padding), 0.0);
        let (_, att) = net.forward_with_attention(&b);
        let per_state = att.unwrap().sum_dim_intlist(1, false, Kind::Float);
        assert!(per_state.allclose(
            &Tensor::from_slice(&[1.0f32, 1.0, 1.0, 0.0]),
            1e-5,
            1e-5,
            false
        ));
    }

    #[test]
    fn padding_with_masked_humans_does_not_change_the_value() {
        for attention in [AttentionKind::PerFeature, AttentionKind::Scalar] {
            let (_vs, net) = net(&CamRlConfig {
                attention,
                ..Default::default()
            });
            let b = batch(&[3, 8, 0, 1]);
            let padded = net.forward(&b);
            for (i, keep) in [(0, 3), (1, 8), (2, 0), (3, 1)] {
                let alone = net.forward(&sub_batch(&b, i, keep));
                let diff = (scalar(&padded.get(i)) - scalar(&alone.get(0))).abs();
                assert!(diff < 1e-5, "{attention:?} state {i}: {diff}");
            }
        }
    }

    #[test]
    fn gradients_reach_every_parameter() {
        for attention in [AttentionKind::PerFeature, AttentionKind::Scalar] {
            let (vs, net) = net(&CamRlConfig {
                attention,
                ..Default::default()
            });
            let v = net.forward(&batch(&[10, 10, 6]));
            v.sum(Kind::Float).backward();
            for (name, var) in vs.variables() {
                let grad = var.grad();
                assert!(grad.defined(), "{attention:?}: {name} has no gradient");
                assert!(
                    scalar(&grad.abs().sum(Kind::Float)) > 0.0,
                    "{attention:?}: {name} has a zero gradient"
                );
            }
        }
    }

    #[test]
    fn scalar_ablation_shares_one_weight_across_features() {
        let (vs, net) = net(&CamRlConfig {
            attention: AttentionKind::Scalar,
            ..Default::default()
        });
        assert!(vs.variables().contains_key("attention_score.0.weight"));
        let b = batch(&[5, 2]);
        let r_o = net.robot_gru.forward(&b.robot);
        let crowd = net.crowd(&b, &r_o);
        assert_eq!(crowd.alpha().size(), vec![5, 2, 1]);
        let sums = crowd.alpha().sum_dim_intlist(0, false, Kind::Float);
        assert!(sums.allclose(
            &Tensor::ones([2, 1], (Kind::Float, Device::Cpu)),
            1e-5,
            1e-5,
            false
        ));
        let (v, att) = net.forward_with_attention(&b);
        assert_eq!(v.size(), vec![2]);
        assert_eq!(att.unwrap().size(), vec![2, 5]);
    }

    #[test]
    fn fused_no_grad_path_matches_the_training_path() {
        for attention in [AttentionKind::PerFeature, AttentionKind::Scalar] {
            let (_vs, net) = net(&CamRlConfig {
                attention,
                ..Default::default()
            });
            for counts in [vec![10, 10], vec![3, 0, 10, 7, 1], vec![0, 0], vec![1]] {
                let b = batch(&counts);
                let (train_v, train_a) = net.forward_with_attention(&b);
                assert!(train_v.requires_grad());
                let (fast_v, fast_a) = tch::no_grad(|| net.forward_with_attention(&b));
                assert!(!fast_v.requires_grad());
                let diff = |a: &Tensor, b: &Tensor| {
                    if a.numel() == 0 {
                        0.0
                    } else {
                        scalar(&(a - b).abs().max())
                    }
                };
                let dv = diff(&train_v, &fast_v);
                let da = diff(&train_a.unwrap(), &fast_a.unwrap());
                assert!(
                    dv < 1e-5 && da < 1e-5,
                    "{attention:?} {counts:?}: {dv} {da}"
                );
                let plain = tch::no_grad(|| net.forward(&b));
                assert!(plain.allclose(&fast_v, 0.0, 0.0, false));
            }
        }
    }

    #[test]
    fn fused_path_is_padding_invariant_too() {
        let (_vs, net) = net(&CamRlConfig::default());
        let b = batch(&[3, 8, 0]);
        let padded = tch::no_grad(|| net.forward(&b));
        for (i, keep) in [(0, 3), (1, 8), (2, 0)] {
            let alone = tch::no_grad(|| net.forward(&sub_batch(&b, i, keep)));
            assert!((scalar(&padded.get(i)) - scalar(&alone.get(0))).abs() < 1e-5);
        }
    }
}
