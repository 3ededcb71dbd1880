//! The discrete action space of the holonomic robot: headings × speeds, plus an optional stop.
//!
//! Owns the index ↔ velocity mapping and nothing else (no propagation, no scoring; that is
//! [`crate::policy::lookahead`]).
//!
//! Layout (CrowdNav's `build_action_space` for a holonomic robot):
//! 1. index 0 is the stop action when `include_stop` (the default);
//! 2. then heading-major: `offset + k·speeds + i` is heading `k·2π/headings` (world frame,
//!    counter-clockwise from +x) at speed `(e^{(i+1)/speeds} − 1)/(e − 1)·v_pref`.
//!
//! With the defaults that is the paper's 16 × 5 = 80 actions plus CrowdNav's 81st (stop), and
//! the speeds 0.129, 0.286, 0.478, 0.713 and 1.0 m/s for `v_pref` = 1 m/s.

use crate::geometry::Vec2;
use crate::range::{Range, RangeError};
use serde::{Deserialize, Serialize};
use std::f64::consts::{E, TAU};

/// Shape of the action space.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActionSpaceConfig {
    /// Number of equally spaced headings over `[0, 2π)` (default: `16`, range `[1, 360]`).
    pub headings: usize,
    /// Number of exponentially spaced speeds in `(0, v_pref]` (default: `5`, range `[1, 100]`).
    pub speeds: usize,
    /// Whether index 0 is a stop action (default: `true`: a robot must be able to wait).
    pub include_stop: bool,
}

impl Default for ActionSpaceConfig {
    fn default() -> Self {
        ActionSpaceConfig {
            headings: 16,
            speeds: 5,
            include_stop: true,
        }
    }
}

/// An invalid action-space configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ActionSpaceError {
    /// A count is out of its valid range.
    #[error(transparent)]
    OutOfRange(#[from] RangeError),
}

/// One discrete action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Action {
    /// Zero velocity.
    Stop,
    /// Move along heading `heading` (index into the headings) at speed `speed` (index into
    /// the speeds).
    Move {
        /// Heading index `k`: direction `k·2π/headings`, world frame.
        heading: usize,
        /// Speed index `i`: speed `(e^{(i+1)/speeds} − 1)/(e − 1)·v_pref`.
        speed: usize,
    },
}

/// The action space: a validated [`ActionSpaceConfig`] with its headings and speed factors.
///
/// Speeds are stored as fractions of `v_pref`, so one space serves any robot speed.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionSpace {
    config: ActionSpaceConfig,
    /// Unit direction of each heading, world frame.
    directions: Vec<Vec2>,
    /// Speed of each speed index as a fraction of `v_pref`.
    speed_factors: Vec<f64>,
}

impl Default for ActionSpace {
    fn default() -> Self {
        // INVARIANT: the default configuration is within every range checked by `new`.
        ActionSpace::new(&ActionSpaceConfig::default()).expect("default action space is valid")
    }
}

impl ActionSpace {
    /// Builds the space, rejecting counts out of range.
    pub fn new(config: &ActionSpaceConfig) -> Result<Self, ActionSpaceError> {
        check_range("headings", config.headings, 1, 360)?;
        check_range("speeds", config.speeds, 1, 100)?;
        let directions = (0..config.headings)
            .map(|k| {
                let theta = k as f64 * TAU / config.headings as f64;
                Vec2::new(theta.cos(), theta.sin())
            })
            .collect();
        let n = config.speeds as f64;
        let speed_factors = (0..config.speeds)
            .map(|i| (((i + 1) as f64 / n).exp() - 1.0) / (E - 1.0))
            .collect();
        Ok(ActionSpace {
            config: config.clone(),
            directions,
            speed_factors,
        })
    }

    /// The configuration this space was built from.
    pub fn config(&self) -> &ActionSpaceConfig {
        &self.config
    }

    /// Number of actions (`headings·speeds`, plus one with the stop action).
    pub fn len(&self) -> usize {
        self.offset() + self.config.headings * self.config.speeds
    }

    /// Always false: a valid space has at least one action.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Speed of each speed index as a fraction of `v_pref`, increasing, the last = 1.
    pub fn speed_factors(&self) -> &[f64] {
        &self.speed_factors
    }

