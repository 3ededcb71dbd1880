//! ORCA (Optimal Reciprocal Collision Avoidance), faithful to the RVO2 library
//! (van den Berg, Guy, Lin, Manocha, "Reciprocal n-body collision avoidance", ISRR 2011;
//! `Agent::computeNewVelocity`, `linearProgram1/2/3` of <https://github.com/snape/RVO2>).
//!
//! This module owns one agent's velocity choice among other *agents* (discs); it has no static
//! obstacles, no kd-tree and no integration: the caller (`world.rs` for ORCA humans,
//! `robot_policy.rs` for the ORCA robot) passes the neighbours' current observable states and
//! moves everyone afterwards, as RVO2's `doStep` does. It follows CrowdNav's use of RVO2: every
//! disc (self and neighbours) has radius `radius + radius_padding + safety_space` and the
//! maximum speed is the agent's `v_pref`.
//!
//! How it works:
//! 1. **Neighbours.** Of `others`, keep the `max_neighbors` nearest whose squared distance is
//!    below `neighbor_dist²`, sorted by squared distance. As RVO2's `insertAgentNeighbor`,
//!    once the list is full the search range shrinks to the farthest kept neighbour, and ties
//!    keep the earlier agent first.
//! 2. **One half-plane per neighbour.** The velocity obstacle `VO^τ` is the set of relative
//!    velocities that collide within the time horizon `τ`: a cone from the origin tangent to
//!    the disc of combined radius around the relative position, truncated by the "cut-off"
//!    circle of that disc scaled by `1/τ`. Let `u` be the smallest change of the current
//!    relative velocity that takes it to the boundary of `VO^τ`. Each agent takes half the
//!    responsibility (reciprocity), so the permitted velocities are the half-plane through
//!    `v + u/2` whose inward normal is `u` (an [`OrcaLine`]).
//! 3. **Already overlapping.** If the discs overlap, there is no cone; RVO2 then asks for
//!    separation within one `time_step`, using the cut-off circle of horizon `time_step`.
//! 4. **2-D linear program.** Find the velocity in the intersection of the half-planes and
//!    the max-speed disc closest to the preferred velocity, incrementally: keep the current
//!    optimum while it satisfies each new line; otherwise the new optimum lies on that line
//!    and is found by a 1-D program along it (`linear_program1`).
//! 5. **3-D fallback.** If the 1-D program on some line is infeasible (the crowd is too dense
//!    for any velocity to satisfy every half-plane), minimise instead the largest signed
//!    distance by which the velocity violates a half-plane, starting from the failed line
//!    (`linear_program3`). The result always stays inside the max-speed disc.
//!
//! All scratch (half-planes, neighbour list, projected half-planes) lives in [`OrcaSolver`]
//! and is reused, so a call allocates nothing once the buffers have grown.
//!
//! NOTE: as in RVO2, an *exactly* symmetric encounter deadlocks: when the relative velocity is
//! collinear with the relative position, the nearest boundary of `VO^τ` is the cut-off arc,
//! whose half-plane has no sideways component, so the pair slows to a stop face to face (an
//! evenly spaced circle of agents jams in a ring the same way). RVO2's examples perturb the
//! preferred velocities by ≤ 1e-4 m/s to avoid this; CrowdNav's scenarios add start noise.

use super::agent::{AgentState, ObservableState};
use crate::geometry::Vec2;
use serde::{Deserialize, Serialize};

/// RVO2's `RVO_EPSILON`: below this `|det|`, two line directions count as parallel.
const RVO_EPSILON: f64 = 1e-5;

/// ORCA parameters (RVO2 names; defaults of DESIGN §2 / CrowdNav).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrcaParams {
    /// Neighbours farther than this are ignored, m (default: `10`).
    pub neighbor_dist: f64,
    /// At most this many nearest neighbours are considered (default: `10`).
    pub max_neighbors: usize,
    /// Time horizon for other agents, s (default: `5`).
    pub time_horizon: f64,
    /// Extra clearance added to the agent's radius, m (default: `0`; the IL demonstrator uses `0.15`).
    pub safety_space: f64,
    /// Fixed radius padding as CrowdNav's `radius + 0.01`, m (default: `0.01`).
    pub radius_padding: f64,
}

impl Default for OrcaParams {
    fn default() -> Self {
        OrcaParams {
            neighbor_dist: 10.0,
            max_neighbors: 10,
            time_horizon: 5.0,
            safety_space: 0.0,
            radius_padding: 0.01,
        }
    }
}

impl OrcaParams {
    /// The disc radius ORCA plans with for an agent of physical radius `radius`, m
    /// (`radius + radius_padding + safety_space`, applied to self and neighbours alike as
    /// CrowdNav does).
    pub fn planning_radius(&self, radius: f64) -> f64 {
        radius + self.radius_padding + self.safety_space
    }
}

