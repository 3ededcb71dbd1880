//! The `camrl_nav` node: tracked humans + odometry + goal in, `cmd_vel`, RViz markers and
//! `/diagnostics` out, every decision by the pure [`Navigator`] (DESIGN §6).
//!
//! Topics (relative names resolve against the node namespace, then `-r` remapping):
//!
//! | topic | type | QoS | direction |
//! |---|---|---|---|
//! | `humans` (`input_format: tracked_humans`) | `camrl_msgs/TrackedHumanArray` | best effort, keep last 5 | in |
//! | `people` (`input_format: people`) | `people_msgs/People` | best effort, keep last 5 | in |
//! | `odom` | `nav_msgs/Odometry` | best effort, keep last 5 | in |
//! | `goal_pose` | `geometry_msgs/PoseStamped` | reliable, keep last 10 | in |
//! | `/clock` (`use_sim_time`) | `rosgraph_msgs/Clock` | best effort, keep last 1 | in |
//! | `/tf` | `tf2_msgs/TFMessage` | best effort, keep last 100 | in |
//! | `/tf_static` | `tf2_msgs/TFMessage` | reliable, transient local, keep last 100 | in |
//! | `cmd_vel` | `geometry_msgs/Twist`, or `TwistStamped` (`enable_stamped_cmd_vel`) | reliable, keep last 1 | out |
//! | `~/markers` (`publish_markers`) | `visualization_msgs/MarkerArray` | reliable, keep last 10 | out |
//! | `/diagnostics` | `diagnostic_msgs/DiagnosticArray` | reliable, keep last 10 | out |
//! | `~/transition_event` and the lifecycle services | `lifecycle_msgs/*` | reliable, keep last 10 | out / served |
//!
//! How the node runs ([`NavNode::start`]):
//! 1. [`NavNodeSetup`] resolves the identity and topics and turns the [`ParamSet`] of
//!    [`NAV_PARAMS`] into a validated [`NavNodeConfig`];
//! 2. the policy is built ([`build_policy`]: a model file, or ORCA) and handed to a
//!    [`Navigator`];
//! 3. the node, its publishers and subscriptions are created on the caller's
//!    `ros2_client::Context`, the spinner and one async task per subscription are spawned on
//!    the current tokio runtime, and the control thread (`control.rs`) takes the
//!    navigator and the publishers;
//! 4. each subscription task converts its message (`inputs.rs`), checks the frame, stamps the
//!    steady receive time and hands it over without blocking; undecodable messages and
//!    odometry in a wrong frame become rejections (the robot stops); humans and goals in
//!    other frames are transformed by the control thread (`frames.rs`, its TF buffer fed
//!    by `/tf` and `/tf_static`);
//! 5. [`NavNode::shutdown`] stops the tasks and the thread (which publishes a final zero
//!    `cmd_vel`), waits [`FINAL_ZERO_LINGER`], drops the node and awaits the spinner; the
//!    caller drops the context last.

use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, SyncSender, TrySendError};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use ros2_client::{Context, Node, NodeOptions, ReadError, Subscription};
use serde::de::DeserializeOwned;
use tokio::task::JoinHandle;

use super::control::{CmdVelPublisher, Control, Event, Identity, Outputs};
use super::inputs::{check_frame, goal_input, humans_input, odom_input, people_input};
use super::lifecycle::transition_callback;
use super::params::{InputFormat, NavNodeConfig, NavParamsError, NavPolicyChoice, NAV_PARAMS};
use super::throttle::{LogThrottle, LOG_PERIOD};
use crate::nav::{ConfigError, InputKind, Navigator};
use crate::policy::{
    load_policy, LoadPolicyError, LookaheadConfigError, ModelError, VelocityLimits,
};
use crate::ros::lifecycle::{LifecycleMachine, LifecycleNames, LifecycleServer};
use crate::ros::msgs::camrl_msgs::TrackedHumanArray;
use crate::ros::msgs::diagnostic_msgs::DiagnosticArray;
use crate::ros::msgs::geometry_msgs::{PoseStamped, Twist, TwistStamped};
use crate::ros::msgs::nav_msgs::Odometry;
use crate::ros::msgs::people_msgs::People;
use crate::ros::msgs::tf2_msgs::TFMessage;
use crate::ros::msgs::visualization_msgs::MarkerArray;
use crate::ros::rosout;
use crate::ros::startup::NodeSetup;
use crate::ros::{
    create_clock_subscription, create_publisher, create_subscription, follow_clock, new_node, qos,
    NameError, NameResolver, NodeIdentity, ParamError, ParamSet, ParamValidator, ParamValue,
    ParticipantError, RosArgs, RosArgsError, RosClock, TopicName, CLOCK_TOPIC,
};
use crate::sim::{OrcaParams, OrcaRobot, Preset, RobotPolicy, SimConfig};

