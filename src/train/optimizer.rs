//! SGD with momentum and Adam, written on tensors so that their state (momentum buffers,
//! moments, step count) can be checkpointed: tch's optimisers keep it out of reach, and a
//! resumed run must continue exactly where it stopped.

use super::config::OptimizerKind;
use std::collections::BTreeMap;
use tch::{nn::VarStore, Device, Kind, Tensor};

/// An optimiser over the trainable variables of one VarStore.
#[derive(Debug)]
pub struct Optimizer {
    kind: OptimizerKind,
    lr: f64,
    momentum: f64,
    params: Vec<(String, Tensor)>,
    /// SGD: momentum buffer; Adam: first moment.
    m: Vec<Tensor>,
    /// Adam: second moment (empty for SGD).
    v: Vec<Tensor>,
    step: i64,
    /// Whether SGD and `zero_grad` may run as host loops over contiguous f32 CPU tensors
    /// (always, but for the test that compares them with the tensor ops).
    host: bool,
}

const ADAM_BETAS: (f64, f64) = (0.9, 0.999);
const ADAM_EPS: f64 = 1e-8;

/// The elements of a defined, contiguous f32 CPU tensor; `None` for any other tensor.
fn f32_data(t: &Tensor) -> Option<&[f32]> {
    let plain = t.defined()
        && t.kind() == Kind::Float
        && t.device() == Device::Cpu
        && t.is_contiguous()
        && t.numel() > 0;
    // SAFETY: a contiguous f32 CPU tensor of `numel` initialised elements; the slice borrows
    // `t`, which keeps the storage alive.
    plain.then(|| unsafe { std::slice::from_raw_parts(t.data_ptr() as *const f32, t.numel()) })
}

/// [`f32_data`], mutably.
///
/// # Safety
/// No other handle to the tensor's storage may be used while the slice lives.
#[allow(clippy::mut_from_ref)]
unsafe fn f32_data_mut(t: &Tensor) -> Option<&mut [f32]> {
    let n = f32_data(t)?.len();
    // SAFETY: as in `f32_data`; exclusivity is the caller's contract.
    Some(unsafe { std::slice::from_raw_parts_mut(t.data_ptr() as *mut f32, n) })
}

/// PyTorch's SGD update `buf = μ·buf + g` (`buf = g` at the first step), `p −= lr·buf`, in one
/// pass. Bit for bit what the tensor ops compute: each of them rounds once in f32 with the
/// scalar rounded to f32 (`mul`, then `add`; `lr·buf`, then the subtraction), and Rust never
/// fuses a multiply and an add.
fn sgd_host(p: &mut [f32], g: &[f32], buf: &mut [f32], first: bool, momentum: f64, lr: f64) {
    let (mu, lr) = (momentum as f32, lr as f32);
    let n = p.len();
    let (g, buf) = (&g[..n], &mut buf[..n]);
    for i in 0..n {
        let b = if first { g[i] } else { buf[i] * mu + g[i] };
        buf[i] = b;
        p[i] -= b * lr;
    }
}

impl Optimizer {
    /// An optimiser over `vs`'s trainable variables (sorted by name, so state order is stable).
    pub fn new(vs: &VarStore, kind: OptimizerKind, lr: f64, momentum: f64) -> Self {
        let trainable: Vec<Tensor> = vs.trainable_variables();
        let mut params: Vec<(String, Tensor)> = vs
            .variables()
            .into_iter()
            .filter(|(_, t)| trainable.iter().any(|p| p.data_ptr() == t.data_ptr()))
            .collect();
        params.sort_by(|a, b| a.0.cmp(&b.0));
        let zeros =
            |p: &Vec<(String, Tensor)>| p.iter().map(|(_, t)| t.zeros_like()).collect::<Vec<_>>();
        let m = zeros(&params);
        let v = if kind == OptimizerKind::Adam {
            zeros(&params)
        } else {
            Vec::new()
        };
        Optimizer {
            kind,
            lr,
            momentum,
            params,
            m,
            v,
            step: 0,
            host: true,
        }
    }

    /// Sets the learning rate (the state is kept).
    pub fn set_lr(&mut self, lr: f64) {
        self.lr = lr;
    }

