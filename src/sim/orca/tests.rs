//! Unit tests of [`super`]: the linear programs, neighbour selection, scenes that must pass
//! without contact or stay symmetric, and a golden comparison with the C++ RVO2 library.

use super::*;
use crate::geometry::{swept_min_distance, vec2};
use proptest::prelude::*;
use std::f64::consts::PI;

const DT: f64 = 0.25;
const RADIUS: f64 = 0.3;

use crate::testutil::agent_at_rest as agent;

/// Result of running agents together as RVO2's `doStep`: all velocities from the same
/// snapshot, then all moves.
struct Run {
    /// Smallest swept centre distance minus the sum of physical radii over all pairs and
    /// steps, m.
    min_clearance: f64,
    /// Whether every agent was within its radius of its goal at the end.
    all_reached: bool,
    /// Positions after every step (`history[step][agent]`).
    history: Vec<Vec<Vec2>>,
}

/// RVO2's examples' remedy for deadlocks of perfect symmetry: each step, add to each
/// preferred velocity a random vector of length at most this, m/s.
const RVO2_PERTURBATION: f64 = 1e-4;

/// Runs `steps` steps of `DT`; `perturbation` (m/s) is the largest random nudge of the
/// preferred velocities (`0` for none), drawn from a fixed seed.
fn simulate(
    agents: &mut [AgentState],
    params: &OrcaParams,
    steps: usize,
    perturbation: f64,
) -> Run {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let mut solver = OrcaSolver::new();
    let mut others = Vec::new();
    let mut velocities = vec![Vec2::zeros(); agents.len()];
    let mut min_clearance = f64::INFINITY;
    let mut history = Vec::with_capacity(steps);
    for _ in 0..steps {
        for i in 0..agents.len() {
            others.clear();
            others.extend(
                agents
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, a)| a.observable()),
            );
            let (angle, len) = (
                rng.random::<f64>() * 2.0 * PI,
                rng.random::<f64>() * perturbation,
            );
            let pref = preferred_velocity(&agents[i]) + vec2(angle.cos(), angle.sin()) * len;
            let v = solver.compute_velocity(&agents[i], &others, pref, params, DT);
            assert!(
                v.x.is_finite() && v.y.is_finite(),
                "non-finite velocity {v:?}"
            );
            assert!(
                v.norm() <= agents[i].v_pref + 1e-9,
                "speed {} > v_pref",
                v.norm()
            );
            velocities[i] = v;
        }
        for i in 0..agents.len() {
            for j in i + 1..agents.len() {
                let (a0, b0) = (agents[i].position, agents[j].position);
                let a1 = a0 + velocities[i] * DT;
                let b1 = b0 + velocities[j] * DT;
                let d = swept_min_distance(&a0, &a1, &b0, &b1);
                min_clearance = min_clearance.min(d - agents[i].radius - agents[j].radius);
            }
        }
        for (a, v) in agents.iter_mut().zip(&velocities) {
            a.velocity = *v;
            a.position += *v * DT;
        }
        history.push(agents.iter().map(|a| a.position).collect());
    }
    let all_reached = agents.iter().all(|a| a.goal_distance() < a.radius);
    Run {
        min_clearance,
        all_reached,
        history,
    }
}

fn circle(n: usize, radius: f64, v_pref: f64) -> Vec<AgentState> {
    (0..n)
        .map(|i| {
            let a = 2.0 * PI * i as f64 / n as f64;
            let p = vec2(radius * a.cos(), radius * a.sin());
            agent(p, -p, v_pref)
        })
        .collect()
}

#[test]
fn head_on_pair_with_lateral_offset_passes_without_contact() {
    let mut agents = vec![
        agent(vec2(-4.0, 0.01), vec2(4.0, 0.01), 1.0),
        agent(vec2(4.0, 0.0), vec2(-4.0, 0.0), 1.0),
    ];
    let run = simulate(&mut agents, &OrcaParams::default(), 200, 0.0);
    assert!(
        run.min_clearance >= -1e-6,
        "contact: clearance {}",
        run.min_clearance
    );
    assert!(
        run.all_reached,
        "final {:?}",
        agents.iter().map(|a| a.position).collect::<Vec<_>>()
    );
}

