//! The learned policy as a [`RobotPolicy`]: a [`Lookahead`] engine, a shared value network and
//! ε-greedy exploration with an owned, seeded RNG.

use super::{Decision, HumanPrediction, Lookahead, LookaheadConfig, LookaheadConfigError};
use crate::geometry::Vec2;
use crate::policy::nets::{NetKind, ValueNet};
use crate::policy::state::JointState;
use crate::range::Range;
use crate::sim::{Observation, PolicyError, RobotPolicy};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::sync::{Arc, Mutex, MutexGuard};

/// A value network shared between owners: the trainer updates the weights (through the
/// VarStore it keeps) while the policy acts with the same network.
///
/// `Arc<Mutex<…>>` because tch tensors are `Send` but not `Sync`; the lock is uncontended in
/// the single-threaded train loop (tens of ns per decision).
#[derive(Clone)]
pub struct SharedNet(Arc<Mutex<Box<dyn ValueNet>>>);

impl SharedNet {
    /// Shares `net`.
    pub fn new(net: Box<dyn ValueNet>) -> Self {
        SharedNet(Arc::new(Mutex::new(net)))
    }

    /// Locks the network for a forward pass (a poisoned lock is recovered: the network holds
    /// no invariant a panic could break).
    pub fn lock(&self) -> MutexGuard<'_, Box<dyn ValueNet>> {
        self.0
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The architecture.
    pub fn kind(&self) -> NetKind {
        self.lock().kind()
    }
}

impl std::fmt::Debug for SharedNet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("SharedNet").field(&self.kind()).finish()
    }
}

impl From<Box<dyn ValueNet>> for SharedNet {
    fn from(net: Box<dyn ValueNet>) -> Self {
        SharedNet::new(net)
    }
}

/// The learned policy: [`Lookahead`] + a value network + ε-greedy exploration.
///
/// An evaluator builds it with [`LookaheadPolicy::new`] (it owns the network); a trainer
/// with [`LookaheadPolicy::with_shared`], keeping a clone of the [`SharedNet`] (and the
/// VarStore) to train the very network the policy acts with.
///
/// # Example
/// ```
/// use camrl::geometry::Vec2;
/// use camrl::policy::nets::cam_rl::{CamRl, CamRlConfig};
/// use camrl::policy::{LookaheadConfig, LookaheadPolicy};
/// use camrl::sim::{AgentState, Observation, RobotPolicy};
///
/// tch::set_num_threads(1);
/// let vs = tch::nn::VarStore::new(tch::Device::Cpu);
/// let net = CamRl::new(&vs.root(), &CamRlConfig::default());
/// let mut policy = LookaheadPolicy::new(Box::new(net), &LookaheadConfig::default()).unwrap();
/// let robot = AgentState {
///     position: Vec2::new(0.0, -8.0), velocity: Vec2::zeros(), radius: 0.3,
///     goal: Vec2::new(0.0, 8.0), v_pref: 1.0, heading: 0.0,
/// };
/// let obs = Observation { robot: &robot, humans: &[], time: 0.0, time_step: 0.25, next_humans: None, human_ids: None };
/// let v = policy.act(&obs).unwrap();
/// assert!(v.norm() <= 1.0 + 1e-9);
/// assert_eq!(policy.last_values().len(), 81);
/// ```
#[derive(Debug)]
pub struct LookaheadPolicy {
    net: SharedNet,
    engine: Lookahead,
    epsilon: f64,
    rng: StdRng,
    last_index: Option<usize>,
    last_explored: bool,
    next_state: Option<JointState>,
    attention: Vec<f32>,
    has_attention: bool,
}

impl LookaheadPolicy {
    /// A greedy (ε = 0) policy owning `net`, RNG seeded with 0.
    pub fn new(
        net: Box<dyn ValueNet>,
        config: &LookaheadConfig,
    ) -> Result<Self, LookaheadConfigError> {
        Self::with_shared(SharedNet::new(net), config)
    }

