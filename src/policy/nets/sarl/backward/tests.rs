//! SARL's fused training step against tch autograd (the shared checks of `nets/backward.rs`).

use super::super::{Sarl, SarlConfig};
use crate::policy::nets::backward::testutil::{
    batch, check_accumulation, check_determinism, check_gradients, check_optimizer_steps, twins,
};
use crate::policy::nets::ValueNet;
use crate::train::OptimizerKind;
use tch::{nn, Kind};

fn make(p: &nn::Path) -> Sarl {
    Sarl::new(p, &SarlConfig::default())
}

/// Other sizes, one attention layer, no global state.
fn make_small(p: &nn::Path) -> Sarl {
    let cfg = SarlConfig {
        mlp1_dims: vec![30, 20, 16],
        mlp2_dims: vec![12],
        attention_hidden: vec![],
        value_hidden: vec![24],
        with_global_state: false,
    };
    Sarl::new(p, &cfg)
}

/// Autograd gives the crowd branch (everything but the value head) no gradient without humans.
fn may_lack(name: &str, n: i64) -> bool {
    n == 0 && !name.starts_with("value.")
}

/// The attention's last bias (layer `last`) shifts every score of every state alike, which the
/// softmax ignores: its gradient is zero in exact arithmetic (rounding noise on both sides).
fn analytic_zero(last: usize) -> impl Fn(&str) -> bool {
    move |name| name == format!("attention.{last}.bias")
}

#[test]
fn fused_gradients_match_autograd() {
    let worst = check_gradients(&make, may_lack, analytic_zero(2));
    // Every parameter was compared at least once (and the loss).
    assert_eq!(worst.len(), 1 + 2 * (2 + 2 + 3 + 4), "{worst:?}");
}

#[test]
fn fused_gradients_match_autograd_without_the_global_state_and_other_sizes() {
    let worst = check_gradients(&make_small, may_lack, analytic_zero(0));
    assert_eq!(worst.len(), 1 + 2 * (3 + 1 + 1 + 2), "{worst:?}");
}

#[test]
fn fused_gradients_accumulate_like_backward() {
    check_accumulation(&make, analytic_zero(2));
}

#[test]
fn fused_gradients_are_deterministic() {
    check_determinism(&make);
}

/// SGD only: SARL has gradient entries that are zero in exact arithmetic beyond the last
/// attention bias (an attention hidden unit active on every real human of every state shifts
/// all scores alike, like that bias), and Adam turns their rounding noise into ±lr steps, so
/// its updates are not comparable entry by entry.
#[test]
fn one_fused_sgd_step_equals_one_autograd_step() {
    check_optimizer_steps(&make, &[OptimizerKind::Sgd], analytic_zero(2));
}

#[test]
fn fused_step_declines_what_it_does_not_cover() {
    let [(_vs, net), _] = twins(&make, 13);
    let (b, targets) = batch(&[2, 1], None, 14);
    assert!(net.mse_backward(&b, &targets.unsqueeze(-1)).is_none());
    assert!(net
        .mse_backward(&b, &targets.to_kind(Kind::Double))
        .is_none());
    let (empty, no_targets) = batch(&[], Some(3), 15);
    assert!(net.mse_backward(&empty, &no_targets).is_none());
    assert!(net.mse_backward(&b, &targets).is_some());
}

/// At weights one large SGD step away from the initialisation (loss ≈ 1e3, near-one-hot
/// attention), the attention branch's f32 gradients are ill-conditioned: fused and autograd
/// then differ by up to a few 1e-5. Both against an f64 autograd twin: the fused step is as
/// accurate as autograd (within 2× its error, + 1e-5), so the difference is rounding, not a
/// wrong derivative.
#[test]
fn fused_gradients_are_as_accurate_as_autograd_against_f64() {
    use crate::policy::nets::backward::testutil::{autograd, fused, grads, norm};
    use crate::policy::nets::StateBatch;
    use crate::train::Optimizer;
    let [(vs_a, net_a), (mut vs_f, net_f)] = twins(&make, 11);
    let mut opt = Optimizer::new(&vs_a, OptimizerKind::Sgd, 1e-2, 0.9);
    let (b, targets) = batch(&[10, 7, 10, 0, 3], None, 12);
    opt.zero_grad();
    autograd(&net_a, &b, &targets);
    opt.step();
    vs_f.copy(&vs_a).unwrap();
    let mut vs_d = nn::VarStore::new(tch::Device::Cpu);
    let net_d = make(&vs_d.root());
    vs_d.copy(&vs_a).unwrap();
    vs_d.double();
    let (b, targets) = batch(&[10, 7, 10, 0, 3], None, 13);
    let bd = StateBatch {
        robot: b.robot.to_kind(Kind::Double),
        humans: b.humans.to_kind(Kind::Double),
        mask: b.mask.to_kind(Kind::Double),
    };
    for (_, mut v) in vs_a.variables() {
        v.zero_grad();
    }
    autograd(&net_d, &bd, &targets.to_kind(Kind::Double));
    autograd(&net_a, &b, &targets);
    tch::no_grad(|| fused(&net_f, &b, &targets));
    let (ga, gf, gd) = (grads(&vs_a), grads(&vs_f), grads(&vs_d));
    for ((name, ga), ((_, gf), (_, gd))) in ga.iter().zip(gf.iter().zip(&gd)) {
        if analytic_zero(2)(name) {
            continue;
        }
        let gd = gd.as_ref().unwrap();
        let err = |g: &Option<tch::Tensor>| {
            let g = g.as_ref().unwrap().to_kind(Kind::Double);
            norm(&(g - gd)) / norm(gd).max(1e-30)
        };
        let (ea, ef) = (err(ga), err(gf));
        println!("{name}: relative error vs f64: autograd {ea:.2e}, fused {ef:.2e}");
        // Rounding level: a wrong derivative is off by far more than 1e-5; the two summation
        // orders' errors differ by CPU (seen: fused 9.6e-6, autograd 5.0e-6 with AVX2 kernels).
        assert!(
            ef <= 2.0 * ea + 1e-5,
            "{name}: fused {ef:e}, autograd {ea:e}"
        );
    }
}
