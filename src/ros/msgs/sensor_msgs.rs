//! `sensor_msgs`: [`CompressedImage`] (needed by `visualization_msgs/Marker`'s texture).

use serde::{Deserialize, Serialize};

use super::ros_message;
use super::std_msgs::Header;

/// `sensor_msgs/msg/CompressedImage`: an encoded image.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Acquisition time and camera frame.
    pub header: Header,
    /// Encoding, e.g. `jpeg` or `png`.
    pub format: String,
    /// The encoded image bytes.
    pub data: Vec<u8>,
}
ros_message!(CompressedImage, "sensor_msgs", "CompressedImage");
