//! `camrl bench`: throughput figures as a table (criterion benches in `benches/` go deeper).
//!
//! Simulator: steps per second on one core, paper preset, circle crossing, ORCA robot,
//! episodes regenerated from test seeds as they end (so the mix of states is realistic).

use anyhow::Result;
use camrl::sim::{case_seed, scenario, Observation, OrcaRobot, Phase, RobotPolicy, ScenarioKind, SimConfig, Simulator};
use clap::Args;
use std::time::{Duration, Instant};

/// Arguments of `camrl bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Seconds to measure each configuration.
    #[arg(long, default_value_t = 3.0)]
    seconds: f64,
    /// Human counts to measure.
    #[arg(long, value_delimiter = ',', default_value = "5,10")]
    humans: Vec<usize>,
}

/// Runs `camrl bench`.
pub fn run(a: BenchArgs) -> Result<()> {
    println!("| what | humans | steps/s (one core) | µs/step |");
    println!("|---|---|---|---|");
    for &n in &a.humans {
        let rate = sim_steps_per_second(n, Duration::from_secs_f64(a.seconds))?;
        println!("| sim step, paper preset, ORCA robot | {n} | {rate:.0} | {:.2} |", 1e6 / rate);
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
            let obs = Observation { robot: &world.robot, humans: &humans, time: world.time, time_step: cfg.time_step };
            let action = robot.act(&obs)?;
            let r = sim.step(&mut world, &cfg, action)?;
            steps += 1;
            if r.event.outcome().is_some() {
                case += 1;
                world = scenario::generate(ScenarioKind::Circle, &cfg, n, case_seed(Phase::Test, case % 500));
            }
        }
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}
