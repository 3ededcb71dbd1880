//! A policy as the node deploys it: its velocity through the navigator's speed cap and
//! acceleration limit ([`limit_velocity`], the same function the node applies), so that
//! `camrl eval` can measure what the limits of a real base cost (`--nav-params`).
//!
//! The reference of the acceleration limit is the robot's current velocity, which in the
//! simulator is the last command: the node's rule while it is commanding.

use super::config::NavConfig;
use super::limits::limit_velocity;
use crate::geometry::Vec2;
use crate::sim::{Observation, PolicyError, RobotPolicy, SimConfig, World};

/// `inner`'s commands, limited as [`crate::nav::Navigator`] limits them.
pub struct Deployed {
    inner: Box<dyn RobotPolicy>,
    max_speed: f64,
    max_dv: f64,
}

impl Deployed {
    /// Wraps `inner` with the limits of `config` (validated first).
    pub fn new(
        inner: Box<dyn RobotPolicy>,
        config: &NavConfig,
    ) -> Result<Self, super::ConfigError> {
        config.validate()?;
        Ok(Deployed {
            inner,
            max_speed: config.max_speed,
            max_dv: config.max_velocity_step(),
        })
    }
}

impl RobotPolicy for Deployed {
    fn name(&self) -> String {
        format!("{}_deployed", self.inner.name())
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
            self.max_speed,
            self.max_dv,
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

    #[test]
    fn commands_keep_the_speed_and_acceleration_limits() {
        let config = NavConfig {
            max_speed: 0.8,
            max_accel: 2.0,
            ..NavConfig::default()
        };
        let mut p =
            Deployed::new(Box::new(OrcaRobot::new(OrcaParams::default())), &config).unwrap();
        assert_eq!(p.name(), "orca_deployed");
        let mut robot = AgentState {
            position: Vec2::zeros(),
            velocity: Vec2::zeros(),
            radius: 0.3,
            goal: Vec2::new(0.0, 10.0),
            v_pref: 1.0,
            heading: 0.0,
        };
        let mut speeds = Vec::new();
        for _ in 0..4 {
            let obs = Observation {
                robot: &robot,
                humans: &[],
                time: 0.0,
                time_step: 0.25,
                next_humans: None,
            };
            let v = p.act(&obs).unwrap();
            assert!((v - robot.velocity).norm() <= 0.5 + 1e-12);
            assert!(v.norm() <= 0.8 + 1e-12);
            speeds.push(v.norm());
            robot.velocity = v;
        }
        // 0 → 0.5 → 0.8 (capped), where raw ORCA would jump to 1 m/s at once.
        assert!((speeds[0] - 0.5).abs() < 1e-9 && (speeds[1] - 0.8).abs() < 1e-9);
        let bad = NavConfig {
            max_accel: -1.0,
            ..NavConfig::default()
        };
        assert!(Deployed::new(Box::new(OrcaRobot::new(OrcaParams::default())), &bad).is_err());
    }
}
