//! `nav2_msgs`: the `NavigateToPose` action (Jazzy), Nav2's interface for "drive to this pose"
//! that RViz's Nav2 panel, `ros2 action send_goal` and mission executives call.
//!
//! An action is three mirrors under one `pkg/action/Name` ([`RosAction`]): the goal, the
//! result and the feedback, field order as in Jazzy's `nav2_msgs/action/NavigateToPose.action`
//! ([`NavigateToPose::DEFINITION`], without comments). `ros2-client` wraps them in its own
//! `SendGoal` / `GetResult` / `FeedbackMessage` structures (goal id first) on the wire.
//! Rosbags' type store has no actions, so the CDR of each mirror is checked here as that of
//! its (vector-checked) fields, plus a byte-level layout of the result and feedback tails.
//!
//! Jazzy's result is `uint16 error_code` + `string error_msg` with one constant,
//! `NONE = 0` (Humble's was `std_msgs/Empty`; Kilted added codes 9000–9003).

use serde::{Deserialize, Serialize};

use super::builtin_interfaces::Duration;
use super::geometry_msgs::PoseStamped;
use super::RosAction;

/// `nav2_msgs/action/NavigateToPose`: the type tag of the action.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NavigateToPose;

impl RosAction for NavigateToPose {
    const PACKAGE: &'static str = "nav2_msgs";
    const NAME: &'static str = "NavigateToPose";
    const DEFINITION: &'static str = "geometry_msgs/PoseStamped pose
string behavior_tree
---
uint16 NONE=0
uint16 error_code
string error_msg
---
geometry_msgs/PoseStamped current_pose
builtin_interfaces/Duration navigation_time
builtin_interfaces/Duration estimated_time_remaining
int16 number_of_recoveries
float32 distance_remaining
";
    type Goal = NavigateToPoseGoal;
    type Result = NavigateToPoseResult;
    type Feedback = NavigateToPoseFeedback;
}

/// The goal of `NavigateToPose`: where to go.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct NavigateToPoseGoal {
    /// The goal pose, in any frame TF connects to the planning frame.
    pub pose: PoseStamped,
    /// A behavior tree file or id for bt_navigator; empty for its default.
    pub behavior_tree: String,
}
impl ros2_client::Message for NavigateToPoseGoal {}

/// The result of `NavigateToPose`: why it ended, when it did not succeed.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct NavigateToPoseResult {
    /// [`NavigateToPoseResult::NONE`] on success, else an error code.
    pub error_code: u16,
    /// Human-readable reason; empty on success.
    pub error_msg: String,
}
impl ros2_client::Message for NavigateToPoseResult {}

impl NavigateToPoseResult {
    /// No error (Jazzy's only constant).
    pub const NONE: u16 = 0;
    /// An error without a more specific code (Kilted's `UNKNOWN`; Jazzy defines none).
    pub const UNKNOWN: u16 = 9000;
}

/// The feedback of `NavigateToPose`: progress while the goal runs.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct NavigateToPoseFeedback {
    /// The robot's pose now.
    pub current_pose: PoseStamped,
    /// Time since the goal was accepted.
    pub navigation_time: Duration,
    /// Distance remaining over the current speed (zero while nearly still).
    pub estimated_time_remaining: Duration,
    /// Recovery behaviours run so far.
    pub number_of_recoveries: i16,
    /// Distance to the goal, m.
    pub distance_remaining: f32,
}
impl ros2_client::Message for NavigateToPoseFeedback {}

#[cfg(test)]
mod tests {
    use super::super::builtin_interfaces::Time;
    use super::super::geometry_msgs::{Point, Pose, Quaternion};
    use super::super::std_msgs::Header;
    use super::super::{to_cdr, CDR_LE_HEADER};
    use super::*;
    use rustdds::serialization::{
        deserialize_from_cdr_with_rep_id, to_writer_with_rep_id, RepresentationIdentifier,
    };
    use serde::de::DeserializeOwned;

    fn cdr<T: Serialize>(value: &T) -> Vec<u8> {
        let mut bytes = CDR_LE_HEADER.to_vec();
        to_writer_with_rep_id(&mut bytes, value, RepresentationIdentifier::CDR_LE).expect("encode");
        bytes
    }

