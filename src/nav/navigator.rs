//! [`Navigator`]: input buffers → joint state → policy → limited base-frame command, plus the
//! node's output rule ([`Navigator::tick`]).
//!
//! This module owns the per-stream input slots, the goal latch, the last command (the
//! acceleration reference) and the stop/silence state. It does not own clocks (the caller
//! passes [`NavTime`]), message types (see `input.rs`) or any I/O.

use super::config::NavConfig;
use super::error::{ConfigError, InputKind, NavError};
use super::goal::{goal_reached, is_new_goal};
use super::input::{GoalInput, HumansInput, OdomInput};
use super::limits::{base_to_odom, limit_velocity, odom_to_base};
use super::output::{Command, HumanAttention, InputAges, TickAction, TickOutput};
use super::tracking::{filter_humans, predict_position, select_nearest, TrackDrops};
use super::watchdog::{check_fresh, InputSlot, InputTimes, NavTime};
use crate::geometry::{wrap_angle, Vec2};
use crate::sim::{AgentState, ObservableState, Observation, RobotPolicy};
use std::time::Instant;

/// The navigation core: drives any [`RobotPolicy`] from tracked humans, odometry and a goal.
///
/// How a decision works ([`Navigator::plan`]):
/// 1. the caller's clocks are checked; a reached goal stays reached until a new goal;
/// 2. odometry, then the goal, must exist, be valid and be fresh (`input_timeout`,
///    `goal_timeout`; both clocks, see [`crate::nav::check_fresh`]);
/// 3. the goal check ([`crate::nav::goal_reached`]) runs on the odom-frame pose;
/// 4. the humans must be valid and fresh; their positions are predicted to `now.stamp`, the
///    `max_humans` nearest kept, and every kept track's own stamp checked too;
/// 5. the robot's [`AgentState`] is built in the odom frame: odometry pose, the twist rotated
///    from the base into the odom frame, the goal, `v_pref`, `robot_radius`;
/// 6. the policy is asked for an odom-frame velocity;
/// 7. the speed cap and the acceleration limit relative to the last command (or the measured
///    velocity after a stop) are applied ([`crate::nav::limit_velocity`]); the result is
///    rotated into the base frame.
///
/// Any failure is a typed [`NavError`]; [`Navigator::tick`] turns failures into the node's
/// "one zero command, then silence" rule. Nothing here panics.
///
/// Performance note: after the first decisions the scratch buffers have grown and a decision
/// allocates only what the policy and the attention list allocate.
pub struct Navigator {
    config: NavConfig,
    policy: Box<dyn RobotPolicy>,
    odom: InputSlot<OdomInput>,
    humans: InputSlot<HumansInput>,
    goal: InputSlot<GoalInput>,
    /// Stamp of the first message of the current goal, s: the policy's episode clock.
    goal_start: f64,
    /// Latched when the goal is reached; cleared by a new goal.
    reached: bool,
    /// The last command, odom frame, m/s; `None` after a failure (the base was told to stop).
    last_command_odom: Option<Vec2>,
    /// True once the zero command of the current failure has been issued.
    stopped: bool,
    /// Label of the last failure logged, to log once per change.
    last_logged: Option<&'static str>,
    // Scratch, reused across decisions.
    predicted: Vec<Vec2>,
    radii: Vec<f64>,
    kept: Vec<usize>,
    kept_ids: Vec<u64>,
    observed: Vec<ObservableState>,
    attention: Vec<HumanAttention>,
}

impl std::fmt::Debug for Navigator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Navigator")
            .field("config", &self.config)
            .field("policy", &self.policy.name())
            .field("reached", &self.reached)
            .field("stopped", &self.stopped)
            .field("last_command_odom", &self.last_command_odom)
            .finish_non_exhaustive()
    }
}

fn invalid(what: &str, value: f64) -> NavError {
    NavError::InvalidInput {
        what: what.to_string(),
        value,
    }
}

/// The first non-finite `(name, value)`, as an [`NavError::InvalidInput`].
fn check_finite(fields: &[(&str, f64)]) -> Result<(), NavError> {
    match fields.iter().find(|(_, v)| !v.is_finite()) {
        Some((name, v)) => Err(invalid(name, *v)),
        None => Ok(()),
    }
}

