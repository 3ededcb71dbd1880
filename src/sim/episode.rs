//! Running one episode from a generated world to its outcome, keeping what evaluation and
//! plotting need.

use super::events::{Outcome, StepEvent};
use super::robot_policy::{Observation, RobotPolicy};
use super::world::{Simulator, World};
use super::{SimConfig, SimError};
use crate::geometry::Vec2;
use serde::{Deserialize, Serialize};

/// The record of one finished episode, kept per case so methods can be compared case by case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Test-case index within its set.
    pub case: usize,
    /// The scenario seed that generated it.
    pub seed: u64,
    /// How it ended.
    pub outcome: Outcome,
    /// Time at the end, s.
    pub time: f64,
    /// Distance the robot travelled, m.
    pub path_length: f64,
    /// Smallest robot–human surface distance seen, m (∞ with no humans).
    pub min_separation: f64,
    /// Steps in which a human was within the discomfort distance.
    pub discomfort_steps: usize,
    /// Steps taken.
    pub steps: usize,
    /// Discounted return Σ γ^{t·v_pref} r_t with γ = 0.9 (the paper's value target).
    pub discounted_return: f64,
}

/// Positions of every agent at every step, for plots (index 0 is the start).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Robot positions, m.
    pub robot: Vec<Vec2>,
    /// Human positions per step (outer: step, inner: human), m.
    pub humans: Vec<Vec<Vec2>>,
    /// Radii of the humans, m.
    pub human_radii: Vec<f64>,
    /// Robot radius, m.
    pub robot_radius: f64,
    /// Robot goal, m.
    pub robot_goal: Vec2,
    /// Time step, s.
    pub time_step: f64,
}

/// Discount of the paper's return (γ in `γ^{Δt·v_pref}`).
pub const RETURN_GAMMA: f64 = 0.9;

/// Runs `policy` on `world` until the episode ends; returns its record (and trajectory when asked).
pub fn run_episode(
    world: &mut World,
    cfg: &SimConfig,
    policy: &mut dyn RobotPolicy,
    case: usize,
    seed: u64,
    keep_trajectory: bool,
) -> Result<(EpisodeRecord, Option<Trajectory>), SimError> {
    let mut sim = Simulator::new();
    policy.reset();
    policy
        .begin_episode(world, cfg)
        .map_err(|e| SimError::Policy(e.to_string()))?;
    let mut traj = keep_trajectory.then(|| Trajectory {
        robot: vec![world.robot.position],
        humans: vec![world.humans.iter().map(|h| h.state.position).collect()],
        human_radii: world.humans.iter().map(|h| h.state.radius).collect(),
        robot_radius: world.robot.radius,
        robot_goal: world.robot.goal,
        time_step: cfg.time_step,
    });
    let mut min_sep = f64::INFINITY;
    let mut discomfort_steps = 0;
    let mut steps = 0;
    let mut ret = 0.0;
    let mut humans = Vec::with_capacity(world.humans.len());
    let forecast = policy.wants_forecast();
    let mut next_humans = Vec::new();
    loop {
        humans.clear();
        humans.extend(world.humans.iter().map(|h| h.state.observable()));
        if forecast {
            sim.forecast_humans(world, cfg, &mut next_humans);
        }
        let obs = Observation {
            robot: &world.robot,
            humans: &humans,
            time: world.time,
            time_step: cfg.time_step,
            next_humans: forecast.then_some(next_humans.as_slice()),
            human_ids: None,
        };
        let action = policy
            .act(&obs)
            .map_err(|e| SimError::Policy(e.to_string()))?;
        let t_before = world.time;
        let r = sim.step(world, cfg, action)?;
        ret += RETURN_GAMMA.powf(t_before * world.robot.v_pref) * r.reward;
        steps += 1;
        min_sep = min_sep.min(r.min_distance);
        if r.min_distance < cfg.reward.discomfort_dist
            && !matches!(r.event, StepEvent::Collision { .. })
        {
            discomfort_steps += 1;
        }
        if let Some(t) = traj.as_mut() {
            t.robot.push(world.robot.position);
            t.humans
                .push(world.humans.iter().map(|h| h.state.position).collect());
        }
        if let Some(outcome) = r.event.outcome() {
            let rec = EpisodeRecord {
                case,
                seed,
                outcome,
                time: world.time,
                path_length: world.path_length,
                min_separation: min_sep,
                discomfort_steps,
                steps,
                discounted_return: ret,
            };
            return Ok((rec, traj));
        }
    }
}

impl Trajectory {
    /// Writes the trajectory as CSV, one row per step: `step,time,robot_x,robot_y`, then
    /// `h<i>_x,h<i>_y` per human (world frame, m), for reading an episode step by step.
    pub fn write_csv(&self, mut w: impl std::io::Write) -> std::io::Result<()> {
        write!(w, "step,time,robot_x,robot_y")?;
        for i in 0..self.human_radii.len() {
            write!(w, ",h{i}_x,h{i}_y")?;
        }
        writeln!(w)?;
        for (k, (robot, humans)) in self.robot.iter().zip(&self.humans).enumerate() {
            write!(
                w,
                "{k},{},{},{}",
                k as f64 * self.time_step,
                robot.x,
                robot.y
            )?;
            for h in humans {
                write!(w, ",{},{}", h.x, h.y)?;
            }
            writeln!(w)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_has_a_row_per_step_and_two_columns_per_human() {
        let traj = Trajectory {
            robot: vec![Vec2::new(0.0, -4.0), Vec2::new(0.0, -3.75)],
            humans: vec![
                vec![Vec2::new(1.0, 2.0), Vec2::new(-1.0, 0.5)],
                vec![Vec2::new(1.25, 2.0), Vec2::new(-1.0, 0.25)],
            ],
            human_radii: vec![0.3, 0.3],
            robot_radius: 0.3,
            robot_goal: Vec2::new(0.0, 4.0),
            time_step: 0.25,
        };
        let mut out = Vec::new();
        traj.write_csv(&mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let rows: Vec<&str> = text.lines().collect();
        assert_eq!(rows[0], "step,time,robot_x,robot_y,h0_x,h0_y,h1_x,h1_y");
        assert_eq!(rows.len(), 3);
        assert_eq!(rows[2], "1,0.25,0,-3.75,1.25,2,-1,0.25");
    }
}
