//! The parameters of the `camrl_nav` node: one static table ([`NAV_PARAMS`]) and the
//! validated [`NavNodeConfig`] it becomes.
//!
//! The table is the single source (STYLE §6 "Parameters"): [`crate::ros::ParamSet::load`]
//! merges defaults < `--params-file` < `-p` against it, [`crate::ros::ParamSet::declare_on`]
//! declares it on the node with its validator, and [`crate::ros::markdown_table`] renders the
//! README/`docs/ros.md` table (a test keeps the docs equal to it).
//!
//! How values become a configuration ([`NavNodeConfig::try_from`]):
//! 1. every value was already type- and range-checked by the [`ParamSet`] (its source named
//!    in errors);
//! 2. string choices (`policy`, `input_format`) must be one of their listed values, frames
//!    non-empty and distinct;
//! 3. the navigation fields build a [`NavConfig`] which [`NavConfig::validate`] checks again
//!    (cross-field and open bounds).
//!
//! Nothing is adjusted: a bad value is an error naming the parameter, never a warning and a
//! substitute.

use std::path::PathBuf;

use crate::nav::{ConfigError, NavConfig};
use crate::ros::{
    DefaultValue, ParamError, ParamKind, ParamSet, ParamSource, ParamSpec, ParamValue, USE_SIM_TIME,
};

const fn row(
    name: &'static str,
    kind: ParamKind,
    default: DefaultValue,
    range: Option<(f64, f64)>,
    dynamic: bool,
    doc: &'static str,
) -> ParamSpec {
    ParamSpec {
        name,
        kind,
        default,
        range,
        dynamic,
        doc,
    }
}

use DefaultValue as D;
use ParamKind as K;

/// The `camrl_nav` parameter table, in documentation order (`use_sim_time` included).
#[rustfmt::skip]
pub const NAV_PARAMS: &[ParamSpec] = &[
    row("policy", K::String, D::Str("learned"), None, false,
        "`learned`: the value network of `model_path` in a one-step lookahead; `orca`: RVO2's ORCA (no model; tests, baselines)."),
    row("model_path", K::String, D::Str("models/cam_rl.safetensors"), None, false,
        "Model file (safetensors with camrl metadata) of `policy: learned`; relative to the working directory. Any architecture (cam_rl, sarl, lstm_rl, cadrl)."),
    row("input_format", K::String, D::Str("tracked_humans"), None, false,
        "`tracked_humans`: subscribe `humans` (camrl_msgs/TrackedHumanArray); `people`: subscribe `people` (people_msgs/People)."),
    row("control_period", K::Double, D::Double(0.25), Some((0.01, 5.0)), false,
        "Decision period, s (the training Δt); a steady-clock timer. Unused with `tick_on_input`."),
    row("tick_on_input", K::Bool, D::Bool(false), None, false,
        "Lockstep: no timer; decide once per new humans + odom pair with equal stamps and publish exactly one `cmd_vel` for it (a zero while stopped). For simulators only: no watchdog timer."),
    row("input_timeout", K::Double, D::Double(0.5), Some((0.01, 60.0)), false,
        "Odometry and humans are stale when older than this, s, by receipt (steady clock) or by stamp (ROS clock)."),
    row("goal_timeout", K::Double, D::Double(0.5), Some((0.01, f64::INFINITY)), true,
        "The goal is stale when older than this, s (same two clocks); `.inf` keeps a goal sent once (RViz)."),
    row("max_humans", K::Int, D::Int(20), Some((1.0, 1000.0)), false,
        "At most this many humans, the nearest, go to the policy."),
    row("human_radius", K::Double, D::Double(0.3), Some((0.01, 5.0)), false,
        "Radius of a human whose track has none (radius ≤ 0, or `people` input), m."),
    row("robot_radius", K::Double, D::Double(0.3), Some((0.01, 5.0)), false,
        "Robot disc radius, m."),
    row("v_pref", K::Double, D::Double(1.0), Some((0.01, 10.0)), false,
        "Preferred speed given to the policy, m/s; the learned action speeds are fractions of it."),
    row("max_speed", K::Double, D::Double(1.0), Some((0.01, 10.0)), true,
        "Cap on the planar speed of `cmd_vel`, m/s."),
    row("max_accel", K::Double, D::Double(2.0), Some((0.01, 100.0)), true,
        "Cap on the change of the planar velocity between commands, m/s² (per `control_period`)."),
    row("goal_tolerance", K::Double, D::Double(0.3), Some((0.01, 10.0)), true,
        "Goal reached when the robot centre is closer than this, m; then one zero and silence until a new goal."),
    row("predict_humans", K::Bool, D::Bool(true), None, false,
        "Move human positions forward to the decision time by their velocity before planning."),
    row("max_human_speed", K::Double, D::Double(5.0), Some((0.1, 100.0)), false,
        "Tracks faster than this, m/s, make the humans message invalid (stop)."),
    row("enable_stamped_cmd_vel", K::Bool, D::Bool(false), None, false,
        "Publish `cmd_vel` as geometry_msgs/TwistStamped (frame `base_frame`, stamp = decision time) instead of Twist."),
    row("odom_frame", K::String, D::Str("odom"), None, false,
        "Fixed frame of odometry, humans and goal (messages in another non-empty frame are rejected: no TF lookup); frame of the markers."),
    row("base_frame", K::String, D::Str("base_link"), None, false,
        "Robot body frame: `child_frame_id` of odometry, frame of `cmd_vel`."),
    row("publish_markers", K::Bool, D::Bool(true), None, true,
        "Publish `~/markers` (visualization_msgs/MarkerArray: humans by attention, chosen velocity, goal, robot)."),
    row("diagnostics_period", K::Double, D::Double(1.0), Some((0.0, 60.0)), false,
        "Period of `/diagnostics`, s (steady clock), plus one report at every change of state; `0`: every decision."),
    USE_SIM_TIME,
];

