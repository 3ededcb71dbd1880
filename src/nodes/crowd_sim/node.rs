//! `camrl_crowd_sim`: the paper's crossing scenarios on the same `sim` code as `camrl eval`
//! (`scenario::generate` with the case seeds, `run_episode` → `Simulator::step`), with the
//! robot driven over DDS by whatever publishes `cmd_vel` (normally `camrl_nav`).
//!
//! Owns: the node's set-up and DDS endpoints, and (in `driver.rs`) the lockstep and
//! free-running drivers, episode sequencing and the report. Does not own: the messages
//! (`messages.rs`), topic names (`topics.rs`), parameters (`params.rs`), the simulator, or
//! bags (a [`SimRecorder`], e.g. `recording.rs`'s `BagRecorder`, sees the traffic).
//!
//! How a run works ([`run_crowd_sim`]):
//! 1. the node is created with its parameters declared; publishers of `humans`, `odom`,
//!    `goal_pose`, `/tf`, `/clock`, `~/episode` and a subscription to `cmd_vel` are made on
//!    resolved names; a task forwards every received command to the driver;
//! 2. it waits (`startup_timeout`) until a navigator is matched: a `cmd_vel` publisher and
//!    subscribers of `humans`, `odom` and `goal_pose`;
//! 3. per episode *k*: the world of case `first_case + k` is generated; sim time restarts at
//!    0, and `/clock` and the goal are published stamped 0 `episode_settle` seconds before the
//!    first state (a goal stamped earlier than the last one is a new goal for the navigator
//!    even at the same position, which re-arms its goal latch);
//! 4. [`run_episode`](crate::sim::run_episode) asks the
//!    [`RobotPolicy`](crate::sim::RobotPolicy) of `driver.rs` for every action. In
//!    **lockstep** it publishes the state at *t* (`/clock`, `goal_pose`, `humans`, `odom`,
//!    `/tf`, all stamped *t*), waits for one command (re-publishing every `resend_period`,
//!    giving up after `step_timeout`) and returns it; free-running, it publishes, sleeps to
//!    the next tick of `Δt / rate` wall seconds and takes the newest command;
//! 5. the command (`Twist`, base frame) is validated (NaN → zero, logged) and rotated into
//!    the world frame ([`super::sim_command`]); `run_episode` steps the world by Δt with it;
//! 6. the outcome is logged and published on `~/episode` (`std_msgs/String`, JSON:
//!    `{"episode", "episodes", "scenario", "n_humans", "record"}` with `record` an
//!    `EpisodeRecord`); after the last episode the [`EvalReport`] is returned.
//!
//! Lockstep is deterministic: the simulator is, and each step waits for the command of
//! exactly that state, so a deterministic navigator gives the same episodes on every run
//! (`docs/closed_loop.md` states the limits).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use ros2_client::{Context, Node, NodeOptions, Subscription};
use serde::de::DeserializeOwned;

use super::driver::{Driver, SimIo};
use super::messages::SimStateMessages;
use super::params::{CrowdSimConfig, SimParamsError, SIM_PARAMS};
use super::topics::SimTopics;
use crate::eval::{EvalError, EvalReport, EvalSpec};
use crate::ros::msgs::builtin_interfaces::Time;
use crate::ros::msgs::geometry_msgs::{Twist, TwistStamped};
use crate::ros::msgs::std_msgs::StringMsg;
use crate::ros::startup::NodeSetup;
use crate::ros::{
    create_clock_publisher, create_publisher, create_subscription, new_node, qos, NodeIdentity,
    ParamSet, ParticipantError, RosArgs, RosError, RosMessage,
};
use crate::sim::{SimError, Trajectory};

/// The node's default base name.
pub const NODE_NAME: &str = "camrl_crowd_sim";

/// Everything the node needs before touching DDS: identity, topics, parameters, config.
#[derive(Debug, Clone)]
pub struct SimNodeSetup {
    /// Namespace and name.
    pub identity: NodeIdentity,
    /// The resolved topics.
    pub topics: SimTopics,
    /// The merged parameters (declared on the node).
    pub params: ParamSet,
    /// The validated configuration of `params`.
    pub config: CrowdSimConfig,
}

