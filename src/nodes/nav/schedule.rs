//! When `camrl_nav` decides: the tick schedule, pure (no clock is read, no DDS), so that the
//! live node's control thread and the offline bag [`super::replay`] decide at the same
//! instants for the same inputs.
//!
//! Two modes, chosen by the `tick_on_input` parameter:
//! 1. **timer** ([`TimerSchedule`]): every `control_period` on the steady clock, from a first
//!    deadline the caller picks (the node: one period after start; a replay: the first
//!    input). No drift: the next deadline is one period after the last one, and a late tick
//!    skips the periods it missed instead of bursting to catch up;
//! 2. **lockstep** ([`Lockstep`]): once per new odometry + humans pair with equal header
//!    stamps (a simulator's step), at that stamp. A stamp already decided is not a new step;
//!    an earlier one is (a simulator reset). The first pair of a run may beat the first goal
//!    (another topic): it waits for the goal, and the caller decides it without one (a stop)
//!    when no message came for `input_timeout` — the node by its receive timeout, a replay
//!    by the gap in log time — so that the step still gets its one command.

/// Deadlines every period on a steady clock, in ns since the caller's epoch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TimerSchedule {
    period_ns: u64,
    next_ns: u64,
}

impl TimerSchedule {
    /// Ticks every `period` s (rounded to the ns, at least 1 ns), the first at `first_ns`.
    pub fn new(period: f64, first_ns: u64) -> Self {
        TimerSchedule {
            period_ns: ((period * 1e9).round() as u64).max(1),
            next_ns: first_ns,
        }
    }

    /// The period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// The next deadline, ns.
    pub fn next_ns(&self) -> u64 {
        self.next_ns
    }

    /// After the tick of [`TimerSchedule::next_ns`], at steady time `now_ns`: the deadline
    /// moves one period on, or to one period after `now_ns` when that is already past.
    pub fn advance(&mut self, now_ns: u64) {
        self.next_ns = self.next_ns.saturating_add(self.period_ns);
        if self.next_ns <= now_ns {
            self.next_ns = now_ns.saturating_add(self.period_ns);
        }
    }
}

/// Lockstep pairing: the newest stamps of odometry and humans, and the last decided one.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct Pairing {
    odom: Option<i64>,
    humans: Option<i64>,
    decided: Option<i64>,
}

impl Pairing {
    /// The stamp of a new complete pair, if this update made one.
    fn complete(&mut self) -> Option<i64> {
        match (self.odom, self.humans) {
            (Some(o), Some(h)) if o == h && self.decided != Some(o) => Some(o),
            _ => None,
        }
    }
}

/// Which half of a lockstep pair a message is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairInput {
    /// Odometry.
    Odom,
    /// Humans.
    Humans,
}

/// The lockstep schedule (mode 2 of the module docs).
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct Lockstep {
    pairing: Pairing,
    /// A complete pair that waits for the first goal.
    waiting_for_goal: Option<i64>,
}

impl Lockstep {
    /// After an odometry or humans message (decoded or rejected) with header stamp
    /// `stamp_ns`: the stamp of a pair to decide now. A new complete pair waits instead when
    /// `no_goal_yet` (no goal received or rejected so far).
    pub fn on_pair_input(
        &mut self,
        input: PairInput,
        stamp_ns: i64,
        no_goal_yet: bool,
    ) -> Option<i64> {
        match input {
            PairInput::Odom => self.pairing.odom = Some(stamp_ns),
            PairInput::Humans => self.pairing.humans = Some(stamp_ns),
        }
        let stamp = self.pairing.complete()?;
        self.pairing.decided = Some(stamp);
        if no_goal_yet {
            self.waiting_for_goal = Some(stamp);
            None
        } else {
            Some(stamp)
        }
    }

    /// Whether a pair waits for the first goal.
    pub fn is_waiting(&self) -> bool {
        self.waiting_for_goal.is_some()
    }

    /// A goal arrived, or the wait timed out: the waiting pair's stamp, to decide now.
    pub fn release(&mut self) -> Option<i64> {
        self.waiting_for_goal.take()
    }
}

/// The ROS time of a lockstep decision at pair stamp `stamp_ns`, s (as the node computes it,
/// so that every reproduction of the loop rounds the same way).
pub fn pair_time(stamp_ns: i64) -> f64 {
    stamp_ns as f64 * 1e-9
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_complete_once_per_equal_stamp() {
        let mut p = Pairing {
            odom: Some(5),
            ..Pairing::default()
        };
        assert_eq!(p.complete(), None);
        p.humans = Some(4);
        assert_eq!(p.complete(), None);
        p.humans = Some(5);
        assert_eq!(p.complete(), Some(5));
        p.decided = Some(5);
        assert_eq!(p.complete(), None, "a repeated stamp is not a new step");
        p.odom = Some(0);
        p.humans = Some(0);
        assert_eq!(
            p.complete(),
            Some(0),
            "a reset to an earlier stamp is a new step"
        );
    }

    #[test]
    fn the_first_pair_waits_for_the_goal_and_later_pairs_do_not() {
        let mut l = Lockstep::default();
        assert_eq!(l.on_pair_input(PairInput::Humans, 0, true), None);
        assert_eq!(l.on_pair_input(PairInput::Odom, 0, true), None);
        assert!(l.is_waiting());
        assert_eq!(l.release(), Some(0));
        assert_eq!(l.release(), None);
        assert_eq!(l.on_pair_input(PairInput::Odom, 0, false), None, "decided");
        assert_eq!(l.on_pair_input(PairInput::Odom, 250, false), None);
        assert_eq!(l.on_pair_input(PairInput::Humans, 250, false), Some(250));
        assert!(!l.is_waiting());
    }

    #[test]
    fn the_timer_keeps_its_phase_and_skips_missed_periods() {
        let mut t = TimerSchedule::new(0.25, 1_000);
        assert_eq!((t.next_ns(), t.period_ns()), (1_000, 250_000_000));
        t.advance(1_000);
        assert_eq!(t.next_ns(), 250_001_000, "no drift");
        t.advance(250_001_500);
        assert_eq!(
            t.next_ns(),
            500_001_000,
            "a slightly late tick keeps the phase"
        );
        t.advance(2_000_000_000);
        assert_eq!(
            t.next_ns(),
            2_250_000_000,
            "a very late tick skips, no burst"
        );
        assert_eq!(TimerSchedule::new(0.0, 0).period_ns(), 1);
    }
}
