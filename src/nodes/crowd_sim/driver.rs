//! The robot side of `camrl_crowd_sim`: a [`RobotPolicy`] that `run_episode` asks for every
//! action, answered over DDS (lockstep or free-running), and the episode sequence around it.
//!
//! Owns: per-step publishing, waiting for and validating commands, the base's yaw, episode
//! starts (reset messages, settle) and ends (`~/episode`, recording). Does not own DDS
//! set-up (the parent module) or the simulator (`run_episode`).
//!
//! One episode ([`Driver::run_all`]):
//! 1. [`Driver::begin_episode`]: base reset, `/clock` and goal stamped 0, settle;
//! 2. `run_episode` → [`RobotPolicy::act`] per step: publish the state, get a command
//!    ([`Driver::lockstep`] or [`Driver::free_running`]), validate and rotate it;
//! 3. [`Driver::end_episode`]: log, `~/episode`, recording time offset.

use std::f64::consts::PI;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use ros2_client::Publisher;

use super::messages::{
    clock_msg, episode_json, goal_msg, sim_command, state_messages, SimCommand, SimStateMessages,
};
use super::node::{eval_spec, ReceivedCommand, SimNodeError, SimRecorder, SimRun};
use super::params::CrowdSimConfig;
use crate::eval::EvalReport;
use crate::geometry::wrap_angle;
use crate::ros::msgs::camrl_msgs::TrackedHumanArray;
use crate::ros::msgs::geometry_msgs::{PoseStamped, Twist};
use crate::ros::msgs::nav_msgs::Odometry;
use crate::ros::msgs::rosgraph_msgs::Clock;
use crate::ros::msgs::std_msgs::StringMsg;
use crate::ros::msgs::tf2_msgs::TFMessage;
use crate::sim::{
    run_episode, scenario, EpisodeRecord, Observation, PolicyError, RobotPolicy, World,
};

/// Publishers and the command channel: what the driver needs while episodes run.
pub(super) struct SimIo {
    pub(super) clock: Publisher<Clock>,
    pub(super) goal: Publisher<PoseStamped>,
    pub(super) humans: Publisher<TrackedHumanArray>,
    pub(super) odom: Publisher<Odometry>,
    pub(super) tf: Publisher<TFMessage>,
    pub(super) episode: Publisher<StringMsg>,
    pub(super) commands: mpsc::Receiver<ReceivedCommand>,
}

impl SimIo {
    fn publish_state(&self, m: &SimStateMessages) {
        // NOTE: order matters for a navigator that reacts to the humans + odom pair: clock
        // and goal first, so that they are there when the pair triggers a decision.
        log_publish("/clock", self.clock.publish(m.clock));
        log_publish("goal_pose", self.goal.publish(m.goal.clone()));
        log_publish("humans", self.humans.publish(m.humans.clone()));
        log_publish("odom", self.odom.publish(m.odom.clone()));
        log_publish("/tf", self.tf.publish(m.tf.clone()));
    }
}

fn log_publish<E: std::fmt::Debug>(topic: &str, result: Result<(), E>) {
    if let Err(e) = result {
        log::debug!("publishing {topic} failed: {e:?}");
    }
}

/// Drives the robot of [`run_episode`] over DDS: the [`RobotPolicy`] of the node.
pub(super) struct Driver<'a> {
    io: SimIo,
    config: &'a CrowdSimConfig,
    recorder: Option<&'a mut (dyn SimRecorder + Send)>,
    stop: &'a AtomicBool,
    /// Base heading, rad (turns only by `angular.z`; 0 at every episode start).
    yaw: f64,
    /// Current case and seed, for errors.
    case: usize,
    seed: u64,
    /// Recording time of this episode's t = 0, ns.
    offset_ns: u64,
    /// Free-running: the newest command and the next tick.
    held: Option<ReceivedCommand>,
    deadline: Option<Instant>,
    /// Commands replaced by zero in this episode.
    replaced: usize,
    /// The typed failure behind a `PolicyError` returned to `run_episode`.
    failure: Option<SimNodeError>,
}

impl<'a> Driver<'a> {
    pub(super) fn new(
        io: SimIo,
        config: &'a CrowdSimConfig,
        recorder: Option<&'a mut (dyn SimRecorder + Send)>,
        stop: &'a AtomicBool,
    ) -> Self {
        Driver {
            io,
            config,
            recorder,
            stop,
            yaw: 0.0,
            case: 0,
            seed: 0,
            offset_ns: 0,
            held: None,
            deadline: None,
            replaced: 0,
            failure: None,
        }
    }

    fn record(
        &mut self,
        f: impl FnOnce(&mut dyn SimRecorder) -> Result<(), String>,
    ) -> Result<(), SimNodeError> {
        match self.recorder.as_deref_mut() {
            Some(r) => f(r).map_err(SimNodeError::Record),
            None => Ok(()),
        }
    }

