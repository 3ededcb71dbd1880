//! The subscription tasks of `camrl_nav`: one async task per input topic takes each
//! message, converts it (`inputs.rs`), checks what can be checked without state (the
//! odometry frames), stamps its steady receive time and `try_send`s it to the control thread.
//!
//! Kept apart from the control thread because they run on the async runtime and must never
//! block a DDS reader: a full queue drops the message and counts it, an undecodable one
//! becomes a rejection (the robot stops), and everything that needs state — TF, the
//! navigator — happens on the control thread.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ros2_client::{ReadError, Subscription};
use serde::de::DeserializeOwned;

use super::control::Event;
use super::inputs::{check_frame, goal_input, humans_input, odom_input, people_input};
use super::throttle::{LogThrottle, LOG_PERIOD};
use crate::nav::InputKind;
use crate::ros::msgs::camrl_msgs::TrackedHumanArray;
use crate::ros::msgs::geometry_msgs::PoseStamped;
use crate::ros::msgs::nav_msgs::Odometry;
use crate::ros::msgs::people_msgs::People;
use crate::ros::msgs::tf2_msgs::TFMessage;

/// Messages the subscription tasks took from DDS, and those of them a full queue dropped:
/// shared with the control thread, which reports both in `/diagnostics` (what a reader's
/// keep-last history overwrote before a task took it is neither: sent − received).
#[derive(Debug, Default)]
pub(super) struct InputCounts {
    pub(super) received: AtomicU64,
    pub(super) dropped: AtomicU64,
}

/// What every subscription task shares.
#[derive(Clone)]
pub(super) struct Inputs {
    pub(super) tx: SyncSender<Event>,
    pub(super) counts: Arc<InputCounts>,
    pub(super) epoch: Instant,
    pub(super) odom_frame: String,
    pub(super) base_frame: String,
}

pub(super) type Convert<M> = fn(&Inputs, M, f64) -> Event;

/// What a subscription task feeds: one of the navigator's inputs, or the TF buffer.
#[derive(Clone, Copy, Debug)]
pub(super) enum Stream {
    Input(InputKind),
    Tf,
}

impl std::fmt::Display for Stream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stream::Input(input) => input.fmt(f),
            Stream::Tf => f.write_str("tf"),
        }
    }
}

impl Inputs {
    /// Takes every message of `sub`, converts it and hands it over, until the subscription
    /// closes or the control thread is gone.
    pub(super) async fn run<M>(self, sub: Subscription<M>, stream: Stream, convert: Convert<M>)
    where
        M: DeserializeOwned + 'static,
    {
        let mut throttle = LogThrottle::new(LOG_PERIOD);
        loop {
            let taken = sub.async_take().await;
            let received = self.epoch.elapsed().as_secs_f64();
            // A sample, decodable or not (a transient read error is none).
            if matches!(taken, Ok(_) | Err(ReadError::Deserialization { .. })) {
                self.counts.received.fetch_add(1, Ordering::Relaxed);
            }
            let event = match taken {
                Ok((msg, _info)) => convert(&self, msg, received),
                Err(ReadError::Closed) => return,
                Err(e) => {
                    let transient = !matches!(e, ReadError::Deserialization { .. });
                    if transient {
                        // Not a sample: keep a failing reader from spinning.
                        tokio::time::sleep(Duration::from_millis(50)).await;
                    }
                    let reason = format!("undecodable message: {e}");
                    match stream {
                        Stream::Input(input) => Event::Rejected {
                            input,
                            reason,
                            stamp_ns: None,
                            received,
                        },
                        Stream::Tf => {
                            if let Some(n) = throttle.allow("undecodable") {
                                log::warn!("camrl_nav: tf: {reason} ({n} more suppressed)");
                            }
                            continue;
                        }
                    }
                }
            };
            match self.tx.try_send(event) {
                Ok(()) => {}
                Err(TrySendError::Full(_)) => {
                    self.counts.dropped.fetch_add(1, Ordering::Relaxed);
                    if let Some(n) = throttle.allow("queue_full") {
                        log::warn!(
                            "camrl_nav: control thread behind, {stream} message dropped ({n} more suppressed)"
                        );
                    }
                }
                Err(TrySendError::Disconnected(_)) => return,
            }
        }
    }

    fn rejected(input: InputKind, reason: String, stamp_ns: i64, received: f64) -> Event {
        Event::Rejected {
            input,
            reason,
            stamp_ns: Some(stamp_ns),
            received,
        }
    }
}

// Humans and goals may be in any frame: the control thread transforms them (`frames.rs`).

pub(super) fn humans_event(_: &Inputs, msg: TrackedHumanArray, received: f64) -> Event {
    Event::Humans {
        input: humans_input(&msg),
        stamp_ns: msg.header.stamp.to_nanos(),
        frame: msg.header.frame_id,
        received,
    }
}

pub(super) fn people_event(_: &Inputs, msg: People, received: f64) -> Event {
    Event::Humans {
        input: people_input(&msg),
        stamp_ns: msg.header.stamp.to_nanos(),
        frame: msg.header.frame_id,
        received,
    }
}

pub(super) fn tf_event(_: &Inputs, msg: TFMessage, _: f64) -> Event {
    Event::Transforms {
        transforms: msg.transforms,
        is_static: false,
    }
}

pub(super) fn tf_static_event(_: &Inputs, msg: TFMessage, _: f64) -> Event {
    Event::Transforms {
        transforms: msg.transforms,
        is_static: true,
    }
}

pub(super) fn odom_event(inputs: &Inputs, msg: Odometry, received: f64) -> Event {
    let stamp_ns = msg.header.stamp.to_nanos();
    let frames = check_frame("odom", &msg.header.frame_id, &inputs.odom_frame)
        .and_then(|()| check_frame("odom child", &msg.child_frame_id, &inputs.base_frame));
    match frames {
        Ok(()) => Event::Odom {
            input: odom_input(&msg),
            stamp_ns,
            received,
        },
        Err(e) => Inputs::rejected(InputKind::Odom, e.to_string(), stamp_ns, received),
    }
}

pub(super) fn goal_event(_: &Inputs, msg: PoseStamped, received: f64) -> Event {
    Event::Goal {
        input: goal_input(&msg),
        frame: msg.header.frame_id,
        received,
    }
}
