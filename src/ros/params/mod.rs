//! Node parameters: a static table of [`ParamSpec`] rows, and the [`ParamSet`] of values
//! merged from defaults, ROS parameter files and `-p` overrides.
//!
//! One table per node (the node author writes it) drives everything: the values and
//! their checks here, the declarations on `ros2_client::NodeOptions`
//! ([`ParamSet::declare_on`]), the `ros2 param set` validator ([`ParamSet::validator`]) and the
//! README table ([`markdown_table`]).
//!
//! How a [`ParamSet`] is built ([`ParamSet::load`]), as rclcpp does it:
//! 1. Defaults from the table (checked once by [`validate_specs`]), plus the built-in
//!    `use_sim_time` that every ROS node has.
//! 2. Parameter files, ROS format: `node_key: ros__parameters: {…}` where the node key
//!    is `/**` (every node), a glob (`/*/camrl_nav`, `/**/camrl_nav`), or a node's fully
//!    qualified name (`/robot1/camrl_nav`; `camrl_nav` means `/camrl_nav`; keys may also
//!    nest, `robot1: camrl_nav: ros__parameters:`). Nested parameter maps flatten with
//!    `.` (`limits: {v_max: 1}` → `limits.v_max`). Wildcard sections of all files apply
//!    first (in order), then the node's own sections: an assignment to this node by
//!    name beats a wildcard even from an earlier file (rclcpp #1094).
//! 3. `-p name:=value` overrides, in command-line order.
//!
//! Every value is type-checked (an integer is accepted for a double) and range-checked.
//! Unknown names are errors in a node's own section and for `-p`, naming the file and
//! key; in a wildcard section they are skipped with a debug log, because a `/**` section
//! is shared by every node of a launch and each has its own table.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::range::Range;

mod dump;
mod file;
mod services;
mod value;

pub use dump::{describe_params, params_yaml};
use file::{node_key_matches, parse_sections, yaml_kind, Section};
pub use services::{descriptor, type_code, ApplyParams, ParamServices, ParamState};
pub use value::{DefaultValue, ParamError, ParamKind, ParamSource, ParamValue};

/// The validator closure `ros2_client::NodeOptions::parameter_validator` takes.
pub type ParamValidator =
    Box<dyn Fn(&str, &ros2_client::ParameterValue) -> Result<(), String> + Send + Sync>;

/// One row of a node's parameter table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// Parameter name, `.`-separated for groups (e.g. `limits.max_speed`).
    pub name: &'static str,
    /// Type.
    pub kind: ParamKind,
    /// Default value, of `kind`.
    pub default: DefaultValue,
    /// Valid values of a numeric kind (an `int` is compared as `f64`); `None`: unbounded.
    pub range: Option<Range>,
    /// Whether `ros2 param set` may change it at run time.
    pub dynamic: bool,
    /// One line for the README: meaning, unit.
    pub doc: &'static str,
}

impl ParamSpec {
    const fn row(
        name: &'static str,
        kind: ParamKind,
        default: DefaultValue,
        doc: &'static str,
    ) -> Self {
        ParamSpec {
            name,
            kind,
            default,
            range: None,
            dynamic: false,
            doc,
        }
    }

    /// A static `bool` row.
    pub const fn bool(name: &'static str, default: bool, doc: &'static str) -> Self {
        Self::row(name, ParamKind::Bool, DefaultValue::Bool(default), doc)
    }

    /// A static, unbounded `int` row.
    pub const fn int(name: &'static str, default: i64, doc: &'static str) -> Self {
        Self::row(name, ParamKind::Int, DefaultValue::Int(default), doc)
    }

    /// A static, unbounded `double` row.
    pub const fn double(name: &'static str, default: f64, doc: &'static str) -> Self {
        Self::row(name, ParamKind::Double, DefaultValue::Double(default), doc)
    }

    /// A static `string` row.
    pub const fn string(name: &'static str, default: &'static str, doc: &'static str) -> Self {
        Self::row(name, ParamKind::String, DefaultValue::Str(default), doc)
    }

