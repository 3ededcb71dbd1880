//! Input age tracking: is the newest message of a stream fresh enough to act on?
//!
//! This module owns the two-clock age rule of DESIGN §6 and the per-stream slot that remembers
//! the newest message (or that it was invalid). It has no clock of its own: every time comes
//! from the caller, so tests, bag replay and simulation inject theirs.
//!
//! How a check works:
//! 1. each message is stored with its [`InputTimes`]: its header stamp (ROS clock) and the
//!    steady (monotonic) time it was received;
//! 2. at decision time [`NavTime`] gives both clocks' "now";
//! 3. the age is the larger of `now.steady − received` and `now.stamp − stamp`: the steady age
//!    catches a publisher that went silent even when the ROS clock stands still (paused
//!    `/clock`), the stamp age catches old data delivered late (a lagging tracker, a replayed
//!    bag) and mixed clocks (sim stamps with `use_sim_time` off look decades old);
//! 4. age > timeout → [`NavError::StaleInput`]; a stamp or receive time more than the timeout
//!    *ahead* of now → [`NavError::ClockSkew`] (the other half of a clock mix-up).

use super::error::{InputKind, NavError};

/// "Now" on the caller's two clocks, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavTime {
    /// The ROS clock, the clock of message stamps (`/clock` under `use_sim_time`, system time
    /// otherwise), s. Also the stamp of the command.
    pub stamp: f64,
    /// A monotonic clock (e.g. seconds of `std::time::Instant` since start, or simulated time in
    /// tests), s: the clock of receive times. Must never go backwards.
    pub steady: f64,
}

/// When one message was produced and received, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputTimes {
    /// Its header stamp, ROS clock, s.
    pub stamp: f64,
    /// When the caller received it, steady clock, s.
    pub received: f64,
}

/// The age of a message at `now`, s: the larger of its steady-clock age and its stamp age
/// (negative when both lie in the future; NaN when any time is NaN).
pub fn input_age(times: InputTimes, now: NavTime) -> f64 {
    let steady_age = now.steady - times.received;
    let stamp_age = now.stamp - times.stamp;
    // NOTE: f64::max ignores a NaN operand; a NaN age must stay NaN so that it fails the check.
    if steady_age.is_nan() || stamp_age.is_nan() {
        f64::NAN
    } else {
        steady_age.max(stamp_age)
    }
}

/// Checks that a message of `input` is neither older than `timeout` nor more than `timeout`
/// ahead of `now` on either clock. A NaN time counts as stale.
///
/// ```
/// use camrl::nav::{check_fresh, InputKind, InputTimes, NavTime, NavError};
/// let now = NavTime { stamp: 10.0, steady: 100.0 };
/// let fresh = InputTimes { stamp: 9.8, received: 99.9 };
/// assert!(check_fresh(InputKind::Odom, fresh, now, 0.5).is_ok());
/// // Received just now, but stamped 2 s ago: stale by its stamp.
/// let late = InputTimes { stamp: 8.0, received: 100.0 };
/// assert!(matches!(check_fresh(InputKind::Odom, late, now, 0.5), Err(NavError::StaleInput { .. })));
/// ```
pub fn check_fresh(
    input: InputKind,
    times: InputTimes,
    now: NavTime,
    timeout: f64,
) -> Result<(), NavError> {
    let age = input_age(times, now);
    let ahead = (times.stamp - now.stamp).max(times.received - now.steady);
    if ahead > timeout {
        return Err(NavError::ClockSkew {
            input,
            ahead,
            tolerance: timeout,
        });
    }
    if age.is_nan() || age > timeout {
        return Err(NavError::StaleInput {
            input,
            age,
            timeout,
        });
    }
    Ok(())
}

/// The newest message of one stream, or the fact that it was invalid.
#[derive(Clone, Debug)]
pub(crate) struct InputSlot<T> {
    kind: InputKind,
    latest: Option<(Result<T, NavError>, InputTimes)>,
}

impl<T> InputSlot<T> {
    /// An empty slot for `kind`.
    pub(crate) fn new(kind: InputKind) -> Self {
        InputSlot { kind, latest: None }
    }

    /// Replaces the newest message: a valid value, or the error that made it invalid (which
    /// then blocks planning until a valid message replaces it).
    pub(crate) fn store(&mut self, value: Result<T, NavError>, times: InputTimes) {
        self.latest = Some((value, times));
    }

