//! What the simulated robot and crowd of `camrl_crowd_sim` publish and how it reads
//! `cmd_vel`. Pure functions, no DDS.
//!
//! Owns: the message of each simulated quantity (`humans`, `odom`, `/tf`, `goal_pose`,
//! `/clock`), the bundle of one simulated instant ([`SimStateMessages`]), the validation and
//! integration rule of a received command ([`sim_command`]), the navigator inputs of such a
//! bundle ([`nav_inputs`], through the `camrl_nav` node's own input conversion, so that the
//! in-process reference sees exactly what the node sees, `float32` radii included), and the
//! `~/episode` text. Does not own: topics, QoS or publishing.
//!
//! Conventions (REP-103/105, DESIGN §6):
//! 0. the simulator's world frame *is* the odom frame ([`crate::nodes::ODOM_FRAME`]); the
//!    `Odometry` twist is in the base frame, so a world velocity is rotated by `−yaw` on the
//!    way out and by `+yaw` on the way in;
//! 1. every message of one instant carries the same stamp, the simulated time `t` of the
//!    episode (it restarts at 0 every episode);
//! 2. the simulated base is holonomic: `cmd_vel.linear` (base frame) is rotated by the base's
//!    yaw into the odom frame and applied for one Δt; `angular.z` turns the base (camrl_nav
//!    always sends 0, so `base_link` stays aligned with `odom`, yaw 0, which makes the frame
//!    round trip exact: `cos 0 = 1`, `sin 0 = 0`);
//! 3. a command with a non-finite planar component, or one that overflows when rotated into
//!    odom, is replaced by zero (and reported).

use crate::geometry::Vec2;
use crate::nav::{base_to_odom, odom_to_base, GoalInput, HumansInput, OdomInput};
use crate::nodes::nav::{goal_input, humans_input, odom_input};
use crate::ros::msgs::camrl_msgs::{TrackedHuman, TrackedHumanArray};
use crate::ros::msgs::geometry_msgs::{
    Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Transform, TransformStamped, Twist,
    TwistWithCovariance, Vector3,
};
use crate::ros::msgs::nav_msgs::Odometry;
use crate::ros::msgs::rosgraph_msgs::Clock;
use crate::ros::msgs::std_msgs::Header;
use crate::ros::msgs::tf2_msgs::TFMessage;
use crate::ros::time_from_secs;
use crate::sim::{AgentState, EpisodeRecord, ObservableState};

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

/// Everything `camrl_crowd_sim` publishes about one simulated instant.
#[derive(Debug, Clone, PartialEq)]
pub struct SimStateMessages {
    /// `/clock`.
    pub clock: Clock,
    /// `goal_pose`: the robot's goal, re-published every step (the navigator's goal timeout).
    pub goal: PoseStamped,
    /// `humans`.
    pub humans: TrackedHumanArray,
    /// `odom`.
    pub odom: Odometry,
    /// `/tf`: `odom_frame → base_frame`.
    pub tf: TFMessage,
}

/// The messages of the instant `stamp` (s): `robot` in the world (= odom) frame with base
/// heading `yaw` (rad), the observed `humans`.
pub fn state_messages(
    robot: &AgentState,
    humans: &[ObservableState],
    yaw: f64,
    stamp: f64,
    odom_frame: &str,
    base_frame: &str,
) -> SimStateMessages {
    SimStateMessages {
        clock: clock_msg(stamp),
        goal: goal_msg(robot.goal, stamp, odom_frame),
        humans: humans_msg(humans, stamp, odom_frame),
        odom: odometry_msg(robot, yaw, stamp, odom_frame, base_frame),
        tf: tf_msg(robot, yaw, stamp, odom_frame, base_frame),
    }
}