/// The node's default base name.
pub const NODE_NAME: &str = "camrl_nav";

/// Capacity of the input → control channel; a full channel drops the newest message.
const EVENT_QUEUE: usize = 256;

/// How long the node stays after the control thread's final zero `cmd_vel` before it is
/// dropped, so that the reliable writer can resend the sample if it was lost (RustDDS
/// repeats unacknowledged data on a heartbeat; ros2-client does not expose
/// `wait_for_acknowledgments`).
const FINAL_ZERO_LINGER: Duration = Duration::from_millis(200);

/// Why the node could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NavNodeError {
    /// Bad `--ros-args`.
    #[error(transparent)]
    Args(#[from] RosArgsError),
    /// An invalid node or topic name.
    #[error(transparent)]
    Name(#[from] NameError),
    /// The parameters are invalid.
    #[error(transparent)]
    Params(#[from] NavParamsError),
    /// The model file cannot be used (the error names the file).
    #[error("cannot load the model: {0}")]
    Model(ModelError),
    /// The lookahead rejected its configuration.
    #[error("cannot build the learned policy: {0}")]
    Lookahead(LookaheadConfigError),
    /// The navigator rejected its configuration.
    #[error("invalid navigation configuration: {0}")]
    Nav(ConfigError),
    /// DDS set-up failed.
    #[error(transparent)]
    Participant(#[from] ParticipantError),
    /// The spinner could not be created.
    #[error("cannot create the node's spinner: {0}")]
    Spinner(String),
    /// Not called from inside a tokio runtime.
    #[error("NavNode::start must run inside a tokio runtime")]
    NoRuntime,
    /// The control thread could not be spawned.
    #[error("cannot spawn the control thread: {0}")]
    Thread(std::io::Error),
}

// Detail goes into the messages above, not a `source` chain, so that `{e}` says it all and
// `{e:#}` does not repeat it.
impl From<LookaheadConfigError> for NavNodeError {
    fn from(e: LookaheadConfigError) -> Self {
        NavNodeError::Lookahead(e)
    }
}

impl From<ConfigError> for NavNodeError {
    fn from(e: ConfigError) -> Self {
        NavNodeError::Nav(e)
    }
}

impl From<std::io::Error> for NavNodeError {
    fn from(e: std::io::Error) -> Self {
        NavNodeError::Thread(e)
    }
}

impl From<ParamError> for NavNodeError {
    fn from(e: ParamError) -> Self {
        NavNodeError::Params(NavParamsError::Param(e))
    }
}

/// The resolved topics of the node (absolute names, after remapping).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NavTopics {
    /// `humans` or `people`, by `input_format`.
    pub humans: TopicName,
    /// `odom`.
    pub odom: TopicName,
    /// `goal_pose`.
    pub goal_pose: TopicName,
    /// `/clock`.
    pub clock: TopicName,
    /// `cmd_vel`.
    pub cmd_vel: TopicName,
    /// `~/markers`.
    pub markers: TopicName,
    /// `/diagnostics`.
    pub diagnostics: TopicName,
    /// `/tf`.
    pub tf: TopicName,
    /// `/tf_static`.
    pub tf_static: TopicName,
    /// The managed-node services and `~/transition_event`.
    pub lifecycle: LifecycleNames,
}

impl NavTopics {
    /// Resolves every topic with `names`.
    pub fn resolve(names: &NameResolver, format: InputFormat) -> Result<Self, NameError> {
        Ok(NavTopics {
            humans: names.resolve(format.topic())?,
            odom: names.resolve("odom")?,
            goal_pose: names.resolve("goal_pose")?,
            clock: names.resolve(CLOCK_TOPIC)?,
            cmd_vel: names.resolve("cmd_vel")?,
            markers: names.resolve("~/markers")?,
            diagnostics: names.resolve("/diagnostics")?,
            tf: names.resolve("/tf")?,
            tf_static: names.resolve("/tf_static")?,
            lifecycle: LifecycleNames::resolve(names)?,
        })
    }
}

/// Everything the node needs before touching DDS: identity, topics, parameters, config.
#[derive(Debug, Clone)]
pub struct NavNodeSetup {
    /// Namespace and name.
    pub identity: NodeIdentity,
    /// The resolved topics.
    pub topics: NavTopics,
    /// The merged parameters (declared on the node).
    pub params: ParamSet,
    /// The validated configuration of `params`.
    pub config: NavNodeConfig,
    /// Publish this program's log records on `/rosout` (rcl's default; off with
    /// `--disable-rosout-logs`, and for in-process nodes, which have no such logger).
    pub rosout: bool,
}

impl NavNodeSetup {
    /// From parsed `--ros-args`: `__ns`/`__node`, remapping, `--params-file` and `-p`
    /// (default name [`NODE_NAME`] in `/`).
    pub fn from_ros_args(args: &RosArgs) -> Result<Self, NavNodeError> {
        let identity = args.node_identity("/", NODE_NAME)?;
        let params = ParamSet::load(
            NAV_PARAMS,
            &identity.fully_qualified_name(),
            &args.params_files,
            &args.params,
        )?;
        let mut setup = Self::new(args.name_resolver(identity), params)?;
        setup.rosout = !args.disable_rosout;
        Ok(setup)
    }

    /// From a resolver (identity and remapping) and a parameter set of [`NAV_PARAMS`].
    pub fn new(names: NameResolver, params: ParamSet) -> Result<Self, NavNodeError> {
        let config = NavNodeConfig::try_from(&params)?;
        Ok(NavNodeSetup {
            identity: names.node().clone(),
            topics: NavTopics::resolve(&names, config.input_format)?,
            params,
            config,
            rosout: false,
        })
    }

    /// A node `name` in `namespace` without remapping, with the table's defaults and
    /// `overrides`: the in-process form tests and benchmarks use.
    pub fn with_overrides(
        namespace: &str,
        name: &str,
        overrides: &[(&str, ParamValue)],
    ) -> Result<Self, NavNodeError> {
        let identity = NodeIdentity::new(namespace, name)?;
        let params = super::params::params_with(overrides)?;
        Self::new(NameResolver::new(identity, Vec::new()), params)
    }
}

impl NodeSetup for NavNodeSetup {
    const NODE_NAME: &'static str = NODE_NAME;
    const PARAMS: &'static [crate::ros::ParamSpec] = NAV_PARAMS;
    type Error = NavNodeError;

    fn from_ros_args(args: &RosArgs) -> Result<Self, NavNodeError> {
        NavNodeSetup::from_ros_args(args)
    }

    fn identity(&self) -> &NodeIdentity {
        &self.identity
    }

    fn params(&self) -> &ParamSet {
        &self.params
    }
}

/// The robot policy of `choice`: the model file's network in the one-step lookahead (with
/// the lookahead the file records, and `nav`'s speed and acceleration limits, so that it only
/// proposes velocities the base can reach), or ORCA (RVO2 parameters of the `paper` preset,
/// no safety space).
pub fn build_policy(
    choice: &NavPolicyChoice,
    nav: &crate::nav::NavConfig,
) -> Result<Box<dyn RobotPolicy>, NavNodeError> {
    match choice {
        NavPolicyChoice::Orca => {
            let orca = SimConfig::preset(Preset::Paper).orca;
            Ok(Box::new(OrcaRobot::new(OrcaParams {
                safety_space: 0.0,
                ..orca
            })))
        }
        NavPolicyChoice::Learned { model_path } => learned_policy(model_path, nav),
    }
}

fn learned_policy(
    path: &Path,
    nav: &crate::nav::NavConfig,
) -> Result<Box<dyn RobotPolicy>, NavNodeError> {
    let (mut policy, meta) = load_policy(path).map_err(|e| match e {
        LoadPolicyError::Lookahead { source, .. } => NavNodeError::Lookahead(source),
        LoadPolicyError::Model(e) => NavNodeError::Model(e),
    })?;
    log::info!(
        "model {}: {:?}, preset {:?}, scenario {:?}, {} humans, {} IL + {} RL episodes, commit {:?}",
        path.display(),
        meta.architecture,
        meta.preset,
        meta.scenario,
        meta.n_humans,
        meta.il_episodes,
        meta.rl_episodes,
        meta.git_commit
    );
    policy
        .set_robot_limits(Some(VelocityLimits {
            max_speed: nav.max_speed,
            max_accel: nav.max_accel,
        }))
        .map_err(NavNodeError::Lookahead)?;
    Ok(Box::new(policy))
}

/// A running `camrl_nav` node (see the module docs). Dropping it without
/// [`NavNode::shutdown`] stops its tasks and thread but does not wait for them.
pub struct NavNode {
    setup: NavNodeSetup,
    events: Option<SyncSender<Event>>,
    control: Option<std::thread::JoinHandle<()>>,
    tasks: Vec<JoinHandle<()>>,
    spinner: Option<JoinHandle<()>>,
    node: Option<Arc<Node>>,
    lifecycle: LifecycleServer,
}

impl std::fmt::Debug for NavNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NavNode")
            .field("identity", &self.setup.identity)
            .field("topics", &self.setup.topics)
            .finish_non_exhaustive()
    }
}

