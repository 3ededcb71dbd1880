//! The oracle: a reference planner that knows the humans' future, for the row "what any policy
//! could achieve here" in every table. Not a navigation method: a robot cannot know the future.
//!
//! Valid only when the robot is invisible (humans ignore it, so their motion is fixed by the
//! test case); [`Oracle::begin_episode`] refuses a visible robot, and [`Oracle::act`] refuses to
//! run without a plan (on a robot, in a bag replay, over DDS).
//!
//! How it plans ([`plan`]):
//! 1. the humans' future is simulated once, with the robot held still (it does not matter
//!    where: they do not see it), up to the time limit;
//! 2. a time-expanded A* over the same action set as the learned policies (16 headings × 5
//!    speeds + stop): a node is (step k, robot position); an edge is one action for Δt whose
//!    swept segment keeps clear of every human's swept segment (the simulator's own collision
//!    test, so a found plan replays collision-free); cost = steps, heuristic = remaining
//!    distance to the goal disc at v_pref (admissible), so the first plan found is the
//!    shortest in time on the search lattice;
//! 3. positions are merged per step on a grid of `resolution` m (the lattice), and the search
//!    gives up after `max_expansions` nodes: then no plan is reported and the oracle drives
//!    straight at the goal (the episode's outcome says what that gives);
//! 4. with `limits` (a base's speed and acceleration limits, as the node applies them), a node
//!    also carries the robot's velocity: an action's velocity is first passed through
//!    [`limit_velocity`] from the node's, so the plan is one the base as deployed drives
//!    exactly, and the heuristic counts the steps to speed up. Nodes are still merged per
//!    position cell (the first to arrive keeps its velocity): not complete, but keyed on the
//!    velocity too the search expands ~81× the nodes and found 1 of 20 training crossings in
//!    100 000 expansions; merged it finds 20 of 20, 0.7 % longer than without limits, at
//!    ≈ 2.5× the search time.

use super::actions::{ActionSpace, ActionSpaceConfig};
use super::lookahead::VelocityLimits;
use crate::geometry::{limit_velocity, swept_min_distance, Vec2};
use crate::sim::{Observation, PolicyError, RewardKind, RobotPolicy, SimConfig, Simulator, World};
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashSet};

/// Parameters of the oracle.
#[derive(Clone, Debug, PartialEq)]
pub struct OracleConfig {
    /// Actions (default: the learned policies' 81).
    pub actions: ActionSpaceConfig,
    /// Grid on which positions of one step are merged, m (default: `0.02`).
    pub resolution: f64,
    /// Extra clearance kept from every human's surface, m (default: `0`: contact only).
    pub clearance: f64,
    /// Growth of that clearance with the plan's time ahead, m per s (default: `0`): the
    /// clearance of a step ending `t` s after the plan starts is `clearance + growth · t`, up
    /// to `max_clearance`. A crossing kept this way is one a robot that sees only the present
    /// can afford: close where the future is near, wide where it is not yet known.
    pub clearance_growth: f64,
    /// Ceiling of the growing clearance, m (default: `∞`; no effect without growth).
    pub max_clearance: f64,
    /// Node budget of one search (default: `400000`).
    pub max_expansions: usize,
    /// The base's speed and acceleration limits the plan must keep (default: none: velocity
    /// changes are instantaneous, as in the paper's simulator).
    pub limits: Option<VelocityLimits>,
}

impl Default for OracleConfig {
    fn default() -> Self {
        OracleConfig {
            actions: ActionSpaceConfig::default(),
            resolution: 0.02,
            clearance: 0.0,
            clearance_growth: 0.0,
            max_clearance: f64::INFINITY,
            max_expansions: 400_000,
            limits: None,
        }
    }
}

/// What one search found.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// World-frame velocity of each step, in order; empty when no plan was found.
    pub velocities: Vec<Vec2>,
    /// Whether a collision-free plan to the goal within the time limit was found.
    pub found: bool,
    /// Nodes expanded.
    pub expansions: usize,
}

impl Plan {
    /// Time to the goal of a found plan, s.
    pub fn duration(&self, time_step: f64) -> Option<f64> {
        self.found
            .then_some(self.velocities.len() as f64 * time_step)
    }
}

