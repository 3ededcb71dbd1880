//! ROS-format parameter files (the YAML rcl reads): their `ros__parameters` sections,
//! flattened, and the matching of node keys against a node's fully qualified name.
//! `params::ParamSet` applies the sections; this file only reads them.
//!
//! 1. Parse the YAML ([`ParamError::Yaml`] names the file, line and column).
//! 2. Walk node-name keys down to each `ros__parameters` (keys may nest:
//!    `robot1: camrl_nav:` is `/robot1/camrl_nav`; a bare `camrl_nav` is `/camrl_nav`).
//! 3. Flatten nested parameter maps with `.` (`limits: {accel: 1}` → `limits.accel`).

use std::path::Path;

use serde_yaml_ng::Value as Yaml;

use super::value::ParamError;

/// One `ros__parameters` section of a file, flattened.
pub(crate) struct Section {
    /// Normalised node key, e.g. `/**` or `/robot1/camrl_nav`.
    pub(crate) node_key: String,
    /// `(name, value)` in file order.
    pub(crate) params: Vec<(String, Yaml)>,
}

/// The `ros__parameters` sections of a parameter file's text.
pub(crate) fn parse_sections(text: &str, path: &Path) -> Result<Vec<Section>, ParamError> {
    let root: Yaml = serde_yaml_ng::from_str(text).map_err(|e| ParamError::Yaml {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let layout = |key: &str, reason| ParamError::Layout {
        path: path.to_path_buf(),
        key: key.to_string(),
        reason,
    };
    let mut sections = Vec::new();
    match &root {
        Yaml::Null => return Ok(sections), // an empty file
        Yaml::Mapping(_) => {}
        _ => return Err(layout("<top>", "the top level must map node names")),
    }
    collect_sections(path, &[], &root, &mut sections)?;
    Ok(sections)
}

/// Walks node-name keys (depth-first, in file order) down to `ros__parameters`.
fn collect_sections(
    path: &Path,
    node_path: &[String],
    yaml: &Yaml,
    sections: &mut Vec<Section>,
) -> Result<(), ParamError> {
    let layout = |key: String, reason| ParamError::Layout {
        path: path.to_path_buf(),
        key,
        reason,
    };
    let Yaml::Mapping(map) = yaml else {
        return Err(layout(node_path.join("/"), "expected a mapping"));
    };
    for (k, v) in map {
        let Some(k) = k.as_str() else {
            return Err(layout(node_path.join("/"), "node keys must be strings"));
        };
        if k != "ros__parameters" {
            let mut child = node_path.to_vec();
            child.push(k.to_string());
            collect_sections(path, &child, v, sections)?;
            continue;
        }
        if node_path.is_empty() {
            return Err(layout(
                k.to_string(),
                "ros__parameters needs a node name above it",
            ));
        }
        let node_key = normalise_node_key(node_path);
        let mut params = Vec::new();
        flatten(&node_key, "", v, &mut params)
            .map_err(|key| layout(key, "ros__parameters must map names to values"))?;
        sections.push(Section { node_key, params });
    }
    Ok(())
}

/// `["robot1", "camrl_nav"]` or `["/robot1/camrl_nav"]` → `/robot1/camrl_nav`.
fn normalise_node_key(path: &[String]) -> String {
    let joined = path
        .iter()
        .map(|p| p.trim_matches('/'))
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join("/");
    format!("/{joined}")
}

/// Flattens nested maps with `.`; `Err(key)` if `yaml` is not a mapping.
fn flatten(
    node_key: &str,
    prefix: &str,
    yaml: &Yaml,
    out: &mut Vec<(String, Yaml)>,
) -> Result<(), String> {
    let Yaml::Mapping(map) = yaml else {
        return Err(format!("{node_key}.ros__parameters{prefix}"));
    };
    for (k, v) in map {
        let name = match k {
            Yaml::String(s) => s.clone(),
            other => serde_yaml_ng::to_string(other)
                .map(|s| s.trim().to_string())
                .map_err(|_| format!("{node_key}.ros__parameters{prefix}"))?,
        };
        let full = if prefix.is_empty() {
            name
        } else {
            format!("{}.{name}", &prefix[1..])
        };
        match v {
            Yaml::Mapping(_) => flatten(node_key, &format!(".{full}"), v, out)?,
            _ => out.push((full, v.clone())),
        }
    }
    Ok(())
}

/// Whether a node key (`/**`, `/*/nav`, `/robot1/nav`) matches a node's FQN.
/// `*` matches one name token, `**` any number of tokens (zero included).
pub(crate) fn node_key_matches(key: &str, node_fqn: &str) -> bool {
    fn matches(pattern: &[&str], name: &[&str]) -> bool {
        match (pattern.first(), name.first()) {
            (None, None) => true,
            (Some(&"**"), _) => {
                matches(&pattern[1..], name) || (!name.is_empty() && matches(pattern, &name[1..]))
            }
            (Some(&"*"), Some(_)) => matches(&pattern[1..], &name[1..]),
            (Some(p), Some(n)) if p == n => matches(&pattern[1..], &name[1..]),
            _ => false,
        }
    }
    let pattern: Vec<&str> = key.split('/').filter(|t| !t.is_empty()).collect();
    let name: Vec<&str> = node_fqn.split('/').filter(|t| !t.is_empty()).collect();
    matches(&pattern, &name)
}

/// What a YAML value is, for messages.
pub(crate) fn yaml_kind(yaml: &Yaml) -> &'static str {
    match yaml {
        Yaml::Null => "null",
        Yaml::Bool(_) => "bool",
        Yaml::Number(_) => "number",
        Yaml::String(_) => "string",
        Yaml::Sequence(_) => "list (of non-strings)",
        Yaml::Mapping(_) => "mapping",
        Yaml::Tagged(_) => "tagged value",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sections(text: &str) -> Result<Vec<(String, Vec<String>)>, ParamError> {
        Ok(parse_sections(text, Path::new("p.yaml"))?
            .into_iter()
            .map(|s| (s.node_key, s.params.into_iter().map(|(n, _)| n).collect()))
            .collect())
    }

    #[test]
    fn node_keys_are_normalised_and_may_nest() {
        let text =
            "/**:\n  ros__parameters: {a: 1}\nrobot1:\n  nav:\n    ros__parameters: {b: 2}\n\
                    nav:\n  ros__parameters: {c: 3}\n/r2/nav:\n  ros__parameters: {d: 4}\n";
        let got = sections(text).expect("sections");
        let keys: Vec<&str> = got.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["/**", "/robot1/nav", "/nav", "/r2/nav"]);
    }

    #[test]
    fn nested_parameter_maps_flatten_with_dots() {
        let text = "/**:\n  ros__parameters:\n    a: 1\n    limits:\n      v: 1\n      w: {x: 2}\n";
        assert_eq!(
            sections(text).expect("sections")[0].1,
            ["a", "limits.v", "limits.w.x"]
        );
    }

    #[test]
    fn globs_match_tokens() {
        assert!(node_key_matches("/**", "/camrl_nav"));
        assert!(node_key_matches("/**", "/a/b/camrl_nav"));
        assert!(node_key_matches("/**/camrl_nav", "/camrl_nav"));
        assert!(node_key_matches("/**/camrl_nav", "/a/b/camrl_nav"));
        assert!(node_key_matches("/*/camrl_nav", "/a/camrl_nav"));
        assert!(!node_key_matches("/*/camrl_nav", "/camrl_nav"));
        assert!(!node_key_matches("/a/*", "/a/b/c"));
        assert!(node_key_matches("/a/nav", "/a/nav"));
        assert!(!node_key_matches("/a/nav", "/b/nav"));
    }

    #[test]
    fn layout_errors_name_the_file_and_key() {
        for bad in [
            "- a\n",
            "/**: 3\n",
            "/**:\n  ros__parameters: 3\n",
            "ros__parameters: {a: 1}\n",
        ] {
            let err = sections(bad).expect_err(bad);
            assert!(matches!(err, ParamError::Layout { .. }), "{bad:?}: {err}");
            assert!(err.to_string().contains("p.yaml"), "{err}");
        }
        let err = sections("/**:\n  ros__parameters:\n    a: [1\n").expect_err("yaml");
        assert!(matches!(err, ParamError::Yaml { .. }) && err.to_string().contains("p.yaml"));
        assert!(sections("").expect("empty").is_empty());
    }
}
