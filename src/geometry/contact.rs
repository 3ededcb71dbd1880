//! When two discs moving at constant velocity first touch: the check behind the lookahead's
//! collision horizon ([`crate::policy::LookaheadConfig::collision_horizon`]).

use super::Vec2;

/// The first time `t ∈ [0, horizon]` at which a point starting at `rel_pos` and moving at
/// `rel_vel` comes within `radius` of the origin (the relative motion of two discs whose radii
/// sum to `radius`), or `None` if it stays outside. Already within `radius`: `Some(0)`.
pub fn time_to_contact(rel_pos: &Vec2, rel_vel: &Vec2, radius: f64, horizon: f64) -> Option<f64> {
    let c = rel_pos.norm_squared() - radius * radius;
    if c <= 0.0 {
        return Some(0.0);
    }
    let a = rel_vel.norm_squared();
    let b = rel_pos.dot(rel_vel);
    // closing only if moving towards the origin; |p + v t|² = r² ⇔ a t² + 2 b t + c = 0
    if a <= f64::EPSILON || b >= 0.0 {
        return None;
    }
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let t = (-b - disc.sqrt()) / a;
    (t <= horizon).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_discs_touch_when_the_gap_closes() {
        // 5 m apart, closing at 2 m/s, radii sum 1 m: contact after 2 s.
        let t = time_to_contact(&Vec2::new(5.0, 0.0), &Vec2::new(-2.0, 0.0), 1.0, 10.0);
        assert!((t.unwrap() - 2.0).abs() < 1e-12);
        // ... but not within a 1.5 s horizon
        assert_eq!(
            time_to_contact(&Vec2::new(5.0, 0.0), &Vec2::new(-2.0, 0.0), 1.0, 1.5),
            None
        );
    }

    #[test]
    fn passing_separating_and_overlapping_cases() {
        // passes at 1.2 m > 1 m: no contact
        assert_eq!(
            time_to_contact(&Vec2::new(5.0, 1.2), &Vec2::new(-2.0, 0.0), 1.0, 10.0),
            None
        );
        // passes at 0.6 m: contact where |(5 − 2t, 0.6)| = 1, t = (5 − 0.8)/2
        let t = time_to_contact(&Vec2::new(5.0, 0.6), &Vec2::new(-2.0, 0.0), 1.0, 10.0).unwrap();
        assert!((t - 2.1).abs() < 1e-12, "{t}");
        // moving apart, or not moving
        assert_eq!(
            time_to_contact(&Vec2::new(5.0, 0.0), &Vec2::new(2.0, 0.0), 1.0, 10.0),
            None
        );
        assert_eq!(
            time_to_contact(&Vec2::new(5.0, 0.0), &Vec2::zeros(), 1.0, 10.0),
            None
        );
        // already touching
        assert_eq!(
            time_to_contact(&Vec2::new(0.5, 0.0), &Vec2::new(2.0, 0.0), 1.0, 10.0),
            Some(0.0)
        );
    }
}