    fn time_ns(&self, stamp: f64) -> u64 {
        self.offset_ns + (stamp.max(0.0) * 1e9).round() as u64
    }

    pub(super) fn run_all(&mut self) -> Result<SimRun, SimNodeError> {
        let config = self.config;
        let mut records = Vec::with_capacity(config.episodes);
        let mut first_trajectory = None;
        for k in 0..config.episodes {
            if self.stop.load(Ordering::Relaxed) {
                return Err(SimNodeError::Interrupted);
            }
            self.case = config.first_case + k;
            self.seed = config.seed(k);
            let mut world =
                scenario::generate(config.scenario, &config.sim, config.n_humans, self.seed);
            self.begin_episode(&world, k == 0)?;
            let keep = k == 0 && config.trajectory_png.is_some();
            let (case, seed) = (self.case, self.seed);
            let (record, trajectory) =
                match run_episode(&mut world, &config.sim, self, case, seed, keep) {
                    Ok(done) => done,
                    Err(source) => {
                        return Err(self.failure.take().unwrap_or(SimNodeError::Episode {
                            case,
                            seed,
                            source,
                        }))
                    }
                };
            if k == 0 {
                first_trajectory = trajectory;
            }
            self.end_episode(k, &record)?;
            records.push(record);
        }
        let report = EvalReport::new(&eval_spec(config), &config.report_policy, records);
        Ok(SimRun {
            report,
            first_trajectory,
        })
    }

    /// Resets the base and tells the navigator: `/clock` and the goal stamped with the new
    /// episode's start, then `episode_settle` seconds for them to arrive. Before the first
    /// episode the two are re-sent every 50 ms for at least 0.5 s: the navigator's readers
    /// may match our writers a little after ours matched theirs (DESIGN §7 (6)), and its
    /// first decision must already have the goal.
    fn begin_episode(&mut self, world: &World, first: bool) -> Result<(), SimNodeError> {
        self.yaw = 0.0;
        self.held = None;
        self.deadline = None;
        self.replaced = 0;
        let settle = Duration::from_secs_f64(self.config.episode_settle);
        let settle = if first {
            settle.max(Duration::from_millis(500))
        } else {
            settle
        };
        let start = Instant::now();
        loop {
            log_publish("/clock", self.io.clock.publish(clock_msg(world.time)));
            let goal = goal_msg(world.robot.goal, world.time, &self.config.odom_frame);
            log_publish("goal_pose", self.io.goal.publish(goal));
            let left = settle.saturating_sub(start.elapsed());
            if !first || left.is_zero() {
                std::thread::sleep(left);
                return Ok(());
            }
            std::thread::sleep(left.min(Duration::from_millis(50)));
        }
    }

    fn end_episode(&mut self, k: usize, record: &EpisodeRecord) -> Result<(), SimNodeError> {
        let config = self.config;
        if self.replaced > 0 {
            log::warn!(
                "case {}: {} non-finite cmd_vel replaced by zero",
                record.case,
                self.replaced
            );
        }
        log::info!(
            "episode {}/{} case {} (seed {}): {} at t = {:.2} s, path {:.2} m, min separation {:.3} m",
            k + 1,
            config.episodes,
            record.case,
            record.seed,
            record.outcome,
            record.time,
            record.path_length,
            record.min_separation
        );
        let msg = StringMsg {
            data: episode_json(
                record,
                k,
                config.episodes,
                &config.scenario.to_string(),
                config.n_humans,
            ),
        };
        let t = self.time_ns(record.time);
        self.record(|r| r.episode(t, &msg))?;
        log_publish("~/episode", self.io.episode.publish(msg));
        // The next episode's recording starts 1 s after this one ended.
        self.offset_ns = t + 1_000_000_000;
        Ok(())
    }

    fn publish(&mut self, msgs: &SimStateMessages, stamp: f64) -> Result<(), SimNodeError> {
        let t = self.time_ns(stamp);
        self.record(|r| r.state(t, msgs))?;
        self.io.publish_state(msgs);
        Ok(())
    }

    fn take_command(&mut self, cmd: &ReceivedCommand, stamp: f64) -> Result<(), SimNodeError> {
        let t = self.time_ns(stamp);
        self.record(|r| r.command(t, cmd))
    }

