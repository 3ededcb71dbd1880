//! Layer `ros` (being written): ROS 2 plumbing for the camrl nodes.

pub mod msgs;
pub mod names;
mod param_file;
mod param_value;
pub mod params;
pub mod ros_args;
