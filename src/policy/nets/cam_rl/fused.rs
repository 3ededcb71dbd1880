//! CAM-RL's fused inference path (no autograd, CPU): the matrix products in libtorch, every
//! elementwise stage in single Rust passes over host buffers, feature-major inside.
//!
//! How [`CamRl::infer`] works (the parent module's steps):
//! - 1: r_o from the fused robot cell, transposed to `[2H, B]`;
//! - 2–3: the fused Bi-GRU writes κ = h_o ⊙ r_o as `[2H, N·B]` straight into a persistent
//!   tensor (plus a row of ones that carries the first layer's bias);
//! - 4: β = ψ_hr(κ) as two products into persistent outputs (ψ_hr's last bias is added to λ
//!   instead: Σ_i α_i = 1);
//! - 5–6: one pass: w = m·exp(κ), Σ w, Σ w·β → λ, and the attention summary;
//! - 7: V = χ_v([λ ; r_o]).

use super::super::gru::{buffer, exp_impl, host, host_mut, madd, with_best_simd, GruScratch};
use super::{CamRl, Mlp};
use crate::policy::nets::StateBatch;
use tch::{Device, TchError, Tensor};

impl Mlp {
    /// Feature-major: `[in + 1, M]` → `[out, M]` (W x + b per column), for the fused path.
    /// The input's last row is all ones: the first layer's bias rides on it (one `mm`, where
    /// an `addmm` would first copy the broadcast bias into its whole output). With `last_bias`
    /// false the last layer's bias is left out (the caller adds it where cheaper).
    fn forward_fm(&self, x_ones: &Tensor, last_bias: bool) -> Result<Tensor, TchError> {
        let last = self.layers.len().saturating_sub(1);
        let mut y = x_ones.shallow_clone();
        for (i, (w, b)) in self.layers.iter().enumerate() {
            y = match (i, i == last) {
                (0, true) if !last_bias => w.f_mm(&y.f_narrow(0, 0, w.size()[1])?)?,
                (0, _) => Tensor::f_cat(&[w, &b.f_unsqueeze(1)?], 1)?.f_mm(&y)?,
                (_, true) if !last_bias => w.f_mm(&y)?,
                _ => b.f_unsqueeze(1)?.f_addmm(w, &y)?,
            };
            if i < last {
                let _ = y.f_relu_()?;
            }
        }
        Ok(y)
    }

    /// [`Mlp::forward_fm`] writing each layer's output into a persistent buffer of `outs`.
    fn forward_fm_into<'a>(
        &self,
        x_ones: &Tensor,
        last_bias: bool,
        outs: &'a mut Vec<Option<Tensor>>,
    ) -> Result<&'a Tensor, TchError> {
        let last = self.layers.len().saturating_sub(1);
        outs.resize_with(self.layers.len(), || None);
        let m = x_ones.size().get(1).copied().unwrap_or(0);
        for (i, (w, b)) in self.layers.iter().enumerate() {
            let (done, rest) = outs.split_at_mut(i);
            let input = match i {
                0 => x_ones,
                _ => done[i - 1]
                    .as_ref()
                    .ok_or_else(|| TchError::Shape("forward_fm_into: missing layer".into()))?,
            };
            let out = buffer(&mut rest[0], &[w.size()[0], m])?;
            let _ = match (i, i == last) {
                (0, true) if !last_bias => w.f_mm_out(out, &input.f_narrow(0, 0, w.size()[1])?)?,
                (0, _) => Tensor::f_cat(&[w, &b.f_unsqueeze(1)?], 1)?.f_mm_out(out, input)?,
                (_, true) if !last_bias => w.f_mm_out(out, input)?,
                _ => b.f_unsqueeze(1)?.f_addmm_out(out, w, input)?,
            };
            if i < last {
                let _ = out.shallow_clone().f_relu_()?;
            }
        }
        outs.get(last)
            .and_then(Option::as_ref)
            .ok_or_else(|| TchError::Shape("forward_fm_into: no layers".into()))
    }

    /// The last layer's bias.
    fn last_bias(&self) -> Option<&Tensor> {
        self.layers.last().map(|(_, b)| b)
    }
}

