//! The errors of the `nav` layer: why a configuration was rejected ([`ConfigError`]) and why no
//! command could be planned this period ([`NavError`]).
//!
//! Every [`NavError`] means "stop": [`crate::nav::Navigator::tick`] turns any of them into one
//! zero command followed by silence. The variants mirror nav2's controller exceptions
//! (`ControllerTFError`, `NoValidControl`, …) so that a diagnostics message can say exactly
//! which input failed and by how much.

use std::fmt;

use crate::range::RangeError;

/// One of the three input streams of the navigator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum InputKind {
    /// Robot odometry (`nav_msgs/Odometry`): pose in the odom frame, twist in the base frame.
    Odom,
    /// Tracked humans (`camrl_msgs/TrackedHumanArray` or `people_msgs/People`), odom frame.
    Humans,
    /// The goal (`geometry_msgs/PoseStamped`), odom frame.
    Goal,
}

impl fmt::Display for InputKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            InputKind::Odom => "odom",
            InputKind::Humans => "humans",
            InputKind::Goal => "goal",
        })
    }
}

/// Why [`crate::nav::Navigator::plan`] produced no command. Each one means "stop the robot".
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NavError {
    /// The newest message of `input` is older than its timeout, by the steady clock (time since
    /// it was received) or by the ROS clock (time since its stamp), whichever is larger.
    #[error("{input} is stale: age {age:.3} s > timeout {timeout:.3} s")]
    StaleInput {
        /// Which input.
        input: InputKind,
        /// Its age, s (the larger of the steady-clock and the stamp age).
        age: f64,
        /// The timeout it exceeded, s.
        timeout: f64,
    },
    /// The newest message of `input` is stamped, or was received, further in the future than
    /// its timeout: the caller mixes clocks (e.g. sim-time stamps with `use_sim_time` off).
    #[error(
        "{input} is from the future: {ahead:.3} s ahead of the clock (tolerance {tolerance:.3} s)"
    )]
    ClockSkew {
        /// Which input.
        input: InputKind,
        /// How far ahead of the clock its stamp (or receive time) is, s.
        ahead: f64,
        /// The tolerance it exceeded (the input's timeout), s.
        tolerance: f64,
    },
    /// No message of this input has been received yet (or it was cleared).
    #[error("no {0} received yet")]
    MissingInput(InputKind),
    /// A value of an input (or of the caller's clock) is non-finite or out of its sane range.
    #[error("invalid input: {what} = {value}")]
    InvalidInput {
        /// Which value, e.g. `odom.yaw` or `humans[id=7].speed`.
        what: String,
        /// The offending value.
        value: f64,
    },
    /// The robot is within `goal_tolerance` of the goal; stays until a new goal arrives.
    #[error("goal reached")]
    GoalReached,
    /// The robot policy returned an error (message of its [`crate::sim::PolicyError`]).
    #[error("robot policy failed: {0}")]
    PolicyFailed(String),
    /// The policy's velocity, or the limited command, was NaN or infinite.
    #[error("non-finite command")]
    NonFiniteCommand,
    /// An input is in another frame than odom and the transform between the two is
    /// missing or too old (the caller's TF lookup failed; the core plans in odom only).
    #[error("cannot transform {input} from `{from}` to `{to}`: {reason}")]
    TransformUnavailable {
        /// Which input.
        input: InputKind,
        /// The input's frame.
        from: String,
        /// The frame it is needed in (odom).
        to: String,
        /// Why the lookup failed (it names the edge).
        reason: String,
    },
}

impl NavError {
    /// A short, stable label of the variant for diagnostics keys and log throttling
    /// (`stale_input`, `goal_reached`, …).
    pub fn label(&self) -> &'static str {
        match self {
            NavError::StaleInput { .. } => "stale_input",
            NavError::ClockSkew { .. } => "clock_skew",
            NavError::MissingInput(_) => "missing_input",
            NavError::InvalidInput { .. } => "invalid_input",
            NavError::GoalReached => "goal_reached",
            NavError::PolicyFailed(_) => "policy_failed",
            NavError::NonFiniteCommand => "non_finite_command",
            NavError::TransformUnavailable { .. } => "transform_unavailable",
        }
    }
}

/// Why a [`crate::nav::NavConfig`] was rejected. Invalid values are never silently fixed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// A value is NaN or outside its valid range (the field's range constant on
    /// [`crate::nav::NavConfig`], e.g. [`crate::nav::NavConfig::MAX_SPEED`]).
    #[error(transparent)]
    OutOfRange(#[from] RangeError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_input_and_the_numbers() {
        let e = NavError::StaleInput {
            input: InputKind::Odom,
            age: 0.75,
            timeout: 0.5,
        };
        assert_eq!(
            e.to_string(),
            "odom is stale: age 0.750 s > timeout 0.500 s"
        );
        assert_eq!(
            NavError::MissingInput(InputKind::Goal).to_string(),
            "no goal received yet"
        );
        assert_eq!(e.label(), "stale_input");
        let c = ConfigError::OutOfRange(RangeError {
            name: "max_speed",
            value: -1.0,
            range: crate::range::Range::open_closed(0.0, 10.0),
        });
        assert_eq!(c.to_string(), "`max_speed` = -1 is out of range (0, 10]");
    }
}
