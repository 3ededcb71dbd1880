//! Fused GRUs written on raw tch ops: a masked bidirectional GRU over a sequence and a GRU
//! cell run one step from a zero state.
//!
//! Gate convention: PyTorch's `nn.GRU` (gate rows ordered r, z, n), so weights can be
//! exchanged with PyTorch and the tests compare against libtorch's own `gru`:
//! - r = σ(W_ir x + b_ir + W_hr h + b_hr), z = σ(W_iz x + b_iz + W_hz h + b_hz);
//! - n = tanh(W_in x + b_in + r ⊙ (W_hn h + b_hn));
//! - h' = (1 − z) ⊙ n + z ⊙ h.
//!
//! This is eq. 9 of the paper with u = 1 − z and the reset gate applied after the recurrent
//! product (the cuDNN / PyTorch form) instead of before it (eq. 9c); see `docs/model.md`.
//!
//! How [`BiGru::forward`] works:
//! 1. the input projections of every step and both directions are one `bmm` (the backward
//!    direction reads the sequence flipped; `b_ih` rides on a column of ones);
//! 2. per step, both directions advance together: one `baddbmm` gives W_hh h + b_hh for all
//!    three gates (batched over the direction axis, so no zero blocks are multiplied), then
//!    add, sigmoid, `addcmul`, tanh and `lerp`; the first step skips the product (h = 0);
//! 3. a masked step keeps the previous state: h = m·h' + (1 − m)·h;
//! 4. the outputs are stacked once and the backward half flipped back to input order.
//!
//! The inference path (no autograd) lives in `fused`: [`BiGru::infer`], [`ZeroStateGruCell::infer`];
//! the training path with a hand-derived backward in `backward`: [`BiGru::forward_train`],
//! [`BiGru::backward_train`] and the same for the cell.

use tch::{nn, Kind, Tensor};

mod backward;
mod fused;

pub use backward::{BiGruTape, CellTape};
pub(crate) use fused::{buffer, exp_impl, host, host_mut, madd, with_best_simd};
pub use fused::{exp_f32, sigmoid_f32, tanh_f32, GruScratch};

/// A single-layer bidirectional GRU over a time-major sequence, with a step mask.
#[derive(Debug)]
pub struct BiGru {
    w_ih: [Tensor; 2],
    w_hh: [Tensor; 2],
    b_ih: [Tensor; 2],
    b_hh: [Tensor; 2],
    hidden: i64,
}

/// PyTorch's GRU initialisation: every weight and bias uniform in `±1/√hidden`.
fn gru_init(hidden: i64) -> nn::Init {
    let bound = 1.0 / (hidden as f64).sqrt();
    nn::Init::Uniform {
        lo: -bound,
        up: bound,
    }
}

impl BiGru {
    /// Creates the variables under `p`: `w_ih_fwd` `[3H, input]`, `w_hh_fwd` `[3H, H]`,
    /// `b_ih_fwd` `[3H]`, `b_hh_fwd` `[3H]` and the same with `_bwd` (gate rows r, z, n).
    pub fn new(p: &nn::Path, input: i64, hidden: i64) -> Self {
        let init = gru_init(hidden);
        let dir = |suffix: &str| {
            (
                p.var(&format!("w_ih_{suffix}"), &[3 * hidden, input], init),
                p.var(&format!("w_hh_{suffix}"), &[3 * hidden, hidden], init),
                p.var(&format!("b_ih_{suffix}"), &[3 * hidden], init),
                p.var(&format!("b_hh_{suffix}"), &[3 * hidden], init),
            )
        };
        let (wif, whf, bif, bhf) = dir("fwd");
        let (wib, whb, bib, bhb) = dir("bwd");
        BiGru {
            w_ih: [wif, wib],
            w_hh: [whf, whb],
            b_ih: [bif, bib],
            b_hh: [bhf, bhb],
            hidden,
        }
    }

    /// Hidden size per direction H.
    pub fn hidden(&self) -> i64 {
        self.hidden
    }

