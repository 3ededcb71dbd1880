//! Helbing's Social Force Model (SFM) for simulated humans.
//!
//! This module owns one agent's velocity update under the circular specification of the SFM
//! (Helbing & Molnár 1995, Phys. Rev. E 51:4282; circular form and body force of Helbing,
//! Farkas & Vicsek 2000, Nature 407:487). It does not move anyone or decide collisions
//! ([`super::world`] does). Everything is per unit mass, so forces are accelerations, m/s².
//!
//! How a velocity is computed (explicit Euler over one step Δt):
//! 1. desired velocity `v⁰ = v_pref · (g − x) / max(‖g − x‖, slowdown_distance)`: full speed
//!    toward the goal, slowing linearly inside the last `slowdown_distance` so that the agent
//!    *stops at* its goal instead of orbiting it (it is the raw goal vector scaled by v_pref
//!    there, like ORCA's preferred velocity within 1 m);
//! 2. goal attraction `f_goal = (v⁰ − v) / τ`;
//! 3. for every other agent j, with `d_ij` the centre distance, `n_ij` the unit vector from j
//!    to me, `r_ij = r_i + r_j`: the social repulsion `A · exp((r_ij − d_ij) / B) · w · n_ij`,
//!    where `w = λ + (1 − λ)(1 + cos φ)/2` weighs agents ahead (φ is the angle between my
//!    walking direction and −n_ij; λ = 1 is isotropic), plus, only when the discs overlap, the
//!    body force `k · (r_ij − d_ij) · n_ij`;
//! 4. `v' = v + Δt · Σf`, capped at `max_speed_factor · v_pref`.
//!
//! Coincident agents (d_ij ≈ 0) have no direction between them; the repulsion then points
//! along the relative velocity if there is one, else to the right of my goal direction (two
//! agents with opposite goals step apart), else along +x, so the output is always finite.

use super::agent::{AgentState, ObservableState};
use super::SimError;
use crate::geometry::Vec2;
use serde::{Deserialize, Serialize};

/// Below this centre distance, m, two agents are treated as coincident.
const COINCIDENT: f64 = 1e-9;

/// Social Force parameters, per unit mass.
///
/// Sources of the defaults: τ = 0.5 s is Helbing & Molnár 1995's relaxation time, also
/// PySocialForce's `relaxation_time`/`tau`; B = 0.3 m is Helbing & Molnár 1995's range σ (also
/// the `socialforce`/PySocialForce pedestrian potential); the 1.3 speed cap is PySocialForce's
/// `max_speed_multiplier`. For A there is no value made for our step: the CrowdNav-family SFM
/// (Shuijing725/CrowdNav_Prediction_AttnGraph: `sf.A = 2`, `sf.B = 1`, `sf.KI = 1`) uses
/// A = 2 m/s², B = 1 m, τ = 1 s and lets 1 m/s head-on pairs overlap at Δt = 0.25 s; Helbing
/// 2000's A = 2000 N / 80 kg = 25 m/s², B = 0.08 m assumes a millisecond step. A = 8 m/s² and
/// λ = 0.5 come from a scan (A ∈ 2…12 m/s², B ∈ 0.3…1 m, λ ∈ 0.3…1; 30 seeds of 10-human
/// circle and square crossings of both presets, half ORCA, robot parked away): the setting with
/// no SFM overlap beyond 5 cm in any `crowdnav`-sized case and the most humans at their goals
/// after 40 s; larger A pushed humans off their goals, smaller A or longer B overlapped more.
/// Fast (up to 3 m/s) `paper` humans still overlap in about half of the circle cases: at
/// 7.8 m/s closing speed one 0.25 s step is ~2 m, which a reactive force cannot anticipate.
/// Contact forces stay off by default: Helbing 2000's k = 1.2·10⁵ kg/s² / 80 kg = 1500 s⁻² is
/// unstable at Δt = 0.25 s.
///
/// Missing fields deserialize to their defaults, so older configs keep loading.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SocialForceParams {
    /// Relaxation time τ toward the desired velocity, s (default: `0.5`, Helbing & Molnár
    /// 1995; range `(0, ∞)`, keep `Δt/τ ≤ 1` for a non-oscillating Euler step).
    pub relaxation_time: f64,
    /// Social repulsion strength A, m/s² (acceleration at touching discs; default: `8.0`,
    /// range `[0, ∞)`).
    pub repulsion_strength: f64,
    /// Social repulsion range B, m (e-folding distance of the repulsion; default: `0.3`,
    /// Helbing & Molnár 1995's σ; range `(0, ∞)`).
    pub repulsion_range: f64,
    /// Anisotropy λ: weight of agents straight behind relative to those straight ahead
    /// (default: `0.5`; `1.0` is isotropic, as Helbing 2000's circular specification and the
    /// CrowdNav-family SFM; range `[0, 1]`).
    pub anisotropy: f64,
    /// Body (contact) stiffness k per unit mass, s⁻², applied only while discs overlap
    /// (default: `0.0`, off; range `[0, ∞)`, but stay below `2/Δt²` = 32 s⁻² at Δt = 0.25 s,
    /// or the explicit step diverges).
    pub body_stiffness: f64,
    /// Distance to the goal below which the desired speed falls linearly to zero, m
    /// (default: `1.0`, as ORCA's preferred velocity; range `(0, ∞)`).
    pub slowdown_distance: f64,
    /// Speed cap as a multiple of v_pref (default: `1.3`, PySocialForce's
    /// `max_speed_multiplier`; range `[1, ∞)`).
    pub max_speed_factor: f64,
}

