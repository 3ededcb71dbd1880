//! Layer `policy`: joint state, action space, one-step lookahead, value networks, model files.
//!
//! Owns everything between an [`Observation`](crate::sim::Observation) and a velocity command
//! that involves learning; the simulator sees only the [`RobotPolicy`](crate::sim::RobotPolicy)
//! trait, which [`LookaheadPolicy`] implements. `tch` stays inside this layer (and `train`).
//!
//! Data flow of one decision:
//! 1. [`LookaheadPolicy::act`](crate::sim::RobotPolicy::act) receives the robot's full state and
//!    the humans' observable states (world frame);
//! 2. [`Lookahead`] predicts, for every action of the [`ActionSpace`] (16 headings × 5 speeds +
//!    stop), the robot after Δt and every human at constant velocity, and the step reward
//!    ([`crate::sim::step_reward`], swept distance);
//! 3. each predicted joint state is made agent-centric ([`JointState`], eq. 1–4; humans sorted
//!    far → near) and written into one [`BatchBuilder`] → [`nets::StateBatch`];
//! 4. one batched forward of a [`nets::ValueNet`] (CAM-RL: [`nets::cam_rl::CamRl`]) gives V of
//!    every next state; score = reward + γ^{Δt·v_pref}·V (eq. 6);
//! 5. the best action (or, with probability ε, a random one) is returned, with its next joint
//!    state (for the replay memory) and attention per human (for markers).
//!
//! Model files ([`ValueModel`]) hold a network's weights with its metadata; [`PolicyModel`] reads
//! one once for every entry point and makes its policies ([`load_policy`] for just one).

pub mod actions;
pub mod limited;
pub mod load;
pub mod lookahead;
pub mod model;
pub mod nets;
pub mod oracle;
pub mod state;
pub mod value_bound;

pub use actions::{Action, ActionSpace, ActionSpaceConfig, ActionSpaceError};
pub use limited::Limited;
pub use load::{load_policy, LoadPolicyError, PolicyModel};
pub use lookahead::{
    best_action, CollisionPrediction, Decision, HumanPrediction, Lookahead, LookaheadConfig,
    LookaheadConfigError, LookaheadPolicy, SharedNet, VelocityLimits,
};
pub use model::{ModelError, ModelMetadata, ValueModel, MODEL_FORMAT_VERSION};
pub use oracle::{Oracle, OracleConfig};
pub use state::{BatchBuilder, JointState, StateError, HUMAN_STATE_LEN, ROBOT_STATE_LEN};
pub use value_bound::ValueBound;