/// Which robot policy the node runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NavPolicyChoice {
    /// The value network of a model file, in the one-step lookahead.
    Learned {
        /// The model file.
        model_path: PathBuf,
    },
    /// RVO2's ORCA as a robot policy (no model needed).
    Orca,
}

/// Which human-tracker message the node subscribes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputFormat {
    /// `humans`: `camrl_msgs/msg/TrackedHumanArray`.
    TrackedHumans,
    /// `people`: `people_msgs/msg/People`.
    People,
}

impl InputFormat {
    /// The relative topic name of this input.
    pub fn topic(self) -> &'static str {
        match self {
            InputFormat::TrackedHumans => "humans",
            InputFormat::People => "people",
        }
    }
}

/// The validated configuration of the `camrl_nav` node. Defaults and ranges are those of
/// [`NAV_PARAMS`] (one row per field, same name).
#[derive(Debug, Clone, PartialEq)]
pub struct NavNodeConfig {
    /// The navigation core's configuration (control period, timeouts, limits, radii…).
    pub nav: NavConfig,
    /// `policy` and `model_path`.
    pub policy: NavPolicyChoice,
    /// `input_format`.
    pub input_format: InputFormat,
    /// `tick_on_input` (lockstep).
    pub tick_on_input: bool,
    /// `enable_stamped_cmd_vel`.
    pub enable_stamped_cmd_vel: bool,
    /// `odom_frame`.
    pub odom_frame: String,
    /// `base_frame`.
    pub base_frame: String,
    /// `publish_markers`.
    pub publish_markers: bool,
    /// `diagnostics_period`, s (`0`: every decision).
    pub diagnostics_period: f64,
    /// `use_sim_time`.
    pub use_sim_time: bool,
}

/// Why the parameters do not make a valid node configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NavParamsError {
    /// Loading or reading a parameter failed (file, type, range, unknown name).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A string parameter that must be one of a few values is not.
    #[error("parameter `{name}` = {value:?} ({origin}): expected one of {allowed:?}")]
    InvalidChoice {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: String,
        /// The accepted values.
        allowed: &'static [&'static str],
        /// Where the value came from.
        origin: String,
    },
    /// A frame parameter is empty, or both frames are the same.
    #[error("parameter `{name}` = {value:?}: {reason}")]
    InvalidFrame {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// `policy: learned` with an empty `model_path`.
    #[error("parameter `model_path` is empty but `policy` is `learned`")]
    MissingModelPath,
    /// The navigation core rejected the values.
    #[error("invalid navigation parameter: {0}")]
    Nav(#[from] ConfigError),
}

const POLICIES: &[&str] = &["learned", "orca"];
const INPUT_FORMATS: &[&str] = &["tracked_humans", "people"];

fn origin(params: &ParamSet, name: &str) -> String {
    params
        .source(name)
        .map_or_else(|| "unknown source".to_string(), ToString::to_string)
}

fn choice<T: Copy>(
    params: &ParamSet,
    name: &'static str,
    allowed: &'static [&'static str],
    values: &[T],
) -> Result<T, NavParamsError> {
    let value = params.string(name)?;
    match allowed.iter().position(|a| *a == value) {
        Some(i) if i < values.len() => Ok(values[i]),
        _ => Err(NavParamsError::InvalidChoice {
            name,
            value: value.to_string(),
            allowed,
            origin: origin(params, name),
        }),
    }
}