    /// Scales every gradient down so that their joint L2 norm is at most `max_norm`
    /// (PyTorch's `clip_grad_norm_`); returns the norm before clipping.
    pub fn clip_grad_norm(&mut self, max_norm: f64) -> f64 {
        let total: f64 = self
            .params
            .iter()
            .map(|(_, p)| p.grad())
            .filter(Tensor::defined)
            .map(|g| g.square().sum(tch::Kind::Double).double_value(&[]))
            .sum::<f64>()
            .sqrt();
        if total.is_finite() && total > max_norm {
            let scale = max_norm / (total + 1e-6);
            tch::no_grad(|| {
                for (_, p) in &self.params {
                    let mut g = p.grad();
                    if g.defined() {
                        let _ = g.g_mul_scalar_(scale);
                    }
                }
            });
        }
        total
    }

    /// Clears every gradient (one host `fill` per contiguous f32 CPU gradient: tch's
    /// `zero_grad` is two dispatched ops per parameter).
    pub fn zero_grad(&mut self) {
        for (_, p) in &mut self.params {
            let g = p.grad();
            // SAFETY: the gradient's storage is only touched by this thread's training step,
            // and no op runs on it while the slice lives.
            match unsafe { f32_data_mut(&g) } {
                Some(data) if self.host => data.fill(0.0),
                _ => p.zero_grad(),
            }
        }
    }

    /// One update from the current gradients (PyTorch's semantics: SGD `buf = μ·buf + g`,
    /// `p -= lr·buf`; Adam with bias correction).
    pub fn step(&mut self) {
        self.step += 1;
        tch::no_grad(|| {
            for (i, (_, p)) in self.params.iter_mut().enumerate() {
                let g = p.grad();
                if !g.defined() {
                    continue;
                }
                match self.kind {
                    OptimizerKind::Sgd => {
                        let buf = &mut self.m[i];
                        // SAFETY: three distinct storages (parameter, its gradient, the
                        // optimiser's own buffer) that only this thread's training step
                        // touches; no op runs on them while the slices live.
                        let host = unsafe { (f32_data_mut(p), f32_data(&g), f32_data_mut(buf)) };
                        match host {
                            (Some(p), Some(g), Some(buf))
                                if self.host && p.len() == g.len() && g.len() == buf.len() =>
                            {
                                sgd_host(p, g, buf, self.step == 1, self.momentum, self.lr)
                            }
                            _ => {
                                if self.step == 1 {
                                    buf.copy_(&g);
                                } else {
                                    let _ = buf.g_mul_scalar_(self.momentum).g_add_(&g);
                                }
                                let _ = p.g_sub_(&(&*buf * self.lr));
                            }
                        }
                    }
                    OptimizerKind::Adam => {
                        let (b1, b2) = ADAM_BETAS;
                        let _ = self.m[i].g_mul_scalar_(b1).g_add_(&(&g * (1.0 - b1)));
                        let _ = self.v[i].g_mul_scalar_(b2).g_add_(&(&g * &g * (1.0 - b2)));
                        let c1 = 1.0 - b1.powi(self.step as i32);
                        let c2 = 1.0 - b2.powi(self.step as i32);
                        let denom = (&self.v[i] / c2).sqrt() + ADAM_EPS;
                        let _ = p.g_sub_(&(&self.m[i] / &denom * (self.lr / c1)));
                    }
                }
            }
        });
    }

    /// The state as named tensors, for checkpoints.
    pub fn state(&self) -> Vec<(String, Tensor)> {
        let mut out = vec![("step".to_string(), Tensor::from_slice(&[self.step]))];
        for (i, (name, _)) in self.params.iter().enumerate() {
            out.push((format!("m.{name}"), self.m[i].shallow_clone()));
            if let Some(v) = self.v.get(i) {
                out.push((format!("v.{name}"), v.shallow_clone()));
            }
        }
        out
    }