/// The human positions of each future step: `positions[k][i]`, with radii.
#[derive(Clone, Debug)]
struct Future {
    positions: Vec<Vec<Vec2>>,
    radii: Vec<f64>,
}

impl Future {
    /// Steps `world`'s humans (robot held still) `steps` times.
    fn simulate(world: &World, cfg: &SimConfig, steps: usize) -> Result<Future, PolicyError> {
        let mut w = world.clone();
        w.robot.velocity = Vec2::zeros();
        let mut sim = Simulator::new();
        let mut positions = Vec::with_capacity(steps + 1);
        positions.push(w.humans.iter().map(|h| h.state.position).collect());
        for _ in 0..steps {
            sim.step(&mut w, cfg, Vec2::zeros())
                .map_err(|e| PolicyError::Backend(format!("oracle: simulating the crowd: {e}")))?;
            positions.push(w.humans.iter().map(|h| h.state.position).collect());
        }
        Ok(Future {
            positions,
            radii: world.humans.iter().map(|h| h.state.radius).collect(),
        })
    }
}

/// Whether the episode has timed out after `steps` steps (the simulator's own test).
fn timed_out(cfg: &SimConfig, steps: usize) -> bool {
    let mut t = 0.0;
    for _ in 0..steps {
        t += cfg.time_step;
    }
    t >= cfg.time_limit - cfg.timeout_margin - 1e-9
}

/// The last step at which reaching the goal still counts as a success.
fn last_step(cfg: &SimConfig) -> usize {
    // The simulator decides a step's outcome after it: with a margin the clock comes first,
    // without one the goal beats the clock at the step that reaches the limit.
    let counts = |j: usize| {
        let clock_first = cfg.timeout_margin > 0.0 && timed_out(cfg, j);
        !timed_out(cfg, j - 1) && !clock_first
    };
    let mut j = 1;
    while counts(j) && j < 1_000_000 {
        j += 1;
    }
    j - 1
}

#[derive(Clone, Copy, Debug)]
struct Node {
    f: f64,
    /// Distance left to the goal, m: among equal f the node nearer the goal goes first, so
    /// that plans of equal time prefer the direct way.
    left: f64,
    step: usize,
    id: usize,
}

impl PartialEq for Node {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Node {
    /// A max-heap pops the smallest f first; among equal f the one nearer the goal, then
    /// the deeper, then the older.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .f
            .total_cmp(&self.f)
            .then(other.left.total_cmp(&self.left))
            .then(self.step.cmp(&other.step))
            .then(other.id.cmp(&self.id))
    }
}