/// A directed line in velocity space, m/s; the permitted half-plane lies to its *left*.
///
/// A velocity `v` satisfies the line when `det(direction, point − v) ≤ 0`, and
/// `det(direction, point − v)` is the distance by which it violates it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrcaLine {
    /// A point on the line, m/s.
    pub point: Vec2,
    /// Unit direction of the line.
    pub direction: Vec2,
}

impl OrcaLine {
    /// Signed distance by which `v` lies on the forbidden (right) side, m/s; `≤ 0` is permitted.
    #[inline]
    pub fn violation(&self, v: &Vec2) -> f64 {
        det(&self.direction, &(self.point - v))
    }
}

/// What the linear programs optimise.
#[derive(Clone, Copy, Debug)]
enum Objective {
    /// The feasible velocity closest to this one (RVO2 `directionOpt = false`).
    Closest(Vec2),
    /// The feasible velocity farthest along this unit direction (RVO2 `directionOpt = true`).
    Direction(Vec2),
}

/// Reusable ORCA solver: holds only scratch buffers, so one per thread avoids allocation.
#[derive(Debug, Default, Clone)]
pub struct OrcaSolver {
    /// The ORCA half-planes of the last call, one per neighbour (nearest first).
    lines: Vec<OrcaLine>,
    /// `(squared distance, index into others)` of the kept neighbours, nearest first.
    neighbors: Vec<(f64, usize)>,
    /// Scratch of [`linear_program3`]: the half-planes projected onto one line.
    proj_lines: Vec<OrcaLine>,
}

impl OrcaSolver {
    /// A solver with empty scratch buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// The collision-free velocity closest to `pref_velocity` for `me` among `others`
    /// (their current velocities), with speed at most `me.v_pref`, m/s.
    ///
    /// `others` must not contain `me`. `time_step` (s, `> 0`) is only used when `me`
    /// already overlaps a neighbour. A neighbour with a non-finite position is ignored.
    pub fn compute_velocity(
        &mut self,
        me: &AgentState,
        others: &[ObservableState],
        pref_velocity: Vec2,
        params: &OrcaParams,
        time_step: f64,
    ) -> Vec2 {
        select_neighbors(&me.position, others, params, &mut self.neighbors);

        let my_radius = params.planning_radius(me.radius);
        let inv_time_horizon = 1.0 / params.time_horizon;
        let inv_time_step = 1.0 / time_step;
        self.lines.clear();
        for &(_, j) in &self.neighbors {
            let other = &others[j];
            let combined_radius = my_radius + params.planning_radius(other.radius);
            if let Some(line) =
                agent_line(me, other, combined_radius, inv_time_horizon, inv_time_step)
            {
                self.lines.push(line);
            }
        }

        let max_speed = me.v_pref;
        match linear_program2(&self.lines, max_speed, Objective::Closest(pref_velocity)) {
            Ok(v) => v,
            Err((failed, partial)) => linear_program3(
                &self.lines,
                failed,
                max_speed,
                partial,
                &mut self.proj_lines,
            ),
        }
    }

    /// The ORCA half-planes built by the last [`Self::compute_velocity`] call, nearest
    /// neighbour first (for debugging and visualisation).
    pub fn lines(&self) -> &[OrcaLine] {
        &self.lines
    }
}

/// CrowdNav's preferred velocity: toward the goal, unit length, or the raw vector within 1 m.
pub fn preferred_velocity(me: &AgentState) -> Vec2 {
    let v = me.goal - me.position;
    let n = v.norm();
    if n > 1.0 {
        v / n
    } else {
        v
    }
}

