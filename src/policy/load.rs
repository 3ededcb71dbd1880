//! One way from a model file to a policy, for every entry point (CLI, node, replay, eval): the
//! network rebuilt from the file, wrapped in the lookahead it was trained with.

use super::lookahead::{HumanPrediction, LookaheadConfig, LookaheadConfigError, LookaheadPolicy};
use super::model::{ModelError, ModelMetadata, ValueModel};
use std::path::Path;

/// Why a model file could not become a policy.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoadPolicyError {
    /// The file could not be read or is not a valid model.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The lookahead recorded in the file is invalid.
    #[error("model file `{}`: invalid lookahead: {source}", path.display())]
    Lookahead {
        /// The file.
        path: std::path::PathBuf,
        /// What was wrong.
        source: LookaheadConfigError,
    },
}

/// Loads `path` into a greedy [`LookaheadPolicy`] with the file's own lookahead
/// ([`ModelMetadata::lookahead_config`]: γ and the reward reading it was trained with), the
/// humans predicted at constant velocity whatever the training used (what a robot can do;
/// [`LookaheadPolicy::set_human_prediction`] asks for the simulator's forecast); returns the
/// metadata too.
pub fn load_policy(path: &Path) -> Result<(LookaheadPolicy, ModelMetadata), LoadPolicyError> {
    let (model, meta) = ValueModel::load(path)?;
    let look = LookaheadConfig {
        humans: HumanPrediction::ConstantVelocity,
        ..meta.lookahead_config()
    };
    let policy = LookaheadPolicy::new(Box::new(model), &look).map_err(|source| {
        LoadPolicyError::Lookahead {
            path: path.to_path_buf(),
            source,
        }
    })?;
    Ok((policy, meta))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::nets::NetConfig;
    use crate::sim::{Preset, ScenarioKind, SimConfig};

    #[test]
    fn the_recorded_lookahead_is_used_and_old_files_fall_back_to_the_preset() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = NetConfig::default();
        let model = ValueModel::new(&cfg, 3).unwrap();
        let mut meta = ModelMetadata::new(&cfg, Preset::Paper, ScenarioKind::Circle, 5);
        let old = dir.path().join("old.safetensors");
        model.save(&old, &meta).unwrap();
        let (p, m) = load_policy(&old).unwrap();
        assert_eq!(m.lookahead, None);
        assert_eq!(
            p.lookahead().config(),
            &LookaheadConfig::for_sim(&SimConfig::preset(Preset::Paper))
        );
        let mut look = LookaheadConfig::default();
        look.reward.discomfort_time_scaled = true;
        look.gamma = 0.95;
        look.humans = HumanPrediction::Simulator;
        meta.lookahead = Some(look.clone());
        let new = dir.path().join("new.safetensors");
        model.save(&new, &meta).unwrap();
        let (p, m) = load_policy(&new).unwrap();
        // γ and the reward as trained; the humans as a robot sees them.
        assert_eq!(m.lookahead, Some(look.clone()));
        let want = LookaheadConfig {
            humans: HumanPrediction::ConstantVelocity,
            ..look
        };
        assert_eq!(p.lookahead().config(), &want);
        assert!(!crate::sim::RobotPolicy::wants_forecast(&p));
        // A bad recorded lookahead is a clear error, not a policy.
        meta.lookahead = Some(LookaheadConfig {
            gamma: 2.0,
            ..LookaheadConfig::default()
        });
        let bad = dir.path().join("bad.safetensors");
        model.save(&bad, &meta).unwrap();
        let e = load_policy(&bad).unwrap_err().to_string();
        assert!(e.contains("gamma") && e.contains("bad.safetensors"), "{e}");
        assert!(matches!(
            load_policy(&dir.path().join("missing.safetensors")),
            Err(LoadPolicyError::Model(ModelError::NotFound { .. }))
        ));
    }
}
