//! `camrl sim`: one episode, its outcome, and optionally a trajectory plot.

use crate::common::EpisodeArgs;
use anyhow::{Context, Result};
use camrl::eval::plot_trajectory;
use camrl::sim::run_episode;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `camrl sim`.
#[derive(Args, Debug)]
pub struct SimArgs {
    #[command(flatten)]
    episode: EpisodeArgs,
    /// Write the trajectories to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write the positions of every agent at every step to this CSV file.
    #[arg(long)]
    csv: Option<PathBuf>,
}

/// Runs `camrl sim`.
pub fn run(a: SimArgs) -> Result<()> {
    let mut ep = a.episode.start()?;
    let seed = ep.seed;
    let (rec, traj) = run_episode(
        &mut ep.world,
        &ep.cfg,
        ep.policy.as_mut(),
        a.episode.case.case,
        seed,
        a.plot.is_some() || a.csv.is_some(),
    )?;
    println!(
        "seed {seed}: {} after {:.2} s, path {:.2} m, min separation {:.3} m, discounted return {:.3}",
        rec.outcome, rec.time, rec.path_length, rec.min_separation, rec.discounted_return
    );
    if let (Some(path), Some(traj)) = (&a.csv, &traj) {
        let file = std::fs::File::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut w = std::io::BufWriter::new(file);
        traj.write_csv(&mut w)
            .and_then(|()| std::io::Write::flush(&mut w))
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("trajectory written to {}", path.display());
    }
    if let (Some(path), Some(traj)) = (a.plot, traj) {
        let title = format!(
            "{} — {} crossing, {} humans, seed {seed}: {} in {:.2} s",
            a.episode.policy.display_name(),
            a.episode.world.scenario,
            a.episode.world.humans,
            rec.outcome,
            rec.time
        );
        plot_trajectory(&traj, &title, &path, 4)?;
        println!("trajectory plot written to {}", path.display());
    }
    Ok(())
}
