//! One-step lookahead (eq. 6): score every action by its predicted reward plus the discounted
//! value of the predicted next joint state, and take the best (ε-greedy while training).
//!
//! Owns the propagation model of the decision (holonomic robot, constant-velocity humans) and
//! the action choice; the value comes from any [`ValueNet`], the reward from
//! [`crate::sim::step_reward`] (the simulator's own definition).
//!
//! How it works ([`Lookahead::evaluate`]):
//! 1. every human is predicted by its current velocity: p' = p + v·Δt (the node cannot query
//!    real humans, so training uses the same model);
//! 2. for each action a (world-frame velocity v_a): p_r' = p_r + v_a·Δt, velocity v_a;
//!    d = min over humans of the swept centre distance between (p_r → p_r') and (p → p') minus
//!    both radii; reached = |g − p_r'| < r; reward_a = `step_reward(cfg, d, reached, Δt)`;
//! 3. the next joint states of all actions fill one [`BatchBuilder`] (no allocation after the
//!    first decision) and go through the network in ONE batched forward under `tch::no_grad`;
//! 4. score_a = reward_a + γ^{Δt·v_pref}·V_a; the best is the first maximum (NaN scores are
//!    skipped; none finite is an error).
//!
//! [`LookaheadPolicy`] wraps this as a [`RobotPolicy`]: with probability ε it takes a uniformly
//! random action instead (then the network is not run, as in CrowdNav), using its own seeded
//! [`StdRng`]. It keeps the chosen action's index, next joint state and attention.
//!
//! Performance note: call `tch::set_num_threads(1)` once at start-up (the caller's job): the
//! batch is small, and libtorch's intra-op threads cost more than they bring at this size.

use super::actions::{ActionSpace, ActionSpaceConfig, ActionSpaceError};
use super::nets::ValueNet;
use super::state::{BatchBuilder, JointState, StateError};
use crate::geometry::{heading_of, swept_min_distance, Vec2};
use crate::sim::{
    step_reward, AgentState, ObservableState, Observation, PolicyError, Preset, RewardConfig,
    SimConfig,
};
use serde::{Deserialize, Serialize};
use tch::{Kind, Tensor};

mod policy;

pub use policy::{LookaheadPolicy, SharedNet};

/// Parameters of the lookahead.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LookaheadConfig {
    /// Discount γ per second·(m/s) of Δt·v_pref (default: `0.9`, range `(0, 1]`).
    pub gamma: f64,
    /// The action space (default: 16 headings × 5 speeds + stop).
    pub actions: ActionSpaceConfig,
    /// Reward of a predicted step (default: the `paper` preset's eq. 5). Use the reward of
    /// the simulator's preset, see [`LookaheadConfig::for_sim`].
    pub reward: RewardConfig,
}

impl Default for LookaheadConfig {
    fn default() -> Self {
        LookaheadConfig {
            gamma: 0.9,
            actions: ActionSpaceConfig::default(),
            reward: SimConfig::preset(Preset::Paper).reward,
        }
    }
}

impl LookaheadConfig {
    /// The default lookahead with the reward of `sim`.
    pub fn for_sim(sim: &SimConfig) -> Self {
        LookaheadConfig {
            reward: sim.reward,
            ..Default::default()
        }
    }
}

/// An invalid lookahead configuration or setting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LookaheadConfigError {
    /// A value is out of its valid range.
    #[error("`{name}` = {value} is out of range [{min}, {max}]")]
    OutOfRange {
        /// Field name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// The action space is invalid.
    #[error("invalid action space: {0}")]
    Actions(#[from] ActionSpaceError),
}

/// The outcome of one lookahead: the chosen action.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// Index into the action space.
    pub index: usize,
    /// World-frame velocity, m/s.
    pub velocity: Vec2,
    /// Its score reward + γ^{Δt·v_pref}·V (NaN when the action was drawn at random).
    pub score: f64,
}

/// The lookahead engine: configuration, action space and reusable buffers, no network and no
/// randomness (see [`LookaheadPolicy`] for those).
#[derive(Debug)]
pub struct Lookahead {
    config: LookaheadConfig,
    space: ActionSpace,
    builder: BatchBuilder,
    velocities: Vec<Vec2>,
    predicted: Vec<ObservableState>,
    rewards: Vec<f64>,
    values: Vec<f32>,
    scores: Vec<f64>,
    /// `[A·N]` attention in sorted-slot order; empty when the network has none.
    attention: Vec<f32>,
    discount: f64,
}

