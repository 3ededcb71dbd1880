//! Angles: wrapping and headings.

use super::Vec2;
use std::f64::consts::PI;

/// Wraps an angle to `(-π, π]`, radians.
pub fn wrap_angle(a: f64) -> f64 {
    let mut w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w <= -PI {
        w += 2.0 * PI;
    }
    w
}

/// Heading of a velocity, radians; `fallback` when the velocity is (numerically) zero, so a
/// stopped agent keeps the heading it had.
pub fn heading_of(v: &Vec2, fallback: f64) -> f64 {
    if v.norm_squared() < 1e-12 {
        fallback
    } else {
        v.y.atan2(v.x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_maps_into_half_open_interval() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-12);
        assert!((wrap_angle(-2.0 * PI + 0.1) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn heading_keeps_fallback_when_stopped() {
        assert_eq!(heading_of(&Vec2::zeros(), 1.25), 1.25);
        assert!((heading_of(&Vec2::new(0.0, 2.0), 0.0) - PI / 2.0).abs() < 1e-12);
    }
}
