//! [`NavConfig`]: the validated configuration of the navigation core.
//!
//! This module owns the field list, the defaults (one constant, [`NavConfig::DEFAULT`], which
//! `impl Default` returns) and the valid range of every field (one constant each, e.g.
//! [`NavConfig::MAX_SPEED`]), checked by [`NavConfig::validate`]. It does not know parameter
//! names of the ROS node or YAML files: the node's parameter table
//! (`nodes/nav/params.rs`) takes each row's default and range from these constants, so that
//! the node, its README table and the core cannot disagree (DESIGN §6, STYLE §6
//! "Parameters"). Invalid values are rejected with [`ConfigError::OutOfRange`], never fixed.

use super::error::ConfigError;
use crate::range::Range;

/// Configuration of the navigation core. SI units; every default is stated on its field and
/// set in the one `impl Default`. Build it, then [`NavConfig::validate`] it (the
/// [`crate::nav::Navigator`] does so on construction and on every config swap).
#[derive(Clone, Debug, PartialEq)]
pub struct NavConfig {
    /// Control (decision) period, s (default: `0.25`, the training Δt of DESIGN §2; range
    /// `(0, 5]`). The policy is asked to plan for this step and the acceleration limit allows
    /// `max_accel · control_period` of velocity change per command.
    pub control_period: f64,
    /// Odometry and humans are stale when older than this, s, by the steady clock (since
    /// receipt) or by their stamps (default: `0.5` = two control periods; range `(0, 60]`).
    pub input_timeout: f64,
    /// The goal is stale when older than this, s, by the steady clock or its stamp (default:
    /// `inf`: a goal stays valid until it is reached or replaced, as users send goals — RViz's
    /// "2D Goal Pose" publishes once; range `(0, ∞]`). A finite value is the freshness check
    /// for streaming planners that re-publish their goal (DESIGN §6's original default was
    /// `input_timeout`; issue 9 changed it: the one-shot goal was stale after 0.5 s).
    pub goal_timeout: f64,
    /// Robot disc radius, m (default: `0.3`, DESIGN §2; range `(0, 5]`).
    pub robot_radius: f64,
    /// Robot preferred speed given to the policy, m/s (default: `1.0`, DESIGN §2; range
    /// `(0, 10]`). The learned policy's action speeds are fractions of it.
    pub v_pref: f64,
    /// Radius of a tracked human whose track has no radius, m (default: `0.3`, DESIGN §2;
    /// range `(0, 5]`).
    pub human_radius: f64,
    /// At most this many humans, the nearest to the robot (surface distance), go to the policy
    /// (default: `20`; range `[1, 1000]`). Bounds the decision time (DESIGN §9: ≈ 5 ms at 20).
    pub max_humans: usize,
    /// Cap on the combined planar speed `√(vx² + vy²)` of the command, m/s (default: `1.0` =
    /// `v_pref`; range `(0, 10]`).
    pub max_speed: f64,
    /// Cap on the change of the planar velocity vector between commands, m/s² (default: `2.0`;
    /// range `(0, 100]`). Why 2.0: the policy was trained with instantaneous velocity changes,
    /// so a tight limit makes the robot lag the plan; 2 m/s² allows 0.5 m/s per 0.25 s period —
    /// more than the gap between adjacent action speeds (≤ 0.29 m/s) or a 22.5° turn at
    /// 1 m/s (0.39 m/s), and 0 → 1 m/s in two periods — while staying within what small
    /// holonomic bases deliver (≈ 1–3 m/s²).
    pub max_accel: f64,
    /// The goal is reached when the robot's centre is closer than this to it, m (default:
    /// `0.3` = the robot radius, the simulator's rule of DESIGN §2; range `(0, 10]`).
    pub goal_tolerance: f64,
    /// Whether human positions are moved forward to the decision time by
    /// `velocity · (now − stamp)` before planning (default: `true`, DESIGN §6).
    pub predict_humans: bool,
    /// Tracks faster than this are dropped as invalid (and counted), m/s (default: `5.0`: the
    /// fastest simulated human walks at 3.0 m/s · 1.3 (social force cap) = 3.9 m/s; range
    /// `(0, 100]`).
    pub max_human_speed: f64,
    /// Tracks whose confidence (`TrackedHuman.confidence`, `Person.reliability`) is below this
    /// are dropped (default: `0.0`: every track is kept — trackers scale confidence
    /// differently, and many publishers leave it 0; range `[0, 1]`).
    pub min_track_confidence: f64,
    /// Whether tracks marked occluded (predicted without a measurement) are dropped (default:
    /// `false`: a person the tracker believes is there is planned around).
    pub drop_occluded_tracks: bool,
}

impl Default for NavConfig {
    fn default() -> Self {
        NavConfig::DEFAULT
    }
}

impl NavConfig {
    /// The defaults stated on the fields.
    pub const DEFAULT: NavConfig = NavConfig {
        control_period: 0.25,
        input_timeout: 0.5,
        goal_timeout: f64::INFINITY,
        robot_radius: 0.3,
        v_pref: 1.0,
        human_radius: 0.3,
        max_humans: 20,
        max_speed: 1.0,
        max_accel: 2.0,
        goal_tolerance: 0.3,
        predict_humans: true,
        max_human_speed: 5.0,
        min_track_confidence: 0.0,
        drop_occluded_tracks: false,
    };

