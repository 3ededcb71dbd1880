//! `camrl_crowd_sim`: the simulated crowd and robot base of the closed loop (DESIGN §6).
//!
//! ```text
//! camrl_crowd_sim [--ros-args -p episodes:=20 -p humans:=5 --params-file params/camrl_crowd_sim.yaml
//!                  -r __ns:=/robot1 --log-level debug]
//! ```
//!
//! This file parses the arguments, installs the logger and the Ctrl-C handler, builds the DDS
//! context (loopback unless `ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`), records a bag when
//! `record_bag` is set, runs [`camrl::ros::nodes::sim_node::run_crowd_sim`], prints the
//! metrics table and writes the report and plot. Exit codes: 0 all episodes ran, 1 error
//! (e.g. the navigator died), 2 bad arguments or parameters, 130 interrupted.

use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{bail, Context as _, Result};
use camrl::bag::{BagWriter, TopicHandle, WriterOptions};
use camrl::eval::{metrics_table, plot_trajectory};
use camrl::ros::msgs::geometry_msgs::{Twist, TwistStamped};
use camrl::ros::msgs::std_msgs::Header;
use camrl::ros::nodes::sim_node::{
    run_crowd_sim, ReceivedCommand, SimNodeError, SimNodeSetup, SimRecorder, SimStateMessages,
    SimTopics, StringMsg,
};
use camrl::ros::sim_params::{CrowdSimConfig, SIM_PARAMS};
use camrl::ros::{markdown_table, qos, DdsConfig, ParamSet, RosArgs};

const USAGE: &str = "usage: camrl_crowd_sim [--print-param-table] [--ros-args -p name:=value \
--params-file FILE -r from:=to -r __ns:=/ns --log-level LEVEL]\n\
parameters: docs/closed_loop.md, params/camrl_crowd_sim.yaml";

/// Why the run ended badly, for the exit code.
enum Failure {
    Usage(anyhow::Error),
    Run(anyhow::Error),
    Interrupted,
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Usage(e)) => {
            eprintln!("camrl_crowd_sim: {e:#}\n{USAGE}");
            ExitCode::from(2)
        }
        Err(Failure::Run(e)) => {
            eprintln!("camrl_crowd_sim: error: {e:#}");
            ExitCode::from(1)
        }
        Err(Failure::Interrupted) => {
            eprintln!("camrl_crowd_sim: interrupted");
            ExitCode::from(130)
        }
    }
}

fn init_logger(levels: &[String]) {
    // The DDS stack is chatty at `info`; `--log-level debug` sets the default level,
    // `--log-level name:=debug` one module (`camrl_crowd_sim` means this crate).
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
                eprintln!("camrl_crowd_sim: ignoring unknown --log-level {other:?}");
                continue;
            }
        };
        match logger {
            None => builder.filter_level(level),
            Some("camrl_crowd_sim") | Some("camrl") => builder.filter_module("camrl", level),
            Some(module) => builder.filter_module(module, level),
        };
    }
    builder.init();
}

fn run() -> Result<(), Failure> {
    if std::env::var_os("ROS_DISTRO").is_none() {
        // ros2-client's discovery data carries the distro (DESIGN §7).
        std::env::set_var("ROS_DISTRO", "jazzy");
    }
    let args = RosArgs::parse(std::env::args()).map_err(|e| Failure::Usage(e.into()))?;
    init_logger(&args.log_levels);
    if args.program_args.len() > 1 {
        let extra = args.program_args[1..].join(" ");
        if extra == "--help" || extra == "-h" {
            println!("{USAGE}");
            return Ok(());
        }
        if extra == "--print-param-table" {
            let params = ParamSet::new(SIM_PARAMS).map_err(|e| Failure::Usage(e.into()))?;
            print!("{}", markdown_table(params.specs()));
            return Ok(());
        }
        return Err(Failure::Usage(anyhow::anyhow!(
            "unexpected arguments: {extra}"
        )));
    }
    let setup = SimNodeSetup::from_ros_args(&args).map_err(|e| Failure::Usage(e.into()))?;
    let table: Vec<String> = setup
        .params
        .iter()
        .map(|(n, v)| format!("{n}={v}"))
        .collect();
    log::info!("parameters: {}", table.join(", "));
    let config = &setup.config;
    let dds = DdsConfig::from_env()
        .context("reading the ROS environment")
        .map_err(Failure::Usage)?;

    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    if let Err(e) = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed)) {
        log::warn!("no Ctrl-C handler: {e}");
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .context("starting the async runtime")
        .map_err(Failure::Run)?;
    let context = dds.context().context("DDS set-up").map_err(Failure::Run)?;
    let mut recorder = match &config.record_bag {
        Some(dir) => Some(
            BagRecorder::create(dir, &setup.topics, config)
                .with_context(|| format!("creating bag {}", dir.display()))
                .map_err(Failure::Run)?,
        ),
        None => None,
    };
    let result = run_crowd_sim(
        &context,
        &setup,
        runtime.handle(),
        recorder
            .as_mut()
            .map(|r| r as &mut (dyn SimRecorder + Send)),
        &stop,
    );
    drop(context);
    // The bag is finished even after a failure: what was recorded stays readable.
    if let Some(r) = recorder {
        let dir = r.writer.dir().to_path_buf();
        r.writer
            .finish()
            .with_context(|| format!("finishing bag {}", dir.display()))
            .map_err(Failure::Run)?;
        eprintln!("bag written to {}", dir.display());
    }
    let run = match result {
        Ok(run) => run,
        Err(SimNodeError::Interrupted) => return Err(Failure::Interrupted),
        Err(e) => return Err(Failure::Run(e.into())),
    };
    print!("{}", metrics_table(&[&run.report]));
    if let Some(path) = &config.results_json {
        run.report
            .write_json(path)
            .with_context(|| format!("writing {}", path.display()))
            .map_err(Failure::Run)?;
        eprintln!("report written to {}", path.display());
    }
    if let (Some(path), Some(traj)) = (&config.trajectory_png, &run.first_trajectory) {
        plot(path, traj, config, &run.report).map_err(Failure::Run)?;
    }
    Ok(())
}

