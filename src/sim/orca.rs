//! ORCA (Optimal Reciprocal Collision Avoidance), faithful to the RVO2 library.
//!
//! PLACEHOLDER API: the solver body is being written (issue 2). Keep the signatures.

use super::agent::{AgentState, ObservableState};
use crate::geometry::Vec2;
use serde::{Deserialize, Serialize};

/// ORCA parameters (RVO2 names; defaults of DESIGN §2 / CrowdNav).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrcaParams {
    /// Neighbours farther than this are ignored, m (default: `10`).
    pub neighbor_dist: f64,
    /// At most this many nearest neighbours are considered (default: `10`).
    pub max_neighbors: usize,
    /// Time horizon for other agents, s (default: `5`).
    pub time_horizon: f64,
    /// Extra clearance added to the agent's radius, m (default: `0`; the IL demonstrator uses `0.15`).
    pub safety_space: f64,
    /// Fixed radius padding as CrowdNav's `radius + 0.01`, m (default: `0.01`).
    pub radius_padding: f64,
}

impl Default for OrcaParams {
    fn default() -> Self {
        OrcaParams {
            neighbor_dist: 10.0,
            max_neighbors: 10,
            time_horizon: 5.0,
            safety_space: 0.0,
            radius_padding: 0.01,
        }
    }
}

/// Reusable ORCA solver: holds only scratch buffers, so one per thread avoids allocation.
#[derive(Debug, Default, Clone)]
pub struct OrcaSolver {}

impl OrcaSolver {
    /// A solver with empty scratch buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// The collision-free velocity closest to `pref_velocity` for `me` among `others`
    /// (their current velocities), with speed at most `me.v_pref`.
    pub fn compute_velocity(
        &mut self,
        me: &AgentState,
        others: &[ObservableState],
        pref_velocity: Vec2,
        params: &OrcaParams,
        time_step: f64,
    ) -> Vec2 {
        let _ = (others, params, time_step);
        let n = pref_velocity.norm();
        if n > me.v_pref {
            pref_velocity * (me.v_pref / n)
        } else {
            pref_velocity
        }
    }
}

/// CrowdNav's preferred velocity: toward the goal, unit length, or the raw vector within 1 m.
pub fn preferred_velocity(me: &AgentState) -> Vec2 {
    let v = me.goal - me.position;
    let n = v.norm();
    if n > 1.0 {
        v / n
    } else {
        v
    }
}