/// Why the node's set-up failed (bad arguments, names or parameters).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimSetupError {
    /// Bad `--ros-args` or names.
    #[error(transparent)]
    Ros(#[from] RosError),
    /// Invalid parameters.
    #[error(transparent)]
    Params(#[from] SimParamsError),
}

impl SimNodeSetup {
    /// From parsed `--ros-args`: `__ns`/`__node`, remapping, `--params-file` and `-p`
    /// (default name [`NODE_NAME`] in `/`).
    pub fn from_ros_args(args: &RosArgs) -> Result<Self, SimSetupError> {
        let identity = args.node_identity("/", NODE_NAME).map_err(RosError::from)?;
        let topics =
            SimTopics::resolve(&args.name_resolver(identity.clone())).map_err(RosError::from)?;
        let params = ParamSet::load(
            SIM_PARAMS,
            &identity.fully_qualified_name(),
            &args.params_files,
            &args.params,
        )
        .map_err(SimParamsError::from)?;
        let config = CrowdSimConfig::from_params(&params)?;
        Ok(SimNodeSetup {
            identity,
            topics,
            params,
            config,
        })
    }
}

impl NodeSetup for SimNodeSetup {
    const NODE_NAME: &'static str = NODE_NAME;
    const PARAMS: &'static [crate::ros::ParamSpec] = SIM_PARAMS;
    type Error = SimSetupError;

    fn from_ros_args(args: &RosArgs) -> Result<Self, SimSetupError> {
        SimNodeSetup::from_ros_args(args)
    }

    fn identity(&self) -> &NodeIdentity {
        &self.identity
    }

    fn params(&self) -> &ParamSet {
        &self.params
    }
}

/// A command as it arrived.
#[derive(Debug, Clone, PartialEq)]
pub struct ReceivedCommand {
    /// The twist (base frame).
    pub twist: Twist,
    /// Its header stamp, for `TwistStamped`.
    pub stamp: Option<Time>,
    /// When it arrived (steady clock).
    pub received: Instant,
}

/// Where the node reports what it publishes and receives, e.g. a bag ([`super::BagRecorder`]).
/// Times are ns on the recording clock: simulated time accumulated over episodes (each
/// episode's stamps restart at 0; its recording time continues after the previous one).
pub trait SimRecorder: Send {
    /// The messages of one published state.
    fn state(&mut self, time_ns: u64, msgs: &SimStateMessages) -> Result<(), String>;
    /// One received command.
    fn command(&mut self, time_ns: u64, cmd: &ReceivedCommand) -> Result<(), String>;
    /// One `~/episode` message.
    fn episode(&mut self, time_ns: u64, msg: &StringMsg) -> Result<(), String>;
}

/// Failures of the simulator node.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimNodeError {
    /// ROS set-up failed.
    #[error(transparent)]
    Ros(#[from] RosError),
    /// No navigator appeared within `startup_timeout`.
    #[error(
        "no navigator after {waited:.1} s (missing: {missing}); is camrl_nav running on the \
         same ROS_DOMAIN_ID, in the same network namespace?"
    )]
    NoNavigator {
        /// Seconds waited.
        waited: f64,
        /// Which endpoints did not match.
        missing: String,
    },
    /// Lockstep: no command for a state within `step_timeout`.
    #[error(
        "navigator dead: no cmd_vel for the state at t = {stamp:.2} s of case {case} (seed \
         {seed}) within {waited:.1} s"
    )]
    NavigatorDead {
        /// Case index.
        case: usize,
        /// Its seed.
        seed: u64,
        /// Simulated time of the unanswered state, s.
        stamp: f64,
        /// Seconds waited.
        waited: f64,
    },
    /// The stop flag was raised (Ctrl-C).
    #[error("interrupted")]
    Interrupted,
    /// The simulator refused a step.
    #[error("case {case} (seed {seed}) failed: {source}")]
    Episode {
        /// Case index.
        case: usize,
        /// Its seed.
        seed: u64,
        /// Why.
        #[source]
        source: SimError,
    },
    /// The recorder failed.
    #[error("recording failed: {0}")]
    Record(String),
    /// Building the report failed.
    #[error(transparent)]
    Eval(#[from] EvalError),
}

