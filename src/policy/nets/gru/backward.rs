//! The training path of the GRUs: a forward that keeps what the backward needs (a "tape"), and
//! the hand-derived backward, for CAM-RL's fused training step (`cam_rl/backward.rs`).
//!
//! Same maths as [`BiGru::forward`] / [`ZeroStateGruCell::forward`] (PyTorch gate form, masked
//! steps keep the state). Layout is row-major ("batch-major") so that the matrix products map
//! straight onto libtorch: the gate arithmetic of a step is one Rust pass over `[2, B, H]`.
//!
//! Backward of one step, with g = ∂L/∂h' (incoming), m the step mask, h the previous state:
//! - masked blend h'' = m·h' + (1 − m)·h: ∂h' = m·g, ∂h += (1 − m)·g;
//! - h' = c + z(h − c): ∂c = (1 − z)∂h', ∂z = (h − c)∂h', ∂h += z·∂h';
//! - c = tanh(a_n), a_n = gi_n + r ⊙ (W_hn h + b_hn): ∂a_n = (1 − c²)∂c, ∂r = ∂a_n ⊙ (W_hn h + b_hn);
//! - r, z = σ(·): ∂a_r = r(1 − r)∂r, ∂a_z = z(1 − z)∂z;
//! - ∂gi = [∂a_r, ∂a_z, ∂a_n], ∂gh = [∂a_r, ∂a_z, r ⊙ ∂a_n], ∂h += W_hhᵀ ∂gh (one `baddbmm`).
//!
//! The weight gradients are then a handful of large products over all steps at once.

use super::super::backward::{add_grad, add_grad_rows, grad_of, sized};
use super::fused::{buffer, host, host_mut, madd, sigmoid_impl, tanh_impl, with_best_simd};
use super::{BiGru, ZeroStateGruCell};
use tch::{TchError, Tensor};

/// What [`BiGru::forward_train`] keeps for [`BiGru::backward_train`], plus the backward's
/// buffers (persistent between calls: no large allocation per step).
#[derive(Debug, Default)]
pub struct BiGruTape {
    b: usize,
    n: usize,
    /// `[B·N, input]` the inputs (row b·N + position).
    x: Option<Tensor>,
    /// `[B, N]` the mask; empty without padding.
    mask: Vec<f32>,
    /// `[B·N, 6H]` input projections W_ih x + b_ih (columns: direction, gate r z n, unit).
    gi: Option<Tensor>,
    /// `[2, B, 3H]` W_hh h of the current step.
    gh: Option<Tensor>,
    /// `[2, N, B, H]` per direction and step: the state after it.
    hs: Option<Tensor>,
    /// `[2, N, B, H]` r, z, candidate c and W_hn h + b_hn per step.
    r: Vec<f32>,
    z: Vec<f32>,
    c: Vec<f32>,
    ghn: Vec<f32>,
    /// `[N·B, 2H]` the output h_o (row position·B + b, forward ‖ backward state).
    pub out: Vec<f32>,
    /// Backward: `[B·N, 6H]` ∂gi, `[2, N, B, 3H]` ∂gh, `[2, B, H]` ∂h carried outside W_hh
    /// and through it (∂gh W_hh of the step after).
    dgi: Option<Tensor>,
    dgh: Option<Tensor>,
    dh: Option<Tensor>,
    dhw: Option<Tensor>,
}

/// f32 lanes of one AVX2 vector: the gate loops run in chunks of this many units.
const LANES: usize = 8;

/// Step sizes.
#[derive(Clone, Copy)]
struct Dims {
    b: usize,
    n: usize,
    h: usize,
}

/// The tape's per-step activations, mutably.
struct StepTape<'a> {
    hs: &'a mut [f32],
    r: &'a mut [f32],
    z: &'a mut [f32],
    c: &'a mut [f32],
    ghn: &'a mut [f32],
    out: &'a mut [f32],
}

