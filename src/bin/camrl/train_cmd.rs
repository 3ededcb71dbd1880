//! `camrl train`: imitation then TD learning per a YAML config, with checkpoints and resume.

use anyhow::{Context, Result};
use camrl::train::{train, RunOptions, TrainConfig};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `camrl train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Training configuration (YAML; keys left out take the paper's defaults).
    #[arg(long)]
    config: PathBuf,
    /// Continue from the run's checkpoint.
    #[arg(long)]
    resume: bool,
    /// Stop after this many RL episodes in total (checkpointed; resume later).
    #[arg(long)]
    stop_after: Option<usize>,
    /// Override the config's output directory.
    #[arg(long)]
    output_dir: Option<PathBuf>,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

/// Runs `camrl train`.
pub fn run(a: TrainArgs) -> Result<()> {
    // One libtorch thread per worker: the trainer runs its own threads (sampler ∥ learner).
    tch::set_num_threads(1);
    let mut cfg = TrainConfig::from_yaml_file(&a.config)?;
    if let Some(dir) = a.output_dir {
        cfg.output_dir = dir;
    }
    let opts = RunOptions {
        resume: a.resume,
        stop_after: a.stop_after,
        progress: !a.quiet,
        git_commit: git_commit(),
    };
    let s = train(&cfg, &opts).with_context(|| format!("training with {}", a.config.display()))?;
    if let Some(d) = &s.demos {
        println!(
            "demonstrations: {} episodes, {} kept, {} transitions",
            d.episodes, d.kept, d.transitions
        );
    }
    if let Some((first, last)) = s.imitation_loss {
        println!("imitation loss: {first:.5} (first epoch) -> {last:.5} (last epoch)");
    }
    println!("RL episodes done: {}", s.rl_episodes_done);
    if let Some(m) = &s.last_validation {
        println!(
            "last validation: SR {:.2} CR {:.2} TO {:.2}",
            m.success_rate, m.collision_rate, m.timeout_rate
        );
    }
    println!("model: {}", s.model_path.display());
    if let Some(b) = &s.best_model_path {
        println!("best validation model: {}", b.display());
    }
    println!("log: {}", s.run_dir.join("log.csv").display());
    Ok(())
}

/// The current commit, when run inside the repository (empty otherwise), with `-dirty` when
/// tracked source files differ from it (the model then came from code no commit holds).
fn git_commit() -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let Some(head) = git(&["rev-parse", "HEAD"]) else {
        return String::new();
    };
    let dirty = git(&[
        "status",
        "--porcelain",
        "--untracked-files=no",
        "--",
        "src",
        "Cargo.toml",
        "Cargo.lock",
    ])
    .is_some_and(|s| !s.is_empty());
    if dirty {
        format!("{head}-dirty")
    } else {
        head
    }
}
