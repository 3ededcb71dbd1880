//! Tracked humans: per-track filtering, prediction to the decision time, and the
//! nearest-`max_humans` selection.
//!
//! How a batch becomes the policy's humans:
//! 1. on arrival the batch's own stamp must be finite (else the whole message is invalid and
//!    the robot stops); then every track is checked ([`filter_humans`]) and a bad one is
//!    *dropped* and counted ([`TrackDrops`]), not the whole message: a NaN, out-of-range or
//!    impossibly fast track ([`validate_track`]) has no position or motion worth planning
//!    around, and one tracker glitch must not stop the robot among the good tracks (issue 9;
//!    until then one bad track invalidated its batch). Tracks below `min_track_confidence`
//!    and, with `drop_occluded_tracks`, occluded ones are dropped and counted too;
//! 2. at decision time each position is moved forward by `velocity · (now − stamp)`
//!    ([`predict_position`]; constant velocity, as the lookahead of DESIGN §3 assumes);
//! 3. the `max_humans` nearest by surface distance to the robot are kept, nearest first, ties
//!    by input order ([`select_nearest`]).

use super::config::NavConfig;
use super::error::NavError;
use super::input::{HumanTrack, HumansInput};
use crate::geometry::Vec2;

/// Largest radius accepted on a track, m; a larger one is a tracker fault, not a person.
pub const MAX_TRACK_RADIUS: f64 = 5.0;

fn invalid(id: u64, field: &str, value: f64) -> NavError {
    NavError::InvalidInput {
        what: format!("humans[id={id}].{field}"),
        value,
    }
}

/// Checks one track's values: finite stamp, position and velocity; radius (when given)
/// finite and in `(0, MAX_TRACK_RADIUS]`; confidence (when given) in `[0, 1]`; speed at most
/// `max_human_speed` (m/s).
pub fn validate_track(t: &HumanTrack, max_human_speed: f64) -> Result<(), NavError> {
    let fields = [
        ("stamp", t.stamp),
        ("position.x", t.position.x),
        ("position.y", t.position.y),
        ("velocity.x", t.velocity.x),
        ("velocity.y", t.velocity.y),
    ];
    for (field, value) in fields {
        if !value.is_finite() {
            return Err(invalid(t.id, field, value));
        }
    }
    if let Some(r) = t.radius {
        if !(r > 0.0 && r <= MAX_TRACK_RADIUS) {
            return Err(invalid(t.id, "radius", r));
        }
    }
    if let Some(c) = t.confidence {
        if !(0.0..=1.0).contains(&c) {
            return Err(invalid(t.id, "confidence", c));
        }
    }
    let speed = t.velocity.norm();
    if speed > max_human_speed {
        return Err(invalid(t.id, "speed", speed));
    }
    Ok(())
}

/// What [`filter_humans`] dropped from one batch, by reason.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrackDrops {
    /// Tracks with an invalid value ([`validate_track`]).
    pub invalid: usize,
    /// Tracks with a confidence below `min_track_confidence`.
    pub low_confidence: usize,
    /// Occluded tracks, with `drop_occluded_tracks`.
    pub occluded: usize,
    /// Why the first invalid track was dropped (for the log).
    pub first_invalid: Option<NavError>,
}

impl TrackDrops {
    /// All tracks dropped.
    pub fn total(&self) -> usize {
        self.invalid + self.low_confidence + self.occluded
    }

    /// Adds `other`'s counts (keeps the first invalid reason seen).
    pub fn add(&mut self, other: &TrackDrops) {
        self.invalid += other.invalid;
        self.low_confidence += other.low_confidence;
        self.occluded += other.occluded;
        if self.first_invalid.is_none() {
            self.first_invalid.clone_from(&other.first_invalid);
        }
    }
}

