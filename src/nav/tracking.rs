//! Tracked humans: validation, prediction to the decision time, and the nearest-`max_humans`
//! selection.
//!
//! How a batch becomes the policy's humans:
//! 1. on arrival every track is checked ([`validate_humans`]): finite numbers, a sane radius,
//!    speed ≤ `max_human_speed`; one bad track invalidates the whole batch, because dropping it
//!    would hide a person from the planner;
//! 2. at decision time each position is moved forward by `velocity · (now − stamp)`
//!    ([`predict_position`]; constant velocity, as the lookahead of DESIGN §3 assumes);
//! 3. the `max_humans` nearest by surface distance to the robot are kept, nearest first, ties
//!    by input order ([`select_nearest`]).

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

/// Checks one track: finite stamp, position and velocity; radius (when given) finite and in
/// `(0, MAX_TRACK_RADIUS]`; speed at most `max_human_speed` (m/s).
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
    let speed = t.velocity.norm();
    if speed > max_human_speed {
        return Err(invalid(t.id, "speed", speed));
    }
    Ok(())
}

/// Checks a batch: a finite header stamp and every track ([`validate_track`]). An empty batch
/// is valid.
pub fn validate_humans(batch: &HumansInput, max_human_speed: f64) -> Result<(), NavError> {
    if !batch.stamp.is_finite() {
        return Err(NavError::InvalidInput {
            what: "humans.stamp".into(),
            value: batch.stamp,
        });
    }
    batch
        .humans
        .iter()
        .try_for_each(|t| validate_track(t, max_human_speed))
}

/// Where the track's human is at time `at` (ROS clock, s) under constant velocity, odom
/// frame, m: `position + velocity · (at − stamp)`.
///
/// ```
/// use camrl::nav::{predict_position, HumanTrack};
/// use camrl::geometry::vec2;
/// let t = HumanTrack { id: 1, position: vec2(1.0, 0.0), velocity: vec2(0.0, 2.0), radius: None, stamp: 4.0 };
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
        HumanTrack {
            id,
            position: vec2(x, y),
            velocity: vec2(0.0, 0.0),
            radius: None,
            stamp: 1.0,
        }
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
    fn one_bad_track_invalidates_the_batch_and_empty_is_valid() {
        let empty = HumansInput {
            stamp: 1.0,
            humans: vec![],
        };
        assert_eq!(validate_humans(&empty, 5.0), Ok(()));
        let mut bad = track(9, 0.0, 0.0);
        bad.position.y = f64::INFINITY;
        let batch = HumansInput {
            stamp: 1.0,
            humans: vec![track(1, 0.0, 1.0), bad],
        };
        assert!(validate_humans(&batch, 5.0).is_err());
        let nan_stamp = HumansInput {
            stamp: f64::NAN,
            humans: vec![],
        };
        assert!(validate_humans(&nan_stamp, 5.0).is_err());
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
