//! SARL's fused training step ([`Sarl::fused_mse_backward`]): the MSE loss of a batch and the
//! gradient of every parameter, with a hand-derived backward instead of tch autograd.
//!
//! Same maths as [`Sarl`]'s forward (the parent module's steps), in row layout: human slot i
//! of state b is row b·N + i (the batch's own `[B, N, ·]` order), keeping what the backward
//! needs. The matrix products stay in libtorch (into persistent buffers, `MlpTape` of
//! `nets/backward.rs`), every elementwise stage is a Rust pass over host buffers:
//! 1. X = [δr ; δh_i] `[B·N, 12]`; E = mlp1(X), H = mlp2(E) (ReLU after every layer of both);
//! 2. ē_b = Σ_i m_bi E_bi / max(Σ_i m_bi, 1); A = [E ; ē] (or E without the global state);
//! 3. s = attention(A); w = masked, max-subtracted softmax of s over the real humans
//!    (m > 0.5) of each state, 0 on padding and for a state without real humans;
//! 4. crowd_b = Σ_i w_bi H_bi; V = value([δr ; crowd]), loss = mean((V − y)²).
//!
//! Backward, in reverse: ∂V = 2(V − y)/B; the value head gives ∂crowd;
//! ∂H_bi = w_bi ∂crowd_b, ∂w_bi = ⟨∂crowd_b, H_bi⟩, ∂s_bi = w_bi (∂w_bi − Σ_j w_bj ∂w_bj)
//! (the max is a constant, the sum ≥ 1 so its clamp is inactive, padding has w = 0 and gets
//! 0); the attention MLP gives ∂A; ∂E = ∂A[:, ..E] + m_bi / max(Σ m, 1) · Σ_j ∂A_bj[E..] +
//! mlp2's ∂E; mlp1 last (its input is data: no input gradient). With N = 0 the crowd is 0
//! and only the value head gets gradients, as with autograd.

use super::super::backward::{ensure_grads, mse_grad, sized, DenseLayers, MlpTape};
use super::super::gru::{buffer, host, host_mut};
use super::Sarl;
use crate::policy::nets::{StateBatch, HUMAN_DIM, ROBOT_DIM};
use tch::{Device, Kind, TchError, Tensor};

/// The fused training step's buffers and tape, kept between calls.
#[derive(Debug, Default)]
pub(super) struct Train {
    mlp1: MlpTape,
    mlp2: MlpTape,
    attention: MlpTape,
    value: MlpTape,
    /// `[B·N, 12]` the pairs X.
    pairs: Option<Tensor>,
    /// `[B·N, 2E]` the attention's input [E ; ē] (with the global state only).
    att_in: Option<Tensor>,
    /// `[B·N]` the softmax weights w.
    w: Vec<f32>,
    /// `[B]` Σ_i m_bi (clamped to ≥ 1), the mean's divisor.
    count: Vec<f32>,
    /// `[B, 5 + C]` the value head's input [δr ; crowd].
    joint: Option<Tensor>,
    /// `[B, 1]` ∂L/∂V; `[B·N, C]` ∂H; `[B·N, 1]` ∂s; `[B·N, E]` ∂E.
    dv: Option<Tensor>,
    dh: Option<Tensor>,
    ds: Option<Tensor>,
    de: Option<Tensor>,
    /// `[B·N]` ∂w; `[B, E]` Σ_j ∂ē of the attention input.
    dw: Vec<f64>,
    dmean: Vec<f32>,
    /// Copies of tensors that cannot be borrowed in place.
    copies: [Vec<f32>; 7],
}

/// The error of an MLP backward that was asked for its input gradient and gave none.
fn no_grad() -> TchError {
    TchError::Shape("MlpTape::backward: no input gradient".into())
}

impl Sarl {
    /// Every parameter that a step over `n` human slots touches: the crowd branch's (mlp1,
    /// mlp2, attention) only for n ≥ 1 (autograd leaves them alone otherwise).
    fn trained_parameters(&self, n: usize) -> Option<Vec<&Tensor>> {
        let mut mlps = vec![&self.value];
        if n > 0 {
            mlps.extend([&self.mlp1, &self.mlp2, &self.attention]);
        }
        let mut out = Vec::new();
        for mlp in mlps {
            out.extend(mlp.dense_layers()?.into_iter().flat_map(|(w, b)| [w, b]));
        }
        Some(out)
    }

