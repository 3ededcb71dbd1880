//! Arguments shared by several subcommands, and building a policy by name.

use anyhow::{bail, Context, Result};
use camrl::eval::parse_phase;
use camrl::nav::NavConfig;
use camrl::policy::nets::NetKind;
use camrl::policy::{
    CollisionPrediction, HumanPrediction, Limited, Oracle, OracleConfig, PolicyModel,
    VelocityLimits,
};
use camrl::sim::{
    case_seed, scenario, OrcaParams, OrcaRobot, Phase, Preset, RobotPolicy, ScenarioKind,
    SimConfig, World,
};
use clap::Args;
use std::path::PathBuf;

/// Where the episodes happen.
#[derive(Args, Debug, Clone)]
pub struct WorldArgs {
    /// Crossing scenario: `circle` or `square`.
    #[arg(long, default_value = "circle")]
    pub scenario: ScenarioKind,
    /// Number of humans.
    #[arg(long, default_value_t = 10)]
    pub humans: usize,
    /// Preset: `paper` (the CAM-RL paper) or `crowdnav` (CrowdNav's defaults and test cases).
    #[arg(long, default_value = "paper")]
    pub preset: Preset,
    /// Humans react to the robot (default: the robot is invisible to them).
    #[arg(long)]
    pub visible: bool,
}

impl WorldArgs {
    /// The simulator configuration these arguments describe.
    pub fn sim_config(&self) -> SimConfig {
        let mut cfg = SimConfig::preset(self.preset);
        cfg.robot_visible = self.visible;
        cfg
    }
}

/// Which one case: a case index of a case set, or a seed.
#[derive(Args, Debug, Clone)]
pub struct CaseArgs {
    /// Scenario seed (overrides `--case`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Case index within `--phase` (seed 1000 + i for test cases).
    #[arg(long, default_value_t = 0)]
    pub case: usize,
    /// Case set of `--case`.
    #[arg(long, default_value = "test", value_parser = parse_phase)]
    pub phase: Phase,
}

impl CaseArgs {
    /// The scenario seed of the case.
    pub fn seed(&self) -> u64 {
        self.seed
            .unwrap_or_else(|| case_seed(self.phase, self.case))
    }
}

/// One episode: where, which policy, which case (`camrl sim`, `camrl record-sim`).
#[derive(Args, Debug, Clone)]
pub struct EpisodeArgs {
    #[command(flatten)]
    pub world: WorldArgs,
    #[command(flatten)]
    pub policy: PolicyArgs,
    #[command(flatten)]
    pub case: CaseArgs,
}

/// An episode ready to run: its simulator configuration, seed, world and policy.
pub struct Episode {
    /// The simulator configuration.
    pub cfg: SimConfig,
    /// The scenario seed.
    pub seed: u64,
    /// The generated world of the case.
    pub world: World,
    /// The robot's policy.
    pub policy: Box<dyn RobotPolicy>,
}

impl EpisodeArgs {
    /// Generates the case's world and builds the policy.
    pub fn start(&self) -> Result<Episode> {
        let cfg = self.world.sim_config();
        let seed = self.case.seed();
        let world = scenario::generate(self.world.scenario, &cfg, self.world.humans, seed);
        let policy = self.policy.build(&cfg)?;
        Ok(Episode {
            cfg,
            seed,
            world,
            policy,
        })
    }
}

/// The learned policies, each read from a model file.
pub const LEARNED_POLICIES: [&str; 4] = ["cam_rl", "sarl", "lstm_rl", "cadrl"];

