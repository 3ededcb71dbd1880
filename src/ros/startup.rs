//! The start-up both node binaries share (`camrl_nav`, `camrl_crowd_sim`): arguments →
//! parameters → logger → runtime, one exit-code rule, one way to print the parameters.
//!
//! Owns: `ROS_DISTRO`'s default, the split of argv into the program's and the ROS arguments,
//! the program's own flags ([`NodeFlags`], clap: `--print-params`, `--print-param-table`,
//! `--help`, `--version`), the logger (`--log-level`; records also go to `/rosout` once a
//! node attaches, `super::rosout`), the start-up log of every parameter,
//! the tokio runtime, waiting for SIGINT/SIGTERM, and the [`Failure`] → exit status map.
//! Does not own any node: a node plugs in through [`NodeSetup`].
//!
//! How a binary starts ([`start`]):
//! 1. `ROS_DISTRO` defaults to `jazzy` (ros2-client puts it in its discovery data, DESIGN §7),
//!    before any thread exists;
//! 2. [`RosArgs::parse`] splits argv; bad `--ros-args` are a [`Failure::Config`];
//! 3. the logger is installed (`env_logger` at `info`, DDS crates at `warn`; `RUST_LOG`
//!    overrides; `--log-level [logger:=]LEVEL`);
//! 4. the program's arguments are parsed by clap ([`NodeFlags`]; a clap error exits with
//!    status 2, as any bad argument);
//! 5. `--print-param-table` prints the node's table (Markdown) and stops, before anything can
//!    fail; otherwise the node's [`NodeSetup::from_ros_args`] merges and validates its
//!    parameters (a [`Failure::Config`] naming the parameter and its source);
//! 6. `--print-params` prints them as a ROS parameter file and stops; otherwise every
//!    parameter is logged once with its source and the set-up is returned.
//!
//! Exit statuses ([`exit`]): 0 success (for `camrl_nav` also after a signal), 1 a failure at
//! run time, 2 invalid arguments, parameters or model, 130 interrupted (a run that did not
//! complete, `camrl_crowd_sim`).
//!
//! NOTE: this is start-up code of binaries, so its errors are `anyhow` errors printed with
//! `{:#}` (STYLE §6 "Errors"); the layers below keep their typed errors.

use std::process::ExitCode;

use clap::Parser;

use super::{describe_params, markdown_table, params_yaml};
use super::{NodeIdentity, ParamSet, ParamSpec, RosArgs};

/// Why a node binary ends badly, and so its exit status.
#[derive(Debug)]
pub enum Failure {
    /// Arguments, parameters, model or ROS environment: status 2.
    Config(anyhow::Error),
    /// Anything at run time: status 1.
    Runtime(anyhow::Error),
    /// Stopped by a signal before the run completed: status 130.
    Interrupted,
}

impl Failure {
    /// A [`Failure::Config`] of `e`.
    pub fn config<E: Into<anyhow::Error>>(e: E) -> Self {
        Failure::Config(e.into())
    }

    /// A [`Failure::Runtime`] of `e`.
    pub fn runtime<E: Into<anyhow::Error>>(e: E) -> Self {
        Failure::Runtime(e.into())
    }
}

/// A node as the start-up sequence sees it: its table, and its set-up from `--ros-args`.
pub trait NodeSetup: Sized {
    /// The node's default base name (also its logger name for `--log-level`).
    const NODE_NAME: &'static str;
    /// The node's parameter table.
    const PARAMS: &'static [ParamSpec];
    /// Why a set-up fails.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Identity, topics, merged parameters and validated configuration of `args`.
    fn from_ros_args(args: &RosArgs) -> Result<Self, Self::Error>;
    /// The node's namespace and name.
    fn identity(&self) -> &NodeIdentity;
    /// The merged parameters.
    fn params(&self) -> &ParamSet;
}

/// The flags every node binary takes before `--ros-args` (and nothing else: everything a
/// node is told goes through its parameters).
#[derive(Parser, Debug, Default)]
pub struct NodeFlags {
    /// Print the merged parameters as a ROS parameter file and exit (no DDS).
    #[arg(long)]
    pub print_params: bool,
    /// Print the parameter table (Markdown) and exit.
    #[arg(long)]
    pub print_param_table: bool,
}

/// What the help text says after the flags.
const ROS_ARGS_HELP: &str = "ROS arguments follow --ros-args: -r from:=to, -r __ns:=/ns, \
-r __node:=name, -p name:=value, --params-file FILE, --log-level [logger:=]LEVEL.";

