//! The world and its step.
//!
//! How a step works:
//! 1. the robot's action (a holonomic velocity) is checked for finiteness;
//! 2. every human chooses its next velocity from the *current* state (simultaneous update,
//!    as RVO2's `doStep`): ORCA humans via [`OrcaSolver`], SFM humans via [`social_force`];
//!    non-finite human velocities are quarantined (set to zero, reported);
//! 3. the swept-segment check finds the smallest robot–human surface distance during the step;
//! 4. everyone moves by velocity·Δt; time advances;
//! 5. collision, goal, timeout and discomfort are decided and the reward computed.

use super::agent::{AgentId, AgentState, Human, HumanPolicyKind, ObservableState};
use super::events::StepEvent;
use super::orca::{preferred_velocity, OrcaSolver};
use super::preset::SimConfig;
use super::reward::{is_collision, step_reward};
use super::social_force;
use super::SimError;
use crate::geometry::{heading_of, swept_min_distance, Vec2};
use serde::{Deserialize, Serialize};

/// The simulated world: the robot, the humans and the clock. Owns all state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct World {
    /// The robot's full state, world frame.
    pub robot: AgentState,
    /// The humans.
    pub humans: Vec<Human>,
    /// Simulated time since the start of the episode, s.
    pub time: f64,
    /// Distance the robot has travelled, m.
    pub path_length: f64,
}

/// What one step produced.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepResult {
    /// Reward of the step (eq. 5 for `paper`).
    pub reward: f64,
    /// What happened.
    pub event: StepEvent,
    /// Smallest robot–human surface distance during the step, m (∞ with no humans).
    pub min_distance: f64,
    /// Humans whose policy produced a non-finite velocity this step (they were stopped).
    pub quarantined: usize,
}

impl World {
    /// A world at time zero.
    pub fn new(robot: AgentState, humans: Vec<Human>) -> Self {
        World {
            robot,
            humans,
            time: 0.0,
            path_length: 0.0,
        }
    }

    /// The humans as the robot observes them.
    pub fn observed_humans(&self) -> Vec<ObservableState> {
        self.humans.iter().map(|h| h.state.observable()).collect()
    }
}

/// Steps a [`World`]; holds only scratch buffers, so keep one per thread.
#[derive(Debug, Default, Clone)]
pub struct Simulator {
    orca: OrcaSolver,
    others: Vec<ObservableState>,
    next_velocities: Vec<Vec2>,
}

impl Simulator {
    /// A simulator with empty scratch buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Advances `world` by one Δt with the robot moving at `action` (m/s, world frame).
    ///
    /// ```
    /// use camrl::sim::{scenario, Simulator, SimConfig, ScenarioKind, StepEvent};
    /// use camrl::geometry::vec2;
    /// let cfg = SimConfig::default();
    /// let mut world = scenario::generate(ScenarioKind::Circle, &cfg, 5, 1000);
    /// let mut sim = Simulator::new();
    /// let r = sim.step(&mut world, &cfg, vec2(0.0, 1.0)).unwrap();
    /// assert!((world.time - 0.25).abs() < 1e-12);
    /// assert!(matches!(r.event, StepEvent::Running { .. } | StepEvent::Collision { .. }));
    /// ```
    pub fn step(
        &mut self,
        world: &mut World,
        cfg: &SimConfig,
        action: Vec2,
    ) -> Result<StepResult, SimError> {
        if !(action.x.is_finite() && action.y.is_finite()) {
            return Err(SimError::NonFiniteAction {
                vx: action.x,
                vy: action.y,
            });
        }
        let dt = cfg.time_step;

        // 2. Humans choose from the current state.
        let quarantined = self.human_velocities(world, cfg);

        // 3. Swept check, 4. move.
        let robot_start = world.robot.position;
        let robot_end = robot_start + action * dt;
        let mut min_distance = f64::INFINITY;
        let mut closest = None;
        for (i, (h, v)) in world
            .humans
            .iter_mut()
            .zip(&self.next_velocities)
            .enumerate()
        {
            let start = h.state.position;
            let end = start + v * dt;
            let d = swept_min_distance(&robot_start, &robot_end, &start, &end)
                - h.state.radius
                - world.robot.radius;
            if d < min_distance {
                min_distance = d;
                closest = Some(AgentId(i));
            }
            h.state.position = end;
            h.state.velocity = *v;
            h.state.heading = heading_of(v, h.state.heading);
        }
        world.robot.position = robot_end;
        world.robot.velocity = action;
        world.robot.heading = heading_of(&action, world.robot.heading);
        world.path_length += action.norm() * dt;
        world.time += dt;

        // 5. Events and reward.
        let reached_goal = world.robot.goal_distance() < world.robot.radius;
        let timed_out = world.time >= cfg.time_limit - cfg.timeout_margin - 1e-9;
        let discomfort = min_distance < cfg.reward.discomfort_dist;
        let collision = is_collision(&cfg.reward, min_distance);
        let mut reward = step_reward(&cfg.reward, min_distance, reached_goal, dt);
        let event = if cfg.timeout_margin > 0.0 && timed_out {
            // CrowdNav checks the clock before anything else and pays nothing for it.
            reward = 0.0;
            StepEvent::Timeout
        } else if collision {
            // INVARIANT: a collision needs a finite distance, so at least one human.
            StepEvent::Collision {
                human: closest.unwrap_or(AgentId(0)),
            }
        } else if reached_goal {
            StepEvent::ReachedGoal
        } else if timed_out {
            StepEvent::Timeout
        } else {
            StepEvent::Running { discomfort }
        };
        Ok(StepResult {
            reward,
            event,
            min_distance,
            quarantined,
        })
    }

