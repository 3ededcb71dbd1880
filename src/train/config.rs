//! The training configuration: one struct, one `Default` (the paper's values, DESIGN §5), read
//! from YAML (`params/train_<model>.yaml`) and validated before anything runs.

use super::explorer::TimeoutTarget;
use crate::policy::nets::{NetConfig, NetKind};
use crate::policy::{
    CollisionPrediction, HumanPrediction, Lookahead, LookaheadConfig, VelocityLimits,
};
use crate::range::{Range, RangeError};
use crate::sim::{Preset, ScenarioKind, SimConfig};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Which optimiser the learner uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OptimizerKind {
    /// SGD with momentum (the paper's and CrowdNav's).
    Sgd,
    /// Adam (β = 0.9, 0.999).
    Adam,
}

/// Who gives the imitation phase its demonstrations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Demonstrator {
    /// The ORCA robot (the paper's).
    #[default]
    Orca,
    /// The oracle (`policy::Oracle`): a space-time search through the humans' known future,
    /// valid because the robot is invisible during training. Its returns are those of a
    /// near-shortest collision-free crossing, which ORCA's cautious ones are not
    /// (docs/decisions.md).
    Oracle,
}

/// Imitation-learning phase (DESIGN §5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImitationConfig {
    /// Demonstration episodes of the ORCA robot (default: `3000`).
    pub episodes: usize,
    /// Passes over the demonstrations (default: `50`).
    pub epochs: usize,
    /// Learning rate (default: `0.01`).
    pub learning_rate: f64,
    /// The demonstrator (default: `orca`).
    pub demonstrator: Demonstrator,
    /// The demonstrator's margin, m: ORCA's safety space, or the oracle's clearance from every
    /// human's surface (default: `0.15`).
    pub safety_space: f64,
    /// The oracle's clearance grows with the time ahead in its plan, m per s (default: `0`):
    /// `safety_space + growth · t` for a step ending `t` s after the plan's start, up to
    /// `max_clearance` — demonstrations and relabelled values of crossings a robot that
    /// sees only the present can afford (`policy::OracleConfig::clearance_growth`). Oracle
    /// demonstrator and `rl.targets: oracle` only.
    pub clearance_growth: f64,
    /// Ceiling of the growing clearance, m (default: none).
    pub max_clearance: Option<f64>,
    /// Start from this model file's weights instead of fitting them: the demonstrations are
    /// still collected (they fill the replay memory as in a full run), the epochs are skipped
    /// (default: none). For RL probes from one imitation model.
    pub from_model: Option<PathBuf>,
    /// Hold the demonstrator to the top-level `robot_limits` (default: `false`: the
    /// demonstrator changes velocity instantly), so the demonstrations show the robot as
    /// deployed: ORCA's commands pass through the limits, the oracle plans within them.
    pub limited_demonstrator: bool,
}

impl Default for ImitationConfig {
    fn default() -> Self {
        ImitationConfig {
            episodes: 3000,
            epochs: 50,
            learning_rate: 0.01,
            demonstrator: Demonstrator::Orca,
            safety_space: 0.15,
            clearance_growth: 0.0,
            max_clearance: None,
            from_model: None,
            limited_demonstrator: false,
        }
    }
}

