//! Scenario generators: circle and square crossing, deterministic from a case seed.
//!
//! This module owns where the robot and the humans start, where they go, their preferred
//! speeds and their policies. It does not step anything ([`super::world`] does).
//!
//! Both presets use CrowdNav's procedure (github.com/vita-epfl/CrowdNav, commit 20d6780,
//! `crowd_sim/envs/crowd_sim.py`) on a numpy-compatible MT19937 ([`super::crowdnav_rng`]), so
//! that with the `crowdnav` preset case *i* is CrowdNav's case *i*, bit for bit
//! (`scripts/gen_crowdnav_cases.py` writes the reference cases under
//! `tests/data/crowdnav_cases/`; the tests below compare against them).
//!
//! Draw order of one case (`np.random.seed(seed)` first, then humans one at a time):
//! 1. the robot is placed at (0, −R) with goal (0, +R), R = `circle_radius`, in *both*
//!    scenarios (no draw);
//! 2. for human *i*, its preferred speed: `Uniform { min, max }` draws `uniform(min, max)`
//!    (CrowdNav's `sample_random_attributes` slot, before the position); `Fixed` draws nothing;
//! 3. circle crossing, repeated until accepted: `angle = random()·2π`,
//!    `noise_x = (random() − 0.5)·v_pref`, `noise_y = (random() − 0.5)·v_pref`,
//!    `p = R·(cos angle, sin angle) + noise`; accepted when `p` is at least
//!    `r_h + r_other + discomfort_dist` from the start **and** the goal of every earlier agent
//!    (the robot first); goal = −p exactly;
//! 4. square crossing: one side draw `sign = −1 if random() > 0.5 else +1`; then repeated until
//!    clear of every earlier agent's *start*: `px = random()·W/2·sign`,
//!    `py = (random() − 0.5)·W`; then repeated until clear of every earlier agent's *goal*:
//!    `gx = random()·W/2·(−sign)`, `gy = (random() − 0.5)·W`, W = `square_width`;
//! 5. the human starts at rest, heading toward its goal, radius `human_radius`, policy from
//!    `human_mix` (alternating: even index ORCA, odd Social Force).
//!
//! `discomfort_dist` is `cfg.reward.discomfort_dist` (0.2 m in both presets).

use super::agent::{AgentState, Human, HumanPolicyKind};
use super::crowdnav_rng::NumpyRandom;
use super::preset::{HumanMix, ScenarioKind, SimConfig, SpeedDistribution};
use super::world::World;
use crate::geometry::Vec2;

/// Draws per rejection loop before the last draw is accepted as it is, so that an impossible
/// configuration (too many humans for the circle) still terminates. CrowdNav loops forever;
/// its presets never come near this (a crowdnav case needs a handful of draws).
const MAX_ATTEMPTS: usize = 10_000;

/// Which fixed set of cases a seed belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The 500 (up to 1000) test cases, seeds 1000 + i.
    Test,
    /// Validation cases, seeds i.
    Val,
    /// Training episodes, seeds 2000 + i.
    Train,
}

/// The scenario seed of case `i` of a phase (CrowdNav's scheme: validation 0.., test
/// 1000.., train 2000..).
pub fn case_seed(phase: Phase, i: usize) -> u64 {
    match phase {
        Phase::Val => i as u64,
        Phase::Test => 1000 + i as u64,
        Phase::Train => 2000 + i as u64,
    }
}

/// What the rejection test needs of an agent already placed.
#[derive(Clone, Copy, Debug)]
struct Placed {
    position: Vec2,
    goal: Vec2,
    radius: f64,
}

