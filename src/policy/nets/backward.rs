//! Shared pieces of the fused training steps behind [`super::ValueNet::mse_backward`]
//! (CAM-RL: `cam_rl/backward.rs`, SARL: `sarl/backward.rs`; the GRUs' own backward lives in
//! `gru/backward.rs`).
//!
//! - gradient accumulation into each parameter's `.grad()` exactly where `loss.backward()`
//!   would put it: [`grad_of`], [`add_grad`], [`add_grad_rows`], and [`ensure_grads`], which
//!   allocates missing gradients by one tiny autograd pass (tch cannot set `.grad` directly);
//! - [`MlpTape`]: the training forward of a stack of linear layers (ReLU between them and,
//!   where the network says so, after the last), keeping every layer's output, and its
//!   hand-derived backward (two products per layer into persistent buffers, the ReLU mask as
//!   one vectorisable Rust pass), for any network's MLP type through [`DenseLayers`];
//! - [`mse_grad`]: the loss mean((V − y)²) and ∂L/∂V = 2(V − y)/B.
//!
//! Row layout throughout: a layer maps `[M, in]` to `[M, out]`.

use super::gru::{buffer, host, host_mut, with_best_simd};
use tch::{Kind, TchError, Tensor};

/// The gradient tensor of a parameter, which must already exist (see [`ensure_grads`]);
/// in-place ops on it accumulate exactly as `backward()` does.
pub(crate) fn grad_of(p: &Tensor) -> Result<Tensor, TchError> {
    let g = p.f_grad()?;
    if g.defined() {
        Ok(g)
    } else {
        Err(TchError::Kind("grad_of: gradient not allocated".into()))
    }
}

/// Gives every parameter of `params` without a gradient a zero one, as `backward()` would have
/// allocated it (tch cannot set `.grad` directly, so this runs one tiny autograd pass of
/// Σ 0·p; after the first training step the optimiser's `zero_grad` keeps them allocated).
pub(crate) fn ensure_grads(params: &[&Tensor]) -> Result<(), TchError> {
    let missing: Vec<&Tensor> = params
        .iter()
        .copied()
        .filter(|p| !p.grad().defined())
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    tch::with_grad(|| {
        let terms = missing
            .iter()
            .map(|p| p.f_mul_scalar(0.0)?.f_sum(Kind::Float))
            .collect::<Result<Vec<_>, _>>()?;
        Tensor::f_stack(&terms, 0)?.f_sum(Kind::Float)?.f_backward()
    })
}

/// `grad(p) += x` for a small `x` of `p`'s shape.
pub(crate) fn add_grad(p: &Tensor, x: &Tensor) -> Result<(), TchError> {
    let _ = grad_of(p)?.f_add_(x)?;
    Ok(())
}

/// `grad(p) += Σ_rows x` (a bias gradient from the `[M, out]` gradient of a layer's output):
/// one host pass of column sums, straight into the gradient (no temporary tensor, two
/// dispatched ops fewer); the tensor ops where the gradient is not a plain f32 buffer.
pub(crate) fn add_grad_rows(p: &Tensor, x: &Tensor) -> Result<(), TchError> {
    let g = grad_of(p)?;
    let width = g.numel();
    let rows_fit = width > 0 && x.size().last() == Some(&(width as i64));
    // SAFETY: the gradient's storage is only touched by this thread's training step, and no op
    // runs on it while the slice lives (`x` is another tensor, read through its own slice).
    match unsafe { host_mut(&g) } {
        Ok(dst) if rows_fit => {
            let mut copy = Vec::new();
            let rows = host(x, &mut copy)?;
            with_best_simd!(F => add_column_sums::<F>(dst, rows));
            Ok(())
        }
        _ => add_grad(p, &x.f_sum_dim_intlist(0, false, Kind::Float)?),
    }
}