fn frame(params: &ParamSet, name: &'static str) -> Result<String, NavParamsError> {
    let value = params.string(name)?;
    if value.trim().is_empty() {
        return Err(NavParamsError::InvalidFrame {
            name,
            value: value.to_string(),
            reason: "a frame id must not be empty",
        });
    }
    Ok(value.to_string())
}

fn count(params: &ParamSet, name: &'static str) -> Result<usize, NavParamsError> {
    let value = params.int(name)?;
    // The table's range keeps it positive; a negative value cannot get here.
    usize::try_from(value).map_err(|_| {
        NavParamsError::Nav(ConfigError::OutOfRange {
            name,
            value: value as f64,
            min: 1.0,
            max: 1000.0,
        })
    })
}

impl TryFrom<&ParamSet> for NavNodeConfig {
    type Error = NavParamsError;

    fn try_from(p: &ParamSet) -> Result<Self, NavParamsError> {
        #[derive(Clone, Copy)]
        enum Policy {
            Learned,
            Orca,
        }
        let policy = match choice(p, "policy", POLICIES, &[Policy::Learned, Policy::Orca])? {
            Policy::Orca => NavPolicyChoice::Orca,
            Policy::Learned => {
                let path = p.string("model_path")?;
                if path.trim().is_empty() {
                    return Err(NavParamsError::MissingModelPath);
                }
                NavPolicyChoice::Learned {
                    model_path: PathBuf::from(path),
                }
            }
        };
        let input_format = choice(
            p,
            "input_format",
            INPUT_FORMATS,
            &[InputFormat::TrackedHumans, InputFormat::People],
        )?;
        let odom_frame = frame(p, "odom_frame")?;
        let base_frame = frame(p, "base_frame")?;
        if odom_frame == base_frame {
            return Err(NavParamsError::InvalidFrame {
                name: "base_frame",
                value: base_frame,
                reason: "must differ from `odom_frame`",
            });
        }
        let nav = NavConfig {
            control_period: p.double("control_period")?,
            input_timeout: p.double("input_timeout")?,
            goal_timeout: p.double("goal_timeout")?,
            robot_radius: p.double("robot_radius")?,
            v_pref: p.double("v_pref")?,
            human_radius: p.double("human_radius")?,
            max_humans: count(p, "max_humans")?,
            max_speed: p.double("max_speed")?,
            max_accel: p.double("max_accel")?,
            goal_tolerance: p.double("goal_tolerance")?,
            predict_humans: p.bool("predict_humans")?,
            max_human_speed: p.double("max_human_speed")?,
        }
        .validated()?;
        Ok(NavNodeConfig {
            nav,
            policy,
            input_format,
            tick_on_input: p.bool("tick_on_input")?,
            enable_stamped_cmd_vel: p.bool("enable_stamped_cmd_vel")?,
            odom_frame,
            base_frame,
            publish_markers: p.bool("publish_markers")?,
            diagnostics_period: p.double("diagnostics_period")?,
            use_sim_time: p.bool(USE_SIM_TIME.name)?,
        })
    }
}

impl NavNodeConfig {
    /// The table's defaults with `overrides` applied as `-p` overrides would be: what tests,
    /// benchmarks and in-process nodes start from.
    ///
    /// ```
    /// use camrl::nodes::nav::{NavNodeConfig, NavPolicyChoice};
    /// use camrl::ros::ParamValue;
    /// let cfg = NavNodeConfig::from_overrides(&[("policy", ParamValue::String("orca".into()))]).unwrap();
    /// assert_eq!(cfg.policy, NavPolicyChoice::Orca);
    /// assert_eq!(cfg.nav.control_period, 0.25);
    /// ```
    pub fn from_overrides(overrides: &[(&str, ParamValue)]) -> Result<Self, NavParamsError> {
        NavNodeConfig::try_from(&params_with(overrides)?)
    }
}

