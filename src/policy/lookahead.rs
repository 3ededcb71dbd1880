//! One-step lookahead (eq. 6): score every action by its predicted reward plus the discounted
//! value of the predicted next joint state, and take the best (ε-greedy while training).
//!
//! Owns the propagation model of the decision (holonomic robot, constant-velocity humans) and
//! the action choice; the value comes from any [`ValueNet`], the reward from
//! [`crate::sim::step_reward`] (the simulator's own definition).
//!
//! How it works ([`Lookahead::evaluate`]):
//! 1. every human is predicted by its current velocity: p' = p + v·Δt (the node cannot query
//!    real humans), unless the observation carries the simulator's exact forecast
//!    (`Observation::next_humans`, a training option: CrowdNav's `query_env`);
//! 2. for each action a (world-frame velocity v_a): p_r' = p_r + v_a·Δt, velocity v_a;
//!    d = min over humans of the swept centre distance between (p_r → p_r') and (p → p') minus
//!    both radii; reached = |g − p_r'| < r; reward_a = `step_reward(cfg, d, reached, Δt)`;
//! 3. the next joint states of all actions fill one [`BatchBuilder`] (no allocation after the
//!    first decision) and go through the network in ONE batched forward under `tch::no_grad`;
//! 4. score_a = reward_a + γ^{Δt·v_pref}·V_a; the best is the first maximum, scores within
//!    [`TIE_TOLERANCE`] of it counting as equal (NaN scores are skipped; none finite is an
//!    error).
//!
//! [`LookaheadPolicy`] wraps this as a [`RobotPolicy`](crate::sim::RobotPolicy): with probability ε it takes a uniformly
//! random action instead (then the network is not run, as in CrowdNav), using its own seeded
//! [`StdRng`](rand::rngs::StdRng). It keeps the chosen action's index, next joint state and attention.
//!
//! Performance note: call `tch::set_num_threads(1)` once at start-up (the caller's job): the
//! batch is small, and libtorch's intra-op threads cost more than they bring at this size.

use super::actions::{ActionSpace, ActionSpaceConfig, ActionSpaceError};
use super::nets::ValueNet;
use super::state::{BatchBuilder, JointState, StateError};
use super::value_bound::ValueBound;
use crate::geometry::{heading_of, limit_velocity, swept_min_distance, time_to_contact, Vec2};
use crate::range::{Range, RangeError};
use crate::sim::{
    is_collision, step_reward, AgentState, ObservableState, Observation, PolicyError, Preset,
    RewardConfig, SimConfig,
};
use serde::{Deserialize, Serialize};
use tch::{Kind, Tensor};

mod crowd_rollout;
mod policy;

pub use policy::{LookaheadPolicy, SharedNet};

/// Scores within this of the best so far count as tied, and a tie goes to the lower action
/// index: a rounding change in an inference path (≈ 1e-7 on these values) then no longer
/// changes the chosen action, and so the episode.
pub const TIE_TOLERANCE: f64 = 1e-6;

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
    /// How the humans' next states are predicted (default: `constant_velocity`).
    pub humans: HumanPrediction,
    /// Add γ̄·V(s') also when the predicted step ends the episode (collision, goal), as
    /// CrowdNav's `predict` does (default: `true`). `false` scores such an action by its
    /// reward alone, as the TD targets do (a terminal state has no future): otherwise a
    /// collision next to the goal scores −0.1 + γ̄·V(near the goal) and can beat waiting.
    pub value_after_terminal: bool,
    /// The base's velocity limits (default: none, the paper's instantaneous velocity changes).
    /// Given them, every action's velocity is first brought within reach of the robot's
    /// current velocity ([`limit_velocity`], the navigator's own rule), so the lookahead
    /// predicts where the robot will really be and the command it returns is one the
    /// navigator passes unchanged.
    #[serde(default)]
    pub robot_limits: Option<VelocityLimits>,
    /// Cap each next state's V by the geometric bound of [`ValueBound`] (default: `false`,
    /// the paper's plain `r + γ̄·V`): scores never chase a value the goal cannot pay.
    #[serde(default)]
    pub value_bound: bool,
    /// Seconds over which each action, held at constant velocity, is checked against the
    /// humans held at theirs (default: `0`: off, the paper's one-step lookahead; range
    /// `[0, ∞)`). Actions that would touch a human within the horizon are ruled out while any
    /// action stays clear; if none does, the one whose contact comes latest is taken. The
    /// one-step lookahead sees only the next 0.25 s, too short to turn away from a human
    /// closing at 1–2 m/s under an acceleration limit.
    #[serde(default)]
    pub collision_horizon: f64,
    /// Clearance the collision horizon prefers to keep from every human's surface, m (default:
    /// `0`: contact only; range `[0, ∞)`): the humans' velocities change over the horizon, and
    /// a held action that only grazes a human held at constant velocity often touches the real
    /// one. The actions clear with the margin are the candidates; when none is, those clear
    /// without it (in a dense crowd a wide margin would otherwise rule out every action and
    /// leave the latest contact, whatever its value).
    #[serde(default)]
    pub collision_margin: f64,
    /// How the collision horizon moves the humans (default: `constant_velocity`, each held
    /// at its velocity). `orca`: ORCA among the observed humans, each preferring its current
    /// velocity ([`crowd_rollout`]), so a human dodging another is seen swerving.
    #[serde(default)]
    pub collision_prediction: CollisionPrediction,
    /// Human speed, m/s, at and above which the full `collision_margin` applies (default:
    /// `0`: every human gets the full margin). Below it the margin shrinks in proportion: the
    /// margin is for a human whose velocity changes over the horizon, and one standing still
    /// (at its goal, say) stays where it is — with the full margin a robot freezes behind it
    /// or beside a goal it stands next to (test cases with 5 humans: most timeouts).
    #[serde(default)]
    pub collision_margin_speed: f64,
    /// With `collision_margin_speed`: above that speed the margin keeps growing in
    /// proportion, up to this many metres (default `0`: capped at `collision_margin`; range
    /// `[0, ∞)`). The margin then reads as a time headway — the distance a human covers in
    /// `collision_margin / collision_margin_speed` seconds — so a human at 2–3 m/s, whose
    /// heading swings by a metre within a second in a crowd, is given room in proportion.
    #[serde(default)]
    pub collision_margin_max: f64,
    /// Check each held action only until it would reach the goal (default: `false`: the
    /// whole horizon): the episode ends there, and on a robot the navigator stops; a human
    /// beyond the goal otherwise rules out the approach to it.
    #[serde(default)]
    pub collision_until_goal: bool,
    /// With a collision horizon: when the action nearest the straight line to the goal at
    /// full speed, held, stays clear (with the margin) of every human's predicted path all
    /// the way to the goal, take it whatever the values say (default: `false`). The value
    /// network extrapolates on states its demonstrations never reach — far off the line with
    /// the crowd behind — and detours or loops there (5-human test cases).
    #[serde(default)]
    pub direct_when_clear: bool,
    /// At the first decision of an episode (observation time below one step), when a
    /// human's surface is within this many metres of the robot's, take the action whose step
    /// leaves the most room to the nearest human, whatever the values say (default `0`: off;
    /// range `[0, ∞)`). Every human has just appeared and reads as standing, so neither the
    /// horizon nor the margin (∝ speed) sees that one beside the robot may walk off through
    /// it at once; most early collisions of the learned policies (≤ 1 s) were such humans,
    /// starting within 1–2 m (docs/decisions.md).
    #[serde(default)]
    pub start_escape: f64,
    /// With `start_escape`: the room of a first step is also measured to each human's line
    /// through the robot's start (default: `false`, to the human alone). A human that walks
    /// off through the robot's start walks that line, and the step straight away from it
    /// stays on it (validation cases 192 and 440: caught from behind at 0.5–0.75 s); a step
    /// across it hedges that and a human walking off elsewhere alike.
    #[serde(default)]
    pub start_escape_across: bool,
    /// With a collision horizon: also check each held action against every human speeding up
    /// along its heading at the rate seen since the last decision, up to this speed, m/s
    /// (default `0`: off; range `[0, ∞)`). A human that starts walking behind the robot reads
    /// at a fraction of its speed for a second, and the constant-velocity horizon says it never
    /// catches up (docs/decisions.md). Humans are followed by `Observation::human_ids`.
    #[serde(default)]
    pub collision_acceleration_cap: f64,
}

