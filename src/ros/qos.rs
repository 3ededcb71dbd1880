//! QoS presets of camrl's topics (DESIGN §6), as `ros2-client` profiles.
//!
//! `ros2-client`'s defaults differ from rclcpp's (its subscriptions are best-effort
//! depth 1, DESIGN §7 (5)), so every camrl endpoint names one of these explicitly:
//!
//! | preset | reliability | history | topics |
//! |---|---|---|---|
//! | [`SENSOR_DATA`] | best effort | keep last 5 | `humans`, `people`, `odom` |
//! | [`COMMAND`] | reliable | keep last 1 | `cmd_vel` |
//! | [`RELIABLE`] | reliable | keep last 10 | `goal_pose`, `~/markers`, `/diagnostics` |
//! | [`TF`] | reliable | keep last 100 | `/tf` (tf2's depth) |
//! | [`TF_STATIC`] | reliable, transient local | keep last 100 | `/tf_static` (latched, as tf2's static broadcaster) |
//! | [`TF_LISTENER`] | best effort | keep last 100 | the `/tf` subscription: matches reliable and best-effort broadcasters |
//! | [`CLOCK`] | best effort | keep last 1 | `/clock` (rclcpp's clock QoS) |
//! | [`SERVICES`] | reliable | keep last 10 | service requests and replies (`~/change_state`, …: rmw's services default) |
//! | [`ACTION_STATUS`] | reliable, transient local | keep last 1 | an action's `_action/status` (rcl_action's status default); its services are [`SERVICES`], its feedback [`RELIABLE`] |
//!
//! All but [`TF_STATIC`] and [`ACTION_STATUS`] are volatile. Matching rules to keep in mind: a best-effort subscription matches
//! a reliable publisher, not the other way round, so the sensor inputs are subscribed
//! best-effort to accept any publisher; `goal_pose` is reliable as RViz publishes it.

use ros2_client::qos::{History, QosProfile};

/// Best effort, keep last 5: high-rate sensor-like inputs.
pub const SENSOR_DATA: QosProfile =
    QosProfile::subscription_default().history(History::KeepLast { depth: 5 });

/// Reliable, keep last 1: velocity commands (only the newest matters).
pub const COMMAND: QosProfile = QosProfile::publisher_default();

/// Reliable, keep last 10: goals, markers, diagnostics.
pub const RELIABLE: QosProfile =
    QosProfile::publisher_default().history(History::KeepLast { depth: 10 });

/// Reliable, keep last 100: `/tf`, as tf2_ros uses.
pub const TF: QosProfile =
    QosProfile::publisher_default().history(History::KeepLast { depth: 100 });

/// Reliable, transient local, keep last 100: `/tf_static`. Static transforms are published
/// once; a transient-local subscription also gets those sent before it joined.
pub const TF_STATIC: QosProfile = TF.durability(ros2_client::qos::Durability::TransientLocal);

/// Best effort, keep last 100: the `/tf` subscription. tf2_ros broadcasts reliably, some
/// robot drivers best effort; a best-effort subscription matches both (a lost sample only
/// widens an interpolation interval).
pub const TF_LISTENER: QosProfile =
    QosProfile::subscription_default().history(History::KeepLast { depth: 100 });

/// Reliable, keep last 10: both topics of a service (rmw's `services_default`), and
/// `~/transition_event`.
pub const SERVICES: QosProfile = RELIABLE;

/// Reliable, transient local, keep last 1: an action server's goal status array
/// (`rcl_action_qos_profile_status_default`), so that a client joining late sees it.
pub const ACTION_STATUS: QosProfile = QosProfile::publisher_default()
    .durability(ros2_client::qos::Durability::TransientLocal)
    .history(History::KeepLast { depth: 1 });

/// Best effort, keep last 1: `/clock`.
pub const CLOCK: QosProfile = QosProfile::subscription_default();

#[cfg(test)]
mod tests {
    use super::*;
    use ros2_client::qos::{Durability, Reliability};

    fn depth(q: &QosProfile) -> Option<usize> {
        match q.history {
            History::KeepLast { depth } => Some(depth),
            History::KeepAll => None,
        }
    }

    #[test]
    fn presets_match_the_design_table() {
        let reliable = |q: &QosProfile| matches!(q.reliability, Reliability::Reliable { .. });
        assert!(!reliable(&SENSOR_DATA) && depth(&SENSOR_DATA) == Some(5));
        assert!(reliable(&COMMAND) && depth(&COMMAND) == Some(1));
        assert!(reliable(&RELIABLE) && depth(&RELIABLE) == Some(10));
        assert!(reliable(&SERVICES) && depth(&SERVICES) == Some(10));
        assert!(reliable(&TF) && depth(&TF) == Some(100));
        assert!(!reliable(&CLOCK) && depth(&CLOCK) == Some(1));
        assert!(!reliable(&TF_LISTENER) && depth(&TF_LISTENER) == Some(100));
        for q in [SENSOR_DATA, COMMAND, RELIABLE, TF, TF_LISTENER, CLOCK] {
            assert_eq!(q.durability, Durability::Volatile);
        }
        assert!(reliable(&TF_STATIC) && depth(&TF_STATIC) == Some(100));
        assert_eq!(TF_STATIC.durability, Durability::TransientLocal);
    }
}