/// Forward of step `t`, both directions: `gi` `[B·N, 6H]`, `gh` `[2, B, 3H]` (at t = 0, where
/// h = 0, a slice of zeros), `b_hh` `[2, 3H]`, `mask` `[B, N]` (empty without padding),
/// `zeros` at least 3H zeros (the state before the first step).
#[inline(always)]
fn step_forward<const FMA: bool, const MASK: bool>(
    Dims { b, n, h }: Dims,
    t: usize,
    [gi, gh, b_hh, mask, zeros]: [&[f32]; 5],
    tp: StepTape<'_>,
) {
    let g = 3 * h;
    for d in 0..2 {
        let pos = if d == 0 { t } else { n - 1 - t };
        let bh = &b_hh[d * g..][..g];
        for bb in 0..b {
            let m = if MASK { mask[bb * n + pos] } else { 1.0 };
            let gi_row = &gi[(bb * n + pos) * 2 * g + d * g..][..g];
            let gh_row = if t > 0 {
                &gh[(d * b + bb) * g..][..g]
            } else {
                &zeros[..g]
            };
            let cur = ((d * n + t) * b + bb) * h;
            // The previous state (step t − 1 of this direction) lies B·H before this one.
            let (prev_part, cur_part) = tp.hs.split_at_mut(cur);
            let prev = if t > 0 {
                &prev_part[cur - b * h..][..h]
            } else {
                &zeros[..h]
            };
            let hs = &mut cur_part[..h];
            let (r, z) = (&mut tp.r[cur..][..h], &mut tp.z[cur..][..h]);
            let (c, ghn) = (&mut tp.c[cur..][..h], &mut tp.ghn[cur..][..h]);
            let out = &mut tp.out[(pos * b + bb) * 2 * h + d * h..][..h];
            let [gi_r, gi_z, gi_n] = gates(gi_row, h);
            let [gh_r, gh_z, gh_n] = gates(gh_row, h);
            let [bh_r, bh_z, bh_n] = gates(bh, h);
            // Chunks of `LANES` units, the last one overlapping the one before where H is not
            // a multiple (H = 50: 7 full vectors instead of 6 and 2 scalar units). The loop
            // only reads the inputs and the previous state, so recomputing a unit writes the
            // same values again.
            macro_rules! units {
                ($span:expr) => {{
                    let span = $span;
                    forward_lanes::<FMA, MASK>(
                        m,
                        [
                            &gi_r[span.clone()],
                            &gi_z[span.clone()],
                            &gi_n[span.clone()],
                        ],
                        [
                            &gh_r[span.clone()],
                            &gh_z[span.clone()],
                            &gh_n[span.clone()],
                        ],
                        [
                            &bh_r[span.clone()],
                            &bh_z[span.clone()],
                            &bh_n[span.clone()],
                        ],
                        &prev[span.clone()],
                        [
                            &mut hs[span.clone()],
                            &mut r[span.clone()],
                            &mut z[span.clone()],
                            &mut c[span.clone()],
                            &mut ghn[span.clone()],
                            &mut out[span],
                        ],
                    )
                }};
            }
            if h >= LANES {
                let mut start = 0;
                while start < h {
                    let at = start.min(h - LANES);
                    units!(at..at + LANES);
                    start = at + LANES;
                }
            } else {
                units!(0..h);
            }
        }
    }
}

/// [`step_forward`] for a span of units of one row (one state, one direction): gate inputs gi,
/// gh, b_hh (r, z, n each), the previous state, and the six outputs (new state, r, z, c,
/// W_hn h + b_hn, h_o), all of the span's length.
#[inline(always)]
fn forward_lanes<const FMA: bool, const MASK: bool>(
    m: f32,
    [gi_r, gi_z, gi_n]: [&[f32]; 3],
    [gh_r, gh_z, gh_n]: [&[f32]; 3],
    [bh_r, bh_z, bh_n]: [&[f32]; 3],
    prev: &[f32],
    [hs, r, z, c, ghn, out]: [&mut [f32]; 6],
) {
    forward_units::<FMA, MASK>(
        m, gi_r, gi_z, gi_n, gh_r, gh_z, gh_n, bh_r, bh_z, bh_n, prev, hs, r, z, c, ghn, out,
    );
}