    /// A greedy (ε = 0) policy acting with a shared network, RNG seeded with 0.
    pub fn with_shared(
        net: SharedNet,
        config: &LookaheadConfig,
    ) -> Result<Self, LookaheadConfigError> {
        Ok(LookaheadPolicy {
            net,
            engine: Lookahead::new(config)?,
            epsilon: 0.0,
            rng: StdRng::seed_from_u64(0),
            last_index: None,
            last_explored: false,
            next_state: None,
            attention: Vec::new(),
            has_attention: false,
        })
    }

    /// The network handle (clone it to share).
    pub fn net(&self) -> &SharedNet {
        &self.net
    }

    /// The lookahead engine, with the rewards, values and scores of the last decision.
    pub fn lookahead(&self) -> &Lookahead {
        &self.engine
    }

    /// Sets the exploration rate ε (range `[0, 1]`; out of range is rejected).
    pub fn set_epsilon(&mut self, epsilon: f64) -> Result<(), LookaheadConfigError> {
        Range::closed(0.0, 1.0).check("epsilon", epsilon)?;
        self.epsilon = epsilon;
        Ok(())
    }

    /// Sets how the lookahead predicts the humans (e.g. the deployable constant velocity for
    /// a model trained with the simulator's forecast).
    pub fn set_human_prediction(&mut self, humans: HumanPrediction) {
        self.engine.set_human_prediction(humans);
    }

    /// Sets [`LookaheadConfig::value_after_terminal`].
    pub fn set_value_after_terminal(&mut self, on: bool) {
        self.engine.set_value_after_terminal(on);
    }

    /// Sets the lookahead reward's `goal_first` (CrowdNav's order of eq. 5).
    pub fn set_goal_first(&mut self, on: bool) {
        self.engine.set_goal_first(on);
    }

    /// Sets [`super::LookaheadConfig::collision_horizon`].
    pub fn set_collision_horizon(&mut self, seconds: f64) -> Result<(), LookaheadConfigError> {
        self.engine.set_collision_horizon(seconds)
    }

    /// Sets [`super::LookaheadConfig::collision_margin`].
    pub fn set_collision_margin(&mut self, metres: f64) -> Result<(), LookaheadConfigError> {
        self.engine.set_collision_margin(metres)
    }

    /// Sets [`super::LookaheadConfig::collision_prediction`].
    pub fn set_collision_prediction(&mut self, prediction: super::CollisionPrediction) {
        self.engine.set_collision_prediction(prediction);
    }

    /// Sets [`super::LookaheadConfig::start_escape_across`].
    pub fn set_start_escape_across(&mut self, on: bool) {
        self.engine.set_start_escape_across(on);
    }

    /// Sets [`super::LookaheadConfig::collision_margin_max`].
    pub fn set_collision_margin_max(&mut self, metres: f64) -> Result<(), LookaheadConfigError> {
        self.engine.set_collision_margin_max(metres)
    }

    /// Sets [`super::LookaheadConfig::collision_margin_speed`].
    pub fn set_collision_margin_speed(&mut self, speed: f64) -> Result<(), LookaheadConfigError> {
        self.engine.set_collision_margin_speed(speed)
    }

    /// Sets [`super::LookaheadConfig::collision_until_goal`].
    pub fn set_collision_until_goal(&mut self, on: bool) {
        self.engine.set_collision_until_goal(on);
    }

    /// Sets [`super::LookaheadConfig::collision_acceleration_cap`] (validated: finite, ≥ 0).
    pub fn set_collision_acceleration_cap(
        &mut self,
        speed: f64,
    ) -> Result<(), super::LookaheadConfigError> {
        self.engine.set_collision_acceleration_cap(speed)
    }

    /// Sets [`super::LookaheadConfig::start_escape`] (validated: finite, ≥ 0).
    pub fn set_start_escape(&mut self, metres: f64) -> Result<(), super::LookaheadConfigError> {
        self.engine.set_start_escape(metres)
    }

