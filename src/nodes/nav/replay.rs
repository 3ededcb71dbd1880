//! [`replay`]: a bag played offline through the same [`Navigator`] the `camrl_nav` node
//! runs, on the same tick schedule (`schedule.rs`) and, through [`ReplayConfig::for_node`],
//! the same parameters — how a user tests a policy or a model on recorded data,
//! deterministically and faster than real time.
//!
//! How a replay works:
//! 1. the input topics (humans — `TrackedHumanArray` or `People` —, `odom`, `goal_pose`) are
//!    required, `cmd_vel` (`Twist` or `TwistStamped`) and `/clock` optional; every message
//!    is decoded first, so a corrupt bag fails before anything is replayed; `/tf` and
//!    `/tf_static` feed a TF buffer as in the node ([`FrameInputs`]): humans in another
//!    frame than `odom_frame` are transformed at their stamp, a goal in another frame is held
//!    and re-transformed at every tick, and what cannot be transformed stops the navigator
//!    and is counted in `rejected` (`transform_unavailable`); odometry must be in
//!    `odom_frame` (it defines it) or is not fed but counted, naming topic and frame;
//! 2. the bag's log time is the steady clock (the receive time of each message and
//!    `NavTime::steady`); every input is handed to the navigator in log-time order;
//! 3. timer mode (default): ticks every `control_period` ([`TimerSchedule`]) from the first
//!    input message until the last message. The ROS clock (`NavTime::stamp`, against which
//!    stamps age) is the latest `/clock` message when the bag has one ([`ReplayClock::Auto`]),
//!    else the log time — as the node with and without `use_sim_time`; ticks before the
//!    first `/clock` are skipped, as the node waits for a valid sim clock. Before each tick
//!    every input logged at or before it is handed over;
//! 4. lockstep ([`ReplayConfig::lockstep`], the node's `tick_on_input`): one tick per new
//!    odometry + humans pair with equal header stamps, at that stamp ([`Lockstep`]); the
//!    first pair waits for the first goal until no message was logged for `input_timeout`;
//! 5. the recorded `cmd_vel` of a tick is the first one logged from the tick until the next
//!    one (timer: `[tick, tick + period)`: a simulated bag logs it with the tick's inputs, a
//!    live bag a few ms later). Commands are compared by `|Δ| = √(Δvx² + Δvy² + Δwz²)`.
//!
//! ```
//! use camrl::bag::BagReader;
//! use camrl::nav::{NavConfig, Navigator};
//! use camrl::nodes::crowd_sim::{record_episode, RecordConfig};
//! use camrl::nodes::nav::{replay, ReplayConfig};
//! use camrl::sim::{scenario, OrcaRobot, ScenarioKind, SimConfig};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let dir = std::env::temp_dir().join(format!("camrl_doc_record_{}", std::process::id()));
//! # let _ = std::fs::remove_dir_all(&dir);
//! let cfg = SimConfig::default();
//! let mut world = scenario::generate(ScenarioKind::Circle, &cfg, 2, 1000);
//! let mut orca = OrcaRobot::new(cfg.orca);
//! let rec = record_episode(&dir, &mut world, &cfg, &mut orca, 0, 1000, &RecordConfig::default())?;
//! let bag = BagReader::open(&dir)?;
//! let nav_cfg = NavConfig { max_accel: 100.0, ..NavConfig::default() };
//! let mut nav = Navigator::new(nav_cfg, Box::new(OrcaRobot::new(cfg.orca)))?;
//! let summary = replay(&bag, &mut nav, &ReplayConfig::default())?;
//! assert_eq!(summary.compared, rec.episode.steps);
//! assert!(summary.max_delta.unwrap() < 1e-6);
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok(()) }
//! ```

use std::collections::BTreeMap;
use std::fmt;
use std::path::PathBuf;

