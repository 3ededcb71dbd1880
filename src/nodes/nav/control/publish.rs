//! The control thread's publishers and how it publishes: `cmd_vel` (`Twist` or
//! `TwistStamped`) with the check that someone listens, and the RViz markers.
//!
//! Apart from the loop because publishing never fails the decision: an error is logged
//! (throttled) and the thread goes on.

use std::sync::Arc;

use ros2_client::{Node, Publisher};

use super::super::outputs::{
    markers_msg, twist_from_command, twist_stamped_from_command, MarkerScene,
};
use super::{ActionLink, Control};
use crate::nav::{Command, NavTime, TickOutput};
use crate::ros::msgs::diagnostic_msgs::DiagnosticArray;
use crate::ros::msgs::geometry_msgs::{Twist, TwistStamped};
use crate::ros::msgs::visualization_msgs::MarkerArray;
use crate::ros::time_from_secs;

/// `cmd_vel` as `Twist` or `TwistStamped`.
pub(in crate::nodes::nav) enum CmdVelPublisher {
    /// `geometry_msgs/Twist`.
    Twist(Publisher<Twist>),
    /// `geometry_msgs/TwistStamped`.
    Stamped(Publisher<TwistStamped>),
}

/// The control thread's publishers, and the node that made them (their matched-subscriber
/// counts are the node's).
pub(in crate::nodes::nav) struct Outputs {
    pub node: Arc<Node>,
    pub cmd_vel: CmdVelPublisher,
    /// The resolved `cmd_vel` topic, for the log.
    pub cmd_vel_topic: String,
    pub markers: Publisher<MarkerArray>,
    pub diagnostics: Publisher<DiagnosticArray>,
    /// The `navigate_to_pose` server task (`None`: `navigate_to_pose: false`).
    pub action: Option<ActionLink>,
}

impl Control {
    /// How many subscriptions `cmd_vel` is matched with now.
    pub(super) fn cmd_vel_subscribers(&self) -> usize {
        let node = &self.outputs.node;
        match &self.outputs.cmd_vel {
            CmdVelPublisher::Twist(p) => p.get_subscription_count(node),
            CmdVelPublisher::Stamped(p) => p.get_subscription_count(node),
        }
    }

    /// Warns (every [`LOG_PERIOD`] at most) while commands go to a `cmd_vel` no subscriber is
    /// matched with: a wrong remapping, namespace, type (`enable_stamped_cmd_vel`) or QoS
    /// means the base never hears them.
    pub(super) fn check_cmd_vel_matched(&mut self) {
        let matched = self.cmd_vel_subscribers();
        self.cmd_vel_matched = Some(matched);
        if matched == 0 {
            if let Some(n) = self.throttle.allow("cmd_vel_unmatched") {
                log::warn!(
                    "camrl_nav: cmd_vel {} ({}) has no matched subscriber: no base receives the commands (check remapping, namespace, message type and QoS: reliable); {n} similar suppressed",
                    self.outputs.cmd_vel_topic,
                    match self.outputs.cmd_vel {
                        CmdVelPublisher::Twist(_) => "geometry_msgs/Twist",
                        CmdVelPublisher::Stamped(_) => "geometry_msgs/TwistStamped",
                    }
                );
            }
        }
    }

    pub(super) fn publish_cmd(&mut self, c: &Command) {
        let result = match &self.outputs.cmd_vel {
            CmdVelPublisher::Twist(p) => {
                p.publish(twist_from_command(c)).map_err(|e| e.to_string())
            }
            CmdVelPublisher::Stamped(p) => p
                .publish(twist_stamped_from_command(c, &self.config.base_frame))
                .map_err(|e| e.to_string()),
        };
        if let Err(e) = result {
            if let Some(n) = self.throttle.allow("publish_cmd_vel") {
                log::error!("camrl_nav: cannot publish cmd_vel: {e} ({n} similar suppressed)");
            }
        }
    }

    pub(super) fn publish_markers(&mut self, out: &TickOutput, now: NavTime) {
        let scene = MarkerScene {
            frame_id: &self.config.odom_frame,
            stamp: time_from_secs(now.stamp),
            robot: self
                .odom
                .map(|o| (o.position_odom(), self.config.nav.robot_radius)),
            humans: &self.humans,
            human_radius: self.config.nav.human_radius,
            attention: &out.attention,
            velocity_odom: out.velocity_odom,
            goal: self
                .nav
                .goal()
                .map(|g| (g.position_odom(), self.config.nav.goal_tolerance)),
        };
        if let Err(e) = self.outputs.markers.publish(markers_msg(&scene)) {
            if let Some(n) = self.throttle.allow("publish_markers") {
                log::warn!("camrl_nav: cannot publish markers: {e} ({n} similar suppressed)");
            }
        }
    }
}