    /// Sets [`super::LookaheadConfig::direct_when_clear`].
    pub fn set_direct_when_clear(&mut self, on: bool) {
        self.engine.set_direct_when_clear(on);
    }

    /// Sets [`LookaheadConfig::robot_limits`] (the base's speed and acceleration limits).
    pub fn set_robot_limits(
        &mut self,
        limits: Option<super::VelocityLimits>,
    ) -> Result<(), LookaheadConfigError> {
        self.engine.set_robot_limits(limits)
    }

    /// The exploration rate ε.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// Re-seeds the exploration RNG.
    pub fn seed(&mut self, seed: u64) {
        self.rng = StdRng::seed_from_u64(seed);
    }

    /// Index of the last chosen action.
    pub fn last_action_index(&self) -> Option<usize> {
        self.last_index
    }

    /// Whether the last action was drawn at random (ε).
    pub fn last_explored(&self) -> bool {
        self.last_explored
    }

    /// V of every action's next state in the last decision (empty after a random one).
    pub fn last_values(&self) -> &[f32] {
        self.engine.values()
    }

    /// Score of every action in the last decision (empty after a random one).
    pub fn last_scores(&self) -> &[f64] {
        self.engine.scores()
    }

    /// The predicted next joint state of the last chosen action.
    pub fn last_next_state(&self) -> Option<&JointState> {
        self.next_state.as_ref()
    }

    /// The last decision.
    pub fn decide(&mut self, obs: &Observation<'_>) -> Result<Decision, PolicyError> {
        self.has_attention = false;
        self.attention.clear();
        let explore = self.epsilon > 0.0 && self.rng.random::<f64>() < self.epsilon;
        let (index, score) = if explore {
            self.engine.prepare(obs)?;
            (self.rng.random_range(0..self.engine.len().max(1)), f64::NAN)
        } else {
            let net = self.net.lock();
            let index = self.engine.evaluate(net.as_ref(), obs)?;
            drop(net);
            self.has_attention = self.engine.attention_into(index, &mut self.attention);
            (
                index,
                self.engine.scores().get(index).copied().unwrap_or(f64::NAN),
            )
        };
        let velocity = self
            .engine
            .velocity(index)
            .ok_or_else(|| PolicyError::Backend("empty action space".into()))?;
        self.last_index = Some(index);
        self.last_explored = explore;
        self.next_state = self.engine.next_state(index);
        Ok(Decision {
            index,
            velocity,
            score,
        })
    }
}

impl RobotPolicy for LookaheadPolicy {
    fn name(&self) -> String {
        // The snake_case serde name: `cam_rl`, `sarl`, `lstm_rl`, `cadrl`.
        serde_json::to_value(self.net.kind())
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_else(|| format!("{:?}", self.net.kind()))
    }

    fn reset(&mut self) {
        self.engine.reset();
        self.last_index = None;
        self.last_explored = false;
        self.next_state = None;
        self.attention.clear();
        self.has_attention = false;
    }

    fn wants_forecast(&self) -> bool {
        self.engine.config().humans == HumanPrediction::Simulator
    }

    fn act(&mut self, obs: &Observation<'_>) -> Result<Vec2, PolicyError> {
        self.decide(obs).map(|d| d.velocity)
    }