    /// Valid `control_period`, s.
    pub const CONTROL_PERIOD: Range = Range::open_closed(0.0, 5.0);
    /// Valid `input_timeout`, s.
    pub const INPUT_TIMEOUT: Range = Range::open_closed(0.0, 60.0);
    /// Valid `goal_timeout`, s (`inf`: a goal sent once).
    pub const GOAL_TIMEOUT: Range = Range::open_closed(0.0, f64::INFINITY);
    /// Valid `robot_radius`, m.
    pub const ROBOT_RADIUS: Range = Range::open_closed(0.0, 5.0);
    /// Valid `v_pref`, m/s.
    pub const V_PREF: Range = Range::open_closed(0.0, 10.0);
    /// Valid `human_radius`, m.
    pub const HUMAN_RADIUS: Range = Range::open_closed(0.0, 5.0);
    /// Valid `max_humans`.
    pub const MAX_HUMANS: Range = Range::closed(1.0, 1000.0);
    /// Valid `max_speed`, m/s.
    pub const MAX_SPEED: Range = Range::open_closed(0.0, 10.0);
    /// Valid `max_accel`, m/s².
    pub const MAX_ACCEL: Range = Range::open_closed(0.0, 100.0);
    /// Valid `goal_tolerance`, m.
    pub const GOAL_TOLERANCE: Range = Range::open_closed(0.0, 10.0);
    /// Valid `max_human_speed`, m/s.
    pub const MAX_HUMAN_SPEED: Range = Range::open_closed(0.0, 100.0);
    /// Valid `min_track_confidence`.
    pub const MIN_TRACK_CONFIDENCE: Range = Range::closed(0.0, 1.0);

    /// Checks every field against the range stated in its doc; the first violation is
    /// returned. Nothing is adjusted.
    ///
    /// ```
    /// use camrl::nav::{ConfigError, NavConfig};
    /// assert!(NavConfig::default().validate().is_ok());
    /// let bad = NavConfig { max_speed: -1.0, ..NavConfig::default() };
    /// assert!(matches!(bad.validate(), Err(ConfigError::OutOfRange(e)) if e.name == "max_speed"));
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        let ranges = [
            ("control_period", self.control_period, Self::CONTROL_PERIOD),
            ("input_timeout", self.input_timeout, Self::INPUT_TIMEOUT),
            ("goal_timeout", self.goal_timeout, Self::GOAL_TIMEOUT),
            ("robot_radius", self.robot_radius, Self::ROBOT_RADIUS),
            ("v_pref", self.v_pref, Self::V_PREF),
            ("human_radius", self.human_radius, Self::HUMAN_RADIUS),
            ("max_speed", self.max_speed, Self::MAX_SPEED),
            ("max_accel", self.max_accel, Self::MAX_ACCEL),
            ("goal_tolerance", self.goal_tolerance, Self::GOAL_TOLERANCE),
            (
                "max_human_speed",
                self.max_human_speed,
                Self::MAX_HUMAN_SPEED,
            ),
            ("max_humans", self.max_humans as f64, Self::MAX_HUMANS),
            (
                "min_track_confidence",
                self.min_track_confidence,
                Self::MIN_TRACK_CONFIDENCE,
            ),
        ];
        for (name, value, range) in ranges {
            range.check(name, value)?;
        }
        Ok(())
    }

    /// `self` when valid, else the first violation; for `let cfg = raw.validated()?`.
    pub fn validated(self) -> Result<Self, ConfigError> {
        self.validate().map(|()| self)
    }

    /// The largest velocity change allowed per command, m/s (`max_accel · control_period`).
    pub fn max_velocity_step(&self) -> f64 {
        self.max_accel * self.control_period
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rejected(cfg: NavConfig) -> &'static str {
        match cfg.validate() {
            Err(ConfigError::OutOfRange(e)) => e.name,
            Ok(()) => "accepted",
        }
    }

    #[test]
    fn default_is_valid_and_matches_design() {
        let c = NavConfig::default();
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(c.control_period, 0.25);
        assert_eq!(c.goal_tolerance, c.robot_radius);
        assert_eq!(
            c.goal_timeout,
            f64::INFINITY,
            "a one-shot goal never goes stale"
        );
        assert!((c.max_velocity_step() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn out_of_range_values_are_rejected_not_fixed() {
        let d = NavConfig::default;
        assert_eq!(
            rejected(NavConfig {
                control_period: 0.0,
                ..d()
            }),
            "control_period"
        );
        assert_eq!(
            rejected(NavConfig {
                input_timeout: f64::NAN,
                ..d()
            }),
            "input_timeout"
        );
        assert_eq!(
            rejected(NavConfig {
                max_speed: 11.0,
                ..d()
            }),
            "max_speed"
        );
        assert_eq!(
            rejected(NavConfig {
                max_accel: -2.0,
                ..d()
            }),
            "max_accel"
        );
        assert_eq!(
            rejected(NavConfig {
                max_humans: 0,
                ..d()
            }),
            "max_humans"
        );
        assert_eq!(
            rejected(NavConfig {
                max_humans: 1001,
                ..d()
            }),
            "max_humans"
        );
        assert_eq!(
            rejected(NavConfig {
                human_radius: f64::INFINITY,
                ..d()
            }),
            "human_radius"
        );
        assert_eq!(
            rejected(NavConfig {
                goal_timeout: 0.5,
                ..d()
            }),
            "accepted"
        );
        assert_eq!(
            rejected(NavConfig {
                goal_timeout: 0.0,
                ..d()
            }),
            "goal_timeout"
        );
        let e = NavConfig {
            v_pref: 20.0,
            ..d()
        }
        .validate();
        assert_eq!(
            e,
            Err(ConfigError::OutOfRange(crate::range::RangeError {
                name: "v_pref",
                value: 20.0,
                range: Range::open_closed(0.0, 10.0)
            }))
        );
    }
}