/// Checks a batch and drops its bad tracks in place (stage 1 of the module docs): a
/// non-finite header stamp is an error (the whole message is invalid); an invalid track,
/// one below `config.min_track_confidence`, and (with `config.drop_occluded_tracks`) an
/// occluded one are removed and counted. An empty batch is valid.
///
/// ```
/// use camrl::nav::{filter_humans, HumanTrack, HumansInput, NavConfig};
/// use camrl::geometry::vec2;
/// let walker = HumanTrack::at(1, vec2(2.0, 0.0), vec2(1.0, 0.0), 4.0);
/// let glitch = HumanTrack::at(2, vec2(3.0, 0.0), vec2(40.0, 0.0), 4.0);
/// let mut batch = HumansInput { stamp: 4.0, humans: vec![walker, glitch] };
/// let drops = filter_humans(&mut batch, &NavConfig::default()).unwrap();
/// assert_eq!((drops.invalid, batch.humans.len(), batch.humans[0].id), (1, 1, 1));
/// ```
pub fn filter_humans(batch: &mut HumansInput, config: &NavConfig) -> Result<TrackDrops, NavError> {
    if !batch.stamp.is_finite() {
        return Err(NavError::InvalidInput {
            what: "humans.stamp".into(),
            value: batch.stamp,
        });
    }
    let mut drops = TrackDrops::default();
    batch.humans.retain(|t| {
        if let Err(e) = validate_track(t, config.max_human_speed) {
            drops.invalid += 1;
            if drops.first_invalid.is_none() {
                drops.first_invalid = Some(e);
            }
            false
        } else if t
            .confidence
            .is_some_and(|c| c < config.min_track_confidence)
        {
            drops.low_confidence += 1;
            false
        } else if t.occluded && config.drop_occluded_tracks {
            drops.occluded += 1;
            false
        } else {
            true
        }
    });
    Ok(drops)
}

/// Where the track's human is at time `at` (ROS clock, s) under constant velocity, odom
/// frame, m: `position + velocity · (at − stamp)`.
///
/// ```
/// use camrl::nav::{predict_position, HumanTrack};
/// use camrl::geometry::vec2;
/// let t = HumanTrack::at(1, vec2(1.0, 0.0), vec2(0.0, 2.0), 4.0);
/// assert_eq!(predict_position(&t, 4.25), vec2(1.0, 0.5));
/// ```
pub fn predict_position(t: &HumanTrack, at: f64) -> Vec2 {
    t.position + t.velocity * (at - t.stamp)
}