/// Generates the world of one case: the robot at (0, −R) heading for (0, +R) and `n_humans`
/// humans, drawn in the order described in the module docs. The same `(kind, cfg, n_humans,
/// seed)` always gives the same world; seeds are used modulo 2³² (numpy's range).
///
/// ```
/// use camrl::sim::{scenario, ScenarioKind, SimConfig, Preset};
/// let cfg = SimConfig::preset(Preset::CrowdNav);
/// let world = scenario::generate(ScenarioKind::Circle, &cfg, 5, scenario::case_seed(scenario::Phase::Test, 0));
/// assert_eq!(world.humans.len(), 5);
/// assert_eq!(world.robot.position.y, -4.0);
/// ```
pub fn generate(kind: ScenarioKind, cfg: &SimConfig, n_humans: usize, seed: u64) -> World {
    let r = cfg.circle_radius;
    let robot = AgentState {
        position: Vec2::new(0.0, -r),
        velocity: Vec2::zeros(),
        radius: cfg.robot_radius,
        goal: Vec2::new(0.0, r),
        v_pref: cfg.robot_v_pref,
        heading: std::f64::consts::FRAC_PI_2,
    };
    let mut rng = NumpyRandom::seed(seed);
    // NOTE: the robot must come first: CrowdNav checks `[self.robot] + self.humans`.
    let mut placed = Vec::with_capacity(n_humans + 1);
    placed.push(Placed {
        position: robot.position,
        goal: robot.goal,
        radius: robot.radius,
    });
    let mut humans = Vec::with_capacity(n_humans);
    for i in 0..n_humans {
        let v_pref = match cfg.human_v_pref {
            SpeedDistribution::Fixed(v) => v,
            SpeedDistribution::Uniform { min, max } => rng.uniform(min, max),
        };
        let (position, goal) = match kind {
            ScenarioKind::Circle => circle_human(&mut rng, cfg, v_pref, &placed),
            ScenarioKind::Square => square_human(&mut rng, cfg, &placed),
        };
        placed.push(Placed {
            position,
            goal,
            radius: cfg.human_radius,
        });
        let to_goal = goal - position;
        humans.push(Human {
            state: AgentState {
                position,
                velocity: Vec2::zeros(),
                radius: cfg.human_radius,
                goal,
                v_pref,
                heading: to_goal.y.atan2(to_goal.x),
            },
            policy: policy_of(cfg.human_mix, i),
        });
    }
    World::new(robot, humans)
}

/// The policy of human `index` under a mix.
fn policy_of(mix: HumanMix, index: usize) -> HumanPolicyKind {
    match mix {
        HumanMix::AllOrca => HumanPolicyKind::Orca,
        HumanMix::AllSocialForce => HumanPolicyKind::SocialForce,
        HumanMix::Alternating if index.is_multiple_of(2) => HumanPolicyKind::Orca,
        HumanMix::Alternating => HumanPolicyKind::SocialForce,
    }
}

/// Whether `p` is closer than `r + r_other + discomfort` to any placed agent's point.
fn too_close(
    p: Vec2,
    radius: f64,
    discomfort: f64,
    placed: &[Placed],
    point: impl Fn(&Placed) -> Vec2,
) -> bool {
    placed
        .iter()
        .any(|a| (p - point(a)).norm() < radius + a.radius + discomfort)
}

/// CrowdNav's `generate_circle_crossing_human`: start on the circle plus noise scaled by
/// v_pref, clear of every placed start and goal; goal antipodal.
fn circle_human(
    rng: &mut NumpyRandom,
    cfg: &SimConfig,
    v_pref: f64,
    placed: &[Placed],
) -> (Vec2, Vec2) {
    let (radius, discomfort) = (cfg.human_radius, cfg.reward.discomfort_dist);
    let mut p = Vec2::zeros();
    for attempt in 0.. {
        let angle = rng.random() * std::f64::consts::PI * 2.0;
        let noise_x = (rng.random() - 0.5) * v_pref;
        let noise_y = (rng.random() - 0.5) * v_pref;
        p = Vec2::new(
            cfg.circle_radius * angle.cos() + noise_x,
            cfg.circle_radius * angle.sin() + noise_y,
        );
        let collide = placed.iter().any(|a| {
            let min_dist = radius + a.radius + discomfort;
            (p - a.position).norm() < min_dist || (p - a.goal).norm() < min_dist
        });
        if !collide {
            break;
        }
        if attempt + 1 >= MAX_ATTEMPTS {
            log::warn!(
                "circle crossing: no free start after {MAX_ATTEMPTS} draws; accepting an overlap"
            );
            break;
        }
    }
    (p, -p)
}