/// The navigator's inputs of one instant, converted from its messages exactly as the
/// `camrl_nav` node converts what it receives.
pub fn nav_inputs(msgs: &SimStateMessages) -> (OdomInput, HumansInput, GoalInput) {
    (
        odom_input(&msgs.odom),
        humans_input(&msgs.humans),
        goal_input(&msgs.goal),
    )
}

/// A received command as the simulated base applies it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimCommand {
    /// Planar velocity, odom (world) frame, m/s.
    pub velocity_odom: Vec2,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Whether the command held a NaN or an infinity and was replaced by zero.
    pub replaced: bool,
}

/// The velocity a holonomic base at heading `yaw` (rad) takes from `cmd` (base frame):
/// `linear.x/y` rotated into odom, `angular.z` as the yaw rate; other components (a planar
/// base has no z, roll or pitch) are ignored. A non-finite used component makes the whole
/// command zero, with `replaced` set — as does a finite one too large to rotate (found by
/// fuzzing: `linear` = (1.3e308, 1.7e308) overflows to ∞ in odom, which the world refuses).
pub fn sim_command(cmd: &Twist, yaw: f64) -> SimCommand {
    let used = [cmd.linear.x, cmd.linear.y, cmd.angular.z];
    let velocity_odom = twist_velocity_odom(cmd, yaw);
    let finite = used.iter().all(|v| v.is_finite())
        && velocity_odom.x.is_finite()
        && velocity_odom.y.is_finite();
    if finite {
        SimCommand {
            velocity_odom,
            yaw_rate: cmd.angular.z,
            replaced: false,
        }
    } else {
        SimCommand {
            velocity_odom: Vec2::zeros(),
            yaw_rate: 0.0,
            replaced: true,
        }
    }
}

