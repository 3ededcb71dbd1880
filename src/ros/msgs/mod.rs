//! Serde mirrors of the ROS 2 (Jazzy) messages camrl sends and receives, one module per
//! ROS package, each type tagged with its ROS type name and `.msg` definition.
//!
//! CDR carries no field names, so every struct lists its fields in the exact order of the
//! Jazzy `.msg` file (fixed arrays such as `float64[36]` go through `serde-big-array`).
//! Owns: the structs, the [`RosMessage`] trait (type name, full definition, RIHS01 hash),
//! and the CDR codec used outside DDS ([`to_cdr`], [`from_cdr`]: bags, tests). Does not
//! own: conversions to `nav` or `sim` types (`nodes/nav/inputs.rs`, `nodes/nav/outputs.rs`,
//! `nodes/crowd_sim/messages.rs`) or any DDS entity.
//!
//! How a definition is found:
//! 1. `camrl_msgs` texts are `include_str!`-ed from `msg/msg/*.msg` (their one source);
//!    the standard types' own texts are generated into `definitions.rs` by
//!    `scripts/gen_cdr_vectors.py` from rosbags' Jazzy type store.
//! 2. [`RosMessage::definition`] composes the rosbag2 MCAP schema text: the type's own
//!    text, then each dependency (depth-first, first appearance, once) after a line of
//!    80 `=` and `MSG: pkg/Type`.
//! 3. Tests (`vectors.rs`) check every mirror against rosbags: decode its CDR bytes,
//!    compare every field, re-encode byte-exactly, and compare definition and hash.
//!
//! Service types ([`RosService`]: `lifecycle_msgs/srv/*`) are a request and a response
//! mirror under one `pkg/srv/Name`; rosbags has no services, so their `.srv` text is kept
//! beside them and their CDR is checked as that of their (vector-checked) fields. Action
//! types ([`RosAction`]: `nav2_msgs/action/NavigateToPose`) are kept the same way: goal,
//! result and feedback mirrors under one `pkg/action/Name`.
//!
//! The package modules are public so that paths read like ROS:
//! `msgs::geometry_msgs::Twist`.

pub mod builtin_interfaces;
pub mod camrl_msgs;
mod definitions;
pub mod diagnostic_msgs;
pub mod geometry_msgs;
pub mod lifecycle_msgs;
pub mod nav2_msgs;
pub mod nav_msgs;
pub mod people_msgs;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod tf2_msgs;
#[cfg(test)]
mod vectors;
pub mod visualization_msgs;

use std::collections::HashSet;

use ros2_client::MessageTypeName;
use rustdds::serialization::{
    deserialize_from_cdr_with_rep_id, to_writer_with_rep_id, RepresentationIdentifier,
};
use serde::de::DeserializeOwned;

/// The 4-byte encapsulation header of little-endian plain CDR (`CDR_LE`), as rosbag2 and
/// every ROS 2 RMW write it in front of a message.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Failures of the CDR codec.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MsgError {
    /// Serialization failed (only an I/O or serde failure can cause it).
    #[error("cannot encode {type_name} as CDR: {reason}")]
    Encode {
        /// ROS type name, `pkg/msg/Type`.
        type_name: String,
        /// What the encoder reported.
        reason: String,
    },
    /// The bytes do not decode as the type.
    #[error("cannot decode {type_name} from {len} CDR bytes: {reason}")]
    Decode {
        /// ROS type name, `pkg/msg/Type`.
        type_name: String,
        /// Length of the input, header included.
        len: usize,
        /// What the decoder reported.
        reason: String,
    },
    /// The input is shorter than the 4-byte encapsulation header.
    #[error("CDR message of {len} bytes has no 4-byte encapsulation header")]
    MissingHeader {
        /// Length of the input.
        len: usize,
    },
    /// The encapsulation header names an encoding other than plain CDR (LE or BE).
    #[error("unsupported CDR encapsulation {header:02x?} (want 00 01 or 00 00)")]
    UnsupportedEncapsulation {
        /// The first two header bytes.
        header: [u8; 2],
    },
}

