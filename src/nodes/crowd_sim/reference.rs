//! The in-process reference of a lockstep closed loop: `camrl_nav`'s decision pipeline as a
//! [`RobotPolicy`], so that `camrl::eval::evaluate` can run the very episodes that
//! `camrl_crowd_sim` + `camrl_nav` run over DDS, without DDS.
//!
//! Owns: the replay of what the node receives and does per lockstep step. Does not own the
//! navigator, the conversions or the policy (the node's own [`Navigator`], `messages.rs`,
//! the `camrl_nav` input conversions and [`crate::nodes::nav::build_policy`] are used as
//! they are).
//!
//! One step of [`LockstepNavPolicy::act`], mirroring the node pair:
//! 1. the simulator's messages of the instant are built ([`super::state_messages`], yaw 0) and
//!    converted as the node converts them ([`super::nav_inputs`]: `float32` human radii included);
//! 2. on the first step of an episode the goal goes in first, as `camrl_crowd_sim` publishes
//!    it `episode_settle` seconds before the first state; then the goal (re-published every
//!    step), humans and odometry;
//! 3. [`Navigator::tick`] runs at the pair's stamp, computed as the node computes it
//!    (`stamp_ns as f64 · 1e-9`); a stop or silence is a zero command, as the lockstep node
//!    publishes it;
//! 4. the command goes through `Twist` and back into the world frame ([`super::sim_command`]).
//!
//! The navigator lives across episodes, as in the node: its state at an episode's start
//! (e.g. the last command, the acceleration limit's reference) comes from the previous
//! episode. Run the cases in order on one worker (`evaluate(…, threads = 1, …)`) to
//! reproduce a node run that started with those cases.

use super::messages::{nav_inputs, sim_command, state_messages};
use crate::nav::{Command, ConfigError, NavConfig, NavTime, Navigator, TickAction};
use crate::nodes::nav::twist_from_command;
use crate::sim::{Observation, PolicyError, RobotPolicy};

/// `camrl_nav` in lockstep, in process (see the module docs).
pub struct LockstepNavPolicy {
    nav: Navigator,
    odom_frame: String,
    base_frame: String,
    /// True until the first step of the current episode.
    episode_start: bool,
    /// Fake steady clock: simulated time accumulated over episodes, s (only input ages
    /// depend on it, and they are 0 here as in a prompt lockstep node).
    steady_offset: f64,
    last_time: f64,
}

impl std::fmt::Debug for LockstepNavPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LockstepNavPolicy")
            .field("nav", &self.nav)
            .finish_non_exhaustive()
    }
}

impl LockstepNavPolicy {
    /// The pipeline of a `camrl_nav` with navigation configuration `nav` (the node's
    /// `NavNodeConfig::nav`) and `policy` (its `build_policy`), in frames `odom_frame` /
    /// `base_frame` (those of the simulator).
    pub fn new(
        nav: NavConfig,
        policy: Box<dyn RobotPolicy>,
        odom_frame: &str,
        base_frame: &str,
    ) -> Result<Self, ConfigError> {
        Ok(LockstepNavPolicy {
            nav: Navigator::new(nav, policy)?,
            odom_frame: odom_frame.to_string(),
            base_frame: base_frame.to_string(),
            episode_start: true,
            steady_offset: 0.0,
            last_time: 0.0,
        })
    }
}

fn input_error(e: impl std::fmt::Display) -> PolicyError {
    PolicyError::Backend(format!("navigator input refused: {e}"))
}

impl RobotPolicy for LockstepNavPolicy {
    fn name(&self) -> String {
        format!("camrl_nav({})", self.nav.policy_name())
    }

    fn reset(&mut self) {
        // NOTE: the navigator is *not* reset: the node's is not either between episodes.
        self.episode_start = true;
        self.steady_offset += self.last_time + 1.0;
    }

    fn act(&mut self, obs: &Observation<'_>) -> Result<crate::geometry::Vec2, PolicyError> {
        let yaw = 0.0;
        let msgs = state_messages(
            obs.robot,
            obs.humans,
            yaw,
            obs.time,
            &self.odom_frame,
            &self.base_frame,
        );
        let (odom, humans, goal) = nav_inputs(&msgs);
        let steady = self.steady_offset + obs.time;
        self.last_time = obs.time;
        if std::mem::take(&mut self.episode_start) {
            self.nav.set_goal(goal, steady).map_err(input_error)?;
        }
        self.nav.set_goal(goal, steady).map_err(input_error)?;
        self.nav.set_humans(humans, steady).map_err(input_error)?;
        self.nav.set_odom(odom, steady).map_err(input_error)?;
        // NOTE: the node's pair stamp, computed as the control thread (`nodes/nav/control.rs`) computes it.
        let stamp = msgs.humans.header.stamp.to_nanos() as f64 * 1e-9;
        let out = self.nav.tick(NavTime { stamp, steady });
        let cmd = match out.action {
            TickAction::Command(c) | TickAction::Stop(c) => c,
            TickAction::Silent => Command::zero(stamp),
        };
        Ok(sim_command(&twist_from_command(&cmd), yaw).velocity_odom)
    }
}
