//! [`SimTopics`]: the topics `camrl_crowd_sim` publishes and subscribes, resolved — the one
//! list that the node's endpoints and every recording of its traffic (a live run's bag, or
//! [`super::record_episode`]'s in-process episode) name their topics from.

use crate::ros::{NameError, NameResolver, NodeIdentity, TopicName, CLOCK_TOPIC};

use super::node::NODE_NAME;

/// The resolved topics of the node.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SimTopics {
    /// `humans` (`camrl_msgs/TrackedHumanArray`, best effort).
    pub humans: TopicName,
    /// `odom` (`nav_msgs/Odometry`, best effort).
    pub odom: TopicName,
    /// `goal_pose` (`geometry_msgs/PoseStamped`, reliable).
    pub goal: TopicName,
    /// `cmd_vel` (`geometry_msgs/Twist` or `TwistStamped`, reliable), subscribed.
    pub cmd_vel: TopicName,
    /// `/tf` (`tf2_msgs/TFMessage`, reliable).
    pub tf: TopicName,
    /// `/clock` (`rosgraph_msgs/Clock`, best effort).
    pub clock: TopicName,
    /// `~/episode` (`std_msgs/String`, reliable).
    pub episode: TopicName,
}

impl SimTopics {
    /// The node's topic names, resolved and remapped by `names`.
    pub fn resolve(names: &NameResolver) -> Result<Self, NameError> {
        Ok(SimTopics {
            humans: names.resolve("humans")?,
            odom: names.resolve("odom")?,
            goal: names.resolve("goal_pose")?,
            cmd_vel: names.resolve("cmd_vel")?,
            tf: names.resolve("/tf")?,
            clock: names.resolve(CLOCK_TOPIC)?,
            episode: names.resolve("~/episode")?,
        })
    }
}

impl Default for SimTopics {
    /// The names of a node with the default name in the root namespace, no remapping
    /// (`/humans`, `/odom`, `/goal_pose`, `/cmd_vel`, `/tf`, `/clock`,
    /// `/camrl_crowd_sim/episode`).
    fn default() -> Self {
        // INVARIANT: the default node name and these relative names are valid ROS names.
        let node = NodeIdentity::new("/", NODE_NAME).expect("valid default node name");
        SimTopics::resolve(&NameResolver::new(node, Vec::new())).expect("valid topic names")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_topics_are_the_root_namespace_names() {
        let t = SimTopics::default();
        let names = [
            &t.humans, &t.odom, &t.goal, &t.cmd_vel, &t.tf, &t.clock, &t.episode,
        ];
        let names: Vec<&str> = names.iter().map(|n| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "/humans",
                "/odom",
                "/goal_pose",
                "/cmd_vel",
                "/tf",
                "/clock",
                "/camrl_crowd_sim/episode"
            ]
        );
    }
}
