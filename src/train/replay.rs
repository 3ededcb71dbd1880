//! Replay memory as preallocated tensors: a ring buffer of (joint state, value target).
//!
//! Targets are computed when a transition is stored, as CrowdNav (on which the paper builds)
//! does: the imitation return for demonstrations, `r + γ̄·V_target(s')` for RL transitions.
//! Sampling is one `index_select` per tensor, so a mini-batch costs no per-sample work.

use crate::policy::nets::{StateBatch, HUMAN_DIM, ROBOT_DIM};
use crate::policy::JointState;
use rand::Rng;
use tch::{Kind, Tensor};

/// A fixed-capacity ring buffer of (state, target) pairs for states with at most `max_humans`.
#[derive(Debug)]
pub struct ReplayMemory {
    robot: Tensor,
    humans: Tensor,
    mask: Tensor,
    value: Tensor,
    capacity: usize,
    max_humans: usize,
    len: usize,
    next: usize,
    /// Slots `[0, pinned)` are never overwritten ([`ReplayMemory::pin`]).
    pinned: usize,
}

impl ReplayMemory {
    /// An empty memory of `capacity` transitions with room for `max_humans` humans each.
    pub fn new(capacity: usize, max_humans: usize) -> Self {
        let (c, n) = (capacity as i64, max_humans as i64);
        ReplayMemory {
            robot: Tensor::zeros([c, ROBOT_DIM], (Kind::Float, tch::Device::Cpu)),
            humans: Tensor::zeros([c, n, HUMAN_DIM], (Kind::Float, tch::Device::Cpu)),
            mask: Tensor::zeros([c, n], (Kind::Float, tch::Device::Cpu)),
            value: Tensor::zeros([c], (Kind::Float, tch::Device::Cpu)),
            capacity,
            max_humans,
            len: 0,
            next: 0,
            pinned: 0,
        }
    }

    /// Keeps the transitions in slots `[0, k)` for good: from now on the ring cycles over the
    /// other slots only. Called on a memory the demonstrations filled, it keeps `k` of them in
    /// every later mini-batch's draw (a share `k / capacity` once the memory is full), as
    /// DQfD keeps its demonstrations, so the values RL bootstraps from stay anchored to
    /// returns that were actually earned. `k` is clamped to what is held and below capacity.
    pub fn pin(&mut self, k: usize) -> usize {
        let k = k.min(self.len).min(self.capacity.saturating_sub(1));
        self.pinned = k;
        self.next = self.next.max(k);
        k
    }

    /// Transitions kept for good ([`ReplayMemory::pin`]).
    pub fn pinned(&self) -> usize {
        self.pinned
    }

    /// Transitions held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the memory is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Capacity, transitions.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Stores `states` with their `targets`, overwriting the oldest when full. States with more
    /// than `max_humans` humans keep their closest `max_humans` (the closest are last).
    pub fn push(&mut self, states: &[JointState], targets: &[f32]) {
        debug_assert_eq!(states.len(), targets.len());
        let n = self.max_humans;
        let trimmed: Vec<JointState> = states
            .iter()
            .map(|s| {
                let mut s = s.clone();
                if s.humans.len() > n {
                    s.humans.drain(..s.humans.len() - n);
                }
                s
            })
            .collect();
        let mut batch = JointState::to_batch(&trimmed);
        batch = pad_humans(batch, n);
        let values = Tensor::from_slice(targets);
        let total = states.len();
        let mut done = 0;
        tch::no_grad(|| {
            while done < total {
                let room = (self.capacity - self.next).min(total - done);
                let (dst, src, k) = (self.next as i64, done as i64, room as i64);
                self.robot
                    .narrow(0, dst, k)
                    .copy_(&batch.robot.narrow(0, src, k));
                self.humans
                    .narrow(0, dst, k)
                    .copy_(&batch.humans.narrow(0, src, k));
                self.mask
                    .narrow(0, dst, k)
                    .copy_(&batch.mask.narrow(0, src, k));
                self.value
                    .narrow(0, dst, k)
                    .copy_(&values.narrow(0, src, k));
                self.next = if self.next + room == self.capacity {
                    self.pinned
                } else {
                    self.next + room
                };
                self.len = (self.len + room).min(self.capacity);
                done += room;
            }
        });
    }