    /// A static `string_array` row.
    pub const fn string_array(
        name: &'static str,
        default: &'static [&'static str],
        doc: &'static str,
    ) -> Self {
        Self::row(
            name,
            ParamKind::StringArray,
            DefaultValue::StrArray(default),
            doc,
        )
    }

    /// This row with valid values `range`.
    pub const fn in_range(self, range: Range) -> Self {
        ParamSpec {
            range: Some(range),
            ..self
        }
    }

    /// This row, changeable at run time (`ros2 param set`).
    pub const fn dynamic(self) -> Self {
        ParamSpec {
            dynamic: true,
            ..self
        }
    }
}

/// The parameter every ROS node has.
pub const USE_SIM_TIME: ParamSpec = ParamSpec::bool(
    "use_sim_time",
    false,
    "Take ROS time from `/clock` (`rosgraph_msgs/Clock`) instead of the system clock.",
);

/// Checks a table: unique names, defaults of the row's kind and inside its range,
/// ranges only on numeric kinds with `min <= max`.
pub fn validate_specs(specs: &[ParamSpec]) -> Result<(), ParamError> {
    let bad = |spec: &ParamSpec, reason| ParamError::InvalidSpec {
        name: spec.name.to_string(),
        reason,
    };
    for (i, spec) in specs.iter().enumerate() {
        if specs[..i].iter().any(|s| s.name == spec.name) {
            return Err(bad(spec, "duplicate name"));
        }
        if spec.name.is_empty() || spec.name.split('.').any(str::is_empty) {
            return Err(bad(spec, "empty name or name part"));
        }
        let default = spec.default.value();
        if default.kind() != spec.kind {
            return Err(bad(spec, "default is not of the row's kind"));
        }
        if let Some(range) = spec.range {
            if !matches!(spec.kind, ParamKind::Int | ParamKind::Double) {
                return Err(bad(spec, "range on a non-numeric parameter"));
            }
            if !range.is_valid() {
                return Err(bad(spec, "range min > max"));
            }
            if default.as_f64().is_some_and(|v| !range.contains(v)) {
                return Err(bad(spec, "default outside the range"));
            }
        }
    }
    Ok(())
}

/// Checks `value` against `spec`, returning it converted to the row's kind.
fn check_value(
    spec: &ParamSpec,
    value: ParamValue,
    source: &ParamSource,
) -> Result<ParamValue, ParamError> {
    let found = format!("{} {value}", value.kind());
    let value = value
        .coerce(spec.kind)
        .ok_or_else(|| ParamError::WrongType {
            name: spec.name.to_string(),
            expected: spec.kind,
            found,
            origin: source.clone(),
        })?;
    if let (Some(range), Some(v)) = (spec.range, value.as_f64()) {
        range
            .check(spec.name, v)
            .map_err(|error| ParamError::OutOfRange {
                error,
                origin: source.clone(),
            })?;
    }
    Ok(value)
}

/// The merged parameter values of one node.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSet {
    specs: Vec<ParamSpec>,
    values: BTreeMap<&'static str, (ParamValue, ParamSource)>,
}

impl ParamSet {
    /// The defaults of `specs` (plus `use_sim_time` unless the table has it).
    pub fn new(specs: &[ParamSpec]) -> Result<Self, ParamError> {
        let mut all = specs.to_vec();
        if !all.iter().any(|s| s.name == USE_SIM_TIME.name) {
            all.push(USE_SIM_TIME);
        }
        validate_specs(&all)?;
        let values = all
            .iter()
            .map(|s| (s.name, (s.default.value(), ParamSource::Default)))
            .collect();
        Ok(Self { specs: all, values })
    }

    /// Defaults < parameter files (in order) < `-p` overrides (in order), for the node
    /// with fully qualified name `node_fqn` (see the module docs).
    pub fn load(
        specs: &[ParamSpec],
        node_fqn: &str,
        files: &[PathBuf],
        overrides: &[(String, ParamValue)],
    ) -> Result<Self, ParamError> {
        let mut set = Self::new(specs)?;
        let mut texts = Vec::with_capacity(files.len());
        for path in files {
            let text = std::fs::read_to_string(path).map_err(|e| ParamError::Io {
                path: path.clone(),
                reason: e.to_string(),
            })?;
            texts.push((path.clone(), text));
        }
        let texts: Vec<(&Path, &str)> = texts
            .iter()
            .map(|(p, t)| (p.as_path(), t.as_str()))
            .collect();
        set.apply_files(&texts, node_fqn)?;
        for (name, value) in overrides {
            set.set(name, value.clone(), ParamSource::CommandLine)?;
        }
        Ok(set)
    }

