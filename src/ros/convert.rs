//! Conversions between the message mirrors ([`super::msgs`]) and the plain types of `nav`
//! and `sim`: the only file that sees both (STYLE §6). Pure functions, no DDS, no clocks.
//!
//! Owns: seconds ↔ `builtin_interfaces/Time`, yaw ↔ quaternion (via the mirrors), the
//! navigator's inputs from `TrackedHumanArray` / `People` / `Odometry` / `PoseStamped`, the
//! `cmd_vel` message of a [`Command`], and what a simulated robot and crowd publish
//! (`humans`, `odom`, `/tf`, `goal_pose`, `/clock`). Does not own: frame policy beyond the
//! [`check_frame`] helper, QoS, topics or publishing.
//!
//! Conventions (REP-103/105, DESIGN §6):
//! 1. the simulator's world frame *is* the odom frame ([`ODOM_FRAME`]); the robot body is
//!    [`BASE_FRAME`];
//! 2. `Odometry` carries the pose in the odom frame and the twist in the child (base) frame,
//!    so a world-frame velocity is rotated by `−yaw` on the way out and by `+yaw` on the way in;
//! 3. stamps are seconds on the ROS clock as `f64`; `Time` saturates outside its range and a
//!    non-finite value becomes the zero time;
//! 4. a track radius `≤ 0` (or non-finite) means "unknown": the navigator uses its parameter.

use super::msgs::builtin_interfaces::Time;
use super::msgs::camrl_msgs::{TrackedHuman, TrackedHumanArray};
use super::msgs::geometry_msgs::{
    Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Transform, TransformStamped, Twist,
    TwistStamped, TwistWithCovariance, Vector3,
};
use super::msgs::nav_msgs::Odometry;
use super::msgs::people_msgs::People;
use super::msgs::rosgraph_msgs::Clock;
use super::msgs::std_msgs::Header;
use super::msgs::tf2_msgs::TFMessage;
use crate::geometry::Vec2;
use crate::nav::{
    base_to_odom, odom_to_base, Command, GoalInput, HumanTrack, HumansInput, OdomInput,
};
use crate::sim::{AgentState, ObservableState};

/// The fixed frame of odometry, humans and goals (REP-105), default `odom`.
pub const ODOM_FRAME: &str = "odom";
/// The robot's body frame (REP-105), default `base_link`.
pub const BASE_FRAME: &str = "base_link";

/// A message that cannot be used as it is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConvertError {
    /// The message is expressed in another frame than the one the consumer works in.
    #[error("{what} is in frame `{got}`, expected `{expected}` (no TF lookup is done)")]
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

/// `builtin_interfaces/Time` of `secs` seconds (rounded to the nanosecond; saturating; a
/// non-finite value gives the zero time).
pub fn time_from_secs(secs: f64) -> Time {
    if !secs.is_finite() {
        return Time::default();
    }
    // `as` saturates at the i64 range, which `Time::from_nanos` saturates further.
    Time::from_nanos((secs * 1e9).round() as i64)
}

/// Seconds of a `Time`.
pub fn secs_from_time(t: Time) -> f64 {
    t.as_secs_f64()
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
        // `> 0` is false for NaN too: unknown radius.
        radius: (radius > 0.0).then_some(radius),
        stamp,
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

/// The `cmd_vel` `geometry_msgs/Twist` of a base-frame command.
pub fn twist_from_command(cmd: &Command) -> Twist {
    Twist {
        linear: Vector3::new(cmd.vx, cmd.vy, 0.0),
        angular: Vector3::new(0.0, 0.0, cmd.wz),
    }
}

/// The `cmd_vel` `geometry_msgs/TwistStamped` of a base-frame command, stamped with the
/// command's planning time, in `frame_id` (normally [`BASE_FRAME`]).
pub fn twist_stamped_from_command(cmd: &Command, frame_id: &str) -> TwistStamped {
    TwistStamped {
        header: Header::new(time_from_secs(cmd.stamp), frame_id),
        twist: twist_from_command(cmd),
    }
}

/// The base-frame command a `Twist` carries (planar part), stamped `stamp` (s).
pub fn command_from_twist(msg: &Twist, stamp: f64) -> Command {
    Command {
        vx: msg.linear.x,
        vy: msg.linear.y,
        wz: msg.angular.z,
        stamp,
    }
}

/// The odom-frame velocity (m/s) of a base-frame `Twist` for a robot at heading `yaw` (rad):
/// how a simulator integrates a received `cmd_vel`.
pub fn twist_velocity_odom(msg: &Twist, yaw: f64) -> Vec2 {
    base_to_odom(Vec2::new(msg.linear.x, msg.linear.y), yaw)
}

/// `camrl_msgs/TrackedHumanArray` of simulated humans (as observed:
/// [`crate::sim::World::observed_humans`]) at `stamp` (s) in `frame_id`: track id = index in
/// the world, radius and velocity as simulated, confidence 1, never occluded.
pub fn humans_msg(humans: &[ObservableState], stamp: f64, frame_id: &str) -> TrackedHumanArray {
    TrackedHumanArray {
        header: Header::new(time_from_secs(stamp), frame_id),
        humans: humans
            .iter()
            .enumerate()
            .map(|(i, h)| TrackedHuman {
                id: i as u64,
                position: Point::new(h.position.x, h.position.y, 0.0),
                velocity: Vector3::new(h.velocity.x, h.velocity.y, 0.0),
                radius: h.radius as f32,
                confidence: 1.0,
                is_occluded: false,
            })
            .collect(),
    }
}

/// `nav_msgs/Odometry` of a simulated robot at `stamp` (s): pose in `odom_frame` with heading
/// `yaw` (rad), twist = the world velocity rotated into `base_frame`; covariances zero (the
/// simulator knows its state exactly).
pub fn odometry_msg(
    robot: &AgentState,
    yaw: f64,
    stamp: f64,
    odom_frame: &str,
    base_frame: &str,
) -> Odometry {
    let v_base = odom_to_base(robot.velocity, yaw);
    Odometry {
        header: Header::new(time_from_secs(stamp), odom_frame),
        child_frame_id: base_frame.to_string(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point::new(robot.position.x, robot.position.y, 0.0),
                orientation: Quaternion::from_yaw(yaw),
            },
            covariance: [0.0; 36],
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: Vector3::new(v_base.x, v_base.y, 0.0),
                angular: Vector3::default(),
            },
            covariance: [0.0; 36],
        },
    }
}

