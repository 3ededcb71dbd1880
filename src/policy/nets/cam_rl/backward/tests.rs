//! The fused training step against tch autograd on the tensor path (the shared checks of
//! `nets/backward.rs`).

use super::super::{AttentionKind, CamRl, CamRlConfig};
use crate::policy::nets::backward::testutil::{
    batch, check_accumulation, check_determinism, check_gradients, check_optimizer_steps, twins,
};
use crate::policy::nets::ValueNet;
use crate::train::OptimizerKind;
use tch::nn;

fn make(p: &nn::Path) -> CamRl {
    CamRl::new(p, &CamRlConfig::default())
}

#[test]
fn fused_gradients_match_autograd() {
    // Autograd gives no gradient to the crowd branch without humans, nor to W_hh with one.
    check_gradients(
        &make,
        |name, n| n == 0 || n == 1 && name.contains("w_hh"),
        |_| false,
    );
}

#[test]
fn fused_gradients_accumulate_like_backward() {
    check_accumulation(&make, |_| false);
}

#[test]
fn fused_gradients_are_deterministic() {
    check_determinism(&make);
}

#[test]
fn one_fused_sgd_step_equals_one_autograd_step() {
    check_optimizer_steps(&make, &[OptimizerKind::Sgd, OptimizerKind::Adam], |_| false);
}

#[test]
fn fused_step_declines_what_it_does_not_cover() {
    let scalar = |p: &nn::Path| {
        let cfg = CamRlConfig {
            attention: AttentionKind::Scalar,
            ..Default::default()
        };
        CamRl::new(p, &cfg)
    };
    let [(_vs, scalar), _] = twins(&scalar, 13);
    let (b, targets) = batch(&[2, 1], None, 14);
    assert!(scalar.mse_backward(&b, &targets).is_none());
    let [(_vs, net), _] = twins(&make, 13);
    assert!(net.mse_backward(&b, &targets.unsqueeze(-1)).is_none());
    assert!(net.mse_backward(&b, &targets).is_some());
}