use super::frames::FrameInputs;
use super::inputs::{check_frame, goal_input, humans_input, odom_input, people_input};
use super::outputs::command_from_twist;
use super::params::DEFAULT_TRANSFORM_TOLERANCE;
use super::schedule::{pair_time, Lockstep, PairInput, TimerSchedule};
use super::setup::NavNodeSetup;
use crate::bag::{BagError, BagMessage, BagReader, MessageView};
use crate::nav::{
    Command, GoalInput, HumansInput, InputKind, NavTime, Navigator, OdomInput, TickAction,
    TickOutput, TrackDrops,
};
use crate::nodes::ODOM_FRAME;
use crate::ros::msgs::geometry_msgs::TransformStamped;
use crate::ros::{secs_from_time, ParamSource, USE_SIM_TIME};

/// Most timer ticks one replay makes (≈ 5.8 days at the default 0.25 s period); a longer
/// log-time span is refused as [`BagError::Unsupported`].
const MAX_REPLAY_TICKS: u64 = 2_000_000;

/// Topics a replay reads (fully qualified names).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReplayTopics {
    /// Tracked humans, `TrackedHumanArray` or `People` (default: `/humans`).
    pub humans: String,
    /// Odometry (default: `/odom`).
    pub odom: String,
    /// Goal (default: `/goal_pose`).
    pub goal: String,
    /// Recorded commands, optional in the bag (default: `/cmd_vel`).
    pub cmd_vel: String,
    /// Simulated clock, optional in the bag (default: `/clock`).
    pub clock: String,
    /// Transforms, optional in the bag (default: `/tf`).
    pub tf: String,
    /// Static transforms, optional in the bag (default: `/tf_static`).
    pub tf_static: String,
}

impl Default for ReplayTopics {
    fn default() -> Self {
        ReplayTopics {
            humans: "/humans".into(),
            odom: "/odom".into(),
            goal: "/goal_pose".into(),
            cmd_vel: "/cmd_vel".into(),
            clock: "/clock".into(),
            tf: "/tf".into(),
            tf_static: "/tf_static".into(),
        }
    }
}

/// Which clock is the navigator's ROS clock during a replay.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReplayClock {
    /// `/clock` when the bag has it, else the log time (default).
    #[default]
    Auto,
    /// The log time (the node without `use_sim_time`, stamps from the recording machine).
    LogTime,
    /// The latest `/clock` message (the node with `use_sim_time`); the topic is required.
    ClockTopic,
}

/// How a bag is replayed. The control period, timeouts and limits are the navigator's own
/// config.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayConfig {
    /// Topic names.
    pub topics: ReplayTopics,
    /// The ROS clock (default: [`ReplayClock::Auto`]); unused in lockstep, which decides at
    /// each pair's stamp.
    pub clock: ReplayClock,
    /// Lockstep instead of the timer (the node's `tick_on_input`; default: `false`).
    pub lockstep: bool,
    /// Keep every tick in [`ReplaySummary::tick_log`] (default: `false`).
    pub keep_ticks: bool,
    /// The navigator's frame (the node's `odom_frame`; empty: `odom`): odometry must be in
    /// it, humans and goals are transformed into it through the bag's `/tf`.
    pub odom_frame: String,
    /// How far a lookup may lie beyond the newest transform of an edge, s (the node's
    /// `transform_tolerance`; default `0.2`).
    pub transform_tolerance: f64,
}

impl Default for ReplayConfig {
    fn default() -> Self {
        ReplayConfig {
            topics: ReplayTopics::default(),
            clock: ReplayClock::default(),
            lockstep: false,
            keep_ticks: false,
            odom_frame: String::new(),
            transform_tolerance: DEFAULT_TRANSFORM_TOLERANCE,
        }
    }
}

impl ReplayConfig {
    /// [`Self::odom_frame`], or [`ODOM_FRAME`] when it is empty.
    fn navigator_frame(&self) -> &str {
        if self.odom_frame.is_empty() {
            ODOM_FRAME
        } else {
            &self.odom_frame
        }
    }

