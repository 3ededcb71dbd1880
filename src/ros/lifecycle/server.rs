//! The managed-node interface on DDS: the five services and the event topic rclcpp's
//! `LifecycleNode` offers, around one [`LifecycleMachine`].
//!
//! | name | type | what |
//! |---|---|---|
//! | `~/change_state` | `lifecycle_msgs/srv/ChangeState` | run a transition ([`LifecycleMachine::change`]) |
//! | `~/get_state` | `lifecycle_msgs/srv/GetState` | the current state |
//! | `~/get_available_states` | `lifecycle_msgs/srv/GetAvailableStates` | all 11 states |
//! | `~/get_available_transitions` | `lifecycle_msgs/srv/GetAvailableTransitions` | the transitions from the current state |
//! | `~/get_transition_graph` | `lifecycle_msgs/srv/GetAvailableTransitions` | all 25 transitions |
//! | `~/transition_event` | `lifecycle_msgs/msg/TransitionEvent` (published) | one per step |
//!
//! How it runs ([`LifecycleServer::start`]):
//! 1. the servers and the publisher are created on the caller's node (Enhanced service
//!    mapping, [`qos::SERVICES`]; names resolved like topics, so `-r __ns:=` and
//!    `__node:=` move them with the node);
//! 2. one task per service takes requests and answers each from the shared machine (a
//!    `std::sync::Mutex`, never held across an `.await`);
//! 3. a `change_state` request is resolved, the node's callback runs in each transition
//!    state (it must not block: it hands the change to the node's own thread), every step
//!    is published on `~/transition_event`, and the response says whether the first
//!    callback succeeded; a refused request changes nothing and answers `success: false`.
//!
//! Bond (nav2's heartbeat to the lifecycle manager) is not offered: nav2_lifecycle_manager
//! needs `bond_timeout: 0.0` (docs/ros.md).

use std::sync::{Arc, Mutex, PoisonError};

use ros2_client::{Node, Publisher};
use tokio::task::JoinHandle;

use super::machine::{CallbackResult, LifecycleMachine, LifecycleState, Step, Transition};
use crate::ros::msgs::lifecycle_msgs::{
    ChangeState, ChangeStateRequest, ChangeStateResponse, GetAvailableStates,
    GetAvailableStatesResponse, GetAvailableTransitions, GetAvailableTransitionsResponse, GetState,
    GetStateResponse, State as StateMsg, Transition as TransitionMsg, TransitionDescription,
    TransitionEvent,
};
use crate::ros::{
    create_publisher, create_server, qos, serve_requests, NameError, NameResolver,
    ParticipantError, TopicName,
};

/// What the node does in a transition state: called with `configuring`, `activating`, …,
/// `errorprocessing`; must return quickly.
pub type TransitionCallback = Box<dyn FnMut(LifecycleState) -> CallbackResult + Send>;

/// The `lifecycle_msgs/msg/State` of `state`.
pub fn state_msg(state: LifecycleState) -> StateMsg {
    StateMsg {
        id: state.id(),
        label: state.label().to_string(),
    }
}

/// The `lifecycle_msgs/msg/Transition` of `transition`.
pub fn transition_msg(transition: Transition) -> TransitionMsg {
    TransitionMsg {
        id: transition.id(),
        label: transition.label().to_string(),
    }
}

/// The `lifecycle_msgs/msg/TransitionDescription` of `transition`.
pub fn description_msg(transition: Transition) -> TransitionDescription {
    TransitionDescription {
        transition: transition_msg(transition),
        start_state: state_msg(transition.start()),
        goal_state: state_msg(transition.goal()),
    }
}

/// The `lifecycle_msgs/msg/TransitionEvent` of a step at `timestamp` ns.
pub fn event_msg(step: &Step, timestamp: u64) -> TransitionEvent {
    TransitionEvent {
        timestamp,
        transition: transition_msg(step.transition),
        start_state: state_msg(step.start),
        goal_state: state_msg(step.goal),
    }
}

/// The resolved names of the interface (absolute, after remapping).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LifecycleNames {
    /// `~/change_state`.
    pub change_state: TopicName,
    /// `~/get_state`.
    pub get_state: TopicName,
    /// `~/get_available_states`.
    pub get_available_states: TopicName,
    /// `~/get_available_transitions`.
    pub get_available_transitions: TopicName,
    /// `~/get_transition_graph`.
    pub get_transition_graph: TopicName,
    /// `~/transition_event`.
    pub transition_event: TopicName,
}

impl LifecycleNames {
    /// Resolves every name with `names`.
    pub fn resolve(names: &NameResolver) -> Result<Self, NameError> {
        Ok(LifecycleNames {
            change_state: names.resolve("~/change_state")?,
            get_state: names.resolve("~/get_state")?,
            get_available_states: names.resolve("~/get_available_states")?,
            get_available_transitions: names.resolve("~/get_available_transitions")?,
            get_transition_graph: names.resolve("~/get_transition_graph")?,
            transition_event: names.resolve("~/transition_event")?,
        })
    }
}

/// The running interface: its tasks and the machine they share. Dropping it stops the tasks.
pub struct LifecycleServer {
    machine: Arc<Mutex<LifecycleMachine>>,
    tasks: Vec<JoinHandle<()>>,
}

impl std::fmt::Debug for LifecycleServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LifecycleServer")
            .field("state", &self.state())
            .finish_non_exhaustive()
    }
}

