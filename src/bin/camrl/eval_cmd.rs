//! `camrl eval`: a policy on a fixed case set → metrics table on stdout, JSON on disk.

use crate::common::{PolicyArgs, WorldArgs};
use anyhow::{Context, Result};
use camrl::eval::{evaluate, metrics_table, parse_phase, EvalError, EvalSpec};
use camrl::sim::Phase;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `camrl eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    #[command(flatten)]
    world: WorldArgs,
    #[command(flatten)]
    policy: PolicyArgs,
    /// Number of cases (the paper uses 500).
    #[arg(long, default_value_t = 500)]
    cases: usize,
    /// Index of the first case.
    #[arg(long, default_value_t = 0)]
    first_case: usize,
    /// Case set: `test` (seeds 1000 + i) or `val` (seeds i).
    #[arg(long, default_value = "test", value_parser = parse_phase)]
    phase: Phase,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Where to write the JSON report (default: runs/eval/<policy>_<scenario>_<n>h_<preset>.json).
    #[arg(long)]
    json: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs `camrl eval`.
pub fn run(a: EvalArgs) -> Result<()> {
    let sim = a.world.sim_config();
    let spec = EvalSpec {
        sim: sim.clone(),
        scenario: a.world.scenario,
        n_humans: a.world.humans,
        phase: a.phase,
        first_case: a.first_case,
        cases: a.cases,
    };
    let name = a.policy.display_name();
    // The files are read once; fail early, on the main thread, with the real error.
    let policy = a.policy.prepare(&sim)?;
    policy.build()?;
    let factory = || {
        policy
            .build()
            .map_err(|e| EvalError::Policy(format!("{e:#}")))
    };
    let report = evaluate(&spec, &name, &factory, a.threads, !a.quiet)?;
    print!("{}", metrics_table(&[&report]));
    let path = a.json.unwrap_or_else(|| {
        PathBuf::from(format!(
            "runs/eval/{name}_{}_{}h_{}.json",
            a.world.scenario, a.world.humans, a.world.preset
        ))
    });
    report
        .write_json(&path)
        .with_context(|| format!("writing {}", path.display()))?;
    eprintln!("report written to {}", path.display());
    Ok(())
}
