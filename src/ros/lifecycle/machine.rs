//! The ROS 2 managed-node state machine (design.ros2.org "Managed nodes", rcl_lifecycle's
//! default machine) as a plain value: [`LifecycleState`], [`Transition`],
//! [`CallbackResult`] and [`LifecycleMachine`]. No DDS, no messages, no clocks.
//!
//! States, transitions, ids and labels are rcl's (`rcl_lifecycle/src/default_state_machine.c`;
//! the ids are `lifecycle_msgs/msg/State` and `Transition`'s constants), in rcl's
//! registration order, which is the order its services list them in.
//!
//! How a change runs ([`LifecycleMachine::change`], what rclcpp's `change_state` does):
//! 1. the requested transition is resolved from the current primary state — by label when
//!    one is given (rclcpp: "the label takes precedence", so `shutdown` means transition 5, 6
//!    or 7 by state), else by id; anything else is refused and nothing changes;
//! 2. the machine steps into the transition state (e.g. `configuring`) and the caller's
//!    callback runs there, returning success, failure or error;
//! 3. the result picks the next step: `transition_success` / `_failure` / `_error` from that
//!    transition state (e.g. `on_configure_failure` back to `unconfigured`);
//! 4. after an error the machine is in `errorprocessing`: the callback runs once more, and
//!    its result leads to `unconfigured` (success) or `finalized` (failure, error);
//! 5. the change succeeded only if the first callback returned success.
//!
//! Every step is reported ([`Step`]: transition, start, goal) for `~/transition_event`.

/// A state of the machine: the four primary states, `unknown`, and the six transition
/// states in which a callback runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LifecycleState {
    /// Not a state of a running machine (id 0).
    Unknown,
    /// Created, not configured (1; the initial state).
    Unconfigured,
    /// Configured, not running (2).
    Inactive,
    /// Running (3).
    Active,
    /// Shut down (4; no transition leaves it).
    Finalized,
    /// `on_configure` runs (10).
    Configuring,
    /// `on_cleanup` runs (11).
    CleaningUp,
    /// `on_shutdown` runs (12).
    ShuttingDown,
    /// `on_activate` runs (13).
    Activating,
    /// `on_deactivate` runs (14).
    Deactivating,
    /// `on_error` runs (15).
    ErrorProcessing,
}

use LifecycleState as S;

impl LifecycleState {
    /// Every state, in rcl's order (`~/get_available_states`).
    pub const ALL: [LifecycleState; 11] = [
        S::Unknown,
        S::Unconfigured,
        S::Inactive,
        S::Active,
        S::Finalized,
        S::Configuring,
        S::CleaningUp,
        S::ShuttingDown,
        S::Activating,
        S::Deactivating,
        S::ErrorProcessing,
    ];

    /// The `lifecycle_msgs/msg/State` id.
    pub const fn id(self) -> u8 {
        match self {
            S::Unknown => 0,
            S::Unconfigured => 1,
            S::Inactive => 2,
            S::Active => 3,
            S::Finalized => 4,
            S::Configuring => 10,
            S::CleaningUp => 11,
            S::ShuttingDown => 12,
            S::Activating => 13,
            S::Deactivating => 14,
            S::ErrorProcessing => 15,
        }
    }

    /// rcl's label, e.g. `"cleaningup"`.
    pub const fn label(self) -> &'static str {
        match self {
            S::Unknown => "unknown",
            S::Unconfigured => "unconfigured",
            S::Inactive => "inactive",
            S::Active => "active",
            S::Finalized => "finalized",
            S::Configuring => "configuring",
            S::CleaningUp => "cleaningup",
            S::ShuttingDown => "shuttingdown",
            S::Activating => "activating",
            S::Deactivating => "deactivating",
            S::ErrorProcessing => "errorprocessing",
        }
    }

    /// The state with this id.
    pub fn from_id(id: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.id() == id)
    }

    /// Whether this is a primary state (the machine rests only in those).
    pub const fn is_primary(self) -> bool {
        matches!(
            self,
            S::Unconfigured | S::Inactive | S::Active | S::Finalized
        )
    }
}

