//! # camrl — crowd-aware robot navigation (CAM-RL) in Rust
//!
//! A holonomic robot crosses a dense, mixed crowd (ORCA and Social Force humans) to its goal.
//! CAM-RL learns a value network — a bi-directional GRU over the humans, an MLP of human–robot
//! interactions and softmax attention — by imitation of ORCA and then TD learning, and acts by a
//! one-step lookahead over 16 headings × 5 speeds.
//!
//! Layers, each importing only those to its left (`docs/architecture.md`):
//!
//! ```text
//! range → geometry → sim → policy → { train, eval } → nav → ros → bag → nodes → bin/
//! ```
//!
//! - [`range`]: value ranges and the one out-of-range error, below every layer.
//! - [`geometry`]: vectors, angles, the swept-segment distance.
//! - [`sim`]: agents, ORCA, Social Force, scenarios, world step, reward, metrics.
//! - [`policy`]: joint state, actions, one-step lookahead, value networks, model files.
//! - [`train`]: imitation learning and TD learning with checkpoints.
//! - [`eval`]: test sets, reports, statistics, plots.
//! - [`nav`]: the pure navigation core the ROS node drives.
//! - `ros` (feature `ros`): generic ROS 2 only — message mirrors, names, `--ros-args`,
//!   parameters, QoS, participants, time, node start-up.
//! - `bag` (feature `ros`): the rosbag2 MCAP file format.
//! - `nodes` (feature `ros`): the two applications, `camrl_nav` (with bag replay) and
//!   `camrl_crowd_sim` (with recording).
#![deny(missing_docs)]

#[cfg(feature = "ros")]
pub mod bag;
pub mod eval;
pub mod geometry;
pub mod nav;
#[cfg(feature = "ros")]
pub mod nodes;
pub mod policy;
pub mod range;
#[cfg(feature = "ros")]
pub mod ros;
pub mod sim;
#[cfg(test)]
pub(crate) mod testutil;
pub mod train;
