//! The goal check and the "is this a new goal?" rule.
//!
//! 1. The goal is reached when the robot's centre is strictly closer than `goal_tolerance` to
//!    it (the simulator's rule, DESIGN §2: within the robot radius). Both positions are in the
//!    odom frame, so no base-frame plan can fake a goal-reached (RPP's frame-mixing bug).
//! 2. Once reached the navigator stays stopped until a *new* goal arrives: a re-published goal
//!    at the same position (a simulator refreshing it against the timeout) only refreshes its
//!    age, so a robot at the goal does not restart and oscillate on the tolerance circle.

use crate::geometry::Vec2;

/// Two goals closer than this are the same goal, m.
pub const SAME_GOAL_DISTANCE: f64 = 1e-6;

/// Whether `robot` (odom frame, m) is strictly within `tolerance` (m) of `goal` (odom frame).
///
/// ```
/// use camrl::nav::goal_reached;
/// use camrl::geometry::vec2;
/// assert!(goal_reached(vec2(0.0, 4.8), vec2(0.0, 5.0), 0.3));
/// assert!(!goal_reached(vec2(0.0, 4.6), vec2(0.0, 5.0), 0.3));
/// ```
pub fn goal_reached(robot: Vec2, goal: Vec2, tolerance: f64) -> bool {
    (goal - robot).norm() < tolerance
}

/// Whether `next` is a different goal from `current` (farther than [`SAME_GOAL_DISTANCE`]).
pub fn is_new_goal(current: Option<Vec2>, next: Vec2) -> bool {
    match current {
        None => true,
        Some(c) => (next - c).norm() > SAME_GOAL_DISTANCE,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;

    #[test]
    fn reached_is_strictly_inside_the_tolerance() {
        assert!(goal_reached(vec2(1.0, 1.0), vec2(1.0, 1.0), 0.3));
        assert!(goal_reached(vec2(0.0, 0.0), vec2(0.29, 0.0), 0.3));
        assert!(!goal_reached(vec2(0.0, 0.0), vec2(0.3, 0.0), 0.3));
        assert!(!goal_reached(vec2(0.0, 0.0), vec2(f64::NAN, 0.0), 0.3));
    }

    #[test]
    fn republished_goal_is_not_new() {
        assert!(is_new_goal(None, vec2(0.0, 0.0)));
        assert!(!is_new_goal(Some(vec2(1.0, 2.0)), vec2(1.0, 2.0)));
        assert!(is_new_goal(Some(vec2(1.0, 2.0)), vec2(1.0, 2.01)));
    }
}
