//! ROS 2 names: validation of node names, namespaces and topic names, expansion of
//! relative and private names against the node, and remapping.
//!
//! We resolve every name ourselves and hand `ros2-client` only absolute ones, because
//! its own resolution of a relative name in the root namespace yields the DDS topic
//! `rt//name` (DESIGN §7 (1)).
//!
//! How a name is resolved ([`NameResolver::resolve`]), as `rcl` does it:
//! 1. Validate the name as written (`cmd_vel`, `/clock`, `~/markers`, `{node}/x`).
//! 2. Expand it: substitutions `{node}`, `{ns}` / `{namespace}`; `~` → `/<ns>/<node>`;
//!    relative → `<ns>/<name>`; absolute stays.
//! 3. Remap: the first rule (in command-line order) that applies to this node and whose
//!    expanded `from` equals the expanded name replaces it by its expanded `to`.
//! 4. Validate the result as a fully qualified name: a [`TopicName`], whose DDS name is
//!    `rt` + the name (`/robot1/cmd_vel` → `rt/robot1/cmd_vel`).
//!
//! Rules (design.ros2.org "Topic and Service name mapping", rmw validation): tokens are
//! ASCII letters, digits and `_`, never start with a digit; no `//`, no `__`, no trailing
//! `/`; `~` only as `~` or `~/…`; braces balanced around a known substitution. Node names
//! are letters, digits and `_`, not starting with a digit, at most 255 characters.

use std::fmt;

/// Which kind of name failed validation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NameKind {
    /// A node's base name, e.g. `camrl_nav`.
    Node,
    /// A node namespace, e.g. `/robot1`.
    Namespace,
    /// A topic name as written, relative, private or absolute.
    Topic,
    /// A fully qualified (expanded) topic name.
    FullTopic,
}

impl fmt::Display for NameKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            NameKind::Node => "node name",
            NameKind::Namespace => "namespace",
            NameKind::Topic => "topic name",
            NameKind::FullTopic => "fully qualified topic name",
        })
    }
}

/// Invalid ROS names and remapping rules.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum NameError {
    /// The name breaks a ROS 2 naming rule.
    #[error("invalid {kind} {name:?}: {reason}")]
    Invalid {
        /// What the name was meant to be.
        kind: NameKind,
        /// The name as given.
        name: String,
        /// The rule it breaks.
        reason: &'static str,
    },
    /// A `{…}` substitution other than `{node}`, `{ns}`, `{namespace}`.
    #[error("unknown substitution {{{substitution}}} in topic name {name:?}")]
    UnknownSubstitution {
        /// The name as given.
        name: String,
        /// The text between the braces.
        substitution: String,
    },
    /// A remapping rule that is not `[node:]from:=to`.
    #[error("invalid remapping rule {rule:?}: {reason}")]
    InvalidRemap {
        /// The rule as given.
        rule: String,
        /// What is wrong with it.
        reason: String,
    },
}

fn invalid(kind: NameKind, name: &str, reason: &'static str) -> NameError {
    NameError::Invalid {
        kind,
        name: name.to_string(),
        reason,
    }
}

/// Longest node name rmw accepts.
const MAX_NODE_NAME_LEN: usize = 255;

/// Checks a node base name: ASCII letters, digits, `_`; not starting with a digit.
pub fn validate_node_name(name: &str) -> Result<(), NameError> {
    let kind = NameKind::Node;
    if name.is_empty() {
        return Err(invalid(kind, name, "must not be empty"));
    }
    if name.len() > MAX_NODE_NAME_LEN {
        return Err(invalid(kind, name, "must be at most 255 characters"));
    }
    if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(invalid(
            kind,
            name,
            "may contain only ASCII letters, digits and '_'",
        ));
    }
    if name.starts_with(|c: char| c.is_ascii_digit()) {
        return Err(invalid(kind, name, "must not start with a digit"));
    }
    Ok(())
}

/// Checks the tokens of an absolute name (`/a/b`, or `/` when `allow_root`).
fn validate_absolute(kind: NameKind, name: &str, allow_root: bool) -> Result<(), NameError> {
    if name.is_empty() {
        return Err(invalid(kind, name, "must not be empty"));
    }
    let Some(rest) = name.strip_prefix('/') else {
        return Err(invalid(kind, name, "must be absolute (start with '/')"));
    };
    if rest.is_empty() {
        return if allow_root {
            Ok(())
        } else {
            Err(invalid(kind, name, "must name something below '/'"))
        };
    }
    validate_tokens(kind, name, rest)
}

