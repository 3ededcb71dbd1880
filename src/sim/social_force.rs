//! Helbing's Social Force Model.
//!
//! PLACEHOLDER API: the model body is being written (issue 2). Keep the signatures.

use super::agent::{AgentState, ObservableState};
use crate::geometry::Vec2;
use serde::{Deserialize, Serialize};

/// Social Force parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SocialForceParams {
    /// Relaxation time τ toward the desired velocity, s (default: `0.5`).
    pub relaxation_time: f64,
    /// Repulsion strength A, m/s² (default: `2.0`).
    pub repulsion_strength: f64,
    /// Repulsion range B, m (default: `0.3`).
    pub repulsion_range: f64,
    /// Speed cap as a multiple of v_pref (default: `1.3`).
    pub max_speed_factor: f64,
}

impl Default for SocialForceParams {
    fn default() -> Self {
        SocialForceParams {
            relaxation_time: 0.5,
            repulsion_strength: 2.0,
            repulsion_range: 0.3,
            max_speed_factor: 1.3,
        }
    }
}

/// The velocity of `me` after one step of Δt under the social forces of `others`.
pub fn compute_velocity(
    me: &AgentState,
    others: &[ObservableState],
    params: &SocialForceParams,
    time_step: f64,
) -> Vec2 {
    let _ = (others, time_step);
    let to_goal = me.goal - me.position;
    let n = to_goal.norm();
    if n < 1e-9 {
        return Vec2::zeros();
    }
    let v = to_goal / n * me.v_pref;
    let cap = me.v_pref * params.max_speed_factor;
    if v.norm() > cap {
        v * (cap / v.norm())
    } else {
        v
    }
}