impl LifecycleServer {
    /// Creates the services and the event publisher on `node` and spawns their tasks on
    /// `runtime` (module docs). Create it before the node's spinner.
    pub fn start(
        node: &mut Node,
        names: &LifecycleNames,
        machine: LifecycleMachine,
        callback: TransitionCallback,
        runtime: &tokio::runtime::Handle,
    ) -> Result<Self, ParticipantError> {
        let sq = &qos::SERVICES;
        let change = create_server::<ChangeState>(node, &names.change_state, sq)?;
        let get = create_server::<GetState>(node, &names.get_state, sq)?;
        let states = create_server::<GetAvailableStates>(node, &names.get_available_states, sq)?;
        let available =
            create_server::<GetAvailableTransitions>(node, &names.get_available_transitions, sq)?;
        let graph =
            create_server::<GetAvailableTransitions>(node, &names.get_transition_graph, sq)?;
        let events = create_publisher::<TransitionEvent>(node, &names.transition_event, sq)?;
        let machine = Arc::new(Mutex::new(machine));
        let mut tasks = Vec::new();

        let mut change_state = ChangeHandler {
            machine: Arc::clone(&machine),
            callback,
            events,
        };
        tasks.push(runtime.spawn(serve_requests(
            change,
            format!("lifecycle: {}", names.change_state),
            move |req| change_state.handle(&req),
        )));
        let m = Arc::clone(&machine);
        tasks.push(runtime.spawn(serve_requests(
            get,
            format!("lifecycle: {}", names.get_state),
            move |_| GetStateResponse {
                current_state: state_msg(lock(&m).state()),
            },
        )));
        tasks.push(runtime.spawn(serve_requests(
            states,
            format!("lifecycle: {}", names.get_available_states),
            |_| GetAvailableStatesResponse {
                available_states: LifecycleState::ALL.into_iter().map(state_msg).collect(),
            },
        )));
        let m = Arc::clone(&machine);
        tasks.push(runtime.spawn(serve_requests(
            available,
            format!("lifecycle: {}", names.get_available_transitions),
            move |_| {
                GetAvailableTransitionsResponse {
                    available_transitions: lock(&m)
                        .available_transitions()
                        .into_iter()
                        .map(description_msg)
                        .collect(),
                }
            },
        )));
        tasks.push(runtime.spawn(serve_requests(
            graph,
            format!("lifecycle: {}", names.get_transition_graph),
            |_| GetAvailableTransitionsResponse {
                available_transitions: Transition::ALL.into_iter().map(description_msg).collect(),
            },
        )));
        Ok(LifecycleServer { machine, tasks })
    }

    /// The current state.
    pub fn state(&self) -> LifecycleState {
        lock(&self.machine).state()
    }

    /// Stops the service tasks (they end at their next `.await`).
    pub fn stop(&mut self) {
        for task in self.tasks.drain(..) {
            task.abort();
        }
    }
}

impl Drop for LifecycleServer {
    fn drop(&mut self) {
        self.stop();
    }
}

fn lock(m: &Mutex<LifecycleMachine>) -> std::sync::MutexGuard<'_, LifecycleMachine> {
    // The machine is a plain value: a panic elsewhere cannot leave it half-changed.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The `~/change_state` handler: the machine, the node's callback, the event publisher.
struct ChangeHandler {
    machine: Arc<Mutex<LifecycleMachine>>,
    callback: TransitionCallback,
    events: Publisher<TransitionEvent>,
}

impl ChangeHandler {
    fn handle(&mut self, req: &ChangeStateRequest) -> ChangeStateResponse {
        let mut machine = lock(&self.machine);
        let transition = match machine.resolve(req.transition.id, &req.transition.label) {
            Ok(t) => t,
            Err(e) => {
                log::warn!("lifecycle: change_state refused: {e}");
                return ChangeStateResponse { success: false };
            }
        };
        let outcome = machine.change(transition, &mut self.callback);
        drop(machine);
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
        for step in &outcome.steps {
            if let Err(e) = self.events.publish(event_msg(step, now)) {
                log::warn!("lifecycle: cannot publish transition_event: {e}");
            }
        }
        let end = outcome.steps.last().map_or("?", |s| s.goal.label());
        if outcome.success {
            log::info!("lifecycle: {transition}: now {end}");
        } else {
            log::warn!("lifecycle: {transition} failed: now {end}");
        }
        ChangeStateResponse {
            success: outcome.success,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::msgs::lifecycle_msgs::EmptyRequest;
    use crate::ros::NodeIdentity;

    #[test]
    fn names_resolve_under_the_node() {
        let id = NodeIdentity::new("/robot1", "camrl_nav").expect("id");
        let names = LifecycleNames::resolve(&NameResolver::new(id, Vec::new())).expect("names");
        assert_eq!(
            names.change_state.as_str(),
            "/robot1/camrl_nav/change_state"
        );
        assert_eq!(
            names.get_transition_graph.dds_name(),
            "rt/robot1/camrl_nav/get_transition_graph"
        );
        assert_eq!(
            names.transition_event.as_str(),
            "/robot1/camrl_nav/transition_event"
        );
    }

    #[test]
    fn messages_carry_the_machines_ids_and_labels() {
        let d = description_msg(Transition::InactiveShutdown);
        assert_eq!(
            (d.transition.id, d.transition.label.as_str()),
            (6, "shutdown")
        );
        assert_eq!(
            (d.start_state.id, d.start_state.label.as_str()),
            (2, "inactive")
        );
        assert_eq!(
            (d.goal_state.id, d.goal_state.label.as_str()),
            (12, "shuttingdown")
        );
        let step = Step {
            transition: Transition::OnActivateSuccess,
            start: LifecycleState::Activating,
            goal: LifecycleState::Active,
        };
        let e = event_msg(&step, 42);
        assert_eq!(e.timestamp, 42);
        assert_eq!(e.transition.label, "transition_success");
        assert_eq!((e.start_state.id, e.goal_state.id), (13, 3));
        assert_eq!(
            EmptyRequest::default().structure_needs_at_least_one_member,
            0
        );
    }
}
