//! Velocity limits and frame rotation: pure functions of plain numbers (RPP's
//! `regulation_functions` without the ROS types). The limits themselves live in
//! [`crate::geometry`] (the policy's lookahead applies the same ones) and are re-exported here.
//!
//! How a policy velocity becomes a command ([`limit_velocity`]):
//! 1. the policy's odom-frame velocity is capped to the combined planar speed `max_speed`
//!    ([`cap_speed`]);
//! 2. so is the reference (the last command, or the measured velocity after a stop): a robot
//!    moving faster than the cap is brought under it, the speed cap winning over the
//!    acceleration limit;
//! 3. the change from the reference is clamped to a disc of radius `max_dv = max_accel · Δt`
//!    ([`limit_accel`]). Both ends lie in the speed disc, which is convex, so the result keeps
//!    both limits exactly;
//! 4. the caller rotates the result into the base frame ([`odom_to_base`]).

use crate::geometry::Vec2;

pub use crate::geometry::{cap_speed, limit_accel, limit_velocity};

/// A vector in the odom frame expressed in the base frame of a robot with heading `yaw`
/// (rad): the rotation by `−yaw`.
///
/// ```
/// use camrl::nav::odom_to_base;
/// use camrl::geometry::vec2;
/// // Robot facing +y (yaw 90°): moving +y in odom is moving forward (+x) in base.
/// let v = odom_to_base(vec2(0.0, 1.0), std::f64::consts::FRAC_PI_2);
/// assert!((v.x - 1.0).abs() < 1e-12 && v.y.abs() < 1e-12);
/// ```
pub fn odom_to_base(v_odom: Vec2, yaw: f64) -> Vec2 {
    let (s, c) = yaw.sin_cos();
    Vec2::new(c * v_odom.x + s * v_odom.y, -s * v_odom.x + c * v_odom.y)
}

/// A vector in the base frame of a robot with heading `yaw` (rad) expressed in the odom frame:
/// the rotation by `+yaw` (inverse of [`odom_to_base`]).
pub fn base_to_odom(v_base: Vec2, yaw: f64) -> Vec2 {
    let (s, c) = yaw.sin_cos();
    Vec2::new(c * v_base.x - s * v_base.y, s * v_base.x + c * v_base.y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn close(a: Vec2, b: Vec2) -> bool {
        (a - b).norm() < 1e-12
    }

    #[test]
    fn speed_cap_scales_only_fast_vectors() {
        assert!(close(cap_speed(vec2(3.0, 4.0), 1.0), vec2(0.6, 0.8)));
        assert_eq!(cap_speed(vec2(0.3, -0.4), 1.0), vec2(0.3, -0.4));
        assert_eq!(cap_speed(vec2(0.0, 0.0), 1.0), vec2(0.0, 0.0));
        assert!(cap_speed(vec2(f64::NAN, 0.0), 1.0).x.is_nan());
    }

    #[test]
    fn accel_limit_clamps_the_change_vector() {
        // From rest toward (1, 0) with 0.5 m/s per step.
        assert!(close(
            limit_accel(vec2(1.0, 0.0), vec2(0.0, 0.0), 0.5),
            vec2(0.5, 0.0)
        ));
        // Reversal (1,0) → (−1,0): one step of 0.5 toward it.
        assert!(close(
            limit_accel(vec2(-1.0, 0.0), vec2(1.0, 0.0), 0.5),
            vec2(0.5, 0.0)
        ));
        // Small change passes unchanged.
        assert!(close(
            limit_accel(vec2(0.9, 0.1), vec2(1.0, 0.0), 0.5),
            vec2(0.9, 0.1)
        ));
        // 90° turn at 1 m/s: change (−1, 1) has length √2, scaled to 0.5.
        let h = 0.5 / 2f64.sqrt();
        assert!(close(
            limit_accel(vec2(0.0, 1.0), vec2(1.0, 0.0), 0.5),
            vec2(1.0 - h, h)
        ));
    }

    #[test]
    fn limit_velocity_caps_a_fast_reference_first() {
        // Measured 2 m/s, cap 1 m/s, policy says 1 m/s the same way: 1 m/s at once.
        assert!(close(
            limit_velocity(vec2(1.0, 0.0), vec2(2.0, 0.0), 1.0, 0.5),
            vec2(1.0, 0.0)
        ));
        // Policy 3 m/s from rest: capped to 1, then 0.5 per step.
        assert!(close(
            limit_velocity(vec2(0.0, 3.0), vec2(0.0, 0.0), 1.0, 0.5),
            vec2(0.0, 0.5)
        ));
    }

    #[test]
    fn rotation_literals() {
        assert!(close(
            odom_to_base(vec2(0.0, 1.0), FRAC_PI_2),
            vec2(1.0, 0.0)
        ));
        assert!(close(
            odom_to_base(vec2(1.0, 0.0), FRAC_PI_2),
            vec2(0.0, -1.0)
        ));
        assert!(close(odom_to_base(vec2(1.0, 2.0), PI), vec2(-1.0, -2.0)));
        assert!(close(
            base_to_odom(vec2(1.0, 0.0), FRAC_PI_2),
            vec2(0.0, 1.0)
        ));
        let v = vec2(0.3, -0.7);
        assert!(close(base_to_odom(odom_to_base(v, 1.234), 1.234), v));
    }
}