impl Navigator {
    /// A navigator with a validated `config`, driving `policy`; no inputs yet.
    pub fn new(config: NavConfig, policy: Box<dyn RobotPolicy>) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Navigator {
            config,
            policy,
            odom: InputSlot::new(InputKind::Odom),
            humans: InputSlot::new(InputKind::Humans),
            goal: InputSlot::new(InputKind::Goal),
            goal_start: 0.0,
            reached: false,
            last_command_odom: None,
            stopped: false,
            last_logged: None,
            predicted: Vec::new(),
            radii: Vec::new(),
            kept: Vec::new(),
            kept_ids: Vec::new(),
            observed: Vec::new(),
            attention: Vec::new(),
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &NavConfig {
        &self.config
    }

    /// Validates the whole new configuration, then swaps it in; on error the old one stays.
    pub fn set_config(&mut self, config: NavConfig) -> Result<(), ConfigError> {
        config.validate()?;
        self.config = config;
        Ok(())
    }

    /// The policy's short name (`orca`, `cam_rl`, …).
    pub fn policy_name(&self) -> String {
        self.policy.name()
    }

    /// Stores the newest odometry, received at steady time `received` (s). An invalid message
    /// (any non-finite value) is returned as an error *and* replaces the old odometry, so
    /// planning stops until valid odometry arrives.
    pub fn set_odom(&mut self, odom: OdomInput, received: f64) -> Result<(), NavError> {
        let checked = check_finite(&[
            ("odom.stamp", odom.stamp),
            ("odom.received", received),
            ("odom.x", odom.x),
            ("odom.y", odom.y),
            ("odom.yaw", odom.yaw),
            ("odom.vx", odom.vx),
            ("odom.vy", odom.vy),
            ("odom.wz", odom.wz),
        ]);
        let times = InputTimes {
            stamp: odom.stamp,
            received,
        };
        self.odom.store(checked.clone().map(|()| odom), times);
        checked
    }

    /// Stores the newest batch of humans, received at steady time `received` (s), without its
    /// bad tracks: an invalid, low-confidence or (if so configured) occluded track is dropped
    /// and counted in the returned [`TrackDrops`] ([`crate::nav::filter_humans`]). An empty
    /// batch is valid. A batch with a non-finite stamp (or receive time) is returned as an
    /// error and replaces the old one, so planning stops until a valid batch arrives.
    pub fn set_humans(
        &mut self,
        mut humans: HumansInput,
        received: f64,
    ) -> Result<TrackDrops, NavError> {
        let checked = check_finite(&[("humans.received", received)])
            .and_then(|()| filter_humans(&mut humans, &self.config));
        let times = InputTimes {
            stamp: humans.stamp,
            received,
        };
        let stored = match &checked {
            Ok(_) => Ok(humans),
            Err(e) => Err(e.clone()),
        };
        self.humans.store(stored, times);
        checked
    }

    /// The newest valid batch of humans as stored (bad tracks dropped), however old.
    pub fn humans(&self) -> Option<&HumansInput> {
        self.humans.value()
    }

    /// Stores the goal, received at steady time `received` (s). A new goal (new position, or
    /// stamped earlier than the current one: see [`crate::nav::is_new_goal`]) starts a new
    /// episode (the reached latch is cleared, the policy reset); the same goal re-published
    /// only refreshes its age. An invalid goal is returned as an error and replaces the old
    /// one.
    pub fn set_goal(&mut self, goal: GoalInput, received: f64) -> Result<(), NavError> {
        let checked = check_finite(&[
            ("goal.stamp", goal.stamp),
            ("goal.received", received),
            ("goal.x", goal.x),
            ("goal.y", goal.y),
        ]);
        let times = InputTimes {
            stamp: goal.stamp,
            received,
        };
        match checked {
            Ok(()) => {
                if is_new_goal(self.goal.value(), &goal) {
                    self.reached = false;
                    self.goal_start = goal.stamp;
                    self.policy.reset();
                }
                self.goal.store(Ok(goal), times);
            }
            Err(ref e) => {
                self.reached = false;
                self.goal.store(Err(e.clone()), times);
            }
        }
        checked
    }

    /// Moves the stored goal to `(x, y)` (odom frame, m) without starting a new episode or
    /// refreshing its age: the goal is fixed in another frame (e.g. `map`) that moves relative
    /// to odom, and is re-transformed every decision. `false` (nothing changed) when there is
    /// no valid goal or a value is not finite.
    pub fn move_goal(&mut self, x: f64, y: f64) -> bool {
        let (Some(goal), Some(times)) = (self.goal.value().copied(), self.goal.times()) else {
            return false;
        };
        if !(x.is_finite() && y.is_finite()) {
            return false;
        }
        self.goal.store(Ok(GoalInput { x, y, ..goal }), times);
        true
    }

    /// Marks `input` unusable with `error` (e.g. [`NavError::TransformUnavailable`]), as an
    /// invalid message stamped `stamp` and received at `received` (s) would: planning stops
    /// until a valid message of that input is stored.
    pub fn invalidate(&mut self, input: InputKind, error: NavError, stamp: f64, received: f64) {
        let times = InputTimes { stamp, received };
        match input {
            InputKind::Odom => self.odom.store(Err(error), times),
            InputKind::Humans => self.humans.store(Err(error), times),
            InputKind::Goal => {
                self.reached = false;
                self.goal.store(Err(error), times);
            }
        }
    }

    /// The stored valid goal (odom frame), however old.
    pub fn goal(&self) -> Option<&GoalInput> {
        self.goal.value()
    }

    /// Forgets the goal: planning reports [`NavError::MissingInput`] until a new one.
    pub fn clear_goal(&mut self) {
        self.goal.clear();
        self.reached = false;
    }

    /// The base was told to stop from outside the navigator (camrl_nav's lifecycle
    /// deactivation, or commands not sent while inactive): the next command ramps from the
    /// measured velocity rather than from a command the base never followed, and a failure
    /// before it is silent (its zero was sent). Inputs and the goal are kept.
    pub fn mark_stopped(&mut self) {
        self.last_command_odom = None;
        self.stopped = true;
    }

    /// Forgets every input, the goal latch and the last command, and resets the policy (e.g.
    /// after the ROS clock jumped back at a simulator reset).
    pub fn reset(&mut self) {
        self.odom.clear();
        self.humans.clear();
        self.goal.clear();
        self.reached = false;
        self.last_command_odom = None;
        self.attention.clear();
        self.policy.reset();
    }

    /// Whether the current goal has been reached (latched until a new goal).
    pub fn is_goal_reached(&self) -> bool {
        self.reached
    }

    /// Attention per kept human of the last successful [`Navigator::plan`], nearest first.
    pub fn attention(&self) -> &[HumanAttention] {
        &self.attention
    }

    /// Age of each input's newest message at `now`, s.
    pub fn input_ages(&self, now: NavTime) -> InputAges {
        InputAges {
            odom: self.odom.age(now),
            humans: self.humans.age(now),
            goal: self.goal.age(now),
        }
    }

    /// Plans one command for `now`: the policy's velocity, limited and rotated into the base
    /// frame, or why not (module and type docs give the stages). Call once per
    /// `control_period`: the acceleration limit allows `max_accel · control_period` per call.
    ///
    /// ```
    /// use camrl::nav::{GoalInput, HumansInput, NavConfig, NavTime, Navigator, OdomInput};
    /// use camrl::sim::{OrcaParams, OrcaRobot};
    /// # fn main() -> Result<(), Box<dyn std::error::Error>> {
    /// let mut nav = Navigator::new(NavConfig::default(), Box::new(OrcaRobot::new(OrcaParams::default())))?;
    /// // Robot at the origin facing +y (yaw 90°), at rest; goal 5 m ahead; nobody around.
    /// let yaw = std::f64::consts::FRAC_PI_2;
    /// nav.set_odom(OdomInput { stamp: 10.0, x: 0.0, y: 0.0, yaw, vx: 0.0, vy: 0.0, wz: 0.0 }, 100.0)?;
    /// nav.set_goal(GoalInput { stamp: 10.0, x: 0.0, y: 5.0 }, 100.0)?;
    /// nav.set_humans(HumansInput { stamp: 10.0, humans: vec![] }, 100.0)?;
    /// let cmd = nav.plan(NavTime { stamp: 10.1, steady: 100.1 })?;
    /// // Straight ahead in the base frame, at the acceleration limit 2.0 m/s² · 0.25 s.
    /// assert!((cmd.vx - 0.5).abs() < 1e-9 && cmd.vy.abs() < 1e-9 && cmd.wz == 0.0);
    /// assert_eq!(cmd.stamp, 10.1);
    /// # Ok(()) }
    /// ```
    pub fn plan(&mut self, now: NavTime) -> Result<Command, NavError> {
        let result = self.plan_inner(now);
        if result.is_err() {
            // The caller stops the base on any failure: the next command ramps from the
            // measured velocity, not from a command the base no longer follows.
            self.last_command_odom = None;
            self.attention.clear();
        }
        result
    }

    fn plan_inner(&mut self, now: NavTime) -> Result<Command, NavError> {
        check_finite(&[("now.stamp", now.stamp), ("now.steady", now.steady)])?;
        if self.reached {
            return Err(NavError::GoalReached);
        }
        let odom = *self.odom.fresh(now, self.config.input_timeout)?;
        let goal = *self.goal.fresh(now, self.config.goal_timeout)?;
        if goal_reached(
            odom.position_odom(),
            goal.position_odom(),
            self.config.goal_tolerance,
        ) {
            self.reached = true;
            return Err(NavError::GoalReached);
        }
        self.observe_humans(now, odom.position_odom())?;

        // NOTE: odometry twist is in the base (child) frame; the policy works in odom.
        let velocity_odom = base_to_odom(odom.velocity_base(), odom.yaw);
        let robot = AgentState {
            position: odom.position_odom(),
            velocity: velocity_odom,
            radius: self.config.robot_radius,
            goal: goal.position_odom(),
            v_pref: self.config.v_pref,
            heading: wrap_angle(odom.yaw),
        };
        let obs = Observation {
            robot: &robot,
            humans: &self.observed,
            time: (now.stamp - self.goal_start).max(0.0),
            time_step: self.config.control_period,
            next_humans: None,
            human_ids: Some(&self.kept_ids),
        };
        let wanted = self
            .policy
            .act(&obs)
            .map_err(|e| NavError::PolicyFailed(e.to_string()))?;
        if !(wanted.x.is_finite() && wanted.y.is_finite()) {
            return Err(NavError::NonFiniteCommand);
        }
        let reference = self.last_command_odom.unwrap_or(velocity_odom);
        let cmd_odom = limit_velocity(
            wanted,
            reference,
            self.config.max_speed,
            self.config.max_velocity_step(),
        );
        let cmd_base = odom_to_base(cmd_odom, odom.yaw);
        if !(cmd_base.x.is_finite() && cmd_base.y.is_finite()) {
            return Err(NavError::NonFiniteCommand);
        }
        self.collect_attention();
        self.last_command_odom = Some(cmd_odom);
        Ok(Command {
            vx: cmd_base.x,
            vy: cmd_base.y,
            wz: 0.0,
            stamp: now.stamp,
        })
    }

    /// Fills `observed` and `kept_ids` with the nearest `max_humans`, predicted to `now`.
    fn observe_humans(&mut self, now: NavTime, robot: Vec2) -> Result<(), NavError> {
        let timeout = self.config.input_timeout;
        let batch = self.humans.fresh(now, timeout)?;
        let received = self.humans.times().map_or(now.steady, |t| t.received);
        self.predicted.clear();
        self.radii.clear();
        for t in &batch.humans {
            let at = if self.config.predict_humans {
                now.stamp
            } else {
                t.stamp
            };
            self.predicted.push(predict_position(t, at));
            self.radii
                .push(t.radius.unwrap_or(self.config.human_radius));
        }
        select_nearest(
            robot,
            &self.predicted,
            &self.radii,
            self.config.max_humans,
            &mut self.kept,
        );
        self.observed.clear();
        self.kept_ids.clear();
        for &i in &self.kept {
            // INVARIANT: `kept` indexes `batch.humans`, `predicted` and `radii` (same length);
            // `get` keeps even a broken invariant from panicking in the control loop.
            let (Some(t), Some(&position), Some(&radius)) = (
                batch.humans.get(i),
                self.predicted.get(i),
                self.radii.get(i),
            ) else {
                continue;
            };
            // A tracker may stamp each track with its last detection: a coasting track is
            // as stale as a silent tracker.
            check_fresh(
                InputKind::Humans,
                InputTimes {
                    stamp: t.stamp,
                    received,
                },
                now,
                timeout,
            )?;
            self.observed.push(ObservableState {
                position,
                velocity: t.velocity,
                radius,
            });
            self.kept_ids.push(t.id);
        }
        Ok(())
    }

    /// Maps the policy's attention (order of the observed humans) back to track ids.
    fn collect_attention(&mut self) {
        self.attention.clear();
        if let Some(weights) = self.policy.attention() {
            if weights.len() == self.kept_ids.len() {
                let pairs = self.kept_ids.iter().zip(weights);
                self.attention
                    .extend(pairs.map(|(&id, &weight)| HumanAttention { id, weight }));
            } else {
                log::debug!(
                    "policy attention has {} weights for {} humans; ignored",
                    weights.len(),
                    self.kept_ids.len()
                );
            }
        }
    }

    /// One control period with the node's output rule: a fresh command when healthy; on a
    /// failure exactly one zero command, then silence until healthy again (a reached goal
    /// stays silent until a new goal). Never re-sends an old command. Failures are logged once
    /// per change of reason (`warn`, `info` for a reached goal).
    pub fn tick(&mut self, now: NavTime) -> TickOutput {
        let start = Instant::now();
        let result = self.plan(now);
        let planning_ms = start.elapsed().as_secs_f64() * 1e3;
        match result {
            Ok(cmd) => {
                if self.last_logged.take().is_some() {
                    log::info!("nav: inputs healthy again, resuming");
                }
                self.stopped = false;
                TickOutput {
                    action: TickAction::Command(cmd),
                    reason: None,
                    attention: self.attention.clone(),
                    velocity_odom: self.last_command_odom,
                    planning_ms,
                }
            }
            Err(e) => {
                self.log_failure(&e);
                let action = if self.stopped {
                    TickAction::Silent
                } else {
                    self.stopped = true;
                    TickAction::Stop(Command::zero(now.stamp))
                };
                TickOutput {
                    action,
                    reason: Some(e),
                    attention: Vec::new(),
                    velocity_odom: None,
                    planning_ms,
                }
            }
        }
    }

    fn log_failure(&mut self, e: &NavError) {
        if self.last_logged == Some(e.label()) {
            return;
        }
        self.last_logged = Some(e.label());
        match e {
            NavError::GoalReached => log::info!("nav: goal reached, stopping"),
            other => log::warn!("nav: stopping: {other}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;
    use crate::sim::PolicyError;

    /// Returns a fixed odom-frame velocity, or fails.
    struct Fixed(Result<Vec2, &'static str>);

    impl RobotPolicy for Fixed {
        fn name(&self) -> String {
            "fixed".into()
        }
        fn act(&mut self, _obs: &Observation<'_>) -> Result<Vec2, PolicyError> {
            self.0.map_err(|e| PolicyError::Backend(e.into()))
        }
    }

    const T: NavTime = NavTime {
        stamp: 1.0,
        steady: 50.0,
    };

    fn ready(policy: Fixed) -> Navigator {
        let mut nav = Navigator::new(NavConfig::default(), Box::new(policy)).unwrap();
        let odom = OdomInput::at_rest(1.0);
        nav.set_odom(odom, 50.0).unwrap();
        nav.set_humans(
            HumansInput {
                stamp: 1.0,
                humans: vec![],
            },
            50.0,
        )
        .unwrap();
        nav.set_goal(
            GoalInput {
                stamp: 1.0,
                x: 5.0,
                y: 0.0,
            },
            50.0,
        )
        .unwrap();
        nav
    }

    #[test]
    fn invalid_config_is_rejected_at_construction_and_on_swap() {
        let bad = NavConfig {
            max_accel: 0.0,
            ..NavConfig::default()
        };
        assert!(Navigator::new(bad.clone(), Box::new(Fixed(Ok(vec2(0.0, 0.0))))).is_err());
        let mut nav = ready(Fixed(Ok(vec2(0.0, 0.0))));
        assert!(nav.set_config(bad).is_err());
        assert_eq!(nav.config(), &NavConfig::default());
    }

    #[test]
    fn missing_inputs_are_reported_odom_first() {
        let mut nav =
            Navigator::new(NavConfig::default(), Box::new(Fixed(Ok(vec2(1.0, 0.0))))).unwrap();
        assert_eq!(nav.plan(T), Err(NavError::MissingInput(InputKind::Odom)));
        let odom = OdomInput::at_rest(1.0);
        nav.set_odom(odom, 50.0).unwrap();
        assert_eq!(nav.plan(T), Err(NavError::MissingInput(InputKind::Goal)));
        nav.set_goal(
            GoalInput {
                stamp: 1.0,
                x: 5.0,
                y: 0.0,
            },
            50.0,
        )
        .unwrap();
        assert_eq!(nav.plan(T), Err(NavError::MissingInput(InputKind::Humans)));
    }

    #[test]
    fn policy_failure_is_typed_and_stops_once() {
        let mut nav = ready(Fixed(Err("boom")));
        let out = nav.tick(T);
        assert_eq!(
            out.reason,
            Some(NavError::PolicyFailed(
                "policy computation failed: boom".into()
            ))
        );
        assert_eq!(out.action, TickAction::Stop(Command::zero(1.0)));
        assert_eq!(nav.tick(T).action, TickAction::Silent);
    }

    #[test]
    fn commands_ramp_from_the_last_command_and_restart_from_measured_after_a_stop() {
        let mut nav = ready(Fixed(Ok(vec2(1.0, 0.0))));
        let speeds: Vec<f64> = (0..3).map(|_| nav.plan(T).map(|c| c.vx).unwrap()).collect();
        assert_eq!(speeds, vec![0.5, 1.0, 1.0]);
        assert!(nav
            .plan(NavTime {
                stamp: f64::NAN,
                steady: 50.0
            })
            .is_err());
        // After the failure the reference is the measured velocity (still 0 in the odometry).
        assert_eq!(nav.plan(T).map(|c| c.vx), Ok(0.5));
    }

    #[test]
    fn marked_stopped_the_next_command_ramps_from_measured_and_a_failure_is_silent() {
        let mut nav = ready(Fixed(Ok(vec2(1.0, 0.0))));
        let speeds: Vec<f64> = (0..2).map(|_| nav.plan(T).map(|c| c.vx).unwrap()).collect();
        assert_eq!(speeds, vec![0.5, 1.0]);
        // Told to stop from outside: the ramp restarts from the measured 0 m/s, not 1.0.
        nav.mark_stopped();
        assert!(matches!(nav.tick(T).action, TickAction::Command(c) if c.vx == 0.5));
        // A failure right after a mark is silent: the base already got its zero.
        nav.mark_stopped();
        let stale = NavTime {
            stamp: 1.0,
            steady: 50.0 + 10.0,
        };
        let out = nav.tick(stale);
        assert!(out.reason.is_some());
        assert_eq!(out.action, TickAction::Silent);
        // Inputs and goal were kept: fresh time, commands again.
        assert!(matches!(nav.tick(T).action, TickAction::Command(_)));
    }

    #[test]
    fn non_finite_clock_is_invalid_input_and_the_zero_is_finite() {
        let mut nav = ready(Fixed(Ok(vec2(1.0, 0.0))));
        let out = nav.tick(NavTime {
            stamp: f64::NAN,
            steady: 50.0,
        });
        assert!(
            matches!(out.reason, Some(NavError::InvalidInput { ref what, .. }) if what == "now.stamp")
        );
        assert_eq!(out.action, TickAction::Stop(Command::zero(0.0)));
    }

    #[test]
    fn new_goal_resets_the_latch_and_the_same_goal_does_not() {
        let mut nav = ready(Fixed(Ok(vec2(1.0, 0.0))));
        nav.set_goal(
            GoalInput {
                stamp: 1.0,
                x: 0.1,
                y: 0.0,
            },
            50.0,
        )
        .unwrap();
        assert_eq!(nav.plan(T), Err(NavError::GoalReached));
        nav.set_goal(
            GoalInput {
                stamp: 1.2,
                x: 0.1,
                y: 0.0,
            },
            50.2,
        )
        .unwrap();
        assert!(nav.is_goal_reached());
        nav.set_goal(
            GoalInput {
                stamp: 1.2,
                x: 3.0,
                y: 0.0,
            },
            50.2,
        )
        .unwrap();
        assert!(!nav.is_goal_reached());
        assert!(nav
            .plan(NavTime {
                stamp: 1.2,
                steady: 50.2
            })
            .is_ok());
    }

    #[test]
    fn same_goal_after_the_clock_jumped_back_is_a_new_episode() {
        let mut nav = ready(Fixed(Ok(vec2(1.0, 0.0))));
        nav.set_goal(
            GoalInput {
                stamp: 1.0,
                x: 0.1,
                y: 0.0,
            },
            50.0,
        )
        .unwrap();
        assert_eq!(nav.plan(T), Err(NavError::GoalReached));
        // Simulator reset: clock back to 0, robot back at its start, same goal position.
        let start = NavTime {
            stamp: 0.0,
            steady: 60.0,
        };
        let odom = OdomInput {
            stamp: 0.0,
            x: -5.0,
            y: 0.0,
            yaw: 0.0,
            vx: 0.0,
            vy: 0.0,
            wz: 0.0,
        };
        nav.set_odom(odom, 60.0).unwrap();
        nav.set_humans(
            HumansInput {
                stamp: 0.0,
                humans: vec![],
            },
            60.0,
        )
        .unwrap();
        nav.set_goal(
            GoalInput {
                stamp: 0.0,
                x: 0.1,
                y: 0.0,
            },
            60.0,
        )
        .unwrap();
        assert!(!nav.is_goal_reached());
        assert!(nav.plan(start).is_ok());
    }

    #[test]
    fn a_moved_goal_keeps_its_episode_and_an_invalidated_input_stops_until_replaced() {
        let mut nav = ready(Fixed(Ok(vec2(1.0, 0.0))));
        assert!(nav.plan(T).is_ok());
        // The goal's frame drifted: the goal moves within the episode, its age stays.
        assert!(nav.move_goal(0.1, 0.0));
        assert_eq!(nav.goal().map(|g| (g.x, g.stamp)), Some((0.1, 1.0)));
        assert_eq!(nav.plan(T), Err(NavError::GoalReached));
        assert!(!nav.move_goal(f64::NAN, 0.0));
        let lost = NavError::TransformUnavailable {
            input: InputKind::Humans,
            from: "camera".into(),
            to: "odom".into(),
            reason: "no transform".into(),
        };
        let mut nav = ready(Fixed(Ok(vec2(1.0, 0.0))));
        nav.invalidate(InputKind::Humans, lost.clone(), 1.0, 50.0);
        assert_eq!(nav.plan(T), Err(lost));
        assert!(nav.humans().is_none());
        nav.set_humans(
            HumansInput {
                stamp: 1.0,
                humans: vec![],
            },
            50.0,
        )
        .unwrap();
        assert!(nav.plan(T).is_ok());
        nav.invalidate(InputKind::Goal, NavError::GoalReached, 1.0, 50.0);
        assert!(!nav.move_goal(1.0, 1.0), "no valid goal to move");
    }

    #[test]
    fn input_ages_use_the_larger_clock_age() {
        let nav = ready(Fixed(Ok(vec2(0.0, 0.0))));
        let ages = nav.input_ages(NavTime {
            stamp: 1.1,
            steady: 50.3,
        });
        assert!((ages.odom.unwrap() - 0.3).abs() < 1e-9);
        let empty =
            Navigator::new(NavConfig::default(), Box::new(Fixed(Ok(vec2(0.0, 0.0))))).unwrap();
        assert_eq!(empty.input_ages(T).goal, None);
    }
}