impl NavNode {
    /// Builds the configured policy and starts the node on `context`. Call from inside a
    /// tokio runtime (multi-threaded: the tasks must run while the caller waits).
    pub fn start(context: &Context, setup: NavNodeSetup) -> Result<NavNode, NavNodeError> {
        let policy = build_policy(&setup.config.policy, &setup.config.nav)?;
        Self::start_with_policy(context, setup, policy)
    }

    /// Starts the node with `policy` instead of the configured one.
    pub fn start_with_policy(
        context: &Context,
        setup: NavNodeSetup,
        policy: Box<dyn RobotPolicy>,
    ) -> Result<NavNode, NavNodeError> {
        let runtime = tokio::runtime::Handle::try_current().map_err(|_| NavNodeError::NoRuntime)?;
        let config = setup.config.clone();
        let nav = Navigator::new(config.nav.clone(), policy)?;
        let (tx, rx) = sync_channel(EVENT_QUEUE);
        let options = NodeOptions::new().enable_rosout(setup.rosout);
        let options = setup
            .params
            .declare_on(options)
            .parameter_set_action(parameter_action(setup.params.clone(), tx.clone()));
        let mut node = new_node(context, &setup.identity, options)?;
        if setup.rosout {
            rosout::attach(
                &setup.identity.fully_qualified_name(),
                node.logging_handle(),
            );
        }
        let topics = &setup.topics;
        let cmd_vel = if config.enable_stamped_cmd_vel {
            CmdVelPublisher::Stamped(create_publisher::<TwistStamped>(
                &mut node,
                &topics.cmd_vel,
                &qos::COMMAND,
            )?)
        } else {
            CmdVelPublisher::Twist(create_publisher::<Twist>(
                &mut node,
                &topics.cmd_vel,
                &qos::COMMAND,
            )?)
        };
        let markers = create_publisher::<MarkerArray>(&mut node, &topics.markers, &qos::RELIABLE)?;
        let diagnostics =
            create_publisher::<DiagnosticArray>(&mut node, &topics.diagnostics, &qos::RELIABLE)?;
        let clock = RosClock::new(config.use_sim_time);
        let epoch = Instant::now();
        let dropped = Arc::new(AtomicU64::new(0));
        let inputs = Inputs {
            tx: tx.clone(),
            dropped: Arc::clone(&dropped),
            epoch,
            odom_frame: config.odom_frame.clone(),
            base_frame: config.base_frame.clone(),
        };
        let mut tasks = Vec::new();
        if config.use_sim_time {
            let sub = create_clock_subscription(&mut node, &topics.clock)?;
            tasks.push(runtime.spawn(follow_clock(sub, clock.clone())));
        }
        tasks.push(match config.input_format {
            InputFormat::TrackedHumans => {
                let sub = create_subscription::<TrackedHumanArray>(
                    &mut node,
                    &topics.humans,
                    &qos::SENSOR_DATA,
                )?;
                runtime.spawn(inputs.clone().run(
                    sub,
                    Stream::Input(InputKind::Humans),
                    humans_event,
                ))
            }
            InputFormat::People => {
                let sub =
                    create_subscription::<People>(&mut node, &topics.humans, &qos::SENSOR_DATA)?;
                runtime.spawn(inputs.clone().run(
                    sub,
                    Stream::Input(InputKind::Humans),
                    people_event,
                ))
            }
        });
        let sub = create_subscription::<Odometry>(&mut node, &topics.odom, &qos::SENSOR_DATA)?;
        tasks.push(
            runtime.spawn(
                inputs
                    .clone()
                    .run(sub, Stream::Input(InputKind::Odom), odom_event),
            ),
        );
        let sub = create_subscription::<PoseStamped>(&mut node, &topics.goal_pose, &qos::RELIABLE)?;
        tasks.push(
            runtime.spawn(
                inputs
                    .clone()
                    .run(sub, Stream::Input(InputKind::Goal), goal_event),
            ),
        );
        // TF: an undecodable message is logged; refused transforms are counted by the
        // control thread. Neither stops the robot by itself: a lookup that needs them does.
        let sub = create_subscription::<TFMessage>(&mut node, &topics.tf, &qos::TF_LISTENER)?;
        tasks.push(runtime.spawn(inputs.clone().run(sub, Stream::Tf, tf_event)));
        let sub = create_subscription::<TFMessage>(&mut node, &topics.tf_static, &qos::TF_STATIC)?;
        tasks.push(runtime.spawn(inputs.run(sub, Stream::Tf, tf_static_event)));

        // The managed-node interface (`lifecycle.rs`); `autostart`: active from the start.
        let machine = if config.autostart {
            LifecycleMachine::active()
        } else {
            LifecycleMachine::new()
        };
        let lifecycle = LifecycleServer::start(
            &mut node,
            &topics.lifecycle,
            machine,
            transition_callback(tx.clone()),
            &runtime,
        )?;
        let spinner = node
            .spinner()
            .map_err(|e| NavNodeError::Spinner(e.to_string()))?;
        let spinner = runtime.spawn(async move {
            if let Err(e) = spinner.spin().await {
                log::error!("camrl_nav spinner stopped: {e}");
            }
        });
        // The control thread asks the node for `cmd_vel`'s matched subscribers.
        let node = Arc::new(node);
        let outputs = Outputs {
            node: Arc::clone(&node),
            cmd_vel,
            cmd_vel_topic: topics.cmd_vel.as_str().to_string(),
            markers,
            diagnostics,
        };
        let identity = Identity {
            status_name: format!("{}: navigation", setup.identity.name()),
            fqn: setup.identity.fully_qualified_name(),
        };
        let control = Control::new(nav, config, outputs, clock, epoch, identity, dropped);
        let control = std::thread::Builder::new()
            .name("camrl_nav control".into())
            .spawn(move || control.run(rx))?;
        log::info!(
            "camrl_nav {} started ({}): {} {} + {} + {} -> {}, markers {}, diagnostics {}{}",
            setup.identity.fully_qualified_name(),
            if setup.config.autostart {
                "active: autostart"
            } else {
                "unconfigured: waiting for configure + activate on ~/change_state"
            },
            setup.config.input_format.topic(),
            topics.humans,
            topics.odom,
            topics.goal_pose,
            topics.cmd_vel,
            topics.markers,
            topics.diagnostics,
            if setup.config.use_sim_time {
                format!(", clock {}", topics.clock)
            } else {
                String::new()
            }
        );
        Ok(NavNode {
            setup,
            events: Some(tx),
            control: Some(control),
            tasks,
            spinner: Some(spinner),
            node: Some(node),
            lifecycle,
        })
    }