    /// Outputs `[N, B, 2H]` (forward ‖ backward state at each position) of the time-major
    /// sequence `seq` `[N, B, input]`. With `mask` `[N, B]` (1.0 real, 0.0 padding), a padded
    /// step leaves the state unchanged in both directions; outputs at padded positions are
    /// meaningless and must be masked by the caller. `N` may be 0.
    pub fn forward(&self, seq: &Tensor, mask: Option<&Tensor>) -> Tensor {
        let size = seq.size();
        let (n, b, f) = (size[0], size[1], size[2]);
        let h = self.hidden;
        let opts = (Kind::Float, seq.device());
        if n == 0 {
            return Tensor::zeros([0, b, 2 * h], opts);
        }
        // 1. Input projections of both directions in one `bmm`: [2, N·B, F + 1] × [2, F + 1, 3H],
        //    the bias as the weight row of a column of ones (a `baddbmm` would first copy the
        //    broadcast bias into its whole [2, N·B, 3H] output).
        let x1 = Tensor::cat(&[seq.shallow_clone(), Tensor::ones([n, b, 1], opts)], 2);
        let xs = Tensor::stack(&[x1.shallow_clone(), x1.flip([0])], 0).view([2, n * b, f + 1]);
        let w_ih = Tensor::cat(
            &[
                Tensor::stack(&self.w_ih, 0).transpose(1, 2),
                Tensor::stack(&self.b_ih, 0).unsqueeze(1),
            ],
            1,
        );
        let gi = xs.bmm(&w_ih).view([2, n, b, 3 * h]);
        let gi_rz = gi.narrow(3, 0, 2 * h);
        let gi_n = gi.narrow(3, 2 * h, h);
        let w_hh = Tensor::stack(&self.w_hh, 0).transpose(1, 2);
        let b_hh = Tensor::stack(&self.b_hh, 0).unsqueeze(1);
        let masks = mask.map(|m| Tensor::stack(&[m.shallow_clone(), m.flip([0])], 0).unsqueeze(-1));

        // 2.–3. The recurrence, both directions at once ([2, B, ·] per step).
        let mut state = Tensor::zeros([2, b, h], opts);
        let mut outs = Vec::with_capacity(n as usize);
        for t in 0..n {
            // gh = W_hh h + b_hh ([2, B, 3H]); at t = 0, h = 0 so gh = b_hh.
            let gh = if t == 0 {
                b_hh.shallow_clone()
            } else {
                b_hh.baddbmm(&state, &w_hh, 1.0, 1.0)
            };
            let mut rz = gi_rz.select(1, t) + gh.narrow(2, 0, 2 * h);
            let _ = rz.sigmoid_();
            let r = rz.narrow(2, 0, h);
            let z = rz.narrow(2, h, h);
            let mut cand = gi_n.select(1, t).addcmul(&r, &gh.narrow(2, 2 * h, h));
            let _ = cand.tanh_();
            let mut next = cand.lerp_tensor(&state, &z);
            if let Some(m) = &masks {
                next = state.lerp_tensor(&next, &m.select(1, t));
            }
            outs.push(next.shallow_clone());
            state = next;
        }
        // 4. [N, 2, B, H] → forward ‖ backward (flipped back) → [N, B, 2H].
        let stacked = Tensor::stack(&outs, 0);
        Tensor::cat(&[stacked.select(1, 0), stacked.select(1, 1).flip([0])], 2)
    }
}

/// A GRU cell run one step from a zero state: h = (1 − z) ⊙ n with
/// r = σ(W_ir x + b_ir + b_hr), z = σ(W_iz x + b_iz + b_hz), n = tanh(W_in x + b_in + r ⊙ b_hn).
///
/// With h₀ = 0 the recurrent weights W_hh multiply zero, so they are not stored (they would
/// never receive a gradient); only `b_hh` remains. Equal to PyTorch's `GRUCell(x, 0)` for any
/// `weight_hh`.
#[derive(Debug)]
pub struct ZeroStateGruCell {
    w_ih: Tensor,
    b_ih: Tensor,
    b_hh: Tensor,
    hidden: i64,
}

