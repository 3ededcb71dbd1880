//! The DDS participant, the `ros2-client` context on it, and typed topic endpoints on
//! resolved names.
//!
//! `ros2-client` ignores `ROS_DOMAIN_ID` (DESIGN §7 (3)) and would discover peers on every
//! interface, so camrl builds the `rustdds::DomainParticipant` itself:
//!
//! 1. [`DdsConfig::from_env`] reads `ROS_DOMAIN_ID` (0–232; unset or empty: 0),
//!    `ROS_AUTOMATIC_DISCOVERY_RANGE` and the older `ROS_LOCALHOST_ONLY`.
//! 2. [`DdsConfig::context`] builds the participant — bound to 127.0.0.1 only
//!    (`with_only_networks`) unless the range is [`DiscoveryRange::Subnet`] — and the
//!    `ros2_client::Context` on it.
//! 3. [`new_node`], [`create_publisher`], [`create_subscription`], [`create_server`] and
//!    [`create_client`] take validated [`NodeIdentity`] and absolute [`TopicName`]s and the
//!    type from [`RosMessage`] (or [`RosService`]), so neither the `rt//` defect nor a mismatched type name can happen.
//!
//! **Safety default (DESIGN §8):** unlike rmw's `SYSTEM_DEFAULT`, camrl stays on loopback
//! unless `ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET` is set explicitly; `SYSTEM_DEFAULT`,
//! `LOCALHOST`, `OFF`, unset and empty all mean loopback (RustDDS has no "off": `OFF`
//! cannot be stricter than loopback, which peers in the same process or host still
//! reach). `ROS_LOCALHOST_ONLY=1` forces loopback even with `SUBNET`: the stricter
//! setting wins.

use std::net::Ipv4Addr;

use ros2_client::action::{ActionClientQosPolicies, ActionServerQosPolicies};
use ros2_client::{
    ActionClient, ActionServer, Client, Context, Node, NodeOptions, Publisher, QosProfile, Server,
    ServiceMapping, Subscription,
};
use rustdds::{DomainParticipant, DomainParticipantBuilder};

use super::msgs::{RosAction, RosMessage, RosService};
use super::names::{NameError, NodeIdentity, TopicName};
use super::qos;

/// Largest `ROS_DOMAIN_ID` ROS 2 allows (the RTPS port mapping's limit).
pub const MAX_DOMAIN_ID: u16 = 232;

/// How far DDS discovery reaches (`ROS_AUTOMATIC_DISCOVERY_RANGE`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// Loopback only: peers on this host. camrl's default.
    Localhost,
    /// Every interface: peers on the local subnet. Only when set explicitly.
    Subnet,
    /// `OFF`: no discovery beyond this host (RustDDS: the same binding as `Localhost`).
    Off,
}

