//! Parameters of the `camrl_crowd_sim` node: the one static table ([`SIM_PARAMS`]) and the
//! validated [`CrowdSimConfig`] the node runs on (STYLE §6 "Parameters").
//!
//! Owns: parameter names, types, defaults, ranges and docs of the simulator node, and the
//! cross-field rules (names of presets, scenarios and case sets; `use_sim_time` must stay
//! false). Does not own: the simulator's own numbers (`sim::SimConfig::preset`) or any I/O.
//!
//! How a configuration is made:
//! 1. the bin loads a [`ParamSet`] from [`SIM_PARAMS`] (defaults < `--params-file` < `-p`);
//! 2. [`CrowdSimConfig::from_params`] parses the enumerations, builds the preset's
//!    [`SimConfig`] and checks it; any invalid value is rejected, never fixed.
//!
//! Every parameter is static: the node runs a fixed test set and a change in the middle
//! of it would make its report meaningless.

use std::path::PathBuf;

use crate::eval::parse_phase;
use crate::range::Range;
use crate::ros::{ParamError, ParamSet, ParamSpec};
use crate::sim::{Phase, Preset, ScenarioKind, SimConfig};

/// The parameter table of `camrl_crowd_sim` (the built-in `use_sim_time` is added by
/// [`ParamSet::new`]; the node refuses `true`: it is the clock).
#[rustfmt::skip]
pub const SIM_PARAMS: &[ParamSpec] = &[
    ParamSpec::string("scenario", "circle",
        "Crossing scenario: `circle` or `square` (DESIGN §2)."),
    ParamSpec::string("preset", "paper",
        "Simulator preset: `paper` (the CAM-RL paper) or `crowdnav` (CrowdNav's defaults and test cases)."),
    ParamSpec::int("humans", 10,
        "Number of simulated humans.").in_range(Range::closed(0.0, 200.0)),
    ParamSpec::bool("robot_visible", false,
        "Humans react to the robot (default: the robot is invisible to them, DESIGN §2)."),
    ParamSpec::string("phase", "test",
        "Case set: `test` (seeds 1000 + i), `val` (seeds i) or `train` (seeds 2000 + i)."),
    ParamSpec::int("first_case", 0,
        "Index of the first case of the set.").in_range(Range::closed(0.0, 1.0e6)),
    ParamSpec::int("episodes", 10,
        "Number of episodes (cases first_case, first_case + 1, ...); the node exits 0 after the last.").in_range(Range::closed(1.0, 1.0e6)),
    ParamSpec::bool("lockstep", true,
        "Advance one Δt per received `cmd_vel` (deterministic); false: free-running at `rate`."),
    ParamSpec::double("step_timeout", 10.0,
        "Lockstep: wall seconds to wait for the command of a state before declaring the navigator dead (exit 1). Free-running: a command older than this counts as zero.").in_range(Range::closed(0.01, 3600.0)),
    ParamSpec::double("resend_period", 0.25,
        "Lockstep: while waiting, re-publish the current state every this many wall seconds (best-effort samples can be lost before discovery completes).").in_range(Range::closed(0.001, 60.0)),
    ParamSpec::double("startup_timeout", 30.0,
        "Wall seconds to wait for a navigator (a `cmd_vel` publisher; subscribers of `humans`, `odom` and `goal_pose`) before the first episode; 0: do not wait.").in_range(Range::closed(0.0, 3600.0)),
    ParamSpec::double("episode_settle", 0.1,
        "Wall seconds between publishing a new episode's `/clock` and goal and its first state, so the navigator sees the reset before the new inputs.").in_range(Range::closed(0.0, 60.0)),
    ParamSpec::double("rate", 1.0,
        "Free-running only: simulated seconds per wall second (1 = real time).").in_range(Range::closed(0.01, 100.0)),
    ParamSpec::string("odom_frame", "odom",
        "Fixed frame of odometry, humans and goal (the simulator's world frame)."),
    ParamSpec::string("base_frame", "base_link",
        "The robot's body frame (child of `odom_frame` in `odom` and `/tf`)."),
    ParamSpec::bool("enable_stamped_cmd_vel", false,
        "Subscribe `cmd_vel` as `geometry_msgs/TwistStamped` (Nav2's name); in lockstep only a command stamped with the state's time is taken."),
    ParamSpec::string("report_policy", "camrl_nav",
        "Policy name written into the report and the metrics table (the simulator cannot see which policy drives the robot)."),
    ParamSpec::string("results_json", "",
        "Write the evaluation report (same JSON as `camrl eval`) here after the last episode; empty: no file."),
    ParamSpec::string("trajectory_png", "",
        "Write a trajectory plot (paper Fig. 5 style) of the first episode here; empty: no plot."),
    ParamSpec::string("record_bag", "",
        "Record the published topics and the received `cmd_vel` into this rosbag2 MCAP directory; empty: no bag."),
];