impl std::fmt::Display for LifecycleState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} [{}]", self.label(), self.id())
    }
}

/// What a transition callback (`on_configure`, …, `on_error`) returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CallbackResult {
    /// Done: go on to the transition's goal.
    Success,
    /// Refused: back to the start (or `finalized` from shutting down / error processing).
    Failure,
    /// Broken: to `errorprocessing`.
    Error,
}

impl CallbackResult {
    /// `lifecycle_msgs/msg/Transition`'s `TRANSITION_CALLBACK_*` id (97, 98, 99).
    pub const fn id(self) -> u8 {
        match self {
            CallbackResult::Success => 97,
            CallbackResult::Failure => 98,
            CallbackResult::Error => 99,
        }
    }

    /// The label of the transitions this result triggers (rcl's).
    pub const fn label(self) -> &'static str {
        match self {
            CallbackResult::Success => "transition_success",
            CallbackResult::Failure => "transition_failure",
            CallbackResult::Error => "transition_error",
        }
    }
}

/// A transition of the default machine: the seven a client may request, and the eighteen
/// that a callback's result triggers from a transition state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Transition {
    /// unconfigured → configuring (1, `configure`).
    Configure,
    /// configuring → inactive (10).
    OnConfigureSuccess,
    /// configuring → unconfigured (11).
    OnConfigureFailure,
    /// configuring → errorprocessing (12).
    OnConfigureError,
    /// inactive → cleaningup (2, `cleanup`).
    Cleanup,
    /// cleaningup → unconfigured (20).
    OnCleanupSuccess,
    /// cleaningup → inactive (21).
    OnCleanupFailure,
    /// cleaningup → errorprocessing (22).
    OnCleanupError,
    /// inactive → activating (3, `activate`).
    Activate,
    /// activating → active (30).
    OnActivateSuccess,
    /// activating → inactive (31).
    OnActivateFailure,
    /// activating → errorprocessing (32).
    OnActivateError,
    /// active → deactivating (4, `deactivate`).
    Deactivate,
    /// deactivating → inactive (40).
    OnDeactivateSuccess,
    /// deactivating → active (41).
    OnDeactivateFailure,
    /// deactivating → errorprocessing (42).
    OnDeactivateError,
    /// unconfigured → shuttingdown (5, `shutdown`).
    UnconfiguredShutdown,
    /// inactive → shuttingdown (6, `shutdown`).
    InactiveShutdown,
    /// active → shuttingdown (7, `shutdown`).
    ActiveShutdown,
    /// shuttingdown → finalized (50).
    OnShutdownSuccess,
    /// shuttingdown → finalized (51).
    OnShutdownFailure,
    /// shuttingdown → errorprocessing (52).
    OnShutdownError,
    /// errorprocessing → unconfigured (60).
    OnErrorSuccess,
    /// errorprocessing → finalized (61).
    OnErrorFailure,
    /// errorprocessing → finalized (62).
    OnErrorError,
}

use Transition as T;

impl Transition {
    /// Every transition, in rcl's registration order (`~/get_transition_graph`).
    pub const ALL: [Transition; 25] = [
        T::Configure,
        T::OnConfigureSuccess,
        T::OnConfigureFailure,
        T::OnConfigureError,
        T::Cleanup,
        T::OnCleanupSuccess,
        T::OnCleanupFailure,
        T::OnCleanupError,
        T::Activate,
        T::OnActivateSuccess,
        T::OnActivateFailure,
        T::OnActivateError,
        T::Deactivate,
        T::OnDeactivateSuccess,
        T::OnDeactivateFailure,
        T::OnDeactivateError,
        T::UnconfiguredShutdown,
        T::InactiveShutdown,
        T::ActiveShutdown,
        T::OnShutdownSuccess,
        T::OnShutdownFailure,
        T::OnShutdownError,
        T::OnErrorSuccess,
        T::OnErrorFailure,
        T::OnErrorError,
    ];

