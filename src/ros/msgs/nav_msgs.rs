//! `nav_msgs`: [`Odometry`].

use serde::{Deserialize, Serialize};

use super::geometry_msgs::{PoseWithCovariance, TwistWithCovariance};
use super::ros_message;
use super::std_msgs::Header;

/// `nav_msgs/msg/Odometry`: pose in `header.frame_id` (e.g. `odom`) and twist in
/// `child_frame_id` (the base frame).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp and frame of the pose.
    pub header: Header,
    /// Frame of the twist (the robot base).
    pub child_frame_id: String,
    /// Pose of the base in `header.frame_id`.
    pub pose: PoseWithCovariance,
    /// Velocity of the base, expressed in `child_frame_id`.
    pub twist: TwistWithCovariance,
}
ros_message!(Odometry, "nav_msgs", "Odometry");
