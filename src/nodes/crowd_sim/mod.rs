//! `camrl_crowd_sim`: the paper's crossing scenarios on the same `sim` code as `camrl eval`,
//! with the robot driven over DDS by whatever publishes `cmd_vel` (normally `camrl_nav`),
//! and the bags of that traffic.
//!
//! Owns the node's parameter table ([`SIM_PARAMS`] → [`CrowdSimConfig`]), the messages of a
//! simulated instant and the rule for a received command ([`state_messages`],
//! [`sim_command`]), its topics ([`SimTopics`], the one list the node and every recording
//! name their topics from), the node and its drivers ([`run_crowd_sim`]), the in-process
//! reference of a lockstep closed loop ([`LockstepNavPolicy`]) and recording
//! ([`BagRecorder`] for a live run, [`record_episode`] for one in-process episode). Does not
//! own the simulator (`sim`) or the bag format (`bag`).
//!
//! Data flow of a live run:
//! 1. [`SimNodeSetup`] turns `--ros-args` into a validated [`CrowdSimConfig`] and resolved
//!    [`SimTopics`];
//! 2. [`run_crowd_sim`] waits for a navigator, then runs every episode through
//!    [`crate::sim::run_episode`], publishing each state and waiting for (lockstep) or
//!    sampling (free-running) the commands;
//! 3. a [`SimRecorder`] (a [`BagRecorder`]) sees every state, command and episode message;
//!    the [`SimRun`] holds the evaluation report ([`run_session`] does 2–3 as the binary
//!    does, [`write_results`] writes the report and plot).

mod driver;
mod messages;
mod node;
mod params;
mod recording;
mod reference;
mod session;
mod topics;

pub use messages::{
    clock_msg, episode_json, goal_msg, humans_msg, nav_inputs, odometry_msg, sim_command,
    state_messages, tf_msg, twist_velocity_odom, SimCommand, SimStateMessages,
};
pub use node::{
    eval_spec, run_crowd_sim, ReceivedCommand, SimNodeError, SimNodeSetup, SimRecorder, SimRun,
    SimSetupError, NODE_NAME,
};
pub use params::{CrowdSimConfig, SimParamsError, SIM_PARAMS};
pub use recording::{record_episode, BagRecorder, RecordConfig, RecordError, RecordSummary};
pub use reference::LockstepNavPolicy;
pub use session::{run_session, write_results};
pub use topics::SimTopics;