    /// The replay of what the node of `setup` would see: its resolved topics, its schedule
    /// (`tick_on_input`), and its ROS clock when its parameters set `use_sim_time` (`true`:
    /// `/clock`; `false`: the log time, the recording machine's clock); without that setting
    /// [`ReplayClock::Auto`].
    pub fn for_node(setup: &NavNodeSetup) -> Self {
        let t = &setup.topics;
        let use_sim_time_set = !matches!(
            setup.params.source(USE_SIM_TIME.name),
            None | Some(ParamSource::Default)
        );
        let clock = match (use_sim_time_set, setup.config.use_sim_time) {
            (false, _) => ReplayClock::Auto,
            (true, true) => ReplayClock::ClockTopic,
            (true, false) => ReplayClock::LogTime,
        };
        ReplayConfig {
            topics: ReplayTopics {
                humans: t.humans.as_str().to_string(),
                odom: t.odom.as_str().to_string(),
                goal: t.goal_pose.as_str().to_string(),
                cmd_vel: t.cmd_vel.as_str().to_string(),
                clock: t.clock.as_str().to_string(),
                tf: t.tf.as_str().to_string(),
                tf_static: t.tf_static.as_str().to_string(),
            },
            clock,
            lockstep: setup.config.tick_on_input,
            keep_ticks: false,
            odom_frame: setup.config.odom_frame.clone(),
            transform_tolerance: setup.config.transform_tolerance,
        }
    }
}

/// One tick of a replay.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayTick {
    /// Log time of the tick, s.
    pub time: f64,
    /// ROS-clock time of the tick, s.
    pub stamp: f64,
    /// What the navigator published.
    pub action: TickAction,
    /// Label of the reason there was no fresh command ([`crate::nav::NavError::label`]).
    pub reason: Option<&'static str>,
    /// The recorded command of this tick.
    pub recorded: Option<Command>,
    /// `|replayed − recorded|`, m/s, when both exist.
    pub delta: Option<f64>,
}

/// The outcome of a [`replay`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReplaySummary {
    /// The bag.
    pub bag: PathBuf,
    /// The navigator's policy.
    pub policy: String,
    /// The control period used, s.
    pub control_period: f64,
    /// Whether the ROS clock was `/clock` (else the log time).
    pub sim_clock: bool,
    /// Log time from the first to the last tick, s.
    pub duration: f64,
    /// Ticks run.
    pub ticks: usize,
    /// Ticks skipped before the first `/clock` message.
    pub ticks_without_clock: usize,
    /// Fresh commands published.
    pub commands: usize,
    /// Zero commands published (the first tick of each failure).
    pub zero_commands: usize,
    /// Ticks that published nothing.
    pub silent: usize,
    /// Ticks without a fresh command, by reason label (`goal_reached`, `stale_input`, …).
    pub stops_by_reason: BTreeMap<String, usize>,
    /// Messages handed to the navigator, by topic.
    pub inputs: BTreeMap<String, usize>,
    /// Inputs the navigator rejected, by reason label.
    pub rejected: BTreeMap<String, usize>,
    /// Tracks the navigator dropped from humans messages (the rest of each message is used).
    pub dropped_tracks: TrackDrops,
    /// `cmd_vel` messages in the bag.
    pub recorded_commands: usize,
    /// Ticks where a replayed and a recorded command were compared.
    pub compared: usize,
    /// Ticks that published a command where the bag has none.
    pub replayed_only: usize,
    /// Recorded commands without a replayed one (silent tick, or outside the ticks).
    pub recorded_only: usize,
    /// Mean `|Δcmd|` over the compared ticks, m/s.
    pub mean_delta: Option<f64>,
    /// Largest `|Δcmd|`, m/s.
    pub max_delta: Option<f64>,
    /// Log time of the largest `|Δcmd|`, s.
    pub max_delta_time: Option<f64>,
    /// Mean planning time per tick, ms.
    pub planning_ms_mean: f64,
    /// Largest planning time, ms.
    pub planning_ms_max: f64,
    /// Every tick, when [`ReplayConfig::keep_ticks`].
    pub tick_log: Vec<ReplayTick>,
}

