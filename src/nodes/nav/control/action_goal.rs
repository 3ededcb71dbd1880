//! The control thread's side of the `navigate_to_pose` action: which goal is the action's,
//! its feedback, and when and how it ends.
//!
//! The action adds no second goal path: an accepted goal goes through
//! [`Control::take_goal`] exactly as a `goal_pose` message, and this file only watches what
//! the navigator then does with it:
//! 1. [`Control::start_action_goal`]: a running action goal is aborted (preempted, as Nav2's
//!    servers do), the new one becomes the goal; one with a non-finite position (or one the
//!    navigator refuses) is aborted at once with the reason as `error_msg`;
//! 2. after every decision ([`Control::after_tick_action`], rules in
//!    [`ActionGoal::after_tick`]): once the navigator holds the goal (in odom, or
//!    transformed into it once), the goal reached → succeeded, otherwise feedback (distance
//!    remaining, elapsed time, …) at most every [`FEEDBACK_PERIOD`]; a goal in a frame that
//!    never transforms into odom within [`UNKNOWN_FRAME_GRACE`] → aborted (unknown frame);
//! 3. [`Control::cancel_action_goal`]: the goal is forgotten, the robot gets a zero (one
//!    `cmd_vel` at once, outside lockstep) → canceled;
//! 4. a goal on `goal_pose`, deactivation, shutdown or the end of the thread abort it
//!    ([`Control::end_action_goal`]).
//!
//! A stale input, a transform that goes missing after the first, or a policy failure stop
//! the robot but do not end the goal: the node resumes when the input returns, as it does
//! for a `goal_pose` goal.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use tokio::sync::mpsc::UnboundedSender;

use super::super::navigate_action::{ActionGoalId, ActionUpdate, GoalEnd};
use super::Control;
use crate::nav::{Command, GoalInput, NavTime, OdomInput};
use crate::ros::msgs::builtin_interfaces::Duration;
use crate::ros::msgs::geometry_msgs::{Point, Pose, PoseStamped, Quaternion};
use crate::ros::msgs::nav2_msgs::NavigateToPoseFeedback;
use crate::ros::msgs::std_msgs::Header;
use crate::ros::time_from_secs;

/// Least time between two feedback messages of a goal, s (steady clock): once per decision
/// at the default `control_period`, and bounded in lockstep, where decisions come as fast
/// as the simulator steps.
pub(in crate::nodes::nav) const FEEDBACK_PERIOD: f64 = 0.2;

/// Below this speed, m/s, the time remaining is reported as zero (Nav2's rule: no estimate
/// from a robot standing still).
const MIN_SPEED_FOR_ESTIMATE: f64 = 0.01;

/// The control thread's link to the action server task.
pub(in crate::nodes::nav) struct ActionLink {
    /// Feedback and ends of goals.
    pub updates: UnboundedSender<ActionUpdate>,
    /// Whether the node is `active` (the server rejects goals while it is not); kept equal
    /// to the control thread's `commands_enabled`.
    pub enabled: Arc<AtomicBool>,
}

/// How long a goal in another frame may wait for its first transform into odom, s (steady
/// clock), before it is aborted as a goal in an unknown frame.
pub(in crate::nodes::nav) const UNKNOWN_FRAME_GRACE: f64 = 2.0;

/// The running action goal.
#[derive(Debug, Clone)]
pub(super) struct ActionGoal {
    id: ActionGoalId,
    /// Steady time of acceptance, s.
    accepted: f64,
    /// Steady time of the last feedback, s.
    last_feedback: Option<f64>,
    /// The goal's frame, for the message of an unknown frame.
    frame: String,
    /// Whether the navigator holds this goal (in odom, or transformed into it once): until
    /// then its goal and goal-reached latch are the previous goal's.
    held: bool,
}

/// What [`Control::after_tick_action`] does with the running goal after a decision.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum AfterTick {
    /// Nothing (yet): feedback not due, or nothing true to report.
    Wait,
    /// Publish feedback now.
    Feedback,
    /// The goal was reached.
    Succeed,
    /// The goal cannot be driven to (why).
    Abort(String),
}

