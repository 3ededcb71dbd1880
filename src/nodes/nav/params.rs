//! The parameters of the `camrl_nav` node: one static table ([`NAV_TABLE`], its ROS rows
//! [`NAV_PARAMS`]) and the validated [`NavNodeConfig`] it becomes.
//!
//! The table is the single source (STYLE §6 "Parameters"). Each row gives the parameter's
//! name, type, default, range, mutability and description, and where its value goes
//! ([`Apply`]); a navigation row takes its default and range from the nav core itself
//! ([`NavConfig::DEFAULT`], [`NavConfig::MAX_SPEED`], …), so neither can be written twice.
//! From the table: [`crate::ros::ParamSet::load`] merges defaults < `--params-file` < `-p`
//! and checks every value's type and range once, [`crate::ros::ParamSet::declare_on`]
//! declares it on the node with its validator (the same check for `ros2 param set`),
//! [`NavNodeConfig::try_from`] maps it onto the configuration, and
//! [`crate::ros::markdown_table`] renders the README/`docs/ros.md` table (a test keeps the
//! docs equal to it).
//!
//! How values become a configuration ([`NavNodeConfig::try_from`]):
//! 1. every value was already type- and range-checked by the [`ParamSet`] (its source named
//!    in errors), against the nav core's own ranges;
//! 2. string choices (`policy`, `input_format`) must be one of their listed values, frames
//!    non-empty and distinct;
//! 3. every other row writes its field ([`Apply`]); the [`crate::nav::Navigator`] keeps its
//!    own [`NavConfig::validate`] for callers without parameters.
//!
//! Nothing is adjusted: a bad value is an error naming the parameter, never a warning and a
//! substitute.

use std::path::PathBuf;

use crate::nav::NavConfig;
use crate::range::{Range, RangeError};
use crate::ros::{ParamError, ParamSet, ParamSource, ParamSpec, ParamValue, USE_SIM_TIME};

/// Where the value of a row goes in the [`NavNodeConfig`].
#[derive(Debug, Clone, Copy)]
pub enum Apply {
    /// A `double` field.
    Double(fn(&mut NavNodeConfig, f64)),
    /// A count: an `int` row whose range keeps it positive.
    Count(fn(&mut NavNodeConfig, usize)),
    /// A `bool` field.
    Bool(fn(&mut NavNodeConfig, bool)),
    /// Read by [`NavNodeConfig::try_from`] itself: string choices and frames, checked there.
    Parsed,
}

/// One row of the table: the ROS parameter and where its value goes.
#[derive(Debug, Clone, Copy)]
pub struct NavParam {
    /// Name, type, default, range, mutability, description.
    pub spec: ParamSpec,
    /// Where the value goes.
    pub apply: Apply,
}

const fn to(spec: ParamSpec, apply: Apply) -> NavParam {
    NavParam { spec, apply }
}

const fn parsed(spec: ParamSpec) -> NavParam {
    NavParam {
        spec,
        apply: Apply::Parsed,
    }
}

/// `ParamSpec` rows of `rows`, in order (a `const` copy, so that both tables stay one).
const fn specs<const N: usize>(rows: &[NavParam; N]) -> [ParamSpec; N] {
    let mut out = [USE_SIM_TIME; N];
    let mut i = 0;
    while i < N {
        out[i] = rows[i].spec;
        i += 1;
    }
    out
}

use ParamSpec as P;
const D: NavConfig = NavConfig::DEFAULT;

/// `transform_tolerance`'s default, s (also `camrl replay`'s without a parameter file).
pub const DEFAULT_TRANSFORM_TOLERANCE: f64 = 0.2;

