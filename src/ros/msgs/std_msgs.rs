//! `std_msgs`: [`Header`], [`ColorRGBA`] and [`StringMsg`].

use serde::{Deserialize, Serialize};

use super::builtin_interfaces::Time;
use super::ros_message;

/// `std_msgs/msg/Header`: stamp and frame of stamped data.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Time the data refers to.
    pub stamp: Time,
    /// Coordinate frame of the data (e.g. `odom`).
    pub frame_id: String,
}
ros_message!(Header, "std_msgs", "Header");

impl Header {
    /// A header with the given stamp and frame.
    pub fn new(stamp: Time, frame_id: impl Into<String>) -> Self {
        Self {
            stamp,
            frame_id: frame_id.into(),
        }
    }
}

/// `std_msgs/msg/ColorRGBA`: a colour, each channel in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRGBA {
    /// Red, `[0, 1]`.
    pub r: f32,
    /// Green, `[0, 1]`.
    pub g: f32,
    /// Blue, `[0, 1]`.
    pub b: f32,
    /// Opacity, `[0, 1]` (0: invisible in RViz).
    pub a: f32,
}
ros_message!(ColorRGBA, "std_msgs", "ColorRGBA");

impl ColorRGBA {
    /// A colour from its channels.
    pub const fn new(r: f32, g: f32, b: f32, a: f32) -> Self {
        Self { r, g, b, a }
    }
}

/// `.msg` text of `std_msgs/msg/String` (Jazzy).
const STRING_MSG: &str = "# This was originally provided as an example message.\n\
# It is deprecated as of Foxy\n\
# It is recommended to create your own semantically meaningful message.\n\
# However if you would like to continue using this please use the equivalent in example_msgs.\n\
\n\
string data\n";

/// `std_msgs/msg/String`: the `~/episode` message (JSON text).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}

impl ros2_client::Message for StringMsg {}

impl super::RosMessage for StringMsg {
    const PACKAGE: &'static str = "std_msgs";
    const NAME: &'static str = "String";

    fn own_definition() -> &'static str {
        STRING_MSG
    }

    fn definition() -> &'static str {
        STRING_MSG
    }
}