/// Failures of DDS setup.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ParticipantError {
    /// `ROS_DOMAIN_ID` is not an integer in `0..=232`.
    #[error("ROS_DOMAIN_ID={value:?} is not an integer in 0..={MAX_DOMAIN_ID}")]
    InvalidDomainId {
        /// The variable's value.
        value: String,
    },
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE` has an unknown value.
    #[error(
        "ROS_AUTOMATIC_DISCOVERY_RANGE={value:?}: want SUBNET, LOCALHOST, OFF or SYSTEM_DEFAULT"
    )]
    InvalidDiscoveryRange {
        /// The variable's value.
        value: String,
    },
    /// `ROS_LOCALHOST_ONLY` is neither `0` nor `1`.
    #[error("ROS_LOCALHOST_ONLY={value:?}: want 0 or 1")]
    InvalidLocalhostOnly {
        /// The variable's value.
        value: String,
    },
    /// RustDDS or `ros2-client` refused to create an entity.
    #[error("cannot create DDS {what}: {reason}")]
    Create {
        /// What was being created (participant, context, node, topic …).
        what: String,
        /// The middleware's message.
        reason: String,
    },
    /// A node or topic name `ros2-client` cannot take.
    #[error(transparent)]
    Name(#[from] NameError),
}

pub(crate) fn create_error(what: impl Into<String>, e: impl std::fmt::Display) -> ParticipantError {
    ParticipantError::Create {
        what: what.into(),
        reason: e.to_string(),
    }
}

/// Domain and discovery range of a participant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DdsConfig {
    /// DDS domain, `0..=232` (default `0`).
    pub domain_id: u16,
    /// Discovery range (default [`DiscoveryRange::Localhost`]).
    pub discovery_range: DiscoveryRange,
}

impl DdsConfig {
    /// Loopback-only on `domain_id`: what tests use.
    pub fn loopback(domain_id: u16) -> Self {
        Self {
            domain_id,
            discovery_range: DiscoveryRange::Localhost,
        }
    }

    /// From the process environment (see the module docs).
    pub fn from_env() -> Result<Self, ParticipantError> {
        let var = |name| std::env::var(name).ok();
        Self::from_env_values(
            var("ROS_DOMAIN_ID").as_deref(),
            var("ROS_AUTOMATIC_DISCOVERY_RANGE").as_deref(),
            var("ROS_LOCALHOST_ONLY").as_deref(),
        )
    }

    /// From the values of `ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE` and
    /// `ROS_LOCALHOST_ONLY` (`None`: unset). Values are trimmed; empty means unset.
    pub fn from_env_values(
        domain_id: Option<&str>,
        discovery_range: Option<&str>,
        localhost_only: Option<&str>,
    ) -> Result<Self, ParticipantError> {
        fn set(v: Option<&str>) -> Option<&str> {
            v.map(str::trim).filter(|v| !v.is_empty())
        }
        let domain_id = match set(domain_id) {
            None => 0,
            Some(v) => v
                .parse::<u16>()
                .ok()
                .filter(|d| *d <= MAX_DOMAIN_ID)
                .ok_or_else(|| ParticipantError::InvalidDomainId {
                    value: v.to_string(),
                })?,
        };
        let range = match set(discovery_range).map(str::to_ascii_uppercase).as_deref() {
            None | Some("LOCALHOST") | Some("SYSTEM_DEFAULT") => DiscoveryRange::Localhost,
            Some("SUBNET") => DiscoveryRange::Subnet,
            Some("OFF") => DiscoveryRange::Off,
            Some(_) => {
                return Err(ParticipantError::InvalidDiscoveryRange {
                    value: discovery_range.unwrap_or_default().to_string(),
                })
            }
        };
        let localhost_only = match set(localhost_only) {
            None | Some("0") => false,
            Some("1") => true,
            Some(v) => {
                return Err(ParticipantError::InvalidLocalhostOnly {
                    value: v.to_string(),
                })
            }
        };
        let discovery_range = if localhost_only && range == DiscoveryRange::Subnet {
            DiscoveryRange::Localhost
        } else {
            range
        };
        Ok(Self {
            domain_id,
            discovery_range,
        })
    }

    /// Whether the participant binds to loopback only.
    pub fn is_loopback_only(&self) -> bool {
        self.discovery_range != DiscoveryRange::Subnet
    }

    /// The RustDDS participant: on `domain_id`, loopback only unless `Subnet`.
    pub fn participant(&self) -> Result<DomainParticipant, ParticipantError> {
        let mut builder = DomainParticipantBuilder::new(self.domain_id);
        if self.is_loopback_only() {
            builder = builder.with_only_networks([Ipv4Addr::LOCALHOST]);
        }
        builder.build().map_err(|e| create_error("participant", e))
    }

    /// A `ros2-client` context on [`DdsConfig::participant`].
    pub fn context(&self) -> Result<Context, ParticipantError> {
        log::info!(
            "DDS domain {}, discovery {:?}{}",
            self.domain_id,
            self.discovery_range,
            if self.is_loopback_only() {
                " (bound to 127.0.0.1)"
            } else {
                " (all interfaces)"
            }
        );
        Context::from_domain_participant(self.participant()?)
            .map_err(|e| create_error("context", e))
    }
}

/// A node named by `id` (namespace and name already resolved, e.g. by
/// `RosArgs::node_identity`).
pub fn new_node(
    context: &Context,
    id: &NodeIdentity,
    options: NodeOptions,
) -> Result<Node, ParticipantError> {
    context
        .new_node(id.to_ros2_client()?, options)
        .map_err(|e| create_error(format!("node {id}"), e))
}

fn topic<T: RosMessage>(
    node: &Node,
    name: &TopicName,
    qos: &QosProfile,
) -> Result<rustdds::Topic, ParticipantError> {
    node.create_topic(&name.to_ros2_client()?, T::message_type_name(), qos)
        .map_err(|e| create_error(format!("topic {name} ({})", T::type_name()), e))
}

/// A publisher of `T` on the absolute topic `name` (DDS `rt/...`) with `qos`.
pub fn create_publisher<T: RosMessage>(
    node: &mut Node,
    name: &TopicName,
    qos: &QosProfile,
) -> Result<Publisher<T>, ParticipantError> {
    let topic = topic::<T>(node, name, qos)?;
    node.create_publisher(&topic, Some(qos.clone()))
        .map_err(|e| create_error(format!("publisher {name}"), e))
}

/// A subscription to `T` on the absolute topic `name` (DDS `rt/...`) with `qos`.
pub fn create_subscription<T: RosMessage>(
    node: &mut Node,
    name: &TopicName,
    qos: &QosProfile,
) -> Result<Subscription<T>, ParticipantError> {
    let topic = topic::<T>(node, name, qos)?;
    node.create_subscription(&topic, Some(qos.clone()))
        .map_err(|e| create_error(format!("subscription {name}"), e))
}

/// A server of the service `S` on the absolute service name `name` (DDS topics
/// `rq/<name>Request` and `rr/<name>Reply`) with `qos` both ways, in the "Enhanced" service
/// mapping: rmw_fastrtps' (Jazzy's default RMW), and `ros2-client`'s own.
pub fn create_server<S: RosService>(
    node: &mut Node,
    name: &TopicName,
    qos: &QosProfile,
) -> Result<Server<S::Request, S::Response>, ParticipantError> {
    create_server_in(
        node,
        ServiceMapping::Enhanced,
        name,
        &S::service_type_name(),
        qos,
    )
}

/// [`create_server`] in any service `mapping`, for request/response types that are not
/// [`RosService`] mirrors (e.g. ros2-client's `rcl_interfaces` types).
pub fn create_server_in<Req, Resp>(
    node: &mut Node,
    mapping: ServiceMapping,
    name: &TopicName,
    type_name: &ros2_client::ServiceTypeName,
    qos: &QosProfile,
) -> Result<Server<Req, Resp>, ParticipantError>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    node.create_server::<Req, Resp>(
        mapping,
        &name.to_ros2_client()?,
        type_name,
        qos.clone(),
        qos.clone(),
    )
    .map_err(|e| {
        let t = format!("{}/srv/{}", type_name.package_name(), type_name.type_name());
        create_error(
            format!("service server {name} ({t}, {mapping:?} mapping)"),
            e,
        )
    })
}

/// Answers every request of `server` with `answer` until the task is aborted or the server
/// closes; `what` names it in the log. A request that cannot be read is logged once per 100
/// (a broken peer must not flood the log) and skipped.
pub async fn serve_requests<Req, Resp>(
    server: Server<Req, Resp>,
    what: String,
    mut answer: impl FnMut(Req) -> Resp + Send,
) where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let mut failures = 0u64;
    loop {
        match server.async_receive_request().await {
            Ok((id, request)) => {
                let response = answer(request);
                if let Err(e) = server.async_send_response(id, response).await {
                    log::warn!("{what}: cannot send the response: {e:?}");
                }
            }
            Err(ros2_client::ReadError::Closed) => return,
            Err(e) => {
                if failures.is_multiple_of(100) {
                    log::warn!("{what}: bad request ({failures} before): {e}");
                }
                failures += 1;
                tokio::time::sleep(std::time::Duration::from_millis(10)).await;
            }
        }
    }
}

/// A client of the service `S` at `name`: [`create_server`]'s counterpart.
pub fn create_client<S: RosService>(
    node: &mut Node,
    name: &TopicName,
    qos: &QosProfile,
) -> Result<Client<S::Request, S::Response>, ParticipantError> {
    node.create_client::<S::Request, S::Response>(
        ServiceMapping::Enhanced,
        &name.to_ros2_client()?,
        &S::service_type_name(),
        qos.clone(),
        qos.clone(),
    )
    .map_err(|e| create_error(format!("service client {name} ({})", S::type_name()), e))
}

/// `ros2-client`'s action server of the action `A`.
pub type ActionServerOf<A> =
    ActionServer<<A as RosAction>::Goal, <A as RosAction>::Result, <A as RosAction>::Feedback>;

/// `ros2-client`'s action client of the action `A`.
pub type ActionClientOf<A> =
    ActionClient<<A as RosAction>::Goal, <A as RosAction>::Result, <A as RosAction>::Feedback>;

/// An action server of `A` on the absolute action name `name` (services
/// `<name>/_action/{send_goal,cancel_goal,get_result}` in the "Enhanced" mapping, like
/// [`create_server`]; topics `<name>/_action/{feedback,status}`), with rcl_action's default
/// QoS: [`qos::SERVICES`] for the services, [`qos::RELIABLE`] for feedback,
/// [`qos::ACTION_STATUS`] for the status.
pub fn create_action_server<A: RosAction>(
    node: &mut Node,
    name: &TopicName,
) -> Result<ActionServerOf<A>, ParticipantError> {
    node.create_action_server::<A::Goal, A::Result, A::Feedback>(
        ServiceMapping::Enhanced,
        &name.to_ros2_client()?,
        &A::action_type_name(),
        ActionServerQosPolicies {
            goal_service: qos::SERVICES,
            result_service: qos::SERVICES,
            cancel_service: qos::SERVICES,
            feedback_publisher: qos::RELIABLE,
            status_publisher: qos::ACTION_STATUS,
        },
    )
    .map_err(|e| create_error(format!("action server {name} ({})", A::type_name()), e))
}

/// A client of the action `A` at `name`: [`create_action_server`]'s counterpart.
pub fn create_action_client<A: RosAction>(
    node: &mut Node,
    name: &TopicName,
) -> Result<ActionClientOf<A>, ParticipantError> {
    node.create_action_client::<A::Goal, A::Result, A::Feedback>(
        ServiceMapping::Enhanced,
        &name.to_ros2_client()?,
        &A::action_type_name(),
        ActionClientQosPolicies {
            goal_service: qos::SERVICES,
            result_service: qos::SERVICES,
            cancel_service: qos::SERVICES,
            feedback_subscription: qos::RELIABLE,
            status_subscription: qos::ACTION_STATUS,
        },
    )
    .map_err(|e| create_error(format!("action client {name} ({})", A::type_name()), e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(
        d: Option<&str>,
        r: Option<&str>,
        l: Option<&str>,
    ) -> Result<DdsConfig, ParticipantError> {
        DdsConfig::from_env_values(d, r, l)
    }

    #[test]
    fn unset_environment_means_domain_0_on_loopback() {
        let c = cfg(None, None, None).expect("cfg");
        assert_eq!(c, DdsConfig::loopback(0));
        assert!(c.is_loopback_only());
        assert_eq!(
            cfg(Some(""), Some(" "), Some("")).expect("cfg"),
            DdsConfig::loopback(0)
        );
    }

    #[test]
    fn domain_ids_are_validated() {
        assert_eq!(cfg(Some("42"), None, None).expect("cfg").domain_id, 42);
        assert_eq!(cfg(Some(" 232 "), None, None).expect("cfg").domain_id, 232);
        for bad in ["233", "-1", "x", "1.5", "70000"] {
            assert!(
                matches!(
                    cfg(Some(bad), None, None),
                    Err(ParticipantError::InvalidDomainId { .. })
                ),
                "{bad}"
            );
        }
    }

    #[test]
    fn only_an_explicit_subnet_leaves_loopback() {
        let range = |r| cfg(None, Some(r), None).expect("cfg").discovery_range;
        assert_eq!(range("SUBNET"), DiscoveryRange::Subnet);
        assert_eq!(range("subnet"), DiscoveryRange::Subnet);
        assert_eq!(range("LOCALHOST"), DiscoveryRange::Localhost);
        assert_eq!(range("SYSTEM_DEFAULT"), DiscoveryRange::Localhost);
        assert_eq!(range("OFF"), DiscoveryRange::Off);
        assert!(cfg(None, Some("OFF"), None)
            .expect("cfg")
            .is_loopback_only());
        assert!(!cfg(None, Some("SUBNET"), None)
            .expect("cfg")
            .is_loopback_only());
        assert!(matches!(
            cfg(None, Some("LAN"), None),
            Err(ParticipantError::InvalidDiscoveryRange { .. })
        ));
    }

    #[test]
    fn localhost_only_wins_over_subnet() {
        let c = cfg(None, Some("SUBNET"), Some("1")).expect("cfg");
        assert_eq!(c.discovery_range, DiscoveryRange::Localhost);
        let c = cfg(None, Some("SUBNET"), Some("0")).expect("cfg");
        assert_eq!(c.discovery_range, DiscoveryRange::Subnet);
        assert_eq!(
            cfg(None, None, Some("1")).expect("cfg").discovery_range,
            DiscoveryRange::Localhost
        );
        assert!(matches!(
            cfg(None, None, Some("yes")),
            Err(ParticipantError::InvalidLocalhostOnly { .. })
        ));
    }
}
