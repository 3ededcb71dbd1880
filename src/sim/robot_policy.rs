//! The robot-policy seam: what the simulator asks of whatever drives the robot.
//!
//! The simulator knows nothing of networks; the learned policies of [`crate::policy`] and the
//! ORCA baseline below implement the same trait.

use super::agent::{AgentState, ObservableState};
use super::orca::{preferred_velocity, OrcaParams, OrcaSolver};
use crate::geometry::Vec2;

/// What the robot knows when it decides: its own full state and the humans' observable states.
#[derive(Clone, Copy, Debug)]
pub struct Observation<'a> {
    /// The robot's full state, world frame.
    pub robot: &'a AgentState,
    /// The humans' observable states, world frame.
    pub humans: &'a [ObservableState],
    /// Time since the start of the episode, s.
    pub time: f64,
    /// Decision period Δt, s.
    pub time_step: f64,
    /// The humans' exact states one Δt ahead, in the order of `humans`, when the simulator
    /// can tell (training: [`super::Simulator::forecast_humans`], CrowdNav's `query_env`);
    /// `None` = unknown, as on a robot: a lookahead then predicts constant velocities.
    pub next_humans: Option<&'a [ObservableState]>,
    /// Stable identities of `humans`, in their order (a tracker's track ids), for what a
    /// policy follows from one decision to the next; `None`: a human's index is its identity,
    /// as in the simulator, whose order never changes.
    pub human_ids: Option<&'a [u64]>,
}

/// Why a policy could not produce an action.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PolicyError {
    /// The observation held a NaN or an infinity.
    #[error("non-finite value in the observation ({what})")]
    NonFiniteInput {
        /// Which quantity was not finite.
        what: &'static str,
    },
    /// The policy's computation failed.
    #[error("policy computation failed: {0}")]
    Backend(String),
}

/// Something that drives the robot: one holonomic velocity command per step.
pub trait RobotPolicy: Send {
    /// Short name for tables and logs (`orca`, `cam_rl`, …).
    fn name(&self) -> String;
    /// Called at the start of every episode.
    fn reset(&mut self) {}
    /// Called by the simulator's episode runner after [`RobotPolicy::reset`], with the world
    /// as it starts: a reference planner that is allowed to know the humans' future (the
    /// oracle) plans here; everything else ignores it.
    fn begin_episode(
        &mut self,
        _world: &super::World,
        _cfg: &super::SimConfig,
    ) -> Result<(), PolicyError> {
        Ok(())
    }
    /// Whether the policy needs [`Observation::next_humans`] (the simulator's forecast, which
    /// only a simulation can give); episode runners fill it in when this says so.
    fn wants_forecast(&self) -> bool {
        false
    }
    /// The velocity command (m/s, world frame) for this observation.
    fn act(&mut self, obs: &Observation<'_>) -> Result<Vec2, PolicyError>;
    /// Attention weight per human (in the order of the last observation's humans), when the
    /// policy has one; shown as markers by the node.
    fn attention(&self) -> Option<&[f32]> {
        None
    }
}

/// ORCA driving the robot: the baseline in the paper's tables and the imitation demonstrator.
#[derive(Debug, Clone)]
pub struct OrcaRobot {
    params: OrcaParams,
    solver: OrcaSolver,
}

impl OrcaRobot {
    /// An ORCA robot with these parameters (use `safety_space` 0.15 for the demonstrator).
    pub fn new(params: OrcaParams) -> Self {
        OrcaRobot {
            params,
            solver: OrcaSolver::new(),
        }
    }
}

impl RobotPolicy for OrcaRobot {
    fn name(&self) -> String {
        "orca".into()
    }

    fn act(&mut self, obs: &Observation<'_>) -> Result<Vec2, PolicyError> {
        if !obs.robot.is_finite() {
            return Err(PolicyError::NonFiniteInput {
                what: "robot state",
            });
        }
        let pref = preferred_velocity(obs.robot);
        let v =
            self.solver
                .compute_velocity(obs.robot, obs.humans, pref, &self.params, obs.time_step);
        if v.x.is_finite() && v.y.is_finite() {
            Ok(v)
        } else {
            Err(PolicyError::Backend(
                "ORCA produced a non-finite velocity".into(),
            ))
        }
    }
}
