//! The standard `--ros-args` subset, parsed from a node's argv.
//!
//! ```text
//! camrl_nav [program args] --ros-args -r cmd_vel:=/base/cmd_vel -r __ns:=/robot1
//!           -p max_speed:=0.8 --params-file nav.yaml --log-level debug -- [program args]
//! ```
//!
//! 1. Arguments before `--ros-args` (and after a closing `--`) are the program's own,
//!    returned in [`RosArgs::program_args`] with `argv[0]` first, ready for clap.
//!    Several `--ros-args` sections may appear; a section ends at `--` or at the end.
//! 2. Inside a section: `-r`/`--remap [node:]from:=to` (topic remapping, or the node's
//!    `__ns`/`__node` (alias `__name`)), `-p`/`--param name:=value` (YAML-typed value),
//!    `--params-file FILE`, `--log-level [logger:=]level` (recorded for the bin's logger),
//!    and the rcl logging switches `--enable-/--disable-{rosout,stdout,external-lib}-logs`
//!    (accepted, ignored). Anything else is an error naming it.
//! 3. [`RosArgs::node_identity`] and [`RosArgs::name_resolver`] apply the name rules; the
//!    parameter files and `-p` overrides go to `params::ParamSet::load`.

use std::path::PathBuf;

use super::names::{NameError, NameResolver, NodeIdentity, RemapRule};
use super::params::ParamValue;

/// Failures of `--ros-args` parsing.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum RosArgsError {
    /// A flag that takes a value came last.
    #[error("--ros-args: {flag} needs a value")]
    MissingValue {
        /// The flag.
        flag: String,
    },
    /// A flag outside the supported subset.
    #[error(
        "--ros-args: unknown or unsupported flag {flag:?} (supported: -r/--remap, \
         -p/--param, --params-file, --log-level, --enable-/--disable-*-logs)"
    )]
    UnknownFlag {
        /// The flag.
        flag: String,
    },
    /// A bare argument inside a `--ros-args` section.
    #[error("--ros-args: unexpected argument {arg:?} (end the section with `--` first)")]
    UnexpectedArgument {
        /// The argument.
        arg: String,
    },
    /// A `-p` argument that is not `name:=value` with a YAML parameter value.
    #[error("--ros-args: invalid parameter {arg:?}: {reason}")]
    InvalidParam {
        /// The argument after `-p`.
        arg: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// An invalid name or remapping rule.
    #[error("--ros-args: {0}")]
    Name(#[from] NameError),
}

/// Which node-name part a special remapping rule replaces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NamePart {
    /// `__ns:=`: the namespace.
    Namespace,
    /// `__node:=` (or `__name:=`): the base name.
    Node,
}

/// A `[node:]__ns:=…` or `[node:]__node:=…` rule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NameOverride {
    /// Only the node with this (original) base name applies it; `None`: every node.
    pub node: Option<String>,
    /// What it replaces.
    pub part: NamePart,
    /// The replacement.
    pub value: String,
}

/// The parsed arguments.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RosArgs {
    /// The program's own arguments, `argv[0]` first.
    pub program_args: Vec<String>,
    /// Topic remapping rules, in order (the first match wins).
    pub remaps: Vec<RemapRule>,
    /// `__ns` / `__node` rules, in order (the first that applies wins).
    pub name_overrides: Vec<NameOverride>,
    /// `-p` overrides, in order (a later one wins).
    pub params: Vec<(String, ParamValue)>,
    /// `--params-file` paths, in order (a later file wins within a precedence tier).
    pub params_files: Vec<PathBuf>,
    /// `--log-level` values as given (`debug` or `logger:=debug`).
    pub log_levels: Vec<String>,
    /// `--disable-rosout-logs` (the last of it and `--enable-rosout-logs` wins; rcl's
    /// default: records go to `/rosout`).
    pub disable_rosout: bool,
}

/// The rcl logging switches, accepted and ignored (the rosout ones are not ignored).
const IGNORED_SWITCHES: &[&str] = &[
    "--enable-stdout-logs",
    "--disable-stdout-logs",
    "--enable-external-lib-logs",
    "--disable-external-lib-logs",
];