impl Default for SocialForceParams {
    fn default() -> Self {
        SocialForceParams {
            relaxation_time: 0.5,
            repulsion_strength: 8.0,
            repulsion_range: 0.3,
            anisotropy: 0.5,
            body_stiffness: 0.0,
            slowdown_distance: 1.0,
            max_speed_factor: 1.3,
        }
    }
}

impl SocialForceParams {
    /// Checks every field against the range in its doc.
    pub fn validate(&self) -> Result<(), SimError> {
        let checks = [
            (
                "social_force.relaxation_time",
                self.relaxation_time,
                f64::MIN_POSITIVE,
                f64::INFINITY,
            ),
            (
                "social_force.repulsion_strength",
                self.repulsion_strength,
                0.0,
                f64::INFINITY,
            ),
            (
                "social_force.repulsion_range",
                self.repulsion_range,
                f64::MIN_POSITIVE,
                f64::INFINITY,
            ),
            ("social_force.anisotropy", self.anisotropy, 0.0, 1.0),
            (
                "social_force.body_stiffness",
                self.body_stiffness,
                0.0,
                f64::INFINITY,
            ),
            (
                "social_force.slowdown_distance",
                self.slowdown_distance,
                f64::MIN_POSITIVE,
                f64::INFINITY,
            ),
            (
                "social_force.max_speed_factor",
                self.max_speed_factor,
                1.0,
                f64::INFINITY,
            ),
        ];
        for (name, value, min, max) in checks {
            // finite values only: an infinite upper end is open
            let range = if max.is_infinite() {
                crate::range::Range::closed_open(min, max)
            } else {
                crate::range::Range::closed(min, max)
            };
            range.check(name, value)?;
        }
        Ok(())
    }
}

/// The desired velocity v⁰, m/s: v_pref toward the goal, scaled down linearly within
/// `slowdown_distance` of it (zero at the goal).
pub fn desired_velocity(me: &AgentState, params: &SocialForceParams) -> Vec2 {
    let to_goal = me.goal - me.position;
    let d = to_goal.norm();
    to_goal * (me.v_pref / d.max(params.slowdown_distance))
}

/// Goal attraction `(v⁰ − v)/τ`, m/s².
pub fn goal_force(me: &AgentState, desired: Vec2, params: &SocialForceParams) -> Vec2 {
    (desired - me.velocity) / params.relaxation_time
}

/// Repulsion of `other` on `me`, m/s²: social term plus, when overlapping, body term.
/// `walking_dir` is my unit walking direction (or zero, which counts everyone as ahead).
pub fn repulsion_force(
    me: &AgentState,
    other: &ObservableState,
    walking_dir: Vec2,
    params: &SocialForceParams,
) -> Vec2 {
    let diff = me.position - other.position;
    let d = diff.norm();
    let n = if d > COINCIDENT {
        diff / d
    } else {
        coincident_direction(me, other)
    };
    let r_sum = me.radius + other.radius;
    // cos φ between my walking direction and the direction to the other agent (−n).
    let cos_phi = -walking_dir.dot(&n);
    let lambda = params.anisotropy;
    let weight = lambda + (1.0 - lambda) * (1.0 + cos_phi) / 2.0;
    let social = params.repulsion_strength * ((r_sum - d) / params.repulsion_range).exp() * weight;
    let body = params.body_stiffness * (r_sum - d).max(0.0);
    n * (social + body)
}

