//! The fused training step against tch autograd on the tensor path.

use super::super::{AttentionKind, CamRl, CamRlConfig};
use crate::policy::nets::{StateBatch, ValueNet};
use crate::train::{Optimizer, OptimizerKind};
use tch::{nn::VarStore, Device, Kind, Tensor};

const CPU: (Kind, Device) = (Kind::Float, Device::Cpu);

/// Two copies of one randomly initialised network (one for autograd, one for the fused step).
/// The second copies the first's weights: libtorch's RNG is shared by the tests running in
/// parallel, so seeding twice would not give twins.
fn twins(cfg: &CamRlConfig, seed: i64) -> [(VarStore, CamRl); 2] {
    tch::manual_seed(seed);
    let vs_a = VarStore::new(Device::Cpu);
    let net_a = CamRl::new(&vs_a.root(), cfg);
    let mut vs_b = VarStore::new(Device::Cpu);
    let net_b = CamRl::new(&vs_b.root(), cfg);
    vs_b.copy(&vs_a).expect("same variables");
    [(vs_a, net_a), (vs_b, net_b)]
}

/// A random batch: state b has `counts[b]` real humans, padded at the front to the largest
/// count (`n` when given, which may exceed it), and random targets.
fn batch(counts: &[i64], n: Option<i64>, seed: i64) -> (StateBatch, Tensor) {
    tch::manual_seed(seed);
    let b = counts.len() as i64;
    let n = n.unwrap_or_else(|| counts.iter().copied().max().unwrap_or(0));
    let mut mask = vec![0.0f32; (b * n) as usize];
    for (i, &c) in counts.iter().enumerate() {
        for k in (n - c)..n {
            mask[i * n as usize + k as usize] = 1.0;
        }
    }
    let mask = Tensor::from_slice(&mask).view([b, n]);
    let robot = Tensor::randn([b, 5], CPU) * 2.0;
    let humans = Tensor::randn([b, n, 7], CPU) * 2.0 * mask.unsqueeze(-1);
    let targets = Tensor::randn([b], CPU);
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
fn autograd(net: &CamRl, b: &StateBatch, targets: &Tensor) -> f64 {
    let loss = (net.forward(b) - targets).square().mean(Kind::Float);
    loss.backward();
    loss.double_value(&[])
}

fn fused(net: &CamRl, b: &StateBatch, targets: &Tensor) -> f64 {
    net.mse_backward(b, targets)
        .expect("the fused step applies")
        .expect("the fused step runs")
}

/// Named gradients (`None`: not allocated), sorted by name.
fn grads(vs: &VarStore) -> Vec<(String, Option<Tensor>)> {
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

fn norm(t: &Tensor) -> f64 {
    t.to_kind(Kind::Double).norm().double_value(&[])
}

/// The cases of the check: (label, counts, padded width).
fn cases() -> Vec<(&'static str, Vec<i64>, Option<i64>)> {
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

#[test]
fn fused_gradients_match_autograd() {
    let mut worst: std::collections::BTreeMap<String, f64> = Default::default();
    for (k, (label, counts, n)) in cases().into_iter().enumerate() {
        let [(vs_a, net_a), (vs_f, net_f)] = twins(&CamRlConfig::default(), 20 + k as i64);
        let (b, targets) = batch(&counts, n, 40 + k as i64);
        let loss_a = autograd(&net_a, &b, &targets);
        let loss_f = tch::no_grad(|| fused(&net_f, &b, &targets));
        let dl = (loss_f - loss_a).abs() / loss_a.abs().max(1e-30);
        assert!(dl < 1e-5, "{label}: loss {loss_f} vs {loss_a}");
        for ((name, ga), (_, gf)) in grads(&vs_a).into_iter().zip(grads(&vs_f)) {
            match (ga, gf) {
                (None, None) => {
                    let n = n.unwrap_or(*counts.iter().max().unwrap_or(&0));
                    assert!(n == 0 || n == 1 && name.contains("w_hh"), "{label}: {name}");
                }
                (Some(ga), Some(gf)) => {
                    let rel = norm(&(&gf - &ga)) / norm(&ga).max(1e-30);
                    assert!(rel <= 1e-5, "{label}: {name}: relative error {rel:e}");
                    let w = worst.entry(name).or_insert(0.0);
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
        println!("max relative gradient error {name}: {rel:.2e}");
    }
}

#[test]
fn fused_gradients_accumulate_like_backward() {
    let [(vs_a, net_a), (vs_f, net_f)] = twins(&CamRlConfig::default(), 5);
    let (b, targets) = batch(&[4, 2, 0, 4], None, 6);
    let (b2, targets2) = batch(&[3, 3, 1], None, 7);
    autograd(&net_a, &b, &targets);
    autograd(&net_a, &b2, &targets2);
    tch::no_grad(|| {
        fused(&net_f, &b, &targets);
        fused(&net_f, &b2, &targets2);
    });
    for ((name, ga), (_, gf)) in grads(&vs_a).into_iter().zip(grads(&vs_f)) {
        let (ga, gf) = (ga.unwrap(), gf.unwrap());
        let rel = norm(&(&gf - &ga)) / norm(&ga).max(1e-30);
        assert!(rel <= 1e-5, "{name}: {rel:e}");
    }
}

#[test]
fn fused_gradients_are_deterministic() {
    let [(vs, net), _] = twins(&CamRlConfig::default(), 9);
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

#[test]
fn one_fused_sgd_step_equals_one_autograd_step() {
    for kind in [OptimizerKind::Sgd, OptimizerKind::Adam] {
        let [(vs_a, net_a), (vs_f, net_f)] = twins(&CamRlConfig::default(), 11);
        let mut opt_a = Optimizer::new(&vs_a, kind, 1e-2, 0.9);
        let mut opt_f = Optimizer::new(&vs_f, kind, 1e-2, 0.9);
        let w0: std::collections::HashMap<String, Tensor> = vs_a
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
        }
        // Adam divides by √v, which magnifies the rounding of tiny gradient entries: its
        // bound is on the update, relative to the update.
        let (wa, wf) = (vs_a.variables(), vs_f.variables());
        for (name, a) in &wa {
            let f = &wf[name];
            let diff = (f - a).abs().max().double_value(&[]);
            let step = norm(&(a - &w0[name]));
            let rel = norm(&(f - a)) / step.max(1e-30);
            println!("{kind:?} {name}: max |Δw| {diff:.1e}, relative to the update {rel:.1e}");
            match kind {
                OptimizerKind::Sgd => assert!(diff < 1e-6, "{name} differs by {diff:e}"),
                OptimizerKind::Adam => assert!(rel < 1e-3, "{name} differs by {rel:e}"),
            }
        }
    }
}

#[test]
fn fused_step_declines_what_it_does_not_cover() {
    let [(_vs, scalar), _] = twins(
        &CamRlConfig {
            attention: AttentionKind::Scalar,
            ..Default::default()
        },
        13,
    );
    let (b, targets) = batch(&[2, 1], None, 14);
    assert!(scalar.mse_backward(&b, &targets).is_none());
    let [(_vs, net), _] = twins(&CamRlConfig::default(), 13);
    assert!(net.mse_backward(&b, &targets.unsqueeze(-1)).is_none());
    assert!(net.mse_backward(&b, &targets).is_some());
}
