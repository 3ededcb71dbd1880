//! `ros2 param set` on `camrl_nav`: the parameter-set action that re-validates the whole
//! configuration with the new value and hands it to the control thread (STYLE §6).
//!
//! Its own file because it is the only path by which configuration changes after start, and
//! its rule (all or nothing, static parameters refused) is tested here without DDS.

use std::sync::mpsc::SyncSender;
use std::sync::{Mutex, PoisonError};

use super::control::Event;
use super::params::NavNodeConfig;
use crate::ros::{ParamSet, ParamValidator, ParamValue};

/// The `ros2 param set` action: the whole configuration is re-validated with the new value
/// and then swapped in at once (STYLE §6), or the change is refused.
pub(super) fn parameter_action(params: ParamSet, tx: SyncSender<Event>) -> ParamValidator {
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

#[cfg(test)]
mod tests {
    use super::*;
    use ros2_client::ParameterValue as P;
    use std::sync::mpsc::sync_channel;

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
}