/// Which policy drives the robot.
#[derive(Args, Debug, Clone)]
pub struct PolicyArgs {
    /// Policy: `orca`, `oracle` (plans through the humans' known future: a reference, valid
    /// only with an invisible robot) or a learned one (`cam_rl`, `sarl`, `lstm_rl`, `cadrl`)
    /// with `--model`.
    #[arg(long, default_value = "orca")]
    pub policy: String,
    /// Model file (safetensors) of a learned policy.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// ORCA robot's safety space, m.
    #[arg(long, default_value_t = 0.0)]
    pub safety_space: f64,
    /// The robot as deployed: camrl_nav's speed cap and acceleration limit from this node
    /// parameter file (e.g. `params/camrl_nav.yaml`), in a learned policy's lookahead and on
    /// every command, as the node applies them.
    #[arg(long, value_name = "FILE")]
    pub nav_params: Option<PathBuf>,
    /// Learned policies: the lookahead sees the simulator's exact next human states
    /// (CrowdNav's `query_env = true`, which its tests use; a robot cannot: default off).
    #[arg(long)]
    pub forecast: bool,
    /// Learned policies: score an action whose predicted step ends the episode (collision,
    /// goal) by its reward alone, without γ̄·V of the state after it (overrides the model's).
    #[arg(long)]
    pub no_value_after_terminal: bool,
    /// Learned policies: the lookahead pays the goal before the discomfort (CrowdNav's order
    /// of eq. 5; overrides the model's).
    #[arg(long)]
    pub goal_first: bool,
    /// Learned policies: rule out actions that, held, would touch a human within this many
    /// seconds while another action stays clear (overrides the model's; 0 = off).
    #[arg(long, value_name = "SECONDS")]
    pub collision_horizon: Option<f64>,
    /// Learned policies: the collision horizon's clearance from every human, m (overrides the
    /// model's).
    #[arg(long, value_name = "METRES")]
    pub collision_margin: Option<f64>,
    /// Learned policies: how the collision horizon moves the humans: `constant_velocity`,
    /// `orca` (ORCA among themselves) or `both` (clear of both paths) (overrides the model's).
    #[arg(long, value_name = "PREDICTION", value_parser = parse_collision_prediction)]
    pub collision_prediction: Option<CollisionPrediction>,
    /// Learned policies: the human speed at and above which the collision margin applies in
    /// full, m/s; slower humans get a proportionally smaller one (overrides the model's;
    /// 0 = every human the full margin).
    #[arg(long, value_name = "M/S")]
    pub collision_margin_speed: Option<f64>,
    /// Learned policies: above `--collision-margin-speed` the margin keeps growing with a
    /// human's speed, up to this many metres (overrides the model's; 0 = capped at the
    /// collision margin).
    #[arg(long, value_name = "METRES")]
    pub collision_margin_max: Option<f64>,
    /// Learned policies: check each held action only until it would reach the goal
    /// (overrides the model's).
    #[arg(long)]
    pub collision_until_goal: bool,
    /// Learned policies: take the action nearest the straight line to the goal when, held,
    /// it stays clear of every human's predicted path up to the goal (overrides the model's).
    #[arg(long)]
    pub direct_when_clear: bool,
    /// Learned policies: at the first decision, step away from any human within this many
    /// metres of the robot's surface (overrides the model's; 0 = off).
    #[arg(long, value_name = "METRES")]
    pub start_escape: Option<f64>,
    /// Learned policies: the start escape steps across each near human's line through the
    /// robot's start, not only away from the human (overrides the model's).
    #[arg(long)]
    pub start_escape_across: bool,
    /// Learned policies: the collision horizon also checks each human speeding up along its
    /// heading at the rate seen since the last decision, up to this speed, m/s (overrides the
    /// model's; 0 = off).
    #[arg(long, value_name = "M/S")]
    pub collision_acceleration_cap: Option<f64>,
}

/// `--collision-prediction`'s value, by its YAML name.
fn parse_collision_prediction(s: &str) -> Result<CollisionPrediction, String> {
    serde_yaml_ng::from_str(s)
        .map_err(|_| format!("`{s}`: expected constant_velocity, orca or both"))
}

impl Default for PolicyArgs {
    /// ORCA with no safety space and nothing overridden: what the flags give when left out.
    fn default() -> Self {
        PolicyArgs {
            policy: "orca".into(),
            model: None,
            safety_space: 0.0,
            nav_params: None,
            forecast: false,
            no_value_after_terminal: false,
            goal_first: false,
            collision_horizon: None,
            collision_margin: None,
            collision_prediction: None,
            collision_margin_speed: None,
            collision_margin_max: None,
            collision_until_goal: false,
            direct_when_clear: false,
            start_escape: None,
            start_escape_across: false,
            collision_acceleration_cap: None,
        }
    }
}

impl PolicyArgs {
    /// Reads what the policy needs from disk, once: the model file of a learned policy and
    /// the node parameter file of `--nav-params`; [`PreparedPolicy::build`] then makes
    /// instances (one per worker thread) without reading them again.
    pub fn prepare(&self, cfg: &SimConfig) -> Result<PreparedPolicy> {
        self.prepare_with(cfg, None)
    }