/// One decoded message of the replayed topics (with the header stamp of a lockstep pair's
/// half, ns).
enum Event {
    /// Humans, the header stamp (ns) and the frame they are in.
    Humans(HumansInput, i64, String),
    Odom(OdomInput, i64),
    /// A goal and its frame.
    Goal(GoalInput, String),
    /// One `/tf` (`true`: `/tf_static`) message.
    Transforms(Vec<TransformStamped>, bool),
    Clock(f64),
    Cmd(Command),
    /// Odometry in another frame than the navigator's: counted under this reason, not fed.
    WrongFrame(String),
}

fn wrong_type(m: &MessageView<'_>, expected: &str) -> BagError {
    BagError::TypeMismatch {
        topic: m.topic().to_string(),
        expected: expected.to_string(),
        actual: m.type_name().to_string(),
    }
}

/// Odometry as the replay can use it: in the navigator's frame `expected`.
fn in_frame(event: Event, topic: &str, frame_id: &str, expected: &str) -> Event {
    match check_frame("replayed input", frame_id, expected) {
        Ok(()) => event,
        Err(_) => Event::WrongFrame(format!(
            "{topic} in frame `{frame_id}`, not `{expected}` (odometry defines the odom frame)"
        )),
    }
}

/// Decodes a message of one of the replayed topics (stage 1).
fn event(m: &MessageView<'_>, config: &ReplayConfig) -> Result<Event, BagError> {
    let topics = &config.topics;
    let frame = config.navigator_frame();
    let topic = m.topic();
    let msg = m.decode();
    let t = m.log_time_secs();
    Ok(if topic == topics.humans {
        match msg? {
            BagMessage::TrackedHumans(h) => Event::Humans(
                humans_input(&h),
                h.header.stamp.to_nanos(),
                h.header.frame_id,
            ),
            BagMessage::People(p) => Event::Humans(
                people_input(&p),
                p.header.stamp.to_nanos(),
                p.header.frame_id,
            ),
            _ => return Err(wrong_type(m, "camrl_msgs/msg/TrackedHumanArray")),
        }
    } else if topic == topics.odom {
        match msg? {
            BagMessage::Odometry(o) => in_frame(
                Event::Odom(odom_input(&o), o.header.stamp.to_nanos()),
                topic,
                &o.header.frame_id,
                frame,
            ),
            _ => return Err(wrong_type(m, "nav_msgs/msg/Odometry")),
        }
    } else if topic == topics.goal {
        match msg? {
            BagMessage::PoseStamped(g) => Event::Goal(goal_input(&g), g.header.frame_id),
            _ => return Err(wrong_type(m, "geometry_msgs/msg/PoseStamped")),
        }
    } else if topic == topics.tf || topic == topics.tf_static {
        match msg? {
            BagMessage::Tf(tf) => Event::Transforms(tf.transforms, topic == topics.tf_static),
            _ => return Err(wrong_type(m, "tf2_msgs/msg/TFMessage")),
        }
    } else if topic == topics.clock {
        match msg? {
            BagMessage::Clock(c) => Event::Clock(secs_from_time(c.clock)),
            _ => return Err(wrong_type(m, "rosgraph_msgs/msg/Clock")),
        }
    } else {
        match msg? {
            BagMessage::Twist(tw) => Event::Cmd(command_from_twist(&tw, t)),
            BagMessage::TwistStamped(ts) => Event::Cmd(command_from_twist(
                &ts.twist,
                secs_from_time(ts.header.stamp),
            )),
            _ => return Err(wrong_type(m, "geometry_msgs/msg/Twist")),
        }
    })
}