    fn decode<T: DeserializeOwned>(bytes: &[u8]) -> T {
        deserialize_from_cdr_with_rep_id::<T>(&bytes[4..], RepresentationIdentifier::CDR_LE)
            .expect("decode")
            .0
    }

    fn pose() -> PoseStamped {
        PoseStamped {
            header: Header {
                stamp: Time {
                    sec: 12,
                    nanosec: 345,
                },
                frame_id: "map".into(),
            },
            pose: Pose {
                position: Point {
                    x: 1.5,
                    y: -2.0,
                    z: 0.0,
                },
                orientation: Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.6,
                    w: 0.8,
                },
            },
        }
    }

    #[test]
    fn the_action_is_named_as_ros_names_it() {
        assert_eq!(
            NavigateToPose::type_name(),
            "nav2_msgs/action/NavigateToPose"
        );
        let parts: Vec<&str> = NavigateToPose::DEFINITION.split("---\n").collect();
        assert_eq!(parts.len(), 3, "goal, result, feedback");
        assert!(parts[1].contains("uint16 error_code\nstring error_msg"));
    }

    #[test]
    fn goal_result_and_feedback_round_trip_through_cdr() {
        let goal = NavigateToPoseGoal {
            pose: pose(),
            behavior_tree: "bt.xml".into(),
        };
        assert_eq!(decode::<NavigateToPoseGoal>(&cdr(&goal)), goal);
        let result = NavigateToPoseResult {
            error_code: NavigateToPoseResult::UNKNOWN,
            error_msg: "preempted".into(),
        };
        assert_eq!(decode::<NavigateToPoseResult>(&cdr(&result)), result);
        let feedback = NavigateToPoseFeedback {
            current_pose: pose(),
            navigation_time: Duration {
                sec: 3,
                nanosec: 500_000_000,
            },
            estimated_time_remaining: Duration { sec: 7, nanosec: 0 },
            number_of_recoveries: 0,
            distance_remaining: 4.25,
        };
        assert_eq!(decode::<NavigateToPoseFeedback>(&cdr(&feedback)), feedback);
    }

    #[test]
    fn mirrors_encode_as_their_fields_in_action_order() {
        // The goal: the PoseStamped's CDR, then the string (u32 length with its NUL, the
        // bytes, the NUL), aligned to 4 from the start of the body.
        let p = pose();
        let goal = NavigateToPoseGoal {
            pose: p.clone(),
            behavior_tree: "bt".into(),
        };
        let mut want = to_cdr(&p).expect("pose");
        while !(want.len() - 4).is_multiple_of(4) {
            want.push(0);
        }
        want.extend_from_slice(&3u32.to_le_bytes());
        want.extend_from_slice(b"bt\0");
        assert_eq!(cdr(&goal), want);
        // The result: u16 code, 2 bytes of padding, then the string.
        let result = NavigateToPoseResult {
            error_code: 9000,
            error_msg: "x".into(),
        };
        let mut want = CDR_LE_HEADER.to_vec();
        want.extend_from_slice(&9000u16.to_le_bytes());
        want.extend_from_slice(&[0, 0]);
        want.extend_from_slice(&2u32.to_le_bytes());
        want.extend_from_slice(b"x\0");
        assert_eq!(cdr(&result), want);
        // The feedback: pose, two durations (i32 + u32 each), i16, padding, f32.
        let feedback = NavigateToPoseFeedback {
            current_pose: p.clone(),
            navigation_time: Duration { sec: 1, nanosec: 2 },
            estimated_time_remaining: Duration { sec: 3, nanosec: 4 },
            number_of_recoveries: -1,
            distance_remaining: 0.5,
        };
        let mut want = to_cdr(&p).expect("pose");
        while !(want.len() - 4).is_multiple_of(4) {
            want.push(0);
        }
        for v in [1i32, 2, 3, 4] {
            want.extend_from_slice(&v.to_le_bytes());
        }
        want.extend_from_slice(&(-1i16).to_le_bytes());
        want.extend_from_slice(&[0, 0]);
        want.extend_from_slice(&0.5f32.to_le_bytes());
        assert_eq!(cdr(&feedback), want);
    }
}