#[test]
fn exactly_symmetric_head_on_pair_stalls_like_rvo2_without_contact() {
    // With relative velocity collinear with relative position, the nearest boundary of
    // the VO is the cut-off circle, so each half-plane is perpendicular to the line of
    // centres: the closing speed decays as (d − r)/τ and neither ever sidesteps. This is
    // RVO2's behaviour (its examples perturb the preferred velocities for this reason).
    let mut agents = vec![
        agent(vec2(-4.0, 0.0), vec2(4.0, 0.0), 1.0),
        agent(vec2(4.0, 0.0), vec2(-4.0, 0.0), 1.0),
    ];
    let run = simulate(&mut agents, &OrcaParams::default(), 200, 0.0);
    assert!(
        run.min_clearance >= -1e-6,
        "contact: clearance {}",
        run.min_clearance
    );
    for p in &run.history {
        assert!(
            (p[0] + p[1]).norm() < 1e-12 && p[0].y == 0.0,
            "lost symmetry: {p:?}"
        );
    }
    let gap = (agents[1].position - agents[0].position).norm();
    let planning_gap = 2.0 * OrcaParams::default().planning_radius(RADIUS);
    assert!(
        gap > planning_gap && gap < planning_gap + 0.01,
        "stalled at {gap}"
    );
}

#[test]
fn exactly_symmetric_head_on_pair_passes_with_rvo2_perturbation() {
    let mut agents = vec![
        agent(vec2(-4.0, 0.0), vec2(4.0, 0.0), 1.0),
        agent(vec2(4.0, 0.0), vec2(-4.0, 0.0), 1.0),
    ];
    let run = simulate(&mut agents, &OrcaParams::default(), 200, RVO2_PERTURBATION);
    assert!(
        run.min_clearance >= -1e-6,
        "contact: clearance {}",
        run.min_clearance
    );
    assert!(
        run.all_reached,
        "final {:?}",
        agents.iter().map(|a| a.position).collect::<Vec<_>>()
    );
    let lateral_max = run.history.iter().map(|p| p[0].y.abs()).fold(0.0, f64::max);
    assert!(
        lateral_max > 0.1,
        "they must sidestep, max |y| = {lateral_max}"
    );
}

#[test]
fn right_angle_crossing_passes_without_contact() {
    // One starts 0.5 m farther, so it passes behind the other.
    let mut agents = vec![
        agent(vec2(-4.5, 0.0), vec2(4.0, 0.0), 1.0),
        agent(vec2(0.0, -4.0), vec2(0.0, 4.0), 1.0),
    ];
    let run = simulate(&mut agents, &OrcaParams::default(), 200, 0.0);
    assert!(
        run.min_clearance >= -1e-6,
        "contact: clearance {}",
        run.min_clearance
    );
    assert!(run.all_reached);
    // Equal distances are a head-on case in relative coordinates: RVO2's perturbation
    // resolves it.
    let mut agents = vec![
        agent(vec2(-4.0, 0.0), vec2(4.0, 0.0), 1.0),
        agent(vec2(0.0, -4.0), vec2(0.0, 4.0), 1.0),
    ];
    let run = simulate(&mut agents, &OrcaParams::default(), 200, RVO2_PERTURBATION);
    assert!(
        run.min_clearance >= -1e-6,
        "contact: clearance {}",
        run.min_clearance
    );
    assert!(run.all_reached);
}

