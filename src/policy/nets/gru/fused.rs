//! The fused inference path of the GRUs (no autograd), feature-major.
//!
//! [`BiGru::infer`] and [`ZeroStateGruCell::infer`] compute the same maths as the tensor path,
//! with the matrix products still in libtorch (MKL) but all gate arithmetic of a step fused in
//! one Rust pass over host buffers ([`exp_f32`], [`sigmoid_f32`], [`tanh_f32`]: branch-free, so
//! the loops vectorise). Per step that replaces ~10 tensor ops, each with its dispatch and
//! allocation, by one product and one loop; the outputs land directly at their position.
//! Equal to the tensor path within float rounding (tested to 1e-5).

use super::{BiGru, ZeroStateGruCell};
use tch::{Kind, TchError, Tensor};

/// a·b + c, fused (one rounding, one instruction) when `FMA` — only inside code compiled with
/// the `fma` target feature, see [`with_best_simd`] — else as two operations.
#[inline(always)]
pub(crate) fn madd<const FMA: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FMA {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// [`exp_f32`] with the multiply–adds fused or not.
#[inline(always)]
pub(crate) fn exp_impl<const FMA: bool>(x: f32) -> f32 {
    // Adding 1.5·2^23 rounds to the nearest integer and leaves it in the low mantissa bits.
    const SHIFT: f32 = 12_582_912.0;
    let x = x.clamp(-87.0, 88.0);
    let t = madd::<FMA>(x, std::f32::consts::LOG2_E, SHIFT);
    let n = t - SHIFT;
    // Cody–Waite: r = x − n·ln 2 in two parts.
    let r = madd::<FMA>(n, 2.121_944_4e-4, madd::<FMA>(n, -0.693_359_4, x));
    let mut p = madd::<FMA>(1.987_569_1e-4, r, 1.398_199_9e-3);
    p = madd::<FMA>(p, r, 8.333_452e-3);
    p = madd::<FMA>(p, r, 4.166_579_6e-2);
    p = madd::<FMA>(p, r, 0.166_666_65);
    p = madd::<FMA>(p, r, 0.5);
    let y = madd::<FMA>(p, r * r, r + 1.0);
    // 2^n: n + 127 into the exponent field (n ∈ [−126, 127] after the clamp).
    let two_n = f32::from_bits(t.to_bits().wrapping_sub(SHIFT.to_bits()).wrapping_add(127) << 23);
    y * two_n
}

/// σ(x) = 1/(1 + e^−x) via [`exp_impl`].
#[inline(always)]
pub(crate) fn sigmoid_impl<const FMA: bool>(x: f32) -> f32 {
    1.0 / (1.0 + exp_impl::<FMA>(-x))
}

/// tanh(x) = 1 − 2/(e^{2x} + 1) via [`exp_impl`].
#[inline(always)]
pub(crate) fn tanh_impl<const FMA: bool>(x: f32) -> f32 {
    1.0 - 2.0 / (exp_impl::<FMA>(2.0 * x) + 1.0)
}

/// e^x in f32 without a libm call, branch-free so that loops over slices vectorise: Cephes'
/// `expf` (Cody–Waite range reduction, degree-6 polynomial), relative error ≈ 2e-7; the input
/// is clamped to [−87, 88] (no overflow, no subnormal result).
pub fn exp_f32(x: f32) -> f32 {
    exp_impl::<false>(x)
}

/// σ(x) = 1/(1 + e^−x) via [`exp_f32`] (absolute error ≈ 1e-7).
pub fn sigmoid_f32(x: f32) -> f32 {
    sigmoid_impl::<false>(x)
}

/// tanh(x) = 1 − 2/(e^{2x} + 1) via [`exp_f32`] (absolute error ≈ 2e-7).
pub fn tanh_f32(x: f32) -> f32 {
    tanh_impl::<false>(x)
}

/// Evaluates `$body` compiled for AVX2 + FMA when the CPU has them (detected once, cached by
/// std), with the const `$fma` = true, else for the baseline target with `$fma` = false. The
/// hot loops are plain Rust: this only changes how wide the compiler may vectorise them and
/// whether [`madd`] fuses.
macro_rules! with_best_simd {
    ($fma:ident => $body:expr) => {{
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "avx2,fma")]
            unsafe fn avx2<R>(f: impl FnOnce() -> R) -> R {
                f()
            }
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                const $fma: bool = true;
                // SAFETY: the CPU supports AVX2 and FMA (checked just above).
                unsafe { avx2(|| $body) }
            } else {
                const $fma: bool = false;
                $body
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            const $fma: bool = false;
            $body
        }
    }};
}
pub(crate) use with_best_simd;