/// 2-D cross product `a.x·b.y − a.y·b.x` (RVO2's `det`).
#[inline]
fn det(a: &Vec2, b: &Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Fills `out` with the `max_neighbors` nearest of `others` within `neighbor_dist`, as
/// `(squared distance, index)` sorted nearest first.
///
/// Same result as RVO2's kd-tree query plus `insertAgentNeighbor` (insertion sort on the
/// squared distance; once full, the range shrinks to the farthest kept one), by brute force,
/// which is fastest for the ≤ 50 agents of a crowd scene.
fn select_neighbors(
    position: &Vec2,
    others: &[ObservableState],
    params: &OrcaParams,
    out: &mut Vec<(f64, usize)>,
) {
    out.clear();
    let max = params.max_neighbors;
    if max == 0 {
        return;
    }
    let mut range_sq = params.neighbor_dist * params.neighbor_dist;
    for (j, other) in others.iter().enumerate() {
        let dist_sq = (position - other.position).norm_squared();
        // NOTE: a NaN distance (corrupt neighbour) is ignored, as RVO2's `distSq < rangeSq`.
        if dist_sq >= range_sq || dist_sq.is_nan() {
            continue;
        }
        if out.len() < max {
            out.push((dist_sq, j));
        }
        // Shift farther entries up; when full this overwrites the farthest (which is
        // farther than `dist_sq`, since `dist_sq < range_sq` = its distance).
        let mut i = out.len() - 1;
        while i > 0 && dist_sq < out[i - 1].0 {
            out[i] = out[i - 1];
            i -= 1;
        }
        out[i] = (dist_sq, j);
        if out.len() == max {
            range_sq = out[max - 1].0;
        }
    }
}

/// The ORCA half-plane that `me` must respect with respect to `other`, or `None` when it is
/// undefined (both discs at the same place with the same velocity, where RVO2 would divide
/// by zero and return NaN).
///
/// `combined_radius` is the sum of both planning radii, m; `inv_time_horizon` and
/// `inv_time_step` are `1/τ` and `1/Δt`, 1/s.
fn agent_line(
    me: &AgentState,
    other: &ObservableState,
    combined_radius: f64,
    inv_time_horizon: f64,
    inv_time_step: f64,
) -> Option<OrcaLine> {
    let rel_pos = other.position - me.position;
    let rel_vel = me.velocity - other.velocity;
    let dist_sq = rel_pos.norm_squared();
    let combined_radius_sq = combined_radius * combined_radius;

    let (direction, u) = if dist_sq > combined_radius_sq {
        // No overlap yet. `w` goes from the centre of the cut-off circle (the neighbour's
        // disc scaled by 1/τ: relative velocities that collide exactly at t = τ) to the
        // current relative velocity.
        let w = rel_vel - rel_pos * inv_time_horizon;
        let w_len_sq = w.norm_squared();
        let dot = w.dot(&rel_pos);
        if dot < 0.0 && dot * dot > combined_radius_sq * w_len_sq {
            // `w` points back toward the origin, within the angle where the cut-off arc
            // (not a leg) is the nearest part of the boundary: push radially off the circle.
            let w_len = w_len_sq.sqrt();
            let unit_w = w / w_len;
            let direction = Vec2::new(unit_w.y, -unit_w.x);
            (
                direction,
                unit_w * (combined_radius * inv_time_horizon - w_len),
            )
        } else {
            // Nearest boundary is a leg of the cone: the tangent from the origin to the
            // disc, i.e. `rel_pos` rotated by ±asin(r/|p|) and normalised. Which leg depends
            // on which side of `rel_pos` the relative velocity lies.
            let leg = (dist_sq - combined_radius_sq).sqrt();
            let direction = if det(&rel_pos, &w) > 0.0 {
                // Left leg (rotate counter-clockwise).
                Vec2::new(
                    rel_pos.x * leg - rel_pos.y * combined_radius,
                    rel_pos.x * combined_radius + rel_pos.y * leg,
                ) / dist_sq
            } else {
                // Right leg (rotate clockwise), reversed so the permitted side is on the
                // left. NOTE: the exactly head-on case (det = 0) lands here for both agents,
                // so each veers to its own right and they pass consistently.
                -Vec2::new(
                    rel_pos.x * leg + rel_pos.y * combined_radius,
                    -rel_pos.x * combined_radius + rel_pos.y * leg,
                ) / dist_sq
            };
            // Project the relative velocity onto the leg; `u` is the step to it.
            (direction, direction * rel_vel.dot(&direction) - rel_vel)
        }
    } else {
        // Already overlapping: demand separation within one time step, i.e. project on the
        // cut-off circle of horizon Δt.
        let w = rel_vel - rel_pos * inv_time_step;
        let w_len = w.norm();
        if w_len <= 0.0 || !w_len.is_finite() {
            return None;
        }
        let unit_w = w / w_len;
        let direction = Vec2::new(unit_w.y, -unit_w.x);
        (
            direction,
            unit_w * (combined_radius * inv_time_step - w_len),
        )
    };
    // Reciprocity: this agent takes half of the change `u`.
    Some(OrcaLine {
        point: me.velocity + u * 0.5,
        direction,
    })
}

/// Optimum of `objective` on line `lines[line_no]`, inside the disc of `radius` and
/// satisfying `lines[..line_no]`; `None` when that segment is empty (RVO2 `linearProgram1`).
fn linear_program1(
    lines: &[OrcaLine],
    line_no: usize,
    radius: f64,
    objective: Objective,
) -> Option<Vec2> {
    let line = &lines[line_no];
    // Intersect the line `point + t·direction` with the speed disc: |point + t·d|² = r².
    let dot = line.point.dot(&line.direction);
    let discriminant = dot * dot + radius * radius - line.point.norm_squared();
    if discriminant < 0.0 {
        // The max-speed circle misses this line entirely.
        return None;
    }
    let sqrt_disc = discriminant.sqrt();
    let mut t_left = -dot - sqrt_disc;
    let mut t_right = -dot + sqrt_disc;

    // Each earlier half-plane cuts the parameter interval from one side.
    for prev in &lines[..line_no] {
        let denominator = det(&line.direction, &prev.direction);
        let numerator = det(&prev.direction, &(line.point - prev.point));
        if denominator.abs() <= RVO_EPSILON {
            // (Almost) parallel: either the whole line is permitted by `prev`, or none of it.
            if numerator < 0.0 {
                return None;
            }
            continue;
        }
        let t = numerator / denominator;
        if denominator >= 0.0 {
            // `prev` bounds this line on the right.
            t_right = t_right.min(t);
        } else {
            // `prev` bounds this line on the left.
            t_left = t_left.max(t);
        }
        if t_left > t_right {
            return None;
        }
    }

    // Non-finite input (a broken odometry driver's 1e300 velocity overflows the lines) leaves
    // no interval: infeasible, never a panic in `clamp`.
    if t_left.is_nan() || t_right.is_nan() {
        return None;
    }
    let t = match objective {
        // Farthest along the direction: one extreme of the interval.
        Objective::Direction(d) if d.dot(&line.direction) > 0.0 => t_right,
        Objective::Direction(_) => t_left,
        // Closest point: project the target onto the line and clamp into the interval.
        Objective::Closest(v) => line.direction.dot(&(v - line.point)).clamp(t_left, t_right),
    };
    Some(line.point + line.direction * t)
}

/// Optimum of `objective` inside the disc of `radius` and all half-planes (RVO2
/// `linearProgram2`, incremental in line order).
///
/// `Err((i, v))` when line `i` cannot be satisfied together with `lines[..i]`; `v` is the
/// optimum over `lines[..i]`, the starting point of [`linear_program3`].
fn linear_program2(
    lines: &[OrcaLine],
    radius: f64,
    objective: Objective,
) -> Result<Vec2, (usize, Vec2)> {
    // Optimum of the disc alone.
    let mut result = match objective {
        // The direction is of unit length here.
        Objective::Direction(d) => d * radius,
        Objective::Closest(v) if v.norm_squared() > radius * radius => v.normalize() * radius,
        Objective::Closest(v) => v,
    };
    for (i, line) in lines.iter().enumerate() {
        if line.violation(&result) > 0.0 {
            // The old optimum violates line i, so the new one lies on line i.
            match linear_program1(lines, i, radius, objective) {
                Some(v) => result = v,
                None => return Err((i, result)),
            }
        }
    }
    Ok(result)
}

/// Velocity inside the disc of `radius` that minimises the largest violation of `lines`,
/// starting from `result`, the optimum of `lines[..begin_line]` (RVO2 `linearProgram3`
/// with no obstacle lines).
///
/// This is a 3-D linear program in `(v, d)`, minimise `d` with every line shifted by `d`,
/// solved line by line: when line `i` is violated by more than the current `d`, the optimum
/// lies where line `i` is violated exactly as much as some earlier one, i.e. on the
/// bisectors of line `i` with each earlier line (`proj_lines`); a 2-D program on those
/// bisectors, pushing as far as possible into line `i`'s permitted side, finds it.
fn linear_program3(
    lines: &[OrcaLine],
    begin_line: usize,
    radius: f64,
    mut result: Vec2,
    proj_lines: &mut Vec<OrcaLine>,
) -> Vec2 {
    let mut distance = 0.0;
    for (i, line) in lines.iter().enumerate().skip(begin_line) {
        if line.violation(&result) <= distance {
            continue;
        }
        proj_lines.clear();
        for prev in &lines[..i] {
            let determinant = det(&line.direction, &prev.direction);
            let point = if determinant.abs() <= RVO_EPSILON {
                if line.direction.dot(&prev.direction) > 0.0 {
                    // Same direction: `prev` never binds tighter than `line` on the bisector.
                    continue;
                }
                // Opposite directions: the bisector is midway between them.
                (line.point + prev.point) * 0.5
            } else {
                // Where the two lines cross.
                let s = det(&prev.direction, &(line.point - prev.point)) / determinant;
                line.point + line.direction * s
            };
            // NOTE: the two unit directions are not equal here (that case was skipped
            // above), so their difference is non-zero and normalises to a finite vector.
            let direction = (prev.direction - line.direction).normalize();
            proj_lines.push(OrcaLine { point, direction });
        }
        // Push toward the permitted side of line i (its left normal).
        let inward = Vec2::new(-line.direction.y, line.direction.x);
        // A failure is only floating-point error (the old result is feasible by
        // construction); RVO2 then keeps the old result.
        if let Ok(v) = linear_program2(proj_lines, radius, Objective::Direction(inward)) {
            result = v;
        }
        distance = line.violation(&result);
    }
    result
}

// The tests live in their own file to keep this one under the 800-line cap.
#[cfg(test)]
mod tests;