/// How the collision horizon predicts the humans' paths.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionPrediction {
    /// Straight lines at the observed velocities.
    #[default]
    ConstantVelocity,
    /// ORCA among the humans, the robot invisible to them.
    Orca,
    /// Both: an action is clear only if it is clear of the straight and of the ORCA paths
    /// (its contact is the earlier of the two).
    Both,
}

/// Speed and acceleration limits of a holonomic base (the node's `max_speed`, `max_accel`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VelocityLimits {
    /// Largest planar speed, m/s (range `(0, ∞)`).
    pub max_speed: f64,
    /// Largest change of the planar velocity vector per second, m/s² (range `(0, ∞)`).
    pub max_accel: f64,
}

impl VelocityLimits {
    /// Checks both limits are finite and positive.
    pub fn validate(&self) -> Result<(), LookaheadConfigError> {
        Range::POSITIVE.check("robot_limits.max_speed", self.max_speed)?;
        Range::POSITIVE.check("robot_limits.max_accel", self.max_accel)?;
        Ok(())
    }
}

/// How a lookahead predicts the humans one step ahead.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HumanPrediction {
    /// p' = p + v·Δt: what a robot can do.
    #[default]
    ConstantVelocity,
    /// The simulator's exact next states (`Observation::next_humans`), CrowdNav's
    /// `query_env = true`, which CrowdNav uses in training *and* testing: only in simulation,
    /// and an error where no forecast comes.
    Simulator,
}

