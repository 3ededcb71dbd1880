//! An upper bound on any state's value from the geometry alone.
//!
//! Under eq. 5 (and CrowdNav's reward) the only positive reward is the goal's, and a robot
//! `d_g` from its goal needs at least `(d_g − r) / (v_pref·Δt)` steps to reach it (the goal
//! counts as reached within one robot radius `r`; no action is faster than `v_pref`). So for
//! every policy `V(s) ≤ R_goal · γ^{max(0, d_g − r − v_pref·Δt)}` (γ per second at 1 m/s, as
//! the discount `γ^{Δt·v_pref}` per step reads).
//!
//! Why: a value network extrapolates outside the states it was trained on, and TD learning
//! with a greedy lookahead chases whatever extrapolates high — far from the goal, where no
//! reward ever anchors the values, that runs away (probe p16: the robot drove *away* from its
//! goal). Capping every bootstrapped value by this bound keeps the targets and the scores
//! admissible; it never changes the value of a state whose estimate is already below it.

use super::state::JointState;
use crate::sim::RewardConfig;

/// The bound for one reward and discount.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValueBound {
    gamma: f64,
    time_step: f64,
    goal_reward: f64,
}

impl ValueBound {
    /// The bound under `reward` with discount `gamma` and step `time_step` (s).
    pub fn new(reward: &RewardConfig, gamma: f64, time_step: f64) -> Self {
        ValueBound {
            gamma,
            time_step,
            goal_reward: reward.success_reward.max(0.0),
        }
    }

    /// The bound of a robot `d_g` m from its goal with preferred speed `v_pref` (m/s) and
    /// radius `radius` (m).
    pub fn at(&self, d_g: f64, v_pref: f64, radius: f64) -> f64 {
        let metres = (d_g - radius - v_pref.max(0.0) * self.time_step).max(0.0);
        self.goal_reward * self.gamma.powf(metres)
    }

    /// The bound of a joint state (its robot features `[d_g, v_pref, v_x, v_y, r]`).
    pub fn of(&self, state: &JointState) -> f64 {
        let r = &state.robot;
        self.at(f64::from(r[0]), f64::from(r[1]), f64::from(r[4]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Preset, SimConfig};

    fn bound() -> ValueBound {
        ValueBound::new(&SimConfig::preset(Preset::Paper).reward, 0.9, 0.25)
    }

    #[test]
    fn the_bound_is_the_goal_reward_within_a_step_and_decays_with_distance() {
        let b = bound();
        assert_eq!(b.at(0.2, 1.0, 0.3), 1.0);
        assert_eq!(b.at(0.55, 1.0, 0.3), 1.0);
        assert!((b.at(16.0, 1.0, 0.3) - 0.9f64.powf(15.45)).abs() < 1e-12);
        assert!(b.at(10.0, 1.0, 0.3) > b.at(10.5, 1.0, 0.3));
    }

    /// The fastest possible approach — straight at v_pref, no human — earns exactly the
    /// discounted goal reward the bound allows (up to the last partial step).
    #[test]
    fn the_straight_line_at_full_speed_meets_the_bound() {
        let b = bound();
        let (d, v, r, dt) = (8.0f64, 1.0f64, 0.3f64, 0.25f64);
        let steps = ((d - r) / (v * dt)).ceil();
        let value = 0.9f64.powf(dt * v * (steps - 1.0));
        let cap = b.at(d, v, r);
        assert!(value <= cap + 1e-12, "{value} > {cap}");
        assert!(
            value > cap * 0.9f64.powf(dt),
            "the bound is loose: {value} vs {cap}"
        );
    }
}
