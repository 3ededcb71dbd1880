//! A [`ParamSet`] as text: the start-up log line per parameter ([`describe_params`]) and a
//! ROS parameter file ([`params_yaml`], what `ros2 param dump` prints and `--print-params`
//! shows), which `--params-file` reads back to the same values.

use std::fmt;

use super::{ParamSet, ParamValue};

/// Every parameter as `name = value (source)`, one per line, sorted by name: the "full
/// configuration once at start-up" log.
pub fn describe_params(params: &ParamSet) -> String {
    let mut out = String::new();
    for (name, value) in params.iter() {
        let source = params
            .source(name)
            .map_or_else(String::new, ToString::to_string);
        out.push_str(&format!("  {name} = {value} ({source})\n"));
    }
    out
}

/// The parameters as a ROS parameter file for `node_fqn` (what `ros2 param dump` prints):
/// feeding it back with `--params-file` reproduces them.
pub fn params_yaml(params: &ParamSet, node_fqn: &str) -> String {
    let mut out = format!("{node_fqn}:\n  ros__parameters:\n");
    for (name, value) in params.iter() {
        out.push_str(&format!("    {name}: {}\n", YamlValue(value)));
    }
    out
}

/// A parameter value in YAML syntax.
struct YamlValue<'a>(&'a ParamValue);

impl fmt::Display for YamlValue<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            ParamValue::Double(d) if d.is_nan() => f.write_str(".nan"),
            ParamValue::Double(d) if d.is_infinite() => {
                f.write_str(if *d > 0.0 { ".inf" } else { "-.inf" })
            }
            // `{:?}` keeps a `.0`, so the YAML type stays double.
            ParamValue::Double(d) => write!(f, "{d:?}"),
            ParamValue::String(s) => write!(f, "{}", yaml_string(s)),
            ParamValue::StringArray(items) => {
                let items: Vec<String> = items.iter().map(|s| yaml_string(s)).collect();
                write!(f, "[{}]", items.join(", "))
            }
            other => write!(f, "{other}"),
        }
    }
}

/// A YAML single-quoted string (only `'` needs escaping, by doubling).
fn yaml_string(s: &str) -> String {
    format!("'{}'", s.replace('\'', "''"))
}
