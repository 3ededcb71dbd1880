//! Layer `nav`: the pure navigation core shared by the live node, bag replay and the
//! closed-loop tests (DESIGN §1, §6). No ROS, tch or DDS types: plain inputs in, a plain
//! base-frame [`Command`] out, every time given by the caller.
//!
//! It owns input buffering and validation, staleness (two clocks), the goal check, human
//! selection and prediction, the velocity limits and the "one zero, then silence" output
//! rule. It does not own message conversion (`nodes/nav/inputs.rs`), parameter names
//! (`nodes/nav/params.rs`), publishing, or the policy itself (any [`crate::sim::RobotPolicy`]: the
//! learned CAM-RL lookahead, or [`crate::sim::OrcaRobot`]).
//!
//! Data flow of one control period:
//! 1. the caller converts messages into [`OdomInput`], [`HumansInput`] and [`GoalInput`] and
//!    hands them over with their steady receive time ([`Navigator::set_odom`], …); invalid
//!    values are rejected on arrival and block planning, except a bad track, which is dropped
//!    from its batch and counted ([`filter_humans`]);
//! 2. every `control_period` the caller calls [`Navigator::tick`] with [`NavTime`] (ROS and
//!    steady clock);
//! 3. [`Navigator::plan`] checks freshness ([`check_fresh`]), the goal ([`goal_reached`]),
//!    predicts and selects humans ([`predict_position`], [`select_nearest`]), builds the
//!    odom-frame joint state and asks the policy;
//! 4. the velocity is limited ([`limit_velocity`]) and rotated into the base frame
//!    ([`odom_to_base`]);
//! 5. the [`TickOutput`] says what to publish ([`TickAction`]), why not, the per-human
//!    attention and the planning time.
//!
//! Frames: `*_odom` is the odom frame (REP-105, fixed), `*_base` the robot's `base_link`.
//!
//! Decisions the design leaves open (defaults are on the [`NavConfig`] fields):
//! - **Two clocks.** Staleness is the larger of the steady-clock age (since receipt) and the
//!   stamp age (ROS clock); a stamp more than the timeout ahead is [`NavError::ClockSkew`].
//! - **Invalid input blocks.** A NaN/∞ or absurd message is rejected on arrival *and* replaces
//!   the previous one, so the robot stops instead of driving on the last good message until it
//!   goes stale. A bad *track* is dropped and counted instead (issue 9): it has no usable
//!   position or motion, and one tracker glitch must not stop the robot for the whole batch.
//! - **Goal staleness** uses its own `goal_timeout`: by default `inf`, so a goal sent once
//!   (RViz's "2D Goal Pose", a bag with one goal) stays valid until reached or replaced; a
//!   finite value opts in to the freshness check for planners that stream their goal (DESIGN
//!   §6 had `input_timeout`; issue 9). A reached goal latches until a goal at another
//!   position, or one stamped earlier (simulator reset), arrives.
//! - **Acceleration reference**: the last command while commanding; after any stop the
//!   measured odometry velocity (the base is no longer following the old command). Both the
//!   policy output and the reference are speed-capped first, so both limits hold exactly.
//! - **Selection and prediction**: humans are predicted to `now.stamp`, then the
//!   `max_humans` nearest by surface distance are kept, nearest first; every kept track's own
//!   stamp must be fresh too.
//! - **The robot is not predicted**: its state is the odometry as received (fresh within
//!   `input_timeout`).

mod config;
mod error;
mod goal;
mod input;
mod limits;
mod navigator;
mod output;
mod tracking;
mod watchdog;

pub use config::NavConfig;
pub use error::{ConfigError, InputKind, NavError};
pub use goal::{goal_reached, is_new_goal, SAME_GOAL_DISTANCE};
pub use input::{GoalInput, HumanTrack, HumansInput, OdomInput};
pub use limits::{base_to_odom, cap_speed, limit_accel, limit_velocity, odom_to_base};
pub use navigator::Navigator;
pub use output::{Command, HumanAttention, InputAges, TickAction, TickOutput};
pub use tracking::{
    filter_humans, predict_position, select_nearest, validate_track, TrackDrops, MAX_TRACK_RADIUS,
};
pub use watchdog::{check_fresh, input_age, InputTimes, NavTime};