/// The JSON text of `~/episode`: the episode's record (the same fields as an entry of the
/// report's `episodes`), its index `k` (0-based) among `of` episodes, and the scenario.
pub fn episode_json(
    record: &EpisodeRecord,
    k: usize,
    of: usize,
    scenario: &str,
    n_humans: usize,
) -> String {
    let value = serde_json::json!({
        "episode": k,
        "episodes": of,
        "scenario": scenario,
        "n_humans": n_humans,
        "record": record,
    });
    value.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;
    use crate::nav::Command;
    use crate::nodes::nav::{command_from_twist, twist_from_command, twist_stamped_from_command};
    use crate::nodes::{BASE_FRAME, ODOM_FRAME};
    use crate::ros::msgs::geometry_msgs::Vector3;
    use crate::ros::secs_from_time;
    use crate::sim::Outcome;
    use crate::testutil::agent;

    fn robot() -> AgentState {
        AgentState {
            heading: 1.4,
            ..agent((0.25, -7.5), (0.1, 0.7), (0.0, 8.0))
        }
    }

    #[test]
    fn one_instant_has_one_stamp_and_round_trips_exactly_at_yaw_zero() {
        let humans = [ObservableState {
            position: vec2(1.0, 2.0),
            velocity: vec2(-0.5, 0.25),
            radius: 0.3,
        }];
        let m = state_messages(&robot(), &humans, 0.0, 2.75, ODOM_FRAME, BASE_FRAME);
        for stamp in [
            m.clock.clock,
            m.goal.header.stamp,
            m.humans.header.stamp,
            m.odom.header.stamp,
            m.tf.transforms[0].header.stamp,
        ] {
            assert_eq!(secs_from_time(stamp), 2.75);
        }
        let (odom, hs, goal) = nav_inputs(&m);
        // Bit-exact at yaw 0: what the node sees is what the simulator has.
        assert_eq!((odom.x, odom.y, odom.yaw), (0.25, -7.5, 0.0));
        assert_eq!((odom.vx, odom.vy), (0.1, 0.7));
        assert_eq!((goal.x, goal.y), (0.0, 8.0));
        assert_eq!(hs.humans[0].position, vec2(1.0, 2.0));
        assert_eq!(hs.humans[0].velocity, vec2(-0.5, 0.25));
        // The message radius is float32.
        assert_eq!(hs.humans[0].radius, Some(f64::from(0.3_f32)));
    }

    #[test]
    fn commands_are_rotated_and_non_finite_ones_replaced_by_zero() {
        let twist = |x: f64, y: f64, wz: f64| Twist {
            linear: Vector3::new(x, y, 0.0),
            angular: Vector3::new(0.0, 0.0, wz),
        };
        let c = sim_command(&twist(0.3, -0.2, 0.0), 0.0);
        assert_eq!(c.velocity_odom, vec2(0.3, -0.2));
        assert!(!c.replaced);
        let c = sim_command(&twist(1.0, 0.0, 0.5), std::f64::consts::FRAC_PI_2);
        assert!((c.velocity_odom - vec2(0.0, 1.0)).norm() < 1e-12);
        assert_eq!(c.yaw_rate, 0.5);
        for bad in [
            twist(f64::NAN, 0.0, 0.0),
            twist(0.0, f64::INFINITY, 0.0),
            twist(0.5, 0.0, f64::NAN),
        ] {
            let c = sim_command(&bad, 0.0);
            assert!(c.replaced);
            assert_eq!((c.velocity_odom, c.yaw_rate), (Vec2::zeros(), 0.0));
        }
        // Finite but too large to rotate into odom (a fuzzing finding): replaced too.
        let c = sim_command(&twist(1.3e308, 1.7e308, 0.0), 0.3);
        assert!(c.replaced, "{c:?}");
        assert_eq!(c.velocity_odom, Vec2::zeros());
        // A NaN in a component a planar base does not use is harmless.
        let mut t = twist(0.5, 0.0, 0.0);
        t.linear.z = f64::NAN;
        assert!(!sim_command(&t, 0.0).replaced);
    }

    #[test]
    fn episode_json_carries_the_record() {
        let rec = EpisodeRecord {
            case: 3,
            seed: 1003,
            outcome: Outcome::Collision,
            time: 4.5,
            path_length: 4.4,
            min_separation: -0.01,
            discomfort_steps: 2,
            steps: 18,
            discounted_return: -0.08,
        };
        let text = episode_json(&rec, 3, 10, "circle", 5);
        let v: serde_json::Value = serde_json::from_str(&text).expect("json");
        assert_eq!(v["record"]["outcome"], "collision");
        assert_eq!(v["record"]["seed"], 1003);
        assert_eq!(
            (v["episode"].as_u64(), v["episodes"].as_u64()),
            (Some(3), Some(10))
        );
        let back: EpisodeRecord = serde_json::from_value(v["record"].clone()).expect("record");
        assert_eq!(back, rec);
    }

    fn facing_robot() -> AgentState {
        AgentState {
            heading: std::f64::consts::FRAC_PI_2,
            ..agent((1.0, -2.0), (0.0, 0.8), (0.0, 8.0))
        }
    }

    #[test]
    fn odometry_twist_is_in_the_base_frame_and_converts_back() {
        let yaw = std::f64::consts::FRAC_PI_2;
        let msg = odometry_msg(&facing_robot(), yaw, 3.5, ODOM_FRAME, BASE_FRAME);
        // Facing +y and moving +y: forward in the base frame.
        assert!((msg.twist.twist.linear.x - 0.8).abs() < 1e-12);
        assert!(msg.twist.twist.linear.y.abs() < 1e-12);
        let odom = odom_input(&msg);
        assert_eq!((odom.stamp, odom.x, odom.y), (3.5, 1.0, -2.0));
        assert!((odom.yaw - yaw).abs() < 1e-12);
        let back = base_to_odom(odom.velocity_base(), odom.yaw);
        assert!((back - vec2(0.0, 0.8)).norm() < 1e-12);
        let tf = tf_msg(&facing_robot(), yaw, 3.5, ODOM_FRAME, BASE_FRAME);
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
}