/// CrowdNav's `generate_square_crossing_human`: a side, a start clear of placed starts, a goal
/// on the other side clear of placed goals.
fn square_human(rng: &mut NumpyRandom, cfg: &SimConfig, placed: &[Placed]) -> (Vec2, Vec2) {
    let (radius, discomfort, width) = (
        cfg.human_radius,
        cfg.reward.discomfort_dist,
        cfg.square_width,
    );
    let sign = if rng.random() > 0.5 { -1.0 } else { 1.0 };
    let mut draw_clear = |side: f64, point: fn(&Placed) -> Vec2, what: &str| {
        let mut q = Vec2::zeros();
        for attempt in 0.. {
            let x = rng.random() * width * 0.5 * side;
            let y = (rng.random() - 0.5) * width;
            q = Vec2::new(x, y);
            if !too_close(q, radius, discomfort, placed, point) {
                break;
            }
            if attempt + 1 >= MAX_ATTEMPTS {
                log::warn!("square crossing: no free {what} after {MAX_ATTEMPTS} draws; accepting an overlap");
                break;
            }
        }
        q
    };
    // NOTE: the start loop must finish before the goal loop draws (CrowdNav's order).
    let start = draw_clear(sign, |a| a.position, "start");
    let goal = draw_clear(-sign, |a| a.goal, "goal");
    (start, goal)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::preset::Preset;
    use serde_json::Value;

    const CASES: [(&str, &str); 8] = [
        (
            "crowdnav_circle_5",
            include_str!("../../tests/data/crowdnav_cases/crowdnav_circle_5.json"),
        ),
        (
            "crowdnav_circle_10",
            include_str!("../../tests/data/crowdnav_cases/crowdnav_circle_10.json"),
        ),
        (
            "crowdnav_square_5",
            include_str!("../../tests/data/crowdnav_cases/crowdnav_square_5.json"),
        ),
        (
            "crowdnav_square_10",
            include_str!("../../tests/data/crowdnav_cases/crowdnav_square_10.json"),
        ),
        (
            "paper_circle_5",
            include_str!("../../tests/data/crowdnav_cases/paper_circle_5.json"),
        ),
        (
            "paper_circle_10",
            include_str!("../../tests/data/crowdnav_cases/paper_circle_10.json"),
        ),
        (
            "paper_square_5",
            include_str!("../../tests/data/crowdnav_cases/paper_square_5.json"),
        ),
        (
            "paper_square_10",
            include_str!("../../tests/data/crowdnav_cases/paper_square_10.json"),
        ),
    ];

    fn num(v: &Value, key: &str) -> f64 {
        v[key]
            .as_f64()
            .unwrap_or_else(|| panic!("missing number `{key}` in {v}"))
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12
    }

    /// Every case written by `scripts/gen_crowdnav_cases.py` (numpy + CrowdNav's code) is ours.
    #[test]
    fn cases_equal_the_python_reference() {
        for (name, text) in CASES {
            let doc: Value = serde_json::from_str(text).expect("valid JSON");
            let preset: Preset = doc["preset"]
                .as_str()
                .expect("preset")
                .parse()
                .expect("known preset");
            let kind: ScenarioKind = doc["scenario"]
                .as_str()
                .expect("scenario")
                .parse()
                .expect("known scenario");
            let n = doc["n_humans"].as_u64().expect("n_humans") as usize;
            let cfg = SimConfig::preset(preset);
            let cases = doc["cases"].as_array().expect("cases");
            assert_eq!(cases.len(), 20, "{name}");
            for case in cases {
                let seed = case["seed"].as_u64().expect("seed");
                let world = generate(kind, &cfg, n, seed);
                let robot = &case["robot"];
                assert!(
                    close(world.robot.position.x, num(robot, "px"))
                        && close(world.robot.position.y, num(robot, "py"))
                );
                assert!(
                    close(world.robot.goal.x, num(robot, "gx"))
                        && close(world.robot.goal.y, num(robot, "gy"))
                );
                let humans = case["humans"].as_array().expect("humans");
                assert_eq!(world.humans.len(), humans.len(), "{name} seed {seed}");
                for (i, (h, r)) in world.humans.iter().zip(humans).enumerate() {
                    let s = &h.state;
                    let ok = close(s.position.x, num(r, "px"))
                        && close(s.position.y, num(r, "py"))
                        && close(s.goal.x, num(r, "gx"))
                        && close(s.goal.y, num(r, "gy"))
                        && close(s.v_pref, num(r, "v_pref"))
                        && close(s.radius, num(r, "radius"));
                    assert!(ok, "{name} seed {seed} human {i}: ours {s:?}, python {r}");
                }
            }
        }
    }

    #[test]
    fn same_seed_gives_the_same_world_and_different_seeds_differ() {
        for preset in [Preset::Paper, Preset::CrowdNav] {
            let cfg = SimConfig::preset(preset);
            for kind in [ScenarioKind::Circle, ScenarioKind::Square] {
                let a = generate(kind, &cfg, 10, 1234);
                let b = generate(kind, &cfg, 10, 1234);
                assert_eq!(a, b);
                let c = generate(kind, &cfg, 10, 1235);
                assert_ne!(a.humans[0].state.position, c.humans[0].state.position);
            }
        }
    }

    fn assert_apart(a: (Vec2, f64), b: (Vec2, f64), disc: f64, what: &str) {
        let d = (a.0 - b.0).norm();
        assert!(
            d >= a.1 + b.1 + disc,
            "{what}: {} and {} only {d} apart",
            a.0,
            b.0
        );
    }

    /// CrowdNav's checks hold: starts apart (robot start included), goals apart (robot goal
    /// included), and for the circle also every start from every other goal.
    #[test]
    fn no_initial_overlaps() {
        for preset in [Preset::Paper, Preset::CrowdNav] {
            let cfg = SimConfig::preset(preset);
            let disc = cfg.reward.discomfort_dist;
            for kind in [ScenarioKind::Circle, ScenarioKind::Square] {
                for seed in 0..60 {
                    let w = generate(kind, &cfg, 10, seed);
                    let mut agents = vec![w.robot];
                    agents.extend(w.humans.iter().map(|h| h.state));
                    for i in 0..agents.len() {
                        for j in 0..i {
                            let (a, b) = (&agents[i], &agents[j]);
                            assert_apart(
                                (a.position, a.radius),
                                (b.position, b.radius),
                                disc,
                                "starts",
                            );
                            assert_apart((a.goal, a.radius), (b.goal, b.radius), disc, "goals");
                            if kind == ScenarioKind::Circle {
                                assert_apart(
                                    (a.position, a.radius),
                                    (b.goal, b.radius),
                                    disc,
                                    "start-goal",
                                );
                                assert_apart(
                                    (a.goal, a.radius),
                                    (b.position, b.radius),
                                    disc,
                                    "goal-start",
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn circle_goals_are_exactly_opposite_the_starts() {
        for preset in [Preset::Paper, Preset::CrowdNav] {
            let cfg = SimConfig::preset(preset);
            for seed in 0..20 {
                for h in generate(ScenarioKind::Circle, &cfg, 10, seed).humans {
                    assert_eq!(h.state.goal, -h.state.position);
                    // On the circle up to the noise, |noise| ≤ v_pref/2 per axis.
                    let off = (h.state.position.norm() - cfg.circle_radius).abs();
                    assert!(off <= h.state.v_pref / 2.0 * std::f64::consts::SQRT_2 + 1e-12);
                }
            }
        }
    }

    #[test]
    fn square_starts_and_goals_are_on_opposite_sides() {
        for preset in [Preset::Paper, Preset::CrowdNav] {
            let cfg = SimConfig::preset(preset);
            let half = cfg.square_width / 2.0;
            let mut sides = [0usize; 2];
            for seed in 0..20 {
                for h in generate(ScenarioKind::Square, &cfg, 10, seed).humans {
                    let (p, g) = (h.state.position, h.state.goal);
                    assert!(p.x * g.x <= 0.0, "start {p} and goal {g} on the same side");
                    for v in [p, g] {
                        assert!(
                            v.x.abs() <= half && v.y.abs() <= half,
                            "{v} outside the square"
                        );
                    }
                    sides[usize::from(p.x < 0.0)] += 1;
                }
            }
            assert!(sides[0] > 0 && sides[1] > 0, "both sides used: {sides:?}");
        }
    }

    #[test]
    fn paper_preset_numbers_are_used() {
        let cfg = SimConfig::preset(Preset::Paper);
        for kind in [ScenarioKind::Circle, ScenarioKind::Square] {
            let w = generate(kind, &cfg, 10, 1000);
            assert_eq!(w.robot.position, Vec2::new(0.0, -8.0));
            assert_eq!(w.robot.goal, Vec2::new(0.0, 8.0));
            assert_eq!(w.robot.radius, cfg.robot_radius);
            let speeds: Vec<f64> = w.humans.iter().map(|h| h.state.v_pref).collect();
            assert!(speeds.iter().all(|v| (0.5..=3.0).contains(v)), "{speeds:?}");
            assert!(
                speeds.iter().any(|v| *v != speeds[0]),
                "all equal: {speeds:?}"
            );
            for (i, h) in w.humans.iter().enumerate() {
                let want = if i.is_multiple_of(2) {
                    HumanPolicyKind::Orca
                } else {
                    HumanPolicyKind::SocialForce
                };
                assert_eq!(h.policy, want, "human {i}");
                assert_eq!(h.state.radius, 0.3);
            }
        }
    }

    #[test]
    fn crowdnav_preset_numbers_are_used() {
        let cfg = SimConfig::preset(Preset::CrowdNav);
        for kind in [ScenarioKind::Circle, ScenarioKind::Square] {
            let w = generate(kind, &cfg, 10, 1000);
            assert_eq!(w.robot.position, Vec2::new(0.0, -4.0));
            assert!(w
                .humans
                .iter()
                .all(|h| h.state.v_pref == 1.0 && h.policy == HumanPolicyKind::Orca));
        }
    }

    #[test]
    fn humans_start_at_rest_heading_for_their_goal() {
        let cfg = SimConfig::default();
        for kind in [ScenarioKind::Circle, ScenarioKind::Square] {
            for h in generate(kind, &cfg, 10, 7).humans {
                assert_eq!(h.state.velocity, Vec2::zeros());
                let to_goal = (h.state.goal - h.state.position).normalize();
                let heading = Vec2::new(h.state.heading.cos(), h.state.heading.sin());
                assert!((to_goal - heading).norm() < 1e-9);
                assert!(h.state.is_finite());
            }
        }
    }

    #[test]
    fn zero_humans_and_impossible_crowds_terminate() {
        let cfg = SimConfig::preset(Preset::CrowdNav);
        assert!(generate(ScenarioKind::Circle, &cfg, 0, 3).humans.is_empty());
        // 60 humans cannot fit a 4 m circle with 0.8 m spacing: the cap must end the loops.
        let w = generate(ScenarioKind::Circle, &cfg, 60, 3);
        assert_eq!(w.humans.len(), 60);
        assert!(w.humans.iter().all(|h| h.state.is_finite()));
    }

    #[test]
    fn case_seeds_follow_crowdnav() {
        assert_eq!(case_seed(Phase::Val, 3), 3);
        assert_eq!(case_seed(Phase::Test, 0), 1000);
        assert_eq!(case_seed(Phase::Train, 5), 2005);
    }
}
