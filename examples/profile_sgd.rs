//! Profiling harness: runs the CAM-RL (or SARL) training step in a loop for a fixed number of
//! steps, one thread, batch 100 × 10 humans, so that `perf record` or
//! `valgrind --tool=callgrind` see nothing else. `cargo run --release --example profile_sgd
//! -- [cam_rl|sarl] [steps] [fused|autograd|both]`: the fused step (default), tch autograd
//! alone, or both alternating step by step on two twin models, which prints their ratio
//! measured under the same machine load (the figure issue 7 targets). Besides wall time it
//! reports the thread's CPU time, which on a shared machine excludes the time other processes
//! held the core (cache and memory-bandwidth contention remain).

use camrl::policy::nets::{NetConfig, NetKind, StateBatch};
use camrl::policy::{JointState, ValueModel};
use camrl::sim::{case_seed, scenario, Phase, ScenarioKind, SimConfig};
use camrl::train::{Optimizer, OptimizerKind};
use std::time::Instant;
use tch::{Kind, Tensor};

/// One SGD step (zero_grad, forward, MSE, backward, momentum update), fused or autograd;
/// returns the time of `zero_grad` + `step` (the optimiser's share), ms.
fn step(
    model: &ValueModel,
    opt: &mut Optimizer,
    batch: &StateBatch,
    target: &Tensor,
    fused: bool,
) -> f64 {
    let t = Instant::now();
    opt.zero_grad();
    let mut optimizer = t.elapsed();
    let done = fused
        && model
            .net()
            .mse_backward(batch, target)
            .map(|r| r.expect("the fused step runs"))
            .is_some();
    if !done {
        let loss = (model.net().forward(batch) - target)
            .square()
            .mean(Kind::Float);
        loss.backward();
    }
    let t = Instant::now();
    opt.step();
    optimizer += t.elapsed();
    optimizer.as_secs_f64() * 1e3
}

/// `clock_gettime`'s `struct timespec` on 64-bit Linux.
#[repr(C)]
struct Timespec {
    sec: i64,
    nsec: i64,
}

extern "C" {
    fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
}

/// This thread's CPU time, s (`CLOCK_THREAD_CPUTIME_ID`).
fn thread_cpu_s() -> f64 {
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: `ts` is a valid, writable `timespec` for the duration of the call.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime failed");
    ts.sec as f64 + ts.nsec as f64 * 1e-9
}

/// p50 and min of `times` (ms), sorted in place.
fn stats(times: &mut [f64]) -> (f64, f64) {
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], times[0])
}

fn main() -> anyhow::Result<()> {
    tch::set_num_threads(1);
    let args: Vec<String> = std::env::args().collect();
    let kind: NetKind = serde_json::from_value(serde_json::Value::String(
        args.get(1).cloned().unwrap_or_else(|| "cam_rl".into()),
    ))?;
    let steps: usize = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(500);
    let mode = args.get(3).map(String::as_str).unwrap_or("fused");
    let cfg = SimConfig::default();
    let states: Vec<JointState> = (0..100)
        .map(|i| {
            let w = scenario::generate(ScenarioKind::Circle, &cfg, 10, case_seed(Phase::Train, i));
            let h: Vec<_> = w.humans.iter().map(|h| h.state.observable()).collect();
            JointState::new(&w.robot, &h)
        })
        .collect::<Result<_, _>>()?;
    let batch = JointState::to_batch(&states);
    let target = Tensor::zeros([100], (Kind::Float, tch::Device::Cpu));
    let variants: Vec<(&str, bool)> = match mode {
        "fused" => vec![("fused", true)],
        "autograd" => vec![("autograd", false)],
        "both" => vec![("fused", true), ("autograd", false)],
        other => anyhow::bail!("unknown mode {other:?} (fused, autograd, both)"),
    };
    let mut runs = Vec::new();
    for _ in &variants {
        let model = ValueModel::new(&NetConfig::default_for(kind), 0)?;
        let opt = Optimizer::new(model.var_store(), OptimizerKind::Sgd, 1e-3, 0.9);
        runs.push((model, opt, [(); 3].map(|_| Vec::with_capacity(steps))));
    }
    for _ in 0..steps {
        for ((model, opt, [wall, cpu, opt_times]), &(_, fused)) in runs.iter_mut().zip(&variants) {
            let (t, c) = (Instant::now(), thread_cpu_s());
            opt_times.push(step(model, opt, &batch, &target, fused));
            cpu.push((thread_cpu_s() - c) * 1e3);
            wall.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    let mut p50s = Vec::new();
    for ((_, _, [wall, cpu, opt_times]), (name, _)) in runs.iter_mut().zip(&variants) {
        let (p50, min) = stats(wall);
        let (cpu50, cpu_min) = stats(cpu);
        let (opt50, _) = stats(opt_times);
        println!(
            "{kind:?} {name} {steps} steps: wall p50 {p50:.3} ms (min {min:.3}), CPU p50 \
             {cpu50:.3} ms (min {cpu_min:.3}); zero_grad + optimiser step p50 {opt50:.3} ms"
        );
        p50s.push((p50, cpu50));
    }
    if let [(fused, fused_cpu), (autograd, autograd_cpu)] = p50s[..] {
        println!(
            "ratio fused / autograd (p50, same run): wall {:.3}, CPU {:.3}",
            fused / autograd,
            fused_cpu / autograd_cpu
        );
    }
    Ok(())
}
