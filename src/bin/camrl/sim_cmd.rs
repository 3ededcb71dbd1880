//! `camrl sim`: one episode, its outcome, and optionally a trajectory plot.

use crate::common::{PolicyArgs, WorldArgs};
use crate::eval_cmd::parse_phase;
use anyhow::Result;
use camrl::eval::plot_trajectory;
use camrl::sim::{case_seed, run_episode, scenario, Phase};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `camrl sim`.
#[derive(Args, Debug)]
pub struct SimArgs {
    #[command(flatten)]
    world: WorldArgs,
    #[command(flatten)]
    policy: PolicyArgs,
    /// Scenario seed (overrides `--case`).
    #[arg(long)]
    seed: Option<u64>,
    /// Case index within `--phase` (seed 1000 + i for test cases).
    #[arg(long, default_value_t = 0)]
    case: usize,
    /// Case set of `--case`.
    #[arg(long, default_value = "test", value_parser = parse_phase)]
    phase: Phase,
    /// Write the trajectories to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
}

/// Runs `camrl sim`.
pub fn run(a: SimArgs) -> Result<()> {
    let cfg = a.world.sim_config();
    let seed = a.seed.unwrap_or_else(|| case_seed(a.phase, a.case));
    let mut world = scenario::generate(a.world.scenario, &cfg, a.world.humans, seed);
    let mut policy = a.policy.build(&cfg)?;
    let (rec, traj) = run_episode(
        &mut world,
        &cfg,
        policy.as_mut(),
        a.case,
        seed,
        a.plot.is_some(),
    )?;
    println!(
        "seed {seed}: {} after {:.2} s, path {:.2} m, min separation {:.3} m, discounted return {:.3}",
        rec.outcome, rec.time, rec.path_length, rec.min_separation, rec.discounted_return
    );
    if let (Some(path), Some(traj)) = (a.plot, traj) {
        let title = format!(
            "{} — {} crossing, {} humans, seed {seed}: {} in {:.2} s",
            a.policy.display_name(),
            a.world.scenario,
            a.world.humans,
            rec.outcome,
            rec.time
        );
        plot_trajectory(&traj, &title, &path, 4)?;
        println!("trajectory plot written to {}", path.display());
    }
    Ok(())
}