/// The loop of [`forward_lanes`]. Every slice is its own argument so that the compiler knows
/// they do not overlap (the buffers come from raw tensor pointers, which carry no such
/// knowledge) and vectorises the loop without spilling.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn forward_units<const FMA: bool, const MASK: bool>(
    m: f32,
    gi_r: &[f32],
    gi_z: &[f32],
    gi_n: &[f32],
    gh_r: &[f32],
    gh_z: &[f32],
    gh_n: &[f32],
    bh_r: &[f32],
    bh_z: &[f32],
    bh_n: &[f32],
    prev: &[f32],
    hs: &mut [f32],
    r: &mut [f32],
    z: &mut [f32],
    c: &mut [f32],
    ghn: &mut [f32],
    out: &mut [f32],
) {
    let h = prev.len();
    let (gi_r, gi_z, gi_n) = (&gi_r[..h], &gi_z[..h], &gi_n[..h]);
    let (gh_r, gh_z, gh_n) = (&gh_r[..h], &gh_z[..h], &gh_n[..h]);
    let (bh_r, bh_z, bh_n) = (&bh_r[..h], &bh_z[..h], &bh_n[..h]);
    let (hs, r, z, c, ghn, out) = (
        &mut hs[..h],
        &mut r[..h],
        &mut z[..h],
        &mut c[..h],
        &mut ghn[..h],
        &mut out[..h],
    );
    for j in 0..h {
        let hprev = prev[j];
        let rr = sigmoid_impl::<FMA>(gi_r[j] + (gh_r[j] + bh_r[j]));
        let zz = sigmoid_impl::<FMA>(gi_z[j] + (gh_z[j] + bh_z[j]));
        let hn = gh_n[j] + bh_n[j];
        let cc = tanh_impl::<FMA>(madd::<FMA>(rr, hn, gi_n[j]));
        let mut new = madd::<FMA>(zz, hprev - cc, cc);
        if MASK {
            new = madd::<FMA>(m, new - hprev, hprev);
        }
        hs[j] = new;
        r[j] = rr;
        z[j] = zz;
        c[j] = cc;
        ghn[j] = hn;
        out[j] = new;
    }
}

/// The tape's activations, read-only, and the backward's per-step outputs.
struct StepGrad<'a> {
    hs: &'a [f32],
    r: &'a [f32],
    z: &'a [f32],
    c: &'a [f32],
    ghn: &'a [f32],
    /// `[N·B, 2H]` ∂L/∂h_o.
    d_out: &'a [f32],
    dgi: &'a mut [f32],
    dgh: &'a mut [f32],
    dh: &'a mut [f32],
    /// `[2, B, H]` ∂gh W_hh of the step after (zeros at the last step).
    dhw: &'a [f32],
}

/// Backward of step `t`, both directions (module docs): ∂h = `dh` + `dhw` (carried from the
/// step after) + the step's output gradient; writes ∂gi, ∂gh of the step and leaves in `dh`
/// the part of ∂h_{t−1} that does not go through W_hh (the caller computes ∂gh W_hh into
/// `dhw`: one `bmm` without accumulation, which is faster than a `baddbmm_` in place).
#[inline(always)]
fn step_backward<const FMA: bool, const MASK: bool>(
    Dims { b, n, h }: Dims,
    t: usize,
    (mask, zeros): (&[f32], &[f32]),
    s: StepGrad<'_>,
) {
    let g = 3 * h;
    for d in 0..2 {
        let pos = if d == 0 { t } else { n - 1 - t };
        for bb in 0..b {
            let m = if MASK { mask[bb * n + pos] } else { 1.0 };
            let cur = ((d * n + t) * b + bb) * h;
            let prev = if t > 0 {
                &s.hs[cur - b * h..][..h]
            } else {
                &zeros[..h]
            };
            let (r, z) = (&s.r[cur..][..h], &s.z[cur..][..h]);
            let (c, ghn) = (&s.c[cur..][..h], &s.ghn[cur..][..h]);
            let d_out = &s.d_out[(pos * b + bb) * 2 * h + d * h..][..h];
            let dh = &mut s.dh[(d * b + bb) * h..][..h];
            let dhw = &s.dhw[(d * b + bb) * h..][..h];
            let [dgi_r, dgi_z, dgi_n] =
                gates_mut(&mut s.dgi[(bb * n + pos) * 2 * g + d * g..][..g], h);
            let [dgh_r, dgh_z, dgh_n] = gates_mut(&mut s.dgh[((d * n + t) * b + bb) * g..][..g], h);
            backward_lanes::<FMA, MASK>(
                m, prev, r, z, c, ghn, d_out, dhw, dh, dgi_r, dgi_z, dgi_n, dgh_r, dgh_z, dgh_n,
            );
        }
    }
}

