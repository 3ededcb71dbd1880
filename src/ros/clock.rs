//! ROS time for the nodes: the system clock, or simulated time driven by
//! `rosgraph_msgs/Clock` messages on `/clock` when `use_sim_time` is true.
//!
//! `ros2-client`'s built-in `/clock` reader uses the wrong type
//! (`builtin_interfaces/Time`, DESIGN §7 (2)), so its `Node::time_now` never follows a
//! ROS 2 simulator or `ros2 bag play --clock`. camrl keeps its own [`RosClock`]:
//!
//! 1. [`RosClock::new`] with the node's `use_sim_time`.
//! 2. Sim time only: [`create_clock_subscription`] subscribes the resolved `/clock`
//!    ([`CLOCK_TOPIC`]) as `rosgraph_msgs/Clock`, best effort ([`qos::CLOCK`]), and the
//!    node spawns [`follow_clock`], which feeds every message to [`RosClock::update`].
//! 3. [`RosClock::now`] is the system time, or the latest `/clock` time (zero until the
//!    first message, as in rclcpp). Watchdogs measure input ages on the steady clock
//!    ([`RosClock::steady_now`]) and on stamps against [`RosClock::now`].
//!
//! The clock is a cheap `Clone` over shared atomics: the follower task and the control
//! loop hold copies.

use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use ros2_client::{Node, Publisher, Subscription};

use super::msgs::builtin_interfaces::Time;
use super::msgs::rosgraph_msgs::Clock;
use super::names::TopicName;
use super::participant::{create_publisher, create_subscription, ParticipantError};
use super::qos;

/// The topic of simulated time, before remapping.
pub const CLOCK_TOPIC: &str = "/clock";

/// `builtin_interfaces/Time` of `secs` seconds (rounded to the nanosecond; saturating; a
/// non-finite value gives the zero time).
pub fn time_from_secs(secs: f64) -> Time {
    if !secs.is_finite() {
        return Time::default();
    }
    // `as` saturates at the i64 range, which `Time::from_nanos` saturates further.
    Time::from_nanos((secs * 1e9).round() as i64)
}

/// Seconds of a `Time`.
pub fn secs_from_time(t: Time) -> f64 {
    t.as_secs_f64()
}

/// "No `/clock` message yet" in [`RosClock`]'s atomic.
const NO_TIME: i64 = i64::MIN;

/// What a `/clock` message did to the clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClockUpdate {
    /// Time moved forward (or this was the first message).
    Advanced,
    /// Same time as before.
    Unchanged,
    /// Time went backwards (a bag looped, a simulator reset): the new time is taken, and
    /// the node should drop buffered inputs.
    JumpedBack {
        /// The time before.
        from: Time,
        /// The new time.
        to: Time,
    },
    /// The clock follows the system time; the message was ignored.
    Ignored,
}

#[derive(Debug)]
struct Shared {
    use_sim_time: bool,
    latest_ns: AtomicI64,
    received: AtomicU64,
}

/// ROS time: system or simulated (see the module docs).
#[derive(Debug, Clone)]
pub struct RosClock {
    shared: Arc<Shared>,
}

impl RosClock {
    /// A clock following `/clock` if `use_sim_time`, else the system time.
    pub fn new(use_sim_time: bool) -> Self {
        Self {
            shared: Arc::new(Shared {
                use_sim_time,
                latest_ns: AtomicI64::new(NO_TIME),
                received: AtomicU64::new(0),
            }),
        }
    }

    /// A system-time clock.
    pub fn system() -> Self {
        Self::new(false)
    }

    /// A simulated-time clock.
    pub fn sim() -> Self {
        Self::new(true)
    }

    /// Whether this clock follows `/clock`.
    pub fn is_sim(&self) -> bool {
        self.shared.use_sim_time
    }

    /// The current ROS time: system time, or the latest `/clock` time (zero before the
    /// first message).
    pub fn now(&self) -> Time {
        if !self.shared.use_sim_time {
            return Time::now_system();
        }
        match self.shared.latest_ns.load(Ordering::Acquire) {
            NO_TIME => Time::default(),
            ns => Time::from_nanos(ns),
        }
    }

    /// Whether [`RosClock::now`] is meaningful: always for system time; for sim time once
    /// a `/clock` message arrived.
    pub fn is_valid(&self) -> bool {
        !self.shared.use_sim_time || self.shared.latest_ns.load(Ordering::Acquire) != NO_TIME
    }

    /// Number of `/clock` messages taken.
    pub fn messages_received(&self) -> u64 {
        self.shared.received.load(Ordering::Relaxed)
    }

    /// The steady (monotonic) clock, for input ages and timeouts.
    pub fn steady_now() -> Instant {
        Instant::now()
    }

