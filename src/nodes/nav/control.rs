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

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ros2_client::{Node, Publisher};

use super::frames::{goal_to_odom, humans_to_odom, FramedGoal};
use super::lifecycle::Gate;
use super::outputs::{
    age_value, diagnostic_level, diagnostics_msg, markers_msg, twist_from_command,
    twist_stamped_from_command, DiagnosticsReport, MarkerScene,
};
use super::params::NavNodeConfig;
use super::schedule::{pair_time, Lockstep, PairInput, TimerSchedule};
use super::throttle::{LogThrottle, LOG_PERIOD};
use crate::nav::{
    Command, GoalInput, HumanTrack, HumansInput, InputKind, NavTime, Navigator, OdomInput,
    TickAction, TickOutput, TrackDrops,
};
use crate::ros::msgs::diagnostic_msgs::{DiagnosticArray, KeyValue};
use crate::ros::msgs::geometry_msgs::TransformStamped;
use crate::ros::msgs::geometry_msgs::{Twist, TwistStamped};
use crate::ros::msgs::visualization_msgs::MarkerArray;
use crate::ros::TfBuffer;
use crate::ros::{time_from_secs, RosClock};

/// What the subscription tasks (and the parameter callback) send to the control thread.
#[derive(Debug)]
pub(super) enum Event {
    /// A converted odometry message; `stamp_ns` is its header stamp.
    Odom {
        input: OdomInput,
        stamp_ns: i64,
        received: f64,
    },
    /// A converted humans message, positions and velocities in `frame`.
    Humans {
        input: HumansInput,
        frame: String,
        stamp_ns: i64,
        received: f64,
    },
    /// A converted goal, its position in `frame`.
    Goal {
        input: GoalInput,
        frame: String,
        received: f64,
    },
    /// The transforms of one `/tf` (or, `is_static`, `/tf_static`) message.
    Transforms {
        transforms: Vec<TransformStamped>,
        is_static: bool,
    },
    /// A message of `input` the node could not use; `stamp_ns` when it decoded.
    Rejected {
        input: InputKind,
        reason: String,
        stamp_ns: Option<i64>,
        received: f64,
    },
    /// A validated new configuration (a dynamic parameter changed).
    Config(Box<NavNodeConfig>),
    /// A lifecycle transition gates the commands (`lifecycle.rs`).
    Lifecycle(Gate),
    /// Stop the thread.
    Shutdown,
}

/// `cmd_vel` as `Twist` or `TwistStamped`.
pub(super) enum CmdVelPublisher {
    /// `geometry_msgs/Twist`.
    Twist(Publisher<Twist>),
    /// `geometry_msgs/TwistStamped`.
    Stamped(Publisher<TwistStamped>),
}

/// The control thread's publishers, and the node that made them (their matched-subscriber
/// counts are the node's).
pub(super) struct Outputs {
    pub node: Arc<Node>,
    pub cmd_vel: CmdVelPublisher,
    /// The resolved `cmd_vel` topic, for the log.
    pub cmd_vel_topic: String,
    pub markers: Publisher<MarkerArray>,
    pub diagnostics: Publisher<DiagnosticArray>,
}

/// How many times the final zero `cmd_vel` is published at shutdown, and how far apart.
const FINAL_ZERO_REPEATS: usize = 3;
const FINAL_ZERO_INTERVAL: Duration = Duration::from_millis(50);

/// Counters reported in `/diagnostics`.
#[derive(Debug, Default)]
struct Counters {
    decisions: u64,
    commands: u64,
    stops: u64,
    rejected: u64,
    /// Transforms `TfBuffer::insert` refused.
    rejected_transforms: u64,
    /// Tracks dropped from humans messages since start, by reason.
    dropped_tracks: TrackDrops,
}

/// Identity strings of the diagnostics status.
pub(super) struct Identity {
    /// `<node name>: navigation`.
    pub status_name: String,
    /// The node's fully qualified name.
    pub fqn: String,
}