    fn attention(&self) -> Option<&[f32]> {
        self.has_attention.then_some(self.attention.as_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::heading_of;
    use crate::policy::actions::Action;
    use crate::policy::actions::ActionSpace;
    use crate::policy::lookahead::best_action;
    use crate::policy::nets::cam_rl::{CamRl, CamRlConfig};
    use crate::policy::nets::StateBatch;
    use crate::sim::RewardKind;
    use crate::sim::{AgentState, RewardConfig};
    use tch::{nn::VarStore, Device};
    use tch::{Kind, Tensor};

    /// V = −d_g: the closer to the goal, the better. Attention ∝ d_m per human.
    struct GoalSeeker;

    impl ValueNet for GoalSeeker {
        fn kind(&self) -> NetKind {
            NetKind::CamRl
        }
        fn forward(&self, batch: &StateBatch) -> Tensor {
            -batch.robot.select(1, 0)
        }
        fn forward_with_attention(&self, batch: &StateBatch) -> (Tensor, Option<Tensor>) {
            let d = batch.humans.select(2, 5) * &batch.mask;
            let att = &d / d.sum_dim_intlist(1, true, Kind::Float).clamp_min(1e-9);
            (self.forward(batch), Some(att))
        }
    }

    use crate::testutil::{human, observation as obs, robot_to as robot};

    fn policy(net: impl ValueNet + 'static, config: &LookaheadConfig) -> LookaheadPolicy {
        LookaheadPolicy::new(Box::new(net), config).unwrap()
    }

    #[test]
    fn empty_world_heads_straight_at_the_goal_at_full_speed() {
        let space = ActionSpace::default();
        for (goal, heading) in [((0.0, 5.0), 4), ((3.0, 3.0), 2), ((-4.0, 0.0), 8)] {
            let r = robot(goal);
            let mut p = policy(GoalSeeker, &LookaheadConfig::default());
            let d = p.decide(&obs(&r, &[])).unwrap();
            assert_eq!(
                space.action(d.index),
                Some(Action::Move { heading, speed: 4 }),
                "goal {goal:?}"
            );
            let want = (r.goal - r.position).normalize();
            assert!((d.velocity - want).norm() < 1e-9);
            // Score = 0 reward + 0.9^{0.25}·(−(d_g − 0.25)).
            let d_g = r.goal_distance();
            assert!((d.score - 0.9f64.powf(0.25) * -(d_g - 0.25)).abs() < 1e-5);
        }
    }

    #[test]
    fn a_human_in_front_makes_it_avoid_the_collision() {
        let r = robot((0.0, 5.0));
        let humans = [human((0.0, 0.8), (0.0, 0.0))];
        let config = LookaheadConfig {
            reward: RewardConfig {
                kind: RewardKind::Paper,
                collision_penalty: -1.0,
                ..LookaheadConfig::default().reward
            },
            ..Default::default()
        };
        let mut p = policy(GoalSeeker, &config);
        let d = p.decide(&obs(&r, &humans)).unwrap();
        let straight = ActionSpace::default()
            .index_of(Action::Move {
                heading: 4,
                speed: 4,
            })
            .unwrap();
        // The straight, full-speed action would end 0.55 m from the human's centre: contact.
        assert_eq!(p.lookahead().rewards()[straight], -1.0);
        assert_ne!(d.index, straight);
        assert!(
            p.lookahead().rewards()[d.index] > -1.0,
            "chose a colliding action"
        );
        // Without the human the same policy goes straight.
        assert_eq!(p.decide(&obs(&r, &[])).unwrap().index, straight);
    }

    #[test]
    fn epsilon_one_explores_and_epsilon_zero_is_deterministic() {
        let r = robot((0.0, 5.0));
        let humans = [
            human((2.0, 1.0), (-0.5, 0.0)),
            human((-1.0, 3.0), (0.0, -1.0)),
        ];
        let o = obs(&r, &humans);
        let mut p = policy(GoalSeeker, &LookaheadConfig::default());
        p.set_epsilon(1.0).unwrap();
        p.seed(42);
        let mut seen = std::collections::HashSet::new();
        for _ in 0..40 {
            seen.insert(p.decide(&o).unwrap().index);
            assert!(p.last_explored());
            assert!(p.last_values().is_empty());
            assert!(p.attention().is_none());
        }
        assert!(seen.len() >= 15, "only {} distinct actions", seen.len());

        let mut greedy = policy(GoalSeeker, &LookaheadConfig::default());
        greedy.set_epsilon(0.0).unwrap();
        let first = greedy.decide(&o).unwrap().index;
        for seed in 0..10 {
            greedy.seed(seed);
            assert_eq!(greedy.decide(&o).unwrap().index, first);
            assert!(!greedy.last_explored());
        }
        assert!(p.set_epsilon(1.5).is_err());
    }

    #[test]
    fn same_seed_gives_the_same_exploration() {
        let r = robot((0.0, 5.0));
        let o = obs(&r, &[]);
        let run = |seed| {
            let mut p = policy(GoalSeeker, &LookaheadConfig::default());
            p.set_epsilon(0.5).unwrap();
            p.seed(seed);
            (0..30)
                .map(|_| p.decide(&o).unwrap().index)
                .collect::<Vec<_>>()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }

    #[test]
    fn attention_comes_back_in_observation_order() {
        let r = robot((0.0, 5.0));
        // Observation order: near, far, middle (distances from the predicted robot differ,
        // but their order does not).
        let humans = [
            human((1.0, 0.0), (0.0, 0.0)),
            human((6.0, 0.0), (0.0, 0.0)),
            human((-3.0, 0.0), (0.0, 0.0)),
        ];
        let mut p = policy(GoalSeeker, &LookaheadConfig::default());
        p.act(&obs(&r, &humans)).unwrap();
        let att = p.attention().unwrap().to_vec();
        assert_eq!(att.len(), 3);
        assert!((att.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        assert!(att[1] > att[2] && att[2] > att[0], "{att:?}");
        // The stored next state is the chosen action's prediction.
        let index = p.last_action_index().unwrap();
        let v = p.lookahead().velocity(index).unwrap();
        let next_robot = AgentState {
            position: r.position + v * 0.25,
            velocity: v,
            heading: heading_of(&v, r.heading),
            ..r
        };
        let want = JointState::new(&next_robot, &humans).unwrap();
        assert_eq!(p.last_next_state(), Some(&want));
        p.reset();
        assert!(p.attention().is_none() && p.last_action_index().is_none());
    }

    #[test]
    fn non_finite_observations_are_rejected() {
        let mut r = robot((0.0, 5.0));
        let mut p = policy(GoalSeeker, &LookaheadConfig::default());
        let bad = [human((f64::NAN, 0.0), (0.0, 0.0))];
        assert!(matches!(
            p.act(&obs(&r, &bad)),
            Err(PolicyError::NonFiniteInput {
                what: "human state"
            })
        ));
        r.goal.x = f64::INFINITY;
        assert!(matches!(
            p.act(&obs(&r, &[])),
            Err(PolicyError::NonFiniteInput {
                what: "robot state"
            })
        ));
        let r = robot((0.0, 5.0));
        let o = Observation {
            time_step: 0.0,
            ..obs(&r, &[])
        };
        assert!(p.act(&o).is_err());
    }

    #[test]
    fn cam_rl_policy_runs_one_batched_decision_and_the_pure_function_agrees() {
        tch::manual_seed(1);
        let vs = VarStore::new(Device::Cpu);
        let net = SharedNet::new(Box::new(CamRl::new(&vs.root(), &CamRlConfig::default())));
        let r = robot((0.0, 5.0));
        let humans: Vec<_> = (0..5)
            .map(|i| human((i as f64 - 2.0, 2.0), (0.1 * i as f64, -0.5)))
            .collect();
        let mut p = LookaheadPolicy::with_shared(net.clone(), &LookaheadConfig::default()).unwrap();
        assert_eq!(p.name(), "cam_rl");
        let d = p.decide(&obs(&r, &humans)).unwrap();
        assert_eq!(p.last_values().len(), 81);
        let att = p.attention().unwrap();
        assert_eq!(att.len(), 5);
        assert!((att.iter().sum::<f32>() - 1.0).abs() < 1e-4);
        let pure = best_action(
            net.lock().as_ref(),
            &obs(&r, &humans),
            &LookaheadConfig::default(),
        )
        .unwrap();
        assert_eq!(pure.index, d.index);
        assert!((pure.score - d.score).abs() < 1e-6);
    }
}