    /// Applies parameter-file texts (`(path for messages, YAML text)`), wildcard
    /// sections of all first, then the node's own sections.
    pub fn apply_files(
        &mut self,
        files: &[(&Path, &str)],
        node_fqn: &str,
    ) -> Result<(), ParamError> {
        let mut parsed = Vec::with_capacity(files.len());
        for (path, text) in files {
            parsed.push((*path, parse_sections(text, path)?));
        }
        for own_tier in [false, true] {
            for (path, sections) in &parsed {
                for section in sections {
                    let own = section.node_key == node_fqn;
                    if own != own_tier || !(own || node_key_matches(&section.node_key, node_fqn)) {
                        continue;
                    }
                    self.apply_section(path, section, own)?;
                }
            }
        }
        Ok(())
    }

    fn apply_section(
        &mut self,
        path: &Path,
        section: &Section,
        own: bool,
    ) -> Result<(), ParamError> {
        for (name, yaml) in &section.params {
            let source = ParamSource::File {
                path: path.to_path_buf(),
                key: format!("{}.ros__parameters.{name}", section.node_key),
            };
            if !own && !self.specs.iter().any(|s| s.name == name) {
                log::debug!("ignoring {name:?} ({source}): not a parameter of this node");
                continue;
            }
            let value = ParamValue::from_yaml(yaml).ok_or_else(|| ParamError::WrongType {
                name: name.clone(),
                expected: self.kind_of(name).unwrap_or(ParamKind::String),
                found: format!("YAML {}", yaml_kind(yaml)),
                origin: source.clone(),
            });
            match (value, self.kind_of(name)) {
                (_, None) => {
                    return Err(ParamError::Unknown {
                        name: name.clone(),
                        origin: source,
                    })
                }
                (Err(e), Some(_)) => return Err(e),
                (Ok(v), Some(_)) => self.set(name, v, source)?,
            }
        }
        Ok(())
    }

    /// The row of `name`, if the table has it.
    pub fn spec(&self, name: &str) -> Option<&ParamSpec> {
        self.specs.iter().find(|s| s.name == name)
    }

    fn kind_of(&self, name: &str) -> Option<ParamKind> {
        self.spec(name).map(|s| s.kind)
    }

    /// Sets one value after checking name, type and range.
    pub fn set(
        &mut self,
        name: &str,
        value: ParamValue,
        source: ParamSource,
    ) -> Result<(), ParamError> {
        let spec = *self.spec(name).ok_or_else(|| ParamError::Unknown {
            name: name.to_string(),
            origin: source.clone(),
        })?;
        let value = check_value(&spec, value, &source)?;
        self.values.insert(spec.name, (value, source));
        Ok(())
    }

    /// A copy with one dynamic parameter changed (the whole set is re-checked, so the
    /// caller can swap it in atomically); static parameters are refused.
    pub fn with_update(&self, name: &str, value: ParamValue) -> Result<ParamSet, ParamError> {
        let spec = self.spec(name).ok_or_else(|| ParamError::Unknown {
            name: name.to_string(),
            origin: ParamSource::Update,
        })?;
        if !spec.dynamic {
            return Err(ParamError::NotDynamic {
                name: name.to_string(),
            });
        }
        let mut next = self.clone();
        next.set(name, value, ParamSource::Update)?;
        Ok(next)
    }

    /// The table, `use_sim_time` included.
    pub fn specs(&self) -> &[ParamSpec] {
        &self.specs
    }

