//! Layer `nodes`: the two ROS 2 applications of camrl, each in its own folder, built on the
//! generic [`crate::ros`] layer, the pure [`crate::nav`] core and the simulator.
//!
//! - [`nav`]: `camrl_nav`, tracked humans + odometry + goal → `cmd_vel`, markers and
//!   diagnostics, every decision by [`crate::nav::Navigator`]; its parameter table, input and
//!   output conversions, the tick schedule, the control thread, and the offline bag replay
//!   through the same schedule and parameters.
//! - [`crowd_sim`]: `camrl_crowd_sim`, the simulated crowd and robot base of the closed loop:
//!   its parameter table, the messages it publishes, the lockstep and free-running drivers,
//!   the in-process reference of the closed loop, and bag recording.
//!
//! Owns: what the two programs do with the ROS plumbing. Does not own: message mirrors,
//! names, parameters, QoS, participants or time (`ros`), the bag file format (`bag`), the
//! navigation core (`nav`) or the simulator (`sim`).
//!
//! Each node exposes a start function that takes a `ros2_client::Context` (built by
//! [`crate::ros::DdsConfig::context`], loopback by default) so that tests and benchmarks run
//! nodes in-process; the bins in `src/bin/` wrap them with [`crate::ros::startup`].

pub mod crowd_sim;
pub mod nav;

/// The fixed frame of odometry, humans and goals (REP-105), default `odom`. The simulator's
/// world frame *is* this frame.
pub const ODOM_FRAME: &str = "odom";
/// The robot's body frame (REP-105), default `base_link`.
pub const BASE_FRAME: &str = "base_link";