/// Checks `/`-separated tokens (no leading slash).
fn validate_tokens(kind: NameKind, name: &str, tokens: &str) -> Result<(), NameError> {
    if tokens.ends_with('/') {
        return Err(invalid(kind, name, "must not end with '/'"));
    }
    if name.contains("__") {
        return Err(invalid(kind, name, "must not contain repeated '_'"));
    }
    for token in tokens.split('/') {
        if token.is_empty() {
            return Err(invalid(kind, name, "must not contain repeated '/'"));
        }
        if !token.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(invalid(
                kind,
                name,
                "tokens may contain only ASCII letters, digits and '_'",
            ));
        }
        if token.starts_with(|c: char| c.is_ascii_digit()) {
            return Err(invalid(kind, name, "tokens must not start with a digit"));
        }
    }
    Ok(())
}

/// Checks a node namespace: `/` or an absolute name such as `/robot1/base`.
pub fn validate_namespace(namespace: &str) -> Result<(), NameError> {
    validate_absolute(NameKind::Namespace, namespace, true)
}

/// Checks a fully qualified topic name such as `/robot1/cmd_vel`.
pub fn validate_full_topic_name(name: &str) -> Result<(), NameError> {
    validate_absolute(NameKind::FullTopic, name, false)
}

/// Checks a topic name as written in code or a remapping rule: relative (`cmd_vel`),
/// absolute (`/clock`), private (`~`, `~/markers`), with `{node}`/`{ns}` substitutions.
pub fn validate_topic_name(name: &str) -> Result<(), NameError> {
    let kind = NameKind::Topic;
    if name.is_empty() {
        return Err(invalid(kind, name, "must not be empty"));
    }
    if !name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || "_/~{}".contains(c))
    {
        return Err(invalid(
            kind,
            name,
            "may contain only ASCII letters, digits, '_', '/', '~', '{', '}'",
        ));
    }
    if name.starts_with(|c: char| c.is_ascii_digit()) {
        return Err(invalid(kind, name, "must not start with a digit"));
    }
    if name.len() > 1 && name.ends_with('/') {
        return Err(invalid(kind, name, "must not end with '/'"));
    }
    if name.contains("//") {
        return Err(invalid(kind, name, "must not contain repeated '/'"));
    }
    if name.contains("__") {
        return Err(invalid(kind, name, "must not contain repeated '_'"));
    }
    if let Some(pos) = name.find('~') {
        if pos != 0 || (name.len() > 1 && !name.starts_with("~/")) || name[1..].contains('~') {
            return Err(invalid(
                kind,
                name,
                "'~' may only open the name, as '~' or '~/…'",
            ));
        }
    }
    let mut open = false;
    for c in name.chars() {
        match (c, open) {
            ('{', false) => open = true,
            ('}', true) => open = false,
            ('{', true) | ('}', false) => {
                return Err(invalid(
                    kind,
                    name,
                    "braces must be balanced and not nested",
                ))
            }
            ('/', true) => return Err(invalid(kind, name, "'/' inside braces")),
            _ => {}
        }
    }
    if open {
        return Err(invalid(
            kind,
            name,
            "braces must be balanced and not nested",
        ));
    }
    Ok(())
}

/// A node's identity: validated namespace and base name.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct NodeIdentity {
    namespace: String,
    name: String,
}

impl NodeIdentity {
    /// Validates and builds the identity. A namespace without a leading `/` is taken
    /// relative to the root (`robot1` → `/robot1`), and an empty one is `/`, as rclcpp
    /// does for its node constructor.
    pub fn new(namespace: &str, name: &str) -> Result<Self, NameError> {
        let namespace = if namespace.starts_with('/') {
            namespace.to_string()
        } else {
            format!("/{namespace}")
        };
        validate_namespace(&namespace)?;
        validate_node_name(name)?;
        Ok(Self {
            namespace,
            name: name.to_string(),
        })
    }

    /// The namespace, `/` or `/a/b`.
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// The base name, e.g. `camrl_nav`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// `/<ns>/<name>`, e.g. `/robot1/camrl_nav` (or `/camrl_nav` in the root).
    pub fn fully_qualified_name(&self) -> String {
        join(&self.namespace, &self.name)
    }

