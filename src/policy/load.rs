//! One way from a model file to a policy, for every entry point (the `camrl` CLI, the
//! `camrl_nav` node, `camrl replay`, `camrl eval`): the network rebuilt from the file, wrapped
//! in the lookahead it was trained with.
//!
//! 1. [`PolicyModel::load`] reads the file once (weights and metadata) and checks the
//!    lookahead it records;
//! 2. [`PolicyModel::policy`] makes a greedy [`LookaheadPolicy`] with its own copy of the
//!    weights, as often as needed (one per evaluation worker: networks are not shared between
//!    threads, so the hot path takes no lock), without reading the file again;
//! 3. [`load_policy`] is 1 + 2 for a single policy (the last one takes the weights, no copy).

use super::lookahead::{
    HumanPrediction, Lookahead, LookaheadConfig, LookaheadConfigError, LookaheadPolicy,
};
use super::model::{ModelError, ModelMetadata, ValueModel};
use super::nets::NetKind;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};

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

/// A model file read once, from which identical policies are made (see the module docs).
#[derive(Debug)]
pub struct PolicyModel {
    // A lock only so that threads may share the template; each policy owns a copy.
    model: Mutex<ValueModel>,
    meta: ModelMetadata,
    lookahead: LookaheadConfig,
    path: PathBuf,
}

impl PolicyModel {
    /// Reads `path`: the network and the file's own lookahead
    /// ([`ModelMetadata::lookahead_config`]: γ and the reward reading it was trained with),
    /// the humans predicted at constant velocity whatever the training used (what a robot can
    /// do; [`LookaheadPolicy::set_human_prediction`] asks for the simulator's forecast).
    pub fn load(path: &Path) -> Result<Self, LoadPolicyError> {
        let (model, meta) = ValueModel::load(path)?;
        let lookahead = LookaheadConfig {
            humans: HumanPrediction::ConstantVelocity,
            ..meta.lookahead_config()
        };
        // Checked here, so that making a policy later cannot fail on the file's content.
        Lookahead::new(&lookahead).map_err(|source| LoadPolicyError::Lookahead {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(PolicyModel {
            model: Mutex::new(model),
            meta,
            lookahead,
            path: path.to_path_buf(),
        })
    }

    /// The file's metadata.
    pub fn metadata(&self) -> &ModelMetadata {
        &self.meta
    }

    /// The network's architecture.
    pub fn architecture(&self) -> NetKind {
        self.meta.architecture
    }

    /// The file read.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A new greedy policy with its own copy of the weights.
    pub fn policy(&self) -> Result<LookaheadPolicy, LoadPolicyError> {
        let copy = self
            .model
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .try_clone()?;
        self.wrap(copy)
    }

    /// The policy of the loaded weights themselves (no copy) and the metadata.
    pub fn into_policy(self) -> Result<(LookaheadPolicy, ModelMetadata), LoadPolicyError> {
        let PolicyModel {
            model,
            meta,
            lookahead,
            path,
        } = self;
        let model = model.into_inner().unwrap_or_else(PoisonError::into_inner);
        let policy = LookaheadPolicy::new(Box::new(model), &lookahead)
            .map_err(|source| LoadPolicyError::Lookahead { path, source })?;
        Ok((policy, meta))
    }

    fn wrap(&self, model: ValueModel) -> Result<LookaheadPolicy, LoadPolicyError> {
        LookaheadPolicy::new(Box::new(model), &self.lookahead)
            .map_err(|source| self.lookahead_error(source))
    }

    fn lookahead_error(&self, source: LookaheadConfigError) -> LoadPolicyError {
        LoadPolicyError::Lookahead {
            path: self.path.clone(),
            source,
        }
    }
}

/// Loads `path` into a greedy [`LookaheadPolicy`] ([`PolicyModel::load`] then
/// [`PolicyModel::into_policy`]); returns the metadata too.
pub fn load_policy(path: &Path) -> Result<(LookaheadPolicy, ModelMetadata), LoadPolicyError> {
    PolicyModel::load(path)?.into_policy()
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

    #[test]
    fn policies_of_one_loaded_file_are_copies_that_decide_alike() {
        use crate::sim::RobotPolicy;
        use crate::testutil::{agent, human, observation};
        let dir = tempfile::tempdir().unwrap();
        let cfg = NetConfig::default();
        let model = ValueModel::new(&cfg, 7).unwrap();
        let meta = ModelMetadata::new(&cfg, Preset::Paper, ScenarioKind::Circle, 5);
        let path = dir.path().join("m.safetensors");
        model.save(&path, &meta).unwrap();
        let loaded = PolicyModel::load(&path).unwrap();
        assert_eq!(loaded.architecture(), meta.architecture);
        assert_eq!(loaded.path(), path);
        let robot = agent((0.0, -4.0), (0.0, 0.5), (0.0, 4.0));
        let humans = [human((0.5, -1.0), (0.0, -0.5))];
        let obs = observation(&robot, &humans);
        let decide = |mut p: LookaheadPolicy| {
            let v = p.act(&obs).unwrap();
            (v, p.last_values().to_vec())
        };
        let first = decide(loaded.policy().unwrap());
        let second = decide(loaded.policy().unwrap());
        let (direct, _) = load_policy(&path).unwrap();
        let direct = decide(direct);
        assert_eq!(first, second);
        assert_eq!(
            first, direct,
            "a copy decides bit for bit as the file loaded directly"
        );
    }
}
