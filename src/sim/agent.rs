//! Agents: the full state of the robot and of each human, and what others can observe.

use crate::geometry::Vec2;
use serde::{Deserialize, Serialize};

/// Index of a human in [`crate::sim::World::humans`]; a `Copy` handle, not a reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct AgentId(pub usize);

/// Full state of an agent (eq. 1 + eq. 2 of the paper), world frame, SI units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentState {
    /// Position, m.
    pub position: Vec2,
    /// Velocity, m/s.
    pub velocity: Vec2,
    /// Disc radius, m.
    pub radius: f64,
    /// Goal position, m.
    pub goal: Vec2,
    /// Preferred speed, m/s.
    pub v_pref: f64,
    /// Heading, rad (direction of the last non-zero velocity).
    pub heading: f64,
}

impl AgentState {
    /// What other agents see of this one (eq. 1).
    pub fn observable(&self) -> ObservableState {
        ObservableState {
            position: self.position,
            velocity: self.velocity,
            radius: self.radius,
        }
    }

    /// Distance from the position to the goal, m.
    pub fn goal_distance(&self) -> f64 {
        (self.goal - self.position).norm()
    }

    /// Whether every field is finite.
    pub fn is_finite(&self) -> bool {
        self.position.iter().all(|v| v.is_finite())
            && self.velocity.iter().all(|v| v.is_finite())
            && self.goal.iter().all(|v| v.is_finite())
            && self.radius.is_finite()
            && self.v_pref.is_finite()
            && self.heading.is_finite()
    }
}

/// The observable part of an agent's state (eq. 1): position, velocity, radius.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObservableState {
    /// Position, m.
    pub position: Vec2,
    /// Velocity, m/s.
    pub velocity: Vec2,
    /// Disc radius, m.
    pub radius: f64,
}

/// How a simulated human chooses its velocity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HumanPolicyKind {
    /// Optimal Reciprocal Collision Avoidance (RVO2's algorithm), [`crate::sim::orca`].
    Orca,
    /// Helbing's Social Force Model, [`crate::sim::social_force`].
    SocialForce,
}

/// A simulated human: its state and the policy that moves it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Human {
    /// Full state, world frame.
    pub state: AgentState,
    /// The policy that drives it.
    pub policy: HumanPolicyKind,
}