fn dds(e: ParticipantError) -> SimNodeError {
    SimNodeError::Ros(RosError::from(e))
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct SimRun {
    /// The evaluation report (same format as `camrl eval`).
    pub report: EvalReport,
    /// The first episode's trajectory, when `trajectory_png` is set.
    pub first_trajectory: Option<Trajectory>,
}

/// The evaluation spec the node's configuration describes (what goes into the report).
pub fn eval_spec(config: &CrowdSimConfig) -> EvalSpec {
    EvalSpec {
        sim: config.sim.clone(),
        scenario: config.scenario,
        n_humans: config.n_humans,
        phase: config.phase,
        first_case: config.first_case,
        cases: config.episodes,
    }
}

/// The `cmd_vel` subscription, shared with its reader task.
enum CmdSubscription {
    Twist(Arc<Subscription<Twist>>),
    Stamped(Arc<Subscription<TwistStamped>>),
}

type Wait<'a> = std::pin::Pin<Box<dyn std::future::Future<Output = ()> + Send + 'a>>;

impl CmdSubscription {
    fn wait_for_publisher<'a>(&'a self, node: &'a Node) -> Wait<'a> {
        match self {
            CmdSubscription::Twist(s) => Box::pin(s.wait_for_publisher(node)),
            CmdSubscription::Stamped(s) => Box::pin(s.wait_for_publisher(node)),
        }
    }
}

/// Forwards every command of `subscription` to `tx` until the receiver is gone.
fn spawn_reader<T, F>(
    runtime: &tokio::runtime::Handle,
    subscription: Arc<Subscription<T>>,
    tx: mpsc::Sender<ReceivedCommand>,
    split: F,
) -> tokio::task::JoinHandle<()>
where
    T: RosMessage + DeserializeOwned + Sync,
    F: Fn(T) -> (Twist, Option<Time>) + Send + 'static,
{
    runtime.spawn(async move {
        loop {
            match subscription.async_take().await {
                Ok((msg, _info)) => {
                    let (twist, stamp) = split(msg);
                    let cmd = ReceivedCommand {
                        twist,
                        stamp,
                        received: Instant::now(),
                    };
                    if tx.send(cmd).is_err() {
                        return;
                    }
                }
                Err(ros2_client::ReadError::Closed) => return,
                Err(e) => log::debug!("cmd_vel read error: {e}"),
            }
        }
    })
}

/// Runs the node of `setup` on `context` until its last episode (see the module docs).
/// Blocking: call it from a thread outside `runtime`, which runs the spinner and the command
/// reader. `stop` ends the run after the current step ([`SimNodeError::Interrupted`]).
pub fn run_crowd_sim<'a>(
    context: &Context,
    setup: &'a SimNodeSetup,
    runtime: &tokio::runtime::Handle,
    recorder: Option<&'a mut (dyn SimRecorder + Send)>,
    stop: &'a AtomicBool,
) -> Result<SimRun, SimNodeError> {
    let (id, topics, config) = (&setup.identity, &setup.topics, &setup.config);
    let options = setup
        .params
        .declare_on(NodeOptions::new().enable_rosout(false));
    let mut node = new_node(context, id, options).map_err(dds)?;
    let (tx, rx) = mpsc::channel();
    let io = SimIo {
        clock: create_clock_publisher(&mut node, &topics.clock).map_err(dds)?,
        goal: create_publisher(&mut node, &topics.goal, &qos::RELIABLE).map_err(dds)?,
        humans: create_publisher(&mut node, &topics.humans, &qos::SENSOR_DATA).map_err(dds)?,
        odom: create_publisher(&mut node, &topics.odom, &qos::SENSOR_DATA).map_err(dds)?,
        tf: create_publisher(&mut node, &topics.tf, &qos::TF).map_err(dds)?,
        episode: create_publisher(&mut node, &topics.episode, &qos::RELIABLE).map_err(dds)?,
        commands: rx,
    };
    let (reader, cmd_sub) = if config.stamped_cmd_vel {
        let sub = Arc::new(
            create_subscription::<TwistStamped>(&mut node, &topics.cmd_vel, &qos::COMMAND)
                .map_err(dds)?,
        );
        let reader = spawn_reader(runtime, Arc::clone(&sub), tx, |m: TwistStamped| {
            (m.twist, Some(m.header.stamp))
        });
        (reader, CmdSubscription::Stamped(sub))
    } else {
        let sub = Arc::new(
            create_subscription::<Twist>(&mut node, &topics.cmd_vel, &qos::COMMAND).map_err(dds)?,
        );
        let reader = spawn_reader(runtime, Arc::clone(&sub), tx, |m: Twist| (m, None));
        (reader, CmdSubscription::Twist(sub))
    };
    let spinner = node.spinner().map_err(|e| {
        dds(ParticipantError::Create {
            what: "spinner".into(),
            reason: e.to_string(),
        })
    })?;
    let spin = runtime.spawn(spinner.spin());
    log::info!(
        "camrl_crowd_sim {}: {} crossing, {} preset, {} humans, {} episodes from case {} ({:?}), {}",
        id.fully_qualified_name(),
        config.scenario,
        config.sim.preset,
        config.n_humans,
        config.episodes,
        config.first_case,
        config.phase,
        if config.lockstep {
            "lockstep".to_string()
        } else {
            format!("free-running at {}× real time", config.rate)
        }
    );

    let result = wait_for_navigator(&node, &io, &cmd_sub, config, runtime, stop).and_then(|()| {
        let mut driver = Driver::new(io, config, recorder, stop);
        driver.run_all()
    });

    // Shutdown (DESIGN §7): stop the reader, drop the node, await the spinner.
    reader.abort();
    drop(cmd_sub);
    drop(node);
    let _ = runtime.block_on(async { tokio::time::timeout(Duration::from_secs(2), spin).await });
    result
}

