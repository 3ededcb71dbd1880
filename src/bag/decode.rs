//! [`BagMessage`]: a decoded message of any type camrl mirrors, chosen by the channel's
//! schema name (`pkg/msg/Type`), so a reader needs no type parameter per topic.

use crate::ros::msgs::camrl_msgs::TrackedHumanArray;
use crate::ros::msgs::diagnostic_msgs::DiagnosticArray;
use crate::ros::msgs::geometry_msgs::{PoseStamped, Twist, TwistStamped};
use crate::ros::msgs::nav_msgs::Odometry;
use crate::ros::msgs::people_msgs::People;
use crate::ros::msgs::rosgraph_msgs::Clock;
use crate::ros::msgs::tf2_msgs::TFMessage;
use crate::ros::msgs::visualization_msgs::MarkerArray;
use crate::ros::{from_cdr, MsgError, RosMessage};

/// A decoded bag message, one variant per top-level type camrl reads or writes.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum BagMessage {
    /// `camrl_msgs/msg/TrackedHumanArray` (`humans`).
    TrackedHumans(TrackedHumanArray),
    /// `people_msgs/msg/People` (`people`).
    People(People),
    /// `nav_msgs/msg/Odometry` (`odom`), boxed: its two covariances make it ten times larger
    /// than the other variants.
    Odometry(Box<Odometry>),
    /// `geometry_msgs/msg/PoseStamped` (`goal_pose`).
    PoseStamped(PoseStamped),
    /// `geometry_msgs/msg/Twist` (`cmd_vel`).
    Twist(Twist),
    /// `geometry_msgs/msg/TwistStamped` (`cmd_vel` when stamped).
    TwistStamped(TwistStamped),
    /// `rosgraph_msgs/msg/Clock` (`/clock`).
    Clock(Clock),
    /// `tf2_msgs/msg/TFMessage` (`/tf`).
    Tf(TFMessage),
    /// `visualization_msgs/msg/MarkerArray` (`~/markers`).
    Markers(MarkerArray),
    /// `diagnostic_msgs/msg/DiagnosticArray` (`/diagnostics`).
    Diagnostics(DiagnosticArray),
}

/// The ROS type names [`BagMessage::decode`] knows.
pub fn known_types() -> [String; 10] {
    [
        TrackedHumanArray::type_name(),
        People::type_name(),
        Odometry::type_name(),
        PoseStamped::type_name(),
        Twist::type_name(),
        TwistStamped::type_name(),
        Clock::type_name(),
        TFMessage::type_name(),
        MarkerArray::type_name(),
        DiagnosticArray::type_name(),
    ]
}

fn try_as<T: RosMessage>(
    type_name: &str,
    data: &[u8],
    wrap: fn(T) -> BagMessage,
) -> Option<Result<BagMessage, MsgError>> {
    (type_name == T::type_name()).then(|| from_cdr::<T>(data).map(wrap))
}

impl BagMessage {
    /// Decodes CDR `data` (encapsulation header included) as `type_name`; `None` when camrl
    /// has no mirror of that type.
    pub fn decode(type_name: &str, data: &[u8]) -> Option<Result<BagMessage, MsgError>> {
        try_as(type_name, data, BagMessage::TrackedHumans)
            .or_else(|| try_as(type_name, data, BagMessage::People))
            .or_else(|| try_as(type_name, data, |o| BagMessage::Odometry(Box::new(o))))
            .or_else(|| try_as(type_name, data, BagMessage::PoseStamped))
            .or_else(|| try_as(type_name, data, BagMessage::Twist))
            .or_else(|| try_as(type_name, data, BagMessage::TwistStamped))
            .or_else(|| try_as(type_name, data, BagMessage::Clock))
            .or_else(|| try_as(type_name, data, BagMessage::Tf))
            .or_else(|| try_as(type_name, data, BagMessage::Markers))
            .or_else(|| try_as(type_name, data, BagMessage::Diagnostics))
    }

    /// The ROS type name of the variant.
    pub fn type_name(&self) -> String {
        match self {
            BagMessage::TrackedHumans(_) => TrackedHumanArray::type_name(),
            BagMessage::People(_) => People::type_name(),
            BagMessage::Odometry(_) => Odometry::type_name(),
            BagMessage::PoseStamped(_) => PoseStamped::type_name(),
            BagMessage::Twist(_) => Twist::type_name(),
            BagMessage::TwistStamped(_) => TwistStamped::type_name(),
            BagMessage::Clock(_) => Clock::type_name(),
            BagMessage::Tf(_) => TFMessage::type_name(),
            BagMessage::Markers(_) => MarkerArray::type_name(),
            BagMessage::Diagnostics(_) => DiagnosticArray::type_name(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::to_cdr;

    #[test]
    fn decodes_by_type_name_and_round_trips() {
        for name in known_types() {
            assert!(name.contains("/msg/"), "{name}");
        }
        let twist = Twist::default();
        let bytes = to_cdr(&twist).unwrap();
        let msg = BagMessage::decode("geometry_msgs/msg/Twist", &bytes)
            .unwrap()
            .unwrap();
        assert_eq!(msg, BagMessage::Twist(twist));
        assert_eq!(msg.type_name(), "geometry_msgs/msg/Twist");
        assert!(BagMessage::decode("sensor_msgs/msg/LaserScan", &bytes).is_none());
        // Truncated CDR: an error, not a panic.
        let odom = to_cdr(&Odometry::default()).unwrap();
        let cut = &odom[..odom.len() / 2];
        assert!(BagMessage::decode("nav_msgs/msg/Odometry", cut)
            .unwrap()
            .is_err());
    }
}
