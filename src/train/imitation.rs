//! Imitation learning: collect demonstrations of the ORCA robot or of the oracle (in parallel:
//! pure simulation, no networks), store (state, return) pairs, then fit the value network by
//! MSE.

use super::config::{Demonstrator, ImitationConfig, TrainConfig};
use super::explorer::{return_targets, sample_episode, EpisodeError};
use super::replay::ReplayMemory;
use crate::policy::{Limited, Oracle, OracleConfig, VelocityLimits};
use crate::sim::{case_seed, scenario, OrcaParams, OrcaRobot, Outcome, Phase, RobotPolicy};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The oracle as a demonstrator (and relabeller), keeping the imitation config's clearance
/// from every human: a demonstration needs a good crossing, not the shortest one to the
/// centimetre, so its lattice is coarser and its budget smaller than the tables' reference
/// (whose ≈ 1.3 s of search per 10-human case made 3 000 demonstrations take over an hour of
/// CPU).
pub(super) fn demonstrating_oracle(
    il: &ImitationConfig,
    limits: Option<VelocityLimits>,
) -> OracleConfig {
    OracleConfig {
        resolution: 0.05,
        clearance: il.safety_space,
        clearance_growth: il.clearance_growth,
        max_clearance: il.max_clearance.unwrap_or(f64::INFINITY),
        max_expansions: 100_000,
        limits,
        ..OracleConfig::default()
    }
}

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

/// Runs `cfg.imitation.episodes` episodes of the demonstrator on the training seeds (2000 + i) with
/// `threads` workers and stores every success and collision episode's (state, return) pairs.
pub fn collect_demonstrations(
    cfg: &TrainConfig,
    memory: &mut ReplayMemory,
    threads: usize,
    progress: &indicatif::ProgressBar,
) -> Result<DemoStats, EpisodeError> {
    let sim = cfg.train_sim_config();
    let n = cfg.imitation.episodes;
    let params = OrcaParams {
        safety_space: cfg.imitation.safety_space,
        ..sim.orca
    };
    // The demonstrator as deployed, when asked: its commands within the base's limits.
    let limits = cfg
        .robot_limits
        .filter(|_| cfg.imitation.limited_demonstrator);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, crate::train::explorer::SampledEpisode)>> =
        Mutex::new(Vec::with_capacity(n));
    let failure: Mutex<Option<EpisodeError>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                let demonstrator: Box<dyn RobotPolicy> = match cfg.imitation.demonstrator {
                    Demonstrator::Orca => Box::new(OrcaRobot::new(params)),
                    Demonstrator::Oracle => {
                        Box::new(Oracle::new(demonstrating_oracle(&cfg.imitation, limits)))
                    }
                };
                let mut robot: Box<dyn RobotPolicy> = match limits {
                    None => demonstrator,
                    Some(l) => match Limited::new(demonstrator, l) {
                        Ok(limited) => Box::new(limited),
                        Err(e) => {
                            if let Ok(mut g) = failure.lock() {
                                g.get_or_insert(EpisodeError::Demonstrator(e));
                            }
                            return;
                        }
                    },
                };
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= n {
                        return;
                    }
                    let seed = case_seed(Phase::Train, i);
                    let mut world = scenario::generate(cfg.scenario, &sim, cfg.humans, seed);
                    match sample_episode(&mut world, &sim, robot.as_mut(), cfg.gamma, None, None) {
                        Ok(ep) => {
                            if let Ok(mut g) = results.lock() {
                                g.push((i, ep));
                            }
                            progress.inc(1);
                        }
                        Err(e) => {
                            if let Ok(mut g) = failure.lock() {
                                g.get_or_insert(EpisodeError::Demonstration {
                                    index: i,
                                    seed,
                                    source: Box::new(e),
                                });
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
        .map_err(|_| EpisodeError::Panicked("demonstration"))?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::ImitationConfig;

    #[test]
    fn the_oracle_demonstrates_near_straight_crossings() {
        let cfg = TrainConfig {
            humans: 5,
            imitation: ImitationConfig {
                episodes: 12,
                demonstrator: Demonstrator::Oracle,
                ..ImitationConfig::default()
            },
            ..TrainConfig::default()
        };
        cfg.validate().unwrap();
        let mut memory = ReplayMemory::new(10_000, cfg.humans);
        let bar = indicatif::ProgressBar::hidden();
        let stats = collect_demonstrations(&cfg, &mut memory, 2, &bar).unwrap();
        assert_eq!(memory.len(), stats.transitions);
        // It plans through the known future: every case crossed, none collided ...
        assert_eq!((stats.kept, stats.successes), (12, 12), "{stats:?}");
        // ... in close to the straight line's 63 steps of 0.25 s (16 m at 1 m/s), where ORCA's
        // yielding takes ~90.
        assert!(stats.transitions <= 12 * 70, "{stats:?}");
    }

    #[test]
    fn the_oracle_refuses_a_visible_robot_and_plans_within_the_limits_when_asked() {
        let cfg = TrainConfig {
            humans: 5,
            imitation: ImitationConfig {
                episodes: 6,
                demonstrator: Demonstrator::Oracle,
                ..ImitationConfig::default()
            },
            ..TrainConfig::default()
        };
        cfg.validate().unwrap();
        let mut visible = cfg.clone();
        visible.train_sim.robot_visible = Some(true);
        assert!(visible.validate().is_err());
        let mut limited = cfg;
        limited.imitation.limited_demonstrator = true;
        assert!(limited.validate().is_err(), "limited without robot_limits");
        limited.robot_limits = Some(VelocityLimits {
            max_speed: 1.0,
            max_accel: 2.0,
        });
        limited.validate().unwrap();
        let mut memory = ReplayMemory::new(10_000, limited.humans);
        let bar = indicatif::ProgressBar::hidden();
        let stats = collect_demonstrations(&limited, &mut memory, 2, &bar).unwrap();
        // The limited oracle still crosses every case; from rest it needs a step more than
        // the straight line's 63 to reach full speed.
        assert_eq!((stats.kept, stats.successes), (6, 6), "{stats:?}");
        assert!(stats.transitions >= 6 * 64, "{stats:?}");
    }
}