/// Waits until a navigator is matched: a `cmd_vel` publisher and subscribers of `humans`,
/// `odom` and `goal_pose` (our side of each match, DESIGN §7 (6): the first samples may
/// still be lost, which the lockstep resend covers).
fn wait_for_navigator(
    node: &Node,
    io: &SimIo,
    cmd_sub: &CmdSubscription,
    config: &CrowdSimConfig,
    runtime: &tokio::runtime::Handle,
    stop: &AtomicBool,
) -> Result<(), SimNodeError> {
    if config.startup_timeout <= 0.0 {
        return Ok(());
    }
    let matched = [(); 4].map(|()| AtomicBool::new(false));
    async fn flagged(wait: Wait<'_>, done: &AtomicBool) {
        wait.await;
        done.store(true, Ordering::Relaxed);
    }
    let all = async {
        tokio::join!(
            flagged(cmd_sub.wait_for_publisher(node), &matched[0]),
            flagged(Box::pin(io.humans.wait_for_subscription(node)), &matched[1]),
            flagged(Box::pin(io.odom.wait_for_subscription(node)), &matched[2]),
            flagged(Box::pin(io.goal.wait_for_subscription(node)), &matched[3]),
        )
    };
    let mut all = Box::pin(all);
    let start = Instant::now();
    let mut logged = false;
    loop {
        // NOTE: the timer must be created inside the runtime.
        let slice = async { tokio::time::timeout(Duration::from_millis(100), &mut all).await };
        if runtime.block_on(slice).is_ok() {
            log::info!(
                "navigator matched after {:.2} s",
                start.elapsed().as_secs_f64()
            );
            return Ok(());
        }
        let waited = start.elapsed().as_secs_f64();
        if stop.load(Ordering::Relaxed) {
            return Err(SimNodeError::Interrupted);
        }
        if waited > config.startup_timeout {
            let missing: Vec<&str> = [
                "cmd_vel publisher",
                "humans subscriber",
                "odom subscriber",
                "goal_pose subscriber",
            ]
            .into_iter()
            .zip(&matched)
            .filter(|(_, m)| !m.load(Ordering::Relaxed))
            .map(|(name, _)| name)
            .collect();
            return Err(SimNodeError::NoNavigator {
                waited,
                missing: missing.join(", "),
            });
        }
        if !logged && waited > 2.0 {
            log::info!("waiting for a navigator (cmd_vel publisher; humans, odom, goal_pose subscribers) …");
            logged = true;
        }
    }
}