/// Reinforcement-learning phase (DESIGN §5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RlConfig {
    /// RL episodes (default: `10000`).
    pub episodes: usize,
    /// Learning rate (default: `0.001`).
    pub learning_rate: f64,
    /// Mini-batches after each sampled episode (default: `100`).
    pub batches_per_episode: usize,
    /// ε at the first RL episode (default: `0.5`).
    pub epsilon_start: f64,
    /// ε after the decay (default: `0.1`).
    pub epsilon_end: f64,
    /// Episodes over which ε decays linearly (default: `5000`).
    pub epsilon_decay_episodes: usize,
    /// Copy the value network into the target network every this many episodes (default: `50`).
    pub target_update_interval: usize,
    /// Validate every this many episodes (default: `1000`).
    pub validation_interval: usize,
    /// Validation cases (seeds 0..n) (default: `100`).
    pub validation_cases: usize,
    /// Sample episode k+1 on one core while the learner optimises on the other, with the
    /// weights of one episode earlier (default: `true`; `false` = strictly sequential).
    pub pipeline: bool,
    /// Store timed-out (truncated) episodes too, the last step's target bootstrapped with
    /// `V_target(s_T)` of the state it left the robot in (default: `false`: discarded, as
    /// CrowdNav does; the paper is silent).
    pub store_timeouts: bool,
    /// Store timed-out episodes as *terminal*: the last step's target is its reward plus this
    /// penalty (≤ 0), with no bootstrap (default: none). The test protocol scores a timeout as
    /// a failure; discarding timeouts keeps only the lingering episodes that ended well
    /// (survivorship), bootstrapping values the lingering state as if the clock had no end.
    /// Excludes `store_timeouts`.
    pub timeout_penalty: Option<f64>,
    /// What a stored RL state's value target is (default: `td`, the paper's eq. 6).
    pub targets: TargetKind,
    /// Demonstration transitions kept in the replay memory for good, never overwritten by RL
    /// episodes ([`super::ReplayMemory::pin`]; DQfD's permanent demonstrations) (default: `0`,
    /// the paper's ring buffer: RL episodes push every demonstration out). Must be below
    /// `memory_capacity`.
    pub demonstrations_kept: usize,
    /// Cap every bootstrapped value — in the TD targets and in the lookahead's scores, in
    /// training and in the model file — by the geometric bound
    /// [`crate::policy::ValueBound`] (default: `false`, the paper's plain values).
    pub value_bound: bool,
    /// How the sampling lookahead predicts the humans' next states (default:
    /// `constant_velocity`, as at test time and on a robot).
    pub lookahead_humans: HumanPrediction,
    /// The lookahead adds γ̄·V(s') after a predicted collision or goal too (default: `true`,
    /// CrowdNav's `predict`); see [`LookaheadConfig::value_after_terminal`].
    pub lookahead_value_after_terminal: bool,
    /// The lookahead's collision horizon, s, in training and in the model file (default:
    /// `0`, off); see [`LookaheadConfig::collision_horizon`].
    pub lookahead_collision_horizon: f64,
    /// The collision horizon's clearance from every human, m, in training and in the model
    /// file (default: `0`); see [`LookaheadConfig::collision_margin`].
    pub lookahead_collision_margin: f64,
    /// How the collision horizon moves the humans, in training and in the model file
    /// (default: `constant_velocity`); see [`LookaheadConfig::collision_prediction`].
    pub lookahead_collision_prediction: CollisionPrediction,
    /// Human speed at and above which the collision margin applies in full, m/s, in
    /// training and in the model file (default: `0`: every human the full margin); see
    /// [`LookaheadConfig::collision_margin_speed`].
    pub lookahead_collision_margin_speed: f64,
    /// Above `lookahead_collision_margin_speed` the margin keeps growing with a human's speed
    /// up to this many metres, in training and in the model file (default: `0`: capped at the
    /// margin); see [`LookaheadConfig::collision_margin_max`].
    pub lookahead_collision_margin_max: f64,
    /// The collision horizon checks each held action only until it would reach the goal, in
    /// training and in the model file (default: `false`); see
    /// [`LookaheadConfig::collision_until_goal`].
    pub lookahead_collision_until_goal: bool,
    /// The lookahead takes the action nearest the straight line to the goal when its way
    /// there is clear, in training and in the model file (default: `false`); see
    /// [`LookaheadConfig::direct_when_clear`].
    pub lookahead_direct_when_clear: bool,
    /// At the first decision of an episode the lookahead steps away from any human within
    /// this many metres, in training and in the model file (default: `0`, off); see
    /// [`LookaheadConfig::start_escape`].
    pub lookahead_start_escape: f64,
    /// The start escape's room is also measured to each near human's line through the robot's
    /// start, in training and in the model file (default: `false`); see
    /// [`LookaheadConfig::start_escape_across`].
    pub lookahead_start_escape_across: bool,
    /// The collision horizon also checks each human speeding up at its observed rate, up to
    /// this speed, m/s, in training and in the model file (default: `0`, off); see
    /// [`LookaheadConfig::collision_acceleration_cap`].
    pub lookahead_collision_acceleration_cap: f64,
    /// With `targets: oracle`, relabel and store every this many states of an episode
    /// (default: `1`, all): the oracle's search is the cost (probe p26, stride 2: ≈ 0.3 RL
    /// episodes/s, against ≈ 1 without relabelling).
    pub oracle_stride: usize,
}