/// A ROS 2 message mirror: a serde struct whose field order is that of its `.msg` file,
/// tagged with its ROS type name so that topics cannot pair it with the wrong name.
pub trait RosMessage: ros2_client::Message + Send + 'static {
    /// ROS package, e.g. `"geometry_msgs"`.
    const PACKAGE: &'static str;
    /// Type name within the package, e.g. `"Twist"`.
    const NAME: &'static str;

    /// This type's own `.msg` text, without its dependencies.
    fn own_definition() -> &'static str;

    /// The full definition as rosbag2 writes it into an MCAP schema (encoding `ros2msg`):
    /// the own text, then every dependency after a line of 80 `=` and `MSG: pkg/Type`.
    fn definition() -> &'static str;

    /// Full ROS 2 type name, `pkg/msg/Type` (also the MCAP schema name).
    fn type_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }

    /// The type name in the form `ros2_client` topics want.
    fn message_type_name() -> MessageTypeName {
        MessageTypeName::new(Self::PACKAGE, Self::NAME)
    }

    /// The DDS type name, `pkg::msg::dds_::Type_`.
    fn dds_type_name() -> String {
        format!("{}::msg::dds_::{}_", Self::PACKAGE, Self::NAME)
    }

    /// The RIHS01 type hash (`RIHS01_<64 hex>`) that Jazzy puts in bag metadata and
    /// discovery user data; `None` only for a type missing from `definitions.rs`.
    fn type_hash() -> Option<&'static str> {
        let name = Self::type_name();
        definitions::TYPE_HASHES
            .iter()
            .find(|(t, _)| *t == name)
            .map(|(_, h)| *h)
    }
}

/// A ROS 2 service type (`pkg/srv/Name`): its request and response mirrors, field order as
/// in the `.srv` file. Used with `ros2_client`'s `create_server` / `create_client`.
pub trait RosService: 'static {
    /// ROS package, e.g. `"lifecycle_msgs"`.
    const PACKAGE: &'static str;
    /// Service name within the package, e.g. `"ChangeState"`.
    const NAME: &'static str;
    /// The `.srv` text (request, `---`, response), without comments.
    const DEFINITION: &'static str;
    /// The request mirror.
    type Request: ros2_client::Message + Clone + Send + 'static;
    /// The response mirror.
    type Response: ros2_client::Message + Send + 'static;

    /// Full ROS 2 type name, `pkg/srv/Name`.
    fn type_name() -> String {
        format!("{}/srv/{}", Self::PACKAGE, Self::NAME)
    }

    /// The type name in the form `ros2_client` services want.
    fn service_type_name() -> ros2_client::ServiceTypeName {
        ros2_client::ServiceTypeName::new(Self::PACKAGE, Self::NAME)
    }

    /// The DDS type of the request topic, `pkg::srv::dds_::Name_Request_`.
    fn request_type_name() -> String {
        format!("{}::srv::dds_::{}_Request_", Self::PACKAGE, Self::NAME)
    }

    /// The DDS type of the reply topic, `pkg::srv::dds_::Name_Response_`.
    fn response_type_name() -> String {
        format!("{}::srv::dds_::{}_Response_", Self::PACKAGE, Self::NAME)
    }
}

/// A ROS 2 action type (`pkg/action/Name`): its goal, result and feedback mirrors, field
/// order as in the `.action` file. Used with `ros2_client`'s `create_action_server`, which
/// wraps them in the `SendGoal`, `GetResult` and `FeedbackMessage` structures.
pub trait RosAction: 'static {
    /// ROS package, e.g. `"nav2_msgs"`.
    const PACKAGE: &'static str;
    /// Action name within the package, e.g. `"NavigateToPose"`.
    const NAME: &'static str;
    /// The `.action` text (goal, `---`, result, `---`, feedback), without comments.
    const DEFINITION: &'static str;
    /// The goal mirror.
    type Goal: ros2_client::Message + Clone + Send + 'static;
    /// The result mirror.
    type Result: ros2_client::Message + Clone + Send + 'static;
    /// The feedback mirror.
    type Feedback: ros2_client::Message + Send + 'static;

    /// Full ROS 2 type name, `pkg/action/Name`.
    fn type_name() -> String {
        format!("{}/action/{}", Self::PACKAGE, Self::NAME)
    }

    /// The type name in the form `ros2_client` actions want.
    fn action_type_name() -> ros2_client::ActionTypeName {
        ros2_client::ActionTypeName::new(Self::PACKAGE, Self::NAME)
    }
}

/// Implements `ros2_client::Message` and [`RosMessage`] for a mirror.
/// `own_text` defaults to the generated standard text of `pkg/msg/Name`.
macro_rules! ros_message {
    ($ty:ty, $pkg:literal, $name:literal) => {
        ros_message!(
            $ty,
            $pkg,
            $name,
            $crate::ros::msgs::standard_text(concat!($pkg, "/msg/", $name))
        );
    };
    ($ty:ty, $pkg:literal, $name:literal, $own_text:expr) => {
        impl ros2_client::Message for $ty {}

        impl $crate::ros::msgs::RosMessage for $ty {
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = $name;

            fn own_definition() -> &'static str {
                $own_text
            }

            fn definition() -> &'static str {
                static FULL: std::sync::OnceLock<String> = std::sync::OnceLock::new();
                FULL.get_or_init(|| {
                    $crate::ros::msgs::compose_definition(concat!($pkg, "/msg/", $name))
                })
            }
        }
    };
}
pub(crate) use ros_message;

