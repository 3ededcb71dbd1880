//! The goal check and the "is this a new goal?" rule.
//!
//! 1. The goal is reached when the robot's centre is strictly closer than `goal_tolerance` to
//!    it (the simulator's rule, DESIGN §2: within the robot radius). Both positions are in the
//!    odom frame, so no base-frame plan can fake a goal-reached (RPP's frame-mixing bug).
//! 2. Once reached the navigator stays stopped until a *new* goal arrives: a re-published goal
//!    at the same position (a simulator refreshing it against the timeout) only refreshes its
//!    age, so a robot at the goal does not restart and oscillate on the tolerance circle.
//! 3. A goal stamped *earlier* than the current one is new even at the same position: the ROS
//!    clock jumped back, i.e. the simulator started a new episode (every circle-crossing
//!    episode has the same goal (0, R), DESIGN §2).

use super::input::GoalInput;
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

/// Whether `next` starts a new goal after `current` (the stored valid goal, if any): its
/// position is farther than [`SAME_GOAL_DISTANCE`] from the current one, or its stamp is
/// earlier (the ROS clock jumped back).
pub fn is_new_goal(current: Option<&GoalInput>, next: &GoalInput) -> bool {
    match current {
        None => true,
        Some(c) => {
            (next.position_odom() - c.position_odom()).norm() > SAME_GOAL_DISTANCE
                || next.stamp < c.stamp
        }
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
    fn republished_goal_is_not_new_unless_the_clock_jumped_back() {
        let g = |stamp: f64, x: f64| GoalInput { stamp, x, y: 2.0 };
        assert!(is_new_goal(None, &g(1.0, 1.0)));
        assert!(!is_new_goal(Some(&g(1.0, 1.0)), &g(1.0, 1.0)));
        assert!(!is_new_goal(Some(&g(1.0, 1.0)), &g(3.0, 1.0)));
        assert!(is_new_goal(Some(&g(1.0, 1.0)), &g(3.0, 1.01)));
        assert!(is_new_goal(Some(&g(16.0, 1.0)), &g(0.0, 1.0)));
    }
}