/// Runs steps 1–6 of the module docs for node `S`; `about` is the help's first line.
/// `Ok(None)`: a `--print-*` flag was handled, exit with success.
pub fn start<S: NodeSetup>(about: &'static str) -> Result<Option<(RosArgs, S)>, Failure> {
    if std::env::var_os("ROS_DISTRO").is_none() {
        // Before any thread exists (set_var is not thread-safe).
        std::env::set_var("ROS_DISTRO", "jazzy");
    }
    let ros = RosArgs::parse(std::env::args()).map_err(Failure::config)?;
    init_logger(S::NODE_NAME, &ros.log_levels);
    let command = <NodeFlags as clap::CommandFactory>::command()
        .name(S::NODE_NAME)
        .about(about)
        .version(env!("CARGO_PKG_VERSION"))
        .after_help(format!(
            "{ROS_ARGS_HELP}\nParameters: {} --print-param-table.",
            S::NODE_NAME
        ));
    let matches = command.get_matches_from(&ros.program_args);
    let flags = <NodeFlags as clap::FromArgMatches>::from_arg_matches(&matches)
        .unwrap_or_else(|e| e.exit());
    if flags.print_param_table {
        let table = ParamSet::new(S::PARAMS).map_err(Failure::config)?;
        print!("{}", markdown_table(table.specs()));
        return Ok(None);
    }
    let setup = S::from_ros_args(&ros).map_err(Failure::config)?;
    let fqn = setup.identity().fully_qualified_name();
    if flags.print_params {
        print!("{}", params_yaml(setup.params(), &fqn));
        return Ok(None);
    }
    log::info!(
        "{} {fqn} parameters:\n{}",
        S::NODE_NAME,
        describe_params(setup.params())
    );
    Ok(Some((ros, setup)))
}

/// `env_logger` at `info` with the DDS crates at `warn` (`RUST_LOG` overrides);
/// `--log-level LEVEL` sets every logger, `--log-level NODE:=LEVEL` (or `camrl:=`) this
/// crate's, `rustdds:=` / `ros2_client:=` those crates'.
fn init_logger(node: &str, levels: &[String]) {
    let env = env_logger::Env::default().default_filter_or("info,rustdds=warn,ros2_client=warn");
    let mut builder = env_logger::Builder::from_env(env);
    for spec in levels {
        let (logger, level) = match spec.split_once(":=") {
            Some((logger, level)) => (Some(logger), level),
            None => (None, spec.as_str()),
        };
        let level = match level.to_ascii_lowercase().as_str() {
            "debug" => log::LevelFilter::Debug,
            "info" | "unset" => log::LevelFilter::Info,
            "warn" | "warning" => log::LevelFilter::Warn,
            "error" | "fatal" => log::LevelFilter::Error,
            other => {
                eprintln!("{node}: ignoring unknown --log-level {other:?}");
                continue;
            }
        };
        match logger {
            None => builder.filter_level(level),
            Some(l) if l == node || l == "camrl" => builder.filter_module("camrl", level),
            Some(module) => builder.filter_module(module, level),
        };
    }
    let logger = builder.build();
    let max = logger.filter();
    // Every record to the terminal; the program's own also to `/rosout` once a node attaches.
    if log::set_boxed_logger(Box::new(super::rosout::RosoutLogger::new(logger))).is_ok() {
        log::set_max_level(max);
    }
}

/// A multi-threaded tokio runtime with `workers` threads (timers and I/O enabled): the
/// spinner and subscription tasks run on it.
pub fn runtime(workers: usize) -> Result<tokio::runtime::Runtime, Failure> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(workers)
        .enable_all()
        .build()
        .map_err(|e| {
            Failure::runtime(anyhow::Error::new(e).context("cannot start the tokio runtime"))
        })
}

/// Waits for SIGINT or SIGTERM and names it; checks `alive` every second and fails when it
/// says the node's work stopped on its own. Call inside the runtime.
pub async fn wait_for_signal(alive: impl Fn() -> bool) -> Result<&'static str, Failure> {
    use tokio::signal::unix::{signal, SignalKind};
    let mut term = signal(SignalKind::terminate())
        .map_err(|e| Failure::runtime(anyhow::Error::new(e).context("cannot watch SIGTERM")))?;
    let mut check = tokio::time::interval(std::time::Duration::from_secs(1));
    loop {
        tokio::select! {
            r = tokio::signal::ctrl_c() => {
                r.map_err(|e| Failure::runtime(anyhow::Error::new(e).context("cannot watch SIGINT")))?;
                return Ok("SIGINT");
            }
            _ = term.recv() => return Ok("SIGTERM"),
            _ = check.tick() => {
                if !alive() {
                    return Err(Failure::runtime(anyhow::anyhow!("the node stopped unexpectedly")));
                }
            }
        }
    }
}

/// The exit status of a binary's run, after printing its failure (see the module docs).
pub fn exit(node: &str, result: Result<(), Failure>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Config(e)) => {
            eprintln!("{node}: error: {e:#}\n(see {node} --help)");
            ExitCode::from(2)
        }
        Err(Failure::Runtime(e)) => {
            log::error!("{e:#}");
            eprintln!("{node}: error: {e:#}");
            ExitCode::from(1)
        }
        Err(Failure::Interrupted) => {
            eprintln!("{node}: interrupted");
            ExitCode::from(130)
        }
    }
}
