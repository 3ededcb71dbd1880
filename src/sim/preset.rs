//! The scenario presets, in one place: every number of DESIGN §2 lives here.
//!
//! `paper` is the CAM-RL paper's setting (circle radius 8 m, humans at 0.5–3 m/s, half ORCA and
//! half Social Force, eq. 5 reward); `crowdnav` reproduces CrowdNav's defaults so that our
//! numbers can be held against the published literature.

use super::orca::OrcaParams;
use super::social_force::SocialForceParams;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Which preset a [`SimConfig`] was built from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// The CAM-RL paper's setting (default).
    Paper,
    /// CrowdNav's defaults, with its test cases reproduced exactly.
    #[serde(rename = "crowdnav")]
    CrowdNav,
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Preset::Paper => "paper",
            Preset::CrowdNav => "crowdnav",
        })
    }
}

impl FromStr for Preset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "paper" => Ok(Preset::Paper),
            "crowdnav" => Ok(Preset::CrowdNav),
            other => Err(format!(
                "unknown preset `{other}` (expected `paper` or `crowdnav`)"
            )),
        }
    }
}

/// The crossing scenario that places humans and their goals.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScenarioKind {
    /// Humans on a circle, goals at the antipodal points.
    Circle,
    /// Humans on one side of a square, goals on the other.
    Square,
}

impl fmt::Display for ScenarioKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ScenarioKind::Circle => "circle",
            ScenarioKind::Square => "square",
        })
    }
}

impl FromStr for ScenarioKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "circle" | "circle_crossing" => Ok(ScenarioKind::Circle),
            "square" | "square_crossing" => Ok(ScenarioKind::Square),
            other => Err(format!(
                "unknown scenario `{other}` (expected `circle` or `square`)"
            )),
        }
    }
}

/// How human preferred speeds are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedDistribution {
    /// Every human has this speed, m/s (no random draw).
    Fixed(f64),
    /// Uniform in `[min, max]`, m/s, one draw per human.
    Uniform {
        /// Lower bound, m/s.
        min: f64,
        /// Upper bound, m/s.
        max: f64,
    },
}

/// Which policy each human gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HumanMix {
    /// Even index ORCA, odd index Social Force (the paper's "same ratio").
    Alternating,
    /// Every human ORCA (CrowdNav).
    AllOrca,
    /// Every human Social Force.
    AllSocialForce,
}

/// Reward function family.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardKind {
    /// Eq. 5 of the paper: collision `collision_penalty`, discomfort `-0.1 + d/2`, goal `success_reward`.
    Paper,
    /// CrowdNav: collision −0.25, discomfort `(d − d_disc)·factor·Δt`, goal +1.
    CrowdNav,
}

/// Reward parameters (eq. 5 by default).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RewardConfig {
    /// Reward family.
    pub kind: RewardKind,
    /// Reward on collision (default: `-0.1` paper, `-0.25` crowdnav).
    pub collision_penalty: f64,
    /// Reward on reaching the goal (default: `1.0`).
    pub success_reward: f64,
    /// Discomfort distance between surfaces, m (default: `0.2`).
    pub discomfort_dist: f64,
    /// CrowdNav's discomfort factor (default: `0.5`; unused by `paper`).
    pub discomfort_factor: f64,
    /// `paper` only: pay eq. 5's discomfort `−0.1 + d/2` per second, i.e. × Δt, as the code of
    /// CrowdNav and SARL (whose formulation the paper says it follows) does (default: `false`:
    /// per step, as printed; at Δt = 0.25 s one close step then costs as much as a collision).
    #[serde(default)]
    pub discomfort_time_scaled: bool,
    /// `paper` only: a step that reaches the goal without contact earns `success_reward` even
    /// with a human within the discomfort distance, as in CrowdNav's and CADRL's reward that
    /// the paper says it follows (default: `false`: eq. 5's printed order, discomfort first,
    /// under which a goal beside a standing human is worth nothing).
    #[serde(default)]
    pub goal_first: bool,
}

/// Everything the simulator needs to build and step an episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimConfig {
    /// The preset this was built from.
    pub preset: Preset,
    /// Control and integration step Δt, s (default: `0.25`).
    pub time_step: f64,
    /// Episode time limit, s (default: `30` paper, `25` crowdnav).
    pub time_limit: f64,
    /// The episode times out at `t ≥ time_limit − timeout_margin`, s (default: `0` paper,
    /// `1` crowdnav, as CrowdNav's `global_time >= time_limit - 1`).
    pub timeout_margin: f64,
    /// Circle-crossing radius, m (default: `8` paper, `4` crowdnav).
    pub circle_radius: f64,
    /// Square-crossing width, m (default: `16` paper, `10` crowdnav).
    pub square_width: f64,
    /// Human disc radius, m (default: `0.3`).
    pub human_radius: f64,
    /// Human preferred speeds (default: uniform 0.5–3.0 paper, fixed 1.0 crowdnav).
    pub human_v_pref: SpeedDistribution,
    /// Human policy assignment (default: alternating paper, all ORCA crowdnav).
    pub human_mix: HumanMix,
    /// Robot disc radius, m (default: `0.3`).
    pub robot_radius: f64,
    /// Robot preferred speed, m/s (default: `1.0`).
    pub robot_v_pref: f64,
    /// Whether humans react to the robot (default: `false`: the robot is invisible).
    pub robot_visible: bool,
    /// Reward parameters.
    pub reward: RewardConfig,
    /// ORCA parameters of ORCA humans.
    pub orca: OrcaParams,
    /// Social Force parameters of SFM humans.
    pub social_force: SocialForceParams,
}