    /// The value of `name`, if it is in the table.
    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.values.get(name).map(|(v, _)| v)
    }

    /// Where the value of `name` came from.
    pub fn source(&self, name: &str) -> Option<&ParamSource> {
        self.values.get(name).map(|(_, s)| s)
    }

    /// `(name, value)` of every parameter, sorted by name.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, &ParamValue)> + '_ {
        self.values.iter().map(|(n, (v, _))| (*n, v))
    }

    fn typed<T>(
        &self,
        name: &str,
        kind: ParamKind,
        pick: impl Fn(&ParamValue) -> Option<T>,
    ) -> Result<T, ParamError> {
        self.get(name)
            .and_then(pick)
            .ok_or_else(|| ParamError::NoSuchParameter {
                name: name.to_string(),
                requested: kind,
            })
    }

    /// A `bool` parameter.
    pub fn bool(&self, name: &str) -> Result<bool, ParamError> {
        self.typed(name, ParamKind::Bool, |v| match v {
            ParamValue::Bool(b) => Some(*b),
            _ => None,
        })
    }

    /// An `int` parameter.
    pub fn int(&self, name: &str) -> Result<i64, ParamError> {
        self.typed(name, ParamKind::Int, |v| match v {
            ParamValue::Int(i) => Some(*i),
            _ => None,
        })
    }

    /// A `double` parameter.
    pub fn double(&self, name: &str) -> Result<f64, ParamError> {
        self.typed(name, ParamKind::Double, |v| match v {
            ParamValue::Double(d) => Some(*d),
            _ => None,
        })
    }

    /// A `string` parameter.
    pub fn string(&self, name: &str) -> Result<&str, ParamError> {
        match self.get(name) {
            Some(ParamValue::String(s)) => Ok(s),
            _ => Err(ParamError::NoSuchParameter {
                name: name.to_string(),
                requested: ParamKind::String,
            }),
        }
    }

    /// A `string_array` parameter.
    pub fn string_array(&self, name: &str) -> Result<&[String], ParamError> {
        match self.get(name) {
            Some(ParamValue::StringArray(items)) => Ok(items),
            _ => Err(ParamError::NoSuchParameter {
                name: name.to_string(),
                requested: ParamKind::StringArray,
            }),
        }
    }

    /// Declares every parameter with its current value on `options`, and installs
    /// [`ParamSet::validator`] so that `ros2 param set` gets the same checks.
    pub fn declare_on(&self, options: ros2_client::NodeOptions) -> ros2_client::NodeOptions {
        let options = self.iter().fold(options, |o, (name, value)| {
            o.declare_parameter(name, value.into())
        });
        options.parameter_validator(self.validator())
    }

    /// A `ros2-client` parameter validator (what `ros2 param set` goes through): refuses
    /// unknown names, type and range errors, and any change of a static parameter (its
    /// current value is accepted, which is what `ros2-client` checks at declaration).
    pub fn validator(&self) -> ParamValidator {
        let specs = self.specs.clone();
        let current = self.values.clone();
        Box::new(move |name, value| {
            let spec = specs
                .iter()
                .find(|s| s.name == name)
                .ok_or_else(|| format!("unknown parameter {name:?}"))?;
            let value = ParamValue::try_from(value).map_err(|e| e.to_string())?;
            let value =
                check_value(spec, value, &ParamSource::Update).map_err(|e| e.to_string())?;
            let unchanged = current.get(spec.name).is_some_and(|(v, _)| *v == value);
            if !spec.dynamic && !unchanged {
                return Err(ParamError::NotDynamic {
                    name: name.to_string(),
                }
                .to_string());
            }
            Ok(())
        })
    }
}