/// Plans a shortest-time collision-free crossing of `world` (see the module docs), from its
/// current time: a world part-way through an episode gets the rest of the time limit.
pub fn plan(world: &World, cfg: &SimConfig, config: &OracleConfig) -> Result<Plan, PolicyError> {
    if cfg.robot_visible {
        return Err(PolicyError::Backend(
            "the oracle needs an invisible robot (humans that react to it have no fixed future)"
                .into(),
        ));
    }
    if !(config.resolution.is_finite() && config.resolution > 0.0) {
        return Err(PolicyError::Backend(format!(
            "oracle: resolution {} must be > 0",
            config.resolution
        )));
    }
    if !(config.clearance >= 0.0
        && config.clearance_growth >= 0.0
        && config.clearance_growth.is_finite()
        && config.max_clearance >= config.clearance)
    {
        return Err(PolicyError::Backend(format!(
            "oracle: clearance {} m, growth {} m/s, ceiling {} m: want 0 ≤ clearance ≤ ceiling, \
             finite growth ≥ 0",
            config.clearance, config.clearance_growth, config.max_clearance
        )));
    }
    if let Some(l) = &config.limits {
        l.validate()
            .map_err(|e| PolicyError::Backend(format!("oracle: {e}")))?;
    }
    let space =
        ActionSpace::new(&config.actions).map_err(|e| PolicyError::Backend(e.to_string()))?;
    let robot = &world.robot;
    let mut velocities = Vec::new();
    space.velocities_into(robot.v_pref, &mut velocities);
    let dt = cfg.time_step;
    // A world part-way through its episode has that many steps fewer left on the clock.
    let elapsed = (world.time / dt).round().max(0.0) as usize;
    let horizon = last_step(cfg).saturating_sub(elapsed);
    let future = Future::simulate(world, cfg, horizon)?;
    // The base's limits as (speed cap, largest velocity change a step).
    let dv = config.limits.map(|l| (l.max_speed, l.max_accel * dt));
    let top = dv.map_or(robot.v_pref, |(max_speed, _)| max_speed.min(robot.v_pref));
    // Steps still needed from `p` at velocity `v`, at least one (the goal is tested after a
    // step): admissible, since a step covers at most the speed it ends with × Δt, and on a
    // limited base that speed grows by at most max_dv a step.
    let heuristic = |p: &Vec2, v: &Vec2| {
        let d = (robot.goal - p).norm() - robot.radius;
        if d <= 0.0 || top <= 0.0 {
            return 0.0;
        }
        let mut steps = 0.0;
        let mut left = d;
        if let Some((_, max_dv)) = dv {
            let mut speed = v.norm().min(top);
            while speed < top && left > 1e-9 {
                speed = (speed + max_dv).min(top);
                left -= speed * dt;
                steps += 1.0;
            }
        }
        if left > 1e-9 {
            steps += (left / (top * dt) - 1e-9).ceil();
        }
        f64::max(steps, 1.0)
    };
    // The clearance of the step that ends at plan step `k`.
    let clearance_at = |k: usize| {
        let grown = config.clearance + config.clearance_growth * k as f64 * dt;
        grown.min(config.max_clearance)
    };
    let touching = |d: f64, clearance: f64| match cfg.reward.kind {
        RewardKind::Paper => d <= clearance,
        RewardKind::CrowdNav => d < clearance,
    };
    // The velocity an action gives from a node's: the action's own, or, on a limited base,
    // the node's changed toward it within the limits.
    let reachable = |from: &Vec2, a: &Vec2| match dv {
        None => *a,
        Some((max_speed, max_dv)) => limit_velocity(*a, *from, max_speed, max_dv),
    };
    // Node store: position, velocity it arrived with, parent.
    let mut pos: Vec<Vec2> = vec![robot.position];
    let mut vel: Vec<Vec2> = vec![robot.velocity];
    let mut parent: Vec<usize> = vec![usize::MAX];
    let mut seen: HashSet<(usize, i64, i64)> = HashSet::new();
    let cell = |p: &Vec2| {
        (
            (p.x / config.resolution).round() as i64,
            (p.y / config.resolution).round() as i64,
        )
    };
    let mut open = BinaryHeap::new();
    open.push(Node {
        f: heuristic(&robot.position, &robot.velocity),
        left: (robot.goal - robot.position).norm(),
        step: 0,
        id: 0,
    });
    let mut expansions = 0;
    let mut successors: Vec<Vec2> = Vec::with_capacity(velocities.len());
    while let Some(node) = open.pop() {
        if expansions >= config.max_expansions {
            break;
        }
        expansions += 1;
        let k = node.step;
        if k >= horizon {
            continue;
        }
        let p = pos[node.id];
        let from = vel[node.id];
        successors.clear();
        successors.extend(velocities.iter().map(|a| reachable(&from, a)));
        let (now, next) = (&future.positions[k], &future.positions[k + 1]);
        let clearance = clearance_at(k + 1);
        let clear = |q: &Vec2| {
            now.iter()
                .zip(next)
                .zip(&future.radii)
                .all(|((h0, h1), r)| {
                    !touching(
                        swept_min_distance(&p, q, h0, h1) - r - robot.radius,
                        clearance,
                    )
                })
        };
        // A goal reached from here: the action that ends nearest the goal's centre.
        let arrival = successors
            .iter()
            .map(|v| (*v, p + v * dt))
            .filter(|(_, q)| (robot.goal - q).norm() < robot.radius && clear(q))
            .min_by(|x, y| {
                (robot.goal - x.1)
                    .norm()
                    .total_cmp(&(robot.goal - y.1).norm())
            });
        if let Some((v, _)) = arrival {
            let mut steps = vec![v];
            let mut at = node.id;
            while at != 0 {
                steps.push(vel[at]);
                at = parent[at];
            }
            steps.reverse();
            return Ok(Plan {
                velocities: steps,
                found: true,
                expansions,
            });
        }
        for v in &successors {
            let q = p + v * dt;
            if !clear(&q) {
                continue;
            }
            let (cx, cy) = cell(&q);
            if !seen.insert((k + 1, cx, cy)) {
                continue;
            }
            let h = heuristic(&q, v);
            if k + 1 + h as usize > horizon {
                continue;
            }
            let id = pos.len();
            pos.push(q);
            vel.push(*v);
            parent.push(node.id);
            open.push(Node {
                f: (k + 1) as f64 + h,
                left: (robot.goal - q).norm(),
                step: k + 1,
                id,
            });
        }
    }
    Ok(Plan {
        velocities: Vec::new(),
        found: false,
        expansions,
    })
}

