//! Velocity limits of a holonomic base, shared by the navigator (which applies them to every
//! command) and the policy's lookahead (which, given them, only proposes velocities the base
//! can reach in one step).
//!
//! [`limit_velocity`]: the target is capped to the planar speed `max_speed`, so is the
//! reference (the last command), and the change from the reference is clamped to a disc of
//! radius `max_dv = max_accel · Δt`. Both ends lie in the speed disc, which is convex, so the
//! result keeps both limits exactly.

use super::Vec2;

/// `v` scaled down to planar speed `max_speed` when faster, m/s; unchanged otherwise (a NaN
/// input stays NaN, for the caller's finiteness check).
///
/// ```
/// use camrl::geometry::cap_speed;
/// use camrl::geometry::vec2;
/// assert!((cap_speed(vec2(3.0, 4.0), 1.0) - vec2(0.6, 0.8)).norm() < 1e-12);
/// ```
pub fn cap_speed(v: Vec2, max_speed: f64) -> Vec2 {
    let speed = v.norm();
    if speed > max_speed {
        v * (max_speed / speed)
    } else {
        v
    }
}

/// `target`, moved toward from `reference` by at most `max_dv` (m/s): the velocity-vector
/// change per command is clamped to a disc, so the direction of the change is kept.
pub fn limit_accel(target: Vec2, reference: Vec2, max_dv: f64) -> Vec2 {
    reference + cap_speed(target - reference, max_dv)
}

/// The command velocity, odom frame, m/s: `target` capped at `max_speed` and within `max_dv`
/// of the (capped) `reference` (see the module docs for the order and why it keeps both).
pub fn limit_velocity(target: Vec2, reference: Vec2, max_speed: f64, max_dv: f64) -> Vec2 {
    let target = cap_speed(target, max_speed);
    let reference = cap_speed(reference, max_speed);
    limit_accel(target, reference, max_dv)
}