fn delta(a: &Command, b: &Command) -> f64 {
    ((a.vx - b.vx).powi(2) + (a.vy - b.vy).powi(2) + (a.wz - b.wz).powi(2)).sqrt()
}

/// A decoded input with its log time (ns) and topic.
type Input<'a> = (u64, &'a str, Event);

/// One tick as scheduled: its log time, the end of the window its recorded command may fall
/// in (ns), and what the navigator did (`None`: skipped before the first `/clock`).
struct Slot {
    time_ns: u64,
    window_end_ns: u64,
    tick: Option<(f64, TickOutput)>,
}

/// Replays `bag` through `navigator` (see the module docs) and summarises what it did.
pub fn replay(
    bag: &BagReader,
    navigator: &mut Navigator,
    config: &ReplayConfig,
) -> Result<ReplaySummary, BagError> {
    let topics = &config.topics;
    let has = |t: &str| bag.topic(t).is_some();
    let sim_clock = !config.lockstep
        && match config.clock {
            ReplayClock::Auto => has(&topics.clock),
            ReplayClock::LogTime => false,
            ReplayClock::ClockTopic => true,
        };
    let mut names = vec![topics.humans.as_str(), &topics.odom, &topics.goal];
    if has(&topics.cmd_vel) {
        names.push(&topics.cmd_vel);
    }
    if sim_clock {
        names.push(&topics.clock);
    }
    for t in [&topics.tf, &topics.tf_static] {
        if has(t) {
            names.push(t);
        }
    }
    let mut inputs = Vec::new();
    let mut recorded = Vec::new();
    for m in bag.messages(&names)? {
        match event(&m, config)? {
            Event::Cmd(c) => recorded.push((m.log_time(), c)),
            e => inputs.push((m.log_time(), m.topic(), e)),
        }
    }
    let period = navigator.config().control_period;
    let mut s = ReplaySummary {
        bag: bag.path().to_path_buf(),
        policy: navigator.policy_name(),
        control_period: period,
        sim_clock,
        recorded_commands: recorded.len(),
        ..ReplaySummary::default()
    };
    let first_input = inputs
        .iter()
        .find(|(_, _, e)| !matches!(e, Event::Clock(_) | Event::Transforms(..)))
        .map(|(t, _, _)| *t);
    let Some(start) = first_input else {
        s.recorded_only = recorded.len();
        return Ok(s);
    };
    let mut frames = Frames {
        inputs: FrameInputs::new(),
        odom_frame: config.navigator_frame(),
        tolerance: config.transform_tolerance,
    };
    let slots = if config.lockstep {
        lockstep_slots(&inputs, navigator, &mut frames, &mut s)
    } else {
        let end = inputs
            .iter()
            .map(|(t, _, _)| *t)
            .chain(recorded.iter().map(|(t, _)| *t))
            .max()
            .unwrap_or(start);
        // A corrupt log time (one message at 2^63 ns) would otherwise make
        // billions of ticks: refuse, naming the span.
        let period_ns = TimerSchedule::new(period, start).period_ns();
        let ticks = end.saturating_sub(start) / period_ns + 1;
        if ticks > MAX_REPLAY_TICKS {
            return Err(BagError::Unsupported {
                path: bag.path().to_path_buf(),
                what: format!(
                    "replay of {:.0} s of log time: {ticks} control periods of {period} s, \
                     more than {MAX_REPLAY_TICKS} (a corrupt log time?)",
                    end.saturating_sub(start) as f64 * 1e-9
                ),
            });
        }
        timer_slots(
            &inputs,
            navigator,
            &mut frames,
            &mut s,
            sim_clock,
            start,
            end,
        )
    };
    tally(&mut s, &slots, &recorded, start, config.keep_ticks);
    Ok(s)
}

