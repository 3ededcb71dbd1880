//! `camrl_msgs`, our own package (`msg/`): [`TrackedHuman`] and [`TrackedHumanArray`].
//!
//! The definitions are the `.msg` files of `msg/msg/`, included verbatim (comments too,
//! as rosbag2 writes them into MCAP schemas).

use serde::{Deserialize, Serialize};

use super::geometry_msgs::{Point, Vector3};
use super::ros_message;
use super::std_msgs::Header;

/// `.msg` text of `camrl_msgs/msg/TrackedHuman`.
const TRACKED_HUMAN_MSG: &str = include_str!("../../../msg/msg/TrackedHuman.msg");
/// `.msg` text of `camrl_msgs/msg/TrackedHumanArray`.
const TRACKED_HUMAN_ARRAY_MSG: &str = include_str!("../../../msg/msg/TrackedHumanArray.msg");

/// `(type name, own .msg text)` of every `camrl_msgs` type.
pub(crate) const OWN_TEXTS: &[(&str, &str)] = &[
    ("camrl_msgs/msg/TrackedHuman", TRACKED_HUMAN_MSG),
    ("camrl_msgs/msg/TrackedHumanArray", TRACKED_HUMAN_ARRAY_MSG),
];

/// `camrl_msgs/msg/TrackedHuman`: one tracked human, in the frame of the enclosing
/// [`TrackedHumanArray`] header.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrackedHuman {
    /// Track id, stable for as long as the tracker follows this human.
    pub id: u64,
    /// Position of the body centre, m.
    pub position: Point,
    /// Velocity, m/s (z ignored by camrl).
    pub velocity: Vector3,
    /// Body radius, m; `<= 0`: unknown, the node uses its human-radius parameter.
    pub radius: f32,
    /// Track confidence, `[0, 1]`.
    pub confidence: f32,
    /// True while the tracker predicts this human without a measurement.
    pub is_occluded: bool,
}
ros_message!(
    TrackedHuman,
    "camrl_msgs",
    "TrackedHuman",
    TRACKED_HUMAN_MSG
);

/// `camrl_msgs/msg/TrackedHumanArray`: all humans tracked at one instant. An empty list
/// means no humans (valid); no message within the input timeout means stale tracks.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrackedHumanArray {
    /// Stamp of the estimate; `frame_id` is the frame of positions and velocities.
    pub header: Header,
    /// The humans.
    pub humans: Vec<TrackedHuman>,
}
ros_message!(
    TrackedHumanArray,
    "camrl_msgs",
    "TrackedHumanArray",
    TRACKED_HUMAN_ARRAY_MSG
);
