//! The `camrl` command line: simulate, evaluate, train, compare, plot, benchmark and load-test.
//!
//! Each subcommand lives in its own file; this one only parses arguments, installs the logger
//! and maps errors to exit codes (`{:#}` prints the whole chain).

mod bench;
mod common;
mod compare_cmd;
mod eval_cmd;
#[cfg(feature = "ros")]
mod load_cmd;
mod plot_cmd;
#[cfg(feature = "ros")]
mod replay_cmd;
mod reproduce_cmd;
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
    /// Compare evaluation reports: metrics table and Wilcoxon signed-rank tests of the first against each other.
    Compare(compare_cmd::CompareArgs),
    /// Run the paper's evaluation matrix (Tables 3-5, Fig. 5) with the trained models of a folder.
    Reproduce(reproduce_cmd::ReproduceArgs),
    /// Measure the simulator (and, where built, the policy) throughput.
    Bench(bench::BenchArgs),
    /// Record one simulated episode as a rosbag2 (MCAP) bag, as camrl_crowd_sim publishes it.
    #[cfg(feature = "ros")]
    RecordSim(replay_cmd::RecordSimArgs),
    /// Replay a bag through the navigation core with a policy and compare with its cmd_vel.
    #[cfg(feature = "ros")]
    Replay(replay_cmd::ReplayArgs),
    /// Drive a camrl_nav process with humans messages at a rate and crowd size (loopback DDS):
    /// achieved control period, memory, drops.
    #[cfg(feature = "ros")]
    Load(load_cmd::LoadArgs),
}

/// A closed pipe (`camrl eval … | head`) ends the process quietly, as it does other Unix
/// tools: Rust's runtime ignores SIGPIPE, and `println!` then panics on the failed write.
#[cfg(unix)]
fn default_sigpipe() {
    // SAFETY: sets the default disposition of one signal, before any other thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() {
    #[cfg(unix)]
    default_sigpipe();
    env_logger::Builder::from_env(
        env_logger::Env::default().default_filter_or("info,rustdds=warn,ros2_client=warn"),
    )
    .init();
    let cli = Cli::parse();
    // Parallelism is ours (one episode or one learner per core); libtorch's own intra-op
    // threads would oversubscribe the cores and spin.
    tch::set_num_threads(1);
    let result = match cli.command {
        Command::Eval(a) => eval_cmd::run(a),
        Command::Sim(a) => sim_cmd::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Train(a) => train_cmd::run(a),
        Command::Plot(a) => plot_cmd::run(a),
        #[cfg(feature = "ros")]
        Command::RecordSim(a) => replay_cmd::run_record(a),
        #[cfg(feature = "ros")]
        Command::Replay(a) => replay_cmd::run_replay(a),
        #[cfg(feature = "ros")]
        Command::Load(a) => load_cmd::run(a),
        Command::Compare(a) => compare_cmd::run(a),
        Command::Reproduce(a) => reproduce_cmd::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}
