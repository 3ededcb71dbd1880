//! How the control thread takes an [`Event`]: inputs into the navigator (humans transformed
//! into odom through the TF buffer, a goal in another frame kept and re-transformed at every
//! decision; the topic's and the action's goals through one [`Control::take_goal`]),
//! rejections as invalid inputs, and in lockstep the pair that triggers a decision.
//!
//! Apart from the loop (`mod.rs`) because this is where messages meet state: everything that
//! can be wrong with an input is counted and logged (throttled) here, never panicked on.

use super::super::navigate_action::GoalEnd;
use super::super::schedule::{pair_time, PairInput};
use super::{nan_odom, slot, Control, Event};
use crate::nav::{GoalInput, HumansInput, InputKind, NavTime, TrackDrops};

impl Control {
    /// Takes one event; `false` to stop.
    pub(super) fn handle(&mut self, event: Event) -> bool {
        match event {
            Event::Odom {
                input,
                stamp_ns,
                received,
            } => {
                self.rejections[slot(InputKind::Odom)] = None;
                self.odom = Some(input);
                if let Err(e) = self.nav.set_odom(input, received) {
                    self.count_invalid("invalid_odom", &e.to_string());
                }
                self.after_pair_input(PairInput::Odom, stamp_ns);
            }
            Event::Humans {
                input,
                frame,
                stamp_ns,
                received,
            } => {
                self.rejections[slot(InputKind::Humans)] = None;
                self.humans_received = Some(received);
                let stamp = input.stamp;
                let input = self
                    .frames
                    .humans_in_odom(
                        input,
                        &frame,
                        &self.config.odom_frame,
                        self.config.transform_tolerance,
                    )
                    .map_err(|e| (e, stamp));
                match input.map(|h| self.nav.set_humans(h, received)) {
                    Ok(Ok(drops)) => self.count_drops(&drops),
                    Ok(Err(e)) => self.count_invalid("invalid_humans", &e.to_string()),
                    Err((e, stamp)) => {
                        self.count_invalid("humans_transform", &e.to_string());
                        self.nav.invalidate(InputKind::Humans, e, stamp, received);
                    }
                }
                // The tracks as the navigator keeps them (bad ones dropped): the markers'.
                self.humans.clear();
                if let Some(batch) = self.nav.humans() {
                    self.humans.extend_from_slice(&batch.humans);
                }
                self.after_pair_input(PairInput::Humans, stamp_ns);
            }
            Event::Goal {
                input,
                frame,
                received,
            } => {
                // A goal on the topic replaces one of the action (Nav2's bt_navigator turns
                // `goal_pose` into a NavigateToPose goal that preempts the running one).
                self.end_action_goal(GoalEnd::Aborted("replaced by a goal on goal_pose".into()));
                let _ = self.take_goal(input, frame, received);
            }
            Event::ActionGoal {
                id,
                input,
                frame,
                received,
            } => self.start_action_goal(id, input, frame, received),
            Event::ActionCancel { id } => self.cancel_action_goal(id),
            Event::Transforms {
                transforms,
                is_static,
            } => {
                let refused = self.frames.insert(&transforms, is_static);
                self.counters.rejected_transforms += refused.len() as u64;
                if let Some(e) = refused.first() {
                    if let Some(n) = self.throttle.allow("invalid_transform") {
                        log::warn!(
                            "camrl_nav: {} transform(s) refused: {e} ({n} similar suppressed)",
                            refused.len()
                        );
                    }
                }
            }
            Event::Rejected {
                input,
                reason,
                stamp_ns,
                received,
            } => self.reject(input, reason, stamp_ns, received),
            Event::Config(config) => self.reconfigure(*config),
            Event::Lifecycle(gate) => self.set_gate(gate),
            Event::Shutdown => return false,
        }
        true
    }