/// The value target of a stored RL state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetKind {
    /// `r_t + γ̄·V_target(s_{t+1})` along the sampled trajectory (eq. 6, CrowdNav): the value
    /// of the ε-greedy behaviour; timeouts as `store_timeouts`/`timeout_penalty` say.
    #[default]
    Td,
    /// `max_a [r(s_t, a) + γ̄·V_target(s'_a)]` with the simulator's exact next human states
    /// ([`super::explorer::GreedyBackup`]): the value of acting greedily from `s_t`, whatever
    /// the behaviour did next; every episode is stored, timeouts included.
    GreedyBackup,
    /// The discounted return the sampled trajectory earned from `s_t`
    /// ([`super::explorer::mc_targets`]), as the imitation targets are: no bootstrap except
    /// once at a stored timeout (`store_timeouts`), so the network's own extrapolation never
    /// becomes its target.
    MonteCarlo,
    /// The oracle's value of the visited state (`super::relabel`): the return of a
    /// near-shortest crossing from it that keeps the demonstrator's clearance
    /// (`imitation.safety_space`), `0` when there is none — DAgger with a privileged expert
    /// (valid because the robot is invisible in training). Every `rl.oracle_stride`-th state
    /// of every episode is stored, timeouts included; nothing bootstraps.
    Oracle,
}

/// Overrides of the preset's simulation for the training episodes (demonstrations and RL
/// sampling). Validation and testing always run the preset as it is, so every validation and
/// test figure stays comparable; a reward reading is also kept for the lookahead of the
/// trained model (it is part of what the policy maximises, and goes into the model file).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainSimConfig {
    /// Episode time limit, s (default: the preset's, `30` for `paper`).
    pub time_limit: Option<f64>,
    /// Eq. 5's discomfort per second (× Δt) instead of per step (default: the preset's,
    /// `false`: per step, as printed).
    pub discomfort_time_scaled: Option<bool>,
    /// Whether the humans react to the robot (default: the preset's, `false`).
    pub robot_visible: Option<bool>,
    /// Eq. 5 with the goal before the discomfort branch (CrowdNav's order) (default: the
    /// preset's, `false`: printed order).
    pub goal_first: Option<bool>,
    /// Social Force speed cap as a multiple of v_pref (default: the preset's, `1.3`).
    pub social_force_max_speed_factor: Option<f64>,
}

impl TrainSimConfig {
    /// `base` with these overrides applied.
    pub fn apply(&self, base: &SimConfig) -> SimConfig {
        let mut sim = base.clone();
        if let Some(t) = self.time_limit {
            sim.time_limit = t;
        }
        if let Some(b) = self.discomfort_time_scaled {
            sim.reward.discomfort_time_scaled = b;
        }
        if let Some(v) = self.robot_visible {
            sim.robot_visible = v;
        }
        if let Some(g) = self.goal_first {
            sim.reward.goal_first = g;
        }
        if let Some(f) = self.social_force_max_speed_factor {
            sim.social_force.max_speed_factor = f;
        }
        sim
    }
}

impl RlConfig {
    /// Whether timed-out episodes go into the replay memory.
    pub fn stores_timeouts(&self) -> bool {
        self.store_timeouts
            || self.timeout_penalty.is_some()
            || self.targets == TargetKind::GreedyBackup
            || self.targets == TargetKind::Oracle
    }

