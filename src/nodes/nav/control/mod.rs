//! The control thread of `camrl_nav`: it owns the [`Navigator`] and the publishers, takes
//! converted inputs from the subscription tasks over a channel, and decides.
//!
//! Why a thread of its own: a decision of the learned policy takes ≈ 1–10 ms of CPU (tch);
//! run inline on an async worker it would stall the subscription tasks and the spinner. The
//! DDS readers never wait for it: the subscription tasks only convert, stamp the receive time
//! and `try_send` (a full channel drops the message and counts it).
//!
//! One iteration of the loop (when to tick is `schedule.rs`'s, shared with the bag replay):
//! 1. timer mode: wait for the next event until the next tick deadline ([`TimerSchedule`]:
//!    steady clock, `control_period`, no drift; a late tick skips missed periods instead of
//!    bursting); lockstep mode (`tick_on_input`, [`Lockstep`]): wait for the next event only;
//! 2. an input event goes into the navigator (`set_odom`/`set_humans`/`set_goal`) with its
//!    steady receive time (humans in another frame than odom are transformed first, through
//!    the thread's TF buffer, which `/tf` and `/tf_static` feed; a goal in another frame is
//!    re-transformed at every decision); a rejected message (odometry in a wrong frame,
//!    undecodable, a missing or too old transform) replaces that input
//!    with an invalid one, so the navigator stops just as for a NaN;
//! 3. at a deadline — or, in lockstep, when odometry and humans with the same stamp are both
//!    in and that stamp was not decided yet — [`Navigator::tick`] runs and its action is
//!    published as it says: a command, the one zero of a stop, nothing while silent (lockstep
//!    publishes a zero then too: one `cmd_vel` per simulated step);
//! 4. markers (if enabled) and, when due or when the state changed, `/diagnostics` follow;
//!    after every command the matched subscribers of `cmd_vel` are counted (a warning while
//!    there are none);
//! 5. on [`Event::Shutdown`] (SIGINT, SIGTERM) or when the node is gone, one final zero
//!    `cmd_vel` is published before the thread ends.
//!
//! The lifecycle (`lifecycle.rs`) only gates step 3's publication: while the node is not
//! `active` the navigator still decides (markers and diagnostics go on, `state: inactive`)
//! but no `cmd_vel` is sent; deactivation and shutdown send one zero ([`Event::Lifecycle`]).
//!
//! Nothing here panics on input: every failure is logged (throttled) and counted.
//!
//! Files: `events.rs` (the channel's [`Event`]), `apply.rs` (step 2), this file (the loop,
//! step 3, the lifecycle gate), `publish.rs` (`cmd_vel`, markers), `status.rs`
//! (`/diagnostics`), `action_goal.rs` (the `navigate_to_pose` goal: feedback and result).

mod action_goal;
mod apply;
mod events;
mod publish;
mod status;

use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::frames::FrameInputs;
use super::lifecycle::Gate;
use super::navigate_action::GoalEnd;
use super::params::NavNodeConfig;
use super::schedule::{Lockstep, TimerSchedule};
use super::subscriptions::InputCounts;
use super::throttle::{LogThrottle, LOG_PERIOD};
use crate::nav::{Command, HumanTrack, InputKind, NavTime, Navigator, OdomInput, TickAction};
use crate::ros::RosClock;

pub(super) use action_goal::ActionLink;
pub(super) use events::Event;
pub(super) use publish::{CmdVelPublisher, Outputs};
use status::Counters;
pub(super) use status::Identity;

/// How many times the final zero `cmd_vel` is published at shutdown, and how far apart.
const FINAL_ZERO_REPEATS: usize = 3;
const FINAL_ZERO_INTERVAL: Duration = Duration::from_millis(50);

