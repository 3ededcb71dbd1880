//! The agent-centric joint state (eq. 1–4) and its batching into network input.
//!
//! Owns the world → agent-centric transform (CrowdNav's `rotate`) and the batch layout of
//! [`StateBatch`]; it knows nothing of networks beyond that layout.
//!
//! How it works:
//! 1. the frame: origin at the robot, x axis toward the robot's goal (`rot = atan2(g − p)`;
//!    a robot exactly at its goal keeps the world x axis);
//! 2. δr = [d_g, v_pref, v_x, v_y, r] with the velocity rotated into that frame;
//! 3. δh = [p_x, p_y, v_x, v_y, r_m, d_m, r_m + r] per human, position and velocity rotated,
//!    d_m the centre distance robot–human;
//! 4. humans sorted by decreasing d_m (the closest last; ties keep observation order);
//! 5. batches pad with zero humans at the FRONT up to the largest N, so the closest human is
//!    always at index N − 1, and the mask marks real humans with 1.0.
//!
//! Performance note: [`BatchBuilder`] keeps its host buffers between decisions; the lookahead
//! fills it with 81 states per decision without allocating on the Rust side.

use super::nets::{StateBatch, HUMAN_DIM, ROBOT_DIM};
use crate::sim::{AgentState, ObservableState};
use serde::{Deserialize, Serialize};
use tch::Tensor;

/// Length of δr (same as [`ROBOT_DIM`], as a `usize`).
pub const ROBOT_STATE_LEN: usize = ROBOT_DIM as usize;
/// Length of δh (same as [`HUMAN_DIM`], as a `usize`).
pub const HUMAN_STATE_LEN: usize = HUMAN_DIM as usize;

/// An input that cannot become a joint state.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StateError {
    /// The robot state held a NaN or an infinity.
    #[error("non-finite robot state")]
    NonFiniteRobot,
    /// A human's observable state held a NaN or an infinity.
    #[error("non-finite state of human {index}")]
    NonFiniteHuman {
        /// Index of the human in the input slice.
        index: usize,
    },
    /// More humans than the batch was sized for.
    #[error("{count} humans do not fit a batch sized for {capacity}")]
    TooManyHumans {
        /// Humans given.
        count: usize,
        /// Humans per state the batch holds.
        capacity: usize,
    },
}

/// Agent-centric joint state of one time step (eq. 3–4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    /// δr = [d_g, v_pref, v_x, v_y, r] (m, m/s, m/s, m/s, m).
    pub robot: [f32; ROBOT_STATE_LEN],
    /// δh per human = [p_x, p_y, v_x, v_y, r_m, d_m, r_m + r] (m, m/s), sorted by decreasing
    /// d_m: the closest human last.
    pub humans: Vec<[f32; HUMAN_STATE_LEN]>,
}

/// The agent-centric frame of one robot state: origin and rotation.
#[derive(Clone, Copy, Debug)]
struct Frame {
    origin_x: f64,
    origin_y: f64,
    cos: f64,
    sin: f64,
}

impl Frame {
    fn of(robot: &AgentState) -> (Frame, f64) {
        let dx = robot.goal.x - robot.position.x;
        let dy = robot.goal.y - robot.position.y;
        let d_g = dx.hypot(dy);
        let rot = dy.atan2(dx);
        (
            Frame {
                origin_x: robot.position.x,
                origin_y: robot.position.y,
                cos: rot.cos(),
                sin: rot.sin(),
            },
            d_g,
        )
    }

    /// Rotates a world-frame vector into the frame (no translation).
    #[inline]
    fn rotate(&self, x: f64, y: f64) -> (f64, f64) {
        (x * self.cos + y * self.sin, y * self.cos - x * self.sin)
    }
}

fn robot_features(robot: &AgentState) -> (Frame, [f32; ROBOT_STATE_LEN]) {
    let (frame, d_g) = Frame::of(robot);
    let (vx, vy) = frame.rotate(robot.velocity.x, robot.velocity.y);
    (
        frame,
        [
            d_g as f32,
            robot.v_pref as f32,
            vx as f32,
            vy as f32,
            robot.radius as f32,
        ],
    )
}

