//! Layer `ros` (being written): ROS 2 plumbing for the camrl nodes.

pub mod msgs;