fn plot(
    path: &Path,
    traj: &camrl::sim::Trajectory,
    config: &CrowdSimConfig,
    report: &camrl::eval::EvalReport,
) -> Result<()> {
    let Some(first) = report.episodes.first() else {
        bail!("no episode to plot");
    };
    let title = format!(
        "{} over DDS — {} crossing, {} humans, seed {}: {} in {:.2} s",
        config.report_policy,
        config.scenario,
        config.n_humans,
        first.seed,
        first.outcome,
        first.time
    );
    plot_trajectory(traj, &title, path, 4)?;
    eprintln!("trajectory plot written to {}", path.display());
    Ok(())
}

/// Records the node's traffic into a rosbag2 MCAP bag ([`SimRecorder`] over [`BagWriter`]).
struct BagRecorder {
    writer: BagWriter,
    clock: TopicHandle,
    goal: TopicHandle,
    humans: TopicHandle,
    odom: TopicHandle,
    tf: TopicHandle,
    cmd_vel: TopicHandle,
    episode: TopicHandle,
    stamped: bool,
    base_frame: String,
}

impl BagRecorder {
    fn create(dir: &Path, topics: &SimTopics, config: &CrowdSimConfig) -> Result<Self> {
        use camrl::ros::msgs::{
            camrl_msgs::TrackedHumanArray, geometry_msgs::PoseStamped, nav_msgs::Odometry,
            rosgraph_msgs::Clock, tf2_msgs::TFMessage,
        };
        let mut writer = BagWriter::create(dir, &WriterOptions::default())?;
        let clock = writer.add_topic::<Clock>(topics.clock.as_str(), &qos::CLOCK)?;
        let goal = writer.add_topic::<PoseStamped>(topics.goal.as_str(), &qos::RELIABLE)?;
        let humans =
            writer.add_topic::<TrackedHumanArray>(topics.humans.as_str(), &qos::SENSOR_DATA)?;
        let odom = writer.add_topic::<Odometry>(topics.odom.as_str(), &qos::SENSOR_DATA)?;
        let tf = writer.add_topic::<TFMessage>(topics.tf.as_str(), &qos::TF)?;
        let cmd_vel = if config.stamped_cmd_vel {
            writer.add_topic::<TwistStamped>(topics.cmd_vel.as_str(), &qos::COMMAND)?
        } else {
            writer.add_topic::<Twist>(topics.cmd_vel.as_str(), &qos::COMMAND)?
        };
        let episode = writer.add_topic::<StringMsg>(topics.episode.as_str(), &qos::RELIABLE)?;
        writer.set_custom_data("camrl.scenario", config.scenario.to_string());
        writer.set_custom_data("camrl.preset", config.sim.preset.to_string());
        writer.set_custom_data("camrl.humans", config.n_humans.to_string());
        writer.set_custom_data("camrl.first_case", config.first_case.to_string());
        Ok(BagRecorder {
            writer,
            clock,
            goal,
            humans,
            odom,
            tf,
            cmd_vel,
            episode,
            stamped: config.stamped_cmd_vel,
            base_frame: config.base_frame.clone(),
        })
    }
}

impl SimRecorder for BagRecorder {
    fn state(&mut self, t: u64, m: &SimStateMessages) -> Result<(), String> {
        let w = &mut self.writer;
        w.write(self.clock, t, &m.clock)
            .and_then(|()| w.write(self.goal, t, &m.goal))
            .and_then(|()| w.write(self.humans, t, &m.humans))
            .and_then(|()| w.write(self.odom, t, &m.odom))
            .and_then(|()| w.write(self.tf, t, &m.tf))
            .map_err(|e| e.to_string())
    }

    fn command(&mut self, t: u64, cmd: &ReceivedCommand) -> Result<(), String> {
        let result = match (self.stamped, cmd.stamp) {
            (true, Some(stamp)) => {
                let msg = TwistStamped {
                    header: Header::new(stamp, self.base_frame.clone()),
                    twist: cmd.twist,
                };
                self.writer.write(self.cmd_vel, t, &msg)
            }
            _ => self.writer.write(self.cmd_vel, t, &cmd.twist),
        };
        result.map_err(|e| e.to_string())
    }

    fn episode(&mut self, t: u64, msg: &StringMsg) -> Result<(), String> {
        self.writer
            .write(self.episode, t, msg)
            .map_err(|e| e.to_string())
    }
}
