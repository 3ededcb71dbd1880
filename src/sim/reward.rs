//! The reward of one step, as a pure function of what happened in it.
//!
//! Shared by the simulator (the reward an episode earns) and the policy's one-step lookahead
//! (the reward a candidate action would earn), so that both use one definition.

use super::preset::{RewardConfig, RewardKind};

/// Whether a step with this smallest robot–human surface distance is a collision: `d ≤ 0`
/// for `paper` (eq. 5 as printed, touching counts), `d < 0` for `crowdnav`.
pub fn is_collision(cfg: &RewardConfig, min_distance: f64) -> bool {
    match cfg.kind {
        RewardKind::Paper => min_distance <= 0.0,
        RewardKind::CrowdNav => min_distance < 0.0,
    }
}

/// Reward of a step whose smallest robot–human surface distance during the step was
/// `min_distance` (m; ≤ 0 means contact) and that ended with the robot at its goal or not.
///
/// `paper` (eq. 5, in its printed order): `d ≤ 0` → `collision_penalty`;
/// `d < discomfort_dist` → `−0.1 + d/2` (× Δt with `discomfort_time_scaled`); goal →
/// `success_reward`; else 0.
/// `crowdnav`: collision, then goal, then `(d − discomfort_dist)·factor·Δt`.
pub fn step_reward(
    cfg: &RewardConfig,
    min_distance: f64,
    reached_goal: bool,
    time_step: f64,
) -> f64 {
    match cfg.kind {
        RewardKind::Paper => {
            if min_distance <= 0.0 {
                cfg.collision_penalty
            } else if cfg.goal_first && reached_goal {
                cfg.success_reward
            } else if min_distance < cfg.discomfort_dist {
                let scale = if cfg.discomfort_time_scaled {
                    time_step
                } else {
                    1.0
                };
                (-0.1 + min_distance / 2.0) * scale
            } else if reached_goal {
                cfg.success_reward
            } else {
                0.0
            }
        }
        RewardKind::CrowdNav => {
            if min_distance < 0.0 {
                cfg.collision_penalty
            } else if reached_goal {
                cfg.success_reward
            } else if min_distance < cfg.discomfort_dist {
                (min_distance - cfg.discomfort_dist) * cfg.discomfort_factor * time_step
            } else {
                0.0
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Preset, SimConfig};

    fn paper() -> RewardConfig {
        SimConfig::preset(Preset::Paper).reward
    }

    #[test]
    fn eq5_collision_branch_includes_zero_distance() {
        let c = paper();
        assert_eq!(step_reward(&c, -0.3, false, 0.25), -0.1);
        assert_eq!(step_reward(&c, 0.0, false, 0.25), -0.1);
        assert_eq!(step_reward(&c, 0.0, true, 0.25), -0.1);
    }

    #[test]
    fn eq5_discomfort_branch_is_linear_and_vanishes_at_its_boundary() {
        let c = paper();
        let tiny = 1e-9;
        assert!((step_reward(&c, tiny, false, 0.25) - (-0.1 + tiny / 2.0)).abs() < 1e-15);
        assert!((step_reward(&c, 0.1, false, 0.25) - (-0.05)).abs() < 1e-12);
        let just_below = 0.2 - 1e-9;
        assert!(
            (step_reward(&c, just_below, false, 0.25) - (-0.1 + just_below / 2.0)).abs() < 1e-12
        );
        assert!(step_reward(&c, just_below, false, 0.25) < 0.0);
        // Printed order of eq. 5: discomfort comes before the goal branch.
        assert!(step_reward(&c, 0.1, true, 0.25) < 0.0);
    }

    #[test]
    fn time_scaled_reading_pays_discomfort_per_second_and_nothing_else_changes() {
        let c = RewardConfig {
            discomfort_time_scaled: true,
            ..paper()
        };
        assert!((step_reward(&c, 0.1, false, 0.25) - (-0.05 * 0.25)).abs() < 1e-12);
        assert!((step_reward(&c, 0.1, false, 0.5) - (-0.05 * 0.5)).abs() < 1e-12);
        assert_eq!(step_reward(&c, 0.0, false, 0.25), -0.1);
        assert_eq!(step_reward(&c, 0.5, true, 0.25), 1.0);
        assert_eq!(step_reward(&c, 0.5, false, 0.25), 0.0);
    }

    #[test]
    fn goal_first_pays_the_goal_beside_a_human_but_never_through_one() {
        let c = RewardConfig {
            goal_first: true,
            ..paper()
        };
        assert_eq!(step_reward(&c, 0.1, true, 0.25), 1.0);
        assert!(step_reward(&paper(), 0.1, true, 0.25) < 0.0);
        assert_eq!(step_reward(&c, 0.0, true, 0.25), -0.1);
        assert!((step_reward(&c, 0.1, false, 0.25) - (-0.05)).abs() < 1e-12);
    }

    #[test]
    fn eq5_goal_and_otherwise_branches() {
        let c = paper();
        assert_eq!(step_reward(&c, 0.2, true, 0.25), 1.0);
        assert_eq!(step_reward(&c, 0.2, false, 0.25), 0.0);
        assert_eq!(step_reward(&c, 5.0, false, 0.25), 0.0);
    }

    #[test]
    fn crowdnav_reward_matches_its_definition() {
        let c = SimConfig::preset(Preset::CrowdNav).reward;
        assert_eq!(step_reward(&c, -0.01, true, 0.25), -0.25);
        assert_eq!(step_reward(&c, 0.1, true, 0.25), 1.0);
        assert!((step_reward(&c, 0.1, false, 0.25) - (-0.1 * 0.5 * 0.25)).abs() < 1e-12);
        assert_eq!(step_reward(&c, 0.2, false, 0.25), 0.0);
    }
}