    /// A uniformly sampled mini-batch of `size` (with replacement) and its targets `[size]`.
    pub fn sample(&self, size: usize, rng: &mut impl Rng) -> Option<(StateBatch, Tensor)> {
        if self.len == 0 {
            return None;
        }
        let idx: Vec<i64> = (0..size)
            .map(|_| rng.random_range(0..self.len) as i64)
            .collect();
        let idx = Tensor::from_slice(&idx);
        Some(self.gather(&idx))
    }

    /// Every held transition, in storage order, in chunks of `size` (for imitation epochs the
    /// caller shuffles via [`ReplayMemory::gather`]).
    pub fn gather(&self, idx: &Tensor) -> (StateBatch, Tensor) {
        let batch = StateBatch {
            robot: self.robot.index_select(0, idx),
            humans: self.humans.index_select(0, idx),
            mask: self.mask.index_select(0, idx),
        };
        (batch, self.value.index_select(0, idx))
    }

    /// The tensors and counters, for checkpoints.
    pub fn to_named_tensors(&self) -> Vec<(String, Tensor)> {
        let meta = Tensor::from_slice(&[
            self.capacity as i64,
            self.max_humans as i64,
            self.len as i64,
            self.next as i64,
            self.pinned as i64,
        ]);
        vec![
            ("robot".into(), self.robot.shallow_clone()),
            ("humans".into(), self.humans.shallow_clone()),
            ("mask".into(), self.mask.shallow_clone()),
            ("value".into(), self.value.shallow_clone()),
            ("meta".into(), meta),
        ]
    }

    /// Rebuilds a memory from [`ReplayMemory::to_named_tensors`]' output.
    pub fn from_named_tensors(tensors: Vec<(String, Tensor)>) -> Result<Self, String> {
        let get = |name: &str| {
            tensors
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, t)| t.shallow_clone())
                .ok_or_else(|| format!("replay checkpoint lacks `{name}`"))
        };
        let meta: Vec<i64> =
            Vec::<i64>::try_from(get("meta")?).map_err(|e: tch::TchError| e.to_string())?;
        // 4 counters before pinning existed (nothing pinned), 5 since
        if !(meta.len() == 4 || meta.len() == 5) || meta.iter().any(|&v| v < 0) {
            return Err(format!("replay checkpoint has a malformed `meta` {meta:?}"));
        }
        let (capacity, max_humans, len, next) = (
            meta[0] as usize,
            meta[1] as usize,
            meta[2] as usize,
            meta[3] as usize,
        );
        let pinned = meta.get(4).map_or(0, |&p| p as usize);
        let m = ReplayMemory {
            robot: get("robot")?,
            humans: get("humans")?,
            mask: get("mask")?,
            value: get("value")?,
            capacity,
            max_humans,
            len,
            next,
            pinned,
        };
        let ok = m.robot.size() == [capacity as i64, ROBOT_DIM]
            && m.humans.size() == [capacity as i64, max_humans as i64, HUMAN_DIM]
            && m.mask.size() == [capacity as i64, max_humans as i64]
            && m.value.size() == [capacity as i64]
            && len <= capacity
            && next < capacity.max(1)
            && pinned <= len
            && (pinned == 0 || pinned < capacity);
        if ok {
            Ok(m)
        } else {
            Err("replay checkpoint tensors disagree with its counters".into())
        }
    }
}

