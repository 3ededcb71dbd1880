//! Inputs in other frames than `odom_frame`, brought into it through a [`TfBuffer`]: the
//! tracker's humans at their stamp, the goal at every decision. Pure functions, no DDS.
//!
//! 1. **Humans** in frame `F` (a camera, `base_link`, `map`) at stamp `t`: each position is
//!    `T_odom_F(t) · p`; each velocity, measured in `F`, is rotated into odom *and* given the
//!    velocity of the frame itself at that point ([`TfBuffer::frame_velocity`]): a person
//!    standing still, seen from a moving robot, moves in `base_link` but not in odom.
//! 2. **The goal** stays in its own frame ([`FramedGoal`]) and is re-transformed at every
//!    decision time, so that a goal in `map` follows the `map → odom` correction of the
//!    localisation instead of being frozen where odom put it when it arrived.
//! 3. A missing or too old transform (more than `transform_tolerance` behind, see
//!    [`crate::ros::tf`]) is a [`NavError::TransformUnavailable`] naming both frames and the
//!    failing edge: the navigator stops.
//!
//! [`FrameInputs`] holds what this needs between messages — the buffer and a goal held in
//! another frame — for the node's control thread and for bag replay alike, so that a bag
//! replays its `/tf` exactly as the node takes it live.

use crate::geometry::Vec2;
use crate::nav::{GoalInput, HumanTrack, HumansInput, InputKind, NavError, NavTime, Navigator};
use crate::ros::msgs::geometry_msgs::TransformStamped;
use crate::ros::{TfBuffer, TfError};

/// A goal as it arrived: its position in its own frame, kept until replaced.
#[derive(Clone, Debug, PartialEq)]
pub struct FramedGoal {
    /// Stamp and position in `frame`.
    pub goal: GoalInput,
    /// The goal's `header.frame_id`.
    pub frame: String,
    /// Steady receive time, s.
    pub received: f64,
}

fn unavailable(input: InputKind, from: &str, to: &str, e: &TfError) -> NavError {
    NavError::TransformUnavailable {
        input,
        from: from.to_string(),
        to: to.to_string(),
        reason: e.to_string(),
    }
}

/// `humans` (positions and velocities in `frame`, stamped) in `odom_frame`, or why not.
pub fn humans_to_odom(
    tf: &TfBuffer,
    humans: &HumansInput,
    frame: &str,
    odom_frame: &str,
    tolerance: f64,
) -> Result<HumansInput, NavError> {
    let fail = |e: &TfError| unavailable(InputKind::Humans, frame, odom_frame, e);
    let pose = tf
        .lookup(odom_frame, frame, humans.stamp, tolerance)
        .map_err(|e| fail(&e))?;
    let mut out = Vec::with_capacity(humans.humans.len());
    for h in &humans.humans {
        let p = [h.position.x, h.position.y, 0.0];
        let moving = tf
            .frame_velocity(odom_frame, frame, h.stamp, tolerance, p)
            .map_err(|e| fail(&e))?;
        let q = pose.apply(p);
        let v = pose.rotate([h.velocity.x, h.velocity.y, 0.0]);
        out.push(HumanTrack {
            position: Vec2::new(q[0], q[1]),
            velocity: Vec2::new(v[0] + moving[0], v[1] + moving[1]),
            ..*h
        });
    }
    Ok(HumansInput {
        stamp: humans.stamp,
        humans: out,
    })
}

/// The goal's position in `odom_frame` at `at` (s, the decision time), or why not.
pub fn goal_to_odom(
    tf: &TfBuffer,
    goal: &FramedGoal,
    odom_frame: &str,
    at: f64,
    tolerance: f64,
) -> Result<Vec2, NavError> {
    let pose = tf
        .lookup(odom_frame, &goal.frame, at, tolerance)
        .map_err(|e| unavailable(InputKind::Goal, &goal.frame, odom_frame, &e))?;
    let p = pose.apply([goal.goal.x, goal.goal.y, 0.0]);
    Ok(Vec2::new(p[0], p[1]))
}