    /// `(id, label, start, goal)`: the one table the accessors read.
    const fn row(self) -> (u8, &'static str, LifecycleState, LifecycleState) {
        const OK: &str = CallbackResult::Success.label();
        const FAIL: &str = CallbackResult::Failure.label();
        const ERR: &str = CallbackResult::Error.label();
        match self {
            T::Configure => (1, "configure", S::Unconfigured, S::Configuring),
            T::OnConfigureSuccess => (10, OK, S::Configuring, S::Inactive),
            T::OnConfigureFailure => (11, FAIL, S::Configuring, S::Unconfigured),
            T::OnConfigureError => (12, ERR, S::Configuring, S::ErrorProcessing),
            T::Cleanup => (2, "cleanup", S::Inactive, S::CleaningUp),
            T::OnCleanupSuccess => (20, OK, S::CleaningUp, S::Unconfigured),
            T::OnCleanupFailure => (21, FAIL, S::CleaningUp, S::Inactive),
            T::OnCleanupError => (22, ERR, S::CleaningUp, S::ErrorProcessing),
            T::Activate => (3, "activate", S::Inactive, S::Activating),
            T::OnActivateSuccess => (30, OK, S::Activating, S::Active),
            T::OnActivateFailure => (31, FAIL, S::Activating, S::Inactive),
            T::OnActivateError => (32, ERR, S::Activating, S::ErrorProcessing),
            T::Deactivate => (4, "deactivate", S::Active, S::Deactivating),
            T::OnDeactivateSuccess => (40, OK, S::Deactivating, S::Inactive),
            T::OnDeactivateFailure => (41, FAIL, S::Deactivating, S::Active),
            T::OnDeactivateError => (42, ERR, S::Deactivating, S::ErrorProcessing),
            T::UnconfiguredShutdown => (5, "shutdown", S::Unconfigured, S::ShuttingDown),
            T::InactiveShutdown => (6, "shutdown", S::Inactive, S::ShuttingDown),
            T::ActiveShutdown => (7, "shutdown", S::Active, S::ShuttingDown),
            T::OnShutdownSuccess => (50, OK, S::ShuttingDown, S::Finalized),
            T::OnShutdownFailure => (51, FAIL, S::ShuttingDown, S::Finalized),
            T::OnShutdownError => (52, ERR, S::ShuttingDown, S::ErrorProcessing),
            T::OnErrorSuccess => (60, OK, S::ErrorProcessing, S::Unconfigured),
            T::OnErrorFailure => (61, FAIL, S::ErrorProcessing, S::Finalized),
            T::OnErrorError => (62, ERR, S::ErrorProcessing, S::Finalized),
        }
    }

    /// The `lifecycle_msgs/msg/Transition` id.
    pub const fn id(self) -> u8 {
        self.row().0
    }

    /// rcl's label: `configure`, `cleanup`, `activate`, `deactivate`, `shutdown` (all
    /// three), or `transition_success` / `_failure` / `_error`.
    pub const fn label(self) -> &'static str {
        self.row().1
    }

    /// The state it leaves.
    pub const fn start(self) -> LifecycleState {
        self.row().2
    }

    /// The state it leads to.
    pub const fn goal(self) -> LifecycleState {
        self.row().3
    }

    /// The transition with this id.
    pub fn from_id(id: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.id() == id)
    }

    /// Whether a client may request it (ids 1–7: it leaves a primary state).
    pub const fn is_requestable(self) -> bool {
        self.start().is_primary()
    }

    /// The transitions that leave `state`, in rcl's order.
    pub fn from_state(state: LifecycleState) -> impl Iterator<Item = Transition> {
        Self::ALL.into_iter().filter(move |t| t.start() == state)
    }

    /// The transition a callback's `result` triggers in the transition state `state`
    /// (`None` in a primary state).
    pub fn for_result(state: LifecycleState, result: CallbackResult) -> Option<Self> {
        Self::from_state(state).find(|t| t.label() == result.label())
    }
}