    /// Lockstep: publish, then wait for the command of exactly this state.
    fn lockstep(&mut self, msgs: &SimStateMessages, stamp: f64) -> Result<Twist, SimNodeError> {
        // Anything queued answers an earlier state (or is a navigator's stop): not ours.
        let stale = self.io.commands.try_iter().count();
        if stale > 0 {
            log::debug!("t = {stamp:.2} s: dropped {stale} queued cmd_vel");
        }
        self.publish(msgs, stamp)?;
        let start = Instant::now();
        let timeout = Duration::from_secs_f64(self.config.step_timeout);
        let resend = Duration::from_secs_f64(self.config.resend_period);
        let mut last_sent = start;
        loop {
            let now = Instant::now();
            let wait = (last_sent + resend)
                .min(start + timeout)
                .saturating_duration_since(now);
            match self.io.commands.recv_timeout(wait) {
                Ok(cmd) => {
                    if self.config.stamped_cmd_vel && cmd.stamp != Some(msgs.clock.clock) {
                        log::debug!(
                            "t = {stamp:.2} s: ignoring a cmd_vel stamped {:?}",
                            cmd.stamp
                        );
                        continue;
                    }
                    self.take_command(&cmd, stamp)?;
                    return Ok(cmd.twist);
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if self.stop.load(Ordering::Relaxed) {
                        return Err(SimNodeError::Interrupted);
                    }
                    let waited = start.elapsed();
                    if waited >= timeout {
                        return Err(SimNodeError::NavigatorDead {
                            case: self.case,
                            seed: self.seed,
                            stamp,
                            waited: waited.as_secs_f64(),
                        });
                    }
                    if last_sent.elapsed() >= resend {
                        // Best-effort samples published before the navigator's readers
                        // matched are gone (DESIGN §7 (6)): send the same state again.
                        log::debug!("t = {stamp:.2} s: no cmd_vel yet, re-publishing the state");
                        self.publish(msgs, stamp)?;
                        last_sent = Instant::now();
                    }
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(SimNodeError::NavigatorDead {
                        case: self.case,
                        seed: self.seed,
                        stamp,
                        waited: start.elapsed().as_secs_f64(),
                    })
                }
            }
        }
    }

    /// Free-running: publish, sleep to the next tick, take the newest command (zero when
    /// none arrived or the newest is older than `step_timeout`).
    fn free_running(
        &mut self,
        msgs: &SimStateMessages,
        stamp: f64,
        dt: f64,
    ) -> Result<Twist, SimNodeError> {
        self.publish(msgs, stamp)?;
        let period = Duration::from_secs_f64(dt / self.config.rate);
        let deadline = self.deadline.unwrap_or_else(|| Instant::now() + period);
        std::thread::sleep(deadline.saturating_duration_since(Instant::now()));
        self.deadline = Some(deadline + period);
        while let Ok(cmd) = self.io.commands.try_recv() {
            self.take_command(&cmd, stamp)?;
            self.held = Some(cmd);
        }
        let fresh = self
            .held
            .as_ref()
            .filter(|c| c.received.elapsed().as_secs_f64() <= self.config.step_timeout);
        Ok(fresh.map(|c| c.twist).unwrap_or_default())
    }
}

impl RobotPolicy for Driver<'_> {
    fn name(&self) -> String {
        self.config.report_policy.clone()
    }

    fn act(&mut self, obs: &Observation<'_>) -> Result<crate::geometry::Vec2, PolicyError> {
        // SIGINT/SIGTERM end the episode at the next step, whatever the mode: a navigator
        // that answers every state would otherwise keep a lockstep run (and a free-running
        // one always) going to the episode's end.
        if self.stop.load(Ordering::Relaxed) {
            self.failure = Some(SimNodeError::Interrupted);
            return Err(PolicyError::Backend("interrupted".into()));
        }
        let stamp = obs.time;
        let msgs = state_messages(
            obs.robot,
            obs.humans,
            self.yaw,
            stamp,
            &self.config.odom_frame,
            &self.config.base_frame,
        );
        let twist = if self.config.lockstep {
            self.lockstep(&msgs, stamp)
        } else {
            self.free_running(&msgs, stamp, obs.time_step)
        };
        let twist = match twist {
            Ok(t) => t,
            Err(e) => {
                let text = e.to_string();
                self.failure = Some(e);
                return Err(PolicyError::Backend(text));
            }
        };
        let SimCommand {
            velocity_odom,
            yaw_rate,
            replaced,
        } = sim_command(&twist, self.yaw);
        if replaced {
            if self.replaced == 0 {
                log::warn!(
                    "t = {stamp:.2} s: non-finite cmd_vel {:?} treated as zero",
                    twist
                );
            }
            self.replaced += 1;
        }
        self.yaw += yaw_rate * obs.time_step;
        if !(-PI..=PI).contains(&self.yaw) {
            // A huge finite yaw rate would otherwise add up to ∞ in a few steps (NaN
            // orientation, every later command replaced). Within (-π, π] nothing changes.
            self.yaw = wrap_angle(self.yaw);
        }
        Ok(velocity_odom)
    }
}
