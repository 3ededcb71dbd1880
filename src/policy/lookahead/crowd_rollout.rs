//! The crowd's motion over the collision horizon as ORCA among the observed humans: each
//! human keeps its current velocity as its preference and its speed as its cap, and dodges the
//! others (the robot is invisible to them, as in training and in the paper's tests).
//!
//! Why: the constant-velocity horizon cannot see a human swerve; most collisions of the
//! learned policies came after at most one close step, from humans dodging each other into
//! the robot's way (docs/decisions.md). Observable-only, so a robot can run it too.

use crate::geometry::{time_to_contact, Vec2};
use crate::sim::{AgentState, ObservableState, OrcaParams, OrcaSolver};

/// Positions of the humans at each step of a roll-out, reused between decisions.
#[derive(Clone, Debug, Default)]
pub struct CrowdRollout {
    /// `positions[k][i]`: human i after k steps (k = 0: now).
    positions: Vec<Vec<Vec2>>,
    radii: Vec<f64>,
    dt: f64,
    solver: OrcaSolver,
    states: Vec<ObservableState>,
    others: Vec<ObservableState>,
    velocities: Vec<Vec2>,
}

impl CrowdRollout {
    /// Starts a roll-out of `humans` over `steps` steps of `dt` s: their radii and states.
    fn start(&mut self, humans: &[ObservableState], dt: f64, steps: usize) {
        self.dt = dt;
        self.radii.clear();
        self.radii.extend(humans.iter().map(|h| h.radius));
        self.states.clear();
        self.states.extend_from_slice(humans);
        self.positions.resize_with(steps + 1, Vec::new);
    }

    /// Records the states' positions as step `k`.
    fn record(&mut self, k: usize) {
        let (positions, states) = (&mut self.positions[k], &self.states);
        positions.clear();
        positions.extend(states.iter().map(|h| h.position));
    }

    /// Rolls `humans` forward `steps` steps of `dt` s.
    pub fn run(&mut self, humans: &[ObservableState], dt: f64, steps: usize) {
        let params = OrcaParams::default();
        self.start(humans, dt, steps);
        for k in 0..=steps {
            self.record(k);
            if k == steps {
                break;
            }
            self.velocities.clear();
            for (i, h) in self.states.iter().enumerate() {
                self.others.clear();
                self.others.extend(
                    self.states
                        .iter()
                        .enumerate()
                        .filter(|(j, _)| *j != i)
                        .map(|(_, o)| *o),
                );
                let speed = h.velocity.norm();
                let me = AgentState {
                    position: h.position,
                    velocity: h.velocity,
                    radius: h.radius,
                    goal: h.position + h.velocity,
                    v_pref: speed,
                    heading: 0.0,
                };
                let v = if speed > 1e-9 {
                    self.solver
                        .compute_velocity(&me, &self.others, h.velocity, &params, dt)
                } else {
                    Vec2::zeros()
                };
                // ORCA's answer is finite for finite input; anything else keeps the velocity.
                self.velocities.push(if v.x.is_finite() && v.y.is_finite() {
                    v
                } else {
                    h.velocity
                });
            }
            for (h, v) in self.states.iter_mut().zip(&self.velocities) {
                h.velocity = *v;
                h.position += v * dt;
            }
        }
    }

    /// Rolls `humans` forward `steps` steps of `dt` s, each speeding up along its heading at
    /// its rate in `along` (m/s², ≥ 0) up to `cap` m/s, then holding that speed: the paths of
    /// humans still accelerating (a Social Force human needs about a second to reach its
    /// preferred speed).
    pub fn run_speeding_up(
        &mut self,
        humans: &[ObservableState],
        along: &[f64],
        cap: f64,
        dt: f64,
        steps: usize,
    ) {
        self.start(humans, dt, steps);
        for k in 0..=steps {
            self.record(k);
            if k == steps {
                break;
            }
            for (h, a) in self.states.iter_mut().zip(along) {
                let speed = h.velocity.norm();
                let faster = (speed + a * dt).min(cap.max(speed));
                let v = if speed > 1e-9 {
                    h.velocity * (faster / speed)
                } else {
                    h.velocity
                };
                h.position += (h.velocity + v) * (0.5 * dt);
                h.velocity = v;
            }
        }
    }

