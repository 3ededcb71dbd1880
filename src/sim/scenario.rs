//! Scenario generators: circle and square crossing.
//!
//! PLACEHOLDER: the generators are being written (issue 2). Keep the signatures.

use super::agent::{AgentState, Human, HumanPolicyKind};
use super::preset::{ScenarioKind, SimConfig};
use super::world::World;
use crate::geometry::Vec2;

/// Which fixed set of cases a seed belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The 500 (up to 1000) test cases, seeds 1000 + i.
    Test,
    /// Validation cases, seeds i.
    Val,
    /// Training episodes, seeds 2000 + i.
    Train,
}

/// The scenario seed of case `i` of a phase (CrowdNav's scheme).
pub fn case_seed(phase: Phase, i: usize) -> u64 {
    match phase {
        Phase::Val => i as u64,
        Phase::Test => 1000 + i as u64,
        Phase::Train => 2000 + i as u64,
    }
}

/// Generates the world of one case: the robot at (0, −R) heading for (0, +R) and `n_humans` humans.
pub fn generate(kind: ScenarioKind, cfg: &SimConfig, n_humans: usize, seed: u64) -> World {
    let _ = (kind, seed);
    let r = cfg.circle_radius;
    let robot = AgentState {
        position: Vec2::new(0.0, -r),
        velocity: Vec2::zeros(),
        radius: cfg.robot_radius,
        goal: Vec2::new(0.0, r),
        v_pref: cfg.robot_v_pref,
        heading: std::f64::consts::FRAC_PI_2,
    };
    let humans = (0..n_humans)
        .map(|i| {
            let a = i as f64 / n_humans as f64 * std::f64::consts::TAU;
            let p = Vec2::new(r * a.cos(), r * a.sin());
            Human {
                state: AgentState {
                    position: p,
                    velocity: Vec2::zeros(),
                    radius: cfg.human_radius,
                    goal: -p,
                    v_pref: 1.0,
                    heading: 0.0,
                },
                policy: if i % 2 == 0 { HumanPolicyKind::Orca } else { HumanPolicyKind::SocialForce },
            }
        })
        .collect();
    World::new(robot, humans)
}