/// The [`ParamSet`] of [`NAV_PARAMS`]'s defaults with `overrides` (source: command line).
pub fn params_with(overrides: &[(&str, ParamValue)]) -> Result<ParamSet, ParamError> {
    let mut set = ParamSet::new(NAV_PARAMS)?;
    for (name, value) in overrides {
        set.set(name, value.clone(), ParamSource::CommandLine)?;
    }
    Ok(set)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::{describe_params, params_yaml, validate_specs};
    use std::path::Path;

    const NODE: &str = "/camrl_nav";

    fn with(overrides: &[(&str, ParamValue)]) -> Result<NavNodeConfig, NavParamsError> {
        NavNodeConfig::from_overrides(overrides)
    }

    #[test]
    fn the_table_is_valid_and_its_defaults_equal_nav_config_defaults() {
        validate_specs(NAV_PARAMS).expect("table");
        let cfg = NavNodeConfig::from_overrides(&[]).expect("defaults");
        assert_eq!(cfg.nav, NavConfig::default());
        assert_eq!(
            cfg.policy,
            NavPolicyChoice::Learned {
                model_path: PathBuf::from("models/cam_rl.safetensors")
            }
        );
        assert_eq!(cfg.input_format, InputFormat::TrackedHumans);
        assert!(!cfg.enable_stamped_cmd_vel && cfg.publish_markers && !cfg.tick_on_input);
        assert_eq!(
            (cfg.odom_frame.as_str(), cfg.base_frame.as_str()),
            ("odom", "base_link")
        );
    }

    #[test]
    fn every_nav_config_field_has_a_row() {
        for name in [
            "control_period",
            "input_timeout",
            "goal_timeout",
            "robot_radius",
            "v_pref",
            "human_radius",
            "max_humans",
            "max_speed",
            "max_accel",
            "goal_tolerance",
            "predict_humans",
            "max_human_speed",
            "use_sim_time",
        ] {
            assert!(NAV_PARAMS.iter().any(|s| s.name == name), "{name}");
        }
    }

    #[test]
    fn overrides_reach_the_config() {
        let cfg = with(&[
            ("max_speed", ParamValue::Double(0.5)),
            ("max_humans", ParamValue::Int(5)),
            ("policy", ParamValue::String("orca".into())),
            ("input_format", ParamValue::String("people".into())),
            ("goal_timeout", ParamValue::Double(f64::INFINITY)),
            ("enable_stamped_cmd_vel", ParamValue::Bool(true)),
        ])
        .expect("cfg");
        assert_eq!(cfg.nav.max_speed, 0.5);
        assert_eq!(cfg.nav.max_humans, 5);
        assert_eq!(cfg.nav.goal_timeout, f64::INFINITY);
        assert_eq!(cfg.policy, NavPolicyChoice::Orca);
        assert_eq!(cfg.input_format, InputFormat::People);
        assert!(cfg.enable_stamped_cmd_vel);
    }

    #[test]
    fn bad_values_are_rejected_with_the_parameter_name() {
        let err = with(&[("max_speed", ParamValue::Double(-1.0))]).expect_err("range");
        assert!(err.to_string().contains("max_speed"), "{err}");
        let err = with(&[("policy", ParamValue::String("greedy".into()))]).expect_err("choice");
        assert!(
            matches!(err, NavParamsError::InvalidChoice { name: "policy", .. }),
            "{err}"
        );
        assert!(err.to_string().contains("-p override"), "{err}");
        let err = with(&[("base_frame", ParamValue::String("odom".into()))]).expect_err("frames");
        assert!(matches!(err, NavParamsError::InvalidFrame { .. }), "{err}");
        let err = with(&[("odom_frame", ParamValue::String(" ".into()))]).expect_err("empty");
        assert!(matches!(err, NavParamsError::InvalidFrame { .. }), "{err}");
        let err = with(&[("model_path", ParamValue::String(String::new()))]).expect_err("path");
        assert_eq!(err, NavParamsError::MissingModelPath);
        let err = with(&[("max_humans", ParamValue::Double(2.5))]).expect_err("type");
        assert!(matches!(
            err,
            NavParamsError::Param(ParamError::WrongType { .. })
        ));
        assert!(with(&[("control_period", ParamValue::Double(0.0))]).is_err());
        assert!(with(&[("goal_timeout", ParamValue::Double(f64::NAN))]).is_err());
    }

    #[test]
    fn the_yaml_dump_loads_back_to_the_same_values() {
        let mut set = params_with(&[]).expect("defaults");
        set.set(
            "goal_timeout",
            ParamValue::Double(f64::INFINITY),
            ParamSource::CommandLine,
        )
        .expect("set");
        set.set(
            "odom_frame",
            ParamValue::String("it's".into()),
            ParamSource::CommandLine,
        )
        .expect("set");
        let yaml = params_yaml(&set, NODE);
        let mut back = ParamSet::new(NAV_PARAMS).expect("set");
        back.apply_files(&[(Path::new("dump.yaml"), yaml.as_str())], NODE)
            .expect("load");
        let values: Vec<_> = back.iter().collect();
        assert_eq!(values, set.iter().collect::<Vec<_>>(), "{yaml}");
        assert!(describe_params(&set).contains("goal_timeout = inf (-p override)"));
    }
}