#[rustfmt::skip]
const ROWS: [NavParam; 27] = [
    parsed(P::string("policy", "learned",
        "`learned`: the value network of `model_path` in a one-step lookahead; `orca`: RVO2's ORCA (no model; tests, baselines).")),
    parsed(P::string("model_path", "models/cam_rl.safetensors",
        "Model file (safetensors with camrl metadata) of `policy: learned`; relative to the working directory. Any architecture (cam_rl, sarl, lstm_rl, cadrl).")),
    parsed(P::string("input_format", "tracked_humans",
        "`tracked_humans`: subscribe `humans` (camrl_msgs/TrackedHumanArray); `people`: subscribe `people` (people_msgs/People).")),
    to(P::double("control_period", D.control_period,
        "Decision period, s (the training Δt); a steady-clock timer. Unused with `tick_on_input`.").in_range(NavConfig::CONTROL_PERIOD),
        Apply::Double(|c, v| c.nav.control_period = v)),
    to(P::bool("tick_on_input", false,
        "Lockstep: no timer; decide once per new humans + odom pair with equal stamps and publish exactly one `cmd_vel` for it (a zero while stopped). For simulators only: no watchdog timer."),
        Apply::Bool(|c, v| c.tick_on_input = v)),
    to(P::double("input_timeout", D.input_timeout,
        "Odometry and humans are stale when older than this, s, by receipt (steady clock) or by stamp (ROS clock).").in_range(NavConfig::INPUT_TIMEOUT),
        Apply::Double(|c, v| c.nav.input_timeout = v)),
    to(P::double("goal_timeout", D.goal_timeout,
        "The goal is stale when older than this, s (same two clocks). `.inf`: a goal stays valid until reached or replaced (RViz's one-shot 2D Goal Pose); a finite value for planners that re-publish it.").in_range(NavConfig::GOAL_TIMEOUT).dynamic(),
        Apply::Double(|c, v| c.nav.goal_timeout = v)),
    to(P::int("max_humans", D.max_humans as i64,
        "At most this many humans, the nearest, go to the policy.").in_range(NavConfig::MAX_HUMANS),
        Apply::Count(|c, v| c.nav.max_humans = v)),
    to(P::double("human_radius", D.human_radius,
        "Radius of a human whose track has none (radius ≤ 0, or `people` input), m.").in_range(NavConfig::HUMAN_RADIUS),
        Apply::Double(|c, v| c.nav.human_radius = v)),
    to(P::double("robot_radius", D.robot_radius,
        "Robot disc radius, m.").in_range(NavConfig::ROBOT_RADIUS),
        Apply::Double(|c, v| c.nav.robot_radius = v)),
    to(P::double("v_pref", D.v_pref,
        "Preferred speed given to the policy, m/s; the learned action speeds are fractions of it.").in_range(NavConfig::V_PREF),
        Apply::Double(|c, v| c.nav.v_pref = v)),
    to(P::double("max_speed", D.max_speed,
        "Cap on the planar speed of `cmd_vel`, m/s.").in_range(NavConfig::MAX_SPEED).dynamic(),
        Apply::Double(|c, v| c.nav.max_speed = v)),
    to(P::double("max_accel", D.max_accel,
        "Cap on the change of the planar velocity between commands, m/s² (per `control_period`).").in_range(NavConfig::MAX_ACCEL).dynamic(),
        Apply::Double(|c, v| c.nav.max_accel = v)),
    to(P::double("goal_tolerance", D.goal_tolerance,
        "Goal reached when the robot centre is closer than this, m; then one zero and silence until a new goal.").in_range(NavConfig::GOAL_TOLERANCE).dynamic(),
        Apply::Double(|c, v| c.nav.goal_tolerance = v)),
    to(P::bool("predict_humans", D.predict_humans,
        "Move human positions forward to the decision time by their velocity before planning."),
        Apply::Bool(|c, v| c.nav.predict_humans = v)),
    to(P::double("max_human_speed", D.max_human_speed,
        "Tracks faster than this, m/s, are dropped (as are tracks with NaN/∞ values, a radius > 5 m or a confidence outside [0, 1]), counted in diagnostics; the other tracks are used.").in_range(NavConfig::MAX_HUMAN_SPEED),
        Apply::Double(|c, v| c.nav.max_human_speed = v)),
    to(P::double("min_track_confidence", D.min_track_confidence,
        "Tracks with a confidence below this are dropped and counted (`TrackedHuman.confidence`, `people`: `Person.reliability`); `0` keeps every track.").in_range(NavConfig::MIN_TRACK_CONFIDENCE).dynamic(),
        Apply::Double(|c, v| c.nav.min_track_confidence = v)),
    to(P::bool("drop_occluded_tracks", D.drop_occluded_tracks,
        "Drop (and count) tracks with `is_occluded` (predicted without a measurement); by default they are planned around like any other.").dynamic(),
        Apply::Bool(|c, v| c.nav.drop_occluded_tracks = v)),
    to(P::bool("enable_stamped_cmd_vel", false,
        "Publish `cmd_vel` as geometry_msgs/TwistStamped (frame `base_frame`, stamp = decision time) instead of Twist."),
        Apply::Bool(|c, v| c.enable_stamped_cmd_vel = v)),
    parsed(P::string("odom_frame", "odom",
        "Fixed frame the robot plans in: odometry's frame, the markers' frame. Humans and goals in another frame are transformed into it through `/tf` and `/tf_static`.")),
    parsed(P::string("base_frame", "base_link",
        "Robot body frame: `child_frame_id` of odometry, frame of `cmd_vel`.")),
    to(P::double("transform_tolerance", DEFAULT_TRANSFORM_TOLERANCE,
        "How far, s, a lookup time may lie beyond the newest transform of a `/tf` edge (which is then used, not extrapolated); further, or a missing transform, stops the robot naming the frames.").in_range(Range::closed(0.0, 10.0)).dynamic(),
        Apply::Double(|c, v| c.transform_tolerance = v)),
    to(P::bool("publish_markers", true,
        "Publish `~/markers` (visualization_msgs/MarkerArray: humans by attention, chosen velocity, goal, robot).").dynamic(),
        Apply::Bool(|c, v| c.publish_markers = v)),
    to(P::double("diagnostics_period", 1.0,
        "Period of `/diagnostics`, s (steady clock), plus one report at every change of state; `0`: every decision.").in_range(Range::closed(0.0, 60.0)),
        Apply::Double(|c, v| c.diagnostics_period = v)),
    to(P::bool("autostart", true,
        "Start `active` (commands at once), as before the lifecycle. `false`: a managed node that starts `unconfigured` and publishes no `cmd_vel` until `configure` and `activate` (`~/change_state`, nav2_lifecycle_manager)."),
        Apply::Bool(|c, v| c.autostart = v)),
    to(P::bool("navigate_to_pose", true,
        "Serve the `navigate_to_pose` action (nav2_msgs/NavigateToPose: feedback, result, cancel) beside the `goal_pose` topic; both set the one goal. `false` where Nav2's bt_navigator serves that name in the same namespace (or remap one of the two)."),
        Apply::Bool(|c, v| c.navigate_to_pose = v)),
    to(USE_SIM_TIME, Apply::Bool(|c, v| c.use_sim_time = v)),
];