    /// Takes a `/clock` message (sim time only).
    pub fn update(&self, msg: &Clock) -> ClockUpdate {
        if !self.shared.use_sim_time {
            return ClockUpdate::Ignored;
        }
        let new_ns = msg.clock.to_nanos();
        let old_ns = self.shared.latest_ns.swap(new_ns, Ordering::AcqRel);
        self.shared.received.fetch_add(1, Ordering::Relaxed);
        match old_ns {
            NO_TIME => ClockUpdate::Advanced,
            old if new_ns > old => ClockUpdate::Advanced,
            old if new_ns == old => ClockUpdate::Unchanged,
            old => ClockUpdate::JumpedBack {
                from: Time::from_nanos(old),
                to: msg.clock,
            },
        }
    }
}

/// Subscribes `topic` (the node's resolved [`CLOCK_TOPIC`]) as `rosgraph_msgs/Clock`,
/// best effort.
pub fn create_clock_subscription(
    node: &mut Node,
    topic: &TopicName,
) -> Result<Subscription<Clock>, ParticipantError> {
    create_subscription::<Clock>(node, topic, &qos::CLOCK)
}

/// A `rosgraph_msgs/Clock` publisher on `topic` (for the simulator), best effort.
pub fn create_clock_publisher(
    node: &mut Node,
    topic: &TopicName,
) -> Result<Publisher<Clock>, ParticipantError> {
    create_publisher::<Clock>(node, topic, &qos::CLOCK)
}

/// Feeds every message of `subscription` to `clock`, until the subscription closes.
/// Spawn it next to the node's spinner. Time jumps backwards are logged.
pub async fn follow_clock(subscription: Subscription<Clock>, clock: RosClock) {
    loop {
        match subscription.async_take().await {
            Ok((msg, _info)) => {
                if let ClockUpdate::JumpedBack { from, to } = clock.update(&msg) {
                    log::warn!(
                        "/clock jumped back from {:.3} s to {:.3} s",
                        from.as_secs_f64(),
                        to.as_secs_f64()
                    );
                }
            }
            Err(ros2_client::ReadError::Closed) => return,
            Err(e) => log::debug!("/clock read error: {e}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_round_trips_and_saturates() {
        let t = time_from_secs(12.25);
        assert_eq!((t.sec, t.nanosec), (12, 250_000_000));
        assert_eq!(secs_from_time(t), 12.25);
        assert_eq!(time_from_secs(f64::NAN), Time::default());
        assert_eq!(time_from_secs(1e30).sec, i32::MAX);
    }

    fn clock_msg(sec: i32, nanosec: u32) -> Clock {
        Clock {
            clock: Time { sec, nanosec },
        }
    }

    #[test]
    fn system_clock_follows_the_system_time_and_ignores_clock_messages() {
        let clock = RosClock::system();
        let before = Time::now_system();
        let now = clock.now();
        assert!(now >= before && now.seconds_since(before) < 5.0);
        assert_eq!(clock.update(&clock_msg(5, 0)), ClockUpdate::Ignored);
        assert!(clock.is_valid() && !clock.is_sim());
        assert_eq!(clock.messages_received(), 0);
    }

    #[test]
    fn sim_clock_is_zero_until_the_first_message() {
        let clock = RosClock::sim();
        assert!(!clock.is_valid());
        assert_eq!(clock.now(), Time::default());
        assert_eq!(clock.update(&clock_msg(42, 250)), ClockUpdate::Advanced);
        assert!(clock.is_valid());
        assert_eq!(
            clock.now(),
            Time {
                sec: 42,
                nanosec: 250
            }
        );
    }

    #[test]
    fn sim_clock_reports_unchanged_and_backward_jumps() {
        let clock = RosClock::sim();
        clock.update(&clock_msg(10, 0));
        assert_eq!(clock.update(&clock_msg(10, 0)), ClockUpdate::Unchanged);
        assert_eq!(clock.update(&clock_msg(10, 1)), ClockUpdate::Advanced);
        assert_eq!(
            clock.update(&clock_msg(3, 0)),
            ClockUpdate::JumpedBack {
                from: Time {
                    sec: 10,
                    nanosec: 1
                },
                to: Time { sec: 3, nanosec: 0 }
            }
        );
        assert_eq!(clock.now(), Time { sec: 3, nanosec: 0 });
        assert_eq!(clock.messages_received(), 4);
    }

    #[test]
    fn clones_share_the_time() {
        let clock = RosClock::sim();
        let follower = clock.clone();
        follower.update(&clock_msg(7, 0));
        assert_eq!(clock.now(), Time { sec: 7, nanosec: 0 });
    }
}