/// `dst[j] += Σ_r rows[r·W + j]` (W = `dst.len()`): f32 sums over blocks of 32 rows (full
/// SIMD width), added up across blocks in f64.
#[inline(always)]
fn add_column_sums<const FMA: bool>(dst: &mut [f32], rows: &[f32]) {
    const BLOCK: usize = 32;
    let width = dst.len();
    let mut total = vec![0.0f64; width];
    let mut part = vec![0.0f32; width];
    for block in rows.chunks(BLOCK * width) {
        part.fill(0.0);
        for row in block.chunks_exact(width) {
            for (a, &x) in part.iter_mut().zip(row) {
                *a += x;
            }
        }
        for (t, &p) in total.iter_mut().zip(&part) {
            *t += f64::from(p);
        }
    }
    for (d, t) in dst.iter_mut().zip(&total) {
        *d += *t as f32;
    }
}

/// A `Vec` resized (not shrunk) to `len` elements, contents unspecified.
pub(crate) fn sized(v: &mut Vec<f32>, len: usize) -> &mut [f32] {
    v.resize(len, 0.0);
    &mut v[..len]
}

/// A stack of linear layers as the fused training step sees it: `y = x Wᵀ + b` per layer,
/// ReLU after every layer but the last, and after the last too where [`Self::relu_last`].
pub(crate) trait DenseLayers {
    /// `(weight [out, in], bias [out])` of every layer, in order; `None` if a layer has no
    /// bias (the fused step then does not apply).
    fn dense_layers(&self) -> Option<Vec<(&Tensor, &Tensor)>>;
    /// Whether a ReLU follows the last layer.
    fn relu_last(&self) -> bool;
}

/// What an MLP's training forward ([`MlpTape::forward`]) keeps, and its backward's buffers
/// (persistent between calls).
#[derive(Debug, Default)]
pub(crate) struct MlpTape {
    /// Each layer's output `[M, out]` (after its ReLU, if any).
    outs: Vec<Option<Tensor>>,
    /// Each layer's input gradient `[M, in]`.
    grads: Vec<Option<Tensor>>,
    /// `[M, out]` the incoming gradient masked by the last ReLU (`relu_last` only).
    dy_last: Option<Tensor>,
    /// Host copy of a tensor that cannot be borrowed in place.
    copy: Vec<f32>,
}

/// `g = 0` wherever `a ≤ 0` (the ReLU's backward, as `threshold_backward`); a select, not a
/// conditional store, so that it vectorises.
fn relu_mask(g: &mut [f32], a: &[f32]) {
    for (g, a) in g.iter_mut().zip(a) {
        *g = if *a > 0.0 { *g } else { 0.0 };
    }
}

impl MlpTape {
    /// `x` `[M, in]` → `[M, out]` as the network's own forward, keeping every layer's output
    /// (the returned tensor is the tape's last output: read it before the next forward).
    pub(crate) fn forward(
        &mut self,
        mlp: &impl DenseLayers,
        x: &Tensor,
    ) -> Result<Tensor, TchError> {
        let layers = mlp
            .dense_layers()
            .ok_or_else(|| TchError::Shape("MlpTape::forward: a layer has no bias".into()))?;
        let last = layers.len().saturating_sub(1);
        let m = x.size()[0];
        self.outs.resize_with(layers.len(), || None);
        let mut input = x.shallow_clone();
        for (i, (w, b)) in layers.iter().enumerate() {
            let out = buffer(&mut self.outs[i], &[m, w.size()[0]])?;
            let _ = b.f_addmm_out(out, &input, &w.f_tr()?)?;
            if i < last || mlp.relu_last() {
                let _ = out.shallow_clone().f_relu_()?;
            }
            input = out.shallow_clone();
        }
        Ok(input)
    }