impl ZeroStateGruCell {
    /// Creates the variables under `p`: `w_ih` `[3H, input]`, `b_ih` `[3H]`, `b_hh` `[3H]`
    /// (gate rows r, z, n).
    pub fn new(p: &nn::Path, input: i64, hidden: i64) -> Self {
        let init = gru_init(hidden);
        ZeroStateGruCell {
            w_ih: p.var("w_ih", &[3 * hidden, input], init),
            b_ih: p.var("b_ih", &[3 * hidden], init),
            b_hh: p.var("b_hh", &[3 * hidden], init),
            hidden,
        }
    }

    /// Hidden size H.
    pub fn hidden(&self) -> i64 {
        self.hidden
    }

    /// The state `[B, H]` after one step on `x` `[B, input]`.
    pub fn forward(&self, x: &Tensor) -> Tensor {
        let g = self.hidden;
        let gi = self.b_ih.addmm(x, &self.w_ih.tr());
        let mut rz = gi.narrow(1, 0, 2 * g) + self.b_hh.narrow(0, 0, 2 * g);
        let _ = rz.sigmoid_();
        let r = rz.narrow(1, 0, g);
        let z = rz.narrow(1, g, g);
        let mut n = gi
            .narrow(1, 2 * g, g)
            .addcmul(&r, &self.b_hh.narrow(0, 2 * g, g));
        let _ = n.tanh_();
        &n - &z * &n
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
    fn bigru_matches_libtorch_gru() {
        tch::manual_seed(7);
        let vs = VarStore::new(Device::Cpu);
        let gru = BiGru::new(&vs.root(), 7, 6);
        let seq = Tensor::randn([5, 3, 7], (Kind::Float, Device::Cpu));
        let ours = gru.forward(&seq, None);
        let params = [
            &gru.w_ih[0],
            &gru.w_hh[0],
            &gru.b_ih[0],
            &gru.b_hh[0],
            &gru.w_ih[1],
            &gru.w_hh[1],
            &gru.b_ih[1],
            &gru.b_hh[1],
        ];
        let hx = Tensor::zeros([2, 3, 6], (Kind::Float, Device::Cpu));
        let (theirs, _) = seq.gru(&hx, &params, true, 1, 0.0, false, true, false);
        assert_eq!(ours.size(), vec![5, 3, 12]);
        assert!(max_abs_diff(&ours, &theirs) < 1e-5);
    }

    #[test]
    fn bigru_masked_front_padding_leaves_real_outputs_unchanged() {
        tch::manual_seed(8);
        let vs = VarStore::new(Device::Cpu);
        let gru = BiGru::new(&vs.root(), 7, 4);
        let real = Tensor::randn([3, 1, 7], (Kind::Float, Device::Cpu));
        let unpadded = gru.forward(&real, None);
        let padded_seq = Tensor::cat(
            &[Tensor::randn([2, 1, 7], (Kind::Float, Device::Cpu)), real],
            0,
        );
        let mask = Tensor::from_slice(&[0.0f32, 0.0, 1.0, 1.0, 1.0]).view([5, 1]);
        let padded = gru.forward(&padded_seq, Some(&mask));
        assert!(max_abs_diff(&padded.narrow(0, 2, 3), &unpadded) < 1e-6);
    }

    #[test]
    fn bigru_of_an_empty_sequence_is_empty() {
        let vs = VarStore::new(Device::Cpu);
        let gru = BiGru::new(&vs.root(), 7, 4);
        let out = gru.forward(&Tensor::zeros([0, 3, 7], (Kind::Float, Device::Cpu)), None);
        assert_eq!(out.size(), vec![0, 3, 8]);
    }

    #[test]
    fn zero_state_cell_matches_libtorch_gru_cell() {
        tch::manual_seed(9);
        let vs = VarStore::new(Device::Cpu);
        let cell = ZeroStateGruCell::new(&vs.root(), 5, 8);
        let x = Tensor::randn([4, 5], (Kind::Float, Device::Cpu));
        let w_hh = Tensor::randn([24, 8], (Kind::Float, Device::Cpu));
        let hx = Tensor::zeros([4, 8], (Kind::Float, Device::Cpu));
        let theirs = x.gru_cell(&hx, &cell.w_ih, &w_hh, Some(&cell.b_ih), Some(&cell.b_hh));
        assert!(max_abs_diff(&cell.forward(&x), &theirs) < 1e-6);
    }
}