/// Pads a batch's human axis at the front to `n` slots.
fn pad_humans(batch: StateBatch, n: usize) -> StateBatch {
    let have = batch.humans.size()[1] as usize;
    if have >= n {
        return batch;
    }
    let b = batch.robot.size()[0];
    let extra = (n - have) as i64;
    let opts = (Kind::Float, tch::Device::Cpu);
    StateBatch {
        robot: batch.robot,
        humans: Tensor::cat(
            &[Tensor::zeros([b, extra, HUMAN_DIM], opts), batch.humans],
            1,
        ),
        mask: Tensor::cat(&[Tensor::zeros([b, extra], opts), batch.mask], 1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;
    use crate::sim::{AgentState, ObservableState};
    use rand::SeedableRng;

    fn state(n: usize, x: f64) -> JointState {
        let robot = AgentState {
            position: vec2(x, 0.0),
            velocity: vec2(0.0, 0.5),
            radius: 0.3,
            goal: vec2(0.0, 5.0),
            v_pref: 1.0,
            heading: 0.0,
        };
        let humans: Vec<ObservableState> = (0..n)
            .map(|i| ObservableState {
                position: vec2(i as f64 + 1.0, 2.0),
                velocity: vec2(0.1, 0.0),
                radius: 0.3,
            })
            .collect();
        JointState::new(&robot, &humans).unwrap()
    }

    #[test]
    fn ring_buffer_wraps_and_keeps_the_newest() {
        let mut m = ReplayMemory::new(5, 3);
        let states: Vec<JointState> = (0..7).map(|i| state(2, i as f64)).collect();
        let targets: Vec<f32> = (0..7).map(|i| i as f32).collect();
        m.push(&states[..4], &targets[..4]);
        assert_eq!(m.len(), 4);
        m.push(&states[4..], &targets[4..]);
        assert_eq!(m.len(), 5);
        let all = Tensor::arange(5, (Kind::Int64, tch::Device::Cpu));
        let (_, v) = m.gather(&all);
        let v: Vec<f32> = Vec::try_from(v).unwrap();
        // Slots 0 and 1 were overwritten by transitions 5 and 6.
        assert_eq!(v, vec![5.0, 6.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn pinned_slots_survive_every_wrap_and_checkpoints() {
        let mut m = ReplayMemory::new(5, 3);
        let states: Vec<JointState> = (0..12).map(|i| state(2, i as f64)).collect();
        let targets: Vec<f32> = (0..12).map(|i| i as f32).collect();
        m.push(&states[..5], &targets[..5]);
        assert_eq!(m.pin(2), 2);
        m.push(&states[5..], &targets[5..]);
        let all = Tensor::arange(5, (Kind::Int64, tch::Device::Cpu));
        let v: Vec<f32> = Vec::try_from(m.gather(&all).1).unwrap();
        // 0 and 1 pinned; 5..=11 cycled through slots 2..5: 5,6,7 | 8,9,10 | 11
        assert_eq!(v, vec![0.0, 1.0, 11.0, 9.0, 10.0]);
        let m2 = ReplayMemory::from_named_tensors(m.to_named_tensors()).unwrap();
        assert_eq!(m2.pinned(), 2);
        // pinning is clamped to what is held and leaves a slot to cycle through
        let mut small = ReplayMemory::new(4, 2);
        small.push(&states[..2], &targets[..2]);
        assert_eq!(small.pin(10), 2);
        let mut full = ReplayMemory::new(3, 2);
        full.push(&states[..3], &targets[..3]);
        assert_eq!(full.pin(3), 2);
    }

    #[test]
    fn padding_masks_missing_humans_and_sampling_is_seeded() {
        let mut m = ReplayMemory::new(10, 3);
        m.push(&[state(1, 0.0), state(3, 1.0)], &[0.5, -0.5]);
        let (b, _) = m.gather(&Tensor::from_slice(&[0i64, 1]));
        let mask: Vec<f32> = Vec::try_from(b.mask.reshape([-1])).unwrap();
        assert_eq!(mask, vec![0.0, 0.0, 1.0, 1.0, 1.0, 1.0]);
        let mut r1 = rand::rngs::StdRng::seed_from_u64(3);
        let mut r2 = rand::rngs::StdRng::seed_from_u64(3);
        let (_, a) = m.sample(8, &mut r1).unwrap();
        let (_, b) = m.sample(8, &mut r2).unwrap();
        assert!(a.equal(&b));
    }

    #[test]
    fn checkpoint_round_trip() {
        let mut m = ReplayMemory::new(4, 2);
        m.push(&[state(2, 0.0), state(2, 1.0)], &[1.0, 2.0]);
        let m2 = ReplayMemory::from_named_tensors(m.to_named_tensors()).unwrap();
        assert_eq!((m2.len(), m2.capacity()), (2, 4));
        let idx = Tensor::from_slice(&[0i64, 1]);
        assert!(m.gather(&idx).1.equal(&m2.gather(&idx).1));
        assert!(ReplayMemory::from_named_tensors(vec![]).is_err());
    }
}