    /// The humans' exact states one step ahead, written into `out` (observation order); returns
    /// how many humans were quarantined. Humans choose their next velocity from the *current*
    /// state (step 2 of the module docs), so this does not depend on the robot's next action
    /// and [`Simulator::step`] will move them exactly there: what CrowdNav's `query_env`
    /// lookahead gives a policy during training. `world` is not changed.
    pub fn forecast_humans(
        &mut self,
        world: &World,
        cfg: &SimConfig,
        out: &mut Vec<ObservableState>,
    ) -> usize {
        let quarantined = self.human_velocities(world, cfg);
        out.clear();
        out.extend(
            world
                .humans
                .iter()
                .zip(&self.next_velocities)
                .map(|(h, v)| ObservableState {
                    position: h.state.position + v * cfg.time_step,
                    velocity: *v,
                    radius: h.state.radius,
                }),
        );
        quarantined
    }

    /// Fills `next_velocities`; returns how many humans were quarantined.
    fn human_velocities(&mut self, world: &World, cfg: &SimConfig) -> usize {
        self.next_velocities.clear();
        let mut quarantined = 0;
        for (i, h) in world.humans.iter().enumerate() {
            self.others.clear();
            self.others.extend(
                world
                    .humans
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, o)| o.state.observable()),
            );
            if cfg.robot_visible {
                self.others.push(world.robot.observable());
            }
            let v = match h.policy {
                HumanPolicyKind::Orca => {
                    let pref = preferred_velocity(&h.state);
                    self.orca.compute_velocity(
                        &h.state,
                        &self.others,
                        pref,
                        &cfg.orca,
                        cfg.time_step,
                    )
                }
                HumanPolicyKind::SocialForce => social_force::compute_velocity(
                    &h.state,
                    &self.others,
                    &cfg.social_force,
                    cfg.time_step,
                ),
            };
            if v.x.is_finite() && v.y.is_finite() {
                self.next_velocities.push(v);
            } else {
                log::warn!(
                    "human {i} ({:?}) produced a non-finite velocity; stopping it",
                    h.policy
                );
                quarantined += 1;
                self.next_velocities.push(Vec2::zeros());
            }
        }
        quarantined
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;
    use crate::sim::{Preset, SimConfig};

    use crate::testutil::agent_at_rest as agent;

    /// A Social Force human with a far goal straight through the robot moves at up to 1.3·v_pref.
    fn crossing_world(human_start: Vec2, human_goal: Vec2, v_pref: f64) -> World {
        let robot = agent(vec2(0.0, 0.0), vec2(0.0, 10.0), 1.0);
        let mut h = agent(human_start, human_goal, v_pref);
        h.velocity = (human_goal - human_start).normalize() * v_pref;
        World::new(
            robot,
            vec![Human {
                state: h,
                policy: HumanPolicyKind::SocialForce,
            }],
        )
    }

    #[test]
    fn swept_check_catches_a_pass_through_that_end_positions_miss() {
        let cfg = SimConfig::default();
        // A 3 m/s human crossing 0.5 m beside a stopped robot (sum of radii 0.6 m) starts 0.61 m
        // and ends 0.64 m from it: the end positions are clear, but it passed within 0.5 m.
        let mut world = crossing_world(vec2(-0.35, 0.5), vec2(20.0, 0.5), 3.0);
        let r = Simulator::new()
            .step(&mut world, &cfg, Vec2::zeros())
            .unwrap();
        let end_gap = (world.humans[0].state.position - world.robot.position).norm() - 0.6;
        assert!(
            end_gap > 0.0,
            "the end positions overlap ({end_gap}); the case no longer tests the sweep"
        );
        assert!(
            matches!(r.event, StepEvent::Collision { human: AgentId(0) }),
            "{:?}",
            r.event
        );
        assert_eq!(r.reward, -0.1);
        assert!(r.min_distance <= 0.0);
    }

    #[test]
    fn goal_discomfort_and_timeout_events() {
        let cfg = SimConfig::default();
        // Goal: robot 0.2 m from its goal moving onto it.
        let mut w = World::new(agent(vec2(0.0, 0.0), vec2(0.0, 0.2), 1.0), vec![]);
        let r = Simulator::new().step(&mut w, &cfg, vec2(0.0, 0.8)).unwrap();
        assert_eq!(r.event, StepEvent::ReachedGoal);
        assert_eq!(r.reward, 1.0);
        assert_eq!(r.min_distance, f64::INFINITY);
        // Discomfort: a static human 0.7 m away (surface gap 0.1 m).
        let human = Human {
            state: agent(vec2(0.7, 0.0), vec2(0.7, 0.0), 1.0),
            policy: HumanPolicyKind::SocialForce,
        };
        let mut w = World::new(agent(vec2(0.0, 0.0), vec2(0.0, 10.0), 1.0), vec![human]);
        let r = Simulator::new().step(&mut w, &cfg, Vec2::zeros()).unwrap();
        assert_eq!(r.event, StepEvent::Running { discomfort: true });
        assert!((r.reward - (-0.1 + 0.05)).abs() < 1e-9, "{}", r.reward);
        // Timeout: the step that reaches the limit.
        let mut w = World::new(agent(vec2(0.0, 0.0), vec2(0.0, 10.0), 1.0), vec![]);
        w.time = cfg.time_limit - cfg.time_step;
        let r = Simulator::new().step(&mut w, &cfg, Vec2::zeros()).unwrap();
        assert_eq!(r.event, StepEvent::Timeout);
        assert_eq!(r.event.outcome().map(|o| o.is_terminal()), Some(false));
    }

    #[test]
    fn crowdnav_times_out_one_second_early_and_first() {
        let cfg = SimConfig::preset(Preset::CrowdNav);
        let mut w = World::new(agent(vec2(0.0, 0.0), vec2(0.0, 0.2), 1.0), vec![]);
        w.time = cfg.time_limit - 1.0 - cfg.time_step;
        // Would reach the goal, but CrowdNav checks the clock first.
        let r = Simulator::new().step(&mut w, &cfg, vec2(0.0, 0.8)).unwrap();
        assert_eq!(r.event, StepEvent::Timeout);
        assert_eq!(r.reward, 0.0);
    }

    #[test]
    fn non_finite_action_is_an_error_and_moves_nothing() {
        let cfg = SimConfig::default();
        let mut w = World::new(agent(vec2(0.0, 0.0), vec2(0.0, 10.0), 1.0), vec![]);
        let before = w.clone();
        assert!(Simulator::new()
            .step(&mut w, &cfg, vec2(f64::NAN, 0.0))
            .is_err());
        assert_eq!(w, before);
    }

    #[test]
    fn same_seed_gives_a_byte_identical_episode_trace() {
        let cfg = SimConfig::default();
        let trace = || {
            let mut w =
                crate::sim::scenario::generate(crate::sim::ScenarioKind::Circle, &cfg, 10, 1000);
            let mut sim = Simulator::new();
            let mut out = Vec::new();
            for _ in 0..60 {
                let r = sim.step(&mut w, &cfg, vec2(0.0, 1.0)).unwrap();
                out.push(serde_json::to_string(&(&w, r)).unwrap());
            }
            out.join("\n")
        };
        assert_eq!(trace(), trace());
    }

    #[test]
    fn forecast_is_where_the_next_step_puts_the_humans_whatever_the_robot_does() {
        for visible in [false, true] {
            let cfg = SimConfig {
                robot_visible: visible,
                ..SimConfig::default()
            };
            let mut w =
                crate::sim::scenario::generate(crate::sim::ScenarioKind::Circle, &cfg, 10, 1003);
            let mut sim = Simulator::new();
            let mut forecast = Vec::new();
            for k in 0..40 {
                let before = w.clone();
                sim.forecast_humans(&w, &cfg, &mut forecast);
                assert_eq!(w, before, "forecast changed the world");
                // Two different robot actions: the humans end up in the same place.
                let mut other = w.clone();
                let turn = if k % 2 == 0 {
                    vec2(1.0, 0.0)
                } else {
                    vec2(-0.5, 0.5)
                };
                sim.step(&mut other, &cfg, turn).unwrap();
                sim.step(&mut w, &cfg, vec2(0.0, 1.0)).unwrap();
                for ((f, h), o) in forecast.iter().zip(&w.humans).zip(&other.humans) {
                    assert_eq!(*f, h.state.observable(), "step {k}, visible {visible}");
                    assert_eq!(h.state.position, o.state.position);
                }
            }
        }
    }
}
