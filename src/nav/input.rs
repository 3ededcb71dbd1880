//! Plain input types of the navigation core: what the node's input conversion (`nodes/nav/inputs.rs`), the bag replay and the
//! closed-loop tests hand to [`crate::nav::Navigator`]. SI units, REP-103 axes (x forward,
//! y left, yaw counter-clockwise), REP-105 frames (`odom` fixed, `base_link` on the robot).
//!
//! Stamps are seconds on the caller's ROS clock (`/clock` under `use_sim_time`, system time
//! otherwise); the same clock gives [`crate::nav::NavTime::stamp`]. These are plain data: the
//! navigator checks their values when they arrive (`tracking.rs` for humans).

use crate::geometry::Vec2;

/// One tracked human, odom frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HumanTrack {
    /// Track id, stable across messages for the same person.
    pub id: u64,
    /// Position, odom frame, m.
    pub position: Vec2,
    /// Velocity, odom frame, m/s (must not exceed `NavConfig::max_human_speed`).
    pub velocity: Vec2,
    /// Disc radius, m; `None` uses `NavConfig::human_radius`. When given it must be finite
    /// and in `(0, 5]`.
    pub radius: Option<f64>,
    /// When `position` was measured, s (ROS clock); usually the message's header stamp.
    pub stamp: f64,
    /// The tracker's confidence in `[0, 1]` (`TrackedHuman.confidence`, `Person.reliability`);
    /// `None` when the message type has none. Below `NavConfig::min_track_confidence` the
    /// track is dropped.
    pub confidence: Option<f64>,
    /// Whether the tracker predicts this human without a measurement
    /// (`TrackedHuman.is_occluded`); dropped only with `NavConfig::drop_occluded_tracks`.
    pub occluded: bool,
}

impl HumanTrack {
    /// A visible track of unknown radius and confidence: `id` at `position` (m) moving at
    /// `velocity` (m/s), odom frame, measured at `stamp` (s).
    pub fn at(id: u64, position: Vec2, velocity: Vec2, stamp: f64) -> Self {
        HumanTrack {
            id,
            position,
            velocity,
            radius: None,
            stamp,
            confidence: None,
            occluded: false,
        }
    }
}

/// One batch of tracked humans (one `TrackedHumanArray` message). An empty batch means "no
/// humans around" and is valid; no batch at all means the tracker is silent (stale).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HumansInput {
    /// Header stamp of the batch, s (ROS clock).
    pub stamp: f64,
    /// The tracks; order does not matter.
    pub humans: Vec<HumanTrack>,
}

/// One odometry message: pose in the odom frame, twist in the base (child) frame, as
/// `nav_msgs/Odometry` defines them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdomInput {
    /// Header stamp, s (ROS clock).
    pub stamp: f64,
    /// Position x, odom frame, m.
    pub x: f64,
    /// Position y, odom frame, m.
    pub y: f64,
    /// Heading of `base_link` in the odom frame, rad (any value; wrapped where used).
    pub yaw: f64,
    /// Forward velocity, base frame, m/s.
    pub vx: f64,
    /// Leftward velocity, base frame, m/s.
    pub vy: f64,
    /// Yaw rate, rad/s.
    pub wz: f64,
}

/// A goal position, odom frame (the orientation of a `PoseStamped` is ignored: the policy is
/// holonomic and the goal is a point).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalInput {
    /// Header stamp, s (ROS clock).
    pub stamp: f64,
    /// Goal x, odom frame, m.
    pub x: f64,
    /// Goal y, odom frame, m.
    pub y: f64,
}

impl OdomInput {
    /// The robot at rest at the odom origin, heading 0, at `stamp` (s).
    pub fn at_rest(stamp: f64) -> Self {
        OdomInput {
            stamp,
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
            vx: 0.0,
            vy: 0.0,
            wz: 0.0,
        }
    }

    /// The robot position, odom frame, m.
    pub fn position_odom(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }

    /// The planar twist, base frame, m/s.
    pub fn velocity_base(&self) -> Vec2 {
        Vec2::new(self.vx, self.vy)
    }
}

impl GoalInput {
    /// The goal position, odom frame, m.
    pub fn position_odom(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }
}