#[test]
fn agents_on_a_circle_stay_rotationally_symmetric() {
    for n in [4usize, 8] {
        let mut agents = circle(n, 4.0, 1.0);
        let run = simulate(&mut agents, &OrcaParams::default(), 120, 0.0);
        let rot = nalgebra::Rotation2::new(2.0 * PI / n as f64);
        for (step, p) in run.history.iter().enumerate() {
            for i in 0..n {
                let expected = rot * p[i];
                let err = (expected - p[(i + 1) % n]).norm();
                assert!(
                    err < 1e-6,
                    "n={n} step {step} agent {i}: symmetry error {err}"
                );
            }
        }
        assert!(
            run.min_clearance >= -1e-6,
            "n={n}: contact {}",
            run.min_clearance
        );
        // They did move inward (not trivially symmetric by standing still).
        assert!(
            agents[0].position.norm() < 2.0,
            "n={n}: {:?}",
            agents[0].position
        );
    }
}

/// CrowdNav's circle crossing: random angle on the circle, start noise of
/// ±v_pref/2 per axis, goal at the opposite point, rejection at sum of radii + 0.2 m
/// against earlier starts and goals.
fn crowdnav_circle(n: usize, radius: f64, seed: u64) -> Vec<AgentState> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut agents: Vec<AgentState> = Vec::with_capacity(n);
    while agents.len() < n {
        let a = rng.random::<f64>() * 2.0 * PI;
        let noise = vec2(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
        let p = vec2(radius * a.cos(), radius * a.sin()) + noise;
        let ok = agents.iter().all(|o| {
            (o.position - p).norm() >= 2.0 * RADIUS + 0.2
                && (o.goal + p).norm() >= 2.0 * RADIUS + 0.2
        });
        if ok {
            agents.push(agent(p, -p, 1.0));
        }
    }
    agents
}

#[test]
fn ten_agents_crossing_a_circle_reach_goals_without_contact() {
    for seed in 0..20 {
        let mut agents = crowdnav_circle(10, 4.0, seed);
        let run = simulate(&mut agents, &OrcaParams::default(), 400, 0.0); // 100 s
        assert!(
            run.min_clearance >= -1e-6,
            "seed {seed}: contact, clearance {}",
            run.min_clearance
        );
        let left: Vec<_> = agents.iter().map(|a| a.goal_distance()).collect();
        assert!(run.all_reached, "seed {seed}: goal distances {left:?}");
    }
}

#[test]
fn evenly_spaced_circle_of_ten_jams_like_rvo2_without_contact() {
    // Perfectly even, the ten converge until neighbouring planning discs touch in a
    // ring (10 × 0.62 m ≈ 2π × 1.003 m) and stay there; RVO2 itself ends in this
    // ring (checked against the C++ library: every goal distance 5.00318 m).
    let mut agents = circle(10, 4.0, 1.0);
    let run = simulate(&mut agents, &OrcaParams::default(), 400, RVO2_PERTURBATION);
    assert!(
        run.min_clearance >= -1e-6,
        "contact: clearance {}",
        run.min_clearance
    );
    for a in &agents {
        assert!(
            (a.goal_distance() - 5.0032).abs() < 1e-3,
            "{}",
            a.goal_distance()
        );
    }
}

