//! Sampling episodes for training: the joint state at every decision and the reward that
//! followed, and the value targets computed from them.

use crate::policy::nets::ValueNet;
use crate::policy::state::{JointState, StateError};
use crate::policy::{
    HumanPrediction, Lookahead, LookaheadConfig, LookaheadConfigError, ValueBound,
};
use crate::sim::{
    Observation, Outcome, PolicyError, RobotPolicy, SimConfig, SimError, Simulator, World,
};
use tch::{nn, Tensor};

/// Why a sampled episode failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EpisodeError {
    /// The acting policy failed.
    #[error("policy: {0}")]
    Policy(#[from] PolicyError),
    /// The greedy backup's lookahead failed.
    #[error("greedy backup: {0}")]
    Backup(PolicyError),
    /// A joint state could not be built from the world.
    #[error("joint state: {0}")]
    State(#[from] StateError),
    /// The simulator refused a step.
    #[error("simulator: {0}")]
    Sim(#[from] SimError),
    /// The demonstrator could not be built (its velocity limits).
    #[error("demonstrator: {0}")]
    Demonstrator(LookaheadConfigError),
    /// A demonstration failed.
    #[error("demonstration {index} (seed {seed}): {source}")]
    Demonstration {
        /// Its index.
        index: usize,
        /// Its case seed.
        seed: u64,
        /// Why.
        source: Box<EpisodeError>,
    },
    /// A worker thread panicked.
    #[error("a {0} thread panicked")]
    Panicked(&'static str),
}

/// One sampled episode: `states[i]` is the joint state the robot saw before its i-th action and
/// `rewards[i]` the reward of that step.
#[derive(Clone, Debug)]
pub struct SampledEpisode {
    /// Agent-centric joint states, one per decision.
    pub states: Vec<JointState>,
    /// The joint state after the last step (what a truncated episode's target bootstraps on).
    pub final_state: JointState,
    /// Rewards, one per step.
    pub rewards: Vec<f32>,
    /// How it ended.
    pub outcome: Outcome,
    /// Episode duration, s.
    pub time: f64,
    /// Discounted return from the start.
    pub discounted_return: f64,
    /// The greedy backup of each state (`rl.targets: greedy_backup`; empty without one).
    pub backups: Vec<f32>,
    /// Oracle values of some states, as (index into `states`, value) (`rl.targets: oracle`;
    /// empty otherwise).
    pub relabelled: Vec<(usize, f32)>,
}

/// The greedy one-step backup `max_a [r(s, a) + γ̄·V_target(s'_a)]` of a sampled state, with
/// the humans' exact next states from the simulator (the robot is invisible to them in
/// training, so their next states do not depend on the action) and the trained lookahead's
/// scoring (terminal actions by their reward alone when it says so).
///
/// Why (docs/training.md, probe p16): a TD target `r + γ̄·V(s_{t+1})` on the sampled
/// trajectory learns the value of the ε-greedy behaviour; at ε ≈ 0.5 on a 16 m crossing that
/// behaviour rarely reaches the goal in 30 s and often collides, and the greedy lookahead
/// learns to wait. The backup values each state as the greedy policy would act from it, so
/// exploration only chooses which states are learned, not what they are worth. Measured, it
/// collapses (probes p16, p18: validation SR 0.87 → 0.12 in 500 episodes): the max over 81
/// noisy successors overestimates, as in Q-learning without a double estimator; not in the
/// recipe. It holds its own copy of the target network, synced with it, so that it can run on
/// the sampling thread.
pub struct GreedyBackup {
    vs: nn::VarStore,
    net: Box<dyn ValueNet>,
    engine: Lookahead,
}

impl std::fmt::Debug for GreedyBackup {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GreedyBackup").finish_non_exhaustive()
    }
}

impl GreedyBackup {
    /// A backup with `net` (whose variables live in `vs`, a copy of the target network) and
    /// the lookahead `config` (its human prediction is replaced by the simulator's forecast).
    pub fn new(
        vs: nn::VarStore,
        net: Box<dyn ValueNet>,
        config: &LookaheadConfig,
    ) -> Result<Self, LookaheadConfigError> {
        let config = LookaheadConfig {
            humans: HumanPrediction::Simulator,
            ..config.clone()
        };
        let engine = Lookahead::new(&config)?;
        Ok(GreedyBackup { vs, net, engine })
    }

    /// Copies the target network's weights in (after each target sync).
    pub fn sync(&mut self, target: &nn::VarStore) -> Result<(), tch::TchError> {
        self.vs.copy(target)
    }

    /// The backup of the state `obs` describes (which must carry the forecast).
    pub fn value(&mut self, obs: &Observation<'_>) -> Result<f32, PolicyError> {
        let best = self.engine.evaluate(self.net.as_ref(), obs)?;
        Ok(self.engine.scores()[best] as f32)
    }
}

/// Runs `policy` in `world` to the end, keeping states and rewards. When the policy
/// [wants a forecast](RobotPolicy::wants_forecast), every observation carries the humans'
/// exact next states ([`Simulator::forecast_humans`]). With a `backup`, every state's greedy
/// backup is computed too ([`SampledEpisode::backups`]). With `snapshots`, the world as it
/// was at each decision is appended there (for oracle relabelling, `train::relabel`).
pub fn sample_episode(
    world: &mut World,
    cfg: &SimConfig,
    policy: &mut dyn RobotPolicy,
    gamma: f64,
    mut backup: Option<&mut GreedyBackup>,
    mut snapshots: Option<&mut Vec<World>>,
) -> Result<SampledEpisode, EpisodeError> {
    let wants = policy.wants_forecast();
    let forecast = wants || backup.is_some();
    let mut backups = Vec::new();
    let mut sim = Simulator::new();
    policy.reset();
    policy.begin_episode(world, cfg)?;
    let mut states = Vec::new();
    let mut rewards = Vec::new();
    let mut humans = Vec::with_capacity(world.humans.len());
    let mut next_humans = Vec::with_capacity(world.humans.len());
    let discount = gamma.powf(cfg.time_step * world.robot.v_pref);
    let mut ret = 0.0;
    let mut w = 1.0;
    loop {
        humans.clear();
        humans.extend(world.humans.iter().map(|h| h.state.observable()));
        states.push(JointState::new(&world.robot, &humans)?);
        if let Some(s) = snapshots.as_deref_mut() {
            s.push(world.clone());
        }
        if forecast {
            sim.forecast_humans(world, cfg, &mut next_humans);
        }
        let obs = Observation {
            robot: &world.robot,
            humans: &humans,
            time: world.time,
            time_step: cfg.time_step,
            next_humans: forecast.then_some(next_humans.as_slice()),
            human_ids: None,
        };
        if let Some(b) = backup.as_deref_mut() {
            backups.push(b.value(&obs).map_err(EpisodeError::Backup)?);
        }
        // The policy sees the forecast only when it asked for it.
        let obs = Observation {
            next_humans: wants.then_some(next_humans.as_slice()),
            human_ids: None,
            ..obs
        };
        let action = policy.act(&obs)?;
        let r = sim.step(world, cfg, action)?;
        rewards.push(r.reward as f32);
        ret += w * r.reward;
        w *= discount;
        if let Some(outcome) = r.event.outcome() {
            humans.clear();
            humans.extend(world.humans.iter().map(|h| h.state.observable()));
            let final_state = JointState::new(&world.robot, &humans)?;
            return Ok(SampledEpisode {
                states,
                final_state,
                rewards,
                outcome,
                time: world.time,
                discounted_return: ret,
                backups,
                relabelled: Vec::new(),
            });
        }
    }
}

/// Imitation targets: the discounted return from each state,
/// `v_i = Σ_{t ≥ i} γ̄^{t−i} r_t` with `γ̄ = γ^{Δt·v_pref}`.
pub fn return_targets(rewards: &[f32], discount: f64) -> Vec<f32> {
    discounted_returns(rewards, discount, 0.0)
}

/// `v_i = Σ_k γ̄^k r_{i+k} + γ̄^{n-i}·tail`.
fn discounted_returns(rewards: &[f32], discount: f64, tail: f64) -> Vec<f32> {
    let mut out = vec![0.0f32; rewards.len()];
    let mut acc = tail;
    for i in (0..rewards.len()).rev() {
        acc = rewards[i] as f64 + discount * acc;
        out[i] = acc as f32;
    }
    out
}

/// What the last target of a timed-out (truncated) episode is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeoutTarget {
    /// `r_last + γ̄·V_target(s_T)`: the robot could have gone on.
    Bootstrap,
    /// `r_last + penalty`: a timeout is a failure, as the test protocol scores it.
    Terminal(f64),
}

/// TD targets: `v_i = r_i + γ̄·V_target(s_{i+1})`, with `V_target` capped by `bound` when
/// given. The last step of a terminal episode (success, collision) has `v_last = r_last`; a
/// truncated one (timeout) ends as `timeout` says.
pub fn td_targets(
    episode: &SampledEpisode,
    target: &dyn ValueNet,
    discount: f64,
    timeout: TimeoutTarget,
    bound: Option<&ValueBound>,
) -> Vec<f32> {
    let n = episode.states.len();
    let mut out: Vec<f32> = episode.rewards.clone();
    let truncated = !episode.outcome.is_terminal();
    let mut next: Vec<JointState> = episode.states.iter().skip(1).cloned().collect();
    match (truncated, timeout) {
        (true, TimeoutTarget::Bootstrap) => next.push(episode.final_state.clone()),
        (true, TimeoutTarget::Terminal(penalty)) => {
            if let Some(last) = out.last_mut() {
                *last += penalty as f32;
            }
        }
        (false, _) => {}
    }
    if !next.is_empty() {
        let batch = JointState::to_batch(&next);
        let values: Vec<f32> = tch::no_grad(|| {
            let v: Tensor = target.forward(&batch);
            Vec::try_from(v.reshape([-1])).unwrap_or_default()
        });
        for ((o, v), s) in out.iter_mut().zip(values.iter()).zip(&next).take(n) {
            let v = match bound {
                Some(b) => v.min(b.of(s) as f32),
                None => *v,
            };
            *o += (discount as f32) * v;
        }
    }
    out
}

/// Monte-Carlo targets: `v_i = Σ_k γ̄^k r_{i+k}`, the discounted return the sampled
/// trajectory actually earned from `s_i` (the behaviour's value, anchored in rewards rather
/// than in `V_target`, so nothing the network extrapolates is fed back to it). A terminal
/// episode ends at its last reward; a timeout ends as `timeout` says: bootstrapped once,
/// `γ̄^{n-i}·V_target(s_T)` (capped by `bound` when given), or terminal, `+ penalty`.
pub fn mc_targets(
    episode: &SampledEpisode,
    target: &dyn ValueNet,
    discount: f64,
    timeout: TimeoutTarget,
    bound: Option<&ValueBound>,
) -> Vec<f32> {
    let mut rewards = episode.rewards.clone();
    let mut tail = 0.0f64;
    if !episode.outcome.is_terminal() {
        match timeout {
            TimeoutTarget::Bootstrap => {
                let batch = JointState::to_batch(std::slice::from_ref(&episode.final_state));
                let v: f64 =
                    tch::no_grad(|| target.forward(&batch).reshape([-1]).double_value(&[0]));
                tail = match bound {
                    Some(b) => v.min(b.of(&episode.final_state)),
                    None => v,
                };
            }
            TimeoutTarget::Terminal(penalty) => {
                if let Some(last) = rewards.last_mut() {
                    *last += penalty as f32;
                }
            }
        }
    }
    discounted_returns(&rewards, discount, tail)
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::policy::nets::{NetKind, StateBatch};
    use crate::sim::AgentState;

    /// V = d_g of the state's robot.
    struct GoalDistance;

    impl ValueNet for GoalDistance {
        fn kind(&self) -> NetKind {
            NetKind::CamRl
        }
        fn forward(&self, batch: &StateBatch) -> Tensor {
            batch.robot.select(1, 0).shallow_clone()
        }
    }

    fn state_at(y: f64) -> JointState {
        let robot = AgentState {
            position: crate::geometry::Vec2::new(0.0, y),
            velocity: crate::geometry::Vec2::zeros(),
            radius: 0.3,
            goal: crate::geometry::Vec2::new(0.0, 10.0),
            v_pref: 1.0,
            heading: 0.0,
        };
        JointState::new(&robot, &[]).unwrap()
    }

    fn episode(outcome: Outcome) -> SampledEpisode {
        SampledEpisode {
            states: vec![state_at(0.0), state_at(1.0), state_at(2.0)],
            final_state: state_at(3.0),
            rewards: vec![0.0, -0.05, 0.0],
            outcome,
            time: 0.75,
            discounted_return: 0.0,
            backups: Vec::new(),
            relabelled: Vec::new(),
        }
    }

    #[test]
    fn terminal_episodes_end_on_the_reward_and_truncated_ones_bootstrap() {
        let g = 0.5f32;
        for outcome in [Outcome::Success, Outcome::Collision, Outcome::Timeout] {
            let t = td_targets(
                &episode(outcome),
                &GoalDistance,
                f64::from(g),
                TimeoutTarget::Bootstrap,
                None,
            );
            assert_eq!(t.len(), 3);
            assert!((t[0] - g * 9.0).abs() < 1e-6, "{outcome:?} {t:?}");
            assert!((t[1] - (-0.05 + g * 8.0)).abs() < 1e-6);
            let last = if outcome == Outcome::Timeout {
                g * 7.0
            } else {
                0.0
            };
            assert!((t[2] - last).abs() < 1e-6, "{outcome:?} {t:?}");
        }
    }

    #[test]
    fn a_terminal_timeout_ends_on_its_reward_plus_the_penalty() {
        let g = 0.5f32;
        let t = td_targets(
            &episode(Outcome::Timeout),
            &GoalDistance,
            f64::from(g),
            TimeoutTarget::Terminal(-0.1),
            None,
        );
        assert!((t[0] - g * 9.0).abs() < 1e-6, "{t:?}");
        assert!((t[1] - (-0.05 + g * 8.0)).abs() < 1e-6);
        assert!((t[2] - (-0.1)).abs() < 1e-6, "{t:?}");
        // terminal outcomes ignore the timeout rule
        let s = td_targets(
            &episode(Outcome::Success),
            &GoalDistance,
            f64::from(g),
            TimeoutTarget::Terminal(-0.1),
            None,
        );
        assert!(s[2].abs() < 1e-6, "{s:?}");
    }

    /// Acting greedily with the same network and the exact forecast, the action taken is the
    /// one the backup maximises over, so each backup is the TD target of the step taken: the
    /// backup's lookahead and the simulator agree on rewards and next states.
    #[test]
    fn the_greedy_backup_of_a_greedy_episode_is_its_td_target() {
        use crate::policy::{LookaheadConfig, LookaheadPolicy};
        use crate::sim::{scenario, Preset, ScenarioKind};
        let sim = SimConfig::preset(Preset::Paper);
        let config = LookaheadConfig {
            humans: HumanPrediction::Simulator,
            value_after_terminal: false,
            ..LookaheadConfig::for_sim(&sim)
        };
        let mut policy = LookaheadPolicy::new(Box::new(GoalDistance), &config).unwrap();
        let vs = nn::VarStore::new(tch::Device::Cpu);
        // the backup is told constant velocity and must still use the forecast
        let told = LookaheadConfig {
            humans: HumanPrediction::ConstantVelocity,
            ..config.clone()
        };
        let mut backup = GreedyBackup::new(vs, Box::new(GoalDistance), &told).unwrap();
        let discount = 0.9f64.powf(sim.time_step * sim.robot_v_pref);
        let mut checked = 0;
        for seed in 0..3 {
            let mut world = scenario::generate(ScenarioKind::Circle, &sim, 5, seed);
            let ep = sample_episode(&mut world, &sim, &mut policy, 0.9, Some(&mut backup), None)
                .unwrap();
            assert_eq!(ep.backups.len(), ep.states.len());
            let td = td_targets(&ep, &GoalDistance, discount, TimeoutTarget::Bootstrap, None);
            for (i, (b, t)) in ep.backups.iter().zip(&td).enumerate() {
                assert!(
                    (b - t).abs() < 1e-4,
                    "seed {seed} step {i}: backup {b} vs TD {t}"
                );
                checked += 1;
            }
        }
        assert!(checked > 30, "{checked}");
    }

    /// A network that overestimates everywhere (V = 10) bootstraps only the bound.
    #[test]
    fn the_value_bound_caps_each_bootstrapped_value() {
        struct Ten;
        impl ValueNet for Ten {
            fn kind(&self) -> NetKind {
                NetKind::CamRl
            }
            fn forward(&self, batch: &StateBatch) -> Tensor {
                batch.robot.select(1, 0).ones_like() * 10.0
            }
        }
        let sim = SimConfig::preset(crate::sim::Preset::Paper);
        let bound = ValueBound::new(&sim.reward, 0.9, 0.25);
        let g = 0.5f32;
        let ep = episode(Outcome::Timeout);
        let t = td_targets(
            &ep,
            &Ten,
            f64::from(g),
            TimeoutTarget::Bootstrap,
            Some(&bound),
        );
        for (i, s) in ep
            .states
            .iter()
            .skip(1)
            .chain([&ep.final_state])
            .enumerate()
        {
            let want = ep.rewards[i] + g * bound.of(s) as f32;
            assert!((t[i] - want).abs() < 1e-6, "step {i}: {} vs {want}", t[i]);
        }
        let free = td_targets(&ep, &Ten, f64::from(g), TimeoutTarget::Bootstrap, None);
        assert!((free[0] - g * 10.0).abs() < 1e-6);
    }

    /// Rewards are 0, −0.05, 0 and V_target(s) = d_g; only a bootstrapped timeout sees V, once,
    /// at s_T (d_g = 7), discounted to every step.
    #[test]
    fn monte_carlo_targets_are_the_returns_earned_and_bootstrap_only_at_a_timeout() {
        let g = 0.5f64;
        for outcome in [Outcome::Success, Outcome::Collision] {
            let t = mc_targets(
                &episode(outcome),
                &GoalDistance,
                g,
                TimeoutTarget::Bootstrap,
                None,
            );
            assert_eq!(t, return_targets(&[0.0, -0.05, 0.0], g), "{outcome:?}");
        }
        let ep = episode(Outcome::Timeout);
        let t = mc_targets(&ep, &GoalDistance, g, TimeoutTarget::Bootstrap, None);
        let want = [0.5 * (-0.05 + 0.25 * 7.0), -0.05 + 0.25 * 7.0, 0.5 * 7.0];
        for (a, b) in t.iter().zip(want) {
            assert!((f64::from(*a) - b).abs() < 1e-6, "{t:?} vs {want:?}");
        }
        let p = mc_targets(&ep, &GoalDistance, g, TimeoutTarget::Terminal(-0.1), None);
        assert!(
            (p[2] + 0.1).abs() < 1e-6 && (p[1] - (-0.05 - 0.05)).abs() < 1e-6,
            "{p:?}"
        );
        let sim = SimConfig::preset(crate::sim::Preset::Paper);
        let bound = ValueBound::new(&sim.reward, 0.9, 0.25);
        let capped = mc_targets(
            &ep,
            &GoalDistance,
            g,
            TimeoutTarget::Bootstrap,
            Some(&bound),
        );
        let cap = bound.of(&ep.final_state);
        assert!(
            cap < 7.0 && (f64::from(capped[2]) - g * cap).abs() < 1e-6,
            "{capped:?}"
        );
    }

    #[test]
    fn return_targets_discount_backwards() {
        let t = return_targets(&[0.0, -0.05, 1.0], 0.5);
        assert!((t[2] - 1.0).abs() < 1e-6);
        assert!((t[1] - (-0.05 + 0.5)).abs() < 1e-6);
        assert!((t[0] - 0.5 * (-0.05 + 0.5)).abs() < 1e-6);
    }
}