/// The generated own `.msg` text of a standard type (`pkg/msg/Type`); empty if unknown
/// (a test checks that every mirror has one).
pub(crate) fn standard_text(type_name: &str) -> &'static str {
    definitions::STANDARD_TEXTS
        .iter()
        .find(|(t, _)| *t == type_name)
        .map_or("", |(_, text)| *text)
}

/// Own `.msg` text of any type camrl knows, standard or `camrl_msgs`.
fn own_text(type_name: &str) -> Option<&'static str> {
    camrl_msgs::OWN_TEXTS
        .iter()
        .chain(definitions::STANDARD_TEXTS)
        .find(|(t, _)| *t == type_name)
        .map(|(_, text)| *text)
}

/// Primitive `.msg` field types (no dependency).
const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
];

/// The message types a `.msg` text refers to, as `pkg/msg/Type`, in order of first
/// appearance; unqualified names belong to `package`.
fn dependencies(package: &str, text: &str) -> Vec<String> {
    let mut deps = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        let Some(field_type) = line.split_whitespace().next() else {
            continue;
        };
        // `T[]`, `T[3]`, `T[<=3]`, `string<=8`: the base type is before `[` or `<`.
        let base = field_type.split(['[', '<']).next().unwrap_or(field_type);
        if PRIMITIVES.contains(&base) {
            continue;
        }
        let parts: Vec<&str> = base.split('/').collect();
        let dep = match parts.as_slice() {
            [name] => format!("{package}/msg/{name}"),
            [pkg, name] | [pkg, "msg", name] => format!("{pkg}/msg/{name}"),
            _ => continue,
        };
        if !deps.contains(&dep) {
            deps.push(dep);
        }
    }
    deps
}

/// The rosbag2 MCAP schema text of `type_name` (`pkg/msg/Type`): see the module docs.
/// Dependencies unknown to camrl are left out (a test checks there are none).
pub(crate) fn compose_definition(type_name: &str) -> String {
    fn append(type_name: &str, text: &str, seen: &mut HashSet<String>, out: &mut String) {
        let package = type_name.split('/').next().unwrap_or("");
        for dep in dependencies(package, text) {
            if !seen.insert(dep.clone()) {
                continue;
            }
            let Some(dep_text) = own_text(&dep) else {
                continue;
            };
            out.push_str(&"=".repeat(80));
            out.push_str("\nMSG: ");
            out.push_str(&dep.replacen("/msg/", "/", 1));
            out.push('\n');
            push_text(out, dep_text);
            append(&dep, dep_text, seen, out);
        }
    }
    fn push_text(out: &mut String, text: &str) {
        out.push_str(text);
        if !text.ends_with('\n') {
            out.push('\n');
        }
    }
    let text = own_text(type_name).unwrap_or("");
    let mut out = String::new();
    push_text(&mut out, text);
    let mut seen = HashSet::from([type_name.to_string()]);
    append(type_name, text, &mut seen, &mut out);
    out
}

/// Encodes a message as little-endian CDR behind the 4-byte encapsulation header, the
/// bytes a rosbag2 MCAP message or an RTPS payload holds.
pub fn to_cdr<T: RosMessage>(msg: &T) -> Result<Vec<u8>, MsgError> {
    let mut bytes = CDR_LE_HEADER.to_vec();
    to_writer_with_rep_id(&mut bytes, msg, RepresentationIdentifier::CDR_LE).map_err(|e| {
        MsgError::Encode {
            type_name: T::type_name(),
            reason: e.to_string(),
        }
    })?;
    Ok(bytes)
}

/// Decodes a message from CDR bytes that start with the encapsulation header (little- or
/// big-endian plain CDR). Trailing padding after the message is ignored.
pub fn from_cdr<T: RosMessage>(bytes: &[u8]) -> Result<T, MsgError> {
    decode_as::<T>(bytes, &T::type_name())
}

/// [`from_cdr`] for any serde type, naming it `type_name` in errors.
fn decode_as<T: DeserializeOwned>(bytes: &[u8], type_name: &str) -> Result<T, MsgError> {
    let (header, body) = match bytes {
        [a, b, _, _, body @ ..] => ([*a, *b], body),
        _ => return Err(MsgError::MissingHeader { len: bytes.len() }),
    };
    let rep = match header {
        [0x00, 0x01] => RepresentationIdentifier::CDR_LE,
        [0x00, 0x00] => RepresentationIdentifier::CDR_BE,
        _ => return Err(MsgError::UnsupportedEncapsulation { header }),
    };
    deserialize_from_cdr_with_rep_id::<T>(body, rep)
        .map(|(msg, _consumed)| msg)
        .map_err(|e| MsgError::Decode {
            type_name: type_name.to_string(),
            len: bytes.len(),
            reason: e.to_string(),
        })
}
