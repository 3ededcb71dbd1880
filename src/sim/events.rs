//! What a step can end in. Termination (collision, success) and truncation (timeout) are
//! different variants and are never merged: a TD target bootstraps after a truncation's
//! state but not after a termination's.

use super::agent::AgentId;
use serde::{Deserialize, Serialize};

/// Outcome of a finished episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The robot reached its goal without contact (termination).
    Success,
    /// The robot touched a human (termination).
    Collision,
    /// The time limit ran out (truncation).
    Timeout,
}

impl Outcome {
    /// Whether the episode ended in a terminal state (no bootstrapping past it).
    pub fn is_terminal(&self) -> bool {
        matches!(self, Outcome::Success | Outcome::Collision)
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Outcome::Success => "success",
            Outcome::Collision => "collision",
            Outcome::Timeout => "timeout",
        })
    }
}

/// What happened during one step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum StepEvent {
    /// Nothing ended the episode; `discomfort` when a human came within the discomfort distance.
    Running {
        /// Whether the robot was within the discomfort distance of a human.
        discomfort: bool,
    },
    /// The robot reached its goal.
    ReachedGoal,
    /// The robot touched this human.
    Collision {
        /// The human that was hit.
        human: AgentId,
    },
    /// The time limit ran out.
    Timeout,
}

impl StepEvent {
    /// The episode outcome, if this step ended the episode.
    pub fn outcome(&self) -> Option<Outcome> {
        match self {
            StepEvent::Running { .. } => None,
            StepEvent::ReachedGoal => Some(Outcome::Success),
            StepEvent::Collision { .. } => Some(Outcome::Collision),
            StepEvent::Timeout => Some(Outcome::Timeout),
        }
    }
}