/// The `camrl_nav` parameter table, in documentation order (`use_sim_time` included).
pub const NAV_TABLE: &[NavParam] = &ROWS;

/// The ROS rows of [`NAV_TABLE`]: what the node declares, checks and documents.
pub const NAV_PARAMS: &[ParamSpec] = &specs(&ROWS);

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
/// [`NAV_TABLE`] (one row per field, same name).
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
    /// `transform_tolerance`, s.
    pub transform_tolerance: f64,
    /// `publish_markers`.
    pub publish_markers: bool,
    /// `diagnostics_period`, s (`0`: every decision).
    pub diagnostics_period: f64,
    /// `autostart`: start active instead of unconfigured.
    pub autostart: bool,
    /// `navigate_to_pose`: serve the `NavigateToPose` action.
    pub navigate_to_pose: bool,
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

/// The value of a count row (its range keeps it positive: a negative value cannot get here).
fn count(params: &ParamSet, row: &NavParam) -> Result<usize, NavParamsError> {
    let name = row.spec.name;
    let value = params.int(name)?;
    usize::try_from(value).map_err(|_| {
        NavParamsError::Param(ParamError::OutOfRange {
            error: RangeError {
                name,
                value: value as f64,
                range: row.spec.range.unwrap_or(Range::closed(0.0, f64::INFINITY)),
            },
            origin: params.source(name).cloned().unwrap_or(ParamSource::Default),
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
        // Every field not parsed above is written by its row below.
        let mut config = NavNodeConfig {
            nav: NavConfig::DEFAULT,
            policy,
            input_format,
            tick_on_input: false,
            enable_stamped_cmd_vel: false,
            odom_frame,
            base_frame,
            transform_tolerance: 0.0,
            publish_markers: false,
            diagnostics_period: 0.0,
            autostart: false,
            navigate_to_pose: false,
            use_sim_time: false,
        };
        for row in NAV_TABLE {
            let name = row.spec.name;
            match row.apply {
                Apply::Double(set) => set(&mut config, p.double(name)?),
                Apply::Bool(set) => set(&mut config, p.bool(name)?),
                Apply::Count(set) => set(&mut config, count(p, row)?),
                Apply::Parsed => {}
            }
        }
        Ok(config)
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
        assert!(
            cfg.autostart,
            "the node drives at once by default, as before the lifecycle"
        );
        assert!(cfg.navigate_to_pose, "the action server is on by default");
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
            "min_track_confidence",
            "drop_occluded_tracks",
            "use_sim_time",
        ] {
            assert!(NAV_PARAMS.iter().any(|s| s.name == name), "{name}");
        }
    }

    /// A valid value other than the default of a numeric or boolean row.
    fn other_value(spec: &ParamSpec) -> ParamValue {
        let range = spec.range.unwrap_or(Range::closed(0.0, f64::INFINITY));
        match spec.default.value() {
            ParamValue::Bool(b) => ParamValue::Bool(!b),
            ParamValue::Int(i) => ParamValue::Int(i + 1),
            // An infinite default (`goal_timeout`): any finite value differs.
            ParamValue::Double(d) if d.is_infinite() => ParamValue::Double(1.5),
            ParamValue::Double(d) if range.max.is_finite() => {
                ParamValue::Double((d + range.max) / 2.0)
            }
            ParamValue::Double(d) => ParamValue::Double(d * 2.0),
            other => panic!("{}: not a bound kind: {other:?}", spec.name),
        }
    }

    #[test]
    fn every_bound_row_writes_the_field_of_its_name() {
        let defaults = format!("{:?}", with(&[]).expect("defaults"));
        for row in NAV_TABLE {
            if matches!(row.apply, Apply::Parsed) {
                continue;
            }
            let name = row.spec.name;
            let value = other_value(&row.spec);
            let cfg = with(&[(name, value.clone())]).expect(name);
            let shown = match &value {
                ParamValue::Double(d) => format!("{name}: {d:?}"),
                ParamValue::Int(i) => format!("{name}: {i}"),
                ParamValue::Bool(b) => format!("{name}: {b}"),
                other => panic!("{other:?}"),
            };
            let debug = format!("{cfg:?}");
            assert!(
                debug.contains(&shown),
                "{name} did not reach its field: {debug}"
            );
            assert!(
                !defaults.contains(&shown),
                "{name}: the default already is {shown}"
            );
        }
    }

    #[test]
    fn navigation_rows_take_the_nav_cores_ranges_and_each_is_checked_once_at_load() {
        // Every range the core checks is the range the table declares (it is the same
        // constant): values at the ends are accepted by both, just outside by both.
        let core = [
            ("control_period", NavConfig::CONTROL_PERIOD),
            ("input_timeout", NavConfig::INPUT_TIMEOUT),
            ("goal_timeout", NavConfig::GOAL_TIMEOUT),
            ("robot_radius", NavConfig::ROBOT_RADIUS),
            ("v_pref", NavConfig::V_PREF),
            ("human_radius", NavConfig::HUMAN_RADIUS),
            ("max_humans", NavConfig::MAX_HUMANS),
            ("max_speed", NavConfig::MAX_SPEED),
            ("max_accel", NavConfig::MAX_ACCEL),
            ("goal_tolerance", NavConfig::GOAL_TOLERANCE),
            ("max_human_speed", NavConfig::MAX_HUMAN_SPEED),
            ("min_track_confidence", NavConfig::MIN_TRACK_CONFIDENCE),
        ];
        for (name, range) in core {
            let spec = NAV_PARAMS.iter().find(|s| s.name == name).expect(name);
            assert_eq!(spec.range, Some(range), "{name}");
        }
        // max_speed: the nav core's `(0, 10]` (the table used to say `[0.01, 10]`).
        assert!(with(&[("max_speed", ParamValue::Double(0.005))]).is_ok());
        assert!(with(&[("max_speed", ParamValue::Double(10.0))]).is_ok());
        let err = with(&[("max_speed", ParamValue::Double(0.0))]).expect_err("open end");
        assert!(err.to_string().contains("(0, 10]"), "{err}");
    }

    #[test]
    fn overrides_reach_the_config() {
        let cfg = with(&[
            ("max_speed", ParamValue::Double(0.5)),
            ("max_humans", ParamValue::Int(5)),
            ("policy", ParamValue::String("orca".into())),
            ("input_format", ParamValue::String("people".into())),
            ("goal_timeout", ParamValue::Double(0.5)),
            ("enable_stamped_cmd_vel", ParamValue::Bool(true)),
        ])
        .expect("cfg");
        assert_eq!(cfg.nav.max_speed, 0.5);
        assert_eq!(cfg.nav.max_humans, 5);
        assert_eq!(cfg.nav.goal_timeout, 0.5);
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