/// The control thread's state (see the module docs).
pub(super) struct Control {
    nav: Navigator,
    config: NavNodeConfig,
    outputs: Outputs,
    clock: RosClock,
    epoch: Instant,
    identity: Identity,
    /// Messages the subscription tasks took and dropped (`subscriptions.rs`).
    counts: Arc<InputCounts>,
    humans: Vec<HumanTrack>,
    humans_received: Option<f64>,
    odom: Option<OdomInput>,
    /// `/tf` and `/tf_static`, and the goal in its own frame when that is not odom
    /// (re-transformed every decision), for humans and goals in other frames than odom.
    frames: FrameInputs,
    /// Per input (odom, humans, goal): why the node rejected its newest message.
    rejections: [Option<String>; 3],
    lockstep: Lockstep,
    counters: Counters,
    last_report: Option<f64>,
    last_state: Option<(u8, &'static str, bool)>,
    planning_ms_max: f64,
    throttle: LogThrottle,
    /// Matched subscriptions of `cmd_vel` at the last command (`None` before the first).
    cmd_vel_matched: Option<usize>,
    /// Whether commands are published: the lifecycle is `active` (from `autostart`, then
    /// [`Event::Lifecycle`]). The navigator decides either way.
    commands_enabled: bool,
    /// The running `navigate_to_pose` goal (`action_goal.rs`).
    action_goal: Option<action_goal::ActionGoal>,
}

fn slot(kind: InputKind) -> usize {
    match kind {
        InputKind::Odom => 0,
        InputKind::Humans => 1,
        InputKind::Goal => 2,
    }
}

fn nan_odom() -> OdomInput {
    OdomInput {
        stamp: f64::NAN,
        x: f64::NAN,
        y: f64::NAN,
        yaw: f64::NAN,
        vx: f64::NAN,
        vy: f64::NAN,
        wz: f64::NAN,
    }
}

impl Control {
    /// The state of a control thread around `nav`.
    pub fn new(
        nav: Navigator,
        config: NavNodeConfig,
        outputs: Outputs,
        clock: RosClock,
        epoch: Instant,
        identity: Identity,
        counts: Arc<InputCounts>,
    ) -> Self {
        let commands_enabled = config.autostart;
        Control {
            nav,
            config,
            outputs,
            clock,
            epoch,
            identity,
            counts,
            humans: Vec::new(),
            humans_received: None,
            odom: None,
            frames: FrameInputs::new(),
            rejections: [None, None, None],
            lockstep: Lockstep::default(),
            counters: Counters::default(),
            last_report: None,
            last_state: None,
            planning_ms_max: 0.0,
            throttle: LogThrottle::new(LOG_PERIOD),
            cmd_vel_matched: None,
            commands_enabled,
            action_goal: None,
        }
    }

    fn steady(&self) -> f64 {
        self.epoch.elapsed().as_secs_f64()
    }

    /// The steady clock, ns since `epoch` (the timer schedule's clock).
    fn steady_ns(&self) -> u64 {
        u64::try_from(self.epoch.elapsed().as_nanos()).unwrap_or(u64::MAX)
    }

    /// Runs until [`Event::Shutdown`] or until every sender is gone, then publishes a final
    /// zero `cmd_vel` (SIGINT, SIGTERM, node dropped; three times, 50 ms apart): whatever
    /// the robot was doing, the base is told to stop before the node leaves.
    pub fn run(mut self, events: Receiver<Event>) {
        if self.config.tick_on_input {
            self.run_lockstep(&events);
        } else {
            self.run_timer(&events);
        }
        self.end_action_goal(GoalEnd::Aborted("camrl_nav is shutting down".into()));
        // Repeated: a zero twice is harmless, and ros2-client cannot wait for the reader's
        // acknowledgment (a sample lost now would never be resent once the writer is gone).
        for k in 0..FINAL_ZERO_REPEATS {
            if k > 0 {
                std::thread::sleep(FINAL_ZERO_INTERVAL);
            }
            let stamp = self.clock.now().as_secs_f64();
            self.publish_cmd(&Command::zero(stamp));
        }
        log::info!(
            "camrl_nav: final zero cmd_vel sent on {} ({} matched subscriber(s))",
            self.outputs.cmd_vel_topic,
            self.cmd_vel_subscribers()
        );
        log::debug!("camrl_nav control thread stopped");
    }