fn human_features(
    frame: &Frame,
    robot_radius: f64,
    h: &ObservableState,
) -> ([f32; HUMAN_STATE_LEN], f64) {
    let rx = h.position.x - frame.origin_x;
    let ry = h.position.y - frame.origin_y;
    let (px, py) = frame.rotate(rx, ry);
    let (vx, vy) = frame.rotate(h.velocity.x, h.velocity.y);
    let d = rx.hypot(ry);
    let features = [
        px as f32,
        py as f32,
        vx as f32,
        vy as f32,
        h.radius as f32,
        d as f32,
        (h.radius + robot_radius) as f32,
    ];
    (features, d)
}

fn observable_is_finite(h: &ObservableState) -> bool {
    h.position.iter().all(|v| v.is_finite())
        && h.velocity.iter().all(|v| v.is_finite())
        && h.radius.is_finite()
}

fn check_finite(robot: &AgentState, humans: &[ObservableState]) -> Result<(), StateError> {
    if !robot.is_finite() {
        return Err(StateError::NonFiniteRobot);
    }
    match humans.iter().position(|h| !observable_is_finite(h)) {
        Some(index) => Err(StateError::NonFiniteHuman { index }),
        None => Ok(()),
    }
}

/// Sorts `keyed` = (distance, input index) by decreasing distance; ties keep input order.
fn sort_far_to_near(keyed: &mut [(f64, usize)]) {
    // `total_cmp` is a total order; the inputs are finite (checked), so it is the usual one.
    keyed.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
}

impl JointState {
    /// The joint state of `robot` (world frame) among `humans` (world frame); rejects
    /// non-finite input.
    pub fn new(robot: &AgentState, humans: &[ObservableState]) -> Result<JointState, StateError> {
        Self::with_order(robot, humans).map(|(state, _)| state)
    }

    /// As [`JointState::new`], also returning `order`: `order[k]` is the index in `humans` of
    /// the human at sorted position `k` (to map per-human outputs back to the observation).
    pub fn with_order(
        robot: &AgentState,
        humans: &[ObservableState],
    ) -> Result<(JointState, Vec<usize>), StateError> {
        check_finite(robot, humans)?;
        let (frame, robot_state) = robot_features(robot);
        let rows: Vec<([f32; HUMAN_STATE_LEN], f64)> = humans
            .iter()
            .map(|h| human_features(&frame, robot.radius, h))
            .collect();
        let mut keyed: Vec<(f64, usize)> = rows.iter().enumerate().map(|(i, r)| (r.1, i)).collect();
        sort_far_to_near(&mut keyed);
        let order: Vec<usize> = keyed.iter().map(|k| k.1).collect();
        let sorted = order.iter().map(|&i| rows[i].0).collect();
        Ok((
            JointState {
                robot: robot_state,
                humans: sorted,
            },
            order,
        ))
    }

    /// Number of humans.
    pub fn num_humans(&self) -> usize {
        self.humans.len()
    }

    /// Whether every value is finite (always true for states built by [`JointState::new`]).
    pub fn is_finite(&self) -> bool {
        self.robot.iter().all(|v| v.is_finite())
            && self.humans.iter().flatten().all(|v| v.is_finite())
    }

    /// Stacks `states` into one batch: N = the largest human count, smaller states padded with
    /// zero humans at the front (closest stays last), mask 0.0 on padding.
    pub fn to_batch(states: &[JointState]) -> StateBatch {
        let n = states.iter().map(JointState::num_humans).max().unwrap_or(0);
        let mut builder = BatchBuilder::new();
        builder.begin(n);
        for state in states {
            builder.push_state(state);
        }
        builder.to_batch()
    }
}

/// Reusable host buffers for a batch of joint states with a fixed N: the lookahead's fast
/// path (fill, convert, repeat; the buffers keep their capacity).
///
/// Each pushed state is transformed, sorted and front-padded in place; its sort order is
/// kept so that per-human outputs (attention) can be mapped back to the input order.
#[derive(Clone, Debug, Default)]
pub struct BatchBuilder {
    capacity: usize,
    len: usize,
    robot: Vec<f32>,
    humans: Vec<f32>,
    mask: Vec<f32>,
    /// `order[b·N + k]` = input index of the human in slot k of state b (`usize::MAX` = padding).
    order: Vec<usize>,
    keyed: Vec<(f64, usize)>,
    rows: Vec<[f32; HUMAN_STATE_LEN]>,
}