/// Host buffers of the fused path ([`CamRl::infer`]), kept between calls.
#[derive(Debug, Default)]
pub(super) struct Host {
    gru: GruScratch,
    /// `[B, 2H]` r_o, batch-major, and `[2H, B]` feature-major.
    r_o: Vec<f32>,
    r_o_fm: Vec<f32>,
    /// `[2H + 1, N·B]` κ with a row of ones, then (first 2H rows) the softmax weights w of
    /// the per-feature path; and the outputs of ψ_hr's layers.
    kappa: Option<Tensor>,
    psi: Vec<Option<Tensor>>,
    /// `[B, 4H]` the value head's input [λ ; r_o].
    joint: Vec<f32>,
    /// `[B, N]` attention.
    attention: Vec<f32>,
    /// `[B]` Σ w and Σ w·β of the feature being reduced; `[N, B]` attention accumulator.
    total: Vec<f32>,
    weighted: Vec<f32>,
    att_acc: Vec<f32>,
    /// `[N, B]` the mask, human-major.
    mask_hm: Vec<f32>,
    /// `[B]` whether each state has a real human.
    has_humans: Vec<bool>,
    /// Copies of tensors that cannot be borrowed in place.
    copies: [Vec<f32>; 4],
}

impl CamRl {
    /// Whether autograd is recording (a non-view op on a variable then requires grad).
    fn grad_enabled(&self) -> bool {
        match self.chi_v.layers.last() {
            Some((_, bias)) => (bias.narrow(0, 0, 1) * 1.0).requires_grad(),
            None => true,
        }
    }

    /// The path for this call: fused when no gradient is recorded and the batch is on the CPU.
    pub(super) fn run(&self, batch: &StateBatch, with_attention: bool) -> (Tensor, Option<Tensor>) {
        if batch.robot.device() == Device::Cpu && !self.grad_enabled() {
            if let Ok(mut host) = self.scratch.try_borrow_mut() {
                // The fused path only fails on malformed input; the tensor path then reports it.
                if let Ok(out) = self.infer(batch, with_attention, &mut host) {
                    return out;
                }
            }
        }
        self.evaluate(batch, with_attention)
    }

