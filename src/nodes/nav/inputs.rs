//! The `camrl_nav` node's inputs: the navigator's [`HumansInput`], [`OdomInput`] and
//! [`GoalInput`] from the message mirrors, and the frame check applied to each. Pure
//! functions, no DDS, no clocks.
//!
//! Conventions (REP-103/105, DESIGN §6):
//! 1. `Odometry` carries the pose in the odom frame and the twist in the child (base) frame;
//! 2. stamps are seconds on the ROS clock as `f64` ([`secs_from_time`]);
//! 3. a track radius `≤ 0` means "unknown" (the message's definition): the navigator uses its
//!    parameter; a NaN or infinite radius is passed on, and the navigator drops the track;
//! 4. `TrackedHuman.confidence` and `Person.reliability` are the track's confidence,
//!    `TrackedHuman.is_occluded` its occlusion (thresholds: `NavConfig`);
//! 5. the conversions keep the message's frame: humans and goals in another frame than
//!    `odom_frame` are transformed by the node (`frames.rs`); odometry must be in
//!    `odom_frame` / `base_frame` ([`check_frame`]: an empty `frame_id` is accepted as the
//!    default frame), because it defines them.

use crate::geometry::Vec2;
use crate::nav::{GoalInput, HumanTrack, HumansInput, OdomInput};
use crate::ros::msgs::camrl_msgs::{TrackedHuman, TrackedHumanArray};
use crate::ros::msgs::geometry_msgs::PoseStamped;
use crate::ros::msgs::nav_msgs::Odometry;
use crate::ros::msgs::people_msgs::People;
use crate::ros::secs_from_time;

/// A message that cannot be used as it is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConvertError {
    /// The message is expressed in another frame than the one the consumer works in.
    #[error("{what} is in frame `{got}`, expected `{expected}`")]
    WrongFrame {
        /// Which input (`humans`, `odom`, `goal_pose`, …).
        what: &'static str,
        /// The frame required.
        expected: String,
        /// The message's `frame_id`.
        got: String,
    },
}

/// Checks that `frame_id` is `expected`; an empty `frame_id` is accepted as "the default
/// frame" (many simple publishers leave it empty).
pub fn check_frame(what: &'static str, frame_id: &str, expected: &str) -> Result<(), ConvertError> {
    if frame_id.is_empty() || frame_id == expected {
        Ok(())
    } else {
        Err(ConvertError::WrongFrame {
            what,
            expected: expected.to_string(),
            got: frame_id.to_string(),
        })
    }
}

/// The navigator's humans from a `camrl_msgs/TrackedHumanArray` (positions and velocities in
/// the header frame, every track stamped with the header stamp; z ignored).
pub fn humans_input(msg: &TrackedHumanArray) -> HumansInput {
    let stamp = secs_from_time(msg.header.stamp);
    HumansInput {
        stamp,
        humans: msg.humans.iter().map(|h| track(h, stamp)).collect(),
    }
}

fn track(h: &TrackedHuman, stamp: f64) -> HumanTrack {
    let radius = f64::from(h.radius);
    HumanTrack {
        id: h.id,
        position: Vec2::new(h.position.x, h.position.y),
        velocity: Vec2::new(h.velocity.x, h.velocity.y),
        // `<= 0` is "unknown" by the message's definition; NaN and ∞ go to the navigator,
        // which drops the track as invalid.
        radius: (radius > 0.0 || !radius.is_finite()).then_some(radius),
        stamp,
        confidence: Some(f64::from(h.confidence)),
        occluded: h.is_occluded,
    }
}

/// The navigator's humans from a `people_msgs/People`. The track id is the person's `name`
/// when it is a decimal integer, else a stable 64-bit FNV-1a hash of it; radii are unknown.
pub fn people_input(msg: &People) -> HumansInput {
    let stamp = secs_from_time(msg.header.stamp);
    let humans = msg
        .people
        .iter()
        .map(|p| HumanTrack {
            id: person_id(&p.name),
            position: Vec2::new(p.position.x, p.position.y),
            velocity: Vec2::new(p.velocity.x, p.velocity.y),
            radius: None,
            stamp,
            confidence: Some(p.reliability),
            occluded: false,
        })
        .collect();
    HumansInput { stamp, humans }
}

/// Track id of a `people_msgs/Person` name (see [`people_input`]).
pub fn person_id(name: &str) -> u64 {
    if let Ok(id) = name.trim().parse::<u64>() {
        return id;
    }
    name.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The navigator's odometry from a `nav_msgs/Odometry` (pose in the header frame, twist in
/// the child frame, as the message defines).
pub fn odom_input(msg: &Odometry) -> OdomInput {
    let pose = &msg.pose.pose;
    let twist = &msg.twist.twist;
    OdomInput {
        stamp: secs_from_time(msg.header.stamp),
        x: pose.position.x,
        y: pose.position.y,
        yaw: pose.orientation.yaw(),
        vx: twist.linear.x,
        vy: twist.linear.y,
        wz: twist.angular.z,
    }
}

/// The navigator's goal from a `geometry_msgs/PoseStamped` (orientation ignored).
pub fn goal_input(msg: &PoseStamped) -> GoalInput {
    GoalInput {
        stamp: secs_from_time(msg.header.stamp),
        x: msg.pose.position.x,
        y: msg.pose.position.y,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nodes::ODOM_FRAME;

    #[test]
    fn people_ids_are_numeric_names_or_stable_hashes_and_frames_are_checked() {
        assert_eq!(person_id("42"), 42);
        assert_eq!(person_id("alice"), person_id("alice"));
        assert_ne!(person_id("alice"), person_id("bob"));
        assert!(check_frame("humans", "", ODOM_FRAME).is_ok());
        assert!(check_frame("humans", ODOM_FRAME, ODOM_FRAME).is_ok());
        assert!(matches!(
            check_frame("humans", "map", ODOM_FRAME),
            Err(ConvertError::WrongFrame { what: "humans", .. })
        ));
    }
}
