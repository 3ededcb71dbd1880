//! What `camrl_nav` needs before it touches DDS: its identity, resolved topics, merged
//! parameters and validated configuration ([`NavNodeSetup`]), the errors that keep it from
//! starting ([`NavNodeError`]), and the robot policy ([`build_policy`]).
//!
//! Kept apart from the DDS wiring (`node.rs`) because `--print-params`, bag replay and the
//! tests build a setup without any participant: everything here is plain data and can fail
//! only with a typed error (exit status 2 in the binary).

use std::path::Path;

use super::params::{InputFormat, NavNodeConfig, NavParamsError, NavPolicyChoice, NAV_PARAMS};
use crate::nav::ConfigError;
use crate::policy::{
    load_policy, LoadPolicyError, LookaheadConfigError, ModelError, VelocityLimits,
};
use crate::ros::lifecycle::LifecycleNames;
use crate::ros::startup::NodeSetup;
use crate::ros::{
    NameError, NameResolver, NodeIdentity, ParamError, ParamSet, ParamValue, ParticipantError,
    RosArgs, RosArgsError, TopicName, CLOCK_TOPIC,
};
use crate::sim::{OrcaParams, OrcaRobot, Preset, RobotPolicy, SimConfig};

/// The node's default base name.
pub const NODE_NAME: &str = "camrl_nav";
/// Why the node could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NavNodeError {
    /// Bad `--ros-args`.
    #[error(transparent)]
    Args(#[from] RosArgsError),
    /// An invalid node or topic name.
    #[error(transparent)]
    Name(#[from] NameError),
    /// The parameters are invalid.
    #[error(transparent)]
    Params(#[from] NavParamsError),
    /// The model file cannot be used (the error names the file).
    #[error("cannot load the model: {0}")]
    Model(ModelError),
    /// The lookahead rejected its configuration.
    #[error("cannot build the learned policy: {0}")]
    Lookahead(LookaheadConfigError),
    /// The navigator rejected its configuration.
    #[error("invalid navigation configuration: {0}")]
    Nav(ConfigError),
    /// DDS set-up failed.
    #[error(transparent)]
    Participant(#[from] ParticipantError),
    /// The spinner could not be created.
    #[error("cannot create the node's spinner: {0}")]
    Spinner(String),
    /// Not called from inside a tokio runtime.
    #[error("NavNode::start must run inside a tokio runtime")]
    NoRuntime,
    /// The control thread could not be spawned.
    #[error("cannot spawn the control thread: {0}")]
    Thread(std::io::Error),
}

// Detail goes into the messages above, not a `source` chain, so that `{e}` says it all and
// `{e:#}` does not repeat it.
impl From<LookaheadConfigError> for NavNodeError {
    fn from(e: LookaheadConfigError) -> Self {
        NavNodeError::Lookahead(e)
    }
}

impl From<ConfigError> for NavNodeError {
    fn from(e: ConfigError) -> Self {
        NavNodeError::Nav(e)
    }
}

impl From<std::io::Error> for NavNodeError {
    fn from(e: std::io::Error) -> Self {
        NavNodeError::Thread(e)
    }
}

impl From<ParamError> for NavNodeError {
    fn from(e: ParamError) -> Self {
        NavNodeError::Params(NavParamsError::Param(e))
    }
}

/// The resolved topics of the node (absolute names, after remapping).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NavTopics {
    /// `humans` or `people`, by `input_format`.
    pub humans: TopicName,
    /// `odom`.
    pub odom: TopicName,
    /// `goal_pose`.
    pub goal_pose: TopicName,
    /// `navigate_to_pose` (the action's name; its topics and services lie below it).
    pub navigate_to_pose: TopicName,
    /// `/clock`.
    pub clock: TopicName,
    /// `cmd_vel`.
    pub cmd_vel: TopicName,
    /// `~/markers`.
    pub markers: TopicName,
    /// `/diagnostics`.
    pub diagnostics: TopicName,
    /// `/tf`.
    pub tf: TopicName,
    /// `/tf_static`.
    pub tf_static: TopicName,
    /// The managed-node services and `~/transition_event`.
    pub lifecycle: LifecycleNames,
}

impl NavTopics {
    /// Resolves every topic with `names`.
    pub fn resolve(names: &NameResolver, format: InputFormat) -> Result<Self, NameError> {
        Ok(NavTopics {
            humans: names.resolve(format.topic())?,
            odom: names.resolve("odom")?,
            goal_pose: names.resolve("goal_pose")?,
            navigate_to_pose: names.resolve("navigate_to_pose")?,
            clock: names.resolve(CLOCK_TOPIC)?,
            cmd_vel: names.resolve("cmd_vel")?,
            markers: names.resolve("~/markers")?,
            diagnostics: names.resolve("/diagnostics")?,
            tf: names.resolve("/tf")?,
            tf_static: names.resolve("/tf_static")?,
            lifecycle: LifecycleNames::resolve(names)?,
        })
    }
}

/// Everything the node needs before touching DDS: identity, topics, parameters, config.
#[derive(Debug, Clone)]
pub struct NavNodeSetup {
    /// Namespace and name.
    pub identity: NodeIdentity,
    /// The resolved topics.
    pub topics: NavTopics,
    /// The merged parameters (declared on the node).
    pub params: ParamSet,
    /// The validated configuration of `params`.
    pub config: NavNodeConfig,
    /// Publish this program's log records on `/rosout` (rcl's default; off with
    /// `--disable-rosout-logs`, and for in-process nodes, which have no such logger).
    pub rosout: bool,
}

impl NavNodeSetup {
    /// From parsed `--ros-args`: `__ns`/`__node`, remapping, `--params-file` and `-p`
    /// (default name [`NODE_NAME`] in `/`).
    pub fn from_ros_args(args: &RosArgs) -> Result<Self, NavNodeError> {
        let identity = args.node_identity("/", NODE_NAME)?;
        let params = ParamSet::load(
            NAV_PARAMS,
            &identity.fully_qualified_name(),
            &args.params_files,
            &args.params,
        )?;
        let mut setup = Self::new(args.name_resolver(identity), params)?;
        setup.rosout = !args.disable_rosout;
        Ok(setup)
    }

    /// From a resolver (identity and remapping) and a parameter set of [`NAV_PARAMS`].
    pub fn new(names: NameResolver, params: ParamSet) -> Result<Self, NavNodeError> {
        let config = NavNodeConfig::try_from(&params)?;
        Ok(NavNodeSetup {
            identity: names.node().clone(),
            topics: NavTopics::resolve(&names, config.input_format)?,
            params,
            config,
            rosout: false,
        })
    }

    /// A node `name` in `namespace` without remapping, with the table's defaults and
    /// `overrides`: the in-process form tests and benchmarks use.
    pub fn with_overrides(
        namespace: &str,
        name: &str,
        overrides: &[(&str, ParamValue)],
    ) -> Result<Self, NavNodeError> {
        let identity = NodeIdentity::new(namespace, name)?;
        let params = super::params::params_with(overrides)?;
        Self::new(NameResolver::new(identity, Vec::new()), params)
    }
}

impl NodeSetup for NavNodeSetup {
    const NODE_NAME: &'static str = NODE_NAME;
    const PARAMS: &'static [crate::ros::ParamSpec] = NAV_PARAMS;
    type Error = NavNodeError;

    fn from_ros_args(args: &RosArgs) -> Result<Self, NavNodeError> {
        NavNodeSetup::from_ros_args(args)
    }

    fn identity(&self) -> &NodeIdentity {
        &self.identity
    }

    fn params(&self) -> &ParamSet {
        &self.params
    }
}

/// The robot policy of `choice`: the model file's network in the one-step lookahead (with
/// the lookahead the file records, and `nav`'s speed and acceleration limits, so that it only
/// proposes velocities the base can reach), or ORCA (RVO2 parameters of the `paper` preset,
/// no safety space).
pub fn build_policy(
    choice: &NavPolicyChoice,
    nav: &crate::nav::NavConfig,
) -> Result<Box<dyn RobotPolicy>, NavNodeError> {
    match choice {
        NavPolicyChoice::Orca => {
            let orca = SimConfig::preset(Preset::Paper).orca;
            Ok(Box::new(OrcaRobot::new(OrcaParams {
                safety_space: 0.0,
                ..orca
            })))
        }
        NavPolicyChoice::Learned { model_path } => learned_policy(model_path, nav),
    }
}

fn learned_policy(
    path: &Path,
    nav: &crate::nav::NavConfig,
) -> Result<Box<dyn RobotPolicy>, NavNodeError> {
    let (mut policy, meta) = load_policy(path).map_err(|e| match e {
        LoadPolicyError::Lookahead { source, .. } => NavNodeError::Lookahead(source),
        LoadPolicyError::Model(e) => NavNodeError::Model(e),
    })?;
    log::info!(
        "model {}: {:?}, preset {:?}, scenario {:?}, {} humans, {} IL + {} RL episodes, commit {:?}",
        path.display(),
        meta.architecture,
        meta.preset,
        meta.scenario,
        meta.n_humans,
        meta.il_episodes,
        meta.rl_episodes,
        meta.git_commit
    );
    policy
        .set_robot_limits(Some(VelocityLimits {
            max_speed: nav.max_speed,
            max_accel: nav.max_accel,
        }))
        .map_err(NavNodeError::Lookahead)?;
    Ok(Box::new(policy))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topics_resolve_in_the_namespace_without_remapping() {
        let args =
            RosArgs::parse(["camrl_nav", "--ros-args", "-r", "__ns:=/robot1"]).expect("args");
        let setup = NavNodeSetup::from_ros_args(&args).expect("setup");
        let t = &setup.topics;
        assert_eq!(t.cmd_vel.as_str(), "/robot1/cmd_vel");
        assert_eq!(t.humans.as_str(), "/robot1/humans");
        assert_eq!(t.odom.as_str(), "/robot1/odom");
        assert_eq!(t.goal_pose.as_str(), "/robot1/goal_pose");
        assert_eq!(t.navigate_to_pose.as_str(), "/robot1/navigate_to_pose");
        assert_eq!(t.markers.as_str(), "/robot1/camrl_nav/markers");
        assert_eq!(t.diagnostics.as_str(), "/diagnostics");
        assert_eq!(setup.identity.fully_qualified_name(), "/robot1/camrl_nav");
        let args = RosArgs::parse([
            "camrl_nav",
            "--ros-args",
            "-p",
            "input_format:=people",
            "-r",
            "__node:=nav2",
        ])
        .expect("args");
        let setup = NavNodeSetup::from_ros_args(&args).expect("setup");
        assert_eq!(setup.topics.humans.as_str(), "/people");
        assert_eq!(setup.topics.markers.as_str(), "/nav2/markers");
    }
}
