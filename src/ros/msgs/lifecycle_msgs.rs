//! `lifecycle_msgs`: the messages ([`State`], [`Transition`], [`TransitionDescription`],
//! [`TransitionEvent`]) and the four service types of a ROS 2 managed (lifecycle) node.
//!
//! The message texts are generated (`definitions.rs`, from rosbags' Jazzy store) and the
//! mirrors are checked against rosbags' CDR like every other (`vectors.rs`). Services are not
//! in that store, so their `.srv` texts are here ([`ChangeState::DEFINITION`], …), copied
//! from Jazzy's `lifecycle_msgs/srv/*.srv` without comments. They are the one source of the
//! request/response mirrors below; a unit test checks that each mirror's CDR is the CDR of
//! its fields (whose types are vector-checked).
//!
//! An empty request has one `uint8 structure_needs_at_least_one_member` field on the wire:
//! rosidl adds it to every empty structure, and rclcpp sends (and expects) that byte.
//!
//! There are four service types for five services: rclcpp serves `~/get_transition_graph`
//! with [`GetAvailableTransitions`] (Jazzy has no `GetTransitionGraph.srv`).

use serde::{Deserialize, Serialize};

use super::{ros_message, RosService};

/// `lifecycle_msgs/msg/State`: a state of the lifecycle state machine.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct State {
    /// The state id, one of the `PRIMARY_STATE_*` / `TRANSITION_STATE_*` constants.
    pub id: u8,
    /// Its label, e.g. `"inactive"`.
    pub label: String,
}
ros_message!(State, "lifecycle_msgs", "State");

impl State {
    /// An unknown state (not a state of the machine).
    pub const PRIMARY_STATE_UNKNOWN: u8 = 0;
    /// Primary state: created, not configured.
    pub const PRIMARY_STATE_UNCONFIGURED: u8 = 1;
    /// Primary state: configured, not running.
    pub const PRIMARY_STATE_INACTIVE: u8 = 2;
    /// Primary state: running.
    pub const PRIMARY_STATE_ACTIVE: u8 = 3;
    /// Primary state: shut down, about to be destroyed.
    pub const PRIMARY_STATE_FINALIZED: u8 = 4;
    /// Transition state: `on_configure` runs.
    pub const TRANSITION_STATE_CONFIGURING: u8 = 10;
    /// Transition state: `on_cleanup` runs.
    pub const TRANSITION_STATE_CLEANINGUP: u8 = 11;
    /// Transition state: `on_shutdown` runs.
    pub const TRANSITION_STATE_SHUTTINGDOWN: u8 = 12;
    /// Transition state: `on_activate` runs.
    pub const TRANSITION_STATE_ACTIVATING: u8 = 13;
    /// Transition state: `on_deactivate` runs.
    pub const TRANSITION_STATE_DEACTIVATING: u8 = 14;
    /// Transition state: `on_error` runs.
    pub const TRANSITION_STATE_ERRORPROCESSING: u8 = 15;
}

/// `lifecycle_msgs/msg/Transition`: a transition of the lifecycle state machine.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Transition {
    /// The transition id, one of the `TRANSITION_*` constants.
    pub id: u8,
    /// Its label, e.g. `"configure"`, `"shutdown"`, `"transition_success"`.
    pub label: String,
}
ros_message!(Transition, "lifecycle_msgs", "Transition");