    /// Restores a state written by [`Optimizer::state`].
    pub fn load_state(&mut self, tensors: Vec<(String, Tensor)>) -> Result<(), String> {
        let map: BTreeMap<String, Tensor> = tensors.into_iter().collect();
        let step = map.get("step").ok_or("optimizer checkpoint lacks `step`")?;
        self.step = step.int64_value(&[0]);
        for (i, (name, p)) in self.params.iter().enumerate() {
            let m = map
                .get(&format!("m.{name}"))
                .ok_or_else(|| format!("optimizer checkpoint lacks `m.{name}`"))?;
            if m.size() != p.size() {
                return Err(format!(
                    "optimizer state `m.{name}` has shape {:?}, expected {:?}",
                    m.size(),
                    p.size()
                ));
            }
            tch::no_grad(|| self.m[i].copy_(m));
            if self.kind == OptimizerKind::Adam {
                let v = map
                    .get(&format!("v.{name}"))
                    .ok_or_else(|| format!("optimizer checkpoint lacks `v.{name}`"))?;
                tch::no_grad(|| self.v[i].copy_(v));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::{nn, nn::Module, Device, Kind};

    fn fit(kind: OptimizerKind, lr: f64) -> (f64, f64) {
        tch::manual_seed(0);
        let vs = VarStore::new(Device::Cpu);
        let lin = nn::linear(vs.root() / "l", 3, 1, Default::default());
        let mut opt = Optimizer::new(&vs, kind, lr, 0.9);
        let x = Tensor::randn([64, 3], (Kind::Float, Device::Cpu));
        let y = x.sum_dim_intlist([1i64].as_slice(), true, Kind::Float);
        let loss = |l: &nn::Linear| {
            (l.forward(&x) - &y)
                .square()
                .mean(Kind::Float)
                .double_value(&[])
        };
        let before = loss(&lin);
        for _ in 0..200 {
            opt.zero_grad();
            (lin.forward(&x) - &y).square().mean(Kind::Float).backward();
            opt.step();
        }
        (before, loss(&lin))
    }

    #[test]
    fn sgd_and_adam_reduce_a_regression_loss() {
        for (kind, lr) in [(OptimizerKind::Sgd, 0.05), (OptimizerKind::Adam, 0.05)] {
            let (before, after) = fit(kind, lr);
            assert!(after < before * 0.01, "{kind:?}: {before} -> {after}");
        }
    }

    /// The host loops of SGD and `zero_grad` leave the parameters, the momentum and the
    /// gradients bit for bit where the tensor ops do, over several steps.
    #[test]
    fn host_sgd_equals_the_tensor_ops_bit_for_bit() {
        let make = || {
            tch::manual_seed(3);
            let vs = VarStore::new(Device::Cpu);
            let lin = nn::linear(vs.root() / "l", 7, 5, Default::default());
            (vs, lin)
        };
        let (vs_h, lin_h) = make();
        let (vs_t, lin_t) = make();
        let mut host = Optimizer::new(&vs_h, OptimizerKind::Sgd, 0.013, 0.9);
        let mut tensor = Optimizer::new(&vs_t, OptimizerKind::Sgd, 0.013, 0.9);
        tensor.host = false;
        let x = Tensor::randn([16, 7], (Kind::Float, Device::Cpu));
        for _ in 0..4 {
            for (opt, lin) in [(&mut host, &lin_h), (&mut tensor, &lin_t)] {
                opt.zero_grad();
                lin.forward(&x).square().mean(Kind::Float).backward();
                opt.step();
            }
        }
        let (a, b) = (vs_h.variables(), vs_t.variables());
        for (name, t) in &a {
            assert!(t.equal(&b[name]), "{name}");
            assert!(t.grad().equal(&b[name].grad()), "grad of {name}");
        }
        for (m, n) in host.m.iter().zip(&tensor.m) {
            assert!(m.equal(n));
        }
        host.zero_grad();
        for (name, t) in &a {
            assert_eq!(
                t.grad().abs().sum(Kind::Float).double_value(&[]),
                0.0,
                "{name}"
            );
        }
    }

    #[test]
    fn state_round_trips() {
        let vs = VarStore::new(Device::Cpu);
        let _lin = nn::linear(vs.root() / "l", 2, 1, Default::default());
        let mut a = Optimizer::new(&vs, OptimizerKind::Adam, 0.1, 0.9);
        a.step = 7;
        let mut b = Optimizer::new(&vs, OptimizerKind::Adam, 0.1, 0.9);
        b.load_state(a.state()).unwrap();
        assert_eq!(b.step, 7);
        assert!(b.load_state(vec![]).is_err());
    }
}
