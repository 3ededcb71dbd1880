//! The `camrl_nav` node's output messages built from `nav` types: `cmd_vel` (`Twist` or
//! `TwistStamped`) of a [`Command`], the RViz [`MarkerArray`] of a decision ([`markers_msg`])
//! and the `/diagnostics` report ([`diagnostics_msg`]). Pure functions, no DDS, no clocks
//! (the caller passes stamps).
//!
//! Markers, all in the odom frame, after one `DELETEALL` so that humans who left disappear:
//! 1. `robot`: a flat cylinder of the robot radius at the odometry position;
//! 2. `humans`: one cylinder per tracked human, id = track id (low 31 bits), coloured from
//!    blue (no attention) to red (the largest weight) and taller with its attention; grey when
//!    the decision has no attention (ORCA, or stopped);
//! 3. `attention`: the weight as text above each attended human;
//! 4. `velocity`: the chosen odom-frame velocity as an arrow from the robot (its length is
//!    the distance covered in one second);
//! 5. `goal`: a flat cylinder of the goal tolerance at the goal.

use crate::geometry::Vec2;
use crate::nav::{Command, HumanAttention, HumanTrack, InputKind, NavError};
use crate::ros::msgs::builtin_interfaces::Time;
use crate::ros::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use crate::ros::msgs::geometry_msgs::{Point, Pose, Quaternion, Twist, TwistStamped, Vector3};
use crate::ros::msgs::std_msgs::{ColorRGBA, Header};
use crate::ros::msgs::visualization_msgs::{Marker, MarkerArray};
use crate::ros::time_from_secs;

/// The `cmd_vel` `geometry_msgs/Twist` of a base-frame command.
pub fn twist_from_command(cmd: &Command) -> Twist {
    Twist {
        linear: Vector3::new(cmd.vx, cmd.vy, 0.0),
        angular: Vector3::new(0.0, 0.0, cmd.wz),
    }
}

/// The `cmd_vel` `geometry_msgs/TwistStamped` of a base-frame command, stamped with the
/// command's planning time, in `frame_id` (normally [`crate::nodes::BASE_FRAME`]).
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

/// What one decision shows in RViz (odom frame, SI units).
#[derive(Debug, Clone, Copy)]
pub struct MarkerScene<'a> {
    /// Frame of every marker (the node's `odom_frame`).
    pub frame_id: &'a str,
    /// Stamp of every marker (the decision's ROS time).
    pub stamp: Time,
    /// Robot position and radius, m; `None` before the first odometry.
    pub robot: Option<(Vec2, f64)>,
    /// The humans of the newest batch (positions as received).
    pub humans: &'a [HumanTrack],
    /// Radius of a track without one, m.
    pub human_radius: f64,
    /// Attention per track id of this decision (empty: none).
    pub attention: &'a [HumanAttention],
    /// The commanded odom-frame velocity, m/s; `None` when stopped.
    pub velocity_odom: Option<Vec2>,
    /// Goal position, m, and tolerance radius, m; `None` before the first goal.
    pub goal: Option<(Vec2, f64)>,
}

const GREY: ColorRGBA = ColorRGBA::new(0.6, 0.6, 0.6, 0.8);
const ROBOT: ColorRGBA = ColorRGBA::new(0.1, 0.3, 0.9, 0.9);
const VELOCITY: ColorRGBA = ColorRGBA::new(0.1, 0.8, 0.2, 1.0);
const GOAL: ColorRGBA = ColorRGBA::new(1.0, 0.8, 0.0, 0.7);
const TEXT: ColorRGBA = ColorRGBA::new(1.0, 1.0, 1.0, 1.0);

/// Height of a human cylinder, m: `BASE` plus `GAIN` times its attention relative to the
/// largest weight.
const HUMAN_HEIGHT_BASE: f64 = 0.2;
const HUMAN_HEIGHT_GAIN: f64 = 1.5;

