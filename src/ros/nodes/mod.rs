//! The camrl ROS 2 nodes: thin plumbing from validated parameters to the pure cores and
//! back to topics (STYLE §6: `params → Navigator → publish`).
//!
//! - [`nav_node`]: `camrl_nav`, tracked humans + odometry + goal → `cmd_vel`, markers and
//!   diagnostics, driven by [`crate::nav::Navigator`].
//!
//! Each node module exposes a start function that takes a `ros2_client::Context` (built by
//! [`super::DdsConfig::context`], loopback by default) so that tests and benchmarks run
//! nodes in-process, and the bins in `src/bin/` wrap them with argument parsing, logging
//! and signal handling.

mod nav_control;
pub mod nav_node;
pub mod sim_node;