impl ActionGoal {
    /// A goal accepted at steady time `accepted` in `frame`.
    pub(super) fn new(id: ActionGoalId, accepted: f64, frame: String) -> Self {
        Self {
            id,
            accepted,
            last_feedback: None,
            frame,
            held: false,
        }
    }

    /// The step after a decision at steady time `now` (pure: the rules of the module docs).
    /// `held`: the navigator holds this goal now; `reached`: its goal-reached latch; `pose`:
    /// a robot pose is known.
    pub(super) fn after_tick(
        &mut self,
        now: f64,
        held: bool,
        reached: bool,
        pose: bool,
    ) -> AfterTick {
        self.held |= held;
        if !self.held {
            if now - self.accepted >= UNKNOWN_FRAME_GRACE {
                return AfterTick::Abort(format!(
                    "invalid goal: no transform from frame {:?} into odom within {UNKNOWN_FRAME_GRACE} s (unknown frame?)",
                    self.frame
                ));
            }
            // The navigator's goal and latch are still the previous goal's.
            return AfterTick::Wait;
        }
        if reached {
            return AfterTick::Succeed;
        }
        if !pose
            || self
                .last_feedback
                .is_some_and(|at| now - at < FEEDBACK_PERIOD)
        {
            return AfterTick::Wait;
        }
        self.last_feedback = Some(now);
        AfterTick::Feedback
    }
}

/// Why a goal (position `input`, frame `frame`) cannot be taken at all, before it reaches
/// the navigator: a position that is not finite. (A frame is checked by its transform, see
/// [`ActionGoal::after_tick`].)
pub(super) fn invalid_goal(input: &GoalInput) -> Option<String> {
    (!(input.x.is_finite() && input.y.is_finite())).then(|| {
        format!(
            "invalid goal: position ({}, {}) is not finite",
            input.x, input.y
        )
    })
}

/// The feedback of a goal at `goal` (odom frame) for a robot at `odom`, `elapsed` s after
/// acceptance: the straight-line distance (the policy plans no path; Nav2 reports the path
/// length) and that distance over the current speed.
pub(super) fn navigation_feedback(
    odom: &OdomInput,
    goal: &GoalInput,
    elapsed: f64,
    odom_frame: &str,
) -> NavigateToPoseFeedback {
    let distance = (goal.x - odom.x).hypot(goal.y - odom.y);
    let speed = odom.vx.hypot(odom.vy);
    let remaining = if speed > MIN_SPEED_FOR_ESTIMATE {
        distance / speed
    } else {
        0.0
    };
    NavigateToPoseFeedback {
        current_pose: PoseStamped {
            header: Header {
                stamp: time_from_secs(odom.stamp),
                frame_id: odom_frame.to_string(),
            },
            pose: Pose {
                position: Point {
                    x: odom.x,
                    y: odom.y,
                    z: 0.0,
                },
                orientation: Quaternion::from_yaw(odom.yaw),
            },
        },
        navigation_time: Duration::from_secs_f64(elapsed.max(0.0)),
        estimated_time_remaining: Duration::from_secs_f64(remaining),
        number_of_recoveries: 0,
        distance_remaining: distance as f32,
    }
}

impl Control {
    /// Tells the action server task `update`; a closed link (the task ended) is only logged.
    fn send_action(&self, update: ActionUpdate) {
        if let Some(link) = &self.outputs.action {
            if link.updates.send(update).is_err() {
                log::debug!("camrl_nav: navigate_to_pose server gone; update dropped");
            }
        }
    }

    /// Keeps the action server's view of the lifecycle equal to `commands_enabled`.
    pub(super) fn share_enabled(&self) {
        if let Some(link) = &self.outputs.action {
            link.enabled.store(self.commands_enabled, Ordering::Release);
        }
    }

    /// Ends the running action goal (if any) with `end`.
    pub(super) fn end_action_goal(&mut self, end: GoalEnd) {
        if let Some(goal) = self.action_goal.take() {
            self.send_action(ActionUpdate::Finished { id: goal.id, end });
        }
    }

