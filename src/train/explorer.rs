//! Sampling episodes for training: the joint state at every decision and the reward that
//! followed, and the value targets computed from them.

use crate::policy::nets::ValueNet;
use crate::policy::state::JointState;
use crate::sim::{Observation, Outcome, RobotPolicy, SimConfig, Simulator, World};
use tch::Tensor;

/// One sampled episode: `states[i]` is the joint state the robot saw before its i-th action and
/// `rewards[i]` the reward of that step.
#[derive(Clone, Debug)]
pub struct SampledEpisode {
    /// Agent-centric joint states, one per decision.
    pub states: Vec<JointState>,
    /// Rewards, one per step.
    pub rewards: Vec<f32>,
    /// How it ended.
    pub outcome: Outcome,
    /// Episode duration, s.
    pub time: f64,
    /// Discounted return from the start.
    pub discounted_return: f64,
}

/// Runs `policy` in `world` to the end, keeping states and rewards.
pub fn sample_episode(
    world: &mut World,
    cfg: &SimConfig,
    policy: &mut dyn RobotPolicy,
    gamma: f64,
) -> Result<SampledEpisode, String> {
    let mut sim = Simulator::new();
    policy.reset();
    let mut states = Vec::new();
    let mut rewards = Vec::new();
    let mut humans = Vec::with_capacity(world.humans.len());
    let discount = gamma.powf(cfg.time_step * world.robot.v_pref);
    let mut ret = 0.0;
    let mut w = 1.0;
    loop {
        humans.clear();
        humans.extend(world.humans.iter().map(|h| h.state.observable()));
        states.push(JointState::new(&world.robot, &humans).map_err(|e| e.to_string())?);
        let obs = Observation {
            robot: &world.robot,
            humans: &humans,
            time: world.time,
            time_step: cfg.time_step,
        };
        let action = policy.act(&obs).map_err(|e| e.to_string())?;
        let r = sim.step(world, cfg, action).map_err(|e| e.to_string())?;
        rewards.push(r.reward as f32);
        ret += w * r.reward;
        w *= discount;
        if let Some(outcome) = r.event.outcome() {
            return Ok(SampledEpisode {
                states,
                rewards,
                outcome,
                time: world.time,
                discounted_return: ret,
            });
        }
    }
}

/// Imitation targets: the discounted return from each state,
/// `v_i = Σ_{t ≥ i} γ̄^{t−i} r_t` with `γ̄ = γ^{Δt·v_pref}`.
pub fn return_targets(rewards: &[f32], discount: f64) -> Vec<f32> {
    let mut out = vec![0.0f32; rewards.len()];
    let mut acc = 0.0f64;
    for i in (0..rewards.len()).rev() {
        acc = rewards[i] as f64 + discount * acc;
        out[i] = acc as f32;
    }
    out
}

/// TD targets: `v_i = r_i + γ̄·V_target(s_{i+1})`, and `v_last = r_last` (the episode ended in
/// a terminal state: only success and collision episodes are stored).
pub fn td_targets(episode: &SampledEpisode, target: &dyn ValueNet, discount: f64) -> Vec<f32> {
    let n = episode.states.len();
    let mut out: Vec<f32> = episode.rewards.clone();
    if n > 1 {
        let next = JointState::to_batch(&episode.states[1..]);
        let values: Vec<f32> = tch::no_grad(|| {
            let v: Tensor = target.forward(&next);
            Vec::try_from(v.reshape([-1])).unwrap_or_default()
        });
        for (i, v) in values.iter().enumerate().take(n - 1) {
            out[i] += (discount as f32) * v;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn return_targets_discount_backwards() {
        let t = return_targets(&[0.0, -0.05, 1.0], 0.5);
        assert!((t[2] - 1.0).abs() < 1e-6);
        assert!((t[1] - (-0.05 + 0.5)).abs() < 1e-6);
        assert!((t[0] - 0.5 * (-0.05 + 0.5)).abs() < 1e-6);
    }
}