/// Dense, overlapping, asymmetric crowd: `[px, py, vx, vy, radius, v_pref, gx, gy]`.
/// Under RVO2 its first 12 steps build 76 overlap (time-step) lines and call
/// `linearProgram3` 24 times.
const DENSE_CROWD: [[f64; 8]; 14] = [
    [
        0.9303, -0.0979, -0.2601, 0.2078, 0.3251, 0.5983, -2.7908, 0.2936,
    ],
    [
        1.1324, 0.2941, -0.4813, -0.5313, 0.3991, 1.2054, -3.3973, -0.8822,
    ],
    [
        0.4519, 0.7563, 0.2781, -0.6988, 0.3270, 1.8021, -1.3558, -2.2690,
    ],
    [
        0.2333, 1.0678, 0.3428, -0.8719, 0.3516, 1.3866, -0.7000, -3.2034,
    ],
    [
        -0.0758, 0.5193, 0.7311, -0.0545, 0.3438, 1.8182, 0.2273, -1.5579,
    ],
    [
        -0.8511, 0.8975, -0.2101, 0.6018, 0.2889, 1.9034, 2.5532, -2.6925,
    ],
    [
        -0.5526, 0.1693, -0.7281, -0.5660, 0.3931, 1.1542, 1.6579, -0.5078,
    ],
    [
        -0.7399, -0.0375, 0.0145, -0.2283, 0.2702, 1.3776, 2.2196, 0.1125,
    ],
    [
        -1.0837, -0.5676, 0.3640, 0.8579, 0.3713, 1.9865, 3.2511, 1.7029,
    ],
    [
        -0.3584, -0.5187, 0.7213, 0.9293, 0.3809, 1.3537, 1.0753, 1.5560,
    ],
    [
        -0.0926, -0.6625, 0.6632, 0.1471, 0.2570, 0.5952, 0.2778, 1.9874,
    ],
    [
        0.4623, -1.2063, -0.8230, 0.6012, 0.2821, 0.7261, -1.3869, 3.6189,
    ],
    [
        0.6211, -0.9261, 0.7455, -0.9116, 0.3229, 0.5674, -1.8632, 2.7782,
    ],
    [
        0.7154, -0.2704, 0.7618, 0.9613, 0.3011, 1.9978, -2.1461, 0.8113,
    ],
];

/// Positions of [`DENSE_CROWD`] after 12 steps of 0.25 s in the C++ RVO2 library
/// (`setAgentDefaults(10, 10, 5, 5, r + 0.01, v_pref)`, `float` arithmetic).
const DENSE_CROWD_RVO2_STEP_12: [[f64; 2]; 14] = [
    [-0.14943, -0.18217],
    [2.18359, -0.73937],
    [2.45417, -0.01492],
    [-0.35711, 1.42275],
    [1.76243, 0.24673],
    [0.17706, 0.36316],
    [-0.61014, 0.54543],
    [-0.26099, -1.16630],
    [-1.13415, -0.53632],
    [0.90596, 1.35395],
    [0.18886, -0.71135],
    [-1.40536, -1.16698],
    [1.09192, 0.03711],
    [1.54345, -1.18442],
];

#[test]
fn trajectories_match_the_rvo2_reference() {
    // Reference numbers from the C++ RVO2 library run on the same scenes; tolerances
    // cover its single precision.
    let close = |got: Vec2, want: [f64; 2], tol: f64| {
        assert!(
            (got - vec2(want[0], want[1])).norm() < tol,
            "{got:?} vs {want:?}"
        );
    };
    // Head-on with a 1 cm offset, after 24 steps.
    let mut agents = vec![
        agent(vec2(-4.0, 0.01), vec2(4.0, 0.01), 1.0),
        agent(vec2(4.0, 0.0), vec2(-4.0, 0.0), 1.0),
    ];
    simulate(&mut agents, &OrcaParams::default(), 24, 0.0);
    close(agents[0].position, [1.764868, 0.182643], 1e-5);
    close(agents[1].position, [-1.764868, -0.172643], 1e-5);
    // Right-angle crossing, one 0.3 m off-centre, after 16 steps.
    let mut agents = vec![
        agent(vec2(-4.0, 0.0), vec2(4.0, 0.0), 1.0),
        agent(vec2(0.3, -4.0), vec2(0.3, 4.0), 1.0),
    ];
    simulate(&mut agents, &OrcaParams::default(), 16, 0.0);
    close(agents[0].position, [-0.258456, -0.094186], 1e-5);
    close(agents[1].position, [0.512322, -0.033519], 1e-5);
    // Dense overlapping crowd (overlap lines and the 3-D fallback), after 12 steps.
    let mut agents: Vec<_> = DENSE_CROWD
        .iter()
        .map(|v| AgentState {
            position: vec2(v[0], v[1]),
            velocity: vec2(v[2], v[3]),
            radius: v[4],
            goal: vec2(v[6], v[7]),
            v_pref: v[5],
            heading: 0.0,
        })
        .collect();
    simulate(&mut agents, &OrcaParams::default(), 12, 0.0);
    for (a, want) in agents.iter().zip(DENSE_CROWD_RVO2_STEP_12) {
        close(a.position, want, 1e-4);
    }
}