impl std::fmt::Display for Transition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} [{}]", self.label(), self.id())
    }
}

/// One step of the machine, as `~/transition_event` reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Step {
    /// The transition taken.
    pub transition: Transition,
    /// The state before.
    pub start: LifecycleState,
    /// The state after.
    pub goal: LifecycleState,
}

/// Why a requested change was refused (nothing changed).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum LifecycleError {
    /// No transition with this label (or, without a label, this id) leaves the current
    /// state.
    #[error("no transition {requested} from state {state}")]
    Unavailable {
        /// The request as given: `label "…"` or `id N`.
        requested: String,
        /// The current state.
        state: LifecycleState,
    },
}

/// Result of [`LifecycleMachine::change`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChangeOutcome {
    /// The transition requested.
    pub transition: Transition,
    /// Whether its callback succeeded (the `ChangeState` response).
    pub success: bool,
    /// Every step taken, in order (two, or three after an error).
    pub steps: Vec<Step>,
}

/// The state machine of one managed node.
///
/// ```
/// use camrl::ros::lifecycle::{CallbackResult, LifecycleMachine, LifecycleState, Transition};
/// let mut m = LifecycleMachine::new();
/// let t = m.resolve(Transition::Configure.id(), "").unwrap();
/// let out = m.change(t, |_| CallbackResult::Success);
/// assert!(out.success);
/// assert_eq!(m.state(), LifecycleState::Inactive);
/// // `shutdown` by label is transition 6 from inactive.
/// assert_eq!(m.resolve(0, "shutdown").unwrap(), Transition::InactiveShutdown);
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LifecycleMachine {
    state: LifecycleState,
}

impl Default for LifecycleMachine {
    fn default() -> Self {
        Self::new()
    }
}

impl LifecycleMachine {
    /// A machine in `unconfigured`, as rcl creates it.
    pub fn new() -> Self {
        Self {
            state: S::Unconfigured,
        }
    }

    /// A machine already `active`: what a node that starts driving at once (camrl_nav's
    /// `autostart`) reports.
    pub fn active() -> Self {
        Self { state: S::Active }
    }

    /// The current state.
    pub fn state(&self) -> LifecycleState {
        self.state
    }

    /// The transitions a client may request now (`~/get_available_transitions`; empty in
    /// `finalized`).
    pub fn available_transitions(&self) -> Vec<Transition> {
        Transition::from_state(self.state).collect()
    }

    /// The transition a `ChangeState` request names: by `label` when not empty, else by
    /// `id`; it must leave the current state.
    pub fn resolve(&self, id: u8, label: &str) -> Result<Transition, LifecycleError> {
        let mut from_here = Transition::from_state(self.state).filter(|t| t.is_requestable());
        let found = if label.is_empty() {
            from_here.find(|t| t.id() == id)
        } else {
            from_here.find(|t| t.label() == label)
        };
        found.ok_or_else(|| LifecycleError::Unavailable {
            requested: if label.is_empty() {
                format!("id {id}")
            } else {
                format!("label {label:?}")
            },
            state: self.state,
        })
    }

    /// Runs `transition` (which must leave the current state: see [`Self::resolve`]) with
    /// `callback` called in each transition state it enters (module docs, steps 2–5).
    /// A transition that does not leave the current state changes nothing and fails.
    pub fn change(
        &mut self,
        transition: Transition,
        mut callback: impl FnMut(LifecycleState) -> CallbackResult,
    ) -> ChangeOutcome {
        let mut steps = Vec::new();
        if transition.start() != self.state || !transition.is_requestable() {
            return ChangeOutcome {
                transition,
                success: false,
                steps,
            };
        }
        let first = self.take(transition, &mut steps);
        let result = callback(first);
        let next = self.finish(result, &mut steps);
        if next == S::ErrorProcessing {
            let on_error = callback(S::ErrorProcessing);
            self.finish(on_error, &mut steps);
        }
        ChangeOutcome {
            transition,
            success: result == CallbackResult::Success,
            steps,
        }
    }