/// The f32 data of a tensor on the host: borrowed in place for a contiguous f32 CPU tensor,
/// else copied into `buf`.
pub(crate) fn host<'a>(t: &'a Tensor, buf: &'a mut Vec<f32>) -> Result<&'a [f32], TchError> {
    let n = t.numel();
    if t.f_kind()? == Kind::Float && t.device() == tch::Device::Cpu && t.is_contiguous() {
        if n == 0 {
            return Ok(&[]);
        }
        // SAFETY: a contiguous f32 CPU tensor of `n` elements: `data_ptr` points at `n`
        // initialised f32 of its storage, which lives while `t` is borrowed. The views taken in
        // this module are of tensors that no op writes to while the slice lives.
        return Ok(unsafe { std::slice::from_raw_parts(t.data_ptr() as *const f32, n) });
    }
    buf.clear();
    buf.resize(n, 0.0);
    t.f_copy_data(buf.as_mut_slice(), n)?;
    Ok(buf.as_slice())
}

/// A persistent f32 CPU tensor of `shape` kept in `slot` (allocated again only when the shape
/// changes), for `*_out` ops: large outputs then keep their memory between calls instead of
/// being allocated, page-faulted and freed per call.
pub(crate) fn buffer<'a>(
    slot: &'a mut Option<Tensor>,
    shape: &[i64],
) -> Result<&'a Tensor, TchError> {
    if slot.as_ref().is_none_or(|t| t.size() != shape) {
        *slot = Some(Tensor::f_zeros(shape, (Kind::Float, tch::Device::Cpu))?);
    }
    slot.as_ref()
        .ok_or_else(|| TchError::Shape("buffer: not allocated".into()))
}

/// The f32 data of a tensor made by [`buffer`], mutably.
///
/// # Safety
/// No other handle to the tensor's storage may be used while the slice lives (tensors from
/// [`buffer`] are only ever passed by reference to synchronous CPU ops, never cloned).
// The tensor handle is shared (`&Tensor`) but its storage is exclusively the caller's: tch gives
// no `&mut` access to a tensor's data, so the exclusivity is the documented contract above.
#[allow(clippy::mut_from_ref)]
pub(crate) unsafe fn host_mut(t: &Tensor) -> Result<&mut [f32], TchError> {
    let n = t.numel();
    if t.f_kind()? != Kind::Float || t.device() != tch::Device::Cpu || !t.is_contiguous() {
        return Err(TchError::Kind(
            "host_mut: not a contiguous f32 CPU tensor".into(),
        ));
    }
    if n == 0 {
        return Ok(&mut []);
    }
    // SAFETY: a contiguous f32 CPU tensor of `n` initialised elements (from `Tensor::zeros`);
    // exclusivity is the caller's contract.
    Ok(unsafe { std::slice::from_raw_parts_mut(t.data_ptr() as *mut f32, n) })
}