impl Lookahead {
    /// Validates `config` and builds the engine.
    pub fn new(config: &LookaheadConfig) -> Result<Self, LookaheadConfigError> {
        if !(config.gamma > 0.0 && config.gamma <= 1.0) {
            return Err(LookaheadConfigError::OutOfRange {
                name: "gamma",
                value: config.gamma,
                min: 0.0,
                max: 1.0,
            });
        }
        let space = ActionSpace::new(&config.actions)?;
        Ok(Lookahead {
            config: config.clone(),
            space,
            builder: BatchBuilder::new(),
            velocities: Vec::new(),
            predicted: Vec::new(),
            rewards: Vec::new(),
            values: Vec::new(),
            scores: Vec::new(),
            attention: Vec::new(),
            discount: 1.0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LookaheadConfig {
        &self.config
    }

    /// The action space.
    pub fn action_space(&self) -> &ActionSpace {
        &self.space
    }

    /// Steps 1–2 of the module docs: predicted next states and rewards of every action,
    /// without the network (values, scores and attention are cleared).
    pub fn prepare(&mut self, obs: &Observation<'_>) -> Result<(), PolicyError> {
        let dt = obs.time_step;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PolicyError::NonFiniteInput { what: "time step" });
        }
        let robot = obs.robot;
        // Checked here (not only by the builder) so that a bad robot state fails before any work.
        JointState::new(robot, &[]).map_err(state_error)?;
        if robot.v_pref < 0.0 {
            return Err(PolicyError::NonFiniteInput {
                what: "robot preferred speed (negative)",
            });
        }
        self.predicted.clear();
        self.predicted
            .extend(obs.humans.iter().map(|h| ObservableState {
                position: h.position + h.velocity * dt,
                ..*h
            }));
        self.space
            .velocities_into(robot.v_pref, &mut self.velocities);
        self.builder.begin(obs.humans.len());
        self.rewards.clear();
        self.values.clear();
        self.scores.clear();
        self.attention.clear();
        for &v in &self.velocities {
            let position = robot.position + v * dt;
            let mut d_min = f64::INFINITY;
            for (now, next) in obs.humans.iter().zip(&self.predicted) {
                let d =
                    swept_min_distance(&robot.position, &position, &now.position, &next.position)
                        - now.radius
                        - robot.radius;
                d_min = d_min.min(d);
            }
            let reached_goal = (robot.goal - position).norm() < robot.radius;
            self.rewards
                .push(step_reward(&self.config.reward, d_min, reached_goal, dt));
            let heading = heading_of(&v, robot.heading);
            let next = AgentState {
                position,
                velocity: v,
                heading,
                ..*robot
            };
            self.builder
                .push(&next, &self.predicted)
                .map_err(state_error)?;
        }
        self.discount = self.config.gamma.powf(dt * robot.v_pref);
        Ok(())
    }

    /// The whole lookahead: [`Lookahead::prepare`], one batched no-grad forward of `net`, the
    /// scores; returns the index of the best action.
    pub fn evaluate(
        &mut self,
        net: &dyn ValueNet,
        obs: &Observation<'_>,
    ) -> Result<usize, PolicyError> {
        self.prepare(obs)?;
        let batch = self.builder.to_batch();
        let (values, attention) = tch::no_grad(|| net.forward_with_attention(&batch));
        let a = self.builder.len();
        copy_into(&values, a, &mut self.values)?;
        if let Some(att) = attention {
            copy_into(&att, a * self.builder.num_slots(), &mut self.attention)?;
        }
        self.scores.extend(
            self.rewards
                .iter()
                .zip(&self.values)
                .map(|(r, v)| r + self.discount * f64::from(*v)),
        );
        let mut best: Option<(usize, f64)> = None;
        for (i, &s) in self.scores.iter().enumerate() {
            if !s.is_nan() && best.is_none_or(|(_, b)| s > b) {
                best = Some((i, s));
            }
        }
        best.map(|(i, _)| i).ok_or_else(|| {
            PolicyError::Backend("the value network returned no finite value".into())
        })
    }

    /// Number of actions of the last decision.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Whether no decision was prepared yet.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// Predicted reward of each action (last decision).
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// V of each action's next joint state (last evaluated decision; empty after a bare
    /// [`Lookahead::prepare`]).
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// Score reward + γ^{Δt·v_pref}·V of each action (last evaluated decision).
    pub fn scores(&self) -> &[f64] {
        &self.scores
    }

    /// The discount γ^{Δt·v_pref} of the last decision.
    pub fn discount(&self) -> f64 {
        self.discount
    }

    /// World-frame velocity of action `index` in the last decision.
    pub fn velocity(&self, index: usize) -> Option<Vec2> {
        self.velocities.get(index).copied()
    }

    /// The predicted next joint state of action `index` in the last decision.
    pub fn next_state(&self, index: usize) -> Option<JointState> {
        self.builder.joint_state(index)
    }

    /// Writes the attention of action `index`'s next state into `out`, one weight per human in
    /// the observation's order; returns false (and leaves `out` empty) when there is none.
    pub fn attention_into(&self, index: usize, out: &mut Vec<f32>) -> bool {
        out.clear();
        let n = self.builder.num_slots();
        if self.attention.is_empty() || index >= self.builder.len() {
            return false;
        }
        out.resize(self.predicted.len(), 0.0);
        for (k, slot) in self.builder.order(index).enumerate() {
            if let (Some(i), Some(&w)) = (slot, self.attention.get(index * n + k)) {
                if let Some(o) = out.get_mut(i) {
                    *o = w;
                }
            }
        }
        true
    }
}

fn state_error(e: StateError) -> PolicyError {
    match e {
        StateError::NonFiniteRobot => PolicyError::NonFiniteInput {
            what: "robot state",
        },
        StateError::NonFiniteHuman { .. } => PolicyError::NonFiniteInput {
            what: "human state",
        },
        other => PolicyError::Backend(other.to_string()),
    }
}

/// Copies the `numel` f32 values of `t` into `out` (cleared first).
fn copy_into(t: &Tensor, numel: usize, out: &mut Vec<f32>) -> Result<(), PolicyError> {
    if t.numel() != numel {
        return Err(PolicyError::Backend(format!(
            "network output has {} values, expected {numel}",
            t.numel()
        )));
    }
    out.clear();
    out.resize(numel, 0.0);
    // `copy_data` reads raw memory: make it contiguous f32 first (no-ops when already so).
    t.to_kind(Kind::Float)
        .contiguous()
        .f_copy_data(out.as_mut_slice(), numel)
        .map_err(|e| PolicyError::Backend(e.to_string()))
}

/// One decision without a policy object: the greedy action of `net` for `obs`.
///
/// Allocates a fresh [`Lookahead`]; loops should keep one and call [`Lookahead::evaluate`].
pub fn best_action(
    net: &dyn ValueNet,
    obs: &Observation<'_>,
    config: &LookaheadConfig,
) -> Result<Decision, PolicyError> {
    let mut engine = Lookahead::new(config).map_err(|e| PolicyError::Backend(e.to_string()))?;
    let index = engine.evaluate(net, obs)?;
    Ok(Decision {
        index,
        velocity: engine.velocity(index).unwrap_or_else(Vec2::zeros),
        score: engine.scores().get(index).copied().unwrap_or(f64::NAN),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::actions::Action;

    fn robot(goal: (f64, f64)) -> AgentState {
        AgentState {
            position: Vec2::zeros(),
            velocity: Vec2::zeros(),
            radius: 0.3,
            goal: Vec2::new(goal.0, goal.1),
            v_pref: 1.0,
            heading: 0.0,
        }
    }

    fn obs<'a>(robot: &'a AgentState, humans: &'a [ObservableState]) -> Observation<'a> {
        Observation {
            robot,
            humans,
            time: 0.0,
            time_step: 0.25,
        }
    }

    #[test]
    fn reaching_the_goal_is_rewarded() {
        let r = robot((0.0, 0.3));
        let mut engine = Lookahead::new(&LookaheadConfig::default()).unwrap();
        engine.prepare(&obs(&r, &[])).unwrap();
        let space = ActionSpace::default();
        let up = space
            .index_of(Action::Move {
                heading: 4,
                speed: 4,
            })
            .unwrap();
        let down = space
            .index_of(Action::Move {
                heading: 12,
                speed: 4,
            })
            .unwrap();
        assert_eq!(engine.rewards()[up], 1.0);
        assert_eq!(engine.rewards()[down], 0.0);
    }

    #[test]
    fn invalid_gamma_is_rejected() {
        let err = Lookahead::new(&LookaheadConfig {
            gamma: 0.0,
            ..Default::default()
        })
        .unwrap_err();
        assert_eq!(
            err,
            LookaheadConfigError::OutOfRange {
                name: "gamma",
                value: 0.0,
                min: 0.0,
                max: 1.0
            }
        );
    }
}