impl SimConfig {
    /// The configuration of a preset.
    pub fn preset(preset: Preset) -> Self {
        match preset {
            Preset::Paper => SimConfig {
                preset,
                time_step: 0.25,
                // The paper is silent; 16 m at 1 m/s needs 16 s (DESIGN §2).
                time_limit: 30.0,
                timeout_margin: 0.0,
                circle_radius: 8.0,
                square_width: 16.0,
                human_radius: 0.3,
                human_v_pref: SpeedDistribution::Uniform { min: 0.5, max: 3.0 },
                human_mix: HumanMix::Alternating,
                robot_radius: 0.3,
                robot_v_pref: 1.0,
                robot_visible: false,
                reward: RewardConfig {
                    kind: RewardKind::Paper,
                    collision_penalty: -0.1,
                    success_reward: 1.0,
                    discomfort_dist: 0.2,
                    discomfort_factor: 0.5,
                    discomfort_time_scaled: false,
                    goal_first: false,
                },
                orca: OrcaParams::default(),
                social_force: SocialForceParams::default(),
            },
            Preset::CrowdNav => SimConfig {
                preset,
                time_step: 0.25,
                time_limit: 25.0,
                timeout_margin: 1.0,
                circle_radius: 4.0,
                square_width: 10.0,
                human_radius: 0.3,
                human_v_pref: SpeedDistribution::Fixed(1.0),
                human_mix: HumanMix::AllOrca,
                robot_radius: 0.3,
                robot_v_pref: 1.0,
                robot_visible: false,
                reward: RewardConfig {
                    kind: RewardKind::CrowdNav,
                    collision_penalty: -0.25,
                    success_reward: 1.0,
                    discomfort_dist: 0.2,
                    discomfort_factor: 0.5,
                    discomfort_time_scaled: false,
                    goal_first: false,
                },
                orca: OrcaParams::default(),
                social_force: SocialForceParams::default(),
            },
        }
    }

    /// Checks that every number is finite and in range.
    pub fn validate(&self) -> Result<(), super::SimError> {
        use crate::range::Range;
        for (name, value) in [
            ("time_step", self.time_step),
            ("time_limit", self.time_limit),
            ("circle_radius", self.circle_radius),
            ("square_width", self.square_width),
            ("human_radius", self.human_radius),
            ("robot_radius", self.robot_radius),
            ("robot_v_pref", self.robot_v_pref),
            ("orca.neighbor_dist", self.orca.neighbor_dist),
            ("orca.time_horizon", self.orca.time_horizon),
        ] {
            Range::POSITIVE.check(name, value)?;
        }
        for (name, value) in [
            ("orca.safety_space", self.orca.safety_space),
            ("orca.radius_padding", self.orca.radius_padding),
        ] {
            Range::NON_NEGATIVE.check(name, value)?;
        }
        Range::closed_open(0.0, self.time_limit).check("timeout_margin", self.timeout_margin)?;
        match self.human_v_pref {
            SpeedDistribution::Fixed(v) => Range::POSITIVE.check("human_v_pref", v)?,
            SpeedDistribution::Uniform { min, max } => {
                Range::POSITIVE.check("human_v_pref.min", min)?;
                Range::closed_open(min, f64::INFINITY).check("human_v_pref.max", max)?;
            }
        }
        self.social_force.validate()
    }
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig::preset(Preset::Paper)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_bad_values_are_named() {
        assert!(SimConfig::preset(Preset::Paper).validate().is_ok());
        assert!(SimConfig::preset(Preset::CrowdNav).validate().is_ok());
        let c = SimConfig {
            time_step: 0.0,
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("time_step"));
        let mut c = SimConfig::default();
        c.orca.time_horizon = f64::NAN;
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("orca.time_horizon"));
        let mut c = SimConfig::default();
        c.social_force.relaxation_time = -1.0;
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("relaxation_time"));
        let c = SimConfig {
            human_v_pref: SpeedDistribution::Uniform { min: 2.0, max: 1.0 },
            ..Default::default()
        };
        assert!(c.validate().is_err());
    }

    #[test]
    fn preset_names_parse_and_print() {
        for p in [Preset::Paper, Preset::CrowdNav] {
            assert_eq!(p.to_string().parse::<Preset>().unwrap(), p);
        }
        for k in [ScenarioKind::Circle, ScenarioKind::Square] {
            assert_eq!(k.to_string().parse::<ScenarioKind>().unwrap(), k);
        }
        assert!("hexagon".parse::<ScenarioKind>().is_err());
    }
}