    /// An accepted `NavigateToPose` goal becomes the goal (step 1 of the module docs).
    pub(super) fn start_action_goal(
        &mut self,
        id: ActionGoalId,
        input: GoalInput,
        frame: String,
        received: f64,
    ) {
        self.end_action_goal(GoalEnd::Aborted(format!("preempted by {id}")));
        if !self.commands_enabled {
            // Accepted just before a deactivation reached the server.
            self.send_action(ActionUpdate::Finished {
                id,
                end: GoalEnd::Aborted("camrl_nav is not active".into()),
            });
            return;
        }
        if let Some(why) = invalid_goal(&input) {
            // The robot stops as for an invalid `goal_pose`: the previous goal is gone.
            self.frames.drop_goal();
            self.nav.clear_goal();
            self.count_invalid("invalid_goal", &why);
            self.send_action(ActionUpdate::Finished {
                id,
                end: GoalEnd::Aborted(why),
            });
            return;
        }
        // NOTE: set before the goal is taken: in lockstep, taking it may decide at once.
        self.action_goal = Some(ActionGoal::new(id, self.steady(), frame.clone()));
        if let Err(e) = self.take_goal(input, frame, received) {
            self.end_action_goal(GoalEnd::Aborted(format!("invalid goal: {e}")));
        }
    }

    /// A cancel request for `id` (step 3 of the module docs); a goal that already ended
    /// keeps its result.
    pub(super) fn cancel_action_goal(&mut self, id: ActionGoalId) {
        if self.action_goal.as_ref().map(|g| g.id) != Some(id) {
            return;
        }
        self.frames.drop_goal();
        self.nav.clear_goal();
        // In lockstep the next pair gets its zero: one `cmd_vel` per simulated step.
        if self.commands_enabled && !self.config.tick_on_input {
            let stamp = self.clock.now().as_secs_f64();
            self.publish_cmd(&Command::zero(stamp));
            // The zero was sent: the navigator's stop for the missing goal stays silent.
            self.nav.mark_stopped();
        }
        self.end_action_goal(GoalEnd::Canceled);
    }