/// Whether `frame` is `odom_frame` (an empty frame id, or a leading `/`, counts as it).
pub fn is_odom_frame(frame: &str, odom_frame: &str) -> bool {
    let frame = frame.strip_prefix('/').unwrap_or(frame);
    frame.is_empty() || frame == odom_frame
}

/// The TF side of a navigator's inputs: the buffer `/tf` and `/tf_static` feed, and a goal
/// held in another frame than odom with whether the navigator holds it now.
#[derive(Debug, Default)]
pub struct FrameInputs {
    tf: TfBuffer,
    goal: Option<(FramedGoal, bool)>,
}

impl FrameInputs {
    /// An empty buffer, no goal.
    pub fn new() -> Self {
        Self::default()
    }

    /// Inserts one `/tf` (or, `is_static`, `/tf_static`) message; the refused transforms.
    pub fn insert(&mut self, transforms: &[TransformStamped], is_static: bool) -> Vec<TfError> {
        self.tf.insert_msgs(transforms, is_static)
    }

    /// `humans`, stamped in `frame`, in `odom_frame` (unchanged when already there).
    pub fn humans_in_odom(
        &self,
        humans: HumansInput,
        frame: &str,
        odom_frame: &str,
        tolerance: f64,
    ) -> Result<HumansInput, NavError> {
        if is_odom_frame(frame, odom_frame) {
            Ok(humans)
        } else {
            humans_to_odom(&self.tf, &humans, frame, odom_frame, tolerance)
        }
    }

    /// Makes `goal` (in `frame`, received at `received`) the goal: one in odom goes to
    /// `nav` at once, one in another frame is held and transformed at every
    /// [`Self::refresh_goal`] from the next decision on.
    pub fn take_goal(
        &mut self,
        nav: &mut Navigator,
        goal: GoalInput,
        frame: String,
        received: f64,
        odom_frame: &str,
    ) -> Result<(), NavError> {
        if is_odom_frame(&frame, odom_frame) {
            self.goal = None;
            nav.set_goal(goal, received)
        } else {
            let goal = FramedGoal {
                goal,
                frame,
                received,
            };
            self.goal = Some((goal, false));
            Ok(())
        }
    }

    /// Forgets a goal held in another frame (the navigator's own goal is the caller's).
    pub fn drop_goal(&mut self) {
        self.goal = None;
    }

    /// Whether `nav` has a usable goal: its own, or the held one when its last transform
    /// succeeded.
    pub fn goal_held(&self, nav: &Navigator) -> bool {
        match &self.goal {
            None => nav.goal().is_some(),
            Some((_, held)) => *held,
        }
    }