impl RosArgs {
    /// Parses argv (`std::env::args()`: `argv[0]` first).
    pub fn parse<I, S>(argv: I) -> Result<Self, RosArgsError>
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let mut args = RosArgs::default();
        let mut it = argv.into_iter().map(Into::into);
        let mut in_section = false;
        while let Some(arg) = it.next() {
            if !in_section {
                if arg == "--ros-args" {
                    in_section = true;
                } else {
                    args.program_args.push(arg);
                }
                continue;
            }
            let mut value = |flag: &str| {
                it.next().ok_or_else(|| RosArgsError::MissingValue {
                    flag: flag.to_string(),
                })
            };
            match arg.as_str() {
                "--" => in_section = false,
                "--ros-args" => {}
                "-r" | "--remap" => args.push_remap(&value(&arg)?)?,
                "-p" | "--param" => args.push_param(&value(&arg)?)?,
                "--params-file" => args.params_files.push(PathBuf::from(value(&arg)?)),
                "--log-level" => args.log_levels.push(value(&arg)?),
                "--enable-rosout-logs" => args.disable_rosout = false,
                "--disable-rosout-logs" => args.disable_rosout = true,
                s if IGNORED_SWITCHES.contains(&s) => {}
                s if s.starts_with('-') => {
                    return Err(RosArgsError::UnknownFlag { flag: arg });
                }
                _ => return Err(RosArgsError::UnexpectedArgument { arg }),
            }
        }
        Ok(args)
    }

    fn push_remap(&mut self, rule: &str) -> Result<(), RosArgsError> {
        let invalid = |reason: &str| NameError::InvalidRemap {
            rule: rule.to_string(),
            reason: reason.to_string(),
        };
        let (lhs, to) = rule.split_once(":=").ok_or_else(|| invalid("no ':='"))?;
        let (node, key) = match lhs.split_once(':') {
            Some((node, key)) => (Some(node.to_string()), key),
            None => (None, lhs),
        };
        let part = match key {
            "__ns" => NamePart::Namespace,
            "__node" | "__name" => NamePart::Node,
            _ => {
                self.remaps.push(RemapRule::parse(rule)?);
                return Ok(());
            }
        };
        if let Some(node) = &node {
            super::names::validate_node_name(node)?;
        }
        match part {
            NamePart::Namespace => {
                // Checked as NodeIdentity::new will use it.
                let ns = if to.starts_with('/') {
                    to.to_string()
                } else {
                    format!("/{to}")
                };
                super::names::validate_namespace(&ns)?;
            }
            NamePart::Node => super::names::validate_node_name(to)?,
        }
        self.name_overrides.push(NameOverride {
            node,
            part,
            value: to.to_string(),
        });
        Ok(())
    }

    fn push_param(&mut self, arg: &str) -> Result<(), RosArgsError> {
        let invalid = |reason| RosArgsError::InvalidParam {
            arg: arg.to_string(),
            reason,
        };
        let (name, text) = arg.split_once(":=").ok_or_else(|| invalid("no ':='"))?;
        if name.is_empty() || name.split('.').any(str::is_empty) {
            return Err(invalid("empty name"));
        }
        let value = ParamValue::parse_yaml(text).ok_or_else(|| {
            invalid("the value must be a YAML bool, integer, double, string or list of strings")
        })?;
        self.params.push((name.to_string(), value));
        Ok(())
    }

    /// The node's identity: its default namespace and name, unless a `__ns` / `__node`
    /// rule that applies to `default_name` replaces them.
    pub fn node_identity(
        &self,
        default_namespace: &str,
        default_name: &str,
    ) -> Result<NodeIdentity, NameError> {
        let pick = |part: NamePart, default: &str| -> String {
            self.name_overrides
                .iter()
                .find(|o| o.part == part && o.node.as_deref().is_none_or(|n| n == default_name))
                .map_or_else(|| default.to_string(), |o| o.value.clone())
        };
        NodeIdentity::new(
            &pick(NamePart::Namespace, default_namespace),
            &pick(NamePart::Node, default_name),
        )
    }

    /// A resolver of `node`'s topic names with these remapping rules.
    pub fn name_resolver(&self, node: NodeIdentity) -> NameResolver {
        NameResolver::new(node, self.remaps.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(line: &str) -> Result<RosArgs, RosArgsError> {
        RosArgs::parse(line.split_whitespace())
    }

    #[test]
    fn program_args_surround_the_ros_section() {
        let args =
            parse("camrl_nav --model m.safetensors --ros-args -r a:=b -- --verbose").expect("args");
        assert_eq!(
            args.program_args,
            ["camrl_nav", "--model", "m.safetensors", "--verbose"]
        );
        assert_eq!(args.remaps.len(), 1);
        let args = parse("camrl_nav -x").expect("no section");
        assert_eq!(args.program_args, ["camrl_nav", "-x"]);
        assert_eq!(
            args,
            RosArgs {
                program_args: args.program_args.clone(),
                ..Default::default()
            }
        );
    }

    #[test]
    fn the_full_subset_parses() {
        let args = parse(
            "nav --ros-args -r cmd_vel:=/base/cmd_vel --remap nav:odom:=odom2 -r __ns:=/robot1 \
             -r __node:=nav2 -p max_speed:=0.8 --param frames:=[odom,map] -p n:=3 \
             --params-file a.yaml --params-file b.yaml --log-level debug --disable-rosout-logs \
             --ros-args -p flag:=true",
        )
        .expect("args");
        assert_eq!(args.program_args, ["nav"]);
        assert!(args.disable_rosout);
        assert!(
            !parse("nav --ros-args --disable-rosout-logs --enable-rosout-logs")
                .expect("args")
                .disable_rosout
        );
        assert_eq!(args.remaps[0].to_string(), "cmd_vel:=/base/cmd_vel");
        assert_eq!(args.remaps[1].node.as_deref(), Some("nav"));
        assert_eq!(
            args.params,
            vec![
                ("max_speed".to_string(), ParamValue::Double(0.8)),
                (
                    "frames".to_string(),
                    ParamValue::StringArray(vec!["odom".into(), "map".into()])
                ),
                ("n".to_string(), ParamValue::Int(3)),
                ("flag".to_string(), ParamValue::Bool(true)),
            ]
        );
        assert_eq!(
            args.params_files,
            [PathBuf::from("a.yaml"), PathBuf::from("b.yaml")]
        );
        assert_eq!(args.log_levels, ["debug"]);
        let id = args.node_identity("/", "nav").expect("identity");
        assert_eq!(id.fully_qualified_name(), "/robot1/nav2");
    }

    #[test]
    fn name_overrides_apply_to_their_node_only() {
        let args = parse("x --ros-args -r other:__ns:=/o -r nav:__node:=renamed -r __ns:=robot1")
            .expect("args");
        assert_eq!(
            args.node_identity("/", "nav").expect("id").to_string(),
            "/robot1/renamed"
        );
        assert_eq!(
            args.node_identity("/", "other").expect("id").to_string(),
            "/o/other"
        );
        assert_eq!(
            parse("x")
                .expect("a")
                .node_identity("/d", "n")
                .expect("id")
                .to_string(),
            "/d/n"
        );
    }

    #[test]
    fn remaps_from_args_resolve_names() {
        let args = parse("x --ros-args -r __ns:=/robot1 -r cmd_vel:=/base/cmd_vel").expect("a");
        let resolver = args.name_resolver(args.node_identity("/", "nav").expect("id"));
        assert_eq!(
            resolver.resolve("cmd_vel").expect("t").as_str(),
            "/base/cmd_vel"
        );
        assert_eq!(
            resolver.resolve("odom").expect("t").as_str(),
            "/robot1/odom"
        );
    }

    #[test]
    fn bad_arguments_give_clear_errors() {
        assert!(matches!(
            parse("x --ros-args --enclave /e"),
            Err(RosArgsError::UnknownFlag { flag }) if flag == "--enclave"
        ));
        assert!(matches!(
            parse("x --ros-args -r"),
            Err(RosArgsError::MissingValue { flag }) if flag == "-r"
        ));
        assert!(matches!(
            parse("x --ros-args stray"),
            Err(RosArgsError::UnexpectedArgument { .. })
        ));
        assert!(matches!(
            parse("x --ros-args -p novalue"),
            Err(RosArgsError::InvalidParam { .. })
        ));
        assert!(matches!(
            parse("x --ros-args -p a:="),
            Err(RosArgsError::InvalidParam { .. })
        ));
        assert!(matches!(
            parse("x --ros-args -p :=1"),
            Err(RosArgsError::InvalidParam { .. })
        ));
        assert!(matches!(
            parse("x --ros-args -r a-b:=c"),
            Err(RosArgsError::Name(_))
        ));
        assert!(matches!(
            parse("x --ros-args -r __ns:=/a//b"),
            Err(RosArgsError::Name(_))
        ));
        assert!(matches!(
            parse("x --ros-args -r __node:=9x"),
            Err(RosArgsError::Name(_))
        ));
        let msg = parse("x --ros-args --bogus")
            .expect_err("bogus")
            .to_string();
        assert!(
            msg.contains("--bogus") && msg.contains("--params-file"),
            "{msg}"
        );
    }
}