    /// The `ros2-client` form of this identity.
    pub fn to_ros2_client(&self) -> Result<ros2_client::NodeName, NameError> {
        ros2_client::NodeName::new(&self.namespace, &self.name).map_err(|e| NameError::Invalid {
            kind: NameKind::Node,
            name: self.fully_qualified_name(),
            reason: match e {
                ros2_client::names::NameError::Empty => "ros2-client: empty",
                ros2_client::names::NameError::BadChar(_) => "ros2-client: bad character",
                ros2_client::names::NameError::BadSlash(..) => "ros2-client: bad '/'",
            },
        })
    }
}

impl fmt::Display for NodeIdentity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.fully_qualified_name())
    }
}

/// `prefix` (absolute, possibly `/`) joined with a relative `rest`.
fn join(prefix: &str, rest: &str) -> String {
    if prefix == "/" {
        format!("/{rest}")
    } else {
        format!("{prefix}/{rest}")
    }
}

/// A fully qualified, validated topic name such as `/robot1/cmd_vel`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TopicName(String);

impl TopicName {
    /// Validates a fully qualified name.
    pub fn new(absolute: &str) -> Result<Self, NameError> {
        validate_full_topic_name(absolute)?;
        Ok(Self(absolute.to_string()))
    }

    /// The name, starting with `/`.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// The DDS topic name: `rt` + the name (`rt/robot1/cmd_vel`, never `rt//…`).
    pub fn dds_name(&self) -> String {
        format!("rt{}", self.0)
    }

    /// The `ros2-client` form. Being absolute, `ros2-client` does not prefix it with the
    /// node namespace, so its DDS name is [`TopicName::dds_name`].
    pub fn to_ros2_client(&self) -> Result<ros2_client::Name, NameError> {
        ros2_client::Name::parse(&self.0).map_err(|_| NameError::Invalid {
            kind: NameKind::FullTopic,
            name: self.0.clone(),
            reason: "rejected by ros2-client",
        })
    }
}

impl fmt::Display for TopicName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// Expands a topic name against a node (stage 2 of the module docs), without remapping.
pub fn expand_topic_name(name: &str, node: &NodeIdentity) -> Result<TopicName, NameError> {
    validate_topic_name(name)?;
    let mut substituted = String::with_capacity(name.len());
    let mut rest = name;
    while let Some(start) = rest.find('{') {
        substituted.push_str(&rest[..start]);
        let after = &rest[start + 1..];
        // INVARIANT: validate_topic_name checked that every '{' has its '}'.
        let end = after.find('}').unwrap_or(after.len());
        let substitution = &after[..end];
        match substitution {
            "node" => substituted.push_str(node.name()),
            "ns" | "namespace" => substituted.push_str(node.namespace()),
            _ => {
                return Err(NameError::UnknownSubstitution {
                    name: name.to_string(),
                    substitution: substitution.to_string(),
                })
            }
        }
        rest = after.get(end + 1..).unwrap_or("");
    }
    substituted.push_str(rest);
    // A `{ns}` of `/` can leave `//` behind (`{ns}/x` → `//x`).
    while substituted.contains("//") {
        substituted = substituted.replace("//", "/");
    }
    let node_fqn = node.fully_qualified_name();
    let expanded = if substituted == "~" {
        node_fqn
    } else if let Some(private) = substituted.strip_prefix("~/") {
        join(&node_fqn, private)
    } else if substituted.starts_with('/') {
        substituted
    } else {
        join(node.namespace(), &substituted)
    };
    TopicName::new(&expanded)
}

/// A topic remapping rule `[node:]from:=to`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RemapRule {
    /// Only the node with this base name applies the rule; `None`: every node.
    pub node: Option<String>,
    /// The name to replace, as written (expanded against the node when matched).
    pub from: String,
    /// The replacement, as written (expanded against the node).
    pub to: String,
}