    /// The fused no-grad path (module docs), feature-major inside: values `[B]` and, when
    /// asked, attention `[B, N]`.
    fn infer(
        &self,
        batch: &StateBatch,
        with_attention: bool,
        host: &mut Host,
    ) -> Result<(Tensor, Option<Tensor>), TchError> {
        let size = batch.humans.size();
        let (b, n) = (size[0] as usize, size[1] as usize);
        let f = 2 * self.config.hidden as usize;
        // 1. r_o [B, 2H] and its transpose (the Bi-GRU's output scale).
        self.robot_gru.infer(&batch.robot, &mut host.r_o)?;
        host.r_o_fm.clear();
        host.r_o_fm.resize(f * b, 0.0);
        for (bb, row) in host.r_o.chunks_exact(f).enumerate() {
            for (j, v) in row.iter().enumerate() {
                host.r_o_fm[j * b + bb] = *v;
            }
        }
        host.joint.clear();
        host.joint.resize(b * 2 * f, 0.0);
        host.attention.clear();
        host.attention
            .resize(if with_attention { b * n } else { 0 }, 0.0);
        host.has_humans.clear();
        host.has_humans.resize(b, false);
        if n > 0 {
            let [c0, c1, c2, c3] = &mut host.copies;
            let humans = host_of(&batch.humans, c0)?;
            let mask = host_of(&batch.mask, c1)?;
            let padded = mask.iter().any(|&m| m < 0.5);
            // 2.–3. κ [2H, N·B] straight out of the fused Bi-GRU, plus a row of ones for the
            // first layers' biases (see `Mlp::forward_fm`).
            let kappa_t = buffer(&mut host.kappa, &[(f + 1) as i64, (n * b) as i64])?;
            {
                // SAFETY: `kappa_t` comes from `buffer` and no other handle to it is used
                // while this slice lives (it ends before the next op reads the tensor).
                let kappa = unsafe { host_mut(kappa_t)? };
                let (rows, ones) = kappa.split_at_mut(f * n * b);
                self.human_gru.infer(
                    humans,
                    padded.then_some(mask),
                    (b, n),
                    &host.r_o_fm,
                    &mut host.gru,
                    rows,
                )?;
                ones.fill(1.0);
            }
            host.mask_hm.clear();
            if padded {
                host.mask_hm
                    .extend((0..n * b).map(|k| mask[(k % b) * n + k / b]));
            }
            for (has, m) in host.has_humans.iter_mut().zip(mask.chunks_exact(n)) {
                *has = m.iter().any(|&v| v > 0.5);
            }
            // 4. β = ψ_hr(κ), feature-major: [2H, N·B] = W₂ relu(W₁ κ + b₁) (+ b₂, which is
            // added to λ once per state instead: Σ_i α_i = 1).
            let beta_t = self.psi_hr.forward_fm_into(kappa_t, false, &mut host.psi)?;
            let beta = host_of(beta_t, c2)?;
            // 5.–6. attention and λ.
            let sizes = (b, n, f);
            match &self.score {
                None => {
                    // SAFETY: as above; ψ_hr is done with κ, and β is another tensor.
                    let weights = unsafe { host_mut(kappa_t)? };
                    let parts = Parts {
                        weights,
                        mask_hm: &host.mask_hm,
                        total: &mut host.total,
                        weighted: &mut host.weighted,
                        att_acc: &mut host.att_acc,
                        joint: &mut host.joint,
                        attention: &mut host.attention,
                    };
                    with_best_simd!(F => per_feature::<F>(sizes, parts, beta))
                }
                Some(mlp) => {
                    let scores_t = mlp.forward_fm(kappa_t, true)?;
                    let scores = host_of(&scores_t, c3)?;
                    scalar(
                        sizes,
                        &host.mask_hm,
                        scores,
                        beta,
                        &mut host.joint,
                        &mut host.attention,
                    );
                }
            }
        }
        // 7. V = χ_v([λ ; r_o]), with b₂ of ψ_hr added to λ of every state with humans.
        let mut b2_buf = Vec::new();
        let b2 = match (n > 0, self.psi_hr.last_bias()) {
            (true, Some(b2)) => host_of(b2, &mut b2_buf)?,
            _ => &[][..],
        };
        let rows = host
            .joint
            .chunks_exact_mut(2 * f)
            .zip(host.r_o.chunks_exact(f));
        for ((dst, r), has) in rows.zip(&host.has_humans) {
            if *has && b2.len() == f {
                for (l, bias) in dst[..f].iter_mut().zip(b2) {
                    *l += bias;
                }
            }
            dst[f..].copy_from_slice(r);
        }
        let joint = Tensor::f_from_slice(&host.joint)?.f_view([b as i64, 2 * f as i64])?;
        let value = self.chi_v.forward(&joint).f_squeeze_dim(-1)?;
        let attention = if with_attention {
            Some(Tensor::f_from_slice(&host.attention)?.f_view([b as i64, n as i64])?)
        } else {
            None
        };
        Ok((value, attention))
    }
}

/// The f32 data of `t` (borrowed, or copied into `buf`), with a lifetime independent of the
/// other host buffers.
fn host_of<'a>(t: &'a Tensor, buf: &'a mut Vec<f32>) -> Result<&'a [f32], TchError> {
    host(t, buf)
}

/// The per-feature path's mutable buffers, split off [`Host`].
struct Parts<'a> {
    weights: &'a mut [f32],
    mask_hm: &'a [f32],
    total: &'a mut Vec<f32>,
    weighted: &'a mut Vec<f32>,
    att_acc: &'a mut Vec<f32>,
    joint: &'a mut [f32],
    attention: &'a mut [f32],
}

