//! `camrl_crowd_sim`: the simulated crowd and robot base of the closed loop (DESIGN §6).
//!
//! ```text
//! camrl_crowd_sim [--print-params] [--print-param-table] [--ros-args -p episodes:=20
//!     -p humans:=5 --params-file params/camrl_crowd_sim.yaml -r __ns:=/robot1 --log-level debug]
//! ```
//!
//! [`startup::start`] parses the arguments and parameters and installs the logger; this file
//! installs the SIGINT and SIGTERM handler, builds the DDS context (loopback unless
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`), runs the episodes
//! ([`camrl::nodes::crowd_sim::run_session`], which records a bag when `record_bag` is set),
//! prints the metrics table and writes the report and plot. Exit codes: 0 all episodes ran,
//! 1 error (e.g. the navigator died), 2 bad arguments or parameters, 130 interrupted (SIGINT or
//! SIGTERM: the episode in progress ends, a bag being recorded is finished).

use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use camrl::eval::metrics_table;
use camrl::nodes::crowd_sim::{run_session, write_results, SimNodeError, SimNodeSetup, NODE_NAME};
use camrl::ros::startup::{self, Failure};
use camrl::ros::DdsConfig;

fn main() -> ExitCode {
    startup::exit(NODE_NAME, run())
}

fn run() -> Result<(), Failure> {
    let about = "The simulated crowd and robot base of the closed loop (parameters: \
                 docs/closed_loop.md, params/camrl_crowd_sim.yaml).";
    let Some((_, setup)) = startup::start::<SimNodeSetup>(about)? else {
        return Ok(());
    };
    let dds = DdsConfig::from_env().map_err(Failure::config)?;
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    if let Err(e) = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed)) {
        log::warn!("no Ctrl-C handler: {e}");
    }
    let runtime = startup::runtime(1)?;
    let context = dds.context().map_err(Failure::runtime)?;
    let result = run_session(&context, &setup, runtime.handle(), &stop);
    drop(context);
    let run = match result {
        Ok(run) => run,
        Err(SimNodeError::Interrupted) => return Err(Failure::Interrupted),
        Err(e) => return Err(Failure::runtime(e)),
    };
    print!("{}", metrics_table(&[&run.report]));
    write_results(&run, &setup.config).map_err(Failure::runtime)
}