    /// How a stored timeout's last target ends.
    pub fn timeout_target(&self) -> TimeoutTarget {
        match self.timeout_penalty {
            Some(p) => TimeoutTarget::Terminal(p),
            None => TimeoutTarget::Bootstrap,
        }
    }
}

impl Default for RlConfig {
    fn default() -> Self {
        RlConfig {
            episodes: 10_000,
            learning_rate: 0.001,
            batches_per_episode: 100,
            epsilon_start: 0.5,
            epsilon_end: 0.1,
            epsilon_decay_episodes: 5000,
            target_update_interval: 50,
            validation_interval: 1000,
            validation_cases: 100,
            pipeline: true,
            store_timeouts: false,
            timeout_penalty: None,
            targets: TargetKind::Td,
            demonstrations_kept: 0,
            value_bound: false,
            lookahead_humans: HumanPrediction::ConstantVelocity,
            lookahead_value_after_terminal: true,
            lookahead_collision_horizon: 0.0,
            lookahead_collision_margin: 0.0,
            lookahead_collision_prediction: CollisionPrediction::ConstantVelocity,
            lookahead_collision_margin_speed: 0.0,
            lookahead_collision_margin_max: 0.0,
            lookahead_collision_until_goal: false,
            lookahead_direct_when_clear: false,
            lookahead_start_escape: 0.0,
            lookahead_start_escape_across: false,
            lookahead_collision_acceleration_cap: 0.0,
            oracle_stride: 1,
        }
    }
}

/// Everything a training run needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Run name; outputs go to `<output_dir>/<name>/` (default: `cam_rl`).
    pub name: String,
    /// Output directory (default: `runs`).
    pub output_dir: PathBuf,
    /// Architecture (default: `cam_rl`).
    pub model: NetKind,
    /// Network dimensions (default: the architecture's defaults).
    pub net: Option<NetConfig>,
    /// Training scenario (default: `circle`).
    pub scenario: ScenarioKind,
    /// Humans per episode (default: `10`).
    pub humans: usize,
    /// Simulator preset (default: `paper`).
    pub preset: Preset,
    /// Overrides of the preset for the training episodes (default: none).
    pub train_sim: TrainSimConfig,
    /// The base's speed and acceleration limits, applied in the lookahead of RL sampling and
    /// validation and recorded in the model (default: none: instantaneous velocity changes, as
    /// the paper). Set to the node's `max_speed`/`max_accel` to train the robot as deployed.
    pub robot_limits: Option<VelocityLimits>,
    /// Seed of everything (default: `0`).
    pub seed: u64,
    /// Discount γ of `γ^{Δt·v_pref}` (default: `0.9`).
    pub gamma: f64,
    /// Mini-batch size (default: `100`).
    pub batch_size: usize,
    /// Replay memory capacity, transitions (default: `100000`).
    pub memory_capacity: usize,
    /// Optimiser (default: `sgd`).
    pub optimizer: OptimizerKind,
    /// SGD momentum (default: `0.9`).
    pub momentum: f64,
    /// Clip the gradients' joint L2 norm to this before each step (default: none, as the
    /// paper). The baselines' ReLU MLPs diverge at the imitation lr 0.01 on the paper preset's
    /// 16 m scale without it (docs/training.md).
    pub max_grad_norm: Option<f64>,
    /// Write a checkpoint every this many RL episodes (default: `100`).
    pub checkpoint_interval: usize,
    /// Imitation phase.
    pub imitation: ImitationConfig,
    /// RL phase.
    pub rl: RlConfig,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            name: "cam_rl".into(),
            output_dir: PathBuf::from("runs"),
            model: NetKind::CamRl,
            net: None,
            scenario: ScenarioKind::Circle,
            humans: 10,
            preset: Preset::Paper,
            train_sim: TrainSimConfig::default(),
            robot_limits: None,
            seed: 0,
            gamma: 0.9,
            batch_size: 100,
            memory_capacity: 100_000,
            optimizer: OptimizerKind::Sgd,
            momentum: 0.9,
            max_grad_norm: None,
            checkpoint_interval: 100,
            imitation: ImitationConfig::default(),
            rl: RlConfig::default(),
        }
    }
}