    /// The fused training step ([`crate::policy::nets::ValueNet::mse_backward`]): `None`
    /// where it does not apply (not CPU f32, shapes other than the batch layout, `targets` not
    /// `[B]`, an empty batch, a layer without bias, frozen parameters, or a re-entrant call)
    /// and the caller runs autograd instead.
    pub(super) fn fused_mse_backward(
        &self,
        batch: &StateBatch,
        targets: &Tensor,
    ) -> Option<Result<f64, TchError>> {
        let size = batch.humans.size();
        let cpu_f32 =
            |t: &Tensor| t.device() == Device::Cpu && t.f_kind().ok() == Some(Kind::Float);
        let usable = size.len() == 3
            && size[0] > 0
            && size[2] == HUMAN_DIM
            && batch.robot.size() == [size[0], ROBOT_DIM]
            && batch.mask.size() == [size[0], size[1]]
            && targets.size() == [size[0]]
            && [&batch.robot, &batch.humans, &batch.mask, targets]
                .into_iter()
                .all(cpu_f32)
            && self
                .trained_parameters(1)
                .is_some_and(|ps| ps.iter().all(|p| p.requires_grad()));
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
        let (rd, hd) = (ROBOT_DIM as usize, HUMAN_DIM as usize);
        let c = self.crowd_dim as usize;
        let params = self
            .trained_parameters(n)
            .ok_or_else(|| TchError::Shape("Sarl: a layer has no bias".into()))?;
        ensure_grads(&params)?;
        let [c0, c1, c2, c3, c4, c5, c6] = &mut tr.copies;
        let robot = host(&batch.robot, c0)?;
        let joint_t = buffer(&mut tr.joint, &[b as i64, (rd + c) as i64])?.shallow_clone();
        {
            // SAFETY: `joint_t` comes from `buffer`; each slice ends before the next op reads it.
            let joint = unsafe { host_mut(&joint_t)? };
            for (row, r) in joint.chunks_exact_mut(rd + c).zip(robot.chunks_exact(rd)) {
                row[..rd].copy_from_slice(r);
                row[rd..].fill(0.0);
            }
        }
        let mask = host(&batch.mask, c1)?;
        // The crowd branch's forward, kept for its backward: (X, E, H, A).
        let crowd = if n > 0 {
            let humans = host(&batch.humans, c2)?;
            // 1. X, E, H.
            let pair = rd + hd;
            let pairs_t = buffer(&mut tr.pairs, &[(b * n) as i64, pair as i64])?.shallow_clone();
            {
                // SAFETY: as above.
                let pairs = unsafe { host_mut(&pairs_t)? };
                for (k, (row, h)) in pairs
                    .chunks_exact_mut(pair)
                    .zip(humans.chunks_exact(hd))
                    .enumerate()
                {
                    row[..rd].copy_from_slice(&robot[(k / n) * rd..][..rd]);
                    row[rd..].copy_from_slice(h);
                }
            }
            let e_t = tr.mlp1.forward(&self.mlp1, &pairs_t)?;
            let h_t = tr.mlp2.forward(&self.mlp2, &e_t)?;
            let e_dim = e_t.size()[1] as usize;
            // 2. A = [E ; ē].
            let count = sized(&mut tr.count, b);
            for (cnt, m) in count.iter_mut().zip(mask.chunks_exact(n)) {
                *cnt = m.iter().sum::<f32>().max(1.0);
            }
            let att_in_t = if self.with_global_state {
                let e = host(&e_t, c3)?;
                let t = buffer(&mut tr.att_in, &[(b * n) as i64, 2 * e_dim as i64])?;
                // SAFETY: as above.
                let a = unsafe { host_mut(t)? };
                let mut mean = vec![0.0f32; e_dim];
                for (bb, &cnt) in count.iter().enumerate() {
                    let rows = bb * n..(bb + 1) * n;
                    mean.fill(0.0);
                    for i in rows.clone() {
                        let m = mask[i];
                        for (s, x) in mean.iter_mut().zip(&e[i * e_dim..][..e_dim]) {
                            *s += x * m;
                        }
                    }
                    for s in mean.iter_mut() {
                        *s /= cnt;
                    }
                    for i in rows {
                        let row = &mut a[i * 2 * e_dim..][..2 * e_dim];
                        row[..e_dim].copy_from_slice(&e[i * e_dim..][..e_dim]);
                        row[e_dim..].copy_from_slice(&mean);
                    }
                }
                t.shallow_clone()
            } else {
                e_t.shallow_clone()
            };
            // 3. s and the softmax weights w.
            let s_t = tr.attention.forward(&self.attention, &att_in_t)?;
            let s = host(&s_t, c4)?;
            let w = sized(&mut tr.w, b * n);
            for ((w, s), m) in w
                .chunks_exact_mut(n)
                .zip(s.chunks_exact(n))
                .zip(mask.chunks_exact(n))
            {
                let max = s
                    .iter()
                    .zip(m)
                    .filter(|(_, &m)| m > 0.5)
                    .map(|(s, _)| *s)
                    .fold(f32::NEG_INFINITY, f32::max);
                let mut total = 0.0f32;
                for ((w, s), &m) in w.iter_mut().zip(s).zip(m) {
                    *w = if m > 0.5 { (s - max).exp() } else { 0.0 };
                    total += *w;
                }
                let total = total.max(f32::MIN_POSITIVE);
                for w in w.iter_mut() {
                    *w /= total;
                }
            }
            // 4. crowd = Σ_i w_i H_i into joint[b, 5..].
            let h = host(&h_t, c5)?;
            // SAFETY: as above.
            let joint = unsafe { host_mut(&joint_t)? };
            for (bb, row) in joint.chunks_exact_mut(rd + c).enumerate() {
                let crowd = &mut row[rd..];
                for i in bb * n..(bb + 1) * n {
                    let wi = tr.w[i];
                    for (s, x) in crowd.iter_mut().zip(&h[i * c..][..c]) {
                        *s += wi * x;
                    }
                }
            }
            Some((pairs_t, e_t, h_t, att_in_t))
        } else {
            None
        };
        // 4. V and the loss; ∂V = 2(V − y)/B.
        let v_t = tr.value.forward(&self.value, &joint_t)?;
        let (loss, dv_t) = mse_grad(&v_t, targets, &mut tr.dv, [&mut *c3, &mut *c4])?;
        // Backward: the value head → ∂crowd (its input gradient only with humans).
        let djoint_t = tr.value.backward(&self.value, &joint_t, dv_t, n > 0)?;
        let (Some((pairs_t, e_t, h_t, att_in_t)), Some(djoint_t)) = (crowd, djoint_t) else {
            return Ok(loss);
        };
        let e_dim = e_t.size()[1] as usize;
        let djoint = host(&djoint_t, c3)?;
        let h = host(&h_t, c5)?;
        // ∂H, ∂w, ∂s.
        let dh_t = buffer(&mut tr.dh, &[(b * n) as i64, c as i64])?.shallow_clone();
        let ds_t = buffer(&mut tr.ds, &[(b * n) as i64, 1])?.shallow_clone();
        {
            // SAFETY: as above (two distinct buffers).
            let (dh, ds) = unsafe { (host_mut(&dh_t)?, host_mut(&ds_t)?) };
            tr.dw.resize(b * n, 0.0);
            let dw = &mut tr.dw[..b * n];
            for bb in 0..b {
                let dcrowd = &djoint[bb * (rd + c) + rd..][..c];
                // ∂w and its w-weighted mean in f64: ∂s subtracts them, and near a one-hot
                // softmax they nearly cancel.
                let mut weighted = 0.0f64;
                for i in bb * n..(bb + 1) * n {
                    let wi = tr.w[i];
                    let hi = &h[i * c..][..c];
                    let mut dot = 0.0f64;
                    for ((d, x), g) in dh[i * c..][..c].iter_mut().zip(hi).zip(dcrowd) {
                        *d = wi * g;
                        dot += f64::from(*x) * f64::from(*g);
                    }
                    dw[i] = dot;
                    weighted += f64::from(wi) * dot;
                }
                for i in bb * n..(bb + 1) * n {
                    ds[i] = (f64::from(tr.w[i]) * (dw[i] - weighted)) as f32;
                }
            }
        }
        // The attention → ∂A; mlp2 → its part of ∂E.
        let da_t = tr
            .attention
            .backward(&self.attention, &att_in_t, &ds_t, true)?
            .ok_or_else(no_grad)?;
        let de2_t = tr
            .mlp2
            .backward(&self.mlp2, &e_t, &dh_t, true)?
            .ok_or_else(no_grad)?;
        let da = host(&da_t, c4)?;
        let de2 = host(&de2_t, c6)?;
        let de_t = buffer(&mut tr.de, &[(b * n) as i64, e_dim as i64])?.shallow_clone();
        {
            // SAFETY: as above.
            let de = unsafe { host_mut(&de_t)? };
            let width = da.len() / (b * n);
            let dmean = sized(&mut tr.dmean, e_dim);
            for bb in 0..b {
                let rows = bb * n..(bb + 1) * n;
                dmean.fill(0.0);
                if self.with_global_state {
                    for i in rows.clone() {
                        for (s, g) in dmean.iter_mut().zip(&da[i * width + e_dim..][..e_dim]) {
                            *s += g;
                        }
                    }
                }
                for i in rows {
                    let scale = mask[i] / tr.count[bb];
                    let (dst, a, e2) = (
                        &mut de[i * e_dim..][..e_dim],
                        &da[i * width..][..e_dim],
                        &de2[i * e_dim..][..e_dim],
                    );
                    for j in 0..e_dim {
                        dst[j] = a[j] + e2[j] + scale * dmean[j];
                    }
                }
            }
        }
        // mlp1: its input is data.
        tr.mlp1.backward(&self.mlp1, &pairs_t, &de_t, false)?;
        Ok(loss)
    }
}

#[cfg(test)]
mod tests;
