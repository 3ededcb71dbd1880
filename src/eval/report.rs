//! The evaluation report: metrics plus every episode's record, as a table and as JSON.
//!
//! The JSON keys (`success_rate`, `collision_rate`, `timeout_rate`, `mean_time`,
//! `mean_path_length`, `discomfort_frequency`, `min_separation`, `scenario`, `preset`, `policy`,
//! `seeds`, `episodes`) are a contract: other tools read them.

use super::runner::EvalSpec;
use super::EvalError;
use crate::sim::{EpisodeRecord, Metrics, Phase, Preset, ScenarioKind};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The result of evaluating one policy on one case set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// The policy's name.
    pub policy: String,
    /// The scenario.
    pub scenario: ScenarioKind,
    /// The preset.
    pub preset: Preset,
    /// Number of humans.
    pub n_humans: usize,
    /// The case set.
    pub phase: Phase,
    /// Seeds of the cases, in case order.
    pub seeds: Vec<u64>,
    /// Aggregate metrics (flattened into the top level of the JSON).
    #[serde(flatten)]
    pub metrics: Metrics,
    /// Every episode, in case order.
    pub episodes: Vec<EpisodeRecord>,
}

impl EvalReport {
    /// Builds the report of `records` (already in case order).
    pub fn new(spec: &EvalSpec, policy: &str, records: Vec<EpisodeRecord>) -> Self {
        EvalReport {
            policy: policy.to_string(),
            scenario: spec.scenario,
            preset: spec.sim.preset,
            n_humans: spec.n_humans,
            phase: spec.phase,
            seeds: records.iter().map(|r| r.seed).collect(),
            metrics: Metrics::from_records(&records),
            episodes: records,
        }
    }

    /// Writes the report as pretty JSON.
    pub fn write_json(&self, path: &Path) -> Result<(), EvalError> {
        let text = serde_json::to_string_pretty(self).map_err(|e| EvalError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| EvalError::Io {
                path: dir.display().to_string(),
                reason: e.to_string(),
            })?;
        }
        // Written beside the target, then renamed over it: a process killed meanwhile leaves
        // the previous file or none, never half a report.
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".partial");
        let tmp = std::path::PathBuf::from(tmp);
        let io = |p: &Path, e: std::io::Error| EvalError::Io {
            path: p.display().to_string(),
            reason: e.to_string(),
        };
        std::fs::write(&tmp, text).map_err(|e| io(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            io(path, e)
        })
    }

    /// Reads a report written by [`EvalReport::write_json`].
    pub fn read_json(path: &Path) -> Result<Self, EvalError> {
        let text = std::fs::read_to_string(path).map_err(|e| EvalError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        serde_json::from_str(&text).map_err(|e| EvalError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
    }
}

/// Renders reports as a Markdown table, one row per report (the paper's Tables 3–4 columns plus
/// discomfort and separation).
pub fn metrics_table(reports: &[&EvalReport]) -> String {
    let mut s = String::from(
        "| policy | scenario | humans | cases | SR | CR | TO | μT (s) | μD (m) | disc. freq | min sep (m) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let opt = |v: Option<f64>| v.map(|x| format!("{x:.2}")).unwrap_or_else(|| "–".into());
    for r in reports {
        let m = &r.metrics;
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {} | {} | {:.3} | {} |\n",
            r.policy,
            r.scenario,
            r.n_humans,
            m.episode_count,
            m.success_rate,
            m.collision_rate,
            m.timeout_rate,
            opt(m.mean_time),
            opt(m.mean_path_length),
            m.discomfort_frequency,
            opt(m.min_separation),
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Outcome, SimConfig};

    #[test]
    fn json_round_trips_with_the_documented_keys() {
        let spec = EvalSpec {
            sim: SimConfig::default(),
            scenario: ScenarioKind::Circle,
            n_humans: 5,
            phase: Phase::Test,
            first_case: 0,
            cases: 1,
        };
        let rec = EpisodeRecord {
            case: 0,
            seed: 1000,
            outcome: Outcome::Success,
            time: 12.5,
            path_length: 16.2,
            min_separation: 0.3,
            discomfort_steps: 1,
            steps: 50,
            discounted_return: 0.4,
        };
        let report = EvalReport::new(&spec, "orca", vec![rec]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.json");
        report.write_json(&path).unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        for key in [
            "success_rate",
            "collision_rate",
            "timeout_rate",
            "mean_time",
            "mean_path_length",
            "discomfort_frequency",
            "min_separation",
            "scenario",
            "preset",
            "policy",
            "seeds",
        ] {
            assert!(v.get(key).is_some(), "missing key {key}");
        }
        assert!(v["episodes"].is_array());
        assert_eq!(v["episodes"][0]["seed"], 1000);
        assert_eq!(EvalReport::read_json(&path).unwrap(), report);
    }
}