    /// The identity, topics and configuration the node runs with.
    pub fn setup(&self) -> &NavNodeSetup {
        &self.setup
    }

    /// The lifecycle state (`unconfigured` … `finalized`).
    pub fn lifecycle_state(&self) -> crate::ros::lifecycle::LifecycleState {
        self.lifecycle.state()
    }

    /// Whether the control thread is still running.
    pub fn is_running(&self) -> bool {
        self.control.as_ref().is_some_and(|c| !c.is_finished())
    }

    /// Stops the subscription tasks and the control thread, drops the node and awaits its
    /// spinner (at most 2 s). Drop the context after this.
    pub async fn shutdown(mut self) {
        self.lifecycle.stop();
        for task in self.tasks.drain(..) {
            task.abort();
            let _ = task.await;
        }
        if let (Some(tx), Some(control)) = (self.events.take(), self.control.take()) {
            // `send` waits for room; the control thread drains the queue quickly.
            let joined = tokio::task::spawn_blocking(move || {
                let _ = tx.send(Event::Shutdown);
                control.join().is_ok()
            })
            .await;
            if !matches!(joined, Ok(true)) {
                log::error!("camrl_nav control thread ended abnormally");
            }
        }
        // The control thread sent its final zero `cmd_vel`; a reliable writer can repeat a
        // lost sample only while it exists.
        tokio::time::sleep(FINAL_ZERO_LINGER).await;
        rosout::detach(&self.setup.identity.fully_qualified_name());
        drop(self.node.take());
        if let Some(spinner) = self.spinner.take() {
            if tokio::time::timeout(Duration::from_secs(2), spinner)
                .await
                .is_err()
            {
                log::warn!("camrl_nav spinner did not stop within 2 s");
            }
        }
    }
}