    /// The backward of the last [`MlpTape::forward`] on `x`: from `dy` = ∂L/∂y `[M, out]`,
    /// accumulates every layer's weight and bias gradient (which must exist, see
    /// [`ensure_grads`]) and returns ∂L/∂x `[M, in]` when `input_grad` (else `None`: the
    /// first layer's input product is skipped). The returned tensor is a tape buffer.
    pub(crate) fn backward(
        &mut self,
        mlp: &impl DenseLayers,
        x: &Tensor,
        dy: &Tensor,
        input_grad: bool,
    ) -> Result<Option<Tensor>, TchError> {
        let layers = mlp
            .dense_layers()
            .ok_or_else(|| TchError::Shape("MlpTape::backward: a layer has no bias".into()))?;
        let m = x.size()[0];
        self.grads.resize_with(layers.len(), || None);
        let no_tape = || TchError::Shape("MlpTape::backward: no tape".into());
        let mut dy = dy.shallow_clone();
        if mlp.relu_last() {
            let out = self
                .outs
                .get(layers.len().wrapping_sub(1))
                .and_then(Option::as_ref)
                .ok_or_else(no_tape)?;
            let masked = buffer(&mut self.dy_last, &out.size())?;
            masked.shallow_clone().f_copy_(&dy)?;
            // SAFETY: `masked` comes from `buffer`; the slice ends before the next op.
            relu_mask(unsafe { host_mut(masked)? }, host(out, &mut self.copy)?);
            dy = masked.shallow_clone();
        }
        for i in (0..layers.len()).rev() {
            let (w, b) = layers[i];
            let input = match i {
                0 => x.shallow_clone(),
                _ => self.outs[i - 1]
                    .as_ref()
                    .ok_or_else(no_tape)?
                    .shallow_clone(),
            };
            let _ = grad_of(w)?.f_addmm_(&dy.f_tr()?, &input)?;
            add_grad_rows(b, &dy)?;
            if i == 0 && !input_grad {
                return Ok(None);
            }
            let dx = buffer(&mut self.grads[i], &[m, w.size()[1]])?;
            let _ = dy.f_mm_out(dx, w)?;
            if i > 0 {
                // The ReLU after layer i − 1: no gradient where its output is 0.
                // SAFETY: `dx` comes from `buffer`; the slice ends before the next op.
                relu_mask(unsafe { host_mut(dx)? }, host(&input, &mut self.copy)?);
            }
            dy = dx.shallow_clone();
        }
        Ok(Some(dy))
    }
}

/// The loss mean((V − y)²) of `v` `[B, 1]` (or `[B]`) against `y` `[B]`, in f64, and
/// ∂L/∂V = 2(V − y)/B into the persistent `[B, 1]` tensor of `slot`, which is returned.
pub(crate) fn mse_grad<'a>(
    v: &Tensor,
    y: &Tensor,
    slot: &'a mut Option<Tensor>,
    copies: [&mut Vec<f32>; 2],
) -> Result<(f64, &'a Tensor), TchError> {
    let [c0, c1] = copies;
    let (v, y) = (host(v, c0)?, host(y, c1)?);
    let b = y.len();
    if v.len() != b || b == 0 {
        return Err(TchError::Shape(format!(
            "mse_grad: {} values for {b} targets",
            v.len()
        )));
    }
    let dv_t = buffer(slot, &[b as i64, 1])?;
    let mut loss = 0.0f64;
    // SAFETY: `dv_t` comes from `buffer`; the slice ends before the next op reads it.
    let dv = unsafe { host_mut(dv_t)? };
    let scale = 2.0 / b as f32;
    for ((d, v), y) in dv.iter_mut().zip(v).zip(y) {
        let e = v - y;
        loss += f64::from(e) * f64::from(e);
        *d = scale * e;
    }
    Ok((loss / b as f64, dv_t))
}

/// The checks every fused training step passes against tch autograd (its network's tests call
/// them): gradients of every parameter and the loss, accumulation, determinism, one optimiser
/// step.
#[cfg(test)]
pub(crate) mod testutil {
    use crate::policy::nets::{StateBatch, ValueNet};
    use crate::train::{Optimizer, OptimizerKind};
    use std::collections::{BTreeMap, HashMap};
    use tch::{
        nn::{self, VarStore},
        Device, Kind, Tensor,
    };