    /// Forgets the stream's state.
    pub(crate) fn clear(&mut self) {
        self.latest = None;
    }

    /// The stored value if it exists, was valid and is fresh at `now`.
    pub(crate) fn fresh(&self, now: NavTime, timeout: f64) -> Result<&T, NavError> {
        match &self.latest {
            None => Err(NavError::MissingInput(self.kind)),
            Some((Err(e), _)) => Err(e.clone()),
            Some((Ok(v), times)) => check_fresh(self.kind, *times, now, timeout).map(|()| v),
        }
    }

    /// The stored value when valid, however old.
    pub(crate) fn value(&self) -> Option<&T> {
        match &self.latest {
            Some((Ok(v), _)) => Some(v),
            _ => None,
        }
    }

    /// The stored message's times, valid or not.
    pub(crate) fn times(&self) -> Option<InputTimes> {
        self.latest.as_ref().map(|(_, t)| *t)
    }

    /// The age of the newest message at `now` (see [`input_age`]), if any.
    pub(crate) fn age(&self, now: NavTime) -> Option<f64> {
        self.times().map(|t| input_age(t, now))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NOW: NavTime = NavTime {
        stamp: 10.0,
        steady: 100.0,
    };

    fn times(stamp: f64, received: f64) -> InputTimes {
        InputTimes { stamp, received }
    }

    #[test]
    fn age_is_the_larger_of_the_two_clocks() {
        assert!((input_age(times(9.9, 99.6), NOW) - 0.4).abs() < 1e-12);
        assert!((input_age(times(9.3, 99.9), NOW) - 0.7).abs() < 1e-12);
        assert!(input_age(times(f64::NAN, 99.9), NOW).is_nan());
    }

    #[test]
    fn silent_publisher_is_stale_by_steady_clock_even_with_a_paused_ros_clock() {
        // Stamp equals the (paused) ROS clock, but nothing was received for 0.6 s.
        let r = check_fresh(InputKind::Humans, times(10.0, 99.4), NOW, 0.5);
        match r {
            Err(NavError::StaleInput {
                input: InputKind::Humans,
                age,
                timeout,
            }) => {
                assert!((age - 0.6).abs() < 1e-12);
                assert_eq!(timeout, 0.5);
            }
            other => panic!("expected stale, got {other:?}"),
        }
    }

    #[test]
    fn age_at_the_timeout_is_still_fresh() {
        assert_eq!(
            check_fresh(InputKind::Odom, times(9.5, 99.5), NOW, 0.5),
            Ok(())
        );
    }

    #[test]
    fn stamps_from_the_future_are_clock_skew() {
        let r = check_fresh(InputKind::Goal, times(11.0, 100.0), NOW, 0.5);
        assert!(matches!(
            r,
            Err(NavError::ClockSkew {
                input: InputKind::Goal,
                ..
            })
        ));
        // Slightly ahead (clock jitter between machines) is accepted.
        assert_eq!(
            check_fresh(InputKind::Goal, times(10.2, 100.0), NOW, 0.5),
            Ok(())
        );
    }

    #[test]
    fn sim_stamps_under_wall_clock_are_stale() {
        let wall = NavTime {
            stamp: 1.7e9,
            steady: 100.0,
        };
        assert!(matches!(
            check_fresh(InputKind::Odom, times(12.0, 100.0), wall, 0.5),
            Err(NavError::StaleInput { .. })
        ));
    }

    #[test]
    fn slot_reports_missing_invalid_and_fresh() {
        let mut slot: InputSlot<u8> = InputSlot::new(InputKind::Odom);
        assert_eq!(
            slot.fresh(NOW, 0.5),
            Err(NavError::MissingInput(InputKind::Odom))
        );
        let bad = NavError::InvalidInput {
            what: "odom.x".into(),
            value: f64::INFINITY,
        };
        slot.store(Err(bad.clone()), times(10.0, 100.0));
        assert_eq!(slot.fresh(NOW, 0.5), Err(bad));
        assert_eq!(slot.value(), None);
        slot.store(Ok(7), times(10.0, 100.0));
        assert_eq!(slot.fresh(NOW, 0.5), Ok(&7));
        assert_eq!(slot.age(NOW), Some(0.0));
        slot.clear();
        assert_eq!(slot.age(NOW), None);
    }
}