/// Marks a padding slot in [`BatchBuilder::order`].
const PADDING: usize = usize::MAX;

impl BatchBuilder {
    /// An empty builder (call [`BatchBuilder::begin`] before pushing).
    pub fn new() -> Self {
        Self::default()
    }

    /// Starts a new batch whose states hold `n_humans` human slots each.
    pub fn begin(&mut self, n_humans: usize) {
        self.capacity = n_humans;
        self.len = 0;
        self.robot.clear();
        self.humans.clear();
        self.mask.clear();
        self.order.clear();
    }

    /// Number of states pushed since [`BatchBuilder::begin`].
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no state was pushed yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Human slots per state (N).
    pub fn num_slots(&self) -> usize {
        self.capacity
    }

    /// Appends the joint state of `robot` among `humans` (world frame). Rejects non-finite
    /// input and more humans than [`BatchBuilder::num_slots`].
    pub fn push(
        &mut self,
        robot: &AgentState,
        humans: &[ObservableState],
    ) -> Result<(), StateError> {
        if humans.len() > self.capacity {
            return Err(StateError::TooManyHumans {
                count: humans.len(),
                capacity: self.capacity,
            });
        }
        check_finite(robot, humans)?;
        let (frame, robot_state) = robot_features(robot);
        self.rows.clear();
        self.keyed.clear();
        for (i, h) in humans.iter().enumerate() {
            let (row, d) = human_features(&frame, robot.radius, h);
            self.rows.push(row);
            self.keyed.push((d, i));
        }
        sort_far_to_near(&mut self.keyed);
        self.robot.extend_from_slice(&robot_state);
        let pad = self.capacity - humans.len();
        self.pad(pad);
        for &(_, i) in &self.keyed {
            self.humans.extend_from_slice(&self.rows[i]);
            self.mask.push(1.0);
            self.order.push(i);
        }
        self.len += 1;
        Ok(())
    }

    /// Appends an already built joint state (its humans are already sorted). Truncating is
    /// never done: `state` must hold at most [`BatchBuilder::num_slots`] humans, else it is
    /// skipped and `false` returned.
    pub fn push_state(&mut self, state: &JointState) -> bool {
        if state.humans.len() > self.capacity {
            return false;
        }
        self.robot.extend_from_slice(&state.robot);
        self.pad(self.capacity - state.humans.len());
        for (k, row) in state.humans.iter().enumerate() {
            self.humans.extend_from_slice(row);
            self.mask.push(1.0);
            self.order.push(k);
        }
        self.len += 1;
        true
    }

    fn pad(&mut self, slots: usize) {
        self.humans
            .resize(self.humans.len() + slots * HUMAN_STATE_LEN, 0.0);
        self.mask.resize(self.mask.len() + slots, 0.0);
        self.order.resize(self.order.len() + slots, PADDING);
    }