impl Drop for NavNode {
    fn drop(&mut self) {
        rosout::detach(&self.setup.identity.fully_qualified_name());
        for task in &self.tasks {
            task.abort();
        }
        if let Some(tx) = self.events.take() {
            let _ = tx.try_send(Event::Shutdown);
        }
    }
}

/// The `ros2 param set` action: the whole configuration is re-validated with the new value
/// and then swapped in at once (STYLE §6), or the change is refused.
fn parameter_action(params: ParamSet, tx: SyncSender<Event>) -> ParamValidator {
    let current = Mutex::new(params);
    Box::new(move |name, value| {
        let value = ParamValue::try_from(value).map_err(|e| e.to_string())?;
        let mut current = current.lock().unwrap_or_else(PoisonError::into_inner);
        // ros2-client also runs the action for every declared value at node creation.
        if current.get(name) == Some(&value) {
            return Ok(());
        }
        let next = current
            .with_update(name, value)
            .map_err(|e| e.to_string())?;
        let config = NavNodeConfig::try_from(&next).map_err(|e| e.to_string())?;
        tx.try_send(Event::Config(Box::new(config)))
            .map_err(|e| format!("control thread busy: {e}"))?;
        *current = next;
        Ok(())
    })
}

/// What every subscription task shares.
#[derive(Clone)]
struct Inputs {
    tx: SyncSender<Event>,
    dropped: Arc<AtomicU64>,
    epoch: Instant,
    odom_frame: String,
    base_frame: String,
}