/// Reusable buffers of the fused Bi-GRU (kept by the caller between calls, so that no large
/// buffer is allocated — and page-faulted — per call).
#[derive(Debug, Default)]
pub struct GruScratch {
    xs: Vec<f32>,
    masks: Vec<f32>,
    copy: Vec<f32>,
    /// `[2, 3H, N·B]` input projections, `[2, 3H, B]` recurrent products, `[2, H, B]` state.
    gi: Option<Tensor>,
    gh: Option<Tensor>,
    state: Option<Tensor>,
}

/// Sizes of one fused recurrence.
#[derive(Clone, Copy, Debug)]
struct Dims {
    /// States in the batch.
    b: usize,
    /// Steps (humans).
    n: usize,
    /// Hidden units per direction.
    h: usize,
}

/// One row of the fused step: B lanes of one hidden unit of one direction. `GH`: `gh` holds
/// W_hh·h (else h = 0 and it is empty); `MASK`: `m` holds the step mask (else no padding).
/// The r, z parts of b_hh are already in `gi`; `b_n` is b_hn.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn gru_lanes<const FMA: bool, const GH: bool, const MASK: bool>(
    gi: [&[f32]; 3],
    gh: [&[f32]; 3],
    b_n: f32,
    m: &[f32],
    h: &mut [f32],
    scale: &[f32],
    out: &mut [f32],
) {
    let b = h.len();
    let (gi_r, gi_z, gi_n) = (&gi[0][..b], &gi[1][..b], &gi[2][..b]);
    let (gh_r, gh_z, gh_n) = if GH {
        (&gh[0][..b], &gh[1][..b], &gh[2][..b])
    } else {
        (&[][..], &[][..], &[][..])
    };
    let m = if MASK { &m[..b] } else { &[][..] };
    let (scale, out) = (&scale[..b], &mut out[..b]);
    for k in 0..b {
        let (hr, hz, hn) = if GH {
            (gh_r[k], gh_z[k], gh_n[k])
        } else {
            (0.0, 0.0, 0.0)
        };
        let r = sigmoid_impl::<FMA>(gi_r[k] + hr);
        let z = sigmoid_impl::<FMA>(gi_z[k] + hz);
        let cand = tanh_impl::<FMA>(madd::<FMA>(r, hn + b_n, gi_n[k]));
        let mut new = madd::<FMA>(z, h[k] - cand, cand);
        if MASK {
            new = madd::<FMA>(m[k], new - h[k], h[k]);
        }
        h[k] = new;
        out[k] = new * scale[k];
    }
}

/// One step `t` of both directions, feature-major: `gi` `[2, 3H, N·B]`, `gh` `[2, 3H, B]`
/// (W_hh·h, no bias; `None` at t = 0 where h = 0), `b_hh` `[2, 3H]`, `state` `[2, H, B]`,
/// `masks` `[2, B]` for this step (None: no padding), `scale` `[2H, B]`; writes
/// `out[(d·H + j), pos·B + b]` = h ⊙ scale (out `[2H, N·B]`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn gru_step<const FMA: bool>(
    dims: Dims,
    t: usize,
    gi: &[f32],
    gh: Option<&[f32]>,
    b_hh: &[f32],
    state: &mut [f32],
    masks: Option<&[f32]>,
    scale: &[f32],
    out: &mut [f32],
) {
    let Dims { b, n, h } = dims;
    let g = 3 * h;
    for d in 0..2 {
        let pos = if d == 0 { t } else { n - 1 - t };
        let m = masks.map_or(&[][..], |m| &m[d * b..(d + 1) * b]);
        for j in 0..h {
            let gate = |i: usize| d * g + i * h + j;
            let gi_rows = [0, 1, 2].map(|i| &gi[gate(i) * n * b + t * b..][..b]);
            let gh_rows = [0, 1, 2].map(|i| gh.map_or(&[][..], |gh| &gh[gate(i) * b..][..b]));
            let b_n = b_hh[gate(2)];
            let hrow = &mut state[(d * h + j) * b..][..b];
            let sc = &scale[(d * h + j) * b..][..b];
            let dst = &mut out[(d * h + j) * n * b + pos * b..][..b];
            match (gh.is_some(), masks.is_some()) {
                (true, false) => {
                    gru_lanes::<FMA, true, false>(gi_rows, gh_rows, b_n, m, hrow, sc, dst)
                }
                (true, true) => {
                    gru_lanes::<FMA, true, true>(gi_rows, gh_rows, b_n, m, hrow, sc, dst)
                }
                (false, false) => {
                    gru_lanes::<FMA, false, false>(gi_rows, gh_rows, b_n, m, hrow, sc, dst)
                }
                (false, true) => {
                    gru_lanes::<FMA, false, true>(gi_rows, gh_rows, b_n, m, hrow, sc, dst)
                }
            }
        }
    }
}

