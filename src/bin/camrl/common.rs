//! Arguments shared by several subcommands, and building a policy by name.

use anyhow::{bail, Context, Result};
use camrl::policy::{LookaheadConfig, LookaheadPolicy, ValueModel};
use camrl::sim::{OrcaParams, OrcaRobot, Preset, RobotPolicy, ScenarioKind, SimConfig};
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

/// Which policy drives the robot.
#[derive(Args, Debug, Clone)]
pub struct PolicyArgs {
    /// Policy: `orca` or a learned one (`cam_rl`, `sarl`, `lstm_rl`, `cadrl`) with `--model`.
    #[arg(long, default_value = "orca")]
    pub policy: String,
    /// Model file (safetensors) of a learned policy.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// ORCA robot's safety space, m.
    #[arg(long, default_value_t = 0.0)]
    pub safety_space: f64,
}

impl PolicyArgs {
    /// Builds one instance of the policy (call once per worker thread).
    pub fn build(&self, cfg: &SimConfig) -> Result<Box<dyn RobotPolicy>> {
        match self.policy.as_str() {
            "orca" => {
                let params = OrcaParams {
                    safety_space: self.safety_space,
                    ..cfg.orca
                };
                Ok(Box::new(OrcaRobot::new(params)))
            }
            "cam_rl" | "sarl" | "lstm_rl" | "cadrl" => {
                let Some(path) = &self.model else {
                    bail!("policy `{}` needs --model FILE (a trained model, e.g. models/cam_rl.safetensors)", self.policy)
                };
                let (model, meta) = ValueModel::load(path)
                    .with_context(|| format!("loading {}", path.display()))?;
                let kind = serde_json::to_value(meta.architecture)?
                    .as_str()
                    .unwrap_or_default()
                    .to_string();
                if kind != self.policy {
                    bail!(
                        "{} holds a `{kind}` network, not `{}`",
                        path.display(),
                        self.policy
                    );
                }
                let policy = LookaheadPolicy::new(Box::new(model), &LookaheadConfig::for_sim(cfg))?;
                Ok(Box::new(policy))
            }
            other => {
                bail!("unknown policy `{other}` (expected orca, cam_rl, sarl, lstm_rl or cadrl)")
            }
        }
    }

    /// The name used in tables and file names.
    pub fn display_name(&self) -> String {
        self.policy.clone()
    }
}
