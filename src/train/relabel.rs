//! Oracle relabelling — DAgger for a value network: the states the learned policy itself
//! visits are valued by the oracle's crossing from there, so the network learns what those
//! states are worth, not only the states a demonstrator visited.
//!
//! Why (docs/training.md, probes p23–p26): imitation fits the value only along the
//! demonstrator's paths; the greedy policy drifts off them (closer to the humans, later in
//! the episode) where the network extrapolates, and TD targets there learn the value of the
//! ε-greedy behaviour (probe p16: waiting). The oracle knows the humans' future (valid in
//! training: the robot is invisible), so its value from a visited state is the return of a
//! near-shortest collision-free crossing from it — the target the lookahead needs to rank
//! actions — whatever the behaviour did next.

use super::explorer::{return_targets, EpisodeError};
use crate::policy::oracle::{plan, OracleConfig};
use crate::sim::{SimConfig, Simulator, World};

/// The oracle's value of `world` (a snapshot part-way through an episode): the discounted
/// return (`discount` = γ^{Δt·v_pref}) of its plan replayed through the simulator, or `0`
/// (a timeout's) when it finds no collision-free crossing in the time left. The oracle
/// minimises time, not return: with a clearance below the discomfort distance its crossing
/// pays discomfort penalties a slower one would avoid (the configuration refuses that).
pub fn oracle_value(
    world: &World,
    sim: &SimConfig,
    oracle: &OracleConfig,
    discount: f64,
) -> Result<f32, EpisodeError> {
    let p = plan(world, sim, oracle)?;
    if !p.found {
        return Ok(0.0);
    }
    // The simulator, not the planner, says what the plan earns (discomfort included).
    let mut w = world.clone();
    let mut simulator = Simulator::new();
    let mut rewards = Vec::with_capacity(p.velocities.len());
    for v in &p.velocities {
        let r = simulator.step(&mut w, sim, *v)?;
        rewards.push(r.reward as f32);
        if r.event.outcome().is_some() {
            break;
        }
    }
    Ok(return_targets(&rewards, discount)
        .first()
        .copied()
        .unwrap_or(0.0))
}

/// Oracle values of the snapshots `worlds[offset], worlds[offset + stride], …`, as
/// (index, value) pairs.
pub fn relabel(
    worlds: &[World],
    sim: &SimConfig,
    oracle: &OracleConfig,
    discount: f64,
    stride: usize,
    offset: usize,
) -> Result<Vec<(usize, f32)>, EpisodeError> {
    (offset..worlds.len())
        .step_by(stride.max(1))
        .map(|i| Ok((i, oracle_value(&worlds[i], sim, oracle, discount)?)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::Oracle;
    use crate::sim::{run_episode, scenario, Preset, ScenarioKind};

    /// The demonstrators' lattice, clear of the discomfort zone (0.2 m): the oracle minimises
    /// time, so only a crossing that earns no discomfort penalty has the return it is valued at.
    fn coarse() -> OracleConfig {
        OracleConfig {
            resolution: 0.05,
            clearance: 0.2,
            max_expansions: 100_000,
            ..OracleConfig::default()
        }
    }

    #[test]
    fn a_crossing_part_way_along_is_worth_more_and_an_empty_one_is_the_straight_return() {
        let cfg = SimConfig::preset(Preset::Paper);
        let discount = 0.9f64.powf(cfg.time_step * cfg.robot_v_pref);
        // No humans: the straight line, 15.7 m to the goal disc at 1 m/s = 63 steps, success
        // reward 1 at the last, discounted 62 times.
        let empty = scenario::generate(ScenarioKind::Circle, &cfg, 0, 1000);
        let v0 = oracle_value(&empty, &cfg, &coarse(), discount).unwrap();
        let straight = discount.powi(62) as f32;
        assert!((v0 - straight).abs() < 1e-4, "{v0} vs {straight}");
        // Along the oracle's own crossing of a crowd, the value rises as the goal nears.
        let mut world = scenario::generate(ScenarioKind::Circle, &cfg, 10, 1001);
        let start = world.clone();
        let mut oracle = Oracle::new(coarse());
        run_episode(&mut world, &cfg, &mut oracle, 0, 1001, false).unwrap();
        let plan = oracle.plan().unwrap().clone();
        assert!(plan.found);
        let mut snapshots = vec![start.clone()];
        let mut w = start;
        let mut s = Simulator::new();
        for v in plan.velocities.iter().take(40) {
            s.step(&mut w, &cfg, *v).unwrap();
            snapshots.push(w.clone());
        }
        let values = relabel(&snapshots, &cfg, &coarse(), discount, 10, 0).unwrap();
        assert_eq!(
            values.iter().map(|(i, _)| *i).collect::<Vec<_>>(),
            [0, 10, 20, 30, 40]
        );
        for pair in values.windows(2) {
            assert!(pair[1].1 > pair[0].1, "{values:?}");
        }
        // The plan from step 40 reaches the goal no later than the rest of the first plan.
        let left = (plan.velocities.len() - 40) as i32;
        assert!(
            values[4].1 >= discount.powi(left - 1) as f32 - 1e-6,
            "{values:?}"
        );
    }

    #[test]
    fn a_doomed_state_is_worth_a_timeout() {
        let cfg = SimConfig::preset(Preset::Paper);
        let mut world = scenario::generate(ScenarioKind::Circle, &cfg, 1, 1000);
        // A human already overlapping the robot: no step from here is clear.
        world.humans[0].state.position = world.robot.position;
        assert_eq!(oracle_value(&world, &cfg, &coarse(), 0.9).unwrap(), 0.0);
        // And a clock that has run out leaves no crossing either.
        let mut late = scenario::generate(ScenarioKind::Circle, &cfg, 0, 1000);
        late.time = cfg.time_limit - cfg.time_step;
        assert_eq!(oracle_value(&late, &cfg, &coarse(), 0.9).unwrap(), 0.0);
    }
}