impl RemapRule {
    /// Parses `from:=to` or `node:from:=to` and validates both names. Special rules
    /// (`__ns`, `__node`) are not topic remappings: `ros_args` handles them.
    pub fn parse(rule: &str) -> Result<Self, NameError> {
        let bad = |reason: &str| NameError::InvalidRemap {
            rule: rule.to_string(),
            reason: reason.to_string(),
        };
        let (lhs, to) = rule.split_once(":=").ok_or_else(|| bad("no ':='"))?;
        let (node, from) = match lhs.split_once(':') {
            Some((node, from)) => {
                validate_node_name(node).map_err(|e| bad(&e.to_string()))?;
                (Some(node.to_string()), from)
            }
            None => (None, lhs),
        };
        if from.starts_with("__") {
            return Err(bad("special rules (__ns, __node) are not topic remappings"));
        }
        validate_topic_name(from).map_err(|e| bad(&e.to_string()))?;
        validate_topic_name(to).map_err(|e| bad(&e.to_string()))?;
        Ok(Self {
            node,
            from: from.to_string(),
            to: to.to_string(),
        })
    }

    /// Whether the rule applies to `node`.
    pub fn applies_to(&self, node: &NodeIdentity) -> bool {
        self.node.as_deref().is_none_or(|n| n == node.name())
    }
}

impl fmt::Display for RemapRule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(node) = &self.node {
            write!(f, "{node}:")?;
        }
        write!(f, "{}:={}", self.from, self.to)
    }
}

/// Resolves a node's topic names: expansion, then remapping (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NameResolver {
    node: NodeIdentity,
    remaps: Vec<RemapRule>,
}

impl NameResolver {
    /// A resolver for `node` with remapping rules in command-line order.
    pub fn new(node: NodeIdentity, remaps: Vec<RemapRule>) -> Self {
        Self { node, remaps }
    }

    /// The node whose names this resolves.
    pub fn node(&self) -> &NodeIdentity {
        &self.node
    }

