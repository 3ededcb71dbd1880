//! `tf2_msgs`: [`TFMessage`], the `/tf` message.

use serde::{Deserialize, Serialize};

use super::geometry_msgs::TransformStamped;
use super::ros_message;

/// `tf2_msgs/msg/TFMessage`: a batch of transforms, published on `/tf`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TFMessage {
    /// Transforms, each from `header.frame_id` to `child_frame_id`.
    pub transforms: Vec<TransformStamped>,
}
ros_message!(TFMessage, "tf2_msgs", "TFMessage");