    /// After a decision at `now`: success, feedback when due, or the end of a goal whose
    /// frame never transformed (step 2 of the module docs).
    pub(super) fn after_tick_action(&mut self, now: NavTime) {
        let held = self.frames.goal_held(&self.nav);
        let reached = self.nav.is_goal_reached();
        let pose = self.odom.is_some();
        let Some(goal) = self.action_goal.as_mut() else {
            return;
        };
        let (id, accepted) = (goal.id, goal.accepted);
        match goal.after_tick(now.steady, held, reached, pose) {
            AfterTick::Wait => {}
            AfterTick::Succeed => self.end_action_goal(GoalEnd::Succeeded),
            AfterTick::Abort(why) => {
                // The goal is dropped with its action: the robot stays stopped.
                self.frames.drop_goal();
                self.nav.clear_goal();
                self.count_invalid("invalid_goal", &why);
                self.end_action_goal(GoalEnd::Aborted(why));
            }
            AfterTick::Feedback => {
                // No feedback without a pose and a goal in odom: nothing true to report.
                let (Some(odom), Some(target)) = (self.odom, self.nav.goal().copied()) else {
                    return;
                };
                let feedback = navigation_feedback(
                    &odom,
                    &target,
                    now.steady - accepted,
                    &self.config.odom_frame,
                );
                self.send_action(ActionUpdate::Feedback {
                    id,
                    feedback: Box::new(feedback),
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn odom(x: f64, y: f64, vx: f64, vy: f64) -> OdomInput {
        OdomInput {
            stamp: 5.25,
            x,
            y,
            yaw: std::f64::consts::FRAC_PI_2,
            vx,
            vy,
            wz: 0.0,
        }
    }

    #[test]
    fn feedback_reports_distance_elapsed_time_and_time_at_the_current_speed() {
        let goal = GoalInput {
            stamp: 0.0,
            x: 3.0,
            y: 4.0,
        };
        let fb = navigation_feedback(&odom(0.0, 0.0, 0.3, 0.4), &goal, 2.5, "odom");
        assert_eq!(fb.distance_remaining, 5.0);
        assert_eq!(fb.navigation_time.to_nanos(), 2_500_000_000);
        // 5 m at 0.5 m/s.
        assert_eq!(fb.estimated_time_remaining.to_nanos(), 10_000_000_000);
        assert_eq!(fb.number_of_recoveries, 0);
        assert_eq!(fb.current_pose.header.frame_id, "odom");
        assert_eq!(fb.current_pose.header.stamp.to_nanos(), 5_250_000_000);
        let q = fb.current_pose.pose.orientation;
        assert!((q.z - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12 && q.w > 0.7);
    }

    fn goal(accepted: f64) -> ActionGoal {
        ActionGoal::new(ActionGoalId(7), accepted, "map".into())
    }

    #[test]
    fn feedback_comes_at_most_every_feedback_period() {
        let mut g = goal(10.0);
        assert_eq!(g.after_tick(10.0, true, false, true), AfterTick::Feedback);
        assert_eq!(g.after_tick(10.1, true, false, true), AfterTick::Wait);
        assert_eq!(
            g.after_tick(10.05 + FEEDBACK_PERIOD, true, false, true),
            AfterTick::Feedback
        );
        assert_eq!(g.after_tick(10.35, true, false, true), AfterTick::Wait);
        // No pose: nothing to report, and the next tick with a pose reports.
        let mut g = goal(0.0);
        assert_eq!(g.after_tick(1.0, true, false, false), AfterTick::Wait);
        assert_eq!(g.after_tick(1.05, true, false, true), AfterTick::Feedback);
    }

    #[test]
    fn success_is_the_navigators_goal_reached_once_it_holds_this_goal() {
        let mut g = goal(0.0);
        // Not yet held (a map goal before its first transform): the latch is the previous
        // goal's and must not end this one.
        assert_eq!(g.after_tick(0.5, false, true, true), AfterTick::Wait);
        assert_eq!(g.after_tick(0.6, true, false, true), AfterTick::Feedback);
        assert_eq!(g.after_tick(0.7, true, true, true), AfterTick::Succeed);
        // Once held it stays held through a transform outage: it waits, never aborts.
        let mut g = goal(0.0);
        assert_eq!(g.after_tick(0.1, true, false, true), AfterTick::Feedback);
        assert_eq!(
            g.after_tick(UNKNOWN_FRAME_GRACE + 5.0, false, false, true),
            AfterTick::Feedback
        );
    }

    #[test]
    fn a_goal_whose_frame_never_transforms_is_aborted_after_the_grace() {
        let mut g = goal(3.0);
        assert_eq!(
            g.after_tick(3.0 + UNKNOWN_FRAME_GRACE - 0.01, false, false, true),
            AfterTick::Wait
        );
        match g.after_tick(3.0 + UNKNOWN_FRAME_GRACE, false, false, true) {
            AfterTick::Abort(why) => {
                assert!(
                    why.contains("\"map\"") && why.contains("unknown frame"),
                    "{why}"
                )
            }
            other => panic!("expected an abort, got {other:?}"),
        }
    }

    #[test]
    fn non_finite_positions_are_invalid_goals() {
        let ok = GoalInput {
            stamp: 0.0,
            x: 1.0,
            y: -2.0,
        };
        assert_eq!(invalid_goal(&ok), None);
        for (x, y) in [
            (f64::NAN, 0.0),
            (0.0, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NAN),
        ] {
            let why = invalid_goal(&GoalInput { x, y, ..ok }).expect("invalid");
            assert!(why.starts_with("invalid goal"), "{why}");
        }
    }

    #[test]
    fn a_robot_standing_still_has_no_time_estimate() {
        let goal = GoalInput {
            stamp: 0.0,
            x: 1.0,
            y: 0.0,
        };
        let fb = navigation_feedback(&odom(0.0, 0.0, 0.005, 0.0), &goal, 0.0, "odom");
        assert_eq!(fb.distance_remaining, 1.0);
        assert_eq!(fb.estimated_time_remaining.to_nanos(), 0);
    }
}