/// [`step_backward`] for one row (one state, one direction, H units): every slice is its own
/// argument so that the compiler knows they do not overlap (the buffers come from raw tensor
/// pointers, which carry no such knowledge) and vectorises the loop.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn backward_lanes<const FMA: bool, const MASK: bool>(
    m: f32,
    prev: &[f32],
    r: &[f32],
    z: &[f32],
    c: &[f32],
    ghn: &[f32],
    d_out: &[f32],
    dhw: &[f32],
    dh: &mut [f32],
    dgi_r: &mut [f32],
    dgi_z: &mut [f32],
    dgi_n: &mut [f32],
    dgh_r: &mut [f32],
    dgh_z: &mut [f32],
    dgh_n: &mut [f32],
) {
    let h = dh.len();
    let (prev, r, z, c, ghn, d_out, dhw) = (
        &prev[..h],
        &r[..h],
        &z[..h],
        &c[..h],
        &ghn[..h],
        &d_out[..h],
        &dhw[..h],
    );
    let (dgi_r, dgi_z, dgi_n) = (&mut dgi_r[..h], &mut dgi_z[..h], &mut dgi_n[..h]);
    let (dgh_r, dgh_z, dgh_n) = (&mut dgh_r[..h], &mut dgh_z[..h], &mut dgh_n[..h]);
    for j in 0..h {
        let grad = dh[j] + dhw[j] + d_out[j];
        let (dnew, mut dprev) = if MASK {
            (m * grad, (1.0 - m) * grad)
        } else {
            (grad, 0.0)
        };
        let (rr, zz, cc) = (r[j], z[j], c[j]);
        let dc = dnew * (1.0 - zz);
        let dz = dnew * (prev[j] - cc);
        dprev = madd::<FMA>(dnew, zz, dprev);
        let dan = dc * (1.0 - cc * cc);
        let dar = dan * ghn[j] * (rr * (1.0 - rr));
        let daz = dz * (zz * (1.0 - zz));
        dgi_r[j] = dar;
        dgi_z[j] = daz;
        dgi_n[j] = dan;
        dgh_r[j] = dar;
        dgh_z[j] = daz;
        dgh_n[j] = dan * rr;
        dh[j] = dprev;
    }
}

/// The r, z, n parts (`h` each) of a gate row: exact-length slices, so that the loops over
/// them carry no bounds checks and vectorise.
#[inline(always)]
fn gates(row: &[f32], h: usize) -> [&[f32]; 3] {
    let (r, rest) = row.split_at(h);
    let (z, n) = rest.split_at(h);
    [r, &z[..h], &n[..h]]
}

/// [`gates`], mutably.
#[inline(always)]
fn gates_mut(row: &mut [f32], h: usize) -> [&mut [f32]; 3] {
    let (r, rest) = row.split_at_mut(h);
    let (z, n) = rest.split_at_mut(h);
    [r, &mut z[..h], &mut n[..h]]
}

