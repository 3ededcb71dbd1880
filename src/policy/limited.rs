//! A policy held to a base's velocity limits: its commands through [`limit_velocity`] (the
//! navigator's own rule), so that an evaluation (`camrl eval --nav-params`) or a
//! demonstration (`imitation.limited_demonstrator`) shows the robot as deployed.
//!
//! The reference of the acceleration limit is the robot's current velocity, which in the
//! simulator is the last command: the node's rule while it is commanding.

use super::lookahead::{LookaheadConfigError, VelocityLimits};
use crate::geometry::{limit_velocity, Vec2};
use crate::sim::{Observation, PolicyError, RobotPolicy, SimConfig, World};

/// `inner`'s commands, limited as [`crate::nav::Navigator`] limits them.
pub struct Limited {
    inner: Box<dyn RobotPolicy>,
    limits: VelocityLimits,
}

impl Limited {
    /// Wraps `inner` with `limits` (validated first).
    pub fn new(
        inner: Box<dyn RobotPolicy>,
        limits: VelocityLimits,
    ) -> Result<Self, LookaheadConfigError> {
        limits.validate()?;
        Ok(Limited { inner, limits })
    }
}

impl RobotPolicy for Limited {
    fn name(&self) -> String {
        format!("{}_limited", self.inner.name())
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    fn begin_episode(&mut self, world: &World, cfg: &SimConfig) -> Result<(), PolicyError> {
        self.inner.begin_episode(world, cfg)
    }

    fn wants_forecast(&self) -> bool {
        self.inner.wants_forecast()
    }

    fn act(&mut self, obs: &Observation<'_>) -> Result<Vec2, PolicyError> {
        let target = self.inner.act(obs)?;
        Ok(limit_velocity(
            target,
            obs.robot.velocity,
            self.limits.max_speed,
            self.limits.max_accel * obs.time_step,
        ))
    }

    fn attention(&self) -> Option<&[f32]> {
        self.inner.attention()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{AgentState, OrcaParams, OrcaRobot};

    fn robot(velocity: Vec2) -> AgentState {
        crate::testutil::agent((0.0, 0.0), (velocity.x, velocity.y), (0.0, 10.0))
    }

    fn act(p: &mut impl RobotPolicy, robot: &AgentState) -> Vec2 {
        p.act(&crate::testutil::observation(robot, &[])).unwrap()
    }

    #[test]
    fn commands_keep_the_speed_and_acceleration_limits() {
        let limits = VelocityLimits {
            max_speed: 0.8,
            max_accel: 2.0,
        };
        let mut p = Limited::new(Box::new(OrcaRobot::new(OrcaParams::default())), limits).unwrap();
        assert_eq!(p.name(), "orca_limited");
        let mut r = robot(Vec2::zeros());
        let mut speeds = Vec::new();
        for _ in 0..4 {
            let v = act(&mut p, &r);
            assert!((v - r.velocity).norm() <= 0.5 + 1e-12);
            assert!(v.norm() <= 0.8 + 1e-12);
            speeds.push(v.norm());
            r.velocity = v;
        }
        // 0 → 0.5 → 0.8 (capped), where raw ORCA would jump to 1 m/s at once.
        assert!((speeds[0] - 0.5).abs() < 1e-9 && (speeds[1] - 0.8).abs() < 1e-9);
        let bad = VelocityLimits {
            max_speed: 1.0,
            max_accel: -1.0,
        };
        assert!(Limited::new(Box::new(OrcaRobot::new(OrcaParams::default())), bad).is_err());
    }

    #[test]
    fn a_reversal_is_spread_over_steps() {
        let limits = VelocityLimits {
            max_speed: 1.0,
            max_accel: 2.0,
        };
        let mut free = OrcaRobot::new(OrcaParams::default());
        let mut limited =
            Limited::new(Box::new(OrcaRobot::new(OrcaParams::default())), limits).unwrap();
        // Moving away at 1 m/s from a goal straight ahead: instantly reversed when free,
        // 0.5 m/s of change per 0.25 s step when limited.
        let r = robot(Vec2::new(0.0, -1.0));
        assert!((act(&mut free, &r) - Vec2::new(0.0, 1.0)).norm() < 1e-9);
        assert!((act(&mut limited, &r) - Vec2::new(0.0, -0.5)).norm() < 1e-9);
    }
}