/// The README table of a parameter table: `| Parameter | Type | Default | Range |
/// Description |`, one row per spec in table order; dynamic ones say so.
pub fn markdown_table(specs: &[ParamSpec]) -> String {
    let mut out = String::from(
        "| Parameter | Type | Default | Range | Description |\n|---|---|---|---|---|\n",
    );
    for spec in specs {
        let default = match spec.default {
            DefaultValue::Str(s) => format!("`{s:?}`"),
            d => format!("`{}`", d.value()),
        };
        let range = match spec.range {
            Some(range) => range.to_string(),
            None => "—".to_string(),
        };
        let dynamic = if spec.dynamic { " *(dynamic)*" } else { "" };
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {}{} |\n",
            spec.name,
            spec.kind,
            default,
            range,
            spec.doc.replace('|', "\\|"),
            dynamic
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An example table, like a node's.
    #[rustfmt::skip]
    const SPECS: &[ParamSpec] = &[
        ParamSpec::double("max_speed", 1.0, "Maximum speed, m/s.").in_range(Range::closed(0.0, 2.0)).dynamic(),
        ParamSpec::int("max_humans", 10, "Nearest humans fed to the policy.").in_range(Range::closed(1.0, 100.0)),
        ParamSpec::string("odom_frame", "odom", "Frame of the policy | odometry."),
        ParamSpec::double("limits.accel", 2.5, "Acceleration limit, m/s²."),
        ParamSpec::string_array("debug_topics", &["attention"], "Debug outputs."),
        ParamSpec::bool("enable_stamped_cmd_vel", false, "Publish `TwistStamped`."),
    ];

    const NODE: &str = "/robot1/camrl_nav";

    fn apply(files: &[&str]) -> Result<ParamSet, ParamError> {
        let mut set = ParamSet::new(SPECS)?;
        let names: Vec<PathBuf> = (0..files.len())
            .map(|i| PathBuf::from(format!("f{i}.yaml")))
            .collect();
        let pairs: Vec<(&Path, &str)> = names
            .iter()
            .map(PathBuf::as_path)
            .zip(files.iter().copied())
            .collect();
        set.apply_files(&pairs, NODE)?;
        Ok(set)
    }

    #[test]
    fn defaults_include_use_sim_time() {
        let set = ParamSet::new(SPECS).expect("set");
        assert_eq!(set.double("max_speed"), Ok(1.0));
        assert_eq!(set.bool("use_sim_time"), Ok(false));
        assert_eq!(set.string_array("debug_topics").expect("a"), ["attention"]);
        assert_eq!(set.source("max_humans"), Some(&ParamSource::Default));
    }

    #[test]
    fn precedence_is_defaults_then_files_then_overrides() {
        let dir = tempfile::tempdir().expect("tmp");
        let f1 = dir.path().join("a.yaml");
        let f2 = dir.path().join("b.yaml");
        std::fs::write(
            &f1,
            "/**:\n  ros__parameters:\n    max_speed: 1.5\n    max_humans: 5\n",
        )
        .expect("w");
        std::fs::write(
            &f2,
            "/robot1/camrl_nav:\n  ros__parameters:\n    max_humans: 7\n    odom_frame: world\n",
        )
        .expect("w");
        let overrides = vec![("odom_frame".to_string(), ParamValue::String("map".into()))];
        let set = ParamSet::load(SPECS, NODE, &[f1.clone(), f2.clone()], &overrides).expect("load");
        assert_eq!(set.double("max_speed"), Ok(1.5));
        assert_eq!(set.int("max_humans"), Ok(7));
        assert_eq!(set.string("odom_frame"), Ok("map"));
        assert_eq!(set.source("odom_frame"), Some(&ParamSource::CommandLine));
        assert_eq!(
            set.source("max_humans"),
            Some(&ParamSource::File {
                path: f2,
                key: "/robot1/camrl_nav.ros__parameters.max_humans".into()
            })
        );
        assert_eq!(set.double("limits.accel"), Ok(2.5));
    }

    #[test]
    fn node_specific_sections_beat_wildcards_regardless_of_order() {
        let own_first = "/robot1/camrl_nav:\n  ros__parameters:\n    max_humans: 7\n\
                         /**:\n  ros__parameters:\n    max_humans: 3\n";
        assert_eq!(apply(&[own_first]).expect("set").int("max_humans"), Ok(7));
        // Across files too: a later wildcard does not override an earlier own section.
        let own = "/robot1/camrl_nav:\n  ros__parameters:\n    max_humans: 7\n";
        let wild = "/**:\n  ros__parameters:\n    max_humans: 3\n";
        assert_eq!(apply(&[own, wild]).expect("set").int("max_humans"), Ok(7));
        // Later files win within a tier.
        let wild2 = "/**:\n  ros__parameters:\n    max_humans: 4\n";
        assert_eq!(apply(&[wild, wild2]).expect("set").int("max_humans"), Ok(4));
    }

    #[test]
    fn node_keys_match_by_fqn_nesting_and_globs() {
        let nested = "robot1:\n  camrl_nav:\n    ros__parameters:\n      max_humans: 8\n";
        assert_eq!(apply(&[nested]).expect("set").int("max_humans"), Ok(8));
        // A bare name means the root namespace: not our node.
        let bare = "camrl_nav:\n  ros__parameters:\n    max_humans: 9\n";
        assert_eq!(apply(&[bare]).expect("set").int("max_humans"), Ok(10));
        let glob = "/**/camrl_nav:\n  ros__parameters:\n    max_humans: 11\n";
        assert_eq!(apply(&[glob]).expect("set").int("max_humans"), Ok(11));
        let star = "/*/camrl_nav:\n  ros__parameters:\n    max_humans: 12\n";
        assert_eq!(apply(&[star]).expect("set").int("max_humans"), Ok(12));
        let other = "/robot2/camrl_nav:\n  ros__parameters:\n    max_humans: 13\n";
        assert_eq!(apply(&[other]).expect("set").int("max_humans"), Ok(10));
    }

    #[test]
    fn type_errors_name_the_file_and_key() {
        let f = "/robot1/camrl_nav:\n  ros__parameters:\n    max_humans: 2.5\n";
        let err = apply(&[f]).expect_err("type");
        assert!(
            matches!(
                err,
                ParamError::WrongType {
                    expected: ParamKind::Int,
                    ..
                }
            ),
            "{err}"
        );
        let msg = err.to_string();
        assert!(
            msg.contains("f0.yaml") && msg.contains("/robot1/camrl_nav.ros__parameters.max_humans"),
            "{msg}"
        );
        let f = "/**:\n  ros__parameters:\n    odom_frame: [1, 2]\n";
        assert!(matches!(apply(&[f]), Err(ParamError::WrongType { .. })));
        let mut set = ParamSet::new(SPECS).expect("set");
        let err = set.set(
            "enable_stamped_cmd_vel",
            ParamValue::String("yes".into()),
            ParamSource::CommandLine,
        );
        assert!(matches!(err, Err(ParamError::WrongType { .. })));
    }

    #[test]
    fn range_errors_report_value_and_bounds() {
        let f = "/**:\n  ros__parameters:\n    max_speed: 2.5\n";
        match apply(&[f]) {
            Err(ParamError::OutOfRange { error, .. }) => {
                assert_eq!(
                    (error.name, error.value, error.range.min, error.range.max),
                    ("max_speed", 2.5, 0.0, 2.0)
                );
            }
            other => panic!("want OutOfRange, got {other:?}"),
        }
        let mut set = ParamSet::new(SPECS).expect("set");
        assert!(set
            .set("max_humans", ParamValue::Int(0), ParamSource::CommandLine)
            .is_err());
        assert!(set
            .set("max_humans", ParamValue::Int(100), ParamSource::CommandLine)
            .is_ok());
    }

    #[test]
    fn unknown_keys_are_errors_in_own_sections_and_skipped_in_wildcards() {
        let f = "/robot1/camrl_nav:\n  ros__parameters:\n    max_sped: 1.0\n";
        let err = apply(&[f]).expect_err("unknown");
        assert!(matches!(&err, ParamError::Unknown { name, .. } if name == "max_sped"));
        assert!(err.to_string().contains("f0.yaml"), "{err}");
        let wild = "/**:\n  ros__parameters:\n    other_nodes_param: 1\n    use_sim_time: true\n";
        let set = apply(&[wild]).expect("wildcard");
        assert_eq!(set.bool("use_sim_time"), Ok(true));
        let err = ParamSet::load(SPECS, NODE, &[], &[("nope".into(), ParamValue::Int(1))]);
        assert!(matches!(
            err,
            Err(ParamError::Unknown {
                origin: ParamSource::CommandLine,
                ..
            })
        ));
    }

    #[test]
    fn unreadable_and_malformed_files_are_named_in_errors() {
        let dir = tempfile::tempdir().expect("tmp");
        let bad = dir.path().join("broken.yaml");
        std::fs::write(&bad, "/**:\n  ros__parameters:\n    max_speed: [1.0\n").expect("w");
        let err = ParamSet::load(SPECS, NODE, &[bad], &[]).expect_err("yaml");
        assert!(matches!(err, ParamError::Yaml { .. }), "{err}");
        assert!(err.to_string().contains("broken.yaml"), "{err}");
        let missing = dir.path().join("missing.yaml");
        let err = ParamSet::load(SPECS, NODE, &[missing], &[]).expect_err("io");
        assert!(matches!(err, ParamError::Io { .. }) && err.to_string().contains("missing.yaml"));
        assert!(matches!(apply(&["- a\n"]), Err(ParamError::Layout { .. })));
    }

    #[test]
    fn dynamic_updates_check_and_refuse_static_parameters() {
        let set = ParamSet::new(SPECS).expect("set");
        let next = set
            .with_update("max_speed", ParamValue::Double(0.5))
            .expect("dynamic");
        assert_eq!(next.double("max_speed"), Ok(0.5));
        assert_eq!(
            set.double("max_speed"),
            Ok(1.0),
            "the original is untouched"
        );
        assert!(matches!(
            set.with_update("max_speed", ParamValue::Double(3.0)),
            Err(ParamError::OutOfRange { .. })
        ));
        assert!(matches!(
            set.with_update("max_humans", ParamValue::Int(3)),
            Err(ParamError::NotDynamic { .. })
        ));
    }

    #[test]
    fn the_ros2_client_validator_applies_the_table() {
        use ros2_client::ParameterValue as P;
        let set = ParamSet::new(SPECS).expect("set");
        let v = set.validator();
        assert!(v("max_speed", &P::Double(1.5)).is_ok());
        assert!(v("max_speed", &P::Integer(1)).is_ok());
        assert!(v("max_speed", &P::Double(9.0)).is_err());
        assert!(v("max_speed", &P::String("x".into())).is_err());
        assert!(v("nope", &P::Boolean(true)).is_err());
        // Static: the declared value passes, a change does not.
        assert!(v("max_humans", &P::Integer(10)).is_ok());
        let err = v("max_humans", &P::Integer(11)).expect_err("static");
        assert!(err.contains("static"), "{err}");
        let _options = set.declare_on(ros2_client::NodeOptions::new());
    }

    #[test]
    fn broken_tables_are_rejected() {
        let mut bad = SPECS.to_vec();
        bad.push(SPECS[0]);
        assert!(matches!(
            validate_specs(&bad),
            Err(ParamError::InvalidSpec {
                reason: "duplicate name",
                ..
            })
        ));
        let row = |default, range| ParamSpec {
            name: "x",
            kind: ParamKind::Double,
            default,
            range,
            dynamic: false,
            doc: "",
        };
        assert!(validate_specs(&[row(DefaultValue::Int(1), None)]).is_err());
        assert!(validate_specs(&[row(
            DefaultValue::Double(5.0),
            Some(Range::closed(0.0, 1.0))
        )])
        .is_err());
        assert!(validate_specs(&[row(
            DefaultValue::Double(0.5),
            Some(Range::closed(1.0, 0.0))
        )])
        .is_err());
        assert!(validate_specs(&[row(
            DefaultValue::Double(0.5),
            Some(Range::closed(0.0, 1.0))
        )])
        .is_ok());
    }

    #[test]
    fn the_markdown_table_has_one_row_per_parameter() {
        let table = markdown_table(&SPECS[..3]);
        let expected = "\
| Parameter | Type | Default | Range | Description |
|---|---|---|---|---|
| `max_speed` | double | `1.0` | [0, 2] | Maximum speed, m/s. *(dynamic)* |
| `max_humans` | int | `10` | [1, 100] | Nearest humans fed to the policy. |
| `odom_frame` | string | `\"odom\"` | — | Frame of the policy \\| odometry. |
";
        assert_eq!(table, expected);
        assert!(markdown_table(SPECS)
            .contains("| `debug_topics` | string_array | `[\"attention\"]` | — |"));
    }
}