impl BiGru {
    /// Training forward of `humans` `[B, N, input]` (the [`super::super::StateBatch`] layout,
    /// f32) with `mask` `[B, N]` (`None`: no padding): fills `tape`, whose `out` is then h_o
    /// `[N·B, 2H]` (row position·B + b). Call under `tch::no_grad`; N ≥ 1.
    pub fn forward_train(
        &self,
        humans: &Tensor,
        mask: Option<&[f32]>,
        tape: &mut BiGruTape,
    ) -> Result<(), TchError> {
        let size = humans.size();
        let (b, n, f) = (size[0] as usize, size[1] as usize, size[2]);
        let h = self.hidden as usize;
        let dims = Dims { b, n, h };
        tape.b = b;
        tape.n = n;
        tape.mask.clear();
        if let Some(m) = mask {
            tape.mask.extend_from_slice(&m[..b * n]);
        }
        let x = humans.f_contiguous()?.f_view([(b * n) as i64, f])?;
        // All input projections, both directions, in one product: [B·N, F] × [F, 6H].
        let w_ih = Tensor::f_cat(&self.w_ih, 0)?;
        let b_ih = Tensor::f_cat(&self.b_ih, 0)?;
        let gi_t = buffer(&mut tape.gi, &[(b * n) as i64, 6 * h as i64])?;
        let _ = b_ih.f_addmm_out(gi_t, &x, &w_ih.f_tr()?)?;
        tape.x = Some(x);
        // W_hhᵀ [2, H, 3H], contiguous: `bmm` is ≈ 30 % slower on the transposed view.
        let w_hh = Tensor::f_stack(&self.w_hh, 0)?
            .f_transpose(1, 2)?
            .f_contiguous()?;
        let b_hh_t = Tensor::f_stack(&self.b_hh, 0)?;
        let mut b_buf = Vec::new();
        let b_hh = host(&b_hh_t, &mut b_buf)?;
        let hs_t = buffer(&mut tape.hs, &[2, n as i64, b as i64, h as i64])?;
        let gh_t = buffer(&mut tape.gh, &[2, b as i64, 3 * h as i64])?;
        let len = 2 * n * b * h;
        for v in [&mut tape.r, &mut tape.z, &mut tape.c, &mut tape.ghn] {
            sized(v, len);
        }
        sized(&mut tape.out, n * b * 2 * h);
        let zeros = vec![0.0f32; 3 * h];
        let mut gi_buf = Vec::new();
        let mut gh_buf = Vec::new();
        for t in 0..n {
            if t > 0 {
                let _ = hs_t.f_select(1, (t - 1) as i64)?.f_bmm_out(gh_t, &w_hh)?;
            }
            let gi = host(gi_t, &mut gi_buf)?;
            let gh = host(gh_t, &mut gh_buf)?;
            // SAFETY: `hs_t` comes from `buffer`; no op reads it while the slice lives.
            let hs = unsafe { host_mut(hs_t)? };
            let tp = StepTape {
                hs,
                r: &mut tape.r,
                z: &mut tape.z,
                c: &mut tape.c,
                ghn: &mut tape.ghn,
                out: &mut tape.out,
            };
            let ins = [gi, gh, b_hh, &tape.mask[..], &zeros[..]];
            if tape.mask.is_empty() {
                with_best_simd!(F => step_forward::<F, false>(dims, t, ins, tp));
            } else {
                with_best_simd!(F => step_forward::<F, true>(dims, t, ins, tp));
            }
        }
        Ok(())
    }