    /// The fully qualified, remapped name of `name`.
    pub fn resolve(&self, name: &str) -> Result<TopicName, NameError> {
        let expanded = expand_topic_name(name, &self.node)?;
        for rule in self.remaps.iter().filter(|r| r.applies_to(&self.node)) {
            if expand_topic_name(&rule.from, &self.node)? == expanded {
                return expand_topic_name(&rule.to, &self.node);
            }
        }
        Ok(expanded)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(ns: &str, name: &str) -> NodeIdentity {
        NodeIdentity::new(ns, name).expect("valid node")
    }

    fn resolve(ns: &str, name: &str) -> String {
        expand_topic_name(name, &node(ns, "camrl_nav"))
            .expect("valid topic")
            .to_string()
    }

    #[test]
    fn relative_names_resolve_against_the_namespace() {
        assert_eq!(resolve("/robot1", "cmd_vel"), "/robot1/cmd_vel");
        assert_eq!(resolve("/", "cmd_vel"), "/cmd_vel");
        assert_eq!(resolve("/a/b", "sub/odom"), "/a/b/sub/odom");
    }

    #[test]
    fn absolute_names_stay_unchanged() {
        assert_eq!(resolve("/robot1", "/clock"), "/clock");
        assert_eq!(resolve("/", "/diagnostics"), "/diagnostics");
    }

    #[test]
    fn private_names_resolve_below_the_node() {
        assert_eq!(resolve("/robot1", "~/markers"), "/robot1/camrl_nav/markers");
        assert_eq!(resolve("/", "~/markers"), "/camrl_nav/markers");
        assert_eq!(resolve("/robot1", "~"), "/robot1/camrl_nav");
    }

    #[test]
    fn substitutions_expand_node_and_namespace() {
        assert_eq!(resolve("/r1", "{node}/debug"), "/r1/camrl_nav/debug");
        assert_eq!(resolve("/r1", "{ns}/x"), "/r1/x");
        assert_eq!(resolve("/", "{namespace}/x"), "/x");
        assert!(matches!(
            expand_topic_name("{robot}/x", &node("/", "n")),
            Err(NameError::UnknownSubstitution { .. })
        ));
    }

    #[test]
    fn dds_names_have_no_double_slash_in_the_root_namespace() {
        let n = node("/", "camrl_nav");
        let topic = expand_topic_name("cmd_vel", &n).expect("topic");
        assert_eq!(topic.dds_name(), "rt/cmd_vel");
        let ros2_node = n.to_ros2_client().expect("node name");
        let ros2_name = topic.to_ros2_client().expect("ros2-client name");
        assert_eq!(ros2_name.to_dds_name("rt", &ros2_node, ""), "rt/cmd_vel");
        let r1 = node("/robot1", "camrl_nav");
        let topic = expand_topic_name("~/markers", &r1).expect("topic");
        assert_eq!(topic.dds_name(), "rt/robot1/camrl_nav/markers");
        let dds = topic.to_ros2_client().expect("name").to_dds_name(
            "rt",
            &r1.to_ros2_client().expect("node"),
            "",
        );
        assert_eq!(dds, "rt/robot1/camrl_nav/markers");
    }

    #[test]
    fn invalid_topic_names_are_rejected() {
        for bad in [
            "", "1abc", "a//b", "a/", "a__b", "a b", "a~", "~a", "/a/~", "{node", "node}",
            "{a{b}}", "a/1b", "a-b",
        ] {
            assert!(
                expand_topic_name(bad, &node("/", "n")).is_err(),
                "{bad:?} should be invalid"
            );
        }
        for good in ["a", "_hidden", "/a/b_c", "~", "~/x", "{node}", "a1/b2"] {
            assert!(
                validate_topic_name(good).is_ok(),
                "{good:?} should be valid"
            );
        }
    }

    #[test]
    fn node_names_and_namespaces_are_validated() {
        assert!(validate_node_name("camrl_nav").is_ok());
        for bad in ["", "9lives", "a-b", "a/b", &"x".repeat(256)] {
            assert!(validate_node_name(bad).is_err(), "{bad:?}");
        }
        for good in ["/", "/robot1", "/a/b_c"] {
            assert!(validate_namespace(good).is_ok(), "{good:?}");
        }
        for bad in ["", "robot1", "/robot1/", "//a", "/1a", "/a__b", "/a-b"] {
            assert!(validate_namespace(bad).is_err(), "{bad:?}");
        }
        assert_eq!(node("robot1", "n").namespace(), "/robot1");
        assert_eq!(node("", "n").fully_qualified_name(), "/n");
        assert_eq!(node("/a/b", "n").to_string(), "/a/b/n");
    }

    #[test]
    fn remapping_applies_after_resolution_with_both_sides_resolved() {
        let rules = vec![
            RemapRule::parse("cmd_vel:=/base/cmd_vel").expect("rule"),
            RemapRule::parse("/robot1/odom:=odometry/filtered").expect("rule"),
            RemapRule::parse("other_node:humans:=/x").expect("rule"),
            RemapRule::parse("~/markers:=viz").expect("rule"),
        ];
        let r = NameResolver::new(node("/robot1", "camrl_nav"), rules);
        assert_eq!(r.resolve("cmd_vel").expect("t").as_str(), "/base/cmd_vel");
        // The rule's `from` is relative, so it also matches the written absolute name.
        assert_eq!(
            r.resolve("/robot1/cmd_vel").expect("t").as_str(),
            "/base/cmd_vel"
        );
        assert_eq!(
            r.resolve("odom").expect("t").as_str(),
            "/robot1/odometry/filtered"
        );
        // Rules for other nodes do not apply.
        assert_eq!(r.resolve("humans").expect("t").as_str(), "/robot1/humans");
        assert_eq!(r.resolve("~/markers").expect("t").as_str(), "/robot1/viz");
        assert_eq!(r.resolve("/clock").expect("t").as_str(), "/clock");
    }

    #[test]
    fn the_first_matching_remap_rule_wins() {
        let rules = vec![
            RemapRule::parse("a:=first").expect("rule"),
            RemapRule::parse("a:=second").expect("rule"),
            RemapRule::parse("camrl_nav:b:=first").expect("rule"),
            RemapRule::parse("b:=second").expect("rule"),
        ];
        let r = NameResolver::new(node("/", "camrl_nav"), rules);
        assert_eq!(r.resolve("a").expect("t").as_str(), "/first");
        assert_eq!(r.resolve("b").expect("t").as_str(), "/first");
    }

    #[test]
    fn malformed_remap_rules_are_rejected() {
        for bad in [
            "a", "a:=", ":=b", "a:=b c", "1n:a:=b", "__ns:=/x", "a:b:c:=d",
        ] {
            assert!(RemapRule::parse(bad).is_err(), "{bad:?}");
        }
        let rule = RemapRule::parse("nav:cmd_vel:=/x").expect("rule");
        assert_eq!(rule.node.as_deref(), Some("nav"));
        assert_eq!(rule.to_string(), "nav:cmd_vel:=/x");
    }
}