#[test]
fn lone_agent_gets_its_preferred_velocity_clamped_to_v_pref() {
    let mut solver = OrcaSolver::new();
    let me = agent(vec2(0.0, 0.0), vec2(5.0, 0.0), 1.2);
    let params = OrcaParams::default();
    let v = solver.compute_velocity(&me, &[], vec2(0.3, -0.4), &params, DT);
    assert_eq!(v, vec2(0.3, -0.4));
    let v = solver.compute_velocity(&me, &[], vec2(3.0, 4.0), &params, DT);
    assert!((v - vec2(0.72, 0.96)).norm() < 1e-12, "{v:?}");
    // A neighbour beyond neighbor_dist is ignored too.
    let far = ObservableState {
        position: vec2(10.5, 0.0),
        velocity: vec2(-1.0, 0.0),
        radius: RADIUS,
    };
    let v = solver.compute_velocity(&me, &[far], vec2(1.0, 0.0), &params, DT);
    assert_eq!(v, vec2(1.0, 0.0));
    assert!(solver.lines().is_empty());
}

#[test]
fn neighbor_selection_keeps_the_nearest_sorted_like_rvo2() {
    let at = |x: f64| ObservableState {
        position: vec2(x, 0.0),
        velocity: Vec2::zeros(),
        radius: RADIUS,
    };
    let others = [
        at(5.0),
        at(-2.0),
        at(9.0),
        at(1.0),
        at(-1.0),
        at(3.0),
        at(11.0),
    ];
    let params = OrcaParams {
        max_neighbors: 4,
        ..OrcaParams::default()
    };
    let mut out = Vec::new();
    select_neighbors(&Vec2::zeros(), &others, &params, &mut out);
    // Ties (1 and -1) keep input order; 11 is beyond range; only the 4 nearest.
    assert_eq!(
        out.iter().map(|&(_, j)| j).collect::<Vec<_>>(),
        vec![3, 4, 1, 5]
    );
    let params = OrcaParams {
        max_neighbors: 0,
        ..OrcaParams::default()
    };
    select_neighbors(&Vec2::zeros(), &others, &params, &mut out);
    assert!(out.is_empty());
}

#[test]
fn dense_infeasible_case_uses_the_3d_fallback_and_stays_bounded() {
    // Eight neighbours overlapping `me` from every side, all rushing in: no velocity
    // satisfies every half-plane within the speed disc.
    let me = AgentState {
        velocity: vec2(0.2, 0.1),
        ..agent(Vec2::zeros(), vec2(5.0, 0.0), 1.0)
    };
    let others: Vec<_> = (0..8)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / 8.0 + 0.1;
            let dir = vec2(a.cos(), a.sin());
            ObservableState {
                position: dir * 0.5,
                velocity: -dir,
                radius: RADIUS,
            }
        })
        .collect();
    let params = OrcaParams::default();
    let mut solver = OrcaSolver::new();
    let pref = preferred_velocity(&me);
    let v = solver.compute_velocity(&me, &others, pref, &params, DT);
    assert!(v.x.is_finite() && v.y.is_finite());
    assert!(v.norm() <= me.v_pref + 1e-9);
    let Err((failed, partial)) =
        linear_program2(&solver.lines, me.v_pref, Objective::Closest(pref))
    else {
        panic!("the case must be infeasible for the 2-D program");
    };
    // LP3 minimises the largest violation: no worse than the 2-D partial result, and no
    // point on a fine grid of the speed disc does noticeably better.
    let worst = |v: &Vec2| {
        solver
            .lines
            .iter()
            .map(|l| l.violation(v))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    assert!(worst(&v) <= worst(&partial) + 1e-9, "failed at {failed}");
    let mut best_grid = f64::INFINITY;
    for ix in -100..=100 {
        for iy in -100..=100 {
            let g = vec2(ix as f64, iy as f64) * 0.01;
            if g.norm() <= 1.0 {
                best_grid = best_grid.min(worst(&g));
            }
        }
    }
    assert!(
        worst(&v) <= best_grid + 1e-9,
        "lp3 {} vs grid {best_grid}",
        worst(&v)
    );
}

