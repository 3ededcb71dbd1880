//! What the navigator hands back: the base-frame [`Command`], the per-period [`TickOutput`]
//! with its [`TickAction`] (command, the one zero, or silence), per-human attention and the
//! input ages for diagnostics. Plain data; the rule that produces them is
//! [`crate::nav::Navigator::tick`].

use super::error::NavError;
use crate::geometry::Vec2;

/// A velocity command in the base frame (`geometry_msgs/Twist` of `cmd_vel`). Holonomic: the
/// robot translates and never turns (`wz = 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Forward velocity, base frame, m/s.
    pub vx: f64,
    /// Leftward velocity, base frame, m/s.
    pub vy: f64,
    /// Yaw rate, rad/s (always `0.0`).
    pub wz: f64,
    /// ROS-clock time it was planned for, s (the stamp of a `TwistStamped`).
    pub stamp: f64,
}

impl Command {
    /// The stop command at `stamp` (s; a non-finite stamp becomes `0.0`, so no command ever
    /// carries a NaN).
    pub fn zero(stamp: f64) -> Self {
        let stamp = if stamp.is_finite() { stamp } else { 0.0 };
        Command {
            vx: 0.0,
            vy: 0.0,
            wz: 0.0,
            stamp,
        }
    }

    /// Planar speed `√(vx² + vy²)`, m/s.
    pub fn speed(&self) -> f64 {
        self.vx.hypot(self.vy)
    }
}

/// The attention weight the policy gave one tracked human (for the RViz markers).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HumanAttention {
    /// The track id ([`crate::nav::HumanTrack::id`]).
    pub id: u64,
    /// The weight, as the policy reports it (CAM-RL: softmax over the kept humans).
    pub weight: f32,
}

/// What the node publishes this period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TickAction {
    /// Healthy: publish this fresh command.
    Command(Command),
    /// The first failing period: publish this zero command, once.
    Stop(Command),
    /// Still failing (or goal reached) after the zero: publish nothing.
    Silent,
}

/// The outcome of one control period ([`crate::nav::Navigator::tick`]).
#[derive(Clone, Debug, PartialEq)]
pub struct TickOutput {
    /// What to publish on `cmd_vel`.
    pub action: TickAction,
    /// Why there is no fresh command (`None` when healthy); for diagnostics and logs.
    pub reason: Option<NavError>,
    /// Attention per kept human, nearest first; empty on failure or for policies without.
    pub attention: Vec<HumanAttention>,
    /// The limited command in the odom frame, m/s (for the "chosen velocity" marker); `None`
    /// on failure.
    pub velocity_odom: Option<Vec2>,
    /// Time spent in [`crate::nav::Navigator::plan`], ms (wall clock; diagnostics only).
    pub planning_ms: f64,
}

impl TickOutput {
    /// The command to publish this period, if any.
    pub fn command(&self) -> Option<&Command> {
        match &self.action {
            TickAction::Command(c) | TickAction::Stop(c) => Some(c),
            TickAction::Silent => None,
        }
    }
}

/// Ages of the newest message per input at some `now`, s (`None`: nothing received yet); for
/// `/diagnostics`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputAges {
    /// Odometry age, s.
    pub odom: Option<f64>,
    /// Humans age, s.
    pub humans: Option<f64>,
    /// Goal age, s.
    pub goal: Option<f64>,
}