    /// Re-transforms a goal held in another frame into odom for the decision at `now`: moved
    /// within its episode while the navigator holds it, handed over anew after a failure, or
    /// marked unusable (the robot stops) while the transform is missing or too old.
    pub fn refresh_goal(
        &mut self,
        nav: &mut Navigator,
        now: NavTime,
        odom_frame: &str,
        tolerance: f64,
    ) {
        let Some((goal, held)) = &mut self.goal else {
            return;
        };
        match goal_to_odom(&self.tf, goal, odom_frame, now.stamp, tolerance) {
            Ok(p) => {
                if !(*held && nav.move_goal(p.x, p.y)) {
                    let input = GoalInput {
                        x: p.x,
                        y: p.y,
                        ..goal.goal
                    };
                    *held = nav.set_goal(input, goal.received).is_ok();
                }
            }
            Err(e) => {
                *held = false;
                let (stamp, received) = (goal.goal.stamp, goal.received);
                nav.invalidate(InputKind::Goal, e, stamp, received);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;
    use crate::ros::Isometry;
    use std::f64::consts::FRAC_PI_2;

    /// The robot drives along odom x at 1 m/s facing +y (yaw 90°), `/tf` at 20 Hz for 2 s;
    /// `camera` sits 0.2 m ahead of `base_link`, `map → odom` is a static 1 m shift in x.
    fn driving() -> TfBuffer {
        let mut tf = TfBuffer::new();
        for k in 0..=40 {
            let t = 0.05 * k as f64;
            tf.insert(
                "odom",
                "base_link",
                t,
                Isometry::planar(t, 0.0, FRAC_PI_2),
                false,
            )
            .unwrap();
        }
        tf.insert(
            "base_link",
            "camera",
            0.0,
            Isometry::planar(0.2, 0.0, 0.0),
            true,
        )
        .unwrap();
        tf.insert("map", "odom", 0.0, Isometry::planar(1.0, 0.0, 0.0), true)
            .unwrap();
        tf
    }

    #[test]
    fn a_standing_person_seen_from_a_moving_camera_stands_still_in_odom() {
        let tf = driving();
        // At t = 1 the base is at odom (1, 0), the camera at (1, 0.2) looking along +y. A
        // person 2 m ahead of it stands at odom (1, 2.2). The robot drives along odom x, to
        // the camera's right: the camera sees the person drift left (+y) at 1 m/s.
        let seen = HumansInput {
            stamp: 1.0,
            humans: vec![HumanTrack::at(7, vec2(2.0, 0.0), vec2(0.0, 1.0), 1.0)],
        };
        let odom = humans_to_odom(&tf, &seen, "camera", "odom", 0.1).unwrap();
        let h = odom.humans[0];
        assert!(
            (h.position - vec2(1.0, 2.2)).norm() < 1e-9,
            "{:?}",
            h.position
        );
        assert!(h.velocity.norm() < 1e-6, "{:?}", h.velocity);
        assert_eq!((h.id, odom.stamp), (7, 1.0));
        // A person walking along +y in odom at 1.5 m/s: in the camera, forward 1.5 m/s and
        // left 1 m/s; back in odom (0, 1.5).
        let walking = HumansInput {
            stamp: 1.0,
            humans: vec![HumanTrack::at(8, vec2(2.0, 0.0), vec2(1.5, 1.0), 1.0)],
        };
        let v = humans_to_odom(&tf, &walking, "camera", "odom", 0.1)
            .unwrap()
            .humans[0]
            .velocity;
        assert!((v - vec2(0.0, 1.5)).norm() < 1e-6, "{v:?}");
    }

    #[test]
    fn a_stale_or_unknown_frame_is_a_stop_naming_the_frames() {
        let tf = driving();
        let late = HumansInput {
            stamp: 2.5,
            humans: vec![],
        };
        let e = humans_to_odom(&tf, &late, "camera", "odom", 0.1).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("from `camera` to `odom`") && text.contains("`odom` ← `base_link`"),
            "{text}"
        );
        assert_eq!(e.label(), "transform_unavailable");
        let goal = FramedGoal {
            goal: GoalInput {
                stamp: 0.0,
                x: 1.0,
                y: 1.0,
            },
            frame: "earth".into(),
            received: 0.0,
        };
        let e = goal_to_odom(&tf, &goal, "odom", 1.0, 0.1).unwrap_err();
        assert!(e.to_string().contains("`earth` does not exist"), "{e}");
    }

    #[test]
    fn a_map_goal_follows_the_map_to_odom_correction() {
        let mut tf = driving();
        let goal = FramedGoal {
            goal: GoalInput {
                stamp: 0.0,
                x: 5.0,
                y: 3.0,
            },
            frame: "map".into(),
            received: 0.0,
        };
        assert_eq!(
            goal_to_odom(&tf, &goal, "odom", 1.0, 0.1),
            Ok(vec2(4.0, 3.0))
        );
        // Localisation corrects map → odom (a new static-like estimate, turned by 90°).
        tf.insert(
            "map",
            "odom",
            0.0,
            Isometry::planar(0.0, 0.0, FRAC_PI_2),
            true,
        )
        .unwrap();
        let p = goal_to_odom(&tf, &goal, "odom", 1.0, 0.1).unwrap();
        assert!((p - vec2(3.0, -5.0)).norm() < 1e-9, "{p:?}");
    }
}
