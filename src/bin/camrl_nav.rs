//! `camrl_nav`: the CAM-RL crowd navigation node (ROS 2 Jazzy, `ros2-client` on RustDDS).
//!
//! ```text
//! camrl_nav [--print-params] [--print-param-table] --ros-args
//!     [-r __ns:=/robot1] [-r cmd_vel:=/base/cmd_vel] [-p max_speed:=0.8]
//!     [--params-file params/camrl_nav.yaml] [--log-level debug]
//! ```
//!
//! 1. `--ros-args` are split off and parsed (`camrl::ros::RosArgs`); the parameters are
//!    merged and validated into the node's configuration — any error exits with status 2
//!    and a message naming the parameter and where its value came from;
//! 2. the full configuration is logged once; the policy is built (model file or ORCA);
//! 3. the node runs on a loopback-only DDS participant unless
//!    `ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET` (`ROS_DOMAIN_ID` honoured) until SIGINT or
//!    SIGTERM, then shuts down cleanly (node dropped, spinner awaited, context dropped).
//!
//! Exit status: 0 after a signal, 2 for invalid arguments, parameters or model, 1 for
//! failures at run time.

use std::process::ExitCode;

use anyhow::{Context as _, Result};
use camrl::ros::nav_params::{describe_params, params_yaml, NAV_PARAMS};
use camrl::ros::nodes::nav_node::{build_policy, NavNode, NavNodeSetup, NODE_NAME};
use camrl::ros::{markdown_table, DdsConfig, RosArgs};
use clap::Parser;

/// The CAM-RL crowd navigation node: tracked humans + odometry + goal → cmd_vel.
#[derive(Parser, Debug)]
#[command(
    name = "camrl_nav",
    version,
    after_help = "ROS arguments follow --ros-args: -r from:=to, -r __ns:=/ns, -r __node:=name, \
                  -p name:=value, --params-file FILE, --log-level [logger:=]LEVEL.\n\
                  Parameters: camrl_nav --print-param-table (docs/ros.md)."
)]
struct Cli {
    /// Print the merged parameters as a ROS parameter file and exit (no DDS).
    #[arg(long)]
    print_params: bool,
    /// Print the parameter table (Markdown) and exit.
    #[arg(long)]
    print_param_table: bool,
}

/// A failure and the exit status it maps to.
enum Failure {
    /// Arguments, parameters, model: status 2.
    Config(anyhow::Error),
    /// Anything at run time: status 1.
    Runtime(anyhow::Error),
}

fn config<E: Into<anyhow::Error>>(e: E) -> Failure {
    Failure::Config(e.into())
}

fn runtime<E: Into<anyhow::Error>>(e: E) -> Failure {
    Failure::Runtime(e.into())
}

fn main() -> ExitCode {
    // ros2-client reads it (DESIGN §7); before any thread exists.
    if std::env::var_os("ROS_DISTRO").is_none() {
        std::env::set_var("ROS_DISTRO", "jazzy");
    }
    let ros = match RosArgs::parse(std::env::args()) {
        Ok(ros) => ros,
        Err(e) => {
            eprintln!("camrl_nav: error: {e}");
            return ExitCode::from(2);
        }
    };
    init_logger(&ros.log_levels);
    let cli = Cli::parse_from(&ros.program_args);
    match run(&cli, &ros) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Config(e)) => {
            eprintln!("camrl_nav: error: {e:#}");
            ExitCode::from(2)
        }
        Err(Failure::Runtime(e)) => {
            log::error!("{e:#}");
            eprintln!("camrl_nav: error: {e:#}");
            ExitCode::from(1)
        }
    }
}

/// `env_logger` at `info` (RUST_LOG overrides); `--log-level LEVEL` sets every logger,
/// `--log-level camrl_nav:=LEVEL` (or `camrl:=`) this crate's, `rustdds:=`/`ros2_client:=`
/// those crates'.
fn init_logger(levels: &[String]) {
    let env = env_logger::Env::default().default_filter_or("info,rustdds=warn,ros2_client=warn");
    let mut builder = env_logger::Builder::from_env(env);
    for spec in levels {
        let (logger, level) = match spec.split_once(":=") {
            Some((logger, level)) => (Some(logger), level),
            None => (None, spec.as_str()),
        };
        let level = match level.to_ascii_lowercase().as_str() {
            "debug" => log::LevelFilter::Debug,
            "info" => log::LevelFilter::Info,
            "warn" | "warning" => log::LevelFilter::Warn,
            "error" | "fatal" => log::LevelFilter::Error,
            "unset" => log::LevelFilter::Info,
            other => {
                eprintln!("camrl_nav: ignoring unknown --log-level {other:?}");
                continue;
            }
        };
        match logger {
            None => builder.filter_level(level),
            Some(NODE_NAME) | Some("camrl") => builder.filter_module("camrl", level),
            Some(module) => builder.filter_module(module, level),
        };
    }
    builder.init();
}

fn run(cli: &Cli, ros: &RosArgs) -> Result<(), Failure> {
    if cli.print_param_table {
        print!("{}", markdown_table(NAV_PARAMS));
        return Ok(());
    }
    let setup = NavNodeSetup::from_ros_args(ros).map_err(config)?;
    let fqn = setup.identity.fully_qualified_name();
    if cli.print_params {
        print!("{}", params_yaml(&setup.params, &fqn));
        return Ok(());
    }
    log::info!(
        "camrl_nav {fqn} parameters:\n{}",
        describe_params(&setup.params)
    );
    log::info!("camrl_nav {fqn} configuration: {:?}", setup.config);
    // Small batches: libtorch's intra-op threads cost more than they bring (policy docs).
    tch::set_num_threads(1);
    let policy = build_policy(&setup.config.policy, &setup.config.nav).map_err(config)?;
    let dds = DdsConfig::from_env().map_err(config)?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the tokio runtime")
        .map_err(runtime)?;
    rt.block_on(async move {
        let context = dds.context().map_err(runtime)?;
        let node = NavNode::start_with_policy(&context, setup, policy).map_err(runtime)?;
        let why = wait_for_stop(&node).await.map_err(runtime)?;
        log::info!("camrl_nav: {why}, shutting down");
        node.shutdown().await;
        drop(context);
        Ok(())
    })
}

/// Waits for SIGINT or SIGTERM (or a dead control thread, an error).
async fn wait_for_stop(node: &NavNode) -> Result<&'static str> {
    use tokio::signal::unix::{signal, SignalKind};
    let mut term = signal(SignalKind::terminate()).context("cannot watch SIGTERM")?;
    let mut check = tokio::time::interval(std::time::Duration::from_secs(1));
    loop {
        tokio::select! {
            r = tokio::signal::ctrl_c() => {
                r.context("cannot watch SIGINT")?;
                return Ok("SIGINT");
            }
            _ = term.recv() => return Ok("SIGTERM"),
            _ = check.tick() => {
                if !node.is_running() {
                    anyhow::bail!("the control thread stopped unexpectedly");
                }
            }
        }
    }
}