impl Transition {
    /// Not a transition of the default machine (rcl's node creation).
    pub const TRANSITION_CREATE: u8 = 0;
    /// unconfigured → configuring.
    pub const TRANSITION_CONFIGURE: u8 = 1;
    /// inactive → cleaningup.
    pub const TRANSITION_CLEANUP: u8 = 2;
    /// inactive → activating.
    pub const TRANSITION_ACTIVATE: u8 = 3;
    /// active → deactivating.
    pub const TRANSITION_DEACTIVATE: u8 = 4;
    /// unconfigured → shuttingdown.
    pub const TRANSITION_UNCONFIGURED_SHUTDOWN: u8 = 5;
    /// inactive → shuttingdown.
    pub const TRANSITION_INACTIVE_SHUTDOWN: u8 = 6;
    /// active → shuttingdown.
    pub const TRANSITION_ACTIVE_SHUTDOWN: u8 = 7;
    /// Not a transition of the default machine (rcl's node destruction).
    pub const TRANSITION_DESTROY: u8 = 8;
    /// configuring → inactive.
    pub const TRANSITION_ON_CONFIGURE_SUCCESS: u8 = 10;
    /// configuring → unconfigured.
    pub const TRANSITION_ON_CONFIGURE_FAILURE: u8 = 11;
    /// configuring → errorprocessing.
    pub const TRANSITION_ON_CONFIGURE_ERROR: u8 = 12;
    /// cleaningup → unconfigured.
    pub const TRANSITION_ON_CLEANUP_SUCCESS: u8 = 20;
    /// cleaningup → inactive.
    pub const TRANSITION_ON_CLEANUP_FAILURE: u8 = 21;
    /// cleaningup → errorprocessing.
    pub const TRANSITION_ON_CLEANUP_ERROR: u8 = 22;
    /// activating → active.
    pub const TRANSITION_ON_ACTIVATE_SUCCESS: u8 = 30;
    /// activating → inactive.
    pub const TRANSITION_ON_ACTIVATE_FAILURE: u8 = 31;
    /// activating → errorprocessing.
    pub const TRANSITION_ON_ACTIVATE_ERROR: u8 = 32;
    /// deactivating → inactive.
    pub const TRANSITION_ON_DEACTIVATE_SUCCESS: u8 = 40;
    /// deactivating → active.
    pub const TRANSITION_ON_DEACTIVATE_FAILURE: u8 = 41;
    /// deactivating → errorprocessing.
    pub const TRANSITION_ON_DEACTIVATE_ERROR: u8 = 42;
    /// shuttingdown → finalized.
    pub const TRANSITION_ON_SHUTDOWN_SUCCESS: u8 = 50;
    /// shuttingdown → finalized.
    pub const TRANSITION_ON_SHUTDOWN_FAILURE: u8 = 51;
    /// shuttingdown → errorprocessing.
    pub const TRANSITION_ON_SHUTDOWN_ERROR: u8 = 52;
    /// errorprocessing → unconfigured.
    pub const TRANSITION_ON_ERROR_SUCCESS: u8 = 60;
    /// errorprocessing → finalized.
    pub const TRANSITION_ON_ERROR_FAILURE: u8 = 61;
    /// errorprocessing → finalized.
    pub const TRANSITION_ON_ERROR_ERROR: u8 = 62;
    /// A callback's return code: success.
    pub const TRANSITION_CALLBACK_SUCCESS: u8 = 97;
    /// A callback's return code: failure.
    pub const TRANSITION_CALLBACK_FAILURE: u8 = 98;
    /// A callback's return code: error.
    pub const TRANSITION_CALLBACK_ERROR: u8 = 99;
}

/// `lifecycle_msgs/msg/TransitionDescription`: a transition with its start and goal.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TransitionDescription {
    /// The transition.
    pub transition: Transition,
    /// The state it starts from.
    pub start_state: State,
    /// The state it leads to.
    pub goal_state: State,
}
ros_message!(
    TransitionDescription,
    "lifecycle_msgs",
    "TransitionDescription"
);

/// `lifecycle_msgs/msg/TransitionEvent`: published on `~/transition_event` at every step of
/// the machine.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TransitionEvent {
    /// When the step happened, ns (camrl: system time; rcl leaves it 0).
    pub timestamp: u64,
    /// The transition taken (camrl fills it; rcl leaves it at id 0, empty label).
    pub transition: Transition,
    /// The state before the step.
    pub start_state: State,
    /// The state after the step.
    pub goal_state: State,
}
ros_message!(TransitionEvent, "lifecycle_msgs", "TransitionEvent");

/// The request of a service whose request part is empty: rosidl's one placeholder byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EmptyRequest {
    /// Always 0; exists because an IDL structure needs a member.
    pub structure_needs_at_least_one_member: u8,
}
impl ros2_client::Message for EmptyRequest {}

/// `lifecycle_msgs/srv/ChangeState`: trigger a transition.
#[derive(Debug, Clone, Copy)]
pub enum ChangeState {}

/// `ChangeState` request.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ChangeStateRequest {
    /// The transition: by `label` if it is not empty (rclcpp's rule), else by `id`.
    pub transition: Transition,
}
impl ros2_client::Message for ChangeStateRequest {}

/// `ChangeState` response.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ChangeStateResponse {
    /// Whether the transition was valid and its callback succeeded.
    pub success: bool,
}
impl ros2_client::Message for ChangeStateResponse {}

impl RosService for ChangeState {
    const PACKAGE: &'static str = "lifecycle_msgs";
    const NAME: &'static str = "ChangeState";
    const DEFINITION: &'static str = "Transition transition\n---\nbool success\n";
    type Request = ChangeStateRequest;
    type Response = ChangeStateResponse;
}

/// `lifecycle_msgs/srv/GetState`: the current state.
#[derive(Debug, Clone, Copy)]
pub enum GetState {}

/// `GetState` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GetStateResponse {
    /// The current state of the machine.
    pub current_state: State,
}
impl ros2_client::Message for GetStateResponse {}

impl RosService for GetState {
    const PACKAGE: &'static str = "lifecycle_msgs";
    const NAME: &'static str = "GetState";
    const DEFINITION: &'static str = "---\nState current_state\n";
    type Request = EmptyRequest;
    type Response = GetStateResponse;
}

/// `lifecycle_msgs/srv/GetAvailableStates`: every state of the machine.
#[derive(Debug, Clone, Copy)]
pub enum GetAvailableStates {}