/// Invalid `camrl_crowd_sim` parameters.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimParamsError {
    /// Loading or reading a parameter failed.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A string parameter names something that does not exist.
    #[error("parameter `{name}` = {value:?}: {reason}")]
    Invalid {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        reason: String,
    },
    /// `use_sim_time` was set: the simulator *is* the clock.
    #[error("`use_sim_time` must be false for camrl_crowd_sim: it publishes `/clock` itself")]
    UseSimTime,
    /// The preset's simulator configuration is invalid.
    #[error("invalid simulator configuration: {0}")]
    Sim(String),
}

/// The validated configuration of the simulator node.
#[derive(Debug, Clone, PartialEq)]
pub struct CrowdSimConfig {
    /// The simulator configuration (preset, with `robot_visible` applied).
    pub sim: SimConfig,
    /// Crossing scenario (default: circle).
    pub scenario: ScenarioKind,
    /// Number of humans (default: `10`, range `[0, 200]`).
    pub n_humans: usize,
    /// Case set (default: test).
    pub phase: Phase,
    /// Index of the first case (default: `0`).
    pub first_case: usize,
    /// Number of episodes (default: `10`, range `[1, 10⁶]`).
    pub episodes: usize,
    /// One Δt per command (default: `true`).
    pub lockstep: bool,
    /// Wall seconds to wait for a command in lockstep (default: `10`, range `[0.01, 3600]`).
    pub step_timeout: f64,
    /// Wall seconds between re-publications of a waiting state (default: `0.25`).
    pub resend_period: f64,
    /// Wall seconds to wait for a navigator before the first episode (default: `30`; `0`:
    /// no wait).
    pub startup_timeout: f64,
    /// Wall seconds between a new episode's reset messages and its first state (default:
    /// `0.1`).
    pub episode_settle: f64,
    /// Free-running speed, simulated seconds per wall second (default: `1`, range
    /// `[0.01, 100]`).
    pub rate: f64,
    /// Fixed frame (default: `odom`).
    pub odom_frame: String,
    /// Body frame (default: `base_link`).
    pub base_frame: String,
    /// `cmd_vel` as `TwistStamped` (default: `false`).
    pub stamped_cmd_vel: bool,
    /// Policy name for the report (default: `camrl_nav`).
    pub report_policy: String,
    /// Report JSON path (default: none).
    pub results_json: Option<PathBuf>,
    /// Trajectory plot of the first episode (default: none).
    pub trajectory_png: Option<PathBuf>,
    /// Bag directory to record (default: none).
    pub record_bag: Option<PathBuf>,
}

fn invalid(name: &'static str, value: &str, reason: impl Into<String>) -> SimParamsError {
    SimParamsError::Invalid {
        name,
        value: value.to_string(),
        reason: reason.into(),
    }
}

