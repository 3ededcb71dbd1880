//! `people_msgs` (the ROS 1-era package as shipped for ROS 2 by wg-perception/people):
//! [`People`] and [`Person`], an alternative human-tracker input.
//!
//! Not in rosbags' Jazzy store: their definitions are written out in
//! `scripts/gen_cdr_vectors.py`, which generates `definitions.rs`.

use serde::{Deserialize, Serialize};

use super::geometry_msgs::Point;
use super::ros_message;
use super::std_msgs::Header;

/// `people_msgs/msg/Person`: one tracked person.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Person {
    /// Name or track id, as text.
    pub name: String,
    /// Position, m, in the frame of the enclosing [`People`] header.
    pub position: Point,
    /// Velocity, m/s (a `Point` in this package).
    pub velocity: Point,
    /// Reliability of the track, `[0, 1]`.
    pub reliability: f64,
    /// Names of the tags, parallel to `tags`.
    pub tagnames: Vec<String>,
    /// Tag values.
    pub tags: Vec<String>,
}
ros_message!(Person, "people_msgs", "Person");

/// `people_msgs/msg/People`: all people tracked at one instant.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct People {
    /// Stamp and frame of the positions.
    pub header: Header,
    /// The people.
    pub people: Vec<Person>,
}
ros_message!(People, "people_msgs", "People");