impl BiGru {
    /// Inference-only forward (no autograd: call it under `tch::no_grad`) on host data.
    ///
    /// `humans` `[B, N, input]` (the [`super::StateBatch`] layout), `mask` `[B, N]` (`None`: no
    /// padding), `scale` `[2H, B]` (feature-major). Writes `out` = `[2H, N·B]` feature-major:
    /// `out[f, i·B + b]` = h_o,i[f] · scale[f, b] for state b, position i (CAM-RL's κ comes
    /// out directly). Outputs at padded positions are unspecified.
    #[allow(clippy::too_many_arguments)]
    pub fn infer(
        &self,
        humans: &[f32],
        mask: Option<&[f32]>,
        (b, n): (usize, usize),
        scale: &[f32],
        scratch: &mut GruScratch,
        out: &mut [f32],
    ) -> Result<(), TchError> {
        let h = self.hidden as usize;
        let f = self.w_ih[0].size().get(1).copied().unwrap_or(0) as usize;
        if n == 0 || b == 0 {
            return Ok(());
        }
        // Every element of `out` is written below (each position once per direction).
        if humans.len() < b * n * f
            || out.len() < 2 * h * n * b
            || scale.len() < 2 * h * b
            || mask.is_some_and(|m| m.len() < b * n)
        {
            return Err(TchError::Shape(format!(
                "BiGru::infer: inputs too short for B = {b}, N = {n}"
            )));
        }
        let dims = Dims { b, n, h };
        // Input projections, feature-major: W [2, 3H, F + 1] × xs [2, F + 1, N·B] (backward
        // direction reversed; a row of ones carries b_ih) in one `bmm`.
        let xs = &mut scratch.xs;
        xs.resize(2 * (f + 1) * n * b, 0.0);
        for d in 0..2 {
            for t in 0..n {
                let pos = if d == 0 { t } else { n - 1 - t };
                for bb in 0..b {
                    let src = &humans[(bb * n + pos) * f..][..f];
                    for (k, v) in src.iter().enumerate() {
                        xs[(d * (f + 1) + k) * n * b + t * b + bb] = *v;
                    }
                    xs[(d * (f + 1) + f) * n * b + t * b + bb] = 1.0;
                }
            }
        }
        let xs = Tensor::f_from_slice(xs)?.f_view([2, (f + 1) as i64, (n * b) as i64])?;
        // The ones row's weights: b_ih plus the r, z part of b_hh (both simply add there).
        let b_hh_t = Tensor::f_stack(&self.b_hh, 0)?;
        let b_ih_t = Tensor::f_stack(&self.b_ih, 0)?;
        let bias = Tensor::f_cat(
            &[
                b_ih_t.f_narrow(1, 0, 2 * h as i64)? + b_hh_t.f_narrow(1, 0, 2 * h as i64)?,
                b_ih_t.f_narrow(1, 2 * h as i64, h as i64)?,
            ],
            1,
        )?;
        let w_ih = Tensor::f_cat(&[Tensor::f_stack(&self.w_ih, 0)?, bias.f_unsqueeze(2)?], 2)?;
        let gi_t = buffer(&mut scratch.gi, &[2, 3 * h as i64, (n * b) as i64])?;
        let _ = w_ih.f_bmm_out(gi_t, &xs)?;
        let mut gi_buf = Vec::new();
        let gi = host(gi_t, &mut gi_buf)?;
        let w_hh = Tensor::f_stack(&self.w_hh, 0)?;
        let mut b_hh_buf = Vec::new();
        let b_hh = host(&b_hh_t, &mut b_hh_buf)?;
        if let Some(m) = mask {
            // masks[t][d][b]: the mask of the position each direction reads at step t.
            scratch.masks.clear();
            for t in 0..n {
                for d in 0..2 {
                    let pos = if d == 0 { t } else { n - 1 - t };
                    scratch.masks.extend((0..b).map(|bb| m[bb * n + pos]));
                }
            }
        }
        // The state lives in a persistent [2, H, B] tensor: the kernel writes it in place and
        // the next step's `bmm` reads it, with no copy in between.
        let st = buffer(&mut scratch.state, &[2, h as i64, b as i64])?;
        let gh_t = buffer(&mut scratch.gh, &[2, 3 * h as i64, b as i64])?;
        for t in 0..n {
            let masks = mask.map(|_| &scratch.masks[t * 2 * b..(t + 1) * 2 * b]);
            let gh = if t == 0 {
                None
            } else {
                let _ = w_hh.f_bmm_out(gh_t, st)?;
                Some(host(gh_t, &mut scratch.copy)?)
            };
            // SAFETY: `st` comes from `buffer`; the slice ends before the next op reads it.
            let state = unsafe { host_mut(st)? };
            if t == 0 {
                state.fill(0.0);
            }
            with_best_simd!(F => gru_step::<F>(dims, t, gi, gh, b_hh, state, masks, scale, out));
        }
        Ok(())
    }
}

