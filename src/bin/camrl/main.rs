//! The `camrl` command line: simulate, evaluate, train, compare, plot and benchmark.
//!
//! Each subcommand lives in its own file; this one only parses arguments, installs the logger
//! and maps errors to exit codes (`{:#}` prints the whole chain).

mod bench;
mod common;
mod eval_cmd;
mod plot_cmd;
mod sim_cmd;
mod train_cmd;

use clap::{Parser, Subcommand};

/// CAM-RL crowd navigation: simulator, training, evaluation.
#[derive(Parser, Debug)]
#[command(name = "camrl", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Evaluate a policy on a fixed case set and print the metrics table.
    Eval(eval_cmd::EvalArgs),
    /// Run one episode and optionally plot its trajectories.
    Sim(sim_cmd::SimArgs),
    /// Train a value network (imitation of ORCA, then TD learning).
    Train(train_cmd::TrainArgs),
    /// Draw the learning curves of a training run.
    Plot(plot_cmd::PlotArgs),
    /// Measure the simulator (and, where built, the policy) throughput.
    Bench(bench::BenchArgs),
}

fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("info")).init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eval(a) => eval_cmd::run(a),
        Command::Sim(a) => sim_cmd::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Train(a) => train_cmd::run(a),
        Command::Plot(a) => plot_cmd::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}
