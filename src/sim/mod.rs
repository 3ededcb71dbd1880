//! The crowd simulator: agents, ORCA and Social Force humans, the crossing scenarios, the
//! world step with its swept collision check and reward, and the metrics of a test set.
//!
//! Data flow of an episode:
//! 1. [`scenario::generate`] builds a [`World`] from a [`SimConfig`] preset and a case seed;
//! 2. each step a [`RobotPolicy`] sees an [`Observation`] and returns a velocity;
//! 3. [`Simulator::step`] moves everyone and reports a [`StepResult`];
//! 4. [`run_episode`] loops until an [`Outcome`] and returns an [`EpisodeRecord`];
//! 5. [`Metrics::from_records`] aggregates a test set.

mod agent;
mod crowdnav_rng;
mod episode;
mod events;
mod metrics;
pub mod orca;
mod preset;
mod reward;
mod robot_policy;
pub mod scenario;
pub mod social_force;
mod world;

pub use agent::{AgentId, AgentState, Human, HumanPolicyKind, ObservableState};
pub use episode::{run_episode, EpisodeRecord, Trajectory, RETURN_GAMMA};
pub use events::{Outcome, StepEvent};
pub use metrics::Metrics;
pub use orca::{OrcaParams, OrcaSolver};
pub use preset::{
    HumanMix, Preset, RewardConfig, RewardKind, ScenarioKind, SimConfig, SpeedDistribution,
};
pub use reward::{is_collision, step_reward};
pub use robot_policy::{Observation, OrcaRobot, PolicyError, RobotPolicy};
pub use scenario::{case_seed, Phase};
pub use social_force::SocialForceParams;
pub use world::{Simulator, StepResult, World};

/// Errors of the simulator layer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A configuration value is out of its valid range.
    #[error(transparent)]
    OutOfRange(#[from] crate::range::RangeError),
    /// The robot's action was NaN or infinite.
    #[error("non-finite robot action ({vx}, {vy})")]
    NonFiniteAction {
        /// x component, m/s.
        vx: f64,
        /// y component, m/s.
        vy: f64,
    },
    /// The robot policy failed.
    #[error("robot policy failed: {0}")]
    Policy(String),
}