/// The gates of [`ZeroStateGruCell::infer`]: rows `gi` `[·, 3G]` → `out` `[·, G]`.
#[inline(always)]
fn zero_state_gates<const FMA: bool>(gi: &[f32], bias: &[f32], g: usize, out: &mut [f32]) {
    let (b_r, b_z, b_n) = (&bias[..g], &bias[g..2 * g], &bias[2 * g..3 * g]);
    for (row, dst) in gi.chunks_exact(3 * g).zip(out.chunks_exact_mut(g)) {
        let (gi_r, gi_z, gi_n) = (&row[..g], &row[g..2 * g], &row[2 * g..3 * g]);
        let dst = &mut dst[..g];
        for j in 0..g {
            let r = sigmoid_impl::<FMA>(gi_r[j] + b_r[j]);
            let z = sigmoid_impl::<FMA>(gi_z[j] + b_z[j]);
            let n = tanh_impl::<FMA>(madd::<FMA>(r, b_n[j], gi_n[j]));
            dst[j] = madd::<FMA>(-z, n, n);
        }
    }
}

impl ZeroStateGruCell {
    /// Inference-only forward (no autograd) of `x` `[B, input]`: writes the state `[B, H]`
    /// (batch-major) into `out`, gates fused in one pass.
    pub fn infer(&self, x: &Tensor, out: &mut Vec<f32>) -> Result<(), TchError> {
        let g = self.hidden as usize;
        let gi_t = self.b_ih.f_addmm(x, &self.w_ih.f_tr()?)?;
        let (mut gi_buf, mut b_buf) = (Vec::new(), Vec::new());
        let gi = host(&gi_t, &mut gi_buf)?;
        let bias = host(&self.b_hh, &mut b_buf)?;
        let rows = gi.len() / (3 * g).max(1);
        out.clear();
        out.resize(rows * g, 0.0);
        if bias.len() < 3 * g {
            return Err(TchError::Shape(
                "ZeroStateGruCell::infer: bias too short".into(),
            ));
        }
        with_best_simd!(F => zero_state_gates::<F>(gi, bias, g, out));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::{nn::VarStore, Device};

    fn max_abs_diff(a: &Tensor, b: &Tensor) -> f64 {
        f64::try_from((a - b).abs().max()).unwrap()
    }

    #[test]
    fn fast_exp_sigmoid_tanh_match_libm() {
        let mut x = -90.0f32;
        while x < 90.0 {
            let e = x.clamp(-87.0, 88.0).exp();
            assert!(((exp_f32(x) - e) / e).abs() < 5e-7, "exp({x})");
            let s = 1.0 / (1.0 + (-x).exp());
            assert!((sigmoid_f32(x) - s).abs() < 2e-7, "sigmoid({x})");
            assert!((tanh_f32(x) - x.tanh()).abs() < 3e-7, "tanh({x})");
            // The fused variant (what AVX2 + FMA machines run) is as accurate.
            assert!(
                ((exp_impl::<true>(x) - e) / e).abs() < 5e-7,
                "fused exp({x})"
            );
            assert!(
                (sigmoid_impl::<true>(x) - s).abs() < 2e-7,
                "fused sigmoid({x})"
            );
            assert!(
                (tanh_impl::<true>(x) - x.tanh()).abs() < 3e-7,
                "fused tanh({x})"
            );
            x += 0.0137;
        }
        assert!(exp_f32(f32::NAN).is_nan());
    }

    #[test]
    fn bigru_infer_matches_the_tensor_path_with_padding_and_scale() {
        tch::manual_seed(10);
        let vs = VarStore::new(Device::Cpu);
        let gru = BiGru::new(&vs.root(), 7, 6);
        let (b, n) = (3usize, 5usize);
        let humans = Tensor::randn([b as i64, n as i64, 7], (Kind::Float, Device::Cpu));
        let mask = Tensor::from_slice(&[
            1.0f32, 1., 1., 1., 1., 0., 0., 1., 1., 1., 0., 0., 0., 0., 1.,
        ])
        .view([3, 5]);
        let scale = Tensor::randn([b as i64, 12], (Kind::Float, Device::Cpu));
        let want = tch::no_grad(|| {
            gru.forward(&humans.transpose(0, 1), Some(&mask.transpose(0, 1))) * scale.unsqueeze(0)
        });
        let (mut hum, mut m, mut sc, mut out) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let hum = host(&humans, &mut hum).unwrap();
        let m = host(&mask, &mut m).unwrap();
        let scale_fm = scale.transpose(0, 1).contiguous();
        let sc = host(&scale_fm, &mut sc).unwrap();
        let mut scratch = GruScratch::default();
        out.resize(12 * n * b, 0.0);
        tch::no_grad(|| gru.infer(hum, Some(m), (b, n), sc, &mut scratch, &mut out)).unwrap();
        // Feature-major [2H, N·B] → [N, B, 2H].
        let got = Tensor::from_slice(&out)
            .view([12, n as i64, b as i64])
            .permute([1, 2, 0]);
        // Compare at real positions only (padded outputs are unspecified).
        let real = mask.transpose(0, 1).unsqueeze(-1);
        assert!(max_abs_diff(&(got * &real), &(want * &real)) < 1e-5);
    }

    #[test]
    fn zero_state_cell_infer_matches_forward() {
        tch::manual_seed(11);
        let vs = VarStore::new(Device::Cpu);
        let cell = ZeroStateGruCell::new(&vs.root(), 5, 8);
        let x = Tensor::randn([4, 5], (Kind::Float, Device::Cpu)) * 3.0;
        let mut out = Vec::new();
        tch::no_grad(|| cell.infer(&x, &mut out)).unwrap();
        let want = tch::no_grad(|| cell.forward(&x));
        assert!(max_abs_diff(&Tensor::from_slice(&out).view([4, 8]), &want) < 1e-6);
    }
}
