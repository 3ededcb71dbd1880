//! Distances to segments, the basis of the swept collision check.
//!
//! Two discs moving at constant velocity during a step come closest where the segment of
//! their *relative* position passes nearest the origin. Checking only end-of-step positions
//! misses a fast human that passes through the robot within one 0.25 s step (a 3 m/s human
//! moves 0.75 m, more than the 0.6 m sum of radii).

use super::Vec2;

/// Distance from point `p` to the segment `a`–`b`, metres.
pub fn point_segment_distance(p: &Vec2, a: &Vec2, b: &Vec2) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 <= f64::EPSILON {
        return (p - a).norm();
    }
    let t = ((p - a).dot(&ab) / len2).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

/// Smallest centre distance between two points moving linearly from `a0` to `a1` and from
/// `b0` to `b1` over the same interval, metres.
pub fn swept_min_distance(a0: &Vec2, a1: &Vec2, b0: &Vec2, b1: &Vec2) -> f64 {
    let rel0 = b0 - a0;
    let rel1 = b1 - a1;
    point_segment_distance(&Vec2::zeros(), &rel0, &rel1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_segment_distance_projects_inside_and_clamps_outside() {
        let a = Vec2::new(0.0, 0.0);
        let b = Vec2::new(2.0, 0.0);
        assert!((point_segment_distance(&Vec2::new(1.0, 1.0), &a, &b) - 1.0).abs() < 1e-12);
        assert!((point_segment_distance(&Vec2::new(3.0, 0.0), &a, &b) - 1.0).abs() < 1e-12);
        assert!((point_segment_distance(&Vec2::new(-3.0, 4.0), &a, &b) - 5.0).abs() < 1e-12);
        assert!((point_segment_distance(&Vec2::new(1.0, 1.0), &a, &a) - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn swept_distance_sees_a_pass_through_that_endpoints_miss() {
        // Robot still at the origin; a human crosses from x = -1 to x = +1 in one step.
        let r = Vec2::zeros();
        let d = swept_min_distance(&r, &r, &Vec2::new(-1.0, 0.1), &Vec2::new(1.0, 0.1));
        assert!((d - 0.1).abs() < 1e-12);
        // The end positions alone are 1.005 m apart.
        assert!((Vec2::new(1.0, 0.1) - r).norm() > 1.0);
    }
}