    fn take(&mut self, transition: Transition, steps: &mut Vec<Step>) -> LifecycleState {
        steps.push(Step {
            transition,
            start: self.state,
            goal: transition.goal(),
        });
        self.state = transition.goal();
        self.state
    }

    /// Leaves the current transition state by `result`.
    fn finish(&mut self, result: CallbackResult, steps: &mut Vec<Step>) -> LifecycleState {
        match Transition::for_result(self.state, result) {
            Some(t) => self.take(t, steps),
            // INVARIANT: `change` calls this only in a transition state, and every transition
            // state has all three results (a test checks it).
            None => self.state,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::msgs::lifecycle_msgs::{State as StateMsg, Transition as TransitionMsg};

    #[test]
    #[rustfmt::skip]
    fn state_ids_and_labels_are_those_of_lifecycle_msgs_and_rcl() {
        let want = [
            (S::Unknown, StateMsg::PRIMARY_STATE_UNKNOWN, "unknown"),
            (S::Unconfigured, StateMsg::PRIMARY_STATE_UNCONFIGURED, "unconfigured"),
            (S::Inactive, StateMsg::PRIMARY_STATE_INACTIVE, "inactive"),
            (S::Active, StateMsg::PRIMARY_STATE_ACTIVE, "active"),
            (S::Finalized, StateMsg::PRIMARY_STATE_FINALIZED, "finalized"),
            (S::Configuring, StateMsg::TRANSITION_STATE_CONFIGURING, "configuring"),
            (S::CleaningUp, StateMsg::TRANSITION_STATE_CLEANINGUP, "cleaningup"),
            (S::ShuttingDown, StateMsg::TRANSITION_STATE_SHUTTINGDOWN, "shuttingdown"),
            (S::Activating, StateMsg::TRANSITION_STATE_ACTIVATING, "activating"),
            (S::Deactivating, StateMsg::TRANSITION_STATE_DEACTIVATING, "deactivating"),
            (S::ErrorProcessing, StateMsg::TRANSITION_STATE_ERRORPROCESSING, "errorprocessing"),
        ];
        assert_eq!(want.map(|w| w.0), LifecycleState::ALL, "rcl's order");
        for (state, id, label) in want {
            assert_eq!((state.id(), state.label()), (id, label));
            assert_eq!(LifecycleState::from_id(id), Some(state));
            assert_eq!(state.is_primary(), (1..=4).contains(&id), "{state}");
        }
        for id in [5, 9, 16, 97, 255] {
            assert_eq!(LifecycleState::from_id(id), None);
        }
    }

    #[test]
    #[rustfmt::skip]
    fn transitions_have_the_ids_labels_and_ends_of_rcls_default_machine() {
        use TransitionMsg as M;
        let want = [
            (T::Configure, M::TRANSITION_CONFIGURE, "configure", S::Unconfigured, S::Configuring),
            (T::OnConfigureSuccess, M::TRANSITION_ON_CONFIGURE_SUCCESS, "transition_success", S::Configuring, S::Inactive),
            (T::OnConfigureFailure, M::TRANSITION_ON_CONFIGURE_FAILURE, "transition_failure", S::Configuring, S::Unconfigured),
            (T::OnConfigureError, M::TRANSITION_ON_CONFIGURE_ERROR, "transition_error", S::Configuring, S::ErrorProcessing),
            (T::Cleanup, M::TRANSITION_CLEANUP, "cleanup", S::Inactive, S::CleaningUp),
            (T::OnCleanupSuccess, M::TRANSITION_ON_CLEANUP_SUCCESS, "transition_success", S::CleaningUp, S::Unconfigured),
            (T::OnCleanupFailure, M::TRANSITION_ON_CLEANUP_FAILURE, "transition_failure", S::CleaningUp, S::Inactive),
            (T::OnCleanupError, M::TRANSITION_ON_CLEANUP_ERROR, "transition_error", S::CleaningUp, S::ErrorProcessing),
            (T::Activate, M::TRANSITION_ACTIVATE, "activate", S::Inactive, S::Activating),
            (T::OnActivateSuccess, M::TRANSITION_ON_ACTIVATE_SUCCESS, "transition_success", S::Activating, S::Active),
            (T::OnActivateFailure, M::TRANSITION_ON_ACTIVATE_FAILURE, "transition_failure", S::Activating, S::Inactive),
            (T::OnActivateError, M::TRANSITION_ON_ACTIVATE_ERROR, "transition_error", S::Activating, S::ErrorProcessing),
            (T::Deactivate, M::TRANSITION_DEACTIVATE, "deactivate", S::Active, S::Deactivating),
            (T::OnDeactivateSuccess, M::TRANSITION_ON_DEACTIVATE_SUCCESS, "transition_success", S::Deactivating, S::Inactive),
            (T::OnDeactivateFailure, M::TRANSITION_ON_DEACTIVATE_FAILURE, "transition_failure", S::Deactivating, S::Active),
            (T::OnDeactivateError, M::TRANSITION_ON_DEACTIVATE_ERROR, "transition_error", S::Deactivating, S::ErrorProcessing),
            (T::UnconfiguredShutdown, M::TRANSITION_UNCONFIGURED_SHUTDOWN, "shutdown", S::Unconfigured, S::ShuttingDown),
            (T::InactiveShutdown, M::TRANSITION_INACTIVE_SHUTDOWN, "shutdown", S::Inactive, S::ShuttingDown),
            (T::ActiveShutdown, M::TRANSITION_ACTIVE_SHUTDOWN, "shutdown", S::Active, S::ShuttingDown),
            (T::OnShutdownSuccess, M::TRANSITION_ON_SHUTDOWN_SUCCESS, "transition_success", S::ShuttingDown, S::Finalized),
            (T::OnShutdownFailure, M::TRANSITION_ON_SHUTDOWN_FAILURE, "transition_failure", S::ShuttingDown, S::Finalized),
            (T::OnShutdownError, M::TRANSITION_ON_SHUTDOWN_ERROR, "transition_error", S::ShuttingDown, S::ErrorProcessing),
            (T::OnErrorSuccess, M::TRANSITION_ON_ERROR_SUCCESS, "transition_success", S::ErrorProcessing, S::Unconfigured),
            (T::OnErrorFailure, M::TRANSITION_ON_ERROR_FAILURE, "transition_failure", S::ErrorProcessing, S::Finalized),
            (T::OnErrorError, M::TRANSITION_ON_ERROR_ERROR, "transition_error", S::ErrorProcessing, S::Finalized),
        ];
        assert_eq!(want.map(|w| w.0), Transition::ALL, "rcl's order");
        for (t, id, label, start, goal) in want {
            assert_eq!((t.id(), t.label(), t.start(), t.goal()), (id, label, start, goal));
            assert_eq!(Transition::from_id(id), Some(t));
            assert_eq!(t.is_requestable(), (1..=7).contains(&id), "{t}");
        }
        for id in [M::TRANSITION_CREATE, M::TRANSITION_DESTROY, 9, 13, 63, 97, 98, 99, 255] {
            assert_eq!(Transition::from_id(id), None, "{id}");
        }
        assert_eq!(
            [CallbackResult::Success, CallbackResult::Failure, CallbackResult::Error].map(|r| r.id()),
            [M::TRANSITION_CALLBACK_SUCCESS, M::TRANSITION_CALLBACK_FAILURE, M::TRANSITION_CALLBACK_ERROR]
        );
    }

    #[test]
    fn every_transition_state_has_one_transition_per_result_and_primaries_have_none() {
        use CallbackResult::{Error, Failure, Success};
        for state in LifecycleState::ALL {
            for r in [Success, Failure, Error] {
                let t = Transition::for_result(state, r);
                if state.is_primary() || state == S::Unknown {
                    assert_eq!(t, None, "{state}");
                } else {
                    let t = t.unwrap_or_else(|| panic!("{state}: no {r:?}"));
                    assert_eq!((t.start(), t.label()), (state, r.label()));
                }
            }
        }
    }

    #[test]
    fn available_transitions_per_primary_state_are_rcls() {
        let at = |state| LifecycleMachine { state }.available_transitions();
        assert_eq!(at(S::Unconfigured), [T::Configure, T::UnconfiguredShutdown]);
        assert_eq!(
            at(S::Inactive),
            [T::Cleanup, T::Activate, T::InactiveShutdown]
        );
        assert_eq!(at(S::Active), [T::Deactivate, T::ActiveShutdown]);
        assert_eq!(at(S::Finalized), []);
        assert_eq!(LifecycleMachine::new().state(), S::Unconfigured);
        assert_eq!(LifecycleMachine::active().state(), S::Active);
    }

    /// Every (state, requested id) pair: valid exactly when rcl's machine has it.
    #[test]
    fn requests_by_id_are_valid_exactly_from_their_start_state() {
        for state in [S::Unconfigured, S::Inactive, S::Active, S::Finalized] {
            let m = LifecycleMachine { state };
            for id in 0..=255u8 {
                let valid =
                    Transition::from_id(id).filter(|t| t.is_requestable() && t.start() == state);
                match m.resolve(id, "") {
                    Ok(t) => assert_eq!(Some(t), valid, "{state} id {id}"),
                    Err(e) => {
                        assert_eq!(valid, None, "{state} id {id}");
                        let requested = format!("id {id}");
                        assert_eq!(e, LifecycleError::Unavailable { requested, state });
                    }
                }
            }
        }
    }

    #[test]
    #[rustfmt::skip]
    fn a_label_takes_precedence_over_the_id_and_shutdown_depends_on_the_state() {
        let m = |state| LifecycleMachine { state };
        assert_eq!(m(S::Unconfigured).resolve(0, "shutdown"), Ok(T::UnconfiguredShutdown));
        assert_eq!(m(S::Inactive).resolve(0, "shutdown"), Ok(T::InactiveShutdown));
        assert_eq!(m(S::Active).resolve(0, "shutdown"), Ok(T::ActiveShutdown));
        // `ros2 service call` leaves the id 0; a wrong id beside a right label is ignored.
        assert_eq!(m(S::Inactive).resolve(0, "activate"), Ok(T::Activate));
        assert_eq!(m(S::Inactive).resolve(1, "activate"), Ok(T::Activate));
        // A label that exists but not from here, one that is not requestable, and nonsense.
        assert!(m(S::Unconfigured).resolve(3, "activate").is_err());
        assert!(m(S::Active).resolve(0, "transition_success").is_err());
        assert!(m(S::Active).resolve(4, "Deactivate").is_err());
        assert!(m(S::Finalized).resolve(0, "shutdown").is_err());
        let e = m(S::Finalized).resolve(0, "configure").unwrap_err();
        assert_eq!(e.to_string(), "no transition label \"configure\" from state finalized [4]");
    }

    type Run = (LifecycleMachine, ChangeOutcome, Vec<LifecycleState>);

    /// Runs `t` from `state` with the callback returning `results` in turn.
    fn run(state: LifecycleState, t: Transition, results: &[CallbackResult]) -> Run {
        let mut m = LifecycleMachine { state };
        let mut seen = Vec::new();
        let mut next = results.iter().copied();
        let out = m.change(t, |s| {
            seen.push(s);
            next.next().expect("a result per callback")
        });
        (m, out, seen)
    }

    #[test]
    #[rustfmt::skip]
    fn the_nominal_path_goes_up_and_down_through_the_transition_states() {
        let path = [
            (S::Unconfigured, T::Configure, S::Configuring, T::OnConfigureSuccess, S::Inactive),
            (S::Inactive, T::Activate, S::Activating, T::OnActivateSuccess, S::Active),
            (S::Active, T::Deactivate, S::Deactivating, T::OnDeactivateSuccess, S::Inactive),
            (S::Inactive, T::Cleanup, S::CleaningUp, T::OnCleanupSuccess, S::Unconfigured),
            (S::Unconfigured, T::UnconfiguredShutdown, S::ShuttingDown, T::OnShutdownSuccess, S::Finalized),
            (S::Inactive, T::InactiveShutdown, S::ShuttingDown, T::OnShutdownSuccess, S::Finalized),
            (S::Active, T::ActiveShutdown, S::ShuttingDown, T::OnShutdownSuccess, S::Finalized),
        ];
        for (start, t, middle, done, end) in path {
            let (m, out, seen) = run(start, t, &[CallbackResult::Success]);
            assert!(out.success, "{t}");
            assert_eq!(seen, [middle], "{t}: the callback runs in the transition state");
            assert_eq!(m.state(), end, "{t}");
            assert_eq!(
                out.steps,
                [
                    Step { transition: t, start, goal: middle },
                    Step { transition: done, start: middle, goal: end },
                ]
            );
        }
    }

    #[test]
    fn a_failing_callback_returns_to_rcls_fallback_state_and_the_change_fails() {
        for (start, t, end) in [
            (S::Unconfigured, T::Configure, S::Unconfigured),
            (S::Inactive, T::Activate, S::Inactive),
            (S::Active, T::Deactivate, S::Active),
            (S::Inactive, T::Cleanup, S::Inactive),
            // Shutting down cannot be refused.
            (S::Active, T::ActiveShutdown, S::Finalized),
        ] {
            let (m, out, _) = run(start, t, &[CallbackResult::Failure]);
            assert!(!out.success, "{t}");
            assert_eq!(m.state(), end, "{t}");
            assert_eq!(out.steps.len(), 2);
            assert_eq!(out.steps[1].transition.label(), "transition_failure");
        }
    }

    #[test]
    fn an_error_goes_through_errorprocessing_to_unconfigured_or_finalized() {
        use CallbackResult::{Error, Failure, Success};
        for (on_error, end, last) in [
            (Success, S::Unconfigured, T::OnErrorSuccess),
            (Failure, S::Finalized, T::OnErrorFailure),
            (Error, S::Finalized, T::OnErrorError),
        ] {
            let (m, out, seen) = run(S::Active, T::Deactivate, &[Error, on_error]);
            assert!(!out.success);
            assert_eq!(seen, [S::Deactivating, S::ErrorProcessing]);
            assert_eq!(m.state(), end);
            let taken: Vec<_> = out.steps.iter().map(|s| s.transition).collect();
            assert_eq!(taken, [T::Deactivate, T::OnDeactivateError, last]);
            assert_eq!(out.steps[2].start, S::ErrorProcessing);
        }
    }

    #[test]
    fn a_transition_not_from_the_current_state_changes_nothing() {
        for (state, t) in [
            (S::Unconfigured, T::Activate),
            (S::Active, T::Configure),
            (S::Finalized, T::UnconfiguredShutdown),
            (S::Inactive, T::OnActivateSuccess),
            (S::Configuring, T::OnConfigureSuccess),
        ] {
            let (m, out, seen) = run(state, t, &[]);
            assert!(
                !out.success && out.steps.is_empty() && seen.is_empty(),
                "{state} {t}"
            );
            assert_eq!(m.state(), state);
        }
    }
}