    /// Input index of the human in each slot of state `b` (`None` for padding slots), or an
    /// empty iterator if `b` is out of range.
    pub fn order(&self, b: usize) -> impl Iterator<Item = Option<usize>> + '_ {
        let slots = if b < self.len {
            &self.order[b * self.capacity..(b + 1) * self.capacity]
        } else {
            &[]
        };
        slots.iter().map(|&i| (i != PADDING).then_some(i))
    }

    /// The joint state `b` as pushed (padding dropped), or `None` if out of range.
    pub fn joint_state(&self, b: usize) -> Option<JointState> {
        if b >= self.len {
            return None;
        }
        let mut robot = [0.0; ROBOT_STATE_LEN];
        robot.copy_from_slice(&self.robot[b * ROBOT_STATE_LEN..(b + 1) * ROBOT_STATE_LEN]);
        let mut humans = Vec::with_capacity(self.capacity);
        for k in 0..self.capacity {
            let slot = b * self.capacity + k;
            if self.mask[slot] > 0.5 {
                let mut row = [0.0; HUMAN_STATE_LEN];
                row.copy_from_slice(
                    &self.humans[slot * HUMAN_STATE_LEN..(slot + 1) * HUMAN_STATE_LEN],
                );
                humans.push(row);
            }
        }
        Some(JointState { robot, humans })
    }

    /// Copies the buffers into a [`StateBatch`] (`[B, 5]`, `[B, N, 7]`, `[B, N]`, f32, CPU).
    pub fn to_batch(&self) -> StateBatch {
        let b = self.len as i64;
        let n = self.capacity as i64;
        StateBatch {
            robot: Tensor::from_slice(&self.robot).view([b, ROBOT_DIM]),
            humans: Tensor::from_slice(&self.humans).view([b, n, HUMAN_DIM]),
            mask: Tensor::from_slice(&self.mask).view([b, n]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::testutil::{agent as robot_at, human_with_radius as human};

    fn close(a: &[f32], b: &[f32]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-5, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn rotation_into_a_diagonal_goal_frame_matches_hand_values() {
        // Robot at (1, 1) with goal at (4, 5): d_g = 5, x axis along (0.6, 0.8).
        let robot = robot_at((1.0, 1.0), (1.0, 0.0), (4.0, 5.0));
        // Human at (1, 3): relative (0, 2) → x' = 0·0.6 + 2·0.8 = 1.6, y' = 2·0.6 − 0 = 1.2.
        // Its velocity (0, −1) → (−0.8, −0.6).
        let h = human((1.0, 3.0), (0.0, -1.0), 0.25);
        let s = JointState::new(&robot, &[h]).unwrap();
        // Robot velocity (1, 0) → (0.6, −0.8).
        close(&s.robot, &[5.0, 1.0, 0.6, -0.8, 0.3]);
        close(&s.humans[0], &[1.6, 1.2, -0.8, -0.6, 0.25, 2.0, 0.55]);
    }

    #[test]
    fn goal_straight_ahead_keeps_a_human_on_the_goal_line_on_x() {
        // Goal along −y: a human between robot and goal lies on +x in the agent frame.
        let robot = robot_at((0.0, 0.0), (0.0, -1.0), (0.0, -4.0));
        let s = JointState::new(&robot, &[human((0.0, -2.0), (0.0, 1.0), 0.3)]).unwrap();
        close(&s.robot, &[4.0, 1.0, 1.0, 0.0, 0.3]);
        close(&s.humans[0], &[2.0, 0.0, -1.0, 0.0, 0.3, 2.0, 0.6]);
    }

    #[test]
    fn humans_are_sorted_far_to_near_with_the_closest_last() {
        let robot = robot_at((0.0, 0.0), (0.0, 0.0), (5.0, 0.0));
        let humans = [
            human((1.0, 0.0), (0.0, 0.0), 0.3),
            human((0.0, 3.0), (0.0, 0.0), 0.3),
            human((-2.0, 0.0), (0.0, 0.0), 0.3),
        ];
        let (s, order) = JointState::with_order(&robot, &humans).unwrap();
        assert_eq!(order, vec![1, 2, 0]);
        let d: Vec<f32> = s.humans.iter().map(|h| h[5]).collect();
        close(&d, &[3.0, 2.0, 1.0]);
    }

    #[test]
    fn robot_at_its_goal_keeps_the_world_axes() {
        let robot = robot_at((2.0, 2.0), (0.0, 0.5), (2.0, 2.0));
        let s = JointState::new(&robot, &[human((3.0, 2.0), (0.0, 0.0), 0.3)]).unwrap();
        close(&s.robot, &[0.0, 1.0, 0.0, 0.5, 0.3]);
        close(&s.humans[0][..2], &[1.0, 0.0]);
    }

    #[test]
    fn non_finite_input_is_rejected() {
        let mut robot = robot_at((0.0, 0.0), (0.0, 0.0), (1.0, 0.0));
        let bad = human((f64::NAN, 0.0), (0.0, 0.0), 0.3);
        let ok = human((1.0, 0.0), (0.0, 0.0), 0.3);
        assert_eq!(
            JointState::new(&robot, &[ok, bad]),
            Err(StateError::NonFiniteHuman { index: 1 })
        );
        robot.velocity.x = f64::INFINITY;
        assert_eq!(
            JointState::new(&robot, &[ok]),
            Err(StateError::NonFiniteRobot)
        );
        let mut b = BatchBuilder::new();
        b.begin(2);
        assert!(b.push(&robot, &[ok]).is_err());
        assert!(b.is_empty());
    }

    #[test]
    fn batch_pads_at_the_front_and_masks_padding() {
        let robot = robot_at((0.0, 0.0), (0.0, 0.0), (5.0, 0.0));
        let one = JointState::new(&robot, &[human((1.0, 0.0), (0.0, 0.0), 0.3)]).unwrap();
        let three = JointState::new(
            &robot,
            &[
                human((2.0, 0.0), (0.0, 0.0), 0.3),
                human((3.0, 0.0), (0.0, 0.0), 0.3),
                human((4.0, 0.0), (0.0, 0.0), 0.3),
            ],
        )
        .unwrap();
        let empty = JointState::new(&robot, &[]).unwrap();
        let batch = JointState::to_batch(&[one, three, empty]);
        assert_eq!(batch.robot.size(), vec![3, 5]);
        assert_eq!(batch.humans.size(), vec![3, 3, 7]);
        let mask: Vec<f32> = Vec::try_from(batch.mask.flatten(0, -1)).unwrap();
        assert_eq!(mask, vec![0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
        let d: Vec<f32> = Vec::try_from(batch.humans.select(2, 5).flatten(0, -1)).unwrap();
        assert_eq!(d, vec![0.0, 0.0, 1.0, 4.0, 3.0, 2.0, 0.0, 0.0, 0.0]);
        let pad_row: Vec<f32> = Vec::try_from(batch.humans.get(0).get(0)).unwrap();
        assert_eq!(pad_row, vec![0.0; 7]);
    }

    #[test]
    fn batch_of_no_humans_has_an_empty_human_axis() {
        let robot = robot_at((0.0, 0.0), (0.0, 0.0), (5.0, 0.0));
        let s = JointState::new(&robot, &[]).unwrap();
        let batch = JointState::to_batch(&[s.clone(), s]);
        assert_eq!(batch.humans.size(), vec![2, 0, 7]);
        assert_eq!(batch.mask.size(), vec![2, 0]);
    }

    #[test]
    fn builder_matches_joint_state_and_keeps_the_order() {
        let robot = robot_at((0.5, -1.0), (0.3, 0.2), (-2.0, 3.0));
        let humans = [
            human((1.0, 0.0), (0.1, 0.0), 0.3),
            human((-3.0, 2.0), (0.0, 0.4), 0.2),
        ];
        let (state, order) = JointState::with_order(&robot, &humans).unwrap();
        let mut b = BatchBuilder::new();
        b.begin(4);
        b.push(&robot, &humans).unwrap();
        b.push(&robot, &humans[..1]).unwrap();
        assert_eq!(b.len(), 2);
        assert_eq!(b.joint_state(0), Some(state.clone()));
        let slots: Vec<Option<usize>> = b.order(0).collect();
        assert_eq!(slots, vec![None, None, Some(order[0]), Some(order[1])]);
        assert_eq!(
            b.order(1).collect::<Vec<_>>(),
            vec![None, None, None, Some(0)]
        );
        assert_eq!(
            b.push(&robot, &[humans[0]; 5]),
            Err(StateError::TooManyHumans {
                count: 5,
                capacity: 4
            })
        );
        // Same tensors as the general path.
        let fast = b.to_batch();
        let slow = JointState::to_batch(&[state, b.joint_state(1).unwrap()]);
        assert_eq!(slow.humans.size(), vec![2, 2, 7]);
        let fast_tail = fast.humans.narrow(1, 2, 2);
        assert!(fast_tail.allclose(&slow.humans, 0.0, 0.0, false));
        assert!(fast.robot.allclose(&slow.robot, 0.0, 0.0, false));
    }
}