type Convert<M> = fn(&Inputs, M, f64) -> Event;

/// What a subscription task feeds: one of the navigator's inputs, or the TF buffer.
#[derive(Clone, Copy, Debug)]
enum Stream {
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
    async fn run<M>(self, sub: Subscription<M>, stream: Stream, convert: Convert<M>)
    where
        M: DeserializeOwned + 'static,
    {
        let mut throttle = LogThrottle::new(LOG_PERIOD);
        loop {
            let taken = sub.async_take().await;
            let received = self.epoch.elapsed().as_secs_f64();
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
                    self.dropped.fetch_add(1, Ordering::Relaxed);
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

fn humans_event(_: &Inputs, msg: TrackedHumanArray, received: f64) -> Event {
    Event::Humans {
        input: humans_input(&msg),
        stamp_ns: msg.header.stamp.to_nanos(),
        frame: msg.header.frame_id,
        received,
    }
}

fn people_event(_: &Inputs, msg: People, received: f64) -> Event {
    Event::Humans {
        input: people_input(&msg),
        stamp_ns: msg.header.stamp.to_nanos(),
        frame: msg.header.frame_id,
        received,
    }
}

fn tf_event(_: &Inputs, msg: TFMessage, _: f64) -> Event {
    Event::Transforms {
        transforms: msg.transforms,
        is_static: false,
    }
}

fn tf_static_event(_: &Inputs, msg: TFMessage, _: f64) -> Event {
    Event::Transforms {
        transforms: msg.transforms,
        is_static: true,
    }
}

fn odom_event(inputs: &Inputs, msg: Odometry, received: f64) -> Event {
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

fn goal_event(_: &Inputs, msg: PoseStamped, received: f64) -> Event {
    Event::Goal {
        input: goal_input(&msg),
        frame: msg.header.frame_id,
        received,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ros2_client::ParameterValue as P;

    #[test]
    fn parameter_updates_revalidate_the_whole_config_and_refuse_static_changes() {
        let params = super::super::params::params_with(&[]).expect("params");
        let (tx, rx) = sync_channel(4);
        let action = parameter_action(params, tx);
        // Declaration replays every current value: accepted, nothing sent.
        assert_eq!(action("max_speed", &P::Double(1.0)), Ok(()));
        assert_eq!(action("control_period", &P::Double(0.25)), Ok(()));
        assert!(rx.try_recv().is_err());
        // A dynamic change goes to the control thread as a whole new config.
        assert_eq!(action("max_speed", &P::Double(0.5)), Ok(()));
        match rx.try_recv() {
            Ok(Event::Config(cfg)) => assert_eq!(cfg.nav.max_speed, 0.5),
            other => panic!("want a Config event, got {other:?}"),
        }
        // The new value is now the current one.
        assert_eq!(action("max_speed", &P::Double(0.5)), Ok(()));
        assert!(rx.try_recv().is_err());
        // Static, out of range, wrong type, unknown: refused, nothing sent.
        assert!(action("control_period", &P::Double(0.1)).is_err());
        assert!(action("max_speed", &P::Double(50.0)).is_err());
        assert!(action("max_speed", &P::String("fast".into())).is_err());
        assert!(action("no_such_parameter", &P::Double(1.0)).is_err());
        assert!(rx.try_recv().is_err());
    }

    #[test]
    fn topics_resolve_in_the_namespace_without_remapping() {
        let args =
            RosArgs::parse(["camrl_nav", "--ros-args", "-r", "__ns:=/robot1"]).expect("args");
        let setup = NavNodeSetup::from_ros_args(&args).expect("setup");
        let t = &setup.topics;
        assert_eq!(t.cmd_vel.as_str(), "/robot1/cmd_vel");
        assert_eq!(t.humans.as_str(), "/robot1/humans");
        assert_eq!(t.odom.as_str(), "/robot1/odom");
        assert_eq!(t.goal_pose.as_str(), "/robot1/goal_pose");
        assert_eq!(t.markers.as_str(), "/robot1/camrl_nav/markers");
        assert_eq!(t.diagnostics.as_str(), "/diagnostics");
        assert_eq!(setup.identity.fully_qualified_name(), "/robot1/camrl_nav");
        let args = RosArgs::parse([
            "camrl_nav",
            "--ros-args",
            "-p",
            "input_format:=people",
            "-r",
            "__node:=nav2",
        ])
        .expect("args");
        let setup = NavNodeSetup::from_ros_args(&args).expect("setup");
        assert_eq!(setup.topics.humans.as_str(), "/people");
        assert_eq!(setup.topics.markers.as_str(), "/nav2/markers");
    }
}