/// The TF side of a replay, as the node's control thread has it: the buffer and a goal held
/// in another frame, with the node's frame and tolerance.
struct Frames<'a> {
    inputs: FrameInputs,
    odom_frame: &'a str,
    tolerance: f64,
}

impl Frames<'_> {
    /// A decision at `now`, after re-transforming a goal held in another frame.
    fn tick(&mut self, navigator: &mut Navigator, now: NavTime) -> TickOutput {
        self.inputs
            .refresh_goal(navigator, now, self.odom_frame, self.tolerance);
        navigator.tick(now)
    }
}

/// Hands one input to the navigator at log time `t_ns` (counting it and its rejection).
fn feed(
    navigator: &mut Navigator,
    frames: &mut Frames<'_>,
    s: &mut ReplaySummary,
    t_ns: u64,
    topic: &str,
    e: &Event,
) {
    let received = t_ns as f64 * 1e-9;
    let fed = match e {
        Event::Humans(h, _, frame) => {
            match frames.inputs.humans_in_odom(
                h.clone(),
                frame,
                frames.odom_frame,
                frames.tolerance,
            ) {
                Ok(h) => navigator.set_humans(h, received).map(|drops| {
                    s.dropped_tracks.add(&drops);
                }),
                // As the node: the humans input becomes unusable, the robot stops.
                Err(err) => {
                    navigator.invalidate(InputKind::Humans, err.clone(), h.stamp, received);
                    Err(err)
                }
            }
        }
        Event::Odom(o, _) => navigator.set_odom(*o, received),
        Event::Goal(g, frame) => {
            frames
                .inputs
                .take_goal(navigator, *g, frame.clone(), received, frames.odom_frame)
        }
        Event::Transforms(transforms, is_static) => {
            *s.inputs.entry(topic.to_string()).or_default() += 1;
            let refused = frames.inputs.insert(transforms, *is_static);
            if !refused.is_empty() {
                *s.rejected.entry("invalid_transform".into()).or_default() += refused.len();
            }
            return;
        }
        Event::WrongFrame(why) => {
            *s.inputs.entry(topic.to_string()).or_default() += 1;
            *s.rejected.entry(why.clone()).or_default() += 1;
            return;
        }
        Event::Clock(_) | Event::Cmd(_) => return,
    };
    *s.inputs.entry(topic.to_string()).or_default() += 1;
    if let Err(e) = fed {
        *s.rejected.entry(e.label().to_string()).or_default() += 1;
    }
}

