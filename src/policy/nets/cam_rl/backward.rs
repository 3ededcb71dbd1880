//! CAM-RL's fused training step ([`CamRl::fused_mse_backward`]): the MSE loss of a batch and
//! the gradient of every parameter, with a hand-derived backward instead of tch autograd.
//!
//! Why: autograd over the tensor path records ≈ 10 small ops per GRU step and as many again
//! for the attention, and replays them one by one; here every elementwise stage (GRU gates,
//! κ, the softmax weights, λ and all their derivatives) is one Rust pass over host buffers and
//! the matrix products stay in libtorch, into persistent buffers.
//!
//! Forward (the parent module's steps; row layout, human position i and state b give row
//! i·B + b), keeping what the backward needs:
//! 1. r_o = robot cell(δr); 2.–3. h_o = Bi-GRU(humans), κ = h_o ⊙ r_o;
//! 4. β = ψ_hr(κ); 5.–6. w = m·exp(κ), T = max(Σ_i w, tiny), S = Σ_i w ⊙ β, λ = S / T;
//! 7. V = χ_v([λ ; r_o]), loss = mean((V − y)²).
//!
//! Backward, in reverse: ∂V = 2(V − y)/B; χ_v gives ∂λ and a part of ∂r_o;
//! ∂S = ∂λ / T, ∂T = −∂λ ⊙ λ / T (0 where the clamp is active, as `clamp_min`);
//! ∂β_i = ∂S ⊙ w_i, ∂κ_i = w_i ⊙ (∂S ⊙ β_i + ∂T) (∂w/∂κ = w); ψ_hr adds its ∂κ;
//! ∂h_o = ∂κ ⊙ r_o, ∂r_o += Σ_i ∂κ_i ⊙ h_o,i; then the Bi-GRU and the cell (`gru/backward.rs`).
//! Padding gets w = 0, hence exactly zero gradients, as in autograd; with N = 0, λ = 0 and
//! the crowd branch's parameters are not touched (autograd leaves them alone too), nor W_hh
//! with N = 1.

use super::super::backward::{ensure_grads, mse_grad, sized, DenseLayers, MlpTape};
use super::super::gru::{
    buffer, exp_impl, host, host_mut, madd, with_best_simd, BiGruTape, CellTape,
};
use super::{CamRl, Mlp};
use crate::policy::nets::StateBatch;
use tch::{Device, Kind, TchError, Tensor};

impl DenseLayers for Mlp {
    fn dense_layers(&self) -> Option<Vec<(&Tensor, &Tensor)>> {
        Some(self.layers.iter().map(|(w, b)| (w, b)).collect())
    }

    fn relu_last(&self) -> bool {
        false
    }
}

/// The fused training step's buffers and tape, kept between calls.
#[derive(Debug, Default)]
pub(super) struct Train {
    robot: CellTape,
    gru: BiGruTape,
    psi: MlpTape,
    chi: MlpTape,
    /// `[N·B, F]` κ (F = 2H).
    kappa: Option<Tensor>,
    /// `[N·B, F]` the softmax weights w.
    w: Vec<f32>,
    /// `[B, F]` Σ_i w before the clamp.
    total: Vec<f32>,
    /// `[B, 2F]` the value head's input [λ ; r_o].
    joint: Option<Tensor>,
    /// `[B, 1]` ∂L/∂V.
    dv: Option<Tensor>,
    /// `[N·B, F]` ∂β; ∂κ of the attention; ∂h_o.
    dbeta: Option<Tensor>,
    dkappa: Vec<f32>,
    dh_o: Vec<f32>,
    /// `[B, F]` ∂r_o.
    dr_o: Vec<f32>,
    /// Copies of tensors that cannot be borrowed in place.
    copies: [Vec<f32>; 5],
}

/// The error of an MLP backward that was asked for its input gradient and gave none.
fn no_grad() -> TchError {
    TchError::Shape("MlpTape::backward: no input gradient".into())
}

/// The smallest Σ w (the tensor path's `clamp_min`).
const TINY: f32 = f32::MIN_POSITIVE;

/// Steps 5–6: w = m·exp(κ), `total` = Σ_i w, λ = Σ_i w β / max(total, tiny) into `joint[b, ..F]`
/// (which must be zero). `mask` `[B, N]` (empty: no padding).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn attention_forward<const FMA: bool>(
    (b, n, f): (usize, usize, usize),
    kappa: &[f32],
    beta: &[f32],
    mask: &[f32],
    w: &mut [f32],
    total: &mut [f32],
    joint: &mut [f32],
) {
    total.fill(0.0);
    for i in 0..n {
        for bb in 0..b {
            let m = if mask.is_empty() {
                1.0
            } else {
                mask[bb * n + i]
            };
            let row = (i * b + bb) * f;
            let (k, be, w) = (&kappa[row..][..f], &beta[row..][..f], &mut w[row..][..f]);
            let (tot, s) = (&mut total[bb * f..][..f], &mut joint[bb * 2 * f..][..f]);
            for j in 0..f {
                let e = exp_impl::<FMA>(k[j]) * m;
                w[j] = e;
                tot[j] += e;
                s[j] = madd::<FMA>(e, be[j], s[j]);
            }
        }
    }
    for bb in 0..b {
        let (tot, s) = (&total[bb * f..][..f], &mut joint[bb * 2 * f..][..f]);
        for j in 0..f {
            s[j] /= tot[j].max(TINY);
        }
    }
}