/// `GetAvailableStates` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GetAvailableStatesResponse {
    /// The states, in rcl's order.
    pub available_states: Vec<State>,
}
impl ros2_client::Message for GetAvailableStatesResponse {}

impl RosService for GetAvailableStates {
    const PACKAGE: &'static str = "lifecycle_msgs";
    const NAME: &'static str = "GetAvailableStates";
    const DEFINITION: &'static str = "---\nState[] available_states\n";
    type Request = EmptyRequest;
    type Response = GetAvailableStatesResponse;
}

/// `lifecycle_msgs/srv/GetAvailableTransitions`: the transitions from the current state
/// (`~/get_available_transitions`) or all of them (`~/get_transition_graph`).
#[derive(Debug, Clone, Copy)]
pub enum GetAvailableTransitions {}

/// `GetAvailableTransitions` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GetAvailableTransitionsResponse {
    /// The transitions, in rcl's order.
    pub available_transitions: Vec<TransitionDescription>,
}
impl ros2_client::Message for GetAvailableTransitionsResponse {}

impl RosService for GetAvailableTransitions {
    const PACKAGE: &'static str = "lifecycle_msgs";
    const NAME: &'static str = "GetAvailableTransitions";
    const DEFINITION: &'static str = "---\nTransitionDescription[] available_transitions\n";
    type Request = EmptyRequest;
    type Response = GetAvailableTransitionsResponse;
}

#[cfg(test)]
mod tests {
    use super::super::{to_cdr, RosMessage, CDR_LE_HEADER};
    use super::*;
    use rustdds::serialization::{to_writer_with_rep_id, RepresentationIdentifier};

    /// CDR (LE, with header) of any serde value.
    fn cdr<T: Serialize>(value: &T) -> Vec<u8> {
        let mut bytes = CDR_LE_HEADER.to_vec();
        to_writer_with_rep_id(&mut bytes, value, RepresentationIdentifier::CDR_LE).expect("encode");
        bytes
    }

    fn state(id: u8, label: &str) -> State {
        State {
            id,
            label: label.into(),
        }
    }

    fn description() -> TransitionDescription {
        TransitionDescription {
            transition: Transition {
                id: 3,
                label: "activate".into(),
            },
            start_state: state(2, "inactive"),
            goal_state: state(13, "activating"),
        }
    }

    #[test]
    fn an_empty_request_is_the_one_placeholder_byte() {
        assert_eq!(cdr(&EmptyRequest::default()), [0, 1, 0, 0, 0]);
    }

    #[test]
    fn service_mirrors_encode_as_their_fields() {
        let t = Transition {
            id: 1,
            label: "configure".into(),
        };
        let req = ChangeStateRequest {
            transition: t.clone(),
        };
        assert_eq!(cdr(&req), to_cdr(&t).expect("transition"));
        assert_eq!(cdr(&ChangeStateResponse { success: true }), [0, 1, 0, 0, 1]);
        let s = state(3, "active");
        let resp = GetStateResponse {
            current_state: s.clone(),
        };
        assert_eq!(cdr(&resp), to_cdr(&s).expect("state"));
        // A sequence: a u32 count, then the elements, each field aligned to its size
        // from the start of the body (no padding at the end).
        let two = GetAvailableStatesResponse {
            available_states: vec![state(1, "unconfigured"), state(2, "inactive")],
        };
        fn put_u32(buf: &mut Vec<u8>, v: u32) {
            while !(buf.len() - 4).is_multiple_of(4) {
                buf.push(0);
            }
            buf.extend_from_slice(&v.to_le_bytes());
        }
        let mut want = CDR_LE_HEADER.to_vec();
        put_u32(&mut want, 2);
        for s in &two.available_states {
            want.push(s.id);
            put_u32(&mut want, s.label.len() as u32 + 1);
            want.extend_from_slice(s.label.as_bytes());
            want.push(0);
        }
        assert_eq!(want.len(), 4 + 41);
        assert_eq!(cdr(&two), want);
        let graph = GetAvailableTransitionsResponse {
            available_transitions: vec![description()],
        };
        let mut want = CDR_LE_HEADER.to_vec();
        want.extend_from_slice(&1u32.to_le_bytes());
        want.extend_from_slice(&to_cdr(&description()).expect("description")[4..]);
        assert_eq!(cdr(&graph), want);
    }

    #[test]
    fn service_types_have_the_dds_names_rclcpp_uses() {
        assert_eq!(
            ChangeState::request_type_name(),
            "lifecycle_msgs::srv::dds_::ChangeState_Request_"
        );
        assert_eq!(
            GetAvailableTransitions::response_type_name(),
            "lifecycle_msgs::srv::dds_::GetAvailableTransitions_Response_"
        );
        assert_eq!(GetState::type_name(), "lifecycle_msgs/srv/GetState");
        assert_eq!(
            TransitionEvent::type_name(),
            "lifecycle_msgs/msg/TransitionEvent"
        );
    }
}