/// A deterministic push direction for two agents at the same point.
fn coincident_direction(me: &AgentState, other: &ObservableState) -> Vec2 {
    let rel = me.velocity - other.velocity;
    if rel.norm() > COINCIDENT {
        return rel.normalize();
    }
    let to_goal = me.goal - me.position;
    if to_goal.norm() > COINCIDENT {
        let e = to_goal.normalize();
        // Rotate by −90°: to the right of the walking direction.
        return Vec2::new(e.y, -e.x);
    }
    Vec2::new(1.0, 0.0)
}

/// The velocity of `me` after one step of Δt (`time_step`, s) under the social forces of
/// `others`, m/s, world frame; its norm never exceeds `max_speed_factor · v_pref`.
///
/// ```
/// use camrl::sim::social_force::{compute_velocity, SocialForceParams};
/// use camrl::sim::AgentState;
/// use camrl::geometry::vec2;
/// let me = AgentState { position: vec2(0.0, 0.0), velocity: vec2(0.0, 0.0), radius: 0.3,
///     goal: vec2(5.0, 0.0), v_pref: 1.0, heading: 0.0 };
/// let v = compute_velocity(&me, &[], &SocialForceParams::default(), 0.25);
/// assert!((v.x - 0.5).abs() < 1e-12 && v.y == 0.0); // (1 − 0)/0.5 · 0.25
/// ```
pub fn compute_velocity(
    me: &AgentState,
    others: &[ObservableState],
    params: &SocialForceParams,
    time_step: f64,
) -> Vec2 {
    let desired = desired_velocity(me, params);
    let walking_dir = if desired.norm() > COINCIDENT {
        desired.normalize()
    } else if me.velocity.norm() > COINCIDENT {
        me.velocity.normalize()
    } else {
        Vec2::zeros()
    };
    let mut force = goal_force(me, desired, params);
    for other in others {
        force += repulsion_force(me, other, walking_dir, params);
    }
    let v = me.velocity + force * time_step;
    let cap = (me.v_pref * params.max_speed_factor).max(0.0);
    let speed = v.norm();
    if speed > cap {
        if speed.is_finite() {
            v * (cap / speed)
        } else {
            // A force overflowed (e.g. a huge A): keep its direction if it has one.
            let dir = Vec2::new(v.x.signum(), v.y.signum());
            if dir.iter().all(|c| c.is_finite()) && dir.norm() > 0.0 {
                dir.normalize() * cap
            } else {
                Vec2::zeros()
            }
        }
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;
    use proptest::prelude::*;

    const DT: f64 = 0.25;

    fn agent(x: f64, y: f64, gx: f64, gy: f64, v_pref: f64) -> AgentState {
        crate::testutil::agent_at_rest(vec2(x, y), vec2(gx, gy), v_pref)
    }

    /// Steps a set of SFM agents together (simultaneous update, as the world does);
    /// returns the smallest surface distance seen at step ends.
    fn run(agents: &mut [AgentState], params: &SocialForceParams, steps: usize) -> f64 {
        let mut min_gap = f64::INFINITY;
        for _ in 0..steps {
            let velocities: Vec<Vec2> = (0..agents.len())
                .map(|i| {
                    let others: Vec<ObservableState> = agents
                        .iter()
                        .enumerate()
                        .filter(|(j, _)| *j != i)
                        .map(|(_, a)| a.observable())
                        .collect();
                    compute_velocity(&agents[i], &others, params, DT)
                })
                .collect();
            for (a, v) in agents.iter_mut().zip(velocities) {
                a.velocity = v;
                a.position += v * DT;
            }
            for i in 0..agents.len() {
                for j in 0..i {
                    let gap = (agents[i].position - agents[j].position).norm()
                        - agents[i].radius
                        - agents[j].radius;
                    min_gap = min_gap.min(gap);
                }
            }
        }
        min_gap
    }

    #[test]
    fn missing_fields_take_defaults() {
        let p: SocialForceParams =
            serde_json::from_str(r#"{"repulsion_strength": 3.0}"#).expect("parses");
        assert_eq!(
            p,
            SocialForceParams {
                repulsion_strength: 3.0,
                ..Default::default()
            }
        );
    }

    #[test]
    fn defaults_validate() {
        assert!(SocialForceParams::default().validate().is_ok());
        let bad = SocialForceParams {
            anisotropy: 1.5,
            ..Default::default()
        };
        assert!(bad.validate().is_err());
        let bad = SocialForceParams {
            relaxation_time: 0.0,
            ..Default::default()
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn goal_force_relaxes_toward_desired_velocity() {
        let p = SocialForceParams::default();
        let mut me = agent(0.0, 0.0, 10.0, 0.0, 1.5);
        me.velocity = vec2(0.0, 1.0);
        let f = goal_force(&me, desired_velocity(&me, &p), &p);
        assert!((f - vec2(1.5 / 0.5, -1.0 / 0.5)).norm() < 1e-12);
    }

    #[test]
    fn desired_speed_falls_to_zero_at_the_goal() {
        let p = SocialForceParams::default();
        assert!((desired_velocity(&agent(0.0, 0.0, 5.0, 0.0, 2.0), &p).norm() - 2.0).abs() < 1e-12);
        assert!((desired_velocity(&agent(0.0, 0.0, 0.5, 0.0, 2.0), &p).norm() - 1.0).abs() < 1e-12);
        assert_eq!(
            desired_velocity(&agent(1.0, 1.0, 1.0, 1.0, 2.0), &p),
            Vec2::zeros()
        );
    }

    #[test]
    fn repulsion_is_exponential_in_surface_distance() {
        let p = SocialForceParams::default();
        let me = agent(0.0, 0.0, 0.0, 10.0, 1.0);
        let at = |x: f64| ObservableState {
            position: vec2(x, 0.0),
            velocity: Vec2::zeros(),
            radius: 0.3,
        };
        // Walking toward the other agent (straight ahead): full weight whatever λ is.
        let ahead = vec2(1.0, 0.0);
        let touching = repulsion_force(&me, &at(0.6), ahead, &p);
        assert!((touching - vec2(-p.repulsion_strength, 0.0)).norm() < 1e-12);
        let farther = repulsion_force(&me, &at(0.6 + p.repulsion_range), ahead, &p);
        assert!((farther.norm() - p.repulsion_strength / std::f64::consts::E).abs() < 1e-12);
    }

    #[test]
    fn anisotropy_discounts_agents_behind() {
        let p = SocialForceParams {
            anisotropy: 0.2,
            ..Default::default()
        };
        let me = agent(0.0, 0.0, 10.0, 0.0, 1.0);
        let at = |x: f64| ObservableState {
            position: vec2(x, 0.0),
            velocity: Vec2::zeros(),
            radius: 0.3,
        };
        let ahead = repulsion_force(&me, &at(1.0), vec2(1.0, 0.0), &p).norm();
        let behind = repulsion_force(&me, &at(-1.0), vec2(1.0, 0.0), &p).norm();
        assert!((behind / ahead - 0.2).abs() < 1e-12);
    }

    #[test]
    fn body_force_acts_only_on_overlap() {
        let p = SocialForceParams {
            repulsion_strength: 0.0,
            body_stiffness: 10.0,
            ..Default::default()
        };
        let me = agent(0.0, 0.0, 0.0, 10.0, 1.0);
        let at = |x: f64| ObservableState {
            position: vec2(x, 0.0),
            velocity: Vec2::zeros(),
            radius: 0.3,
        };
        assert_eq!(
            repulsion_force(&me, &at(0.7), Vec2::zeros(), &p),
            Vec2::zeros()
        );
        assert!(
            (repulsion_force(&me, &at(0.5), Vec2::zeros(), &p) - vec2(-1.0, 0.0)).norm() < 1e-12
        );
    }

    #[test]
    fn reaches_goal_in_empty_world_and_stops_there() {
        let p = SocialForceParams::default();
        for v_pref in [0.5, 1.0, 3.0] {
            let mut a = [agent(-4.0, 1.0, 4.0, -2.0, v_pref)];
            run(&mut a, &p, 200);
            assert!(
                a[0].goal_distance() < 1e-3,
                "v_pref {v_pref}: {} m from goal",
                a[0].goal_distance()
            );
            assert!(
                a[0].velocity.norm() < 1e-3,
                "v_pref {v_pref}: still moving {}",
                a[0].velocity.norm()
            );
            // It stays: ten more steps do not move it away.
            let before = a[0].position;
            run(&mut a, &p, 10);
            assert!((a[0].position - before).norm() < 1e-3);
        }
    }

    #[test]
    fn does_not_orbit_the_goal() {
        // Arriving fast and sideways: the distance to the goal must settle, not cycle.
        let p = SocialForceParams::default();
        let mut a = [agent(0.0, -3.0, 0.0, 0.0, 3.0)];
        a[0].velocity = vec2(3.9, 0.0);
        run(&mut a, &p, 40);
        let mut max_late = 0.0_f64;
        for _ in 0..20 {
            run(&mut a, &p, 1);
            max_late = max_late.max(a[0].goal_distance());
        }
        assert!(max_late < 1e-2, "still {max_late} m from the goal late on");
    }

    #[test]
    fn head_on_pair_deflects_and_keeps_clear() {
        let p = SocialForceParams::default();
        // A 10 cm lateral offset: a normal encounter, not a perfectly symmetric deadlock.
        let mut pair = [
            agent(-4.0, 0.05, 4.0, 0.05, 1.0),
            agent(4.0, -0.05, -4.0, -0.05, 1.0),
        ];
        let min_gap = run(&mut pair, &p, 80);
        assert!(min_gap > 0.0, "overlapped: min surface gap {min_gap}");
        // Without forces the straight lines pass 0.1 m apart: gap 0.1 − 0.6 < 0. The agents
        // deflected sideways (y went beyond the start offset) and still arrived.
        for a in &pair {
            assert!(
                a.goal_distance() < 0.05,
                "did not arrive: {}",
                a.goal_distance()
            );
        }
        let mut pair = [
            agent(-4.0, 0.05, 4.0, 0.05, 1.0),
            agent(4.0, -0.05, -4.0, -0.05, 1.0),
        ];
        let mut max_lateral = 0.0_f64;
        for _ in 0..80 {
            run(&mut pair, &p, 1);
            max_lateral = max_lateral.max(pair[0].position.y - 0.05);
        }
        assert!(max_lateral > 0.2, "no deflection: {max_lateral}");
    }

    #[test]
    fn repulsion_increases_separation_over_no_force_case() {
        let with = SocialForceParams::default();
        let without = SocialForceParams {
            repulsion_strength: 0.0,
            ..Default::default()
        };
        let start = || {
            [
                agent(-4.0, 0.0, 4.0, 0.0, 1.0),
                agent(4.0, 0.0, -4.0, 0.0, 1.0),
            ]
        };
        let (mut a, mut b) = (start(), start());
        let gap_with = run(&mut a, &with, 40);
        let gap_without = run(&mut b, &without, 40);
        assert!(
            gap_with > gap_without + 0.5,
            "with {gap_with}, without {gap_without}"
        );
        assert!(gap_with > 0.0, "exact head-on still overlapped: {gap_with}");
    }

    #[test]
    fn symmetric_pair_stays_symmetric() {
        let p = SocialForceParams::default();
        let mut pair = [
            agent(-3.0, 0.2, 3.0, 0.2, 1.2),
            agent(3.0, -0.2, -3.0, -0.2, 1.2),
        ];
        for _ in 0..60 {
            run(&mut pair, &p, 1);
            assert!((pair[0].position + pair[1].position).norm() < 1e-9);
        }
    }

    #[test]
    fn coincident_agents_give_finite_output_and_separate() {
        let p = SocialForceParams::default();
        let a = agent(1.0, 1.0, 5.0, 1.0, 1.0);
        let b = agent(1.0, 1.0, -5.0, 1.0, 1.0);
        let va = compute_velocity(&a, &[b.observable()], &p, DT);
        let vb = compute_velocity(&b, &[a.observable()], &p, DT);
        assert!(va.iter().chain(vb.iter()).all(|c| c.is_finite()));
        // Step apart sideways: opposite lateral components.
        assert!(va.y * vb.y < 0.0, "{va} {vb}");
        // Same goal, same velocity, at the goal: still finite.
        let c = agent(0.0, 0.0, 0.0, 0.0, 1.0);
        let v = compute_velocity(&c, &[c.observable()], &p, DT);
        assert!(v.iter().all(|x| x.is_finite()));
    }

    proptest! {
        #[test]
        fn speed_never_exceeds_cap(
            x in -10.0..10.0f64, y in -10.0..10.0f64,
            gx in -10.0..10.0f64, gy in -10.0..10.0f64,
            vx in -5.0..5.0f64, vy in -5.0..5.0f64,
            v_pref in 0.1..3.0f64,
            others in proptest::collection::vec((-10.0..10.0f64, -10.0..10.0f64, -3.0..3.0f64, -3.0..3.0f64), 0..12),
        ) {
            let p = SocialForceParams::default();
            let mut me = agent(x, y, gx, gy, v_pref);
            me.velocity = vec2(vx, vy);
            let others: Vec<ObservableState> = others
                .into_iter()
                .map(|(ox, oy, ovx, ovy)| ObservableState { position: vec2(ox, oy), velocity: vec2(ovx, ovy), radius: 0.3 })
                .collect();
            let v = compute_velocity(&me, &others, &p, DT);
            prop_assert!(v.x.is_finite() && v.y.is_finite());
            prop_assert!(v.norm() <= v_pref * p.max_speed_factor * (1.0 + 1e-12));
        }
    }
}
