//! ROS 2 managed (lifecycle) nodes: the state machine and its DDS interface.
//!
//! Owns the pure state machine ([`LifecycleMachine`]: rcl's default machine, its states,
//! transitions, ids and labels; `machine.rs`) and the services and event topic that let
//! `ros2 lifecycle` and nav2_lifecycle_manager drive it ([`LifecycleServer`]; `server.rs`).
//! Does not own what a node does in a transition: that is the node's
//! [`TransitionCallback`] (camrl_nav: `nodes/nav/lifecycle.rs`).
//!
//! Data flow:
//! 1. the node creates a [`LifecycleMachine`] (unconfigured, or already active) and starts
//!    a [`LifecycleServer`] on its DDS node with a callback;
//! 2. a `~/change_state` request is resolved against the current state and run by
//!    [`LifecycleMachine::change`], which calls the callback in each transition state;
//! 3. every step goes out on `~/transition_event`; `~/get_state` and the other queries read
//!    the machine.

mod machine;
mod server;

pub use machine::{
    CallbackResult, ChangeOutcome, LifecycleError, LifecycleMachine, LifecycleState, Step,
    Transition,
};
pub use server::{
    description_msg, event_msg, state_msg, transition_msg, LifecycleNames, LifecycleServer,
    TransitionCallback,
};
