//! Builders shared by the unit tests: agents, observed humans and observations with the
//! paper's defaults (radius 0.3 m, preferred speed 1 m/s, heading 0, Δt 0.25 s), so that a
//! test states only what matters to it. Compiled for tests only.
//!
//! Positions, velocities and goals are `(x, y)` pairs, world (= odom) frame, SI units.

use crate::geometry::Vec2;
use crate::sim::{AgentState, ObservableState, Observation};

fn v(p: (f64, f64)) -> Vec2 {
    Vec2::new(p.0, p.1)
}

/// An agent at `position` moving at `velocity` toward `goal` (radius 0.3 m, preferred speed
/// 1 m/s, heading 0).
pub fn agent(position: (f64, f64), velocity: (f64, f64), goal: (f64, f64)) -> AgentState {
    AgentState {
        position: v(position),
        velocity: v(velocity),
        radius: 0.3,
        goal: v(goal),
        v_pref: 1.0,
        heading: 0.0,
    }
}

/// An agent at rest at `position` bound for `goal` at preferred speed `v_pref` (radius 0.3 m,
/// heading 0): the simulator's and the crowd models' tests.
pub fn agent_at_rest(position: Vec2, goal: Vec2, v_pref: f64) -> AgentState {
    AgentState {
        v_pref,
        ..agent((position.x, position.y), (0.0, 0.0), (goal.x, goal.y))
    }
}

/// A robot at rest at the origin, bound for `goal`.
pub fn robot_to(goal: (f64, f64)) -> AgentState {
    agent((0.0, 0.0), (0.0, 0.0), goal)
}

/// A human as the robot observes it, radius 0.3 m.
pub fn human(position: (f64, f64), velocity: (f64, f64)) -> ObservableState {
    human_with_radius(position, velocity, 0.3)
}

/// A human as the robot observes it, radius `radius` (m).
pub fn human_with_radius(
    position: (f64, f64),
    velocity: (f64, f64),
    radius: f64,
) -> ObservableState {
    ObservableState {
        position: v(position),
        velocity: v(velocity),
        radius,
    }
}

/// What a policy sees at time 0 with Δt 0.25 s and no forecast of the humans.
pub fn observation<'a>(robot: &'a AgentState, humans: &'a [ObservableState]) -> Observation<'a> {
    Observation {
        robot,
        humans,
        time: 0.0,
        time_step: 0.25,
        next_humans: None,
        human_ids: None,
    }
}
