//! `ros2 param set` on `camrl_nav`: what the node does with a changed parameter set — the
//! whole configuration re-validated with it and handed to the control thread at once
//! (STYLE §6), or the change refused.
//!
//! Its own file because it is the only path by which configuration changes after start. The
//! per-parameter rules (name, type, range, static parameters refused) are the parameter
//! table's, checked by `ros::ParamState` before this hook sees the set.

use std::sync::mpsc::SyncSender;

use super::control::Event;
use super::params::NavNodeConfig;
use crate::ros::{ApplyParams, ParamSet};

/// The node's `apply` hook for its parameter services: `next` becomes a whole new
/// configuration for the control thread, or the change is refused with the reason.
pub(super) fn apply_params(tx: SyncSender<Event>) -> ApplyParams {
    Box::new(move |next: &ParamSet| {
        let config = NavNodeConfig::try_from(next).map_err(|e| e.to_string())?;
        tx.try_send(Event::Config(Box::new(config)))
            .map_err(|e| format!("control thread busy: {e}"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::{ParamState, ParamValue};
    use ros2_client::parameters::raw;
    use ros2_client::ParameterValue as P;
    use std::sync::mpsc::sync_channel;

    fn set(name: &str, value: P) -> raw::Parameter {
        raw::Parameter {
            name: name.into(),
            value: value.into(),
        }
    }

    #[test]
    fn parameter_updates_revalidate_the_whole_config_and_refuse_static_changes() {
        let params = super::super::params::params_with(&[]).expect("params");
        let (tx, rx) = sync_channel(1);
        let mut state = ParamState::new(params, apply_params(tx));
        // A dynamic change goes to the control thread as a whole new config.
        let (results, _) = state.set(&[set("max_speed", P::Double(0.5))]);
        assert!(results[0].successful, "{}", results[0].reason);
        match rx.try_recv() {
            Ok(Event::Config(cfg)) => assert_eq!(cfg.nav.max_speed, 0.5),
            other => panic!("want a Config event, got {other:?}"),
        }
        assert_eq!(
            state.params().get("max_speed"),
            Some(&ParamValue::Double(0.5))
        );
        // Static, out of range, wrong type, unknown: refused, nothing sent.
        for (name, value) in [
            ("control_period", P::Double(0.1)),
            ("max_speed", P::Double(50.0)),
            ("max_speed", P::String("fast".into())),
            ("no_such_parameter", P::Double(1.0)),
        ] {
            let (results, changed) = state.set(&[set(name, value)]);
            assert!(!results[0].successful && changed.is_empty(), "{name}");
        }
        assert!(rx.try_recv().is_err());
        // A control thread that cannot take it: refused, the old value stays.
        let (results, _) = state.set(&[set("max_speed", P::Double(0.7))]);
        assert!(results[0].successful);
        let (results, _) = state.set(&[set("max_speed", P::Double(0.9))]);
        assert!(!results[0].successful, "the queue holds one");
        assert!(results[0].reason.contains("busy"), "{}", results[0].reason);
        assert_eq!(
            state.params().get("max_speed"),
            Some(&ParamValue::Double(0.7))
        );
    }
}
