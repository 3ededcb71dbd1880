//! Layer `ros`: the ROS 2 (Jazzy) plumbing of the camrl nodes, on `ros2-client` 0.12.1 /
//! RustDDS 0.15.1, kept thin and testable without DDS.
//!
//! Generic ROS only: message mirrors ([`msgs`]), ROS names and remapping, the `--ros-args`
//! subset, parameter tables, values and ROS parameter files (`params/`), the DDS participant
//! (domain id, loopback by default), QoS presets ([`qos`]), ROS time ([`RosClock`],
//! [`time_from_secs`]), a TF2 buffer ([`tf`]: stamped transforms, interpolated chained
//! lookups), the managed-node state machine and its services ([`lifecycle`]) and the
//! start-up both node binaries share ([`startup`]). Does not own
//! any application: the `camrl_nav` and `camrl_crowd_sim` nodes, their parameter tables and
//! their message conversions live in [`crate::nodes`]; navigation logic in `nav`, the
//! simulator in `sim`.
//! It works around the `ros2-client` defects of DESIGN §7: names are resolved here
//! (no `rt//`), `/clock` is read as `rosgraph_msgs/Clock`, `ROS_DOMAIN_ID` is honoured,
//! and `--ros-args` and YAML parameters are parsed here.
//!
//! How a node starts with this layer:
//! 1. [`RosArgs::parse`] splits argv into the program's own arguments and the ROS ones.
//! 2. [`RosArgs::node_identity`] applies `__ns` / `__node`; [`RosArgs::name_resolver`]
//!    resolves and remaps every topic name to an absolute [`TopicName`].
//! 3. [`ParamSet::load`] merges the node's [`ParamSpec`] table defaults < `--params-file`
//!    < `-p`, checked; the node turns it into its validated `*Config`.
//! 4. [`DdsConfig::from_env`] → [`DdsConfig::context`] → [`new_node`] (with
//!    [`ParamSet::declare_on`]); then [`create_publisher`] / [`create_subscription`] per
//!    topic with a [`qos`] preset, the message type coming from [`RosMessage`].
//! 5. With `use_sim_time`, [`create_clock_subscription`] + [`follow_clock`] drive the
//!    [`RosClock`].
//!
//! ```
//! use camrl::ros::{RosArgs, TopicName};
//!
//! let args = RosArgs::parse(["camrl_nav", "--ros-args", "-r", "__ns:=/robot1"]).unwrap();
//! let node = args.node_identity("/", "camrl_nav").unwrap();
//! let names = args.name_resolver(node);
//! let cmd_vel: TopicName = names.resolve("cmd_vel").unwrap();
//! assert_eq!(cmd_vel.dds_name(), "rt/robot1/cmd_vel");
//! assert_eq!(names.resolve("~/markers").unwrap().as_str(), "/robot1/camrl_nav/markers");
//! ```

mod clock;
pub mod lifecycle;
pub mod msgs;
mod names;
mod params;
mod participant;
pub mod qos;
mod ros_args;
pub mod rosout;
pub mod startup;
pub mod tf;

pub use clock::{
    create_clock_publisher, create_clock_subscription, follow_clock, secs_from_time,
    time_from_secs, ClockUpdate, RosClock, CLOCK_TOPIC,
};
pub use msgs::{from_cdr, to_cdr, MsgError, RosAction, RosMessage, RosService};
pub use names::{
    expand_topic_name, validate_full_topic_name, validate_namespace, validate_node_name,
    validate_topic_name, NameError, NameKind, NameResolver, NodeIdentity, RemapRule, TopicName,
};
pub use params::{
    describe_params, descriptor, markdown_table, params_yaml, type_code, validate_specs,
    ApplyParams, DefaultValue, ParamError, ParamKind, ParamServices, ParamSet, ParamSource,
    ParamSpec, ParamState, ParamValidator, ParamValue, USE_SIM_TIME,
};
pub use participant::{
    create_action_client, create_action_server, create_client, create_publisher, create_server,
    create_server_in, create_subscription, new_node, serve_requests, ActionClientOf,
    ActionServerOf, DdsConfig, DiscoveryRange, ParticipantError, MAX_DOMAIN_ID,
};
pub use ros_args::{NameOverride, NamePart, RosArgs, RosArgsError};
pub use tf::{Isometry, TfBuffer, TfError};

/// Any failure of this layer, for node code that propagates with `?`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RosError {
    /// An invalid name or remapping rule.
    #[error(transparent)]
    Name(#[from] NameError),
    /// Bad `--ros-args`.
    #[error(transparent)]
    Args(#[from] RosArgsError),
    /// A parameter problem.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// DDS set-up failed.
    #[error(transparent)]
    Participant(#[from] ParticipantError),
    /// CDR encoding or decoding failed.
    #[error(transparent)]
    Msg(#[from] MsgError),
}
