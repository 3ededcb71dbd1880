//! `rosgraph_msgs`: [`Clock`], the `/clock` message of simulated time.

use serde::{Deserialize, Serialize};

use super::builtin_interfaces::Time;
use super::ros_message;

/// `rosgraph_msgs/msg/Clock`: the current simulated time, published on `/clock`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Clock {
    /// The simulated time.
    pub clock: Time,
}
ros_message!(Clock, "rosgraph_msgs", "Clock");