    /// Heading angle of heading index `k`, rad, world frame, in `[0, 2π)`.
    pub fn heading_angle(&self, k: usize) -> f64 {
        k as f64 * TAU / self.config.headings as f64
    }

    /// The action at `index`, or `None` past the end.
    pub fn action(&self, index: usize) -> Option<Action> {
        if index >= self.len() {
            return None;
        }
        let offset = self.offset();
        if index < offset {
            return Some(Action::Stop);
        }
        let j = index - offset;
        Some(Action::Move {
            heading: j / self.config.speeds,
            speed: j % self.config.speeds,
        })
    }

    /// The index of `action`, or `None` if it is not in this space.
    pub fn index_of(&self, action: Action) -> Option<usize> {
        match action {
            Action::Stop => self.config.include_stop.then_some(0),
            Action::Move { heading, speed } => (heading < self.config.headings
                && speed < self.config.speeds)
                .then(|| self.offset() + heading * self.config.speeds + speed),
        }
    }

    /// World-frame velocity, m/s, of `action` for a robot of preferred speed `v_pref` (m/s).
    pub fn action_velocity(&self, action: Action, v_pref: f64) -> Vec2 {
        match action {
            Action::Stop => Vec2::zeros(),
            Action::Move { heading, speed } => {
                let dir = self
                    .directions
                    .get(heading)
                    .copied()
                    .unwrap_or_else(Vec2::zeros);
                let factor = self.speed_factors.get(speed).copied().unwrap_or(0.0);
                dir * (factor * v_pref)
            }
        }
    }

    /// World-frame velocity, m/s, of the action at `index`, or `None` past the end.
    pub fn velocity(&self, index: usize, v_pref: f64) -> Option<Vec2> {
        self.action(index).map(|a| self.action_velocity(a, v_pref))
    }

    /// Writes the velocity of every action, in index order, into `out` (cleared first).
    pub fn velocities_into(&self, v_pref: f64, out: &mut Vec<Vec2>) {
        out.clear();
        if self.config.include_stop {
            out.push(Vec2::zeros());
        }
        for dir in &self.directions {
            for factor in &self.speed_factors {
                out.push(dir * (factor * v_pref));
            }
        }
    }

    /// The index whose velocity is nearest to `velocity` (m/s) for this `v_pref`, e.g. to
    /// label a demonstrator's continuous command.
    pub fn nearest(&self, velocity: Vec2, v_pref: f64) -> usize {
        let mut best = (0, f64::INFINITY);
        for index in 0..self.len() {
            if let Some(v) = self.velocity(index, v_pref) {
                let d = (v - velocity).norm_squared();
                if d < best.1 {
                    best = (index, d);
                }
            }
        }
        best.0
    }

    fn offset(&self) -> usize {
        usize::from(self.config.include_stop)
    }
}