    /// `len` draws of U(−bound, bound) from a generator of `seed` alone. libtorch's RNG is
    /// one per process, shared by the tests running in parallel, so `tch::manual_seed` does
    /// not make a draw repeatable; the checks' tolerances hold on a fixed draw.
    fn uniform(len: usize, bound: f64, seed: i64) -> Vec<f32> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed as u64);
        (0..len)
            .map(|_| rng.random_range(-bound..bound) as f32)
            .collect()
    }

    /// N(0, 1) draws by Box–Muller over [`uniform`]'s generator.
    fn normal(shape: &[i64], seed: i64) -> Tensor {
        let len = shape.iter().product::<i64>() as usize;
        let u = uniform(2 * len, 1.0, seed);
        let z: Vec<f32> = u
            .chunks(2)
            .map(|p| {
                let (a, b) = (
                    (f64::from(p[0]) + 1.0) / 2.0,
                    f64::from(p[1]) * std::f64::consts::PI,
                );
                ((-2.0 * a.max(1e-12).ln()).sqrt() * b.cos()) as f32
            })
            .collect();
        Tensor::from_slice(&z).view(shape)
    }

    /// Two copies of one network (one for autograd, one for the fused step), every variable
    /// drawn from U(±1/√fan_in) by a generator of `seed` (variables in name order; fan_in the
    /// last dimension, PyTorch's bound for its layers), so the same seed gives the same
    /// network in any test order.
    pub fn twins<N>(make: &impl Fn(&nn::Path) -> N, seed: i64) -> [(VarStore, N); 2] {
        let vs_a = VarStore::new(Device::Cpu);
        let net_a = make(&vs_a.root());
        let mut vars: Vec<_> = vs_a.variables().into_iter().collect();
        vars.sort_by(|a, b| a.0.cmp(&b.0));
        tch::no_grad(|| {
            for (k, (_, mut v)) in vars.into_iter().enumerate() {
                let size = v.size();
                let fan_in = *size.last().unwrap_or(&1) as f64;
                let len = size.iter().product::<i64>() as usize;
                let values = uniform(len, 1.0 / fan_in.max(1.0).sqrt(), seed * 1000 + k as i64);
                v.copy_(&Tensor::from_slice(&values).view(size.as_slice()));
            }
        });
        let mut vs_b = VarStore::new(Device::Cpu);
        let net_b = make(&vs_b.root());
        vs_b.copy(&vs_a).expect("same variables");
        [(vs_a, net_a), (vs_b, net_b)]
    }

    /// A random batch: state b has `counts[b]` real humans, padded at the front to the largest
    /// count (`n` when given, which may exceed it), and random targets.
    pub fn batch(counts: &[i64], n: Option<i64>, seed: i64) -> (StateBatch, Tensor) {
        let b = counts.len() as i64;
        let n = n.unwrap_or_else(|| counts.iter().copied().max().unwrap_or(0));
        let mut mask = vec![0.0f32; (b * n) as usize];
        for (i, &c) in counts.iter().enumerate() {
            for k in (n - c)..n {
                mask[i * n as usize + k as usize] = 1.0;
            }
        }
        let mask = Tensor::from_slice(&mask).view([b, n]);
        let robot = normal(&[b, 5], seed) * 2.0;
        let humans = normal(&[b, n, 7], seed + 1_000_000) * 2.0 * mask.unsqueeze(-1);
        let targets = normal(&[b], seed + 2_000_000);
        (
            StateBatch {
                robot,
                humans,
                mask,
            },
            targets,
        )
    }

    /// The autograd loss (gradients accumulate into the variables).
    pub fn autograd(net: &dyn ValueNet, b: &StateBatch, targets: &Tensor) -> f64 {
        let loss = (net.forward(b) - targets).square().mean(Kind::Float);
        loss.backward();
        loss.double_value(&[])
    }

    /// The fused loss (gradients accumulate into the variables).
    pub fn fused(net: &dyn ValueNet, b: &StateBatch, targets: &Tensor) -> f64 {
        net.mse_backward(b, targets)
            .expect("the fused step applies")
            .expect("the fused step runs")
    }

    /// Named gradients (`None`: not allocated), sorted by name.
    pub fn grads(vs: &VarStore) -> Vec<(String, Option<Tensor>)> {
        let mut out: Vec<_> = vs
            .variables()
            .into_iter()
            .map(|(name, v)| {
                let g = v.grad();
                (name, g.defined().then(|| g.copy()))
            })
            .collect();
        out.sort_by(|a, b| a.0.cmp(&b.0));
        out
    }

    /// The Euclidean norm, in f64.
    pub fn norm(t: &Tensor) -> f64 {
        t.to_kind(Kind::Double).norm().double_value(&[])
    }

    /// The cases of the gradient check: (label, counts, padded width).
    pub fn cases() -> Vec<(&'static str, Vec<i64>, Option<i64>)> {
        vec![
            ("0 humans", vec![0; 6], None),
            ("1 human", vec![1; 6], None),
            ("7 humans", vec![7; 6], None),
            ("20 humans", vec![20; 5], None),
            ("1, padded", vec![1, 0, 1, 0], None),
            ("7, padded", vec![7, 3, 0, 5, 1, 7], None),
            ("20, padded", vec![20, 13, 1, 0, 19], None),
            ("7 in 9 slots", vec![7, 2, 7], Some(9)),
        ]
    }

    /// The gradient check on every case of [`cases`]: the loss within 1e-5 relative, every
    /// parameter's gradient within 1e-5 relative (norm of the difference over the norm), and
    /// the same gradients left unallocated as by autograd — which `may_lack(name, n)` (n the
    /// padded width) must allow. Returns (and prints) the worst relative error per parameter.
    /// Where fused and autograd are more than 1e-5 apart, an f64 autograd twin decides: the
    /// fused gradient must be as close to it as autograd's (within 2×, or 1e-5) — two f32
    /// summation orders of an ill-conditioned sum, not a wrong derivative, which is off by
    /// orders of magnitude more.
    ///
    /// A parameter with `analytic_zero(name)` has a gradient that is exactly zero in exact
    /// arithmetic (the last bias of a softmax score: the softmax is shift-invariant), so both
    /// sides hold rounding noise and a relative error means nothing; for it, the fused
    /// gradient's norm must stay ≤ 1e-5 of the norm of the same layer's weight gradient
    /// (reported as that ratio, the larger of the two sides').
    pub fn check_gradients<N: ValueNet>(
        make: &impl Fn(&nn::Path) -> N,
        may_lack: impl Fn(&str, i64) -> bool,
        analytic_zero: impl Fn(&str) -> bool,
    ) -> BTreeMap<String, f64> {
        let mut worst: BTreeMap<String, f64> = Default::default();
        for (k, (label, counts, n)) in cases().into_iter().enumerate() {
            let [(vs_a, net_a), (vs_f, net_f)] = twins(make, 20 + k as i64);
            let (b, targets) = batch(&counts, n, 40 + k as i64);
            let loss_a = autograd(&net_a, &b, &targets);
            let loss_f = tch::no_grad(|| fused(&net_f, &b, &targets));
            let dl = (loss_f - loss_a).abs() / loss_a.abs().max(1e-30);
            assert!(dl < 1e-5, "{label}: loss {loss_f} vs {loss_a}");
            let w = worst.entry("(loss)".into()).or_insert(0.0);
            *w = w.max(dl);
            let (all_a, all_f) = (grads(&vs_a), grads(&vs_f));
            let weight_norm = |all: &[(String, Option<Tensor>)], name: &str| {
                let weight = name.replace(".bias", ".weight");
                all.iter()
                    .find(|(n, _)| *n == weight)
                    .and_then(|(_, g)| g.as_ref().map(norm))
                    .unwrap_or(0.0)
            };
            let mut f64_grads: Option<Vec<(String, Option<Tensor>)>> = None;
            for ((name, ga), (_, gf)) in all_a.iter().zip(&all_f) {
                match (ga, gf) {
                    (None, None) => {
                        let n = n.unwrap_or(*counts.iter().max().unwrap_or(&0));
                        assert!(may_lack(name, n), "{label}: {name} has no gradient");
                    }
                    (Some(ga), Some(gf)) if analytic_zero(name) => {
                        let ra = norm(ga) / weight_norm(&all_a, name).max(1e-30);
                        let rf = norm(gf) / weight_norm(&all_f, name).max(1e-30);
                        // on the fused side: autograd's own noise reaches 2e-5 on some draws
                        assert!(rf <= 1e-5, "{label}: {name}: {ra:e} (autograd), {rf:e} (fused) of the weight gradient");
                        let r = ra.max(rf);
                        let w = worst
                            .entry(format!("{name} (‖g‖/‖g_weight‖)"))
                            .or_insert(0.0);
                        *w = w.max(r);
                    }
                    (Some(ga), Some(gf)) => {
                        let rel = norm(&(gf - ga)) / norm(ga).max(1e-30);
                        if rel > 1e-5 {
                            // Two f32 summation orders, or a wrong derivative: an f64
                            // autograd twin tells which (a wrong one is off by far more).
                            let all_d = f64_grads
                                .get_or_insert_with(|| f64_gradients(make, &vs_a, &b, &targets));
                            let gd = all_d
                                .iter()
                                .find(|(n, _)| n == name)
                                .and_then(|(_, g)| g.as_ref())
                                .expect("the f64 twin has the gradient");
                            let err = |g: &Tensor| {
                                norm(&(g.to_kind(Kind::Double) - gd)) / norm(gd).max(1e-30)
                            };
                            let (ea, ef) = (err(ga), err(gf));
                            println!(
                                "{label}: {name}: {rel:.2e} apart; against f64: fused {ef:.2e}, autograd {ea:.2e}"
                            );
                            assert!(
                                ef <= (2.0 * ea).max(1e-5),
                                "{label}: {name}: relative error {rel:e}; against f64 autograd: fused {ef:e}, autograd {ea:e}"
                            );
                        }
                        let w = worst.entry(name.clone()).or_insert(0.0);
                        *w = w.max(rel);
                    }
                    (ga, gf) => panic!(
                        "{label}: {name}: autograd grad defined {}, fused {}",
                        ga.is_some(),
                        gf.is_some()
                    ),
                }
            }
        }
        for (name, rel) in &worst {
            println!("max relative error {name}: {rel:.2e}");
        }
        worst
    }

    /// The autograd gradients of an f64 copy of the network in `vs` on the batch.
    fn f64_gradients<N: ValueNet>(
        make: &impl Fn(&nn::Path) -> N,
        vs: &VarStore,
        b: &StateBatch,
        targets: &Tensor,
    ) -> Vec<(String, Option<Tensor>)> {
        let mut vs_d = VarStore::new(Device::Cpu);
        let net_d = make(&vs_d.root());
        vs_d.copy(vs).expect("same variables");
        vs_d.double();
        let bd = StateBatch {
            robot: b.robot.to_kind(Kind::Double),
            humans: b.humans.to_kind(Kind::Double),
            mask: b.mask.to_kind(Kind::Double),
        };
        autograd(&net_d, &bd, &targets.to_kind(Kind::Double));
        grads(&vs_d)
    }

    /// Two fused steps without `zero_grad` accumulate as two `backward()` calls do, to twice
    /// the single step's rounding (the `analytic_zero` parameters of [`check_gradients`] are
    /// left to it).
    pub fn check_accumulation<N: ValueNet>(
        make: &impl Fn(&nn::Path) -> N,
        analytic_zero: impl Fn(&str) -> bool,
    ) {
        let [(vs_a, net_a), (vs_f, net_f)] = twins(make, 5);
        let (b, targets) = batch(&[4, 2, 0, 4], None, 6);
        let (b2, targets2) = batch(&[3, 3, 1], None, 7);
        autograd(&net_a, &b, &targets);
        autograd(&net_a, &b2, &targets2);
        tch::no_grad(|| {
            fused(&net_f, &b, &targets);
            fused(&net_f, &b2, &targets2);
        });
        for ((name, ga), (_, gf)) in grads(&vs_a).into_iter().zip(grads(&vs_f)) {
            if analytic_zero(&name) {
                continue;
            }
            let (ga, gf) = (ga.unwrap(), gf.unwrap());
            let rel = norm(&(&gf - &ga)) / norm(&ga).max(1e-30);
            // Two steps' rounding, summed in a different order: 2 × the single step's 1e-5
            // (seen: 1.1e-5 for χ_v's last bias, a sum of residuals, on an AVX2 machine).
            assert!(rel <= 2e-5, "{name}: {rel:e}");
        }
    }

    /// The same step twice gives bit-identical loss and gradients.
    pub fn check_determinism<N: ValueNet>(make: &impl Fn(&nn::Path) -> N) {
        let [(vs, net), _] = twins(make, 9);
        let (b, targets) = batch(&[10, 10, 6, 0, 10], None, 10);
        let mut runs = Vec::new();
        for _ in 0..2 {
            for (_, mut v) in vs.variables() {
                v.zero_grad();
            }
            let loss = tch::no_grad(|| fused(&net, &b, &targets));
            runs.push((loss, grads(&vs)));
        }
        assert_eq!(runs[0].0.to_bits(), runs[1].0.to_bits());
        for ((name, g0), (_, g1)) in runs[0].1.iter().zip(&runs[1].1) {
            assert!(g0.as_ref().unwrap().equal(g1.as_ref().unwrap()), "{name}");
        }
    }

    /// Optimiser steps (SGD with momentum, Adam) from fused gradients land where autograd's
    /// do. After one step: SGD within 1e-6 absolute, Adam within 1e-3 of the update (Adam
    /// divides by √v, which magnifies the rounding of tiny gradient entries). After a second
    /// step (momentum and Adam's moments carried over, gradients taken at weights the first
    /// step left ≈ 1e-7 apart and, at lr 1e-2, in an ill-conditioned region: SARL's attention
    /// gradients there differ from an f64 reference by ≈ 1e-5 for autograd itself, see
    /// `sarl/backward/tests.rs`): within 1e-4 of the update for SGD, 1e-3 for Adam. The
    /// `analytic_zero` parameters of [`check_gradients`] move by rounding noise only: ≤ 1e-5
    /// of the same layer's weight update (SGD only: Adam turns noise into ±lr steps).
    pub fn check_optimizer_steps<N: ValueNet>(
        make: &impl Fn(&nn::Path) -> N,
        kinds: &[OptimizerKind],
        analytic_zero: impl Fn(&str) -> bool,
    ) {
        for &kind in kinds {
            let [(vs_a, net_a), (vs_f, net_f)] = twins(make, 11);
            let mut opt_a = Optimizer::new(&vs_a, kind, 1e-2, 0.9);
            let mut opt_f = Optimizer::new(&vs_f, kind, 1e-2, 0.9);
            let w0: HashMap<String, Tensor> = vs_a
                .variables()
                .into_iter()
                .map(|(k, v)| (k, v.copy()))
                .collect();
            for step in 0..2 {
                let (b, targets) = batch(&[10, 7, 10, 0, 3], None, 12 + step);
                opt_a.zero_grad();
                autograd(&net_a, &b, &targets);
                opt_a.step();
                opt_f.zero_grad();
                tch::no_grad(|| fused(&net_f, &b, &targets));
                opt_f.step();
                let (wa, wf) = (vs_a.variables(), vs_f.variables());
                for (name, a) in &wa {
                    let f = &wf[name];
                    if analytic_zero(name) {
                        let weight = name.replace(".bias", ".weight");
                        let scale = norm(&(&wa[&weight] - &w0[&weight]));
                        let moved = norm(&(a - &w0[name])).max(norm(&(f - &w0[name])));
                        let r = moved / scale.max(1e-30);
                        println!(
                            "{kind:?} step {}: {name}: moved {r:.1e} of the weight update",
                            step + 1
                        );
                        assert!(r < 1e-5, "{name} moved {r:e} of its weight's update");
                        continue;
                    }
                    let diff = (f - a).abs().max().double_value(&[]);
                    let update = norm(&(a - &w0[name]));
                    let rel = norm(&(f - a)) / update.max(1e-30);
                    println!(
                        "{kind:?} step {}: {name}: max |Δw| {diff:.1e}, relative to the update {rel:.1e}",
                        step + 1
                    );
                    match (kind, step) {
                        (OptimizerKind::Sgd, 0) => {
                            assert!(diff < 1e-6, "step 1: {name} differs by {diff:e}")
                        }
                        (OptimizerKind::Adam, 0) => {
                            assert!(rel < 1e-3, "step 1: {name} differs by {rel:e}")
                        }
                        (OptimizerKind::Sgd, _) => {
                            assert!(rel < 1e-4, "step 2: {name} differs by {rel:e}")
                        }
                        _ => assert!(rel < 1e-3, "step 2: {name} differs by {rel:e}"),
                    }
                }
            }
        }
    }
}