/// Fills `kept` with the indices into `positions` of the (at most) `max` humans nearest to
/// `robot`, nearest first by surface distance `|p − robot| − radius`; equal distances keep
/// input order. `positions` and `radii` are parallel slices.
pub fn select_nearest(
    robot: Vec2,
    positions: &[Vec2],
    radii: &[f64],
    max: usize,
    kept: &mut Vec<usize>,
) {
    kept.clear();
    kept.extend(0..positions.len().min(radii.len()));
    // INVARIANT: every index in `kept` is below both lengths (the range above).
    let surface = |i: usize| (positions[i] - robot).norm() - radii[i];
    // Stable sort: ties keep input order, so the selection is deterministic.
    kept.sort_by(|&a, &b| surface(a).total_cmp(&surface(b)));
    kept.truncate(max);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;

    fn track(id: u64, x: f64, y: f64) -> HumanTrack {
        HumanTrack::at(id, vec2(x, y), vec2(0.0, 0.0), 1.0)
    }

    #[test]
    fn nan_or_absurd_values_are_invalid() {
        let ok = track(3, 1.0, 2.0);
        assert_eq!(validate_track(&ok, 5.0), Ok(()));
        let nan = HumanTrack {
            velocity: vec2(f64::NAN, 0.0),
            ..ok
        };
        assert!(matches!(
            validate_track(&nan, 5.0),
            Err(NavError::InvalidInput { ref what, .. }) if what == "humans[id=3].velocity.x"
        ));
        let fast = HumanTrack {
            velocity: vec2(6.0, 8.0),
            ..ok
        };
        assert_eq!(
            validate_track(&fast, 5.0),
            Err(NavError::InvalidInput {
                what: "humans[id=3].speed".into(),
                value: 10.0
            })
        );
        for r in [0.0, -0.3, 6.0, f64::NAN] {
            assert!(
                validate_track(
                    &HumanTrack {
                        radius: Some(r),
                        ..ok
                    },
                    5.0
                )
                .is_err(),
                "radius {r}"
            );
        }
        assert_eq!(
            validate_track(
                &HumanTrack {
                    radius: Some(0.4),
                    ..ok
                },
                5.0
            ),
            Ok(())
        );
    }

    #[test]
    fn bad_tracks_are_dropped_and_counted_and_only_a_bad_stamp_invalidates_the_batch() {
        let cfg = NavConfig::default();
        let mut empty = HumansInput {
            stamp: 1.0,
            humans: vec![],
        };
        assert_eq!(filter_humans(&mut empty, &cfg), Ok(TrackDrops::default()));
        let mut nan = track(9, 0.0, 0.0);
        nan.position.y = f64::INFINITY;
        let fast = HumanTrack {
            velocity: vec2(6.0, 0.0),
            ..track(8, 1.0, 1.0)
        };
        let huge = HumanTrack {
            radius: Some(6.0),
            ..track(7, 1.0, 2.0)
        };
        let odd_confidence = HumanTrack {
            confidence: Some(1.5),
            ..track(6, 1.0, 3.0)
        };
        let mut batch = HumansInput {
            stamp: 1.0,
            humans: vec![
                track(1, 0.0, 1.0),
                nan,
                fast,
                huge,
                odd_confidence,
                track(2, 0.0, 2.0),
            ],
        };
        let drops = filter_humans(&mut batch, &cfg).expect("a valid batch");
        assert_eq!((drops.invalid, drops.total()), (4, 4));
        assert_eq!(
            drops.first_invalid,
            Some(NavError::InvalidInput {
                what: "humans[id=9].position.y".into(),
                value: f64::INFINITY
            })
        );
        let ids: Vec<u64> = batch.humans.iter().map(|t| t.id).collect();
        assert_eq!(ids, vec![1, 2], "the good tracks, in order");
        let mut nan_stamp = HumansInput {
            stamp: f64::NAN,
            humans: vec![track(1, 0.0, 1.0)],
        };
        assert!(filter_humans(&mut nan_stamp, &cfg).is_err());
    }

    #[test]
    fn confidence_and_occlusion_thresholds_drop_what_they_say() {
        let tracks = || {
            vec![
                HumanTrack {
                    confidence: Some(0.2),
                    ..track(1, 0.0, 1.0)
                },
                HumanTrack {
                    confidence: Some(0.5),
                    ..track(2, 0.0, 2.0)
                },
                HumanTrack {
                    occluded: true,
                    confidence: Some(0.9),
                    ..track(3, 0.0, 3.0)
                },
                // No confidence in the message type (people input without reliability): kept.
                track(4, 0.0, 4.0),
            ]
        };
        let ids = |cfg: &NavConfig| {
            let mut b = HumansInput {
                stamp: 1.0,
                humans: tracks(),
            };
            let drops = filter_humans(&mut b, cfg).expect("valid");
            let ids: Vec<u64> = b.humans.iter().map(|t| t.id).collect();
            (ids, drops.low_confidence, drops.occluded)
        };
        // Defaults: every track is kept (confidence ≥ 0, occluded tracks are people too).
        assert_eq!(ids(&NavConfig::default()), (vec![1, 2, 3, 4], 0, 0));
        let strict = NavConfig {
            min_track_confidence: 0.5,
            drop_occluded_tracks: true,
            ..NavConfig::default()
        };
        // 0.5 itself is kept (below drops).
        assert_eq!(ids(&strict), (vec![2, 4], 1, 1));
    }

    #[test]
    fn prediction_moves_by_velocity_times_elapsed_time() {
        let t = HumanTrack {
            velocity: vec2(1.0, -2.0),
            ..track(1, 0.0, 0.0)
        };
        assert_eq!(predict_position(&t, 1.5), vec2(0.5, -1.0));
        assert_eq!(predict_position(&t, 1.0), vec2(0.0, 0.0));
    }

    #[test]
    fn selection_keeps_the_nearest_first_by_surface_distance() {
        let positions = [
            vec2(5.0, 0.0),
            vec2(1.0, 0.0),
            vec2(0.0, 3.0),
            vec2(-2.0, 0.0),
        ];
        // The human at 3 m is large: surface distance 3 − 1.5 = 1.5 < 2 − 0.3.
        let radii = [0.3, 0.3, 1.5, 0.3];
        let mut kept = Vec::new();
        select_nearest(vec2(0.0, 0.0), &positions, &radii, 3, &mut kept);
        assert_eq!(kept, vec![1, 2, 3]);
        select_nearest(vec2(0.0, 0.0), &positions, &radii, 10, &mut kept);
        assert_eq!(kept, vec![1, 2, 3, 0]);
        // Ties keep input order.
        select_nearest(
            vec2(0.0, 0.0),
            &[vec2(1.0, 0.0), vec2(-1.0, 0.0)],
            &[0.3, 0.3],
            1,
            &mut kept,
        );
        assert_eq!(kept, vec![0]);
    }
}