/// Why a configuration was rejected.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The YAML is malformed or has unknown keys.
    #[error("{path}: {reason}")]
    Parse {
        /// The file.
        path: String,
        /// What the parser said.
        reason: String,
    },
    /// A value is out of range.
    #[error(transparent)]
    OutOfRange(#[from] RangeError),
    /// `robot_limits` are invalid.
    #[error("robot_limits: {0}")]
    RobotLimits(crate::policy::LookaheadConfigError),
    /// The preset with the `train_sim` overrides does not validate.
    #[error("train_sim: {0}")]
    TrainSim(crate::sim::SimError),
    /// Two keys ask for incompatible things.
    #[error("{0}")]
    Conflict(&'static str),
}

impl TrainConfig {
    /// Reads and validates a YAML file; keys left out take their defaults.
    pub fn from_yaml_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let cfg: TrainConfig = serde_yaml_ng::from_str(&text).map_err(|e| ConfigError::Parse {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The network configuration (explicit, or the architecture's default).
    pub fn net_config(&self) -> NetConfig {
        self.net
            .clone()
            .unwrap_or_else(|| NetConfig::default_for(self.model))
    }

    /// The simulator configuration of the preset: validation (and testing) run this.
    pub fn sim_config(&self) -> SimConfig {
        SimConfig::preset(self.preset)
    }

    /// The simulator configuration of the training episodes: the preset with `train_sim`.
    pub fn train_sim_config(&self) -> SimConfig {
        self.train_sim.apply(&self.sim_config())
    }

    /// The lookahead the model is trained with (it goes into the model file): γ, the reward
    /// reading of the training episodes, and `rl.lookahead_humans`.
    pub fn lookahead_config(&self) -> LookaheadConfig {
        LookaheadConfig {
            gamma: self.gamma,
            humans: self.rl.lookahead_humans,
            value_after_terminal: self.rl.lookahead_value_after_terminal,
            robot_limits: self.robot_limits,
            value_bound: self.rl.value_bound,
            collision_horizon: self.rl.lookahead_collision_horizon,
            collision_margin: self.rl.lookahead_collision_margin,
            collision_prediction: self.rl.lookahead_collision_prediction,
            collision_margin_speed: self.rl.lookahead_collision_margin_speed,
            collision_margin_max: self.rl.lookahead_collision_margin_max,
            collision_until_goal: self.rl.lookahead_collision_until_goal,
            direct_when_clear: self.rl.lookahead_direct_when_clear,
            start_escape: self.rl.lookahead_start_escape,
            start_escape_across: self.rl.lookahead_start_escape_across,
            collision_acceleration_cap: self.rl.lookahead_collision_acceleration_cap,
            ..LookaheadConfig::for_sim(&self.train_sim_config())
        }
    }

    /// The run directory `<output_dir>/<name>`.
    pub fn run_dir(&self) -> PathBuf {
        self.output_dir.join(&self.name)
    }

    /// Checks every value; cross-field rules included.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let count = |n: usize| n as f64;
        let at_least_one = Range::closed_open(1.0, f64::INFINITY);
        let unit = Range::closed(0.0, 1.0);
        Lookahead::GAMMA.check("gamma", self.gamma)?;
        at_least_one.check("batch_size", count(self.batch_size))?;
        Range::closed_open(count(self.batch_size), f64::INFINITY)
            .check("memory_capacity", count(self.memory_capacity))?;
        Range::closed_open(0.0, 1.0).check("momentum", self.momentum)?;
        if let Some(m) = self.max_grad_norm {
            Range::POSITIVE.check("max_grad_norm", m)?;
        }
        at_least_one.check("checkpoint_interval", count(self.checkpoint_interval))?;
        let il = &self.imitation;
        Range::POSITIVE.check("imitation.learning_rate", il.learning_rate)?;
        Range::NON_NEGATIVE.check("imitation.safety_space", il.safety_space)?;
        Range::NON_NEGATIVE.check("imitation.clearance_growth", il.clearance_growth)?;
        if let Some(max) = il.max_clearance {
            Range::closed_open(il.safety_space, f64::INFINITY)
                .check("imitation.max_clearance", max)?;
        }
        let rl = &self.rl;
        Range::POSITIVE.check("rl.learning_rate", rl.learning_rate)?;
        Lookahead::COLLISION_HORIZON.check(
            "rl.lookahead_collision_horizon",
            rl.lookahead_collision_horizon,
        )?;
        Lookahead::COLLISION_MARGIN.check(
            "rl.lookahead_collision_margin",
            rl.lookahead_collision_margin,
        )?;
        Lookahead::COLLISION_MARGIN_SPEED.check(
            "rl.lookahead_collision_margin_speed",
            rl.lookahead_collision_margin_speed,
        )?;
        Lookahead::COLLISION_MARGIN_MAX.check(
            "rl.lookahead_collision_margin_max",
            rl.lookahead_collision_margin_max,
        )?;
        if rl.targets == TargetKind::GreedyBackup
            && (rl.store_timeouts || rl.timeout_penalty.is_some())
        {
            return Err(ConfigError::Conflict(
                "rl.targets: greedy_backup stores every episode and ends no target on the \
                 trajectory: rl.store_timeouts and rl.timeout_penalty do not apply",
            ));
        }
        if rl.targets == TargetKind::Oracle {
            if rl.store_timeouts || rl.timeout_penalty.is_some() {
                return Err(ConfigError::Conflict(
                    "rl.targets: oracle stores every episode and values each state by the \
                     oracle's crossing: rl.store_timeouts and rl.timeout_penalty do not apply",
                ));
            }
            if self.train_sim_config().robot_visible {
                return Err(ConfigError::Conflict(
                    "rl.targets: oracle needs an invisible robot in training (humans that \
                     react to it have no fixed future): drop train_sim.robot_visible",
                ));
            }
            if self.imitation.safety_space < self.train_sim_config().reward.discomfort_dist {
                return Err(ConfigError::Conflict(
                    "rl.targets: oracle values a state by the return of the oracle's fastest \
                     crossing, which pays discomfort penalties when it passes closer than the \
                     discomfort distance: set imitation.safety_space (its clearance) at least \
                     that large",
                ));
            }
        }
        at_least_one.check("rl.oracle_stride", count(rl.oracle_stride))?;
        if rl.demonstrations_kept >= self.memory_capacity {
            return Err(ConfigError::Conflict(
                "rl.demonstrations_kept must leave room in the memory for RL transitions: keep it below memory_capacity",
            ));
        }
        if let Some(p) = rl.timeout_penalty {
            Range::open_closed(f64::NEG_INFINITY, 0.0).check("rl.timeout_penalty", p)?;
            if rl.store_timeouts {
                return Err(ConfigError::Conflict(
                    "rl.timeout_penalty stores timeouts as terminal; rl.store_timeouts bootstraps them: set one",
                ));
            }
        }
        unit.check("rl.epsilon_start", rl.epsilon_start)?;
        unit.check("rl.epsilon_end", rl.epsilon_end)?;
        at_least_one.check(
            "rl.target_update_interval",
            count(rl.target_update_interval),
        )?;
        at_least_one.check("rl.validation_interval", count(rl.validation_interval))?;
        Range::closed(0.0, 200.0).check("humans", count(self.humans))?;
        if let Some(t) = self.train_sim.time_limit {
            Range::POSITIVE.check("train_sim.time_limit", t)?;
        }
        if let Some(f) = self.train_sim.social_force_max_speed_factor {
            at_least_one.check("train_sim.social_force_max_speed_factor", f)?;
        }
        if self.imitation.limited_demonstrator && self.robot_limits.is_none() {
            return Err(ConfigError::Conflict(
                "imitation.limited_demonstrator needs robot_limits",
            ));
        }
        if self.imitation.demonstrator == Demonstrator::Oracle
            && self.train_sim_config().robot_visible
        {
            return Err(ConfigError::Conflict(
                "imitation.demonstrator oracle needs the humans to ignore the robot \
                 (train_sim.robot_visible false)",
            ));
        }
        if let Some(l) = &self.robot_limits {
            l.validate().map_err(ConfigError::RobotLimits)?;
        }
        self.train_sim_config()
            .validate()
            .map_err(ConfigError::TrainSim)?;
        if self.net.as_ref().is_some_and(|n| n.kind() != self.model) {
            return Err(ConfigError::Conflict("net.architecture must equal model"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers() {
        let c = TrainConfig::default();
        assert_eq!(c.imitation.episodes, 3000);
        assert_eq!(c.imitation.epochs, 50);
        assert_eq!(c.imitation.learning_rate, 0.01);
        assert_eq!(c.rl.episodes, 10_000);
        assert_eq!(c.rl.learning_rate, 0.001);
        assert_eq!(
            (
                c.rl.epsilon_start,
                c.rl.epsilon_end,
                c.rl.epsilon_decay_episodes
            ),
            (0.5, 0.1, 5000)
        );
        assert_eq!(c.gamma, 0.9);
        assert_eq!(c.memory_capacity, 100_000);
        assert_eq!(c.rl.target_update_interval, 50);
        assert!(!c.rl.store_timeouts);
        assert_eq!(c.rl.lookahead_humans, HumanPrediction::ConstantVelocity);
        assert_eq!(c.train_sim_config(), c.sim_config());
        assert_eq!(c.lookahead_config(), LookaheadConfig::default());
        assert!(c.validate().is_ok());
    }

    #[test]
    fn train_sim_overrides_reach_training_only() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.yaml");
        std::fs::write(
            &p,
            "train_sim:\n  time_limit: 60\n  discomfort_time_scaled: true\n  robot_visible: true\n  social_force_max_speed_factor: 1.0\nrl:\n  store_timeouts: true\n  lookahead_humans: simulator\n",
        )
        .unwrap();
        let c = TrainConfig::from_yaml_file(&p).unwrap();
        let train = c.train_sim_config();
        assert_eq!(train.time_limit, 60.0);
        assert!(train.reward.discomfort_time_scaled && train.robot_visible);
        assert_eq!(train.social_force.max_speed_factor, 1.0);
        // Validation keeps the preset; the model's lookahead keeps the training reward.
        assert_eq!(c.sim_config(), SimConfig::preset(Preset::Paper));
        assert!(c.lookahead_config().reward.discomfort_time_scaled);
        assert!(c.rl.store_timeouts);
        assert_eq!(c.rl.timeout_target(), TimeoutTarget::Bootstrap);
        assert_eq!(c.rl.lookahead_humans, HumanPrediction::Simulator);
        std::fs::write(&p, "rl:\n  timeout_penalty: -0.1\n").unwrap();
        let c = TrainConfig::from_yaml_file(&p).unwrap();
        assert!(c.rl.stores_timeouts());
        assert_eq!(c.rl.timeout_target(), TimeoutTarget::Terminal(-0.1));
        std::fs::write(&p, "rl:\n  targets: greedy_backup\n").unwrap();
        let c = TrainConfig::from_yaml_file(&p).unwrap();
        assert!(c.rl.stores_timeouts() && c.rl.targets == TargetKind::GreedyBackup);
        std::fs::write(
            &p,
            "rl:\n  targets: monte_carlo\n  demonstrations_kept: 50000\n",
        )
        .unwrap();
        let c = TrainConfig::from_yaml_file(&p).unwrap();
        assert_eq!(
            (c.rl.targets, c.rl.demonstrations_kept),
            (TargetKind::MonteCarlo, 50_000)
        );
        assert!(!c.rl.stores_timeouts());
        std::fs::write(
            &p,
            "imitation:\n  safety_space: 0.3\nrl:\n  targets: oracle\n  oracle_stride: 3\n",
        )
        .unwrap();
        let c = TrainConfig::from_yaml_file(&p).unwrap();
        assert_eq!((c.rl.targets, c.rl.oracle_stride), (TargetKind::Oracle, 3));
        assert!(c.rl.stores_timeouts());
        for bad in [
            "rl:\n  targets: oracle\n",
            "imitation:\n  safety_space: 0.3\nrl:\n  targets: oracle\n  oracle_stride: 0\n",
            "imitation:\n  safety_space: 0.3\nrl:\n  targets: oracle\n  store_timeouts: true\n",
            "imitation:\n  safety_space: 0.3\ntrain_sim:\n  robot_visible: true\nrl:\n  targets: oracle\n",
            "train_sim:\n  time_limit: -1\n",
            "train_sim:\n  social_force_max_speed_factor: 0.5\n",
            "train_sim:\n  time_limitt: 5\n",
            "rl:\n  lookahead_humans: psychic\n",
            "rl:\n  timeout_penalty: 0.1\n",
            "rl:\n  timeout_penalty: -0.1\n  store_timeouts: true\n",
            "rl:\n  targets: greedy_backup\n  timeout_penalty: 0\n",
            "rl:\n  targets: bellman\n",
            "memory_capacity: 1000\nrl:\n  demonstrations_kept: 1000\n",
            "imitation:\n  clearance_growth: -0.1\n",
            "imitation:\n  safety_space: 0.3\n  max_clearance: 0.2\n",
        ] {
            std::fs::write(&p, bad).unwrap();
            assert!(TrainConfig::from_yaml_file(&p).is_err(), "{bad}");
        }
    }

    #[test]
    fn yaml_overrides_and_rejects_unknown_keys() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.yaml");
        std::fs::write(&p, "humans: 5\nrl:\n  episodes: 20\n").unwrap();
        let c = TrainConfig::from_yaml_file(&p).unwrap();
        assert_eq!(c.humans, 5);
        assert_eq!(c.rl.episodes, 20);
        assert_eq!(c.rl.learning_rate, 0.001);
        std::fs::write(&p, "humanz: 5\n").unwrap();
        let e = TrainConfig::from_yaml_file(&p).unwrap_err().to_string();
        assert!(e.contains("humanz"), "{e}");
        std::fs::write(&p, "gamma: 1.5\n").unwrap();
        assert!(matches!(
            TrainConfig::from_yaml_file(&p),
            Err(ConfigError::OutOfRange(RangeError { name: "gamma", .. }))
        ));
        assert!(matches!(
            TrainConfig::from_yaml_file(&dir.path().join("missing.yaml")),
            Err(ConfigError::Io { .. })
        ));
    }

    #[test]
    fn every_shipped_training_config_validates() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("params");
        let mut seen = 0;
        for dir in [root.clone(), root.join("probes")] {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                let name = path.file_name().unwrap().to_string_lossy().to_string();
                let is_train = dir != root || name.starts_with("train_");
                if is_train && name.ends_with(".yaml") {
                    let c = TrainConfig::from_yaml_file(&path)
                        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                    if let Some(m) = &c.imitation.from_model {
                        let abs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(m);
                        assert!(
                            abs.is_file(),
                            "{}: from_model {} missing",
                            path.display(),
                            m.display()
                        );
                    }
                    seen += 1;
                }
            }
        }
        assert!(seen >= 8, "only {seen} training configs found");
        // The shipped recipe keeps the paper's schedule.
        let c = TrainConfig::from_yaml_file(&root.join("train_cam_rl.yaml")).unwrap();
        assert_eq!((c.imitation.episodes, c.rl.episodes), (3000, 10_000));
        assert_eq!((c.rl.epsilon_start, c.rl.epsilon_end), (0.5, 0.1));
        assert!(!c.rl.lookahead_value_after_terminal);
    }
}