/// `/tf` message with the one transform `odom_frame → base_frame` of a simulated robot.
pub fn tf_msg(
    robot: &AgentState,
    yaw: f64,
    stamp: f64,
    odom_frame: &str,
    base_frame: &str,
) -> TFMessage {
    TFMessage {
        transforms: vec![TransformStamped {
            header: Header::new(time_from_secs(stamp), odom_frame),
            child_frame_id: base_frame.to_string(),
            transform: Transform {
                translation: Vector3::new(robot.position.x, robot.position.y, 0.0),
                rotation: Quaternion::from_yaw(yaw),
            },
        }],
    }
}

/// `geometry_msgs/PoseStamped` goal at `goal` (m, `frame_id`), identity orientation.
pub fn goal_msg(goal: Vec2, stamp: f64, frame_id: &str) -> PoseStamped {
    PoseStamped {
        header: Header::new(time_from_secs(stamp), frame_id),
        pose: Pose {
            position: Point::new(goal.x, goal.y, 0.0),
            orientation: Quaternion::IDENTITY,
        },
    }
}

/// `rosgraph_msgs/Clock` at `stamp` (s).
pub fn clock_msg(stamp: f64) -> Clock {
    Clock {
        clock: time_from_secs(stamp),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;

    fn robot() -> AgentState {
        AgentState {
            position: vec2(1.0, -2.0),
            velocity: vec2(0.0, 0.8),
            radius: 0.3,
            goal: vec2(0.0, 8.0),
            v_pref: 1.0,
            heading: std::f64::consts::FRAC_PI_2,
        }
    }

    #[test]
    fn time_round_trips_and_saturates() {
        let t = time_from_secs(12.25);
        assert_eq!((t.sec, t.nanosec), (12, 250_000_000));
        assert_eq!(secs_from_time(t), 12.25);
        assert_eq!(time_from_secs(f64::NAN), Time::default());
        assert_eq!(time_from_secs(1e30).sec, i32::MAX);
    }

    #[test]
    fn odometry_twist_is_in_the_base_frame_and_converts_back() {
        let yaw = std::f64::consts::FRAC_PI_2;
        let msg = odometry_msg(&robot(), yaw, 3.5, ODOM_FRAME, BASE_FRAME);
        // Facing +y and moving +y: forward in the base frame.
        assert!((msg.twist.twist.linear.x - 0.8).abs() < 1e-12);
        assert!(msg.twist.twist.linear.y.abs() < 1e-12);
        let odom = odom_input(&msg);
        assert_eq!((odom.stamp, odom.x, odom.y), (3.5, 1.0, -2.0));
        assert!((odom.yaw - yaw).abs() < 1e-12);
        let back = base_to_odom(odom.velocity_base(), odom.yaw);
        assert!((back - vec2(0.0, 0.8)).norm() < 1e-12);
        let tf = tf_msg(&robot(), yaw, 3.5, ODOM_FRAME, BASE_FRAME);
        assert_eq!(tf.transforms[0].child_frame_id, BASE_FRAME);
        assert_eq!(tf.transforms[0].header.frame_id, ODOM_FRAME);
    }

    #[test]
    fn humans_round_trip_with_unknown_radius() {
        let h = ObservableState {
            position: vec2(2.0, 3.0),
            velocity: vec2(-1.0, 0.5),
            radius: 0.3,
        };
        let mut msg = humans_msg(&[h, h], 1.0, ODOM_FRAME);
        msg.humans[1].radius = 0.0;
        let input = humans_input(&msg);
        assert_eq!(input.stamp, 1.0);
        assert_eq!(input.humans[0].id, 0);
        assert_eq!(input.humans[0].position, vec2(2.0, 3.0));
        assert_eq!(input.humans[0].velocity, vec2(-1.0, 0.5));
        assert!((input.humans[0].radius.unwrap() - 0.3).abs() < 1e-6);
        assert_eq!(input.humans[1].radius, None);
    }

    #[test]
    fn commands_and_goals_convert() {
        let cmd = Command {
            vx: 0.5,
            vy: -0.25,
            wz: 0.0,
            stamp: 2.0,
        };
        let twist = twist_from_command(&cmd);
        assert_eq!(command_from_twist(&twist, 2.0), cmd);
        let stamped = twist_stamped_from_command(&cmd, BASE_FRAME);
        assert_eq!(secs_from_time(stamped.header.stamp), 2.0);
        let v = twist_velocity_odom(&twist, std::f64::consts::FRAC_PI_2);
        assert!((v - vec2(0.25, 0.5)).norm() < 1e-12);
        let goal = goal_input(&goal_msg(vec2(0.0, 8.0), 0.0, ODOM_FRAME));
        assert_eq!((goal.x, goal.y), (0.0, 8.0));
        assert_eq!(secs_from_time(clock_msg(0.75).clock), 0.75);
    }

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