    /// [`PolicyArgs::prepare`] with the model file already read (`camrl replay` reads it to
    /// learn the policy's name).
    pub fn prepare_with(
        &self,
        cfg: &SimConfig,
        loaded: Option<PolicyModel>,
    ) -> Result<PreparedPolicy> {
        let limits = match &self.nav_params {
            None => None,
            Some(path) => {
                let nav = nav_config_from_params_file(path)?;
                Some(VelocityLimits {
                    max_speed: nav.max_speed,
                    max_accel: nav.max_accel,
                })
            }
        };
        let model = match self.policy.as_str() {
            "orca" | "oracle" => None,
            p if LEARNED_POLICIES.contains(&p) => {
                let Some(path) = &self.model else {
                    bail!("policy `{}` needs --model FILE (a trained model, e.g. models/cam_rl.safetensors)", self.policy)
                };
                let model = match loaded {
                    Some(model) => model,
                    None => PolicyModel::load(path)
                        .with_context(|| format!("loading {}", path.display()))?,
                };
                let kind = architecture_name(model.architecture())?;
                if kind != self.policy {
                    bail!(
                        "{} holds a `{kind}` network, not `{}`",
                        path.display(),
                        self.policy
                    );
                }
                Some(model)
            }
            other => {
                bail!("unknown policy `{other}` (expected orca, oracle, cam_rl, sarl, lstm_rl or cadrl)")
            }
        };
        Ok(PreparedPolicy {
            args: self.clone(),
            orca: cfg.orca,
            limits,
            model,
        })
    }

    /// One instance of the policy, for a caller that needs just one.
    pub fn build(&self, cfg: &SimConfig) -> Result<Box<dyn RobotPolicy>> {
        self.prepare(cfg)?.build()
    }

    /// The name used in tables and file names (`_forecast` added with `--forecast`,
    /// `_deployed` with `--nav-params`).
    pub fn display_name(&self) -> String {
        let mut name = self.policy.clone();
        if self.forecast && LEARNED_POLICIES.contains(&self.policy.as_str()) {
            name.push_str("_forecast");
        }
        if let Some(h) = self.collision_horizon.filter(|h| *h > 0.0) {
            name.push_str(&format!("_horizon{h}s"));
        }
        if let Some(m) = self.collision_margin.filter(|m| *m > 0.0) {
            name.push_str(&format!("_margin{m}m"));
        }
        match self.collision_prediction {
            Some(CollisionPrediction::Orca) => name.push_str("_orca"),
            Some(CollisionPrediction::Both) => name.push_str("_cv+orca"),
            _ => {}
        }
        if let Some(s) = self.collision_margin_speed.filter(|s| *s > 0.0) {
            name.push_str(&format!("_marginspeed{s}"));
        }
        if let Some(m) = self.collision_margin_max.filter(|m| *m > 0.0) {
            name.push_str(&format!("_marginmax{m}m"));
        }
        if self.collision_until_goal {
            name.push_str("_untilgoal");
        }
        if self.direct_when_clear {
            name.push_str("_direct");
        }
        if let Some(d) = self.start_escape.filter(|d| *d > 0.0) {
            name.push_str(&format!("_escape{d}m"));
        }
        if self.start_escape_across {
            name.push_str("_across");
        }
        if let Some(c) = self.collision_acceleration_cap.filter(|c| *c > 0.0) {
            name.push_str(&format!("_speedingup{c}"));
        }
        if self.nav_params.is_some() {
            name.push_str("_deployed");
        }
        name
    }
}

/// The name of an architecture as the CLI spells it (`cam_rl`, `sarl`, `lstm_rl`, `cadrl`).
pub fn architecture_name(kind: NetKind) -> Result<String> {
    Ok(serde_json::to_value(kind)?
        .as_str()
        .unwrap_or_default()
        .to_string())
}

/// A policy whose files were read ([`PolicyArgs::prepare`]): builds identical instances.
#[derive(Debug)]
pub struct PreparedPolicy {
    args: PolicyArgs,
    orca: OrcaParams,
    limits: Option<VelocityLimits>,
    model: Option<PolicyModel>,
}