/// The control thread's state (see the module docs).
pub(super) struct Control {
    nav: Navigator,
    config: NavNodeConfig,
    outputs: Outputs,
    clock: RosClock,
    epoch: Instant,
    identity: Identity,
    dropped: Arc<AtomicU64>,
    humans: Vec<HumanTrack>,
    humans_received: Option<f64>,
    odom: Option<OdomInput>,
    /// `/tf` and `/tf_static`, for humans and goals in other frames than odom.
    tf: TfBuffer,
    /// The goal in its own frame when that is not odom (re-transformed every decision), and
    /// whether the navigator holds it (false until a transform succeeded, and after a failed
    /// one).
    framed_goal: Option<(FramedGoal, bool)>,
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
        dropped: Arc<AtomicU64>,
    ) -> Self {
        let commands_enabled = config.autostart;
        Control {
            nav,
            config,
            outputs,
            clock,
            epoch,
            identity,
            dropped,
            humans: Vec::new(),
            humans_received: None,
            odom: None,
            tf: TfBuffer::new(),
            framed_goal: None,
            rejections: [None, None, None],
            lockstep: Lockstep::default(),
            counters: Counters::default(),
            last_report: None,
            last_state: None,
            planning_ms_max: 0.0,
            throttle: LogThrottle::new(LOG_PERIOD),
            cmd_vel_matched: None,
            commands_enabled,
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

    /// How many subscriptions `cmd_vel` is matched with now.
    fn cmd_vel_subscribers(&self) -> usize {
        let node = &self.outputs.node;
        match &self.outputs.cmd_vel {
            CmdVelPublisher::Twist(p) => p.get_subscription_count(node),
            CmdVelPublisher::Stamped(p) => p.get_subscription_count(node),
        }
    }

    /// Warns (every [`LOG_PERIOD`] at most) while commands go to a `cmd_vel` no subscriber is
    /// matched with: a wrong remapping, namespace, type (`enable_stamped_cmd_vel`) or QoS
    /// means the base never hears them.
    fn check_cmd_vel_matched(&mut self) {
        let matched = self.cmd_vel_subscribers();
        self.cmd_vel_matched = Some(matched);
        if matched == 0 {
            if let Some(n) = self.throttle.allow("cmd_vel_unmatched") {
                log::warn!(
                    "camrl_nav: cmd_vel {} ({}) has no matched subscriber: no base receives the commands (check remapping, namespace, message type and QoS: reliable); {n} similar suppressed",
                    self.outputs.cmd_vel_topic,
                    match self.outputs.cmd_vel {
                        CmdVelPublisher::Twist(_) => "geometry_msgs/Twist",
                        CmdVelPublisher::Stamped(_) => "geometry_msgs/TwistStamped",
                    }
                );
            }
        }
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

    /// Takes one event; `false` to stop.
    fn handle(&mut self, event: Event) -> bool {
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
                let input = if self.is_odom_frame(&frame) {
                    Ok(input)
                } else {
                    let tolerance = self.config.transform_tolerance;
                    humans_to_odom(&self.tf, &input, &frame, &self.config.odom_frame, tolerance)
                        .map_err(|e| (e, input.stamp))
                };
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
                self.rejections[slot(InputKind::Goal)] = None;
                if self.is_odom_frame(&frame) {
                    self.framed_goal = None;
                    if let Err(e) = self.nav.set_goal(input, received) {
                        self.count_invalid("invalid_goal", &e.to_string());
                    }
                } else {
                    // Transformed at the next decision, and at every one after it.
                    let goal = FramedGoal {
                        goal: input,
                        frame,
                        received,
                    };
                    self.framed_goal = Some((goal, false));
                }
                if let Some(stamp_ns) = self.lockstep.release() {
                    self.tick_pair(stamp_ns);
                }
            }
            Event::Transforms {
                transforms,
                is_static,
            } => {
                let refused = self.tf.insert_msgs(&transforms, is_static);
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

    fn count_invalid(&mut self, key: &'static str, what: &str) {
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
                self.framed_goal = None;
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

    /// A lifecycle transition: commands on (the navigator's next command ramps from the
    /// measured velocity: nothing it decided while inactive was sent), or off with one zero.
    fn set_gate(&mut self, gate: Gate) {
        if gate.commands && !self.commands_enabled {
            self.nav.mark_stopped();
        }
        self.commands_enabled = gate.commands;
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

    fn tick_pair(&mut self, stamp_ns: i64) {
        self.tick(NavTime {
            stamp: pair_time(stamp_ns),
            steady: self.steady(),
        });
    }

    /// Whether `frame` is the odom frame (an empty frame id counts as the default frame).
    fn is_odom_frame(&self, frame: &str) -> bool {
        let frame = frame.strip_prefix('/').unwrap_or(frame);
        frame.is_empty() || frame == self.config.odom_frame
    }

    /// Re-transforms a goal held in another frame into odom for the decision at `now`: moved
    /// within its episode while the navigator holds it, handed over anew after a failure, or
    /// marked unusable (the robot stops) while the transform is missing or too old.
    fn refresh_goal(&mut self, now: NavTime) {
        let Some((goal, held)) = &mut self.framed_goal else {
            return;
        };
        let tolerance = self.config.transform_tolerance;
        match goal_to_odom(
            &self.tf,
            goal,
            &self.config.odom_frame,
            now.stamp,
            tolerance,
        ) {
            Ok(p) => {
                if !(*held && self.nav.move_goal(p.x, p.y)) {
                    let input = GoalInput {
                        x: p.x,
                        y: p.y,
                        ..goal.goal
                    };
                    *held = self.nav.set_goal(input, goal.received).is_ok();
                }
            }
            Err(e) => {
                *held = false;
                let (stamp, received) = (goal.goal.stamp, goal.received);
                self.nav.invalidate(InputKind::Goal, e, stamp, received);
            }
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
    }

    fn publish_cmd(&mut self, c: &Command) {
        let result = match &self.outputs.cmd_vel {
            CmdVelPublisher::Twist(p) => {
                p.publish(twist_from_command(c)).map_err(|e| e.to_string())
            }
            CmdVelPublisher::Stamped(p) => p
                .publish(twist_stamped_from_command(c, &self.config.base_frame))
                .map_err(|e| e.to_string()),
        };
        if let Err(e) = result {
            if let Some(n) = self.throttle.allow("publish_cmd_vel") {
                log::error!("camrl_nav: cannot publish cmd_vel: {e} ({n} similar suppressed)");
            }
        }
    }

    fn publish_markers(&mut self, out: &TickOutput, now: NavTime) {
        let scene = MarkerScene {
            frame_id: &self.config.odom_frame,
            stamp: time_from_secs(now.stamp),
            robot: self
                .odom
                .map(|o| (o.position_odom(), self.config.nav.robot_radius)),
            humans: &self.humans,
            human_radius: self.config.nav.human_radius,
            attention: &out.attention,
            velocity_odom: out.velocity_odom,
            goal: self
                .nav
                .goal()
                .map(|g| (g.position_odom(), self.config.nav.goal_tolerance)),
        };
        if let Err(e) = self.outputs.markers.publish(markers_msg(&scene)) {
            if let Some(n) = self.throttle.allow("publish_markers") {
                log::warn!("camrl_nav: cannot publish markers: {e} ({n} similar suppressed)");
            }
        }
    }

    fn maybe_report(&mut self, out: &TickOutput, now: NavTime, latency_ms: Option<f64>) {
        let state = (
            diagnostic_level(out.reason.as_ref()).0,
            out.reason.as_ref().map_or("none", |r| r.label()),
            self.commands_enabled,
        );
        let due = match self.last_report {
            None => true,
            Some(at) => now.steady - at >= self.config.diagnostics_period,
        };
        if !due && self.last_state == Some(state) {
            return;
        }
        self.last_report = Some(now.steady);
        self.last_state = Some(state);
        let rejection = [InputKind::Odom, InputKind::Humans, InputKind::Goal]
            .into_iter()
            .find_map(|k| self.rejections[slot(k)].as_deref().map(|r| (k, r)));
        let values = self.report_values(out, now, latency_ms);
        let report = DiagnosticsReport {
            name: &self.identity.status_name,
            hardware_id: &self.identity.fqn,
            stamp: time_from_secs(now.stamp),
            reason: out.reason.as_ref(),
            rejection,
            values,
            commands_enabled: self.commands_enabled,
        };
        let msg = diagnostics_msg(&report);
        self.planning_ms_max = 0.0;
        if let Err(e) = self.outputs.diagnostics.publish(msg) {
            if let Some(n) = self.throttle.allow("publish_diagnostics") {
                log::warn!("camrl_nav: cannot publish diagnostics: {e} ({n} similar suppressed)");
            }
        }
    }

    fn report_values(
        &self,
        out: &TickOutput,
        now: NavTime,
        latency_ms: Option<f64>,
    ) -> Vec<KeyValue> {
        let ages = self.nav.input_ages(now);
        let stopped = out.reason.is_some();
        fn kv(key: &str, value: impl Into<String>) -> KeyValue {
            KeyValue::new(key, value)
        }
        vec![
            kv(
                "state",
                match (self.commands_enabled, stopped) {
                    (false, _) => "inactive",
                    (true, true) => "stopped",
                    (true, false) => "commanding",
                },
            ),
            kv("commands_enabled", self.commands_enabled.to_string()),
            kv("reason", out.reason.as_ref().map_or("none", |r| r.label())),
            age_value("odom_age_s", ages.odom),
            age_value("humans_age_s", ages.humans),
            age_value("goal_age_s", ages.goal),
            kv("planning_ms", format!("{:.3}", out.planning_ms)),
            kv("planning_ms_max", format!("{:.3}", self.planning_ms_max)),
            kv(
                "humans_to_cmd_ms",
                latency_ms.map_or_else(|| "none".to_string(), |l| format!("{l:.3}")),
            ),
            kv("humans", self.humans.len().to_string()),
            kv("attended", out.attention.len().to_string()),
            kv("decisions", self.counters.decisions.to_string()),
            kv("commands", self.counters.commands.to_string()),
            kv("stops", self.counters.stops.to_string()),
            kv("rejected_messages", self.counters.rejected.to_string()),
            kv(
                "rejected_transforms",
                self.counters.rejected_transforms.to_string(),
            ),
            kv(
                "dropped_tracks_invalid",
                self.counters.dropped_tracks.invalid.to_string(),
            ),
            kv(
                "dropped_tracks_low_confidence",
                self.counters.dropped_tracks.low_confidence.to_string(),
            ),
            kv(
                "dropped_tracks_occluded",
                self.counters.dropped_tracks.occluded.to_string(),
            ),
            kv(
                "dropped_messages",
                self.dropped.load(Ordering::Relaxed).to_string(),
            ),
            kv(
                "cmd_vel_subscribers",
                self.cmd_vel_matched
                    .map_or_else(|| "none".to_string(), |n| n.to_string()),
            ),
            kv("policy", self.nav.policy_name()),
            kv("tick_on_input", self.config.tick_on_input.to_string()),
            kv("use_sim_time", self.config.use_sim_time.to_string()),
            kv("ros_time", format!("{:.3}", now.stamp)),
        ]
    }
}