#[test]
fn coincident_neighbour_with_equal_velocity_yields_no_nan() {
    let me = agent(vec2(1.0, 1.0), vec2(5.0, 1.0), 1.0);
    let twin = me.observable();
    let v = OrcaSolver::new().compute_velocity(
        &me,
        &[twin],
        preferred_velocity(&me),
        &OrcaParams::default(),
        DT,
    );
    assert!(v.x.is_finite() && v.y.is_finite() && v.norm() <= 1.0 + 1e-9);
}

#[test]
fn robot_neighbour_with_safety_space_is_avoided_with_more_clearance() {
    // An ORCA robot (the IL demonstrator, safety_space 0.15) heads up through an ORCA
    // human heading down that sees it (robot last in the human's `others`, as world.rs
    // does when the robot is visible).
    let run = |safety_space: f64| {
        let robot_params = OrcaParams {
            safety_space,
            ..OrcaParams::default()
        };
        let human_params = OrcaParams::default();
        let mut robot = agent(vec2(0.0, -4.0), vec2(0.0, 4.0), 1.0);
        let mut human = agent(vec2(0.05, 4.0), vec2(0.05, -4.0), 1.0);
        let (mut rs, mut hs) = (OrcaSolver::new(), OrcaSolver::new());
        let mut min_d = f64::INFINITY;
        for _ in 0..200 {
            let vr = rs.compute_velocity(
                &robot,
                &[human.observable()],
                preferred_velocity(&robot),
                &robot_params,
                DT,
            );
            let vh = hs.compute_velocity(
                &human,
                &[robot.observable()],
                preferred_velocity(&human),
                &human_params,
                DT,
            );
            for v in [vr, vh] {
                assert!(v.x.is_finite() && v.y.is_finite() && v.norm() <= 1.0 + 1e-9);
            }
            let (r1, h1) = (robot.position + vr * DT, human.position + vh * DT);
            min_d = min_d.min(swept_min_distance(
                &robot.position,
                &r1,
                &human.position,
                &h1,
            ));
            robot.velocity = vr;
            robot.position = r1;
            human.velocity = vh;
            human.position = h1;
        }
        assert!(robot.goal_distance() < RADIUS && human.goal_distance() < RADIUS);
        min_d
    };
    let (plain, padded) = (run(0.0), run(0.15));
    assert!(
        plain >= 2.0 * RADIUS - 1e-6,
        "contact without safety space: {plain}"
    );
    assert!(
        padded > plain + 0.1,
        "safety space must widen the pass: {padded} vs {plain}"
    );
}

#[test]
fn lp2_returns_the_feasible_velocity_closest_to_the_preference() {
    // Two half-planes x ≤ 0.2 and y ≥ 0.1 (permitted to the left of each direction).
    let lines = [
        OrcaLine {
            point: vec2(0.2, 0.0),
            direction: vec2(0.0, 1.0),
        },
        OrcaLine {
            point: vec2(0.0, 0.1),
            direction: vec2(1.0, 0.0),
        },
    ];
    let v = linear_program2(&lines, 1.0, Objective::Closest(vec2(1.0, -1.0))).expect("feasible");
    assert!((v - vec2(0.2, 0.1)).norm() < 1e-12, "{v:?}");
    // Inside the corner region the preference itself wins.
    let v = linear_program2(&lines, 1.0, Objective::Closest(vec2(-0.3, 0.5))).expect("feasible");
    assert_eq!(v, vec2(-0.3, 0.5));
    // x ≥ 2 is outside the unit disc: infeasible at line 0.
    let far = [OrcaLine {
        point: vec2(2.0, 0.0),
        direction: vec2(0.0, -1.0),
    }];
    assert!(matches!(
        linear_program2(&far, 1.0, Objective::Closest(Vec2::zeros())),
        Err((0, _))
    ));
}