/// The attention's backward (module docs): ∂β and the attention's part of ∂κ, from ∂λ (the
/// first F columns of `djoint` `[B, 2F]`). `scratch` takes 2·B·F values.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn attention_backward<const FMA: bool>(
    (b, n, f): (usize, usize, usize),
    [w, beta, total, joint, djoint]: [&[f32]; 5],
    scratch: &mut [f32],
    dbeta: &mut [f32],
    dkappa: &mut [f32],
) {
    let (ds, dt) = scratch.split_at_mut(b * f);
    for bb in 0..b {
        for j in 0..f {
            let (raw, dl, lambda) = (
                total[bb * f + j],
                djoint[bb * 2 * f + j],
                joint[bb * 2 * f + j],
            );
            let t = raw.max(TINY);
            ds[bb * f + j] = dl / t;
            dt[bb * f + j] = if raw >= TINY { -dl * lambda / t } else { 0.0 };
        }
    }
    for i in 0..n {
        for bb in 0..b {
            let row = (i * b + bb) * f;
            let (w, be) = (&w[row..][..f], &beta[row..][..f]);
            let (db, dk) = (&mut dbeta[row..][..f], &mut dkappa[row..][..f]);
            let (ds, dt) = (&ds[bb * f..][..f], &dt[bb * f..][..f]);
            for j in 0..f {
                db[j] = ds[j] * w[j];
                dk[j] = w[j] * madd::<FMA>(ds[j], be[j], dt[j]);
            }
        }
    }
}

/// κ's backward: ∂κ = `dk_att` + `dk_psi`; ∂h_o = ∂κ ⊙ r_o, ∂r_o += Σ_i ∂κ_i ⊙ h_o,i.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn kappa_backward<const FMA: bool>(
    (b, n, f): (usize, usize, usize),
    (dk_att, dk_psi, h_o, r_o): (&[f32], &[f32], &[f32], &[f32]),
    dh_o: &mut [f32],
    dr_o: &mut [f32],
) {
    for i in 0..n {
        for bb in 0..b {
            let row = (i * b + bb) * f;
            let (da, dp, h) = (&dk_att[row..][..f], &dk_psi[row..][..f], &h_o[row..][..f]);
            let (r, dr) = (&r_o[bb * f..][..f], &mut dr_o[bb * f..][..f]);
            let dh = &mut dh_o[row..][..f];
            for j in 0..f {
                let dk = da[j] + dp[j];
                dh[j] = dk * r[j];
                dr[j] = madd::<FMA>(dk, h[j], dr[j]);
            }
        }
    }
}

impl CamRl {
    /// Every parameter that a step over `n` human slots touches: the Bi-GRU's and ψ_hr's
    /// only for n ≥ 1, W_hh only for n ≥ 2 (autograd leaves the others' gradients alone).
    fn trained_parameters(&self, n: usize) -> Vec<&Tensor> {
        let mut out: Vec<&Tensor> = self.robot_gru.parameters().to_vec();
        out.extend(self.chi_v.layers.iter().flat_map(|(w, b)| [w, b]));
        if n > 0 {
            out.extend(self.human_gru.parameters(n));
            out.extend(self.psi_hr.layers.iter().flat_map(|(w, b)| [w, b]));
        }
        out
    }

    /// The fused training step ([`crate::policy::nets::ValueNet::mse_backward`]): `None`
    /// where it does not apply (scalar ablation, not CPU f32, `targets` not `[B]`, an empty
    /// batch, frozen parameters, or a re-entrant call) and the caller runs autograd instead.
    pub(super) fn fused_mse_backward(
        &self,
        batch: &StateBatch,
        targets: &Tensor,
    ) -> Option<Result<f64, TchError>> {
        let size = batch.humans.size();
        let cpu_f32 =
            |t: &Tensor| t.device() == Device::Cpu && t.f_kind().ok() == Some(Kind::Float);
        let usable = self.score.is_none()
            && size.len() == 3
            && size[0] > 0
            && [&batch.robot, &batch.humans, &batch.mask, targets]
                .into_iter()
                .all(cpu_f32)
            && targets.size() == [size[0]]
            && self.trained_parameters(2).iter().all(|p| p.requires_grad());
        if !usable {
            return None;
        }
        let mut train = self.train.try_borrow_mut().ok()?;
        Some(tch::no_grad(|| self.train_step(batch, targets, &mut train)))
    }