/// The oracle as a [`RobotPolicy`]: plans at [`RobotPolicy::begin_episode`], then replays.
#[derive(Debug)]
pub struct Oracle {
    config: OracleConfig,
    plan: Option<Plan>,
    step: usize,
}

impl Oracle {
    /// An oracle with these parameters.
    pub fn new(config: OracleConfig) -> Self {
        Oracle {
            config,
            plan: None,
            step: 0,
        }
    }

    /// The plan of the current episode.
    pub fn plan(&self) -> Option<&Plan> {
        self.plan.as_ref()
    }
}

impl RobotPolicy for Oracle {
    fn name(&self) -> String {
        "oracle".into()
    }

    fn reset(&mut self) {
        self.plan = None;
        self.step = 0;
    }

    fn begin_episode(&mut self, world: &World, cfg: &SimConfig) -> Result<(), PolicyError> {
        let p = plan(world, cfg, &self.config)?;
        if !p.found {
            log::debug!(
                "oracle: no collision-free crossing found ({} nodes expanded)",
                p.expansions
            );
        }
        self.plan = Some(p);
        self.step = 0;
        Ok(())
    }

    fn act(&mut self, obs: &Observation<'_>) -> Result<Vec2, PolicyError> {
        let plan = self.plan.as_ref().ok_or_else(|| {
            PolicyError::Backend(
                "the oracle plans through the simulator's future; it cannot drive without one \
                 (not on a robot, a bag or DDS)"
                    .into(),
            )
        })?;
        let v = if plan.found {
            plan.velocities
                .get(self.step)
                .copied()
                .unwrap_or_else(Vec2::zeros)
        } else {
            let to_goal = obs.robot.goal - obs.robot.position;
            let d = to_goal.norm();
            if d > 1e-9 {
                to_goal * (obs.robot.v_pref.min(d / obs.time_step) / d)
            } else {
                Vec2::zeros()
            }
        };
        self.step += 1;
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{run_episode, scenario, Outcome, Preset, ScenarioKind};

    #[test]
    fn an_empty_crowd_gets_the_straight_line() {
        let cfg = SimConfig::preset(Preset::Paper);
        let mut world = scenario::generate(ScenarioKind::Circle, &cfg, 0, 1000);
        let mut oracle = Oracle::new(OracleConfig::default());
        let (rec, _) = run_episode(&mut world, &cfg, &mut oracle, 0, 1000, false).unwrap();
        assert_eq!(rec.outcome, Outcome::Success);
        // 16 m to a 0.3 m goal disc at 1 m/s: 15.75 s, straight.
        assert!((rec.time - 15.75).abs() < 1e-9, "{}", rec.time);
        assert!(
            (rec.path_length - 15.75).abs() < 1e-6,
            "{}",
            rec.path_length
        );
        let plan = oracle.plan().unwrap();
        let off: Vec<_> = plan
            .velocities
            .iter()
            .filter(|v| (*v - Vec2::new(0.0, 1.0)).norm() > 1e-9)
            .collect();
        assert!(
            off.is_empty(),
            "{} of {}: {off:?}",
            off.len(),
            plan.velocities.len()
        );
    }

    #[test]
    fn its_successes_replay_collision_free_and_are_never_slower_than_straight() {
        let cfg = SimConfig::preset(Preset::Paper);
        let mut found = 0;
        for (i, kind) in [ScenarioKind::Circle, ScenarioKind::Square]
            .iter()
            .cycle()
            .take(12)
            .enumerate()
        {
            let seed = 1000 + i as u64;
            let mut world = scenario::generate(*kind, &cfg, 10, seed);
            let mut oracle = Oracle::new(OracleConfig::default());
            let (rec, _) = run_episode(&mut world, &cfg, &mut oracle, i, seed, false).unwrap();
            let plan = oracle.plan().unwrap().clone();
            if plan.found {
                found += 1;
                // The simulator, not the planner, judges the plan: it must succeed, in the time
                // the plan says, with no contact.
                assert_eq!(rec.outcome, Outcome::Success, "case {i}");
                assert!((rec.time - plan.duration(cfg.time_step).unwrap()).abs() < 1e-9);
                assert!(rec.min_separation > 0.0);
                assert!(rec.time >= 15.75 - 1e-9);
            }
        }
        assert!(found >= 10, "the oracle found only {found} of 12 crossings");
    }

    #[test]
    fn the_last_step_follows_the_simulators_clock() {
        // paper: goal beats the clock at t = 30 s (step 120); crowdnav: timeout at t ≥ 24 s.
        assert_eq!(last_step(&SimConfig::preset(Preset::Paper)), 120);
        assert_eq!(last_step(&SimConfig::preset(Preset::CrowdNav)), 95);
    }

    #[test]
    fn a_visible_robot_or_no_plan_is_refused() {
        let cfg = SimConfig {
            robot_visible: true,
            ..SimConfig::preset(Preset::Paper)
        };
        let mut world = scenario::generate(ScenarioKind::Circle, &cfg, 5, 1000);
        let mut oracle = Oracle::new(OracleConfig::default());
        let e = run_episode(&mut world, &cfg, &mut oracle, 0, 1000, false).unwrap_err();
        assert!(e.to_string().contains("invisible"), "{e}");
        let robot = world.robot;
        let obs = Observation {
            robot: &robot,
            humans: &[],
            time: 0.0,
            time_step: 0.25,
            next_humans: None,
            human_ids: None,
        };
        let mut fresh = Oracle::new(OracleConfig::default());
        assert!(fresh.act(&obs).is_err());
    }

    #[test]
    fn a_wall_of_humans_is_waited_out_not_driven_through() {
        // Five humans abreast crossing the robot's path from left to right at 1 m/s, 3 m ahead:
        // straight at full speed meets them; the oracle must wait or swerve, and still succeed.
        use crate::sim::{AgentState, Human, HumanPolicyKind};
        let cfg = SimConfig::preset(Preset::Paper);
        let robot = crate::testutil::agent((0.0, -4.0), (0.0, 0.0), (0.0, 4.0));
        let humans = (0..5)
            .map(|i| Human {
                state: AgentState {
                    position: Vec2::new(-6.0, -1.0 + 0.7 * i as f64),
                    velocity: Vec2::new(1.0, 0.0),
                    radius: 0.3,
                    goal: Vec2::new(30.0, -1.0 + 0.7 * i as f64),
                    v_pref: 1.0,
                    heading: 0.0,
                },
                policy: HumanPolicyKind::Orca,
            })
            .collect();
        let mut world = World::new(robot, humans);
        let mut oracle = Oracle::new(OracleConfig::default());
        let (rec, _) = run_episode(&mut world, &cfg, &mut oracle, 0, 0, false).unwrap();
        assert_eq!(rec.outcome, Outcome::Success);
        assert!(
            rec.time > 7.75,
            "it cannot have gone straight: {}",
            rec.time
        );
    }

    #[test]
    fn a_growing_clearance_is_kept_step_by_step_and_costs_time_not_success() {
        let cfg = SimConfig::preset(Preset::Paper);
        let fixed = OracleConfig {
            clearance: 0.2,
            resolution: 0.05,
            max_expansions: 100_000,
            ..OracleConfig::default()
        };
        let growing = OracleConfig {
            clearance_growth: 0.15,
            max_clearance: 0.5,
            ..fixed.clone()
        };
        // The least slack of a plan against the growing rule (< 0: it passes closer).
        let slack = |world: &World, velocities: &[Vec2]| {
            let future = Future::simulate(world, &cfg, velocities.len()).unwrap();
            let mut p = world.robot.position;
            let mut least = f64::INFINITY;
            for (k, v) in velocities.iter().enumerate() {
                let q = p + v * cfg.time_step;
                let want = (0.2 + 0.15 * (k + 1) as f64 * cfg.time_step).min(0.5);
                for (i, r) in future.radii.iter().enumerate() {
                    let (h0, h1) = (future.positions[k][i], future.positions[k + 1][i]);
                    let d = swept_min_distance(&p, &q, &h0, &h1) - r - world.robot.radius;
                    least = least.min(d - want);
                }
                p = q;
            }
            least
        };
        let (mut compared, mut closer) = (0, 0);
        for seed in 1000..1006 {
            let world = scenario::generate(ScenarioKind::Circle, &cfg, 10, seed);
            let (a, b) = (
                plan(&world, &cfg, &fixed).unwrap(),
                plan(&world, &cfg, &growing).unwrap(),
            );
            if !(a.found && b.found) {
                continue;
            }
            compared += 1;
            // The shortest plan under the stricter rule cannot be shorter.
            assert!(b.velocities.len() >= a.velocities.len(), "seed {seed}");
            let s = slack(&world, &b.velocities);
            assert!(
                s > -1e-9,
                "seed {seed}: the plan passes {s:.3} m inside the rule"
            );
            if slack(&world, &a.velocities) < 0.0 {
                closer += 1;
            }
        }
        assert!(
            closer >= 1,
            "no fixed-clearance plan broke the growing rule: no test"
        );
        assert!(
            compared >= 4,
            "only {compared} of 6 crossings planned both ways"
        );
        let bad = OracleConfig {
            max_clearance: 0.1,
            ..growing
        };
        let world = scenario::generate(ScenarioKind::Circle, &cfg, 10, 1000);
        assert!(
            plan(&world, &cfg, &bad).is_err(),
            "a ceiling below the clearance"
        );
    }

    #[test]
    fn a_limited_plan_keeps_the_limits_and_replays_exactly_through_them() {
        use crate::policy::Limited;
        let cfg = SimConfig::preset(Preset::Paper);
        let limits = VelocityLimits {
            max_speed: 0.9,
            max_accel: 2.0,
        };
        let config = OracleConfig {
            limits: Some(limits),
            resolution: 0.05,
            max_expansions: 100_000,
            ..OracleConfig::default()
        };
        // Empty crowd, 15.7 m to the goal disc: at best 0.5 m/s, then 0.9 m/s (two steps to
        // the cap): 0.125 + 0.225·n ≥ 15.7 → 1 + 70 steps, straight ahead.
        let mut world = scenario::generate(ScenarioKind::Circle, &cfg, 0, 1000);
        let p = plan(&world, &cfg, &config).unwrap();
        assert!(p.found);
        assert_eq!(p.velocities.len(), 71);
        assert!(
            p.velocities.iter().all(|v| v.x.abs() < 1e-9 && v.y > 0.0),
            "{p:?}"
        );
        let mut found = 0;
        for i in 0..6 {
            let seed = 1000 + i as u64;
            world = scenario::generate(ScenarioKind::Circle, &cfg, 10, seed);
            let mut oracle = Limited::new(Box::new(Oracle::new(config.clone())), limits).unwrap();
            let (rec, _) = run_episode(&mut world, &cfg, &mut oracle, i, seed, false).unwrap();
            let p = plan(
                &scenario::generate(ScenarioKind::Circle, &cfg, 10, seed),
                &cfg,
                &config,
            )
            .unwrap();
            if !p.found {
                continue;
            }
            found += 1;
            let mut previous = Vec2::zeros();
            for v in &p.velocities {
                assert!(v.norm() <= limits.max_speed + 1e-9, "{v:?}");
                assert!((v - previous).norm() <= limits.max_accel * cfg.time_step + 1e-9);
                previous = *v;
            }
            // Through the navigator's own limiter the plan is unchanged: it succeeds in its
            // time, clear of every human.
            assert_eq!(rec.outcome, Outcome::Success, "case {i}");
            assert!((rec.time - p.duration(cfg.time_step).unwrap()).abs() < 1e-9);
            assert!(rec.min_separation > 0.0);
        }
        assert!(
            found >= 5,
            "the limited oracle found only {found} of 6 crossings"
        );
    }
}