    /// The first time within `horizon` s at which a disc of `radius` starting at `position` and
    /// moving at `velocity` comes within `margin(i)` of rolled-out human i, or `None`.
    pub fn first_contact(
        &self,
        position: &Vec2,
        velocity: &Vec2,
        radius: f64,
        margin: impl Fn(usize) -> f64,
        horizon: f64,
    ) -> Option<f64> {
        let mut first: Option<f64> = None;
        for i in 0..self.radii.len() {
            let reach = self.radii[i] + radius + margin(i);
            for k in 0..self.positions.len().saturating_sub(1) {
                let t0 = k as f64 * self.dt;
                if t0 > horizon || first.is_some_and(|f| f <= t0) {
                    break;
                }
                let (h0, h1) = (self.positions[k][i], self.positions[k + 1][i]);
                let robot = position + velocity * t0;
                let rel_vel = (h1 - h0) / self.dt - velocity;
                let limit = self.dt.min(horizon - t0);
                if let Some(t) = time_to_contact(&(h0 - robot), &rel_vel, reach, limit) {
                    first = Some(first.map_or(t0 + t, |f| f.min(t0 + t)));
                    break;
                }
            }
        }
        first
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::human;

    #[test]
    fn a_lone_human_walks_on_and_two_on_a_collision_course_swerve() {
        let mut r = CrowdRollout::default();
        r.run(&[human((0.0, 0.0), (1.0, 0.0))], 0.25, 8);
        assert!((r.positions[8][0] - Vec2::new(2.0, 0.0)).norm() < 1e-9);
        // Head on, 4 m apart: at constant velocity they would meet at x = 0 after 2 s.
        r.run(
            &[
                human((-2.0, 0.01), (1.0, 0.0)),
                human((2.0, -0.01), (-1.0, 0.0)),
            ],
            0.25,
            12,
        );
        for k in 0..=12 {
            let d = (r.positions[k][0] - r.positions[k][1]).norm();
            assert!(d > 0.6 - 1e-6, "step {k}: {d}");
        }
        assert!(r.positions[12][0].y > 0.1 && r.positions[12][1].y < -0.1);
    }

    #[test]
    fn a_human_speeding_up_reaches_the_cap_and_holds_it() {
        let mut r = CrowdRollout::default();
        let h = [human((0.0, 0.0), (1.0, 0.0)), human((0.0, 5.0), (0.0, 0.0))];
        r.run_speeding_up(&h, &[2.0, 2.0], 2.0, 0.25, 8);
        // 1 → 2 m/s over 0.5 s (x = 0.75), then 2 m/s for 1.5 s
        assert!(
            (r.positions[2][0].x - 0.75).abs() < 1e-9,
            "{:?}",
            r.positions[2][0]
        );
        assert!(
            (r.positions[8][0].x - 3.75).abs() < 1e-9,
            "{:?}",
            r.positions[8][0]
        );
        assert!(r.positions[8][0].y.abs() < 1e-12);
        // a standing human has no heading to speed up along
        assert_eq!(r.positions[8][1], Vec2::new(0.0, 5.0));
        // a cap below the present speed does not slow anyone down
        r.run_speeding_up(&h[..1], &[2.0], 0.5, 0.25, 4);
        assert!((r.positions[4][0].x - 1.0).abs() < 1e-9);
    }

    #[test]
    fn contacts_follow_the_rolled_out_paths() {
        let mut r = CrowdRollout::default();
        // Human 0 walks down x = 0.5, human 1 comes from the right along y = 0.5: at constant
        // velocity they meet at (0.5, 0.5) after 1.5 s; rolled out, human 0 leaves x = 0.5.
        let humans = [
            human((0.5, 2.0), (0.0, -1.0)),
            human((2.0, 0.5), (-1.0, 0.0)),
        ];
        r.run(&humans, 0.25, 16);
        let d = (r.positions[6][0] - r.positions[6][1]).norm();
        assert!(d > 0.6 - 1e-6, "{d}");
        assert!(
            (r.positions[16][0].x - 0.5).abs() > 0.05,
            "{:?}",
            r.positions[16][0]
        );
        let still = Vec2::zeros();
        // Far from everyone: no contact.
        assert!(r
            .first_contact(&Vec2::new(-5.0, -5.0), &still, 0.3, |_| 0.2, 4.0)
            .is_none());
        // Where human 0 starts: contact at once.
        assert_eq!(
            r.first_contact(&Vec2::new(0.5, 2.0), &still, 0.3, |_| 0.0, 4.0),
            Some(0.0)
        );
        // On human 0's rolled-out path two seconds ahead, standing still: contact near 2 s,
        // and none within a 1 s horizon.
        let ahead = r.positions[8][0];
        let t = r.first_contact(&ahead, &still, 0.3, |_| 0.0, 4.0).unwrap();
        assert!(t > 1.0 && t <= 2.0 + 1e-9, "{t}");
        assert!(r.first_contact(&ahead, &still, 0.3, |_| 0.0, 1.0).is_none());
    }
}
