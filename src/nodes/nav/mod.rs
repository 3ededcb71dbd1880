//! `camrl_nav`: the CAM-RL crowd navigation node and its offline replay.
//!
//! Owns the node's parameter table ([`NAV_PARAMS`] → [`NavNodeConfig`]), the conversions of
//! its input messages into `nav` inputs ([`humans_input`], …) and of `nav` outputs into its
//! messages ([`twist_from_command`], [`markers_msg`], [`diagnostics_msg`]), the control
//! thread, the DDS node ([`NavNode`]) and [`replay`], which plays a bag through the same
//! [`crate::nav::Navigator`]. Does not own the navigation logic (`nav`) or any generic ROS
//! plumbing (`ros`).
//!
//! Data flow of the live node:
//! 1. [`NavNodeSetup`] turns `--ros-args` into a validated [`NavNodeConfig`] and resolved
//!    [`NavTopics`];
//! 2. [`build_policy`] makes the robot policy (a model file through
//!    [`crate::policy::load_policy`], or ORCA);
//! 3. [`NavNode::start`] (`node.rs`) subscribes (`subscriptions.rs`), converts every
//!    message (`inputs.rs`) and hands it to the control thread (`control/`), which ticks
//!    the navigator when the schedule says ([`TimerSchedule`] or [`Lockstep`],
//!    `schedule.rs`) and publishes what `outputs.rs` builds;
//! 4. beside the `goal_pose` subscription, the `navigate_to_pose` action server
//!    (`navigate_action.rs`, parameter `navigate_to_pose`) hands its goals and cancels to
//!    the control thread, which decides feedback and results (`control/action_goal.rs`) on
//!    the same goal path.
//!
//! As a managed node ([`gate_for`], `lifecycle.rs`) the lifecycle gates step 3's
//! `cmd_vel`: nothing until `activate` unless `autostart`, one zero on `deactivate` and
//! `shutdown`.
//!
//! A replay ([`replay`]) reads a node's parameters the same way ([`ReplayConfig::for_node`])
//! and ticks the same [`crate::nav::Navigator`] on the same schedule, on the bag's log time.

mod control;
mod frames;
mod inputs;
mod lifecycle;
mod navigate_action;
mod node;
mod outputs;
mod param_updates;
mod params;
mod replay;
mod schedule;
mod setup;
mod subscriptions;
mod throttle;

pub use frames::{goal_to_odom, humans_to_odom, FramedGoal};
pub use inputs::{
    check_frame, goal_input, humans_input, odom_input, people_input, person_id, ConvertError,
};
pub use lifecycle::{gate_for, Gate};
pub use node::NavNode;
pub use outputs::{
    age_value, command_from_twist, diagnostic_level, diagnostics_msg, markers_msg,
    twist_from_command, twist_stamped_from_command, DiagnosticsReport, MarkerScene,
};
pub use params::{
    params_with, Apply, InputFormat, NavNodeConfig, NavParam, NavParamsError, NavPolicyChoice,
    NAV_PARAMS, NAV_TABLE,
};
pub use replay::{replay, ReplayClock, ReplayConfig, ReplaySummary, ReplayTick, ReplayTopics};
pub use schedule::{pair_time, Lockstep, PairInput, TimerSchedule};
pub use setup::{build_policy, NavNodeError, NavNodeSetup, NavTopics, NODE_NAME};