impl Default for LookaheadConfig {
    fn default() -> Self {
        LookaheadConfig {
            gamma: 0.9,
            actions: ActionSpaceConfig::default(),
            reward: SimConfig::preset(Preset::Paper).reward,
            humans: HumanPrediction::ConstantVelocity,
            value_after_terminal: true,
            robot_limits: None,
            value_bound: false,
            collision_horizon: 0.0,
            collision_margin: 0.0,
            collision_prediction: CollisionPrediction::ConstantVelocity,
            collision_margin_speed: 0.0,
            collision_margin_max: 0.0,
            collision_until_goal: false,
            direct_when_clear: false,
            start_escape: 0.0,
            start_escape_across: false,
            collision_acceleration_cap: 0.0,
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
    #[error(transparent)]
    OutOfRange(#[from] RangeError),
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
    /// Whether each action's predicted step ends the episode (collision or goal).
    terminal: Vec<bool>,
    /// [`ValueBound`] of each action's next state (with `value_bound`).
    bounds: Vec<f64>,
    /// First contact within `collision_horizon` of each action held, s (∞: none; empty with
    /// the horizon off), discs inflated by `collision_margin`.
    contacts: Vec<f64>,
    /// The same without the margin (empty unless a margin is set).
    plain_contacts: Vec<f64>,
    /// Each human's margin this decision ([`LookaheadConfig::collision_margin_speed`]).
    margins: Vec<f64>,
    /// The humans' paths over the horizon (`collision_prediction: orca` or `both`).
    rollout: crowd_rollout::CrowdRollout,
    values: Vec<f32>,
    scores: Vec<f64>,
    /// `[A·N]` attention in sorted-slot order; empty when the network has none.
    attention: Vec<f32>,
    discount: f64,
    /// The action taken because the way to the goal is clear (`direct_when_clear`).
    direct: Option<usize>,
    /// The action taken to step away from a human at the first decision (`start_escape`).
    escape: Option<usize>,
    /// Each human's velocity at the last decision, by identity, and that decision's time
    /// (`collision_acceleration_cap`).
    last_seen: std::collections::HashMap<u64, Vec2>,
    last_time: f64,
    /// The humans' speeding-up paths of this decision, checked while `speeding_on` (off, or
    /// no human speeding up).
    speeding: crowd_rollout::CrowdRollout,
    speeding_on: bool,
    along: Vec<f64>,
}

impl Lookahead {
    /// Valid discount factor γ.
    pub const GAMMA: Range = Range::open_closed(0.0, 1.0);
    /// Valid collision horizon, s.
    pub const COLLISION_HORIZON: Range = Range::NON_NEGATIVE;
    /// Valid collision margin, m.
    pub const COLLISION_MARGIN: Range = Range::NON_NEGATIVE;
    /// Valid full-margin speed, m/s.
    pub const COLLISION_MARGIN_SPEED: Range = Range::NON_NEGATIVE;
    /// Valid largest margin of a fast human, m.
    pub const COLLISION_MARGIN_MAX: Range = Range::NON_NEGATIVE;
    /// Valid start-escape distance, m.
    pub const START_ESCAPE: Range = Range::NON_NEGATIVE;
    /// Valid speed cap of the speeding-up check, m/s.
    pub const COLLISION_ACCELERATION_CAP: Range = Range::NON_NEGATIVE;

    /// Validates `config` and builds the engine.
    pub fn new(config: &LookaheadConfig) -> Result<Self, LookaheadConfigError> {
        Self::GAMMA.check("gamma", config.gamma)?;
        Self::COLLISION_HORIZON.check("collision_horizon", config.collision_horizon)?;
        Self::COLLISION_MARGIN.check("collision_margin", config.collision_margin)?;
        Self::COLLISION_MARGIN_SPEED
            .check("collision_margin_speed", config.collision_margin_speed)?;
        Self::COLLISION_MARGIN_MAX.check("collision_margin_max", config.collision_margin_max)?;
        Self::START_ESCAPE.check("start_escape", config.start_escape)?;
        Self::COLLISION_ACCELERATION_CAP.check(
            "collision_acceleration_cap",
            config.collision_acceleration_cap,
        )?;
        if let Some(l) = &config.robot_limits {
            l.validate()?;
        }
        let space = ActionSpace::new(&config.actions)?;
        Ok(Lookahead {
            config: config.clone(),
            space,
            builder: BatchBuilder::new(),
            velocities: Vec::new(),
            predicted: Vec::new(),
            rewards: Vec::new(),
            terminal: Vec::new(),
            bounds: Vec::new(),
            contacts: Vec::new(),
            plain_contacts: Vec::new(),
            margins: Vec::new(),
            rollout: Default::default(),
            values: Vec::new(),
            scores: Vec::new(),
            attention: Vec::new(),
            discount: 1.0,
            direct: None,
            escape: None,
            last_seen: Default::default(),
            last_time: f64::NEG_INFINITY,
            speeding: Default::default(),
            speeding_on: false,
            along: Vec::new(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LookaheadConfig {
        &self.config
    }

    /// Sets how the humans are predicted.
    pub fn set_human_prediction(&mut self, humans: HumanPrediction) {
        self.config.humans = humans;
    }

    /// Sets [`LookaheadConfig::value_after_terminal`].
    pub fn set_value_after_terminal(&mut self, on: bool) {
        self.config.value_after_terminal = on;
    }

    /// Sets the reward's [`RewardConfig::goal_first`].
    pub fn set_goal_first(&mut self, on: bool) {
        self.config.reward.goal_first = on;
    }

    /// Sets [`LookaheadConfig::collision_horizon`] (validated: finite, ≥ 0).
    pub fn set_collision_horizon(&mut self, seconds: f64) -> Result<(), LookaheadConfigError> {
        Self::COLLISION_HORIZON.check("collision_horizon", seconds)?;
        self.config.collision_horizon = seconds;
        Ok(())
    }

    /// Sets [`LookaheadConfig::collision_margin`] (validated: finite, ≥ 0).
    pub fn set_collision_margin(&mut self, metres: f64) -> Result<(), LookaheadConfigError> {
        Self::COLLISION_MARGIN.check("collision_margin", metres)?;
        self.config.collision_margin = metres;
        Ok(())
    }

    /// Sets [`LookaheadConfig::collision_prediction`].
    pub fn set_collision_prediction(&mut self, prediction: CollisionPrediction) {
        self.config.collision_prediction = prediction;
    }

    /// Sets [`LookaheadConfig::start_escape_across`].
    pub fn set_start_escape_across(&mut self, on: bool) {
        self.config.start_escape_across = on;
    }

    /// Sets [`LookaheadConfig::collision_margin_max`] (validated: finite, ≥ 0).
    pub fn set_collision_margin_max(&mut self, metres: f64) -> Result<(), LookaheadConfigError> {
        Self::COLLISION_MARGIN_MAX.check("collision_margin_max", metres)?;
        self.config.collision_margin_max = metres;
        Ok(())
    }

    /// Sets [`LookaheadConfig::collision_margin_speed`] (validated: finite, ≥ 0).
    pub fn set_collision_margin_speed(&mut self, speed: f64) -> Result<(), LookaheadConfigError> {
        Self::COLLISION_MARGIN_SPEED.check("collision_margin_speed", speed)?;
        self.config.collision_margin_speed = speed;
        Ok(())
    }

    /// Sets [`LookaheadConfig::collision_until_goal`].
    pub fn set_collision_until_goal(&mut self, on: bool) {
        self.config.collision_until_goal = on;
    }

    /// Sets [`LookaheadConfig::direct_when_clear`].
    pub fn set_direct_when_clear(&mut self, on: bool) {
        self.config.direct_when_clear = on;
    }

    /// Sets [`LookaheadConfig::start_escape`] (validated: finite, ≥ 0).
    pub fn set_start_escape(&mut self, metres: f64) -> Result<(), LookaheadConfigError> {
        Self::START_ESCAPE.check("start_escape", metres)?;
        self.config.start_escape = metres;
        Ok(())
    }

    /// Sets [`LookaheadConfig::collision_acceleration_cap`] (validated: finite, ≥ 0).
    pub fn set_collision_acceleration_cap(
        &mut self,
        speed: f64,
    ) -> Result<(), LookaheadConfigError> {
        Self::COLLISION_ACCELERATION_CAP.check("collision_acceleration_cap", speed)?;
        self.config.collision_acceleration_cap = speed;
        Ok(())
    }

    /// Forgets the humans followed between decisions (a new episode or goal).
    pub fn reset(&mut self) {
        self.last_seen.clear();
        self.last_time = f64::NEG_INFINITY;
    }

    /// Sets [`LookaheadConfig::robot_limits`] (validated: finite, positive).
    pub fn set_robot_limits(
        &mut self,
        limits: Option<VelocityLimits>,
    ) -> Result<(), LookaheadConfigError> {
        if let Some(l) = &limits {
            l.validate()?;
        }
        self.config.robot_limits = limits;
        Ok(())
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
        if self.config.humans == HumanPrediction::Simulator && obs.next_humans.is_none() {
            return Err(PolicyError::Backend(
                "this lookahead uses the simulator's forecast of the humans (query_env), and \
                 the observation carries none"
                    .into(),
            ));
        }
        match obs.next_humans {
            Some(next) if next.len() == obs.humans.len() => {
                self.predicted.extend_from_slice(next);
            }
            Some(next) => {
                return Err(PolicyError::Backend(format!(
                    "{} forecast human states for {} observed humans",
                    next.len(),
                    obs.humans.len()
                )));
            }
            None => self
                .predicted
                .extend(obs.humans.iter().map(|h| ObservableState {
                    position: h.position + h.velocity * dt,
                    ..*h
                })),
        }
        self.space
            .velocities_into(robot.v_pref, &mut self.velocities);
        if let Some(l) = self.config.robot_limits {
            let max_dv = l.max_accel * dt;
            for v in &mut self.velocities {
                *v = limit_velocity(*v, robot.velocity, l.max_speed, max_dv);
            }
        }
        self.builder.begin(obs.humans.len());
        let bound = self
            .config
            .value_bound
            .then(|| ValueBound::new(&self.config.reward, self.config.gamma, dt));
        self.rewards.clear();
        self.terminal.clear();
        self.bounds.clear();
        self.contacts.clear();
        self.plain_contacts.clear();
        let prediction = self.config.collision_prediction;
        let rolled = self.config.collision_horizon > 0.0
            && prediction != CollisionPrediction::ConstantVelocity;
        let straight = prediction != CollisionPrediction::Orca;
        let (margin, full_speed) = (
            self.config.collision_margin,
            self.config.collision_margin_speed,
        );
        // the largest margin: the full one, or a fast human's (`collision_margin_max`)
        let most = margin.max(self.config.collision_margin_max);
        self.margins.clear();
        self.margins.extend(obs.humans.iter().map(|h| {
            if full_speed > 0.0 {
                (margin * h.velocity.norm() / full_speed).min(most)
            } else {
                margin
            }
        }));
        let has_margin = margin > 0.0;
        if rolled {
            self.rollout.run(obs.humans, dt, self.horizon_steps(dt));
        }
        self.follow_speeding_up(obs);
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
            let d_g = (robot.goal - position).norm();
            let reached_goal = d_g < robot.radius;
            let full_horizon = self.config.collision_horizon;
            if full_horizon > 0.0 {
                // checked until the held action would reach the goal, where the episode ends
                let horizon = if self.config.collision_until_goal {
                    time_to_contact(
                        &(robot.goal - robot.position),
                        &(-v),
                        robot.radius,
                        full_horizon,
                    )
                    .map_or(full_horizon, |t| t.min(full_horizon))
                } else {
                    full_horizon
                };
                // a step that reaches the goal ends the episode: nothing to hold
                let contact = |scale: f64| {
                    if reached_goal {
                        f64::INFINITY
                    } else {
                        self.held_contact(obs.humans, robot, v, scale, horizon, rolled, straight)
                    }
                };
                let with_margin = contact(1.0);
                let plain = has_margin.then(|| contact(0.0));
                self.contacts.push(with_margin);
                self.plain_contacts.extend(plain);
            }
            if let Some(b) = &bound {
                self.bounds.push(b.at(d_g, robot.v_pref, robot.radius));
            }
            self.rewards
                .push(step_reward(&self.config.reward, d_min, reached_goal, dt));
            self.terminal
                .push(reached_goal || is_collision(&self.config.reward, d_min));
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
        self.escape = self.start_escape(obs);
        self.direct = None;
        if self.config.direct_when_clear && self.config.collision_horizon > 0.0 {
            let to_goal = robot.goal - robot.position;
            let d_g = to_goal.norm();
            if d_g > 1e-9 && robot.v_pref > 0.0 {
                let i = self
                    .space
                    .nearest(to_goal * (robot.v_pref / d_g), robot.v_pref);
                let v = self.velocities[i];
                let speed = v.norm();
                if speed > 1e-9 {
                    // held until it passes the goal's nearest point; clear of the straight
                    // paths whatever `collision_prediction` says
                    let until = (d_g / speed).max(dt);
                    let clear = self
                        .held_contact(obs.humans, robot, v, 1.0, until, rolled, true)
                        .is_infinite();
                    if clear {
                        self.direct = Some(i);
                    }
                }
            }
        }
        Ok(())
    }

    /// Steps of `dt` s that cover the collision horizon: the length of every roll-out.
    fn horizon_steps(&self, dt: f64) -> usize {
        (self.config.collision_horizon / dt).ceil() as usize
    }

    /// With `collision_acceleration_cap`: each human's speeding-up rate since the last
    /// decision (matched by identity; none for a new one, a slowing one, or after a gap of
    /// more than 1.5 steps) and its paths over the horizon into `speeding`; then remembers
    /// this decision's velocities.
    fn follow_speeding_up(&mut self, obs: &Observation<'_>) {
        let cap = self.config.collision_acceleration_cap;
        self.speeding_on = false;
        if cap <= 0.0 || self.config.collision_horizon <= 0.0 {
            return;
        }
        let dt = obs.time_step;
        let id = |i: usize| {
            obs.human_ids
                .and_then(|ids| ids.get(i).copied())
                .unwrap_or(i as u64)
        };
        let elapsed = obs.time - self.last_time;
        let recent = elapsed > 1e-9 && elapsed < 1.5 * dt;
        self.along.clear();
        for (i, h) in obs.humans.iter().enumerate() {
            let rate = match self.last_seen.get(&id(i)) {
                Some(before) if recent => (h.velocity.norm() - before.norm()).max(0.0) / elapsed,
                _ => 0.0,
            };
            self.along.push(rate);
        }
        if self.along.iter().any(|a| *a > 0.0) {
            let steps = self.horizon_steps(dt);
            self.speeding
                .run_speeding_up(obs.humans, &self.along, cap, dt, steps);
            self.speeding_on = true;
        }
        self.last_seen.clear();
        for (i, h) in obs.humans.iter().enumerate() {
            self.last_seen.insert(id(i), h.velocity);
        }
        self.last_time = obs.time;
    }

    /// With `start_escape`, at the first decision and a human within it: the action whose
    /// step ends farthest from the nearest human (the humans where they stand; ties to the
    /// lower index).
    fn start_escape(&self, obs: &Observation<'_>) -> Option<usize> {
        let robot = obs.robot;
        let reach = self.config.start_escape;
        let gap = |p: &Vec2, h: &ObservableState| (h.position - p).norm() - h.radius - robot.radius;
        let first = obs.time < obs.time_step;
        if reach <= 0.0 || !first || !obs.humans.iter().any(|h| gap(&robot.position, h) < reach) {
            return None;
        }
        let across = self.config.start_escape_across;
        let room = |v: &Vec2| {
            let p = robot.position + v * obs.time_step;
            obs.humans
                .iter()
                .map(|h| {
                    let to_human = gap(&p, h);
                    if !across || gap(&robot.position, h) >= reach {
                        return to_human;
                    }
                    // distance from p to the line through the human and the robot's start
                    let line = h.position - robot.position;
                    let d = line.norm();
                    if d < 1e-9 {
                        return to_human;
                    }
                    let off = line.perp(&(p - robot.position)).abs() / d;
                    to_human.min(off - h.radius - robot.radius)
                })
                .fold(f64::INFINITY, f64::min)
        };
        let mut best: Option<(usize, f64)> = None;
        for (i, v) in self.velocities.iter().enumerate() {
            let r = room(v);
            if best.is_none_or(|(_, b)| r > b + TIE_TOLERANCE) {
                best = Some((i, r));
            }
        }
        best.map(|(i, _)| i)
    }

    /// First contact within `horizon` of the robot's disc held at `v`, s (∞: none): against
    /// the humans' rolled-out paths (`rolled`, the last [`crowd_rollout::CrowdRollout::run`])
    /// and their straight lines (`straight`), each human's disc inflated by `scale` × its
    /// margin of this decision.
    #[allow(clippy::too_many_arguments)]
    fn held_contact(
        &self,
        humans: &[ObservableState],
        robot: &AgentState,
        v: Vec2,
        scale: f64,
        horizon: f64,
        rolled: bool,
        straight: bool,
    ) -> f64 {
        let margin = |i: usize| scale * self.margins[i];
        let orca = if rolled {
            self.rollout
                .first_contact(&robot.position, &v, robot.radius, margin, horizon)
                .unwrap_or(f64::INFINITY)
        } else {
            f64::INFINITY
        };
        let orca = if self.speeding_on {
            self.speeding
                .first_contact(&robot.position, &v, robot.radius, margin, horizon)
                .map_or(orca, |t| t.min(orca))
        } else {
            orca
        };
        if !straight {
            return orca;
        }
        humans
            .iter()
            .enumerate()
            .filter_map(|(i, h)| {
                time_to_contact(
                    &(h.position - robot.position),
                    &(h.velocity - v),
                    h.radius + robot.radius + margin(i),
                    horizon,
                )
            })
            .fold(orca, f64::min)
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
        if !self.bounds.is_empty() {
            for (v, b) in self.values.iter_mut().zip(&self.bounds) {
                *v = v.min(*b as f32);
            }
        }
        let future = |terminal: bool| !terminal || self.config.value_after_terminal;
        self.scores.extend(
            self.rewards
                .iter()
                .zip(&self.values)
                .zip(&self.terminal)
                .map(|((r, v), &t)| {
                    if future(t) {
                        r + self.discount * f64::from(*v)
                    } else {
                        *r
                    }
                }),
        );
        let mut best: Option<(usize, f64)> = None;
        // With a collision horizon, the candidates are the actions that stay clear with the
        // margin; if none does, those that stay clear without it; if none does, those whose
        // contact comes latest.
        let clear = |c: &[f64]| c.iter().any(|t| t.is_infinite());
        let contacts = if self.plain_contacts.is_empty() || clear(&self.contacts) {
            &self.contacts
        } else {
            &self.plain_contacts
        };
        let latest = contacts.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        for (i, &s) in self.scores.iter().enumerate() {
            if contacts.get(i).is_some_and(|&c| c < latest) {
                continue;
            }
            if !s.is_nan() && best.is_none_or(|(_, b)| s > b + TIE_TOLERANCE) {
                best = Some((i, s));
            }
        }
        if let Some(i) = self.escape.or(self.direct) {
            return Ok(i);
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

    /// Whether the last decision also checked humans speeding up
    /// ([`LookaheadConfig::collision_acceleration_cap`]: on, and a human's speed rose).
    pub fn speeding_checked(&self) -> bool {
        self.speeding_on
    }

    /// First contact of each action held within the collision horizon, s (∞: none; empty
    /// with the horizon off) (last decision).
    pub fn contacts(&self) -> &[f64] {
        &self.contacts
    }

    /// Predicted reward of each action (last decision).
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// V of each action's next joint state, capped by [`ValueBound`] with `value_bound` (last
    /// evaluated decision; empty after a bare [`Lookahead::prepare`]).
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

    use crate::testutil::{observation as obs, robot_to as robot};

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
            LookaheadConfigError::OutOfRange(RangeError {
                name: "gamma",
                value: 0.0,
                range: Range::open_closed(0.0, 1.0)
            })
        );
    }

    /// V = 0 for every state: the scores are the predicted rewards alone.
    struct Zero;

    impl ValueNet for Zero {
        fn kind(&self) -> crate::policy::nets::NetKind {
            crate::policy::nets::NetKind::CamRl
        }
        fn forward(&self, batch: &crate::policy::nets::StateBatch) -> Tensor {
            batch.robot.select(1, 0) * 0.0
        }
    }

    #[test]
    fn a_forecast_replaces_the_constant_velocity_prediction() {
        let r = robot((0.0, 5.0));
        let space = ActionSpace::default();
        let straight = space
            .index_of(Action::Move {
                heading: 4,
                speed: 4,
            })
            .unwrap();
        // A human standing 1.2 m to the side: constant velocity keeps it there, clear of the
        // straight action (swept distance 1.2 − 0.6 m).
        let now = [ObservableState {
            position: Vec2::new(1.2, 0.25),
            velocity: Vec2::zeros(),
            radius: 0.3,
        }];
        let mut engine = Lookahead::new(&LookaheadConfig::default()).unwrap();
        engine.prepare(&obs(&r, &now)).unwrap();
        assert_eq!(engine.rewards()[straight], 0.0);
        // The simulator knows it steps into the robot's path.
        let next = [ObservableState {
            position: Vec2::new(0.0, 0.25),
            velocity: Vec2::new(-4.8, 0.0),
            radius: 0.3,
        }];
        let o = Observation {
            next_humans: Some(&next),
            human_ids: None,
            ..obs(&r, &now)
        };
        engine.prepare(&o).unwrap();
        assert_eq!(
            engine.rewards()[straight],
            -0.1,
            "collision under the forecast"
        );
        // The next joint state holds the forecast: the human on the robot (agent-centric 0, 0).
        let h = engine.next_state(straight).unwrap().humans[0];
        assert!(h[0].abs() < 1e-6 && h[1].abs() < 1e-6, "{h:?}");
        // A forecast of the wrong length is an error, not a silent fallback.
        let o = Observation {
            next_humans: Some(&[]),
            human_ids: None,
            ..obs(&r, &now)
        };
        assert!(engine.prepare(&o).is_err());
    }

    #[test]
    fn ties_within_the_tolerance_go_to_the_lower_index() {
        // With V = 0 and no humans every non-goal action scores 0: all tied, index 0 wins.
        let r = robot((0.0, 5.0));
        let mut engine = Lookahead::new(&LookaheadConfig::default()).unwrap();
        assert_eq!(engine.evaluate(&Zero, &obs(&r, &[])).unwrap(), 0);
        // Far from the goal a net that adds less than the tolerance to a later action does
        // not move the choice; more than the tolerance does.
        struct Bump(f64);
        impl ValueNet for Bump {
            fn kind(&self) -> crate::policy::nets::NetKind {
                crate::policy::nets::NetKind::CamRl
            }
            fn forward(&self, batch: &crate::policy::nets::StateBatch) -> Tensor {
                let b = batch.robot.size()[0];
                let mut v = vec![0.0f32; b as usize];
                v[7] = self.0 as f32;
                Tensor::from_slice(&v)
            }
        }
        let discount = 0.9f64.powf(0.25);
        assert_eq!(
            engine
                .evaluate(&Bump(0.5 * TIE_TOLERANCE / discount), &obs(&r, &[]))
                .unwrap(),
            0
        );
        assert_eq!(
            engine
                .evaluate(&Bump(4.0 * TIE_TOLERANCE / discount), &obs(&r, &[]))
                .unwrap(),
            7
        );
    }

    #[test]
    fn without_value_after_terminal_a_collision_scores_its_reward_alone() {
        // A human right in front; V = 1 everywhere (a net that loves every state).
        struct One;
        impl ValueNet for One {
            fn kind(&self) -> crate::policy::nets::NetKind {
                crate::policy::nets::NetKind::CamRl
            }
            fn forward(&self, batch: &crate::policy::nets::StateBatch) -> Tensor {
                batch.robot.select(1, 0) * 0.0 + 1.0
            }
        }
        let r = robot((0.0, 5.0));
        let humans = [ObservableState {
            position: Vec2::new(0.0, 0.7),
            velocity: Vec2::zeros(),
            radius: 0.3,
        }];
        let straight = straight_up();
        let mut with = Lookahead::new(&LookaheadConfig::default()).unwrap();
        with.evaluate(&One, &obs(&r, &humans)).unwrap();
        let d = with.discount();
        assert!((with.scores()[straight] - (-0.1 + d)).abs() < 1e-6);
        let mut without = Lookahead::new(&LookaheadConfig {
            value_after_terminal: false,
            ..Default::default()
        })
        .unwrap();
        let best = without.evaluate(&One, &obs(&r, &humans)).unwrap();
        assert_eq!(without.scores()[straight], -0.1);
        assert_ne!(best, straight);
        // Non-terminal actions are scored as before.
        assert!((without.scores()[best] - with.scores()[best]).abs() < 1e-12);
    }

    /// The full-speed action along +y (straight at a goal up the y axis).
    fn straight_up() -> usize {
        ActionSpace::default()
            .index_of(Action::Move {
                heading: 4,
                speed: 4,
            })
            .unwrap()
    }

    /// V = −d_g: the straight line to the goal scores best, into a human walking down it.
    struct Toward;
    impl ValueNet for Toward {
        fn kind(&self) -> crate::policy::nets::NetKind {
            crate::policy::nets::NetKind::CamRl
        }
        fn forward(&self, batch: &crate::policy::nets::StateBatch) -> Tensor {
            batch.robot.select(1, 0) * -1.0
        }
    }

    /// V = d_g: every action away from the goal scores better than any toward it.
    struct Away;
    impl ValueNet for Away {
        fn kind(&self) -> crate::policy::nets::NetKind {
            crate::policy::nets::NetKind::CamRl
        }
        fn forward(&self, batch: &crate::policy::nets::StateBatch) -> Tensor {
            batch.robot.select(1, 0).shallow_clone()
        }
    }

    #[test]
    fn the_collision_horizon_rules_out_an_action_that_closes_on_a_human() {
        let r = robot((0.0, 10.0));
        // 3 m ahead, walking at the robot at 1 m/s: held at 1 m/s, the straight action touches
        // (gap 3 − 0.6 closing at 2 m/s) after 1.2 s
        let humans = [crate::testutil::human((0.0, 3.0), (0.0, -1.0))];
        let straight = straight_up();
        let with = |horizon: f64| {
            let mut l = Lookahead::new(&LookaheadConfig {
                collision_horizon: horizon,
                ..Default::default()
            })
            .unwrap();
            let best = l.evaluate(&Toward, &obs(&r, &humans)).unwrap();
            (best, l.contacts().to_vec(), l.scores().to_vec())
        };
        let (off, contacts, _) = with(0.0);
        assert_eq!(off, straight);
        assert!(contacts.is_empty());
        let (short, _, _) = with(1.0);
        assert_eq!(
            short, straight,
            "a contact after 1.2 s is beyond a 1 s horizon"
        );
        let (best, contacts, scores) = with(1.5);
        assert!(
            (contacts[straight] - 1.2).abs() < 1e-9,
            "{}",
            contacts[straight]
        );
        assert_ne!(best, straight);
        assert!(contacts[best].is_infinite());
        // the best of the actions that stay clear
        for (i, (&c, &s)) in contacts.iter().zip(&scores).enumerate() {
            if c.is_infinite() {
                assert!(s <= scores[best] + TIE_TOLERANCE, "action {i}");
            }
        }
        assert!(Lookahead::new(&LookaheadConfig {
            collision_horizon: f64::NAN,
            ..Default::default()
        })
        .is_err());
    }

    /// Two humans walking at each other beside the robot's straight line: at constant velocity
    /// human 0 passes 0.75 m (centre to centre; 0.6 is contact) from the straight action; rolled out by ORCA,
    /// it dodges human 1 toward the line. `orca` and `both` see the swerve and rule the straight action
    /// out; `both` also keeps every contact the straight lines see.
    #[test]
    fn the_rolled_out_crowd_rules_out_a_step_into_a_swerving_human() {
        let r = robot((0.0, 10.0));
        let straight = straight_up();
        let humans = [
            crate::testutil::human((0.75, 4.0), (0.0, -1.0)),
            crate::testutil::human((0.85, -1.0), (0.0, 1.0)),
        ];
        let run = |prediction: CollisionPrediction| {
            let mut l = Lookahead::new(&LookaheadConfig {
                collision_horizon: 3.5,
                collision_prediction: prediction,
                ..Default::default()
            })
            .unwrap();
            let best = l.evaluate(&Toward, &obs(&r, &humans)).unwrap();
            (best, l.contacts().to_vec())
        };
        let (cv_best, cv) = run(CollisionPrediction::ConstantVelocity);
        let (orca_best, orca) = run(CollisionPrediction::Orca);
        let (both_best, both) = run(CollisionPrediction::Both);
        assert_eq!(cv_best, straight, "{:?}", cv[straight]);
        assert!(cv[straight].is_infinite());
        assert!(orca[straight].is_finite(), "the swerve is not seen");
        assert_ne!(orca_best, straight);
        assert_ne!(both_best, straight);
        for i in 0..cv.len() {
            assert_eq!(both[i], cv[i].min(orca[i]), "action {i}");
        }
    }

    #[test]
    fn the_collision_margin_keeps_clear_of_a_human_that_would_only_be_grazed() {
        let r = robot((0.0, 10.0));
        // walking down beside the straight line, 0.7 m to the side: held at constant velocity
        // the discs (radii sum 0.6 m) never touch; with a 0.2 m margin the straight action
        // comes within 0.8 m when 3 − 2t = √(0.8² − 0.7²), t ≈ 1.31 s
        let humans = [crate::testutil::human((0.7, 3.0), (0.0, -1.0))];
        let straight = straight_up();
        let with = |margin: f64| {
            let mut l = Lookahead::new(&LookaheadConfig {
                collision_horizon: 1.5,
                collision_margin: margin,
                ..Default::default()
            })
            .unwrap();
            let best = l.evaluate(&Toward, &obs(&r, &humans)).unwrap();
            (best, l.contacts()[straight])
        };
        let (best, contact) = with(0.0);
        assert_eq!(best, straight);
        assert!(contact.is_infinite());
        let (best, contact) = with(0.2);
        let expected = (3.0 - (0.8f64.powi(2) - 0.7f64.powi(2)).sqrt()) / 2.0;
        assert!((contact - expected).abs() < 1e-9, "{contact} vs {expected}");
        assert_ne!(best, straight);
        assert!(Lookahead::new(&LookaheadConfig {
            collision_margin: -0.1,
            ..Default::default()
        })
        .is_err());
    }

    /// With `collision_margin_speed`, a human standing beside the line gets no margin (the
    /// robot passes it as with contact only) and a slow one a proportional part of it.
    #[test]
    fn the_margin_shrinks_with_the_humans_speed() {
        let r = robot((0.0, 10.0));
        let straight = straight_up();
        let contact = |human: ObservableState, full_speed: f64| {
            let mut l = Lookahead::new(&LookaheadConfig {
                collision_horizon: 4.0,
                collision_margin: 0.2,
                collision_margin_speed: full_speed,
                ..Default::default()
            })
            .unwrap();
            let best = l.evaluate(&Toward, &obs(&r, &[human])).unwrap();
            (best, l.contacts()[straight])
        };
        // standing 0.7 m beside the line, 3 m ahead: within the full margin's 0.8 m
        let standing = crate::testutil::human((0.7, 3.0), (0.0, 0.0));
        let (best, c) = contact(standing, 0.0);
        assert!(c.is_finite());
        assert_ne!(best, straight);
        let (best, c) = contact(standing, 1.0);
        assert!(c.is_infinite(), "{c}");
        assert_eq!(best, straight);
        // walking down at 0.5 m/s 0.75 m beside it: half the margin (0.7 m) clears it, the
        // full one (0.8 m) does not; at or above the full-margin speed nothing changes
        let slow = crate::testutil::human((0.75, 3.0), (0.0, -0.5));
        assert!(contact(slow, 1.0).1.is_infinite());
        assert!(contact(slow, 0.0).1.is_finite());
        assert_eq!(contact(slow, 0.5).1, contact(slow, 0.0).1);
        assert!(Lookahead::new(&LookaheadConfig {
            collision_margin_speed: f64::NAN,
            ..Default::default()
        })
        .is_err());
    }

    /// With `collision_margin_max`, a human faster than the full-margin speed gets a margin in
    /// proportion to its speed (a time headway) up to that many metres; slower ones keep
    /// theirs.
    #[test]
    fn a_fast_human_gets_a_margin_in_proportion_up_to_the_largest() {
        let r = robot((0.0, 10.0));
        let straight = straight_up();
        let contact = |human: ObservableState, most: f64| {
            let mut l = Lookahead::new(&LookaheadConfig {
                collision_horizon: 4.0,
                collision_margin: 0.2,
                collision_margin_speed: 1.0,
                collision_margin_max: most,
                ..Default::default()
            })
            .unwrap();
            l.evaluate(&Toward, &obs(&r, &[human])).unwrap();
            l.contacts()[straight]
        };
        // walking down at 2 m/s, 0.3 m of surface gap beside the line: the capped margin
        // (0.2 m) clears it; in proportion (0.4 m) it does not, unless capped at 0.25 m
        let fast = crate::testutil::human((0.9, 3.0), (0.0, -2.0));
        assert!(contact(fast, 0.0).is_infinite());
        assert!(contact(fast, 0.5).is_finite());
        assert!(contact(fast, 0.25).is_infinite());
        // below the full-margin speed nothing changes (0.5 m/s: 0.1 m, clear of 0.15 m)
        let slow = crate::testutil::human((0.75, 3.0), (0.0, -0.5));
        assert_eq!(contact(slow, 0.5), contact(slow, 0.0));
        assert!(contact(slow, 0.5).is_infinite());
        assert!(Lookahead::new(&LookaheadConfig {
            collision_margin_max: -1.0,
            ..Default::default()
        })
        .is_err());
    }

    /// With `collision_until_goal`, a held action is checked only until it would reach the
    /// goal: a human crossing beyond the goal no longer rules out the approach to it.
    #[test]
    fn the_collision_check_ends_where_the_goal_is_reached() {
        let r = robot((0.0, 2.0));
        let straight = straight_up();
        // crossing the line 3 m ahead, 1 m beyond the goal, arriving there after 3 s: the held
        // straight action (1 m/s) would meet it after ≈ 2.6 s, long after reaching the goal
        // at 1.7 s (within the robot's radius)
        let beyond = [crate::testutil::human((-3.0, 3.0), (1.0, 0.0))];
        let check = |until_goal: bool| {
            let mut l = Lookahead::new(&LookaheadConfig {
                collision_horizon: 3.5,
                collision_until_goal: until_goal,
                ..Default::default()
            })
            .unwrap();
            let best = l.evaluate(&Toward, &obs(&r, &beyond)).unwrap();
            (best, l.contacts()[straight])
        };
        let (best, c) = check(false);
        assert!(c > 1.7 && c < 3.5, "{c}");
        assert_ne!(best, straight);
        let (best, c) = check(true);
        assert!(c.is_infinite(), "{c}");
        assert_eq!(best, straight);
        // a human on the way to the goal is still seen: 1 m ahead, walking at the robot
        let ahead = [crate::testutil::human((0.0, 1.5), (0.0, -1.0))];
        let mut l = Lookahead::new(&LookaheadConfig {
            collision_horizon: 3.5,
            collision_until_goal: true,
            ..Default::default()
        })
        .unwrap();
        l.evaluate(&Toward, &obs(&r, &ahead)).unwrap();
        assert!(l.contacts()[straight] < 0.5);
    }

    /// With `direct_when_clear`, a network that would lead the robot away (V = d_g) is
    /// overruled while the way to the goal is clear, and decides again once a human's path
    /// crosses that way before the goal — even beyond the collision horizon.
    #[test]
    fn a_clear_way_to_the_goal_is_taken_whatever_the_values() {
        let r = robot((0.0, 10.0));
        let straight = straight_up();
        let decide = |humans: &[ObservableState], direct: bool| {
            let mut l = Lookahead::new(&LookaheadConfig {
                collision_horizon: 1.5,
                collision_margin: 0.2,
                direct_when_clear: direct,
                ..Default::default()
            })
            .unwrap();
            l.evaluate(&Away, &obs(&r, humans)).unwrap()
        };
        // far to the side, walking away from the line
        let aside = [crate::testutil::human((5.0, 2.0), (1.0, 0.0))];
        assert_ne!(decide(&aside, false), straight);
        assert_eq!(decide(&aside, true), straight);
        // walking across the line 6 m ahead, there after ≈ 6 s: beyond the 1.5 s horizon,
        // before the goal (10 s away)
        let across = [crate::testutil::human((-6.0, 6.0), (1.0, 0.0))];
        assert_ne!(decide(&across, true), straight);
    }

    /// With `start_escape`, a human standing beside the robot at the first decision makes it
    /// step straight away from that human whatever the values; later, or with the human
    /// beyond the distance, the values decide again.
    #[test]
    fn at_the_start_the_robot_steps_away_from_a_human_beside_it() {
        let r = robot((0.0, 10.0));
        let beside = [crate::testutil::human((0.0, -0.9), (0.0, 0.0))];
        let far = [crate::testutil::human((0.0, -3.0), (0.0, 0.0))];
        let decide = |humans: &[ObservableState], escape: f64, time: f64| {
            let mut l = Lookahead::new(&LookaheadConfig {
                start_escape: escape,
                ..Default::default()
            })
            .unwrap();
            let o = Observation {
                time,
                ..obs(&r, humans)
            };
            let i = l.evaluate(&Away, &o).unwrap();
            l.velocity(i).unwrap()
        };
        // the net would lead down, onto the human; the escape leads up at full speed
        let v = decide(&beside, 1.0, 0.0);
        assert!(v.y > 0.99 && v.x.abs() < 1e-9, "{v:?}");
        assert!(decide(&beside, 0.0, 0.0).y < 0.0);
        assert!(decide(&beside, 1.0, 0.25).y < 0.0);
        assert!(decide(&far, 1.0, 0.0).y < 0.0);
        assert!(Lookahead::new(&LookaheadConfig {
            start_escape: -1.0,
            ..Default::default()
        })
        .is_err());
    }

    /// With `start_escape_across`, the first step leaves the line through the human and the
    /// robot's start (the path of a human walking through it) instead of running along it.
    #[test]
    fn across_the_robot_steps_off_the_line_of_a_human_behind_it() {
        let r = robot((0.0, 10.0));
        let behind = [crate::testutil::human((0.0, -0.9), (0.0, 0.0))];
        let mut l = Lookahead::new(&LookaheadConfig {
            start_escape: 1.0,
            start_escape_across: true,
            ..Default::default()
        })
        .unwrap();
        let i = l.evaluate(&Away, &obs(&r, &behind)).unwrap();
        let v = l.velocity(i).unwrap();
        // across the line x = 0 at full speed, and not back towards the human
        assert!(v.x.abs() > 0.9 && v.y > -1e-9, "{v:?}");
        // a human beyond the distance leaves the values in charge
        let far = [crate::testutil::human((0.0, -3.0), (0.0, 0.0))];
        let i = l.evaluate(&Away, &obs(&r, &far)).unwrap();
        assert!(l.velocity(i).unwrap().y < 0.0);
    }

    /// With `collision_acceleration_cap`, a human behind the robot that sped up from 0.5 to
    /// 1 m/s since the last decision is seen catching a robot going straight at 1 m/s, which
    /// the constant-velocity horizon calls clear; the human is followed by its id, whatever
    /// its place in the list, and a human seen for the first time has no rate.
    #[test]
    fn a_human_speeding_up_behind_the_robot_rules_out_running_ahead_of_it() {
        let r = robot((0.0, 10.0));
        let straight = straight_up();
        let other = crate::testutil::human((8.0, 8.0), (0.0, 0.0));
        let decide = |cap: f64, ids: [[u64; 2]; 2]| {
            let mut l = Lookahead::new(&LookaheadConfig {
                collision_horizon: 3.5,
                collision_acceleration_cap: cap,
                ..Default::default()
            })
            .unwrap();
            let before = [other, crate::testutil::human((0.0, -1.7), (0.0, 0.5))];
            let o = Observation {
                human_ids: Some(&ids[0]),
                ..obs(&r, &before)
            };
            l.evaluate(&Toward, &o).unwrap();
            // a quarter second later, listed first now
            let now = [crate::testutil::human((0.0, -1.5), (0.0, 1.0)), other];
            let o = Observation {
                time: 0.25,
                human_ids: Some(&ids[1]),
                ..obs(&r, &now)
            };
            let best = l.evaluate(&Toward, &o).unwrap();
            (best, l.contacts()[straight])
        };
        let followed = [[7, 3], [3, 7]];
        let (best, contact) = decide(0.0, followed);
        assert_eq!(best, straight);
        assert!(contact.is_infinite(), "{contact}");
        let (best, contact) = decide(3.0, followed);
        assert_ne!(best, straight);
        assert!(contact > 0.5 && contact < 1.5, "{contact}");
        // the same humans under new ids: nothing to follow
        let (best, _) = decide(3.0, [[7, 3], [4, 8]]);
        assert_eq!(best, straight);
    }

    /// Boxed in by humans closing from every side, every action touches one: the robot takes
    /// the action whose contact comes latest rather than failing or ignoring the horizon.
    #[test]
    fn when_every_action_touches_a_human_the_latest_contact_is_taken() {
        let r = robot((0.0, 10.0));
        let humans: Vec<ObservableState> = (0..16)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 16.0;
                let (c, s) = (a.cos(), a.sin());
                crate::testutil::human((2.0 * c, 2.0 * s), (-1.5 * c, -1.5 * s))
            })
            .collect();
        let mut l = Lookahead::new(&LookaheadConfig {
            collision_horizon: 3.0,
            ..Default::default()
        })
        .unwrap();
        let best = l.evaluate(&Toward, &obs(&r, &humans)).unwrap();
        let latest = l
            .contacts()
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(latest.is_finite(), "every action must touch a human here");
        assert_eq!(l.contacts()[best], latest);
    }

    /// A network whose values grow away from the goal (an extrapolation, V = d_g) drives the
    /// plain lookahead away; capped by the geometric bound, every score falls with the
    /// distance and the robot heads for its goal.
    #[test]
    fn the_value_bound_stops_the_chase_of_an_extrapolated_value() {
        let r = robot((0.0, 10.0));
        let space = ActionSpace::default();
        let toward = space
            .index_of(Action::Move {
                heading: 4,
                speed: 4,
            })
            .unwrap();
        let away = space
            .index_of(Action::Move {
                heading: 12,
                speed: 4,
            })
            .unwrap();
        let mut plain = Lookahead::new(&LookaheadConfig::default()).unwrap();
        assert_eq!(plain.evaluate(&Away, &obs(&r, &[])).unwrap(), away);
        let mut capped = Lookahead::new(&LookaheadConfig {
            value_bound: true,
            ..Default::default()
        })
        .unwrap();
        assert_eq!(capped.evaluate(&Away, &obs(&r, &[])).unwrap(), toward);
        let b = ValueBound::new(&LookaheadConfig::default().reward, 0.9, 0.25);
        assert!((f64::from(capped.values()[toward]) - b.at(9.75, 1.0, 0.3)).abs() < 1e-6);
    }

    #[test]
    fn with_robot_limits_every_proposed_velocity_is_within_reach() {
        let mut r = robot((0.0, 5.0));
        r.velocity = Vec2::new(1.0, 0.0);
        let limits = VelocityLimits {
            max_speed: 0.9,
            max_accel: 2.0,
        };
        let mut engine = Lookahead::new(&LookaheadConfig {
            robot_limits: Some(limits),
            ..Default::default()
        })
        .unwrap();
        engine.prepare(&obs(&r, &[])).unwrap();
        let mut moved = 0;
        for i in 0..engine.len() {
            let v = engine.velocity(i).unwrap();
            assert!(v.norm() <= 0.9 + 1e-12);
            assert!(
                (v - Vec2::new(0.9, 0.0)).norm() <= 0.5 + 1e-12,
                "{i}: {v:?}"
            );
            // The predicted next state moves the robot by that velocity.
            let next = engine.next_state(i).unwrap();
            assert!(
                (f64::from(next.robot[2]).hypot(f64::from(next.robot[3])) - v.norm()).abs() < 1e-5
            );
            moved += usize::from(v.norm() > 0.4);
        }
        assert!(moved > 40, "most actions keep moving: {moved}");
        let bad = LookaheadConfig {
            robot_limits: Some(VelocityLimits {
                max_speed: 1.0,
                max_accel: 0.0,
            }),
            ..Default::default()
        };
        assert!(Lookahead::new(&bad).is_err());
    }
}