fn marker(scene: &MarkerScene<'_>, ns: &str, id: i32, type_: i32) -> Marker {
    Marker {
        header: Header::new(scene.stamp, scene.frame_id),
        ns: ns.to_string(),
        id,
        type_,
        action: Marker::ADD,
        ..Marker::default()
    }
}

fn at(x: f64, y: f64, z: f64) -> Pose {
    Pose {
        position: Point::new(x, y, z),
        orientation: Quaternion::IDENTITY,
    }
}

/// Finite or zero: a NaN must never reach RViz (it rejects the whole array).
fn finite(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

/// The marker id of a track: its low 31 bits (ids are stable per track across messages).
fn track_marker_id(id: u64) -> i32 {
    (id & 0x7fff_ffff) as i32
}

/// Blue → red by `a` in `[0, 1]`.
fn heat(a: f64) -> ColorRGBA {
    let a = a.clamp(0.0, 1.0) as f32;
    ColorRGBA::new(0.2 + 0.8 * a, 0.4 * (1.0 - a), 1.0 - 0.9 * a, 0.9)
}

/// The RViz markers of one decision (see the module docs for the namespaces).
pub fn markers_msg(scene: &MarkerScene<'_>) -> MarkerArray {
    let mut markers = Vec::with_capacity(4 + 2 * scene.humans.len());
    markers.push(Marker {
        action: Marker::DELETEALL,
        ..marker(scene, "", 0, Marker::CYLINDER)
    });
    if let Some((p, r)) = scene.robot {
        let d = finite(2.0 * r);
        markers.push(Marker {
            pose: at(finite(p.x), finite(p.y), 0.05),
            scale: Vector3::new(d, d, 0.1),
            color: ROBOT,
            ..marker(scene, "robot", 0, Marker::CYLINDER)
        });
        if let Some(v) = scene.velocity_odom {
            let tail = Point::new(finite(p.x), finite(p.y), 0.1);
            let tip = Point::new(finite(p.x + v.x), finite(p.y + v.y), 0.1);
            markers.push(Marker {
                // Arrow by two points: shaft diameter, head diameter, head length.
                scale: Vector3::new(0.05, 0.12, 0.15),
                color: VELOCITY,
                points: vec![tail, tip],
                ..marker(scene, "velocity", 0, Marker::ARROW)
            });
        }
    }
    let max_weight = scene
        .attention
        .iter()
        .map(|a| f64::from(a.weight))
        .filter(|w| w.is_finite())
        .fold(0.0_f64, f64::max);
    for h in scene.humans {
        let weight = scene
            .attention
            .iter()
            .find(|a| a.id == h.id)
            .map(|a| f64::from(a.weight))
            .filter(|w| w.is_finite());
        let relative = match weight {
            Some(w) if max_weight > 0.0 => w / max_weight,
            _ => 0.0,
        };
        let height = HUMAN_HEIGHT_BASE + HUMAN_HEIGHT_GAIN * relative;
        let d = finite(2.0 * h.radius.unwrap_or(scene.human_radius));
        let (x, y) = (finite(h.position.x), finite(h.position.y));
        let id = track_marker_id(h.id);
        markers.push(Marker {
            pose: at(x, y, 0.5 * height),
            scale: Vector3::new(d, d, height),
            color: if scene.attention.is_empty() {
                GREY
            } else {
                heat(relative)
            },
            ..marker(scene, "humans", id, Marker::CYLINDER)
        });
        if let Some(w) = weight {
            markers.push(Marker {
                pose: at(x, y, height + 0.2),
                scale: Vector3::new(0.0, 0.0, 0.25),
                color: TEXT,
                text: format!("{w:.2}"),
                ..marker(scene, "attention", id, Marker::TEXT_VIEW_FACING)
            });
        }
    }
    if let Some((g, tolerance)) = scene.goal {
        let d = finite(2.0 * tolerance);
        markers.push(Marker {
            pose: at(finite(g.x), finite(g.y), 0.01),
            scale: Vector3::new(d, d, 0.02),
            color: GOAL,
            ..marker(scene, "goal", 0, Marker::CYLINDER)
        });
    }
    MarkerArray { markers }
}

/// The navigator's state in one `/diagnostics` report.
#[derive(Debug, Clone)]
pub struct DiagnosticsReport<'a> {
    /// Status name, e.g. `camrl_nav: navigation`.
    pub name: &'a str,
    /// The node's fully qualified name.
    pub hardware_id: &'a str,
    /// Stamp of the report (ROS time).
    pub stamp: Time,
    /// Why the last decision gave no command (`None`: commanding).
    pub reason: Option<&'a NavError>,
    /// A rejection by the node itself (wrong frame, undecodable message) that explains
    /// `reason` better than the navigator can: `(input, text)`.
    pub rejection: Option<(InputKind, &'a str)>,
    /// Named values, in order (ages, timings, counters).
    pub values: Vec<KeyValue>,
    /// Whether `cmd_vel` is published (the lifecycle is `active`).
    pub commands_enabled: bool,
}

/// Level and message of a decision outcome: OK while commanding or at a reached goal, WARN
/// while waiting for a first goal, ERROR for every other stop (stale, invalid, skewed input,
/// policy failure).
pub fn diagnostic_level(reason: Option<&NavError>) -> (u8, String) {
    match reason {
        None => (DiagnosticStatus::OK, "commanding".to_string()),
        Some(NavError::GoalReached) => (DiagnosticStatus::OK, "goal reached, stopped".into()),
        Some(NavError::MissingInput(InputKind::Goal)) => {
            (DiagnosticStatus::WARN, "stopped: waiting for a goal".into())
        }
        Some(e) => (DiagnosticStatus::ERROR, format!("stopped: {e}")),
    }
}

/// The `/diagnostics` message of a report: one status.
pub fn diagnostics_msg(report: &DiagnosticsReport<'_>) -> DiagnosticArray {
    let (level, mut message) = diagnostic_level(report.reason);
    if let (Some(_), Some((input, text))) = (report.reason, report.rejection) {
        message = format!("stopped: {input} rejected: {text}");
    }
    if !report.commands_enabled {
        // The level stays the navigator's: a node waiting for activation can see its inputs.
        message = format!("inactive (lifecycle), no cmd_vel; navigator: {message}");
    }
    DiagnosticArray {
        header: Header::new(report.stamp, ""),
        status: vec![DiagnosticStatus {
            level,
            name: report.name.to_string(),
            message,
            hardware_id: report.hardware_id.to_string(),
            values: report.values.clone(),
        }],
    }
}

/// A diagnostics value of an optional age, s (`none` when nothing was received).
pub fn age_value(key: &str, age: Option<f64>) -> KeyValue {
    KeyValue::new(
        key,
        age.map_or_else(|| "none".to_string(), |a| format!("{a:.3}")),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;

    fn track(id: u64, x: f64) -> HumanTrack {
        HumanTrack::at(id, vec2(x, 1.0), vec2(0.0, 0.0), 0.0)
    }

    fn scene<'a>(humans: &'a [HumanTrack], attention: &'a [HumanAttention]) -> MarkerScene<'a> {
        MarkerScene {
            frame_id: "odom",
            stamp: Time { sec: 3, nanosec: 0 },
            robot: Some((vec2(0.0, 0.0), 0.3)),
            humans,
            human_radius: 0.3,
            attention,
            velocity_odom: Some(vec2(0.5, 0.0)),
            goal: Some((vec2(0.0, 5.0), 0.3)),
        }
    }

    fn ns_count(msg: &MarkerArray, ns: &str) -> usize {
        msg.markers.iter().filter(|m| m.ns == ns).count()
    }

    #[test]
    fn one_marker_per_human_scaled_and_coloured_by_attention() {
        let humans = [track(7, 1.0), track(9, 2.0), track(u64::MAX, 3.0)];
        let attention = [
            HumanAttention {
                id: 7,
                weight: 0.75,
            },
            HumanAttention {
                id: 9,
                weight: 0.25,
            },
        ];
        let msg = markers_msg(&scene(&humans, &attention));
        assert_eq!(msg.markers[0].action, Marker::DELETEALL);
        assert_eq!(ns_count(&msg, "humans"), 3);
        assert_eq!(ns_count(&msg, "attention"), 2);
        assert_eq!(ns_count(&msg, "velocity"), 1);
        assert_eq!(ns_count(&msg, "goal"), 1);
        assert_eq!(ns_count(&msg, "robot"), 1);
        let human = |id| {
            msg.markers
                .iter()
                .find(|m| m.ns == "humans" && m.id == id)
                .expect("human")
        };
        assert!(human(7).scale.z > human(9).scale.z);
        assert!(human(7).color.r > human(9).color.r);
        assert_eq!(human(0x7fff_ffff).scale.z, HUMAN_HEIGHT_BASE);
        assert!((human(7).scale.x - 0.6).abs() < 1e-12);
        let arrow = msg
            .markers
            .iter()
            .find(|m| m.ns == "velocity")
            .expect("arrow");
        assert_eq!(arrow.points[1], Point::new(0.5, 0.0, 0.1));
        assert!(msg.markers.iter().all(|m| m.header.frame_id == "odom"));
    }

    #[test]
    fn stopped_scenes_have_grey_humans_no_arrow_and_no_nan() {
        let mut humans = [track(1, 1.0)];
        humans[0].position.x = f64::NAN;
        let mut s = scene(&humans, &[]);
        s.velocity_odom = None;
        let msg = markers_msg(&s);
        assert_eq!(ns_count(&msg, "velocity"), 0);
        let h = msg.markers.iter().find(|m| m.ns == "humans").expect("h");
        assert_eq!(h.color, GREY);
        assert_eq!(h.pose.position.x, 0.0);
    }

    #[test]
    fn diagnostics_levels_follow_the_stop_reason() {
        assert_eq!(diagnostic_level(None).0, DiagnosticStatus::OK);
        assert_eq!(
            diagnostic_level(Some(&NavError::GoalReached)).0,
            DiagnosticStatus::OK
        );
        assert_eq!(
            diagnostic_level(Some(&NavError::MissingInput(InputKind::Goal))).0,
            DiagnosticStatus::WARN
        );
        let stale = NavError::StaleInput {
            input: InputKind::Odom,
            age: 1.0,
            timeout: 0.5,
        };
        let report = DiagnosticsReport {
            name: "camrl_nav: navigation",
            hardware_id: "/camrl_nav",
            stamp: Time::default(),
            reason: Some(&stale),
            rejection: None,
            values: vec![
                age_value("odom_age_s", Some(1.0)),
                age_value("goal_age_s", None),
            ],
            commands_enabled: true,
        };
        let msg = diagnostics_msg(&report);
        assert_eq!(msg.status[0].level, DiagnosticStatus::ERROR);
        assert!(msg.status[0].message.contains("odom is stale"));
        assert_eq!(msg.status[0].values[0].value, "1.000");
        assert_eq!(msg.status[0].values[1].value, "none");
        let rejected = DiagnosticsReport {
            rejection: Some((InputKind::Humans, "frame `map`")),
            ..report
        };
        assert!(diagnostics_msg(&rejected).status[0]
            .message
            .contains("humans rejected: frame `map`"));
        let inactive = DiagnosticsReport {
            reason: None,
            commands_enabled: false,
            ..rejected
        };
        let status = &diagnostics_msg(&inactive).status[0];
        assert_eq!(status.level, DiagnosticStatus::OK);
        assert_eq!(
            status.message,
            "inactive (lifecycle), no cmd_vel; navigator: commanding"
        );
    }
}
