//! One whole run of `camrl_crowd_sim` as its binary makes it: the node recorded into a bag
//! when `record_bag` is set, then the report and the first trajectory's plot written where
//! the parameters say.
//!
//! 1. [`run_session`]: a [`BagRecorder`] is created on the node's [`SimTopics`] (when asked),
//!    [`run_crowd_sim`] runs, and the bag is finished even after a failure, so that what was
//!    recorded stays readable;
//! 2. [`write_results`]: `results_json` gets the [`crate::eval::EvalReport`], `trajectory_png`
//!    the first episode's trajectory with a title naming case, outcome and time.

use std::sync::atomic::AtomicBool;

use ros2_client::Context;

use super::node::{run_crowd_sim, SimNodeError, SimNodeSetup, SimRecorder, SimRun};
use super::params::CrowdSimConfig;
use super::recording::BagRecorder;
use crate::eval::{plot_trajectory, EvalError};

/// Runs the node of `setup` (see [`run_crowd_sim`]), recording it into `record_bag` when
/// set; the bag is finished whatever the run's outcome.
pub fn run_session(
    context: &Context,
    setup: &SimNodeSetup,
    runtime: &tokio::runtime::Handle,
    stop: &AtomicBool,
) -> Result<SimRun, SimNodeError> {
    let bag_error = |e: crate::bag::BagError| SimNodeError::Record(e.to_string());
    let mut recorder = match &setup.config.record_bag {
        Some(dir) => {
            Some(BagRecorder::create(dir, &setup.topics, &setup.config).map_err(bag_error)?)
        }
        None => None,
    };
    let result = run_crowd_sim(
        context,
        setup,
        runtime,
        recorder
            .as_mut()
            .map(|r| r as &mut (dyn SimRecorder + Send)),
        stop,
    );
    if let Some(r) = recorder {
        let dir = r.dir().to_path_buf();
        r.finish().map_err(bag_error)?;
        log::info!("bag written to {}", dir.display());
    }
    result
}

/// Writes the report (`results_json`) and the first trajectory's plot (`trajectory_png`) of
/// `run`, when the configuration asks for them.
pub fn write_results(run: &SimRun, config: &CrowdSimConfig) -> Result<(), EvalError> {
    if let Some(path) = &config.results_json {
        run.report.write_json(path)?;
        log::info!("report written to {}", path.display());
    }
    if let (Some(path), Some(traj)) = (&config.trajectory_png, &run.first_trajectory) {
        let Some(first) = run.report.episodes.first() else {
            return Err(EvalError::Plot {
                path: path.display().to_string(),
                reason: "no episode to plot".into(),
            });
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
        log::info!("trajectory plot written to {}", path.display());
    }
    Ok(())
}
