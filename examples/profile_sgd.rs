//! Profiling harness: runs the fused CAM-RL (or SARL) training step in a loop for a fixed
//! number of steps, one thread, batch 100 × 10 humans, so that `perf record` or
//! `valgrind --tool=callgrind` see nothing else. `cargo run --release --example profile_sgd
//! -- [cam_rl|sarl] [steps] [autograd]`.

use camrl::policy::nets::{NetConfig, NetKind};
use camrl::policy::{JointState, ValueModel};
use camrl::sim::{case_seed, scenario, Phase, ScenarioKind, SimConfig};
use camrl::train::{Optimizer, OptimizerKind};
use std::time::Instant;
use tch::{Kind, Tensor};

fn main() -> anyhow::Result<()> {
    tch::set_num_threads(1);
    let args: Vec<String> = std::env::args().collect();
    let kind: NetKind = serde_json::from_value(serde_json::Value::String(
        args.get(1).cloned().unwrap_or_else(|| "cam_rl".into()),
    ))?;
    let steps: usize = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(500);
    let autograd = args.get(3).is_some_and(|s| s == "autograd");
    let cfg = SimConfig::default();
    let model = ValueModel::new(&NetConfig::default_for(kind), 0)?;
    let mut opt = Optimizer::new(model.var_store(), OptimizerKind::Sgd, 1e-3, 0.9);
    let states: Vec<JointState> = (0..100)
        .map(|i| {
            let w = scenario::generate(ScenarioKind::Circle, &cfg, 10, case_seed(Phase::Train, i));
            let h: Vec<_> = w.humans.iter().map(|h| h.state.observable()).collect();
            JointState::new(&w.robot, &h)
        })
        .collect::<Result<_, _>>()?;
    let batch = JointState::to_batch(&states);
    let target = Tensor::zeros([100], (Kind::Float, tch::Device::Cpu));
    let mut times = Vec::with_capacity(steps);
    for _ in 0..steps {
        let t = Instant::now();
        opt.zero_grad();
        match (autograd, model.net().mse_backward(&batch, &target)) {
            (false, Some(step)) => {
                step?;
            }
            _ => {
                let loss = (model.net().forward(&batch) - &target)
                    .square()
                    .mean(Kind::Float);
                loss.backward();
            }
        }
        opt.step();
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{kind:?} {} steps: p50 {:.3} ms, min {:.3} ms",
        steps,
        times[steps / 2],
        times[0]
    );
    Ok(())
}