    fn run_lockstep(&mut self, events: &Receiver<Event>) {
        loop {
            let event = if self.lockstep.is_waiting() {
                // A pair waits for the first goal until no message came for `input_timeout`;
                // then it is decided without one (a stop), so that the step still gets its
                // command.
                let wait = Duration::from_secs_f64(self.config.nav.input_timeout);
                match events.recv_timeout(wait) {
                    Ok(event) => event,
                    Err(RecvTimeoutError::Timeout) => {
                        if let Some(stamp_ns) = self.lockstep.release() {
                            self.tick_pair(stamp_ns);
                        }
                        continue;
                    }
                    Err(RecvTimeoutError::Disconnected) => return,
                }
            } else {
                match events.recv() {
                    Ok(event) => event,
                    Err(_) => return,
                }
            };
            if !self.handle(event) {
                return;
            }
        }
    }

    fn run_timer(&mut self, events: &Receiver<Event>) {
        let period = self.config.nav.control_period;
        let start = self.steady_ns();
        let mut timer = TimerSchedule::new(period, start);
        timer.advance(start);
        loop {
            let now = self.steady_ns();
            if now >= timer.next_ns() {
                // NOTE: ticks first, so that a flood of events cannot starve the timer.
                let ros_now = self.clock.now().as_secs_f64();
                self.tick(NavTime {
                    stamp: ros_now,
                    steady: self.steady(),
                });
                timer.advance(self.steady_ns());
                continue;
            }
            match events.recv_timeout(Duration::from_nanos(timer.next_ns() - now)) {
                Ok(event) => {
                    if !self.handle(event) {
                        return;
                    }
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return,
            }
        }
    }

    /// A lifecycle transition: commands on (the navigator's next command ramps from the
    /// measured velocity: nothing it decided while inactive was sent), or off with one zero.
    fn set_gate(&mut self, gate: Gate) {
        if gate.commands && !self.commands_enabled {
            self.nav.mark_stopped();
        }
        self.commands_enabled = gate.commands;
        self.share_enabled();
        if !gate.commands {
            self.end_action_goal(GoalEnd::Aborted(
                "camrl_nav was deactivated or shut down (lifecycle)".into(),
            ));
        }
        if gate.zero {
            let stamp = self.clock.now().as_secs_f64();
            self.publish_cmd(&Command::zero(stamp));
        }
        let on = if gate.commands { "enabled" } else { "disabled" };
        let zero = if gate.zero {
            " (one zero cmd_vel sent)"
        } else {
            ""
        };
        log::info!("camrl_nav: commands {on}{zero}");
    }

    fn reconfigure(&mut self, config: NavNodeConfig) {
        match self.nav.set_config(config.nav.clone()) {
            Ok(()) => {
                log::info!("camrl_nav: parameters updated: {:?}", config.nav);
                self.config = config;
            }
            Err(e) => log::warn!("camrl_nav: parameter update refused: {e}"),
        }
    }

    /// One decision and its publications.
    fn tick(&mut self, now: NavTime) {
        self.refresh_goal(now);
        let out = self.nav.tick(now);
        self.counters.decisions += 1;
        self.planning_ms_max = self.planning_ms_max.max(out.planning_ms);
        let enabled = self.commands_enabled;
        let command = match out.action {
            TickAction::Command(c) if enabled => {
                self.counters.commands += 1;
                Some(c)
            }
            TickAction::Stop(c) if enabled => {
                self.counters.stops += 1;
                Some(c)
            }
            // Lockstep: the simulator waits for one command per step.
            TickAction::Silent if enabled && self.config.tick_on_input => {
                Some(Command::zero(now.stamp))
            }
            // Silent, or not active (lifecycle): the decision is not published.
            _ => None,
        };
        if let Some(c) = command {
            self.publish_cmd(&c);
            self.check_cmd_vel_matched();
        }
        let latency_ms = self
            .humans_received
            .map(|r| (self.steady() - r) * 1e3)
            .filter(|_| command.is_some());
        if self.config.publish_markers {
            self.publish_markers(&out, now);
        }
        self.maybe_report(&out, now, latency_ms);
        self.after_tick_action(now);
    }
}