fn arb_state() -> impl Strategy<Value = (f64, f64, f64, f64, f64)> {
    (
        -6.0..6.0f64,
        -6.0..6.0f64,
        -2.0..2.0f64,
        -2.0..2.0f64,
        0.1..0.6f64,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn speed_never_exceeds_v_pref_and_output_is_finite(
        me in arb_state(),
        v_pref in 0.05..3.0f64,
        pref in (-5.0..5.0f64, -5.0..5.0f64),
        others in proptest::collection::vec(arb_state(), 0..16),
        safety_space in 0.0..0.3f64,
    ) {
        let me = AgentState {
            position: vec2(me.0, me.1) * 0.3,
            velocity: vec2(me.2, me.3),
            radius: me.4,
            goal: vec2(5.0, 5.0),
            v_pref,
            heading: 0.0,
        };
        let others: Vec<_> = others
            .iter()
            .map(|o| ObservableState { position: vec2(o.0, o.1), velocity: vec2(o.2, o.3), radius: o.4 })
            .collect();
        let params = OrcaParams { safety_space, ..OrcaParams::default() };
        let v = OrcaSolver::new().compute_velocity(&me, &others, vec2(pref.0, pref.1), &params, DT);
        prop_assert!(v.x.is_finite() && v.y.is_finite(), "{:?}", v);
        prop_assert!(v.norm() <= v_pref + 1e-9, "speed {} > {}", v.norm(), v_pref);
    }

    #[test]
    fn lp2_optimum_is_feasible_and_no_grid_point_is_closer(
        raw in proptest::collection::vec((-1.5..1.5f64, -1.5..1.5f64, 0.0..(2.0 * PI)), 1..6),
        pref in (-2.0..2.0f64, -2.0..2.0f64),
    ) {
        let lines: Vec<_> = raw
            .iter()
            .map(|&(x, y, a)| OrcaLine { point: vec2(x, y), direction: vec2(a.cos(), a.sin()) })
            .collect();
        let pref = vec2(pref.0, pref.1);
        let feasible = |v: &Vec2| v.norm() <= 1.0 && lines.iter().all(|l| l.violation(v) <= 0.0);
        let mut best: Option<f64> = None;
        for ix in -50..=50 {
            for iy in -50..=50 {
                let g = vec2(ix as f64, iy as f64) * 0.02;
                if feasible(&g) {
                    let d = (g - pref).norm();
                    best = Some(best.map_or(d, |b| b.min(d)));
                }
            }
        }
        match linear_program2(&lines, 1.0, Objective::Closest(pref)) {
            Ok(v) => {
                prop_assert!(v.norm() <= 1.0 + 1e-9);
                for l in &lines {
                    prop_assert!(l.violation(&v) <= 1e-9, "violates {:?}", l);
                }
                if let Some(b) = best {
                    prop_assert!((v - pref).norm() <= b + 1e-9);
                }
            }
            // Infeasible: the grid must not find a feasible point either.
            Err(_) => prop_assert!(best.is_none(), "grid found a feasible point"),
        }
    }
}

/// A robot velocity of 1e300 (finite, as a broken odometry driver may report it) overflows
/// ORCA's lines to ∞ and NaN: the solver must return (whatever it returns), not panic. Found
/// by `tests/nav_bad_input.rs`.
#[test]
fn overflowing_input_does_not_panic() {
    let mut me = agent(vec2(0.0, -1.63), vec2(6.0, 0.0), 1.0);
    me.velocity = vec2(1e300, 0.0);
    let others = [ObservableState {
        position: vec2(0.0, -10.2),
        velocity: Vec2::zeros(),
        radius: RADIUS,
    }];
    let params = OrcaParams::default();
    let mut solver = OrcaSolver::new();
    for pref in [vec2(1.0, 0.0), vec2(0.0, 0.0), vec2(f64::NAN, 0.0)] {
        let _ = solver.compute_velocity(&me, &others, pref, &params, DT);
    }
}