    /// Forward with tape, loss, backward (module docs); returns the loss.
    fn train_step(
        &self,
        batch: &StateBatch,
        targets: &Tensor,
        tr: &mut Train,
    ) -> Result<f64, TchError> {
        let size = batch.humans.size();
        let (b, n) = (size[0] as usize, size[1] as usize);
        let f = 2 * self.config.hidden as usize;
        let dims = (b, n, f);
        ensure_grads(&self.trained_parameters(n))?;
        // 1. r_o [B, F].
        self.robot_gru.forward_train(&batch.robot, &mut tr.robot)?;
        let r_o = &tr.robot.out;
        let joint_t = buffer(&mut tr.joint, &[b as i64, 2 * f as i64])?.shallow_clone();
        // SAFETY: `joint_t` comes from `buffer`; each slice ends before the next op reads it.
        unsafe { host_mut(&joint_t)? }.fill(0.0);
        let [c0, c1, c2, c3, c4] = &mut tr.copies;
        let mask = host(&batch.mask, c0)?;
        let padded = mask.iter().any(|&m| m < 0.5);
        let kappa_t = if n > 0 {
            // 2.–3. h_o and κ = h_o ⊙ r_o.
            self.human_gru
                .forward_train(&batch.humans, padded.then_some(mask), &mut tr.gru)?;
            let kappa_t = buffer(&mut tr.kappa, &[(n * b) as i64, f as i64])?.shallow_clone();
            {
                // SAFETY: as above.
                let kappa = unsafe { host_mut(&kappa_t)? };
                for (k, (row, h)) in kappa
                    .chunks_exact_mut(f)
                    .zip(tr.gru.out.chunks_exact(f))
                    .enumerate()
                {
                    let r = &r_o[(k % b) * f..][..f];
                    for j in 0..f {
                        row[j] = h[j] * r[j];
                    }
                }
            }
            // 4. β, 5.–6. λ.
            let beta_t = tr.psi.forward(&self.psi_hr, &kappa_t)?;
            let beta = host(&beta_t, c1)?;
            let kappa = host(&kappa_t, c2)?;
            let w = sized(&mut tr.w, n * b * f);
            let total = sized(&mut tr.total, b * f);
            // SAFETY: as above.
            let joint = unsafe { host_mut(&joint_t)? };
            let mask = if padded { mask } else { &[][..] };
            with_best_simd!(F => attention_forward::<F>(dims, kappa, beta, mask, w, total, joint));
            Some((kappa_t, beta_t))
        } else {
            None
        };
        {
            // SAFETY: as above.
            let joint = unsafe { host_mut(&joint_t)? };
            for (row, r) in joint.chunks_exact_mut(2 * f).zip(r_o.chunks_exact(f)) {
                row[f..].copy_from_slice(r);
            }
        }
        // 7. V and the loss; ∂V = 2(V − y)/B.
        let v_t = tr.chi.forward(&self.chi_v, &joint_t)?;
        let (loss, dv_t) = mse_grad(&v_t, targets, &mut tr.dv, [&mut *c3, &mut *c4])?;
        // Backward: χ_v → ∂λ, ∂r_o.
        let djoint_t = tr
            .chi
            .backward(&self.chi_v, &joint_t, dv_t, true)?
            .ok_or_else(no_grad)?;
        let djoint = host(&djoint_t, c3)?;
        let dr_o = sized(&mut tr.dr_o, b * f);
        for (dr, row) in dr_o.chunks_exact_mut(f).zip(djoint.chunks_exact(2 * f)) {
            dr.copy_from_slice(&row[f..]);
        }
        if let Some((kappa_t, beta_t)) = kappa_t {
            let beta = host(&beta_t, c1)?;
            let total = &tr.total[..b * f];
            let joint_copy = host(&joint_t, c4)?;
            let dbeta_t = buffer(&mut tr.dbeta, &[(n * b) as i64, f as i64])?.shallow_clone();
            let dkappa = sized(&mut tr.dkappa, n * b * f);
            let mut scratch = vec![0.0f32; 2 * b * f];
            {
                // SAFETY: as above.
                let dbeta = unsafe { host_mut(&dbeta_t)? };
                let ins = [&tr.w[..n * b * f], beta, total, joint_copy, djoint];
                with_best_simd!(F => attention_backward::<F>(dims, ins, &mut scratch, dbeta, dkappa));
            }
            let dk_psi_t = tr
                .psi
                .backward(&self.psi_hr, &kappa_t, &dbeta_t, true)?
                .ok_or_else(no_grad)?;
            let dk_psi = host(&dk_psi_t, c2)?;
            let dh_o = sized(&mut tr.dh_o, n * b * f);
            let ins = (
                &tr.dkappa[..n * b * f],
                dk_psi,
                &tr.gru.out[..],
                &tr.robot.out[..],
            );
            with_best_simd!(F => kappa_backward::<F>(dims, ins, dh_o, &mut tr.dr_o));
            self.human_gru.backward_train(&mut tr.gru, &tr.dh_o)?;
        }
        self.robot_gru.backward_train(&mut tr.robot, &tr.dr_o)?;
        Ok(loss)
    }
}

#[cfg(test)]
mod tests;