    /// Backward of the last [`BiGru::forward_train`]: `d_out` `[N·B, 2H]` = ∂L/∂h_o;
    /// accumulates into the gradients of all eight parameters (they must exist, see
    /// [`ensure_grads`](super::super::backward::ensure_grads)). Call under `tch::no_grad`.
    pub fn backward_train(&self, tape: &mut BiGruTape, d_out: &[f32]) -> Result<(), TchError> {
        let (b, n, h) = (tape.b, tape.n, self.hidden as usize);
        let dims = Dims { b, n, h };
        let (hs_t, x) = match (&tape.hs, &tape.x) {
            (Some(hs), Some(x)) if d_out.len() >= n * b * 2 * h => (hs, x),
            _ => return Err(TchError::Shape("BiGru::backward_train: no tape".into())),
        };
        let g = 3 * h as i64;
        let dgi_t = buffer(&mut tape.dgi, &[(b * n) as i64, 2 * g])?;
        let dgh_t = buffer(&mut tape.dgh, &[2, n as i64, b as i64, g])?;
        let dh_t = buffer(&mut tape.dh, &[2, b as i64, h as i64])?;
        let dhw_t = buffer(&mut tape.dhw, &[2, b as i64, h as i64])?;
        let w_hh = Tensor::f_stack(&self.w_hh, 0)?;
        let zeros = vec![0.0f32; h];
        let mut hs_buf = Vec::new();
        // SAFETY: `dh_t`, `dhw_t` come from `buffer`; nothing else uses them here.
        unsafe { host_mut(dh_t)? }.fill(0.0);
        unsafe { host_mut(dhw_t)? }.fill(0.0);
        let mut dhw_buf = Vec::new();
        for t in (0..n).rev() {
            {
                let hs = host(hs_t, &mut hs_buf)?;
                let dhw = host(dhw_t, &mut dhw_buf)?;
                // SAFETY: three distinct tensors from `buffer`; the slices end before the
                // next op reads them.
                let (dgi, dgh, dh) =
                    unsafe { (host_mut(dgi_t)?, host_mut(dgh_t)?, host_mut(dh_t)?) };
                let s = StepGrad {
                    hs,
                    r: &tape.r,
                    z: &tape.z,
                    c: &tape.c,
                    ghn: &tape.ghn,
                    d_out,
                    dgi,
                    dgh,
                    dh,
                    dhw,
                };
                let ins = (&tape.mask[..], &zeros[..]);
                if tape.mask.is_empty() {
                    with_best_simd!(F => step_backward::<F, false>(dims, t, ins, s));
                } else {
                    with_best_simd!(F => step_backward::<F, true>(dims, t, ins, s));
                }
            }
            if t > 0 {
                // ∂h_{t−1} gets ∂gh W_hh, both directions: [2, B, 3H] × [2, 3H, H].
                let _ = dgh_t.f_select(1, t as i64)?.f_bmm_out(dhw_t, &w_hh)?;
            }
        }
        // ∂W_ih of both directions as one product xᵀ ∂gi `[input, 6H]`, transposed into the
        // gradients: MKL runs [6H, B·N] × [B·N, input] (a 7-column output) ≈ 5× slower.
        let dw_ih = x.f_tr()?.f_mm(dgi_t)?;
        let db_ih = dgi_t.f_sum_dim_intlist(0, false, tch::Kind::Float)?;
        for d in 0..2 {
            let cols = |t: &Tensor| t.f_narrow(-1, d as i64 * g, g);
            add_grad(&self.w_ih[d], &cols(&dw_ih)?.f_tr()?)?;
            add_grad(&self.b_ih[d], &cols(&db_ih)?)?;
            let dgh = dgh_t.f_select(0, d as i64)?;
            add_grad_rows(&self.b_hh[d], &dgh.f_view([(n * b) as i64, g])?)?;
            if n > 1 {
                // W_hh met the states of steps 0..N−1 at steps 1..N.
                let rows = ((n - 1) * b) as i64;
                let dgh = dgh.f_narrow(0, 1, (n - 1) as i64)?.f_reshape([rows, g])?;
                let prev = hs_t
                    .f_select(0, d as i64)?
                    .f_narrow(0, 0, (n - 1) as i64)?
                    .f_reshape([rows, h as i64])?;
                let _ = grad_of(&self.w_hh[d])?.f_addmm_(&dgh.f_tr()?, &prev)?;
            }
        }
        Ok(())
    }