fn check_range(
    name: &'static str,
    value: usize,
    min: usize,
    max: usize,
) -> Result<(), ActionSpaceError> {
    // Counts are small: exact as f64.
    Ok(Range::closed(min as f64, max as f64).check(name, value as f64)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_speeds_are_the_exponential_ladder() {
        let space = ActionSpace::default();
        let expected = [0.128_851, 0.286_231, 0.478_453, 0.713_236, 1.0];
        for (got, want) in space.speed_factors().iter().zip(expected) {
            assert!((got - want).abs() < 1e-6, "{got} vs {want}");
        }
        // Closed form of the first one.
        let first = ((0.2f64).exp() - 1.0) / (E - 1.0);
        assert!((space.speed_factors()[0] - first).abs() < 1e-15);
        assert_eq!(space.speed_factors()[4], 1.0);
    }

    #[test]
    fn counts_with_and_without_stop() {
        assert_eq!(ActionSpace::default().len(), 81);
        let no_stop = ActionSpace::new(&ActionSpaceConfig {
            include_stop: false,
            ..Default::default()
        })
        .unwrap();
        assert_eq!(no_stop.len(), 80);
        assert_eq!(
            no_stop.action(0),
            Some(Action::Move {
                heading: 0,
                speed: 0
            })
        );
        assert_eq!(no_stop.index_of(Action::Stop), None);
    }

    #[test]
    fn index_zero_is_stop_and_layout_is_heading_major() {
        let space = ActionSpace::default();
        assert_eq!(space.action(0), Some(Action::Stop));
        assert_eq!(space.velocity(0, 1.0), Some(Vec2::zeros()));
        assert_eq!(
            space.action(1),
            Some(Action::Move {
                heading: 0,
                speed: 0
            })
        );
        assert_eq!(
            space.action(5),
            Some(Action::Move {
                heading: 0,
                speed: 4
            })
        );
        assert_eq!(
            space.action(6),
            Some(Action::Move {
                heading: 1,
                speed: 0
            })
        );
        assert_eq!(
            space.action(80),
            Some(Action::Move {
                heading: 15,
                speed: 4
            })
        );
        assert_eq!(space.action(81), None);
        assert_eq!(space.velocity(81, 1.0), None);
    }

    #[test]
    fn headings_are_multiples_of_22_5_degrees_in_the_world_frame() {
        let space = ActionSpace::default();
        for k in 0..16 {
            let want = (k as f64 * 22.5).to_radians();
            assert!((space.heading_angle(k) - want).abs() < 1e-12);
            let index = space
                .index_of(Action::Move {
                    heading: k,
                    speed: 4,
                })
                .unwrap();
            let v = space.velocity(index, 2.0).unwrap();
            assert!((v.norm() - 2.0).abs() < 1e-12);
            assert!((v.y.atan2(v.x).rem_euclid(TAU) - want).abs() < 1e-9);
        }
        // Heading 4 = +y at full speed.
        let v = space
            .velocity(
                space
                    .index_of(Action::Move {
                        heading: 4,
                        speed: 4,
                    })
                    .unwrap(),
                1.0,
            )
            .unwrap();
        assert!(v.x.abs() < 1e-12 && (v.y - 1.0).abs() < 1e-12);
    }

    #[test]
    fn index_action_round_trip() {
        for include_stop in [true, false] {
            let space = ActionSpace::new(&ActionSpaceConfig {
                include_stop,
                ..Default::default()
            })
            .unwrap();
            for index in 0..space.len() {
                let action = space.action(index).unwrap();
                assert_eq!(space.index_of(action), Some(index));
            }
        }
        let space = ActionSpace::default();
        assert_eq!(
            space.index_of(Action::Move {
                heading: 16,
                speed: 0
            }),
            None
        );
        assert_eq!(
            space.index_of(Action::Move {
                heading: 0,
                speed: 5
            }),
            None
        );
    }

    #[test]
    fn velocities_into_matches_velocity_and_nearest_inverts_it() {
        let space = ActionSpace::default();
        let mut all = Vec::new();
        space.velocities_into(1.3, &mut all);
        assert_eq!(all.len(), 81);
        for (index, v) in all.iter().enumerate() {
            assert_eq!(Some(*v), space.velocity(index, 1.3));
            assert_eq!(space.nearest(*v, 1.3), index);
        }
    }

    #[test]
    fn invalid_counts_are_rejected_with_values() {
        let err = ActionSpace::new(&ActionSpaceConfig {
            headings: 0,
            ..Default::default()
        })
        .unwrap_err();
        assert_eq!(
            err,
            ActionSpaceError::OutOfRange(RangeError {
                name: "headings",
                value: 0.0,
                range: Range::closed(1.0, 360.0)
            })
        );
        assert!(ActionSpace::new(&ActionSpaceConfig {
            speeds: 0,
            ..Default::default()
        })
        .is_err());
    }

    #[test]
    fn config_serde_round_trip_and_defaults() {
        let cfg: ActionSpaceConfig = serde_yaml_ng::from_str("include_stop: false").unwrap();
        assert_eq!(
            cfg,
            ActionSpaceConfig {
                include_stop: false,
                ..Default::default()
            }
        );
        let text = serde_json::to_string(&ActionSpaceConfig::default()).unwrap();
        let back: ActionSpaceConfig = serde_json::from_str(&text).unwrap();
        assert_eq!(back, ActionSpaceConfig::default());
    }
}