impl PreparedPolicy {
    /// One instance (call once per worker thread; a learned policy gets its own copy of the
    /// weights). With `--nav-params` a learned policy's lookahead also gets the node's limits
    /// (as `camrl_nav` builds it), and every policy's commands go through the navigator's
    /// limiter.
    pub fn build(&self) -> Result<Box<dyn RobotPolicy>> {
        let policy = self.build_raw()?;
        match (self.limits, &self.args.nav_params) {
            (Some(limits), Some(path)) => Ok(Box::new(
                Limited::new(policy, limits)
                    .with_context(|| format!("the navigator limits of {}", path.display()))?,
            )),
            _ => Ok(policy),
        }
    }

    fn build_raw(&self) -> Result<Box<dyn RobotPolicy>> {
        let a = &self.args;
        match (a.policy.as_str(), &self.model) {
            ("orca", _) => Ok(Box::new(OrcaRobot::new(OrcaParams {
                safety_space: a.safety_space,
                ..self.orca
            }))),
            // With --nav-params the oracle plans within the base's limits: the reference for
            // the robot as deployed.
            ("oracle", _) => Ok(Box::new(Oracle::new(OracleConfig {
                limits: self.limits,
                ..OracleConfig::default()
            }))),
            (_, Some(model)) => {
                let mut policy = model
                    .policy()
                    .with_context(|| format!("loading {}", model.path().display()))?;
                if a.forecast {
                    policy.set_human_prediction(HumanPrediction::Simulator);
                }
                if a.no_value_after_terminal {
                    policy.set_value_after_terminal(false);
                }
                if a.goal_first {
                    policy.set_goal_first(true);
                }
                if let Some(h) = a.collision_horizon {
                    policy.set_collision_horizon(h)?;
                }
                if let Some(m) = a.collision_margin {
                    policy.set_collision_margin(m)?;
                }
                if let Some(p) = a.collision_prediction {
                    policy.set_collision_prediction(p);
                }
                if let Some(s) = a.collision_margin_speed {
                    policy.set_collision_margin_speed(s)?;
                }
                if let Some(m) = a.collision_margin_max {
                    policy.set_collision_margin_max(m)?;
                }
                if a.collision_until_goal {
                    policy.set_collision_until_goal(true);
                }
                if a.direct_when_clear {
                    policy.set_direct_when_clear(true);
                }
                if let Some(d) = a.start_escape {
                    policy.set_start_escape(d)?;
                }
                if a.start_escape_across {
                    policy.set_start_escape_across(true);
                }
                if let Some(c) = a.collision_acceleration_cap {
                    policy.set_collision_acceleration_cap(c)?;
                }
                policy.set_robot_limits(self.limits)?;
                Ok(Box::new(policy))
            }
            (other, None) => bail!("policy `{other}` has no model (prepare it first)"),
        }
    }

    /// The name used in tables and file names ([`PolicyArgs::display_name`]).
    pub fn display_name(&self) -> String {
        self.args.display_name()
    }

    /// The policy's name (`cam_rl`, `orca`, …), without the suffixes of [`Self::display_name`].
    pub fn policy_name(&self) -> &str {
        &self.args.policy
    }
}

/// camrl_nav's navigation configuration from a node parameter file, as the node reads it
/// (defaults < the file's `/**` and `camrl_nav` sections).
#[cfg(feature = "ros")]
pub fn nav_config_from_params_file(path: &std::path::Path) -> Result<NavConfig> {
    use camrl::nodes::nav::{NavNodeConfig, NAV_PARAMS, NODE_NAME};
    use camrl::ros::ParamSet;
    let fqn = format!("/{NODE_NAME}");
    let set = ParamSet::load(NAV_PARAMS, &fqn, &[path.to_path_buf()], &[])
        .with_context(|| format!("reading {}", path.display()))?;
    let cfg = NavNodeConfig::try_from(&set).with_context(|| format!("{}", path.display()))?;
    Ok(cfg.nav)
}

/// Without the `ros` feature there is no parameter-file reader.
#[cfg(not(feature = "ros"))]
pub fn nav_config_from_params_file(path: &std::path::Path) -> Result<NavConfig> {
    bail!(
        "--nav-params {} needs camrl built with the `ros` feature",
        path.display()
    )
}