    /// The parameters that a sequence of `n` ≥ 1 steps uses: W_hh only from two steps on
    /// (the first step starts from h = 0), so autograd gives it no gradient for n = 1.
    pub(crate) fn parameters(&self, n: usize) -> Vec<&Tensor> {
        let mut out = Vec::with_capacity(8);
        for d in 0..2 {
            out.extend([&self.w_ih[d], &self.b_ih[d], &self.b_hh[d]]);
            if n > 1 {
                out.push(&self.w_hh[d]);
            }
        }
        out
    }
}

/// What [`ZeroStateGruCell::forward_train`] keeps for its backward.
#[derive(Debug, Default)]
pub struct CellTape {
    /// `[B, input]` the input.
    x: Option<Tensor>,
    /// `[B, G]` r, z and the candidate n.
    r: Vec<f32>,
    z: Vec<f32>,
    n: Vec<f32>,
    /// `[B, G]` the output state.
    pub out: Vec<f32>,
    /// Backward: `[B, 3G]` ∂gi, `[3G]` ∂b_hh.
    dgi: Option<Tensor>,
    db_hh: Vec<f32>,
}

/// The cell's gates with their tape: `gi` `[B, 3G]`, `bias` = b_hh `[3G]`.
#[inline(always)]
fn cell_forward<const FMA: bool>(gi: &[f32], bias: &[f32], g: usize, tape: &mut CellTape) {
    let (b_r, b_z, b_n) = (&bias[..g], &bias[g..2 * g], &bias[2 * g..3 * g]);
    let rows = gi.chunks_exact(3 * g).zip(tape.out.chunks_exact_mut(g));
    let tapes = tape
        .r
        .chunks_exact_mut(g)
        .zip(tape.z.chunks_exact_mut(g))
        .zip(tape.n.chunks_exact_mut(g));
    for ((row, dst), ((r, z), n)) in rows.zip(tapes) {
        let [gi_r, gi_z, gi_n] = gates(row, g);
        let (r, z, n, dst) = (&mut r[..g], &mut z[..g], &mut n[..g], &mut dst[..g]);
        for j in 0..g {
            r[j] = sigmoid_impl::<FMA>(gi_r[j] + b_r[j]);
            z[j] = sigmoid_impl::<FMA>(gi_z[j] + b_z[j]);
            n[j] = tanh_impl::<FMA>(madd::<FMA>(r[j], b_n[j], gi_n[j]));
            dst[j] = n[j] - z[j] * n[j];
        }
    }
}

/// The cell's backward: `d_out` `[B, G]` → ∂gi `[B, 3G]`, ∂b_hh accumulated in `db_hh`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn cell_backward<const FMA: bool>(
    d_out: &[f32],
    (r, z, n): (&[f32], &[f32], &[f32]),
    b_n: &[f32],
    g: usize,
    dgi: &mut [f32],
    db_hh: &mut [f32],
) {
    db_hh.fill(0.0);
    let [db_r, db_z, db_n] = gates_mut(db_hh, g);
    let b_n = &b_n[..g];
    let rows = d_out.chunks_exact(g).zip(dgi.chunks_exact_mut(3 * g));
    let tapes = r
        .chunks_exact(g)
        .zip(z.chunks_exact(g))
        .zip(n.chunks_exact(g));
    for ((dy, dgi), ((r, z), n)) in rows.zip(tapes) {
        let [dgi_r, dgi_z, dgi_n] = gates_mut(dgi, g);
        cell_lanes::<FMA>(dy, r, z, n, b_n, dgi_r, dgi_z, dgi_n, db_r, db_z, db_n);
    }
}