impl CrowdSimConfig {
    /// The validated configuration of a loaded parameter set (see the module docs).
    pub fn from_params(p: &ParamSet) -> Result<Self, SimParamsError> {
        if p.bool("use_sim_time")? {
            return Err(SimParamsError::UseSimTime);
        }
        let text = |name: &'static str| p.string(name).map(str::to_string);
        let scenario_s = text("scenario")?;
        let scenario: ScenarioKind = scenario_s
            .parse()
            .map_err(|e: String| invalid("scenario", &scenario_s, e))?;
        let preset_s = text("preset")?;
        let preset: Preset = preset_s
            .parse()
            .map_err(|e: String| invalid("preset", &preset_s, e))?;
        let phase_s = text("phase")?;
        let phase = parse_phase(&phase_s).map_err(|e| invalid("phase", &phase_s, e))?;
        let mut sim = SimConfig::preset(preset);
        sim.robot_visible = p.bool("robot_visible")?;
        sim.validate()
            .map_err(|e| SimParamsError::Sim(e.to_string()))?;
        let count = |name: &'static str| -> Result<usize, SimParamsError> {
            let v = p.int(name)?;
            usize::try_from(v).map_err(|_| invalid(name, &v.to_string(), "must be ≥ 0"))
        };
        let frame = |name: &'static str| -> Result<String, SimParamsError> {
            let f = text(name)?;
            if f.is_empty() || f.starts_with('/') || f.contains(char::is_whitespace) {
                return Err(invalid(
                    name,
                    &f,
                    "a tf2 frame id: non-empty, no leading `/`, no spaces",
                ));
            }
            Ok(f)
        };
        let path = |name: &'static str| -> Result<Option<PathBuf>, SimParamsError> {
            let s = text(name)?;
            Ok((!s.trim().is_empty()).then(|| PathBuf::from(s.trim())))
        };
        let odom_frame = frame("odom_frame")?;
        let base_frame = frame("base_frame")?;
        if odom_frame == base_frame {
            return Err(invalid(
                "base_frame",
                &base_frame,
                "must differ from `odom_frame`",
            ));
        }
        let report_policy = text("report_policy")?;
        if report_policy.trim().is_empty() {
            return Err(invalid(
                "report_policy",
                &report_policy,
                "must not be empty",
            ));
        }
        Ok(CrowdSimConfig {
            sim,
            scenario,
            n_humans: count("humans")?,
            phase,
            first_case: count("first_case")?,
            episodes: count("episodes")?,
            lockstep: p.bool("lockstep")?,
            step_timeout: p.double("step_timeout")?,
            resend_period: p.double("resend_period")?,
            startup_timeout: p.double("startup_timeout")?,
            episode_settle: p.double("episode_settle")?,
            rate: p.double("rate")?,
            odom_frame,
            base_frame,
            stamped_cmd_vel: p.bool("enable_stamped_cmd_vel")?,
            report_policy,
            results_json: path("results_json")?,
            trajectory_png: path("trajectory_png")?,
            record_bag: path("record_bag")?,
        })
    }

    /// The seed of the `k`-th episode (case `first_case + k` of the set).
    pub fn seed(&self, k: usize) -> u64 {
        crate::sim::case_seed(self.phase, self.first_case + k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::{validate_specs, ParamSource, ParamValue};

    fn with(overrides: &[(&str, ParamValue)]) -> Result<CrowdSimConfig, SimParamsError> {
        let mut set = ParamSet::new(SIM_PARAMS)?;
        for (name, value) in overrides {
            set.set(name, value.clone(), ParamSource::CommandLine)?;
        }
        CrowdSimConfig::from_params(&set)
    }

    #[test]
    fn table_is_valid_and_static_and_defaults_make_a_paper_circle_run() {
        validate_specs(SIM_PARAMS).expect("table");
        assert!(SIM_PARAMS.iter().all(|s| !s.dynamic));
        let c = with(&[]).expect("defaults");
        assert_eq!(c.sim, SimConfig::preset(Preset::Paper));
        assert_eq!(
            (c.scenario, c.n_humans, c.phase),
            (ScenarioKind::Circle, 10, Phase::Test)
        );
        assert!(c.lockstep && !c.stamped_cmd_vel);
        assert_eq!((c.first_case, c.episodes), (0, 10));
        assert_eq!(c.seed(3), 1003);
        assert_eq!(
            (c.results_json, c.trajectory_png, c.record_bag),
            (None, None, None)
        );
        assert_eq!(
            (c.odom_frame.as_str(), c.base_frame.as_str()),
            ("odom", "base_link")
        );
    }

    #[test]
    fn names_are_parsed_and_bad_ones_rejected() {
        let s = |v: &str| ParamValue::String(v.into());
        let c = with(&[
            ("preset", s("crowdnav")),
            ("scenario", s("square")),
            ("phase", s("val")),
        ])
        .expect("crowdnav");
        assert_eq!(c.sim.preset, Preset::CrowdNav);
        assert_eq!(c.scenario, ScenarioKind::Square);
        assert_eq!(c.seed(2), 2);
        for (name, value) in [
            ("preset", "crowd"),
            ("scenario", "hexagon"),
            ("phase", "eval"),
            ("odom_frame", ""),
            ("base_frame", "/base_link"),
            ("base_frame", "odom"),
            ("report_policy", " "),
        ] {
            let err = with(&[(name, s(value))]).expect_err(name);
            assert!(
                matches!(err, SimParamsError::Invalid { name: n, .. } if n == name),
                "{name}={value}: {err}"
            );
        }
    }

    #[test]
    fn docs_hold_the_generated_parameter_table() {
        let doc = include_str!("../../../docs/closed_loop.md");
        let table = crate::ros::markdown_table(ParamSet::new(SIM_PARAMS).expect("set").specs());
        assert!(
            doc.contains(&table),
            "docs/closed_loop.md is out of date; paste `camrl_crowd_sim --print-param-table`:\n{table}"
        );
    }

    #[test]
    fn use_sim_time_ranges_and_paths() {
        assert!(matches!(
            with(&[("use_sim_time", ParamValue::Bool(true))]),
            Err(SimParamsError::UseSimTime)
        ));
        assert!(matches!(
            with(&[("episodes", ParamValue::Int(0))]),
            Err(SimParamsError::Param(ParamError::OutOfRange { .. }))
        ));
        assert!(with(&[("step_timeout", ParamValue::Double(0.0))]).is_err());
        let c = with(&[
            ("results_json", ParamValue::String("out/r.json".into())),
            ("lockstep", ParamValue::Bool(false)),
            ("robot_visible", ParamValue::Bool(true)),
        ])
        .expect("paths");
        assert_eq!(c.results_json, Some(PathBuf::from("out/r.json")));
        assert!(!c.lockstep && c.sim.robot_visible);
    }
}
