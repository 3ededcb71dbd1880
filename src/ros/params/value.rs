//! Parameter values: their kinds, the `const` defaults of parameter tables, where a
//! value came from, what can be wrong with one ([`ParamError`]), and the conversions
//! from YAML (parameter files, `-p`) and to and from `ros2-client`.
//! Re-exported by `params`, whose API they are.

use std::fmt;
use std::path::PathBuf;

use serde_yaml_ng::Value as Yaml;

use crate::range::RangeError;

/// The type of a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// `bool`.
    Bool,
    /// `integer` (`i64`).
    Int,
    /// `double` (`f64`).
    Double,
    /// `string`.
    String,
    /// `string_array`.
    StringArray,
}

impl fmt::Display for ParamKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ParamKind::Bool => "bool",
            ParamKind::Int => "int",
            ParamKind::Double => "double",
            ParamKind::String => "string",
            ParamKind::StringArray => "string_array",
        })
    }
}

/// A parameter value.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// A boolean.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A double.
    Double(f64),
    /// A string.
    String(String),
    /// A list of strings.
    StringArray(Vec<String>),
}

impl ParamValue {
    /// The kind of this value.
    pub fn kind(&self) -> ParamKind {
        match self {
            ParamValue::Bool(_) => ParamKind::Bool,
            ParamValue::Int(_) => ParamKind::Int,
            ParamValue::Double(_) => ParamKind::Double,
            ParamValue::String(_) => ParamKind::String,
            ParamValue::StringArray(_) => ParamKind::StringArray,
        }
    }

    /// The value converted to `kind` where ROS allows it (an integer for a double).
    pub(crate) fn coerce(self, kind: ParamKind) -> Option<ParamValue> {
        match (self, kind) {
            (ParamValue::Int(i), ParamKind::Double) => Some(ParamValue::Double(i as f64)),
            (v, k) if v.kind() == k => Some(v),
            _ => None,
        }
    }

    /// The numeric value, for range checks.
    pub(crate) fn as_f64(&self) -> Option<f64> {
        match self {
            ParamValue::Int(i) => Some(*i as f64),
            ParamValue::Double(d) => Some(*d),
            _ => None,
        }
    }

    /// A value from YAML (a `-p` value or a parameter-file entry). `None` for YAML that
    /// is no parameter type (null, maps, lists of non-strings).
    pub fn from_yaml(yaml: &Yaml) -> Option<ParamValue> {
        match yaml {
            Yaml::Bool(b) => Some(ParamValue::Bool(*b)),
            Yaml::Number(n) => n
                .as_i64()
                .map(ParamValue::Int)
                .or_else(|| n.as_f64().map(ParamValue::Double)),
            Yaml::String(s) => Some(ParamValue::String(s.clone())),
            Yaml::Sequence(items) => items
                .iter()
                .map(|v| v.as_str().map(str::to_string))
                .collect::<Option<Vec<_>>>()
                .map(ParamValue::StringArray),
            Yaml::Tagged(tagged) => ParamValue::from_yaml(&tagged.value),
            Yaml::Null | Yaml::Mapping(_) => None,
        }
    }

    /// Parses a `-p` value as YAML: `1` int, `1.0` double, `true` bool, `[a, b]` string
    /// array, anything else a string.
    pub fn parse_yaml(text: &str) -> Option<ParamValue> {
        serde_yaml_ng::from_str::<Yaml>(text)
            .ok()
            .and_then(|y| ParamValue::from_yaml(&y))
    }
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Int(i) => write!(f, "{i}"),
            ParamValue::Double(d) => write!(f, "{d:?}"),
            ParamValue::String(s) => write!(f, "{s:?}"),
            ParamValue::StringArray(items) => write!(f, "{items:?}"),
        }
    }
}

impl From<&ParamValue> for ros2_client::ParameterValue {
    fn from(v: &ParamValue) -> Self {
        match v {
            ParamValue::Bool(b) => Self::Boolean(*b),
            ParamValue::Int(i) => Self::Integer(*i),
            ParamValue::Double(d) => Self::Double(*d),
            ParamValue::String(s) => Self::String(s.clone()),
            ParamValue::StringArray(items) => Self::StringArray(items.clone()),
        }
    }
}

impl TryFrom<&ros2_client::ParameterValue> for ParamValue {
    type Error = ParamError;

    fn try_from(v: &ros2_client::ParameterValue) -> Result<Self, ParamError> {
        use ros2_client::ParameterValue as P;
        Ok(match v {
            P::Boolean(b) => ParamValue::Bool(*b),
            P::Integer(i) => ParamValue::Int(*i),
            P::Double(d) => ParamValue::Double(*d),
            P::String(s) => ParamValue::String(s.clone()),
            P::StringArray(items) => ParamValue::StringArray(items.clone()),
            other => {
                return Err(ParamError::UnsupportedType {
                    found: format!("{other:?}"),
                })
            }
        })
    }
}