/// [`cell_backward`] for one row: ∂h, r, z, n, b_hn in, ∂gi out, ∂b_hh accumulated. Every
/// slice is its own argument so that the compiler sees them as non-overlapping (∂gi is a raw
/// tensor buffer) and vectorises the loop.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn cell_lanes<const FMA: bool>(
    dy: &[f32],
    r: &[f32],
    z: &[f32],
    n: &[f32],
    b_n: &[f32],
    dgi_r: &mut [f32],
    dgi_z: &mut [f32],
    dgi_n: &mut [f32],
    db_r: &mut [f32],
    db_z: &mut [f32],
    db_n: &mut [f32],
) {
    let g = dy.len();
    let (r, z, n, b_n) = (&r[..g], &z[..g], &n[..g], &b_n[..g]);
    let (dgi_r, dgi_z, dgi_n) = (&mut dgi_r[..g], &mut dgi_z[..g], &mut dgi_n[..g]);
    let (db_r, db_z, db_n) = (&mut db_r[..g], &mut db_z[..g], &mut db_n[..g]);
    for j in 0..g {
        // h = n − z·n: ∂n = (1 − z)∂h, ∂z = −n·∂h.
        let dn = dy[j] * (1.0 - z[j]);
        let dz = -dy[j] * n[j];
        let dan = dn * (1.0 - n[j] * n[j]);
        let dar = dan * b_n[j] * (r[j] * (1.0 - r[j]));
        let daz = dz * (z[j] * (1.0 - z[j]));
        dgi_r[j] = dar;
        dgi_z[j] = daz;
        dgi_n[j] = dan;
        db_r[j] += dar;
        db_z[j] += daz;
        db_n[j] = madd::<FMA>(dan, r[j], db_n[j]);
    }
}

impl ZeroStateGruCell {
    /// Training forward of `x` `[B, input]`: fills `tape`, whose `out` is then the state
    /// `[B, G]`. Call under `tch::no_grad`.
    pub fn forward_train(&self, x: &Tensor, tape: &mut CellTape) -> Result<(), TchError> {
        let g = self.hidden as usize;
        let gi_t = self.b_ih.f_addmm(x, &self.w_ih.f_tr()?)?;
        let (mut gi_buf, mut b_buf) = (Vec::new(), Vec::new());
        let gi = host(&gi_t, &mut gi_buf)?;
        let bias = host(&self.b_hh, &mut b_buf)?;
        let rows = gi.len() / (3 * g).max(1);
        if bias.len() < 3 * g {
            return Err(TchError::Shape("ZeroStateGruCell: bias too short".into()));
        }
        for v in [&mut tape.r, &mut tape.z, &mut tape.n, &mut tape.out] {
            sized(v, rows * g);
        }
        with_best_simd!(F => cell_forward::<F>(gi, bias, g, tape));
        tape.x = Some(x.shallow_clone());
        Ok(())
    }

    /// Backward of the last [`ZeroStateGruCell::forward_train`] for `d_out` `[B, G]`;
    /// accumulates into the three parameters' gradients.
    pub fn backward_train(&self, tape: &mut CellTape, d_out: &[f32]) -> Result<(), TchError> {
        let g = self.hidden as usize;
        let x = match &tape.x {
            Some(x) if d_out.len() == tape.out.len() => x.shallow_clone(),
            _ => return Err(TchError::Shape("ZeroStateGruCell: no tape".into())),
        };
        let rows = d_out.len() / g.max(1);
        let mut b_buf = Vec::new();
        let b_hh = host(&self.b_hh, &mut b_buf)?;
        let dgi_t = buffer(&mut tape.dgi, &[rows as i64, 3 * g as i64])?;
        sized(&mut tape.db_hh, 3 * g);
        {
            // SAFETY: `dgi_t` comes from `buffer`; the slice ends before it is read.
            let dgi = unsafe { host_mut(dgi_t)? };
            let saved = (&tape.r[..], &tape.z[..], &tape.n[..]);
            let b_n = &b_hh[2 * g..3 * g];
            with_best_simd!(F => cell_backward::<F>(d_out, saved, b_n, g, dgi, &mut tape.db_hh));
        }
        let _ = grad_of(&self.w_ih)?.f_addmm_(&dgi_t.f_tr()?, &x)?;
        add_grad_rows(&self.b_ih, dgi_t)?;
        add_grad(&self.b_hh, &Tensor::f_from_slice(&tape.db_hh)?)?;
        Ok(())
    }

    /// The three parameters.
    pub(crate) fn parameters(&self) -> [&Tensor; 3] {
        [&self.w_ih, &self.b_ih, &self.b_hh]
    }
}
