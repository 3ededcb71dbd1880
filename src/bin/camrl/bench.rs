//! `camrl bench`: the performance anchors of DESIGN §9 as one table (criterion benches in
//! `benches/` go deeper).
//!
//! 1. simulator: steps per second on one core, paper preset, circle crossing, ORCA robot,
//!    episodes regenerated from test seeds as they end (a realistic mix of states);
//! 2. decision latency: one lookahead over all 81 actions, one libtorch thread, p50/p99;
//! 3. one SGD step (batch 100, 10 humans), forward + backward + update, p50: tch autograd and,
//!    where the network has one (CAM-RL), the fused step (`ValueNet::mse_backward`), measured
//!    alternately in the same run so that both see the same machine load;
//! 4. training throughput: a short real training run (imitation + RL episodes with their 100
//!    batches) and the full paper schedule projected from it.

use anyhow::Result;
use camrl::policy::nets::{NetConfig, NetKind};
use camrl::policy::{JointState, LookaheadConfig, LookaheadPolicy, ValueModel};
use camrl::sim::{
    case_seed, scenario, Observation, OrcaRobot, Phase, RobotPolicy, ScenarioKind, SimConfig,
    Simulator,
};
use camrl::train::{train, Optimizer, OptimizerKind, RunOptions, TrainConfig};
use clap::Args;
use std::time::{Duration, Instant};
use tch::{Kind, Tensor};

/// Arguments of `camrl bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Seconds to measure each configuration.
    #[arg(long, default_value_t = 3.0)]
    seconds: f64,
    /// Human counts of the simulator benchmark.
    #[arg(long, value_delimiter = ',', default_value = "5,10")]
    sim_humans: Vec<usize>,
    /// Human counts of the decision benchmark.
    #[arg(long, value_delimiter = ',', default_value = "1,5,10,20,50")]
    decision_humans: Vec<usize>,
    /// Networks to measure.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "cam_rl,sarl,lstm_rl,cadrl"
    )]
    nets: Vec<String>,
    /// Skip the training-throughput run (it takes about a minute).
    #[arg(long)]
    no_train: bool,
}

/// Runs `camrl bench`.
pub fn run(a: BenchArgs) -> Result<()> {
    tch::set_num_threads(1);
    let budget = Duration::from_secs_f64(a.seconds);
    println!("| what | size | result |");
    println!("|---|---|---|");
    for &n in &a.sim_humans {
        let rate = sim_steps_per_second(n, budget)?;
        println!("| sim step, paper preset, ORCA robot, one core | {n} humans | {rate:.0} steps/s ({:.2} µs/step) |", 1e6 / rate);
    }
    let kinds: Vec<NetKind> = a
        .nets
        .iter()
        .map(|s| serde_json::from_value(serde_json::Value::String(s.clone())))
        .collect::<Result<_, _>>()?;
    for &kind in &kinds {
        let model = ValueModel::new(&NetConfig::default_for(kind), 0)?;
        let mut policy = LookaheadPolicy::new(Box::new(model), &LookaheadConfig::default())?;
        for &n in &a.decision_humans {
            let (p50, p99) = decision_latency(&mut policy, n, budget)?;
            println!("| decision, {kind:?}, 81 actions, one thread | {n} humans | p50 {p50:.3} ms, p99 {p99:.3} ms |");
        }
    }
    for &kind in &kinds {
        match sgd_step_ms(kind, budget)? {
            (p50, None) => println!(
                "| SGD step, {kind:?}, batch 100, one thread | 10 humans | p50 {p50:.2} ms |"
            ),
            (p50, Some(fused)) => println!(
                "| SGD step, {kind:?}, batch 100, one thread | 10 humans | autograd p50 {p50:.2} ms, fused p50 {fused:.2} ms (fused/autograd {:.2}) |",
                fused / p50
            ),
        }
    }
    if !a.no_train {
        let (il_s, rl_ep_s, il_epoch_s) = training_throughput()?;
        let full = 3000.0 * il_s + 50.0 * il_epoch_s * 3000.0 / 200.0 + 10_000.0 * rl_ep_s;
        println!(
            "| training, CAM-RL, 10 humans: demonstrations | 200 episodes | {:.2} s |",
            il_s * 200.0
        );
        println!(
            "| training, CAM-RL, 10 humans: one imitation epoch | 200 demos | {il_epoch_s:.1} s |"
        );
        println!("| training, CAM-RL, 10 humans: RL episode incl. 100 batches | | {rl_ep_s:.2} s ({:.0} episodes/min) |", 60.0 / rl_ep_s);
        println!(
            "| projected full schedule (3k IL × 50 epochs + 10k RL) | | {:.1} h |",
            full / 3600.0
        );
    }
    Ok(())
}

