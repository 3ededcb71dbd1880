//! `camrl_nav` as a managed node: what each lifecycle transition does to its output.
//!
//! The node is built whole at start (parameters validated, model loaded, topics created) so
//! that a bad configuration still fails at once with exit status 2; the lifecycle only gates
//! whether `cmd_vel` is published ([`Gate`]). The control thread, the watchdog and the final
//! zero on SIGINT/SIGTERM are the same in every state.
//!
//! | callback (transition state) | effect |
//! |---|---|
//! | `configuring`, `cleaningup` | none (success) |
//! | `activating` | commands published from the next decision on |
//! | `deactivating` | one zero `cmd_vel`, then no commands |
//! | `shuttingdown` (from any state), `errorprocessing` | one zero, then no commands |
//!
//! A callback hands its [`Gate`] to the control thread without blocking; if the queue is
//! full the callback fails (the machine returns to where it was: a deactivation that could
//! not be delivered leaves the node active, as it is), and if the thread is gone it is an
//! error (→ `errorprocessing` → `finalized`).

use std::sync::mpsc::{SyncSender, TrySendError};

use super::control::Event;
use crate::ros::lifecycle::{CallbackResult, LifecycleState, TransitionCallback};

/// What the control thread is told at a lifecycle transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Gate {
    /// Publish commands from now on (`active`), or none.
    pub commands: bool,
    /// Publish one zero `cmd_vel` now.
    pub zero: bool,
}

/// The gate for the callback in the transition state `state`; `None`: nothing changes.
pub fn gate_for(state: LifecycleState) -> Option<Gate> {
    match state {
        LifecycleState::Activating => Some(Gate {
            commands: true,
            zero: false,
        }),
        LifecycleState::Deactivating
        | LifecycleState::ShuttingDown
        | LifecycleState::ErrorProcessing => Some(Gate {
            commands: false,
            zero: true,
        }),
        _ => None,
    }
}

/// The node's [`TransitionCallback`]: sends [`gate_for`]'s gate to the control thread.
pub(super) fn transition_callback(tx: SyncSender<Event>) -> TransitionCallback {
    Box::new(move |state| {
        let Some(gate) = gate_for(state) else {
            return CallbackResult::Success;
        };
        match tx.try_send(Event::Lifecycle(gate)) {
            Ok(()) => CallbackResult::Success,
            Err(TrySendError::Full(_)) => {
                log::warn!(
                    "camrl_nav: lifecycle {}: control thread busy",
                    state.label()
                );
                CallbackResult::Failure
            }
            Err(TrySendError::Disconnected(_)) => {
                log::error!(
                    "camrl_nav: lifecycle {}: control thread gone",
                    state.label()
                );
                CallbackResult::Error
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::lifecycle::{LifecycleMachine, Transition};
    use std::sync::mpsc::sync_channel;

    fn gates(rx: &std::sync::mpsc::Receiver<Event>) -> Vec<Gate> {
        rx.try_iter()
            .filter_map(|e| match e {
                Event::Lifecycle(g) => Some(g),
                _ => None,
            })
            .collect()
    }

    const ON: Gate = Gate {
        commands: true,
        zero: false,
    };
    const OFF_ZERO: Gate = Gate {
        commands: false,
        zero: true,
    };

    #[test]
    fn up_and_down_the_machine_the_control_thread_gets_on_then_one_zero() {
        let (tx, rx) = sync_channel(8);
        let mut callback = transition_callback(tx);
        let mut m = LifecycleMachine::new();
        let mut run = |m: &mut LifecycleMachine, t: Transition| m.change(t, &mut callback);
        assert!(run(&mut m, Transition::Configure).success);
        assert_eq!(gates(&rx), [], "configure changes nothing");
        assert!(run(&mut m, Transition::Activate).success);
        assert_eq!(gates(&rx), [ON]);
        assert!(run(&mut m, Transition::Deactivate).success);
        assert_eq!(gates(&rx), [OFF_ZERO]);
        assert!(run(&mut m, Transition::Cleanup).success);
        assert_eq!(gates(&rx), []);
        assert!(run(&mut m, Transition::UnconfiguredShutdown).success);
        assert_eq!(
            gates(&rx),
            [OFF_ZERO],
            "shutdown from unconfigured ends with a zero"
        );
        assert_eq!(m.state(), LifecycleState::Finalized);
    }

    #[test]
    fn shutdown_from_every_state_sends_a_zero() {
        for (start, t) in [
            (LifecycleMachine::active(), Transition::ActiveShutdown),
            (LifecycleMachine::new(), Transition::UnconfiguredShutdown),
        ] {
            let (tx, rx) = sync_channel(8);
            let mut callback = transition_callback(tx);
            let mut m = start;
            assert!(m.change(t, &mut callback).success);
            assert_eq!(gates(&rx), [OFF_ZERO], "{t}");
        }
        assert_eq!(gate_for(LifecycleState::Configuring), None);
        assert_eq!(gate_for(LifecycleState::CleaningUp), None);
        assert_eq!(gate_for(LifecycleState::ErrorProcessing), Some(OFF_ZERO));
    }

    #[test]
    fn a_full_queue_fails_the_transition_and_a_gone_thread_finalizes() {
        let (tx, rx) = sync_channel(1);
        tx.try_send(Event::Shutdown).expect("fill");
        let mut callback = transition_callback(tx);
        let mut m = LifecycleMachine::active();
        let out = m.change(Transition::Deactivate, &mut callback);
        assert!(!out.success);
        assert_eq!(m.state(), LifecycleState::Active, "on_deactivate_failure");
        drop(rx);
        let out = m.change(Transition::Deactivate, &mut callback);
        assert!(!out.success);
        assert_eq!(
            m.state(),
            LifecycleState::Finalized,
            "error, then on_error error"
        );
    }
}
