//! Imitation learning from the ORCA demonstrator: collect demonstrations (in parallel: pure
//! simulation, no networks), store (state, return) pairs, then fit the value network by MSE.

use super::config::TrainConfig;
use super::explorer::{return_targets, sample_episode};
use super::replay::ReplayMemory;
use crate::geometry::{limit_velocity, Vec2};
use crate::policy::VelocityLimits;
use crate::sim::{
    case_seed, scenario, Observation, OrcaParams, OrcaRobot, Outcome, Phase, PolicyError,
    RobotPolicy,
};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// What the demonstrations produced.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DemoStats {
    /// Episodes run.
    pub episodes: usize,
    /// Episodes kept (success or collision).
    pub kept: usize,
    /// Successful episodes.
    pub successes: usize,
    /// Transitions stored.
    pub transitions: usize,
}

/// Runs `cfg.imitation.episodes` ORCA episodes on the training seeds (2000 + i) with
/// `threads` workers and stores every success and collision episode's (state, return) pairs.
pub fn collect_demonstrations(
    cfg: &TrainConfig,
    memory: &mut ReplayMemory,
    threads: usize,
    progress: &indicatif::ProgressBar,
) -> Result<DemoStats, String> {
    let sim = cfg.train_sim_config();
    let n = cfg.imitation.episodes;
    let params = OrcaParams {
        safety_space: cfg.imitation.safety_space,
        ..sim.orca
    };
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, crate::train::explorer::SampledEpisode)>> =
        Mutex::new(Vec::with_capacity(n));
    let failure: Mutex<Option<String>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                let mut robot = Limited {
                    inner: OrcaRobot::new(params),
                    limits: cfg
                        .robot_limits
                        .filter(|_| cfg.imitation.limited_demonstrator),
                };
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= n {
                        return;
                    }
                    let seed = case_seed(Phase::Train, i);
                    let mut world = scenario::generate(cfg.scenario, &sim, cfg.humans, seed);
                    match sample_episode(&mut world, &sim, &mut robot, cfg.gamma) {
                        Ok(ep) => {
                            if let Ok(mut g) = results.lock() {
                                g.push((i, ep));
                            }
                            progress.inc(1);
                        }
                        Err(e) => {
                            if let Ok(mut g) = failure.lock() {
                                g.get_or_insert(format!("demonstration {i} (seed {seed}): {e}"));
                            }
                            return;
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().ok().flatten() {
        return Err(e);
    }
    let mut episodes = results
        .into_inner()
        .map_err(|_| "a demonstration worker panicked".to_string())?;
    // Deterministic storage order whatever the thread count.
    episodes.sort_by_key(|(i, _)| *i);
    let discount = cfg.gamma.powf(sim.time_step * sim.robot_v_pref);
    let mut stats = DemoStats {
        episodes: n,
        ..Default::default()
    };
    for (_, ep) in &episodes {
        if ep.outcome == Outcome::Timeout {
            continue;
        }
        stats.kept += 1;
        stats.successes += usize::from(ep.outcome == Outcome::Success);
        stats.transitions += ep.states.len();
        memory.push(&ep.states, &return_targets(&ep.rewards, discount));
    }
    Ok(stats)
}

/// The demonstrator, its commands within the base's limits when it has them (the node's rule:
/// the reference is the current velocity, which in the simulator is the last command).
struct Limited {
    inner: OrcaRobot,
    limits: Option<VelocityLimits>,
}

impl RobotPolicy for Limited {
    fn name(&self) -> String {
        self.inner.name()
    }

    fn act(&mut self, obs: &Observation<'_>) -> Result<Vec2, PolicyError> {
        let v = self.inner.act(obs)?;
        Ok(match self.limits {
            Some(l) => limit_velocity(
                v,
                obs.robot.velocity,
                l.max_speed,
                l.max_accel * obs.time_step,
            ),
            None => v,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::AgentState;

    #[test]
    fn the_limited_demonstrator_keeps_the_limits_and_the_free_one_does_not() {
        let limits = VelocityLimits {
            max_speed: 1.0,
            max_accel: 2.0,
        };
        let robot = AgentState {
            position: Vec2::zeros(),
            velocity: Vec2::new(-1.0, 0.0),
            radius: 0.3,
            goal: Vec2::new(10.0, 0.0),
            v_pref: 1.0,
            heading: 0.0,
        };
        let obs = Observation {
            robot: &robot,
            humans: &[],
            time: 0.0,
            time_step: 0.25,
            next_humans: None,
        };
        let mut free = Limited {
            inner: OrcaRobot::new(OrcaParams::default()),
            limits: None,
        };
        let mut limited = Limited {
            inner: OrcaRobot::new(OrcaParams::default()),
            limits: Some(limits),
        };
        // Reversing from −1 m/s to +1 m/s: instantly when free, 0.5 m/s per step when limited.
        assert!((free.act(&obs).unwrap() - Vec2::new(1.0, 0.0)).norm() < 1e-9);
        assert!((limited.act(&obs).unwrap() - Vec2::new(-0.5, 0.0)).norm() < 1e-9);
    }
}