/// A default value in a static table (`const`-constructible).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DefaultValue {
    /// A boolean.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A double.
    Double(f64),
    /// A string.
    Str(&'static str),
    /// A list of strings.
    StrArray(&'static [&'static str]),
}

impl DefaultValue {
    /// The owned value.
    pub fn value(&self) -> ParamValue {
        match *self {
            DefaultValue::Bool(b) => ParamValue::Bool(b),
            DefaultValue::Int(i) => ParamValue::Int(i),
            DefaultValue::Double(d) => ParamValue::Double(d),
            DefaultValue::Str(s) => ParamValue::String(s.to_string()),
            DefaultValue::StrArray(items) => {
                ParamValue::StringArray(items.iter().map(|s| s.to_string()).collect())
            }
        }
    }
}

/// Where a value came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ParamSource {
    /// The table default.
    Default,
    /// A parameter file: its path and the full key (`/**.ros__parameters.x`).
    File {
        /// The file.
        path: PathBuf,
        /// Node key and parameter name.
        key: String,
    },
    /// A `-p name:=value` override.
    CommandLine,
    /// A run-time update (`ros2 param set`).
    Update,
}

impl fmt::Display for ParamSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamSource::Default => f.write_str("default"),
            ParamSource::File { path, key } => write!(f, "{}: key {key}", path.display()),
            ParamSource::CommandLine => f.write_str("-p override"),
            ParamSource::Update => f.write_str("run-time update"),
        }
    }
}

/// Failures of parameter loading, checking and access.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamError {
    /// A name not in the node's table.
    #[error("unknown parameter {name:?} ({origin})")]
    Unknown {
        /// The name.
        name: String,
        /// Where it was set.
        origin: ParamSource,
    },
    /// A value of the wrong type.
    #[error("parameter {name:?} must be {expected}, got {found} ({origin})")]
    WrongType {
        /// The name.
        name: String,
        /// The table's kind.
        expected: ParamKind,
        /// What was given.
        found: String,
        /// Where it was set.
        origin: ParamSource,
    },
    /// A numeric value outside the table's range.
    #[error("parameter {:?} = {} is outside {} ({origin})", error.name, error.value, error.range)]
    OutOfRange {
        /// The parameter, its value and range.
        error: RangeError,
        /// Where it was set.
        origin: ParamSource,
    },
    /// A run-time update of a static parameter.
    #[error("parameter {name:?} is static: it cannot change at run time")]
    NotDynamic {
        /// The name.
        name: String,
    },
    /// A parameter file that cannot be read.
    #[error("cannot read parameter file {}: {reason}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        reason: String,
    },
    /// A parameter file that is not YAML.
    #[error("malformed YAML in parameter file {}: {reason}", path.display())]
    Yaml {
        /// The file.
        path: PathBuf,
        /// The parser's message (with line and column).
        reason: String,
    },
    /// YAML that is not the ROS parameter-file layout.
    #[error("parameter file {}: key {key}: {reason}", path.display())]
    Layout {
        /// The file.
        path: PathBuf,
        /// The offending key path.
        key: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// A broken table row (a programming error, caught by [`validate_specs`](super::validate_specs)).
    #[error("parameter table row {name:?}: {reason}")]
    InvalidSpec {
        /// The row's name.
        name: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// A ROS parameter type camrl's tables do not use.
    #[error("unsupported parameter type {found}")]
    UnsupportedType {
        /// The value given.
        found: String,
    },
    /// A getter for a name not in the table, or of the wrong kind.
    #[error("no {requested} parameter {name:?} in this node's table")]
    NoSuchParameter {
        /// The name.
        name: String,
        /// The kind asked for.
        requested: ParamKind,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_values_have_ros_types() {
        assert_eq!(ParamValue::parse_yaml("1"), Some(ParamValue::Int(1)));
        assert_eq!(ParamValue::parse_yaml("1.0"), Some(ParamValue::Double(1.0)));
        assert_eq!(
            ParamValue::parse_yaml("-2e-3"),
            Some(ParamValue::Double(-0.002))
        );
        assert_eq!(ParamValue::parse_yaml("true"), Some(ParamValue::Bool(true)));
        assert_eq!(
            ParamValue::parse_yaml("odom"),
            Some(ParamValue::String("odom".into()))
        );
        assert_eq!(
            ParamValue::parse_yaml("'1'"),
            Some(ParamValue::String("1".into()))
        );
        assert_eq!(
            ParamValue::parse_yaml("[a, b]"),
            Some(ParamValue::StringArray(vec!["a".into(), "b".into()]))
        );
        assert_eq!(ParamValue::parse_yaml(""), None);
        assert_eq!(ParamValue::parse_yaml("{a: 1}"), None);
    }
}
