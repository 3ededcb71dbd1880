//! The control thread's one input: the [`Event`]s that the subscription tasks, the
//! parameter callback and the lifecycle callbacks send it over a bounded channel.
//!
//! Its own file because four producers (`subscriptions.rs`, `param_updates.rs`,
//! `lifecycle.rs`, `navigate_action.rs`) and one consumer (`apply.rs`) share it: it is the
//! protocol between the async side and the thread.

use crate::nav::{GoalInput, HumansInput, InputKind, OdomInput};
use crate::ros::msgs::geometry_msgs::TransformStamped;

use super::super::lifecycle::Gate;
use super::super::navigate_action::ActionGoalId;
use super::super::params::NavNodeConfig;

/// What the subscription tasks (and the parameter, lifecycle and action callbacks) send to
/// the control thread.
#[derive(Debug)]
pub(in crate::nodes::nav) enum Event {
    /// A converted odometry message; `stamp_ns` is its header stamp.
    Odom {
        input: OdomInput,
        stamp_ns: i64,
        received: f64,
    },
    /// A converted humans message, positions and velocities in `frame`.
    Humans {
        input: HumansInput,
        frame: String,
        stamp_ns: i64,
        received: f64,
    },
    /// A converted goal, its position in `frame`.
    Goal {
        input: GoalInput,
        frame: String,
        received: f64,
    },
    /// A `NavigateToPose` goal the action server accepted: converted as a `goal_pose`
    /// message, and from now on the goal.
    ActionGoal {
        id: ActionGoalId,
        input: GoalInput,
        frame: String,
        received: f64,
    },
    /// A cancel request the action server accepted for the goal `id`.
    ActionCancel { id: ActionGoalId },
    /// The transforms of one `/tf` (or, `is_static`, `/tf_static`) message.
    Transforms {
        transforms: Vec<TransformStamped>,
        is_static: bool,
    },
    /// A message of `input` the node could not use; `stamp_ns` when it decoded.
    Rejected {
        input: InputKind,
        reason: String,
        stamp_ns: Option<i64>,
        received: f64,
    },
    /// A validated new configuration (a dynamic parameter changed).
    Config(Box<NavNodeConfig>),
    /// A lifecycle transition gates the commands (`lifecycle.rs`).
    Lifecycle(Gate),
    /// Stop the thread.
    Shutdown,
}