/// Per-feature softmax weights w = exp(κ) (κ ∈ (−1, 1) because both GRU outputs are, so no
/// overflow and no max subtraction: the softmax is shift-invariant), 0 on padding;
/// λ[b, f] = Σ_i w β / Σ_i w into `joint[b, ..2H]`, attention[b, i] = mean_f w / Σ_i w.
#[inline(always)]
fn per_feature<const FMA: bool>((b, n, f): (usize, usize, usize), p: Parts<'_>, beta: &[f32]) {
    let with_attention = !p.attention.is_empty();
    p.att_acc.clear();
    p.att_acc
        .resize(if with_attention { n * b } else { 0 }, 0.0);
    for j in 0..f {
        p.total.clear();
        p.total.resize(b, 0.0);
        p.weighted.clear();
        p.weighted.resize(b, 0.0);
        let (tot, acc) = (&mut p.total[..b], &mut p.weighted[..b]);
        for i in 0..n {
            let at = j * n * b + i * b;
            let w = &mut p.weights[at..at + b];
            let be = &beta[at..at + b];
            if p.mask_hm.is_empty() {
                for k in 0..b {
                    let e = exp_impl::<FMA>(w[k]);
                    w[k] = e;
                    tot[k] += e;
                    acc[k] = madd::<FMA>(e, be[k], acc[k]);
                }
            } else {
                let m = &p.mask_hm[i * b..(i + 1) * b];
                for k in 0..b {
                    let e = exp_impl::<FMA>(w[k]) * m[k];
                    w[k] = e;
                    tot[k] += e;
                    acc[k] = madd::<FMA>(e, be[k], acc[k]);
                }
            }
        }
        // A state without real humans has Σ w = 0: λ = 0 and attention 0.
        for k in 0..b {
            let inv = if tot[k] > 0.0 { 1.0 / tot[k] } else { 0.0 };
            tot[k] = inv;
            p.joint[k * 2 * f + j] = acc[k] * inv;
        }
        if with_attention {
            for i in 0..n {
                let w = &p.weights[j * n * b + i * b..][..b];
                let a = &mut p.att_acc[i * b..(i + 1) * b];
                for k in 0..b {
                    a[k] = madd::<FMA>(w[k], tot[k], a[k]);
                }
            }
        }
    }
    if with_attention {
        let scale = 1.0 / f as f32;
        for i in 0..n {
            for k in 0..b {
                p.attention[k * n + i] = p.att_acc[i * b + k] * scale;
            }
        }
    }
}

/// The scalar ablation: per state a masked, max-subtracted softmax of the scores `[N·B]` over
/// humans, shared by all features; λ into `joint[b, ..2H]`.
fn scalar(
    (b, n, f): (usize, usize, usize),
    mask_hm: &[f32],
    scores: &[f32],
    beta: &[f32],
    joint: &mut [f32],
    attention: &mut [f32],
) {
    let mut alpha = vec![0.0f32; n];
    for bb in 0..b {
        let real = |i: usize| mask_hm.is_empty() || mask_hm[i * b + bb] > 0.5;
        let max = (0..n)
            .filter(|&i| real(i))
            .map(|i| scores[i * b + bb])
            .fold(f32::NEG_INFINITY, f32::max);
        let mut total = 0.0f32;
        for (i, a) in alpha.iter_mut().enumerate() {
            *a = if real(i) {
                (scores[i * b + bb] - max).exp()
            } else {
                0.0
            };
            total += *a;
        }
        if total <= 0.0 {
            continue;
        }
        for (i, a) in alpha.iter().enumerate() {
            let a = a / total;
            for j in 0..f {
                joint[bb * 2 * f + j] += a * beta[j * n * b + i * b + bb];
            }
            if !attention.is_empty() {
                attention[bb * n + i] = a;
            }
        }
    }
}