/// Steps per second of the simulator with `n` humans and the ORCA robot deciding each step.
fn sim_steps_per_second(n: usize, budget: Duration) -> Result<f64> {
    let cfg = SimConfig::default();
    let mut sim = Simulator::new();
    let mut robot = OrcaRobot::new(cfg.orca);
    let mut case = 0;
    let mut world = scenario::generate(ScenarioKind::Circle, &cfg, n, case_seed(Phase::Test, case));
    let mut humans = Vec::with_capacity(n);
    let mut steps: u64 = 0;
    let start = Instant::now();
    while start.elapsed() < budget {
        for _ in 0..256 {
            humans.clear();
            humans.extend(world.humans.iter().map(|h| h.state.observable()));
            let obs = Observation {
                robot: &world.robot,
                humans: &humans,
                time: world.time,
                time_step: cfg.time_step,
                next_humans: None,
            };
            let action = robot.act(&obs)?;
            let r = sim.step(&mut world, &cfg, action)?;
            steps += 1;
            if r.event.outcome().is_some() {
                case += 1;
                world = scenario::generate(
                    ScenarioKind::Circle,
                    &cfg,
                    n,
                    case_seed(Phase::Test, case % 500),
                );
            }
        }
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}

/// p50 and p99 of one decision with `n` humans of a paper-preset world, ms.
fn decision_latency(
    policy: &mut LookaheadPolicy,
    n: usize,
    budget: Duration,
) -> Result<(f64, f64)> {
    let cfg = SimConfig::default();
    let world = scenario::generate(ScenarioKind::Circle, &cfg, n, case_seed(Phase::Test, 0));
    let humans: Vec<_> = world.humans.iter().map(|h| h.state.observable()).collect();
    let obs = Observation {
        robot: &world.robot,
        humans: &humans,
        time: 0.0,
        time_step: cfg.time_step,
        next_humans: None,
    };
    for _ in 0..5 {
        policy.act(&obs)?;
    }
    let mut samples = Vec::new();
    let start = Instant::now();
    while start.elapsed() < budget || samples.len() < 20 {
        let t = Instant::now();
        policy.act(&obs)?;
        samples.push(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok((
        percentile(&mut samples, 0.5),
        percentile(&mut samples, 0.99),
    ))
}

/// p50 of one SGD step (forward, MSE, backward, momentum update) at batch 100 × 10 humans, ms,
/// with tch autograd and (where the network has one) with its fused step, alternating.
fn sgd_step_ms(kind: NetKind, budget: Duration) -> Result<(f64, Option<f64>)> {
    let cfg = SimConfig::default();
    let model = ValueModel::new(&NetConfig::default_for(kind), 0)?;
    let mut opt = Optimizer::new(model.var_store(), OptimizerKind::Sgd, 1e-3, 0.9);
    let fused_model = ValueModel::new(&NetConfig::default_for(kind), 0)?;
    let mut fused_opt = Optimizer::new(fused_model.var_store(), OptimizerKind::Sgd, 1e-3, 0.9);
    let states: Vec<JointState> = (0..100)
        .map(|i| {
            let w = scenario::generate(ScenarioKind::Circle, &cfg, 10, case_seed(Phase::Train, i));
            let h: Vec<_> = w.humans.iter().map(|h| h.state.observable()).collect();
            JointState::new(&w.robot, &h)
        })
        .collect::<Result<_, _>>()?;
    let batch = JointState::to_batch(&states);
    let target = Tensor::zeros([100], (Kind::Float, tch::Device::Cpu));
    let has_fused = fused_model.net().mse_backward(&batch, &target).is_some();
    let (mut samples, mut fused) = (Vec::new(), Vec::new());
    let start = Instant::now();
    while start.elapsed() < budget || samples.len() < 20 {
        let t = Instant::now();
        opt.zero_grad();
        let loss = (model.net().forward(&batch) - &target)
            .square()
            .mean(Kind::Float);
        loss.backward();
        opt.step();
        samples.push(t.elapsed().as_secs_f64() * 1e3);
        if has_fused {
            let t = Instant::now();
            fused_opt.zero_grad();
            if let Some(step) = fused_model.net().mse_backward(&batch, &target) {
                step?;
            }
            fused_opt.step();
            fused.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    let fused = has_fused.then(|| percentile(&mut fused, 0.5));
    Ok((percentile(&mut samples, 0.5), fused))
}

/// A short real training run: (s per demonstration, s per RL episode, s per imitation epoch).
fn training_throughput() -> Result<(f64, f64, f64)> {
    let dir = std::env::temp_dir().join(format!("camrl-bench-{}", std::process::id()));
    let mut c = TrainConfig {
        name: "bench".into(),
        output_dir: dir.clone(),
        ..Default::default()
    };
    c.imitation.episodes = 200;
    c.imitation.epochs = 2;
    c.rl.episodes = 30;
    c.rl.validation_interval = 1_000_000;
    c.rl.validation_cases = 0;
    c.checkpoint_interval = 1_000_000;
    let opts = RunOptions {
        progress: false,
        stop_after: Some(0),
        ..Default::default()
    };
    let _ = train(&c, &opts)?;
    let rows = camrl::train::read_log(&dir.join("bench").join("log.csv"))?;
    let at = |e: usize| {
        rows.iter()
            .find(|r| r.phase == "il_epoch" && r.episode == e)
            .map(|r| r.elapsed_s)
    };
    let (e0, e1) = (at(0).unwrap_or(0.0), at(1).unwrap_or(0.0));
    let epoch_s = e1 - e0;
    let demos = (e0 - epoch_s).max(0.0) / 200.0;
    let t1 = Instant::now();
    let _ = train(
        &c,
        &RunOptions {
            progress: false,
            resume: true,
            ..Default::default()
        },
    )?;
    let rl_ep = t1.elapsed().as_secs_f64() / 30.0;
    let _ = std::fs::remove_dir_all(&dir);
    Ok((demos, rl_ep, epoch_s))
}

fn percentile(samples: &mut [f64], q: f64) -> f64 {
    samples.sort_by(|a, b| a.total_cmp(b));
    let i = ((samples.len() as f64 - 1.0) * q).round() as usize;
    samples[i.min(samples.len().saturating_sub(1))]
}
