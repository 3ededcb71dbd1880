//! `/diagnostics` of the control thread: the counters it keeps, and the one status it
//! reports every `diagnostics_period` and at once when the state changes.
//!
//! Apart from the loop because the report is a read-only view of the thread's state: what
//! is counted is decided elsewhere (`apply.rs`, `mod.rs`), how it is shown here.

use std::sync::atomic::Ordering;

use super::super::outputs::{age_value, diagnostic_level, diagnostics_msg, DiagnosticsReport};
use super::{slot, Control};
use crate::nav::{InputKind, NavTime, TickOutput, TrackDrops};
use crate::ros::msgs::diagnostic_msgs::KeyValue;
use crate::ros::time_from_secs;

/// Counters reported in `/diagnostics`.
#[derive(Debug, Default)]
pub(super) struct Counters {
    pub(super) decisions: u64,
    pub(super) commands: u64,
    pub(super) stops: u64,
    pub(super) rejected: u64,
    /// Transforms `TfBuffer::insert` refused.
    pub(super) rejected_transforms: u64,
    /// Tracks dropped from humans messages since start, by reason.
    pub(super) dropped_tracks: TrackDrops,
}

/// Identity strings of the diagnostics status.
pub(in crate::nodes::nav) struct Identity {
    /// `<node name>: navigation`.
    pub status_name: String,
    /// The node's fully qualified name.
    pub fqn: String,
}

impl Control {
    pub(super) fn maybe_report(&mut self, out: &TickOutput, now: NavTime, latency_ms: Option<f64>) {
        let state = (
            diagnostic_level(out.reason.as_ref()).0,
            out.reason.as_ref().map_or("none", |r| r.label()),
            self.commands_enabled,
        );
        let due = match self.last_report {
            None => true,
            Some(at) => now.steady - at >= self.config.diagnostics_period,
        };
        if !due && self.last_state == Some(state) {
            return;
        }
        self.last_report = Some(now.steady);
        self.last_state = Some(state);
        let rejection = [InputKind::Odom, InputKind::Humans, InputKind::Goal]
            .into_iter()
            .find_map(|k| self.rejections[slot(k)].as_deref().map(|r| (k, r)));
        let values = self.report_values(out, now, latency_ms);
        let report = DiagnosticsReport {
            name: &self.identity.status_name,
            hardware_id: &self.identity.fqn,
            stamp: time_from_secs(now.stamp),
            reason: out.reason.as_ref(),
            rejection,
            values,
            commands_enabled: self.commands_enabled,
        };
        let msg = diagnostics_msg(&report);
        self.planning_ms_max = 0.0;
        if let Err(e) = self.outputs.diagnostics.publish(msg) {
            if let Some(n) = self.throttle.allow("publish_diagnostics") {
                log::warn!("camrl_nav: cannot publish diagnostics: {e} ({n} similar suppressed)");
            }
        }
    }

    fn report_values(
        &self,
        out: &TickOutput,
        now: NavTime,
        latency_ms: Option<f64>,
    ) -> Vec<KeyValue> {
        let ages = self.nav.input_ages(now);
        let stopped = out.reason.is_some();
        fn kv(key: &str, value: impl Into<String>) -> KeyValue {
            KeyValue::new(key, value)
        }
        vec![
            kv(
                "state",
                match (self.commands_enabled, stopped) {
                    (false, _) => "inactive",
                    (true, true) => "stopped",
                    (true, false) => "commanding",
                },
            ),
            kv("commands_enabled", self.commands_enabled.to_string()),
            kv("reason", out.reason.as_ref().map_or("none", |r| r.label())),
            age_value("odom_age_s", ages.odom),
            age_value("humans_age_s", ages.humans),
            age_value("goal_age_s", ages.goal),
            kv("planning_ms", format!("{:.3}", out.planning_ms)),
            kv("planning_ms_max", format!("{:.3}", self.planning_ms_max)),
            kv(
                "humans_to_cmd_ms",
                latency_ms.map_or_else(|| "none".to_string(), |l| format!("{l:.3}")),
            ),
            kv("humans", self.humans.len().to_string()),
            kv("attended", out.attention.len().to_string()),
            kv("decisions", self.counters.decisions.to_string()),
            kv("commands", self.counters.commands.to_string()),
            kv("stops", self.counters.stops.to_string()),
            kv("rejected_messages", self.counters.rejected.to_string()),
            kv(
                "rejected_transforms",
                self.counters.rejected_transforms.to_string(),
            ),
            kv(
                "dropped_tracks_invalid",
                self.counters.dropped_tracks.invalid.to_string(),
            ),
            kv(
                "dropped_tracks_low_confidence",
                self.counters.dropped_tracks.low_confidence.to_string(),
            ),
            kv(
                "dropped_tracks_occluded",
                self.counters.dropped_tracks.occluded.to_string(),
            ),
            kv(
                "received_messages",
                self.counts.received.load(Ordering::Relaxed).to_string(),
            ),
            kv(
                "dropped_messages",
                self.counts.dropped.load(Ordering::Relaxed).to_string(),
            ),
            kv(
                "cmd_vel_subscribers",
                self.cmd_vel_matched
                    .map_or_else(|| "none".to_string(), |n| n.to_string()),
            ),
            kv("policy", self.nav.policy_name()),
            kv("tick_on_input", self.config.tick_on_input.to_string()),
            kv("use_sim_time", self.config.use_sim_time.to_string()),
            kv("ros_time", format!("{:.3}", now.stamp)),
        ]
    }
}