    /// Makes `input` (its position in `frame`) the goal, received at steady time `received`:
    /// the one goal path of `goal_pose` and the action. A goal in odom goes to the navigator
    /// at once, one in another frame is transformed at every decision (`refresh_goal`). `Err`
    /// (logged and counted) for an invalid goal, which stops the robot.
    pub(super) fn take_goal(
        &mut self,
        input: GoalInput,
        frame: String,
        received: f64,
    ) -> Result<(), String> {
        self.rejections[slot(InputKind::Goal)] = None;
        let taken = self
            .frames
            .take_goal(
                &mut self.nav,
                input,
                frame,
                received,
                &self.config.odom_frame,
            )
            .map_err(|e| {
                let e = e.to_string();
                self.count_invalid("invalid_goal", &e);
                e
            });
        if let Some(stamp_ns) = self.lockstep.release() {
            self.tick_pair(stamp_ns);
        }
        taken
    }

    /// Counts the tracks the navigator dropped from one humans message; invalid ones are
    /// logged (throttled), the thresholds' drops are the configuration's and are not.
    fn count_drops(&mut self, drops: &TrackDrops) {
        self.counters.dropped_tracks.add(drops);
        if drops.invalid == 0 {
            return;
        }
        if let Some(suppressed) = self.throttle.allow("invalid_track") {
            let first = drops
                .first_invalid
                .as_ref()
                .map_or_else(String::new, |e| format!(": {e}"));
            log::warn!(
                "camrl_nav: dropped {} invalid track(s) of a humans message{first} (the other tracks are used; {suppressed} similar suppressed)",
                drops.invalid
            );
        }
    }

    pub(super) fn count_invalid(&mut self, key: &'static str, what: &str) {
        self.counters.rejected += 1;
        if let Some(suppressed) = self.throttle.allow(key) {
            log::warn!("camrl_nav: {what} (stopping; {suppressed} similar suppressed)");
        }
    }

    /// A message the node could not use replaces its input with an invalid one.
    fn reject(&mut self, input: InputKind, reason: String, stamp_ns: Option<i64>, received: f64) {
        let key = match input {
            InputKind::Odom => "rejected_odom",
            InputKind::Humans => "rejected_humans",
            InputKind::Goal => "rejected_goal",
        };
        self.count_invalid(key, &format!("{input} message rejected: {reason}"));
        // NOTE: the navigator has no "invalidate" call; a NaN input has the same effect
        // (stored as invalid, planning stops until a valid message of that input).
        let _ = match input {
            InputKind::Odom => {
                self.odom = None;
                self.nav.set_odom(nan_odom(), received)
            }
            InputKind::Humans => {
                self.humans.clear();
                let invalid = HumansInput {
                    stamp: f64::NAN,
                    humans: Vec::new(),
                };
                self.nav.set_humans(invalid, received).map(|_| ())
            }
            InputKind::Goal => {
                self.frames.drop_goal();
                let invalid = GoalInput {
                    stamp: f64::NAN,
                    x: f64::NAN,
                    y: f64::NAN,
                };
                self.nav.set_goal(invalid, received)
            }
        };
        self.rejections[slot(input)] = Some(reason);
        if let Some(stamp_ns) = stamp_ns {
            match input {
                InputKind::Odom => self.after_pair_input(PairInput::Odom, stamp_ns),
                InputKind::Humans => self.after_pair_input(PairInput::Humans, stamp_ns),
                InputKind::Goal => {}
            }
        }
    }

    fn after_pair_input(&mut self, input: PairInput, stamp_ns: i64) {
        if !self.config.tick_on_input {
            return;
        }
        let now = NavTime {
            stamp: pair_time(stamp_ns),
            steady: self.steady(),
        };
        // The first pair may beat the first goal (different topics): it waits for it.
        let no_goal_yet = self.nav.input_ages(now).goal.is_none()
            && self.rejections[slot(InputKind::Goal)].is_none();
        if let Some(stamp_ns) = self.lockstep.on_pair_input(input, stamp_ns, no_goal_yet) {
            self.tick_pair(stamp_ns);
        }
    }

    pub(super) fn tick_pair(&mut self, stamp_ns: i64) {
        self.tick(NavTime {
            stamp: pair_time(stamp_ns),
            steady: self.steady(),
        });
    }

    /// Re-transforms a goal held in another frame into odom for the decision at `now`
    /// (`frames::FrameInputs::refresh_goal`).
    pub(super) fn refresh_goal(&mut self, now: NavTime) {
        let tolerance = self.config.transform_tolerance;
        self.frames
            .refresh_goal(&mut self.nav, now, &self.config.odom_frame, tolerance);
    }
}