/// Stage 3 of the module docs: the timer's ticks from `start` to `end` (log time, ns).
fn timer_slots(
    inputs: &[Input<'_>],
    navigator: &mut Navigator,
    frames: &mut Frames<'_>,
    s: &mut ReplaySummary,
    sim_clock: bool,
    start: u64,
    end: u64,
) -> Vec<Slot> {
    let mut timer = TimerSchedule::new(navigator.config().control_period, start);
    let period_ns = timer.period_ns();
    let mut next_input = 0;
    let mut clock: Option<f64> = None;
    let mut slots = Vec::new();
    while timer.next_ns() <= end {
        let tick_ns = timer.next_ns();
        let time = tick_ns as f64 * 1e-9;
        while let Some((t, topic, e)) = inputs.get(next_input).filter(|(t, _, _)| *t <= tick_ns) {
            next_input += 1;
            match e {
                Event::Clock(c) => clock = Some(*c),
                e => feed(navigator, frames, s, *t, topic, e),
            }
        }
        let stamp = if sim_clock { clock } else { Some(time) };
        let tick = stamp.map(|stamp| {
            let now = NavTime {
                stamp,
                steady: time,
            };
            (stamp, frames.tick(navigator, now))
        });
        slots.push(Slot {
            time_ns: tick_ns,
            window_end_ns: tick_ns.saturating_add(period_ns),
            tick,
        });
        // Virtual time is never late: the next deadline is one period on.
        timer.advance(tick_ns);
        if timer.next_ns() == tick_ns {
            break; // saturated at the end of u64 nanoseconds
        }
    }
    slots
}

/// Stage 4 of the module docs: one tick per new odometry + humans pair.
fn lockstep_slots(
    inputs: &[Input<'_>],
    navigator: &mut Navigator,
    frames: &mut Frames<'_>,
    s: &mut ReplaySummary,
) -> Vec<Slot> {
    let timeout_ns = (navigator.config().input_timeout * 1e9).round() as u64;
    let mut lockstep = Lockstep::default();
    let mut slots: Vec<Slot> = Vec::new();
    let mut tick =
        |navigator: &mut Navigator, frames: &mut Frames<'_>, stamp_ns: i64, t_ns: u64| {
            let stamp = pair_time(stamp_ns);
            let now = NavTime {
                stamp,
                steady: t_ns as f64 * 1e-9,
            };
            if let Some(last) = slots.last_mut() {
                last.window_end_ns = t_ns;
            }
            slots.push(Slot {
                time_ns: t_ns,
                window_end_ns: u64::MAX,
                tick: Some((stamp, frames.tick(navigator, now))),
            });
        };
    let mut last_ns: Option<u64> = None;
    for (t, topic, e) in inputs {
        // The node's receive timeout: no message for `input_timeout` releases a waiting pair.
        if let Some(last) = last_ns.filter(|l| t.saturating_sub(*l) > timeout_ns) {
            if let Some(stamp_ns) = lockstep.release() {
                tick(navigator, frames, stamp_ns, last.saturating_add(timeout_ns));
            }
        }
        last_ns = Some(*t);
        feed(navigator, frames, s, *t, topic, e);
        let pair = match e {
            Event::Odom(_, stamp_ns) => Some((PairInput::Odom, *stamp_ns)),
            Event::Humans(_, stamp_ns, _) => Some((PairInput::Humans, *stamp_ns)),
            Event::Goal(..) => {
                if let Some(stamp_ns) = lockstep.release() {
                    tick(navigator, frames, stamp_ns, *t);
                }
                None
            }
            Event::Clock(_) | Event::Cmd(_) | Event::WrongFrame(_) | Event::Transforms(..) => None,
        };
        if let Some((input, stamp_ns)) = pair {
            let now = NavTime {
                stamp: pair_time(stamp_ns),
                steady: *t as f64 * 1e-9,
            };
            let no_goal_yet = navigator.input_ages(now).goal.is_none();
            if let Some(stamp_ns) = lockstep.on_pair_input(input, stamp_ns, no_goal_yet) {
                tick(navigator, frames, stamp_ns, *t);
            }
        }
    }
    if let (Some(last), Some(stamp_ns)) = (last_ns, lockstep.release()) {
        tick(navigator, frames, stamp_ns, last.saturating_add(timeout_ns));
    }
    slots
}

/// Stage 5 of the module docs: matches the recorded commands to the slots and sums up.
fn tally(
    s: &mut ReplaySummary,
    slots: &[Slot],
    recorded: &[(u64, Command)],
    start: u64,
    keep_ticks: bool,
) {
    let mut next_cmd = 0;
    let (mut delta_sum, mut planning_sum) = (0.0, 0.0);
    for slot in slots {
        let time = slot.time_ns as f64 * 1e-9;
        // Earlier recorded commands had no tick.
        while recorded
            .get(next_cmd)
            .is_some_and(|(t, _)| *t < slot.time_ns)
        {
            next_cmd += 1;
            s.recorded_only += 1;
        }
        let rec = recorded
            .get(next_cmd)
            .filter(|(t, _)| *t < slot.window_end_ns)
            .map(|(_, c)| *c);
        if rec.is_some() {
            next_cmd += 1;
        }
        let Some((stamp, out)) = &slot.tick else {
            s.ticks_without_clock += 1;
            s.recorded_only += usize::from(rec.is_some());
            continue;
        };
        s.ticks += 1;
        s.duration = time - start as f64 * 1e-9;
        planning_sum += out.planning_ms;
        s.planning_ms_max = s.planning_ms_max.max(out.planning_ms);
        match out.action {
            TickAction::Command(_) => s.commands += 1,
            TickAction::Stop(_) => s.zero_commands += 1,
            TickAction::Silent => s.silent += 1,
        }
        let reason = out.reason.as_ref().map(|e| e.label());
        if let Some(label) = reason {
            *s.stops_by_reason.entry(label.to_string()).or_default() += 1;
        }
        let d = match (out.command(), &rec) {
            (Some(c), Some(r)) => Some(delta(c, r)),
            (Some(_), None) => {
                s.replayed_only += 1;
                None
            }
            (None, Some(_)) => {
                s.recorded_only += 1;
                None
            }
            (None, None) => None,
        };
        if let Some(d) = d {
            s.compared += 1;
            delta_sum += d;
            if s.max_delta.is_none_or(|m| d > m) {
                s.max_delta = Some(d);
                s.max_delta_time = Some(time);
            }
        }
        if keep_ticks {
            s.tick_log.push(ReplayTick {
                time,
                stamp: *stamp,
                action: out.action,
                reason,
                recorded: rec,
                delta: d,
            });
        }
    }
    s.recorded_only += recorded.len() - next_cmd.min(recorded.len());
    s.mean_delta = (s.compared > 0).then(|| delta_sum / s.compared as f64);
    if s.ticks > 0 {
        s.planning_ms_mean = planning_sum / s.ticks as f64;
    }
}

impl fmt::Display for ReplaySummary {
    /// A markdown table of the summary.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let clock = if self.sim_clock { "/clock" } else { "log time" };
        writeln!(
            f,
            "replay of {} with policy `{}` (control period {} s, ROS clock: {clock})\n",
            self.bag.display(),
            self.policy,
            self.control_period
        )?;
        writeln!(f, "| quantity | value |\n|---|---|")?;
        let mut row = |k: &str, v: String| writeln!(f, "| {k} | {v} |");
        row("bag time replayed", format!("{:.2} s", self.duration))?;
        row("ticks", self.ticks.to_string())?;
        if self.ticks_without_clock > 0 {
            row("ticks before /clock", self.ticks_without_clock.to_string())?;
        }
        row("fresh commands", self.commands.to_string())?;
        row("zero commands (stops)", self.zero_commands.to_string())?;
        row("silent ticks", self.silent.to_string())?;
        for (reason, n) in &self.stops_by_reason {
            row(&format!("ticks without command: {reason}"), n.to_string())?;
        }
        for (topic, n) in &self.inputs {
            row(&format!("inputs fed: {topic}"), n.to_string())?;
        }
        for (reason, n) in &self.rejected {
            row(&format!("inputs rejected: {reason}"), n.to_string())?;
        }
        let d = &self.dropped_tracks;
        if d.total() > 0 {
            row(
                "tracks dropped: invalid / low confidence / occluded",
                format!("{} / {} / {}", d.invalid, d.low_confidence, d.occluded),
            )?;
        }
        row("recorded cmd_vel", self.recorded_commands.to_string())?;
        row("compared commands", self.compared.to_string())?;
        let opt = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{x:.3e} m/s"));
        row("mean \\|Δcmd\\|", opt(self.mean_delta))?;
        let at = self
            .max_delta_time
            .map_or(String::new(), |t| format!(" at t = {t:.2} s"));
        row("max \\|Δcmd\\|", format!("{}{at}", opt(self.max_delta)))?;
        row("replayed without recorded", self.replayed_only.to_string())?;
        row("recorded without replayed", self.recorded_only.to_string())?;
        row(
            "planning time mean / max",
            format!(
                "{:.3} / {:.3} ms",
                self.planning_ms_mean, self.planning_ms_max
            ),
        )
    }
}
