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
//! | `navigate_to_pose` (`navigate_to_pose: true`) | `nav2_msgs/action/NavigateToPose` | services reliable, status transient local | served |
//! | `~/transition_event` and the lifecycle services | `lifecycle_msgs/*` | reliable, keep last 10 | out / served |
//!
//! How the node runs ([`NavNode::start`]):
//! 1. [`NavNodeSetup`] (`setup.rs`) resolves the identity and topics and turns the
//!    [`crate::ros::ParamSet`] of [`super::NAV_PARAMS`] into a validated
//!    [`super::NavNodeConfig`];
//! 2. the policy is built ([`build_policy`]: a model file, or ORCA) and handed to a
//!    [`Navigator`];
//! 3. the node, its publishers and subscriptions are created on the caller's
//!    `ros2_client::Context`, the spinner and one async task per subscription are spawned on
//!    the current tokio runtime, and the control thread (`control/`) takes the
//!    navigator and the publishers;
//! 4. each subscription task (`subscriptions.rs`) converts its message (`inputs.rs`), checks
//!    the frame, stamps the
//!    steady receive time and hands it over without blocking; undecodable messages and
//!    odometry in a wrong frame become rejections (the robot stops); humans and goals in
//!    other frames are transformed by the control thread (`frames.rs`, its TF buffer fed
//!    by `/tf` and `/tf_static`);
//! 5. [`NavNode::shutdown`] stops the tasks and the thread (which publishes a final zero
//!    `cmd_vel`), waits [`FINAL_ZERO_LINGER`], drops the node and awaits the spinner; the
//!    caller drops the context last.
//!
//! This file is only the wiring (what is created, in which order, and how it is torn
//! down); what flows through it lives in `subscriptions.rs` (in), `control/` (decide and
//! publish), `param_updates.rs` (`ros2 param set`) and `lifecycle.rs` (managed-node
//! transitions).

use std::sync::atomic::AtomicBool;
use std::sync::mpsc::{sync_channel, SyncSender};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ros2_client::{AsyncActionServer, Context, Node, NodeOptions};
use tokio::task::JoinHandle;

use super::control::{ActionLink, CmdVelPublisher, Control, Event, Identity, Outputs};
use super::lifecycle::transition_callback;
use super::navigate_action;
use super::param_updates::apply_params;
use super::params::InputFormat;
use super::setup::{build_policy, NavNodeError, NavNodeSetup};
use super::subscriptions::{
    goal_event, humans_event, odom_event, people_event, tf_event, tf_static_event, InputCounts,
    Inputs, Stream,
};
use crate::nav::{InputKind, Navigator};
use crate::ros::lifecycle::{LifecycleMachine, LifecycleServer};
use crate::ros::msgs::camrl_msgs::TrackedHumanArray;
use crate::ros::msgs::diagnostic_msgs::DiagnosticArray;
use crate::ros::msgs::geometry_msgs::{PoseStamped, Twist, TwistStamped};
use crate::ros::msgs::nav2_msgs::NavigateToPose;
use crate::ros::msgs::nav_msgs::Odometry;
use crate::ros::msgs::people_msgs::People;
use crate::ros::msgs::tf2_msgs::TFMessage;
use crate::ros::msgs::visualization_msgs::MarkerArray;
use crate::ros::rosout;
use crate::ros::{
    create_action_server, create_clock_subscription, create_publisher, create_subscription,
    follow_clock, new_node, qos, ParamServices, ParamState, RosClock,
};
use crate::sim::RobotPolicy;

/// Capacity of the input → control channel; a full channel drops the newest message.
const EVENT_QUEUE: usize = 256;

/// How long the node stays after the control thread's final zero `cmd_vel` before it is
/// dropped, so that the reliable writer can resend the sample if it was lost (RustDDS
/// repeats unacknowledged data on a heartbeat; ros2-client does not expose
/// `wait_for_acknowledgments`).
const FINAL_ZERO_LINGER: Duration = Duration::from_millis(200);
/// A running `camrl_nav` node (see the module docs). Dropping it without
/// [`NavNode::shutdown`] stops its tasks and thread but does not wait for them.
pub struct NavNode {
    setup: NavNodeSetup,
    events: Option<SyncSender<Event>>,
    control: Option<std::thread::JoinHandle<()>>,
    tasks: Vec<JoinHandle<()>>,
    /// The `navigate_to_pose` server: it ends after the control thread, whose last act is
    /// to abort the running goal, so that its result still goes out.
    action_task: Option<JoinHandle<()>>,
    spinner: Option<JoinHandle<()>>,
    node: Option<Arc<Node>>,
    lifecycle: LifecycleServer,
    /// The parameter services (`ros::ParamServices`): describe with ranges, both mappings.
    params: Option<ParamServices>,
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
        // The parameter services are camrl's own (`ParamServices`, below), not ros2-client's.
        let options = NodeOptions::new()
            .enable_rosout(setup.rosout)
            .start_parameter_services(false);
        let options = setup.params.declare_on(options);
        let mut node = new_node(context, &setup.identity, options)?;
        let params = ParamServices::start(
            context,
            &mut node,
            &setup.identity.fully_qualified_name(),
            ParamState::new(setup.params.clone(), apply_params(tx.clone())),
        )?;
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
        let counts = Arc::new(InputCounts::default());
        let inputs = Inputs {
            tx: tx.clone(),
            counts: Arc::clone(&counts),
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

        // `navigate_to_pose` (`navigate_action.rs`): its task feeds the control thread like a
        // subscription and takes feedback and results back from it.
        let (action, action_task) = if config.navigate_to_pose {
            let server =
                create_action_server::<NavigateToPose>(&mut node, &topics.navigate_to_pose)?;
            let (updates, updates_rx) = tokio::sync::mpsc::unbounded_channel();
            let enabled = Arc::new(AtomicBool::new(config.autostart));
            let task = runtime.spawn(navigate_action::serve(
                Arc::new(AsyncActionServer::new(server)),
                tx.clone(),
                updates_rx,
                Arc::clone(&enabled),
                epoch,
            ));
            (Some(ActionLink { updates, enabled }), Some(task))
        } else {
            (None, None)
        };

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
            action,
        };
        let identity = Identity {
            status_name: format!("{}: navigation", setup.identity.name()),
            fqn: setup.identity.fully_qualified_name(),
        };
        let control = Control::new(nav, config, outputs, clock, epoch, identity, counts);
        let control = std::thread::Builder::new()
            .name("camrl_nav control".into())
            .spawn(move || control.run(rx))?;
        log::info!(
            "camrl_nav {} started ({}): {} {} + {} + {}{} -> {}, markers {}, diagnostics {}{}",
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
            if setup.config.navigate_to_pose {
                format!(" + action {}", topics.navigate_to_pose)
            } else {
                String::new()
            },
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
            action_task,
            spinner: Some(spinner),
            node: Some(node),
            lifecycle,
            params: Some(params),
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
        drop(self.params.take());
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
        if let Some(mut task) = self.action_task.take() {
            let limit = navigate_action::SHUTDOWN_RESULTS + Duration::from_millis(500);
            if tokio::time::timeout(limit, &mut task).await.is_err() {
                task.abort();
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
        for task in self.tasks.iter().chain(&self.action_task) {
            task.abort();
        }
        if let Some(tx) = self.events.take() {
            let _ = tx.try_send(Event::Shutdown);
        }
    }
}
