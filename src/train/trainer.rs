//! The training loop — the only one — readable in one sitting.
//!
//! Phases, in order:
//! 1. **set-up**: seeds, networks, replay memory; or everything restored from a checkpoint;
//! 2. **imitation**: ORCA demonstrations → (state, return) pairs → `epochs` passes of MSE (or
//!    the weights of `imitation.from_model`);
//! 3. **RL**, per episode: *collect* one ε-greedy episode; *store* its transitions with TD
//!    targets from the target network (success and collision episodes; timeouts too with
//!    `rl.store_timeouts`, bootstrapped on their final state); *update* with
//!    `batches_per_episode` mini-batches; *sync* the target network every
//!    `target_update_interval`; *log*; *eval* on the validation cases every
//!    `validation_interval`; checkpoint every `checkpoint_interval`.
//!
//! Training episodes run the preset with `train_sim`'s overrides; validation runs the preset
//! as it is (the test definition), with the lookahead the model is trained and deployed with
//! ([`TrainConfig::lookahead_config`], recorded in the model file).
//!
//! With `rl.pipeline`, collection of episode k runs on a second core while the learner does
//! episode k−1's update; the sampler then acts with weights one update old. Everything random
//! derives from (seed, episode), so a run is deterministic given its seed and settings, and a
//! resumed run continues exactly as an uninterrupted one would.

use super::checkpoint::{self, Progress};
use super::config::{TargetKind, TrainConfig};
use super::explorer::{
    mc_targets, sample_episode, td_targets, EpisodeError, GreedyBackup, SampledEpisode,
};
use super::imitation::{collect_demonstrations, demonstrating_oracle, DemoStats};
use super::log::{CsvLog, LogRow};
use super::optimizer::Optimizer;
use super::relabel::relabel;
use super::replay::ReplayMemory;
use super::schedule::{derive_seed, epsilon};
use super::TrainError;
use crate::policy::lookahead::{HumanPrediction, LookaheadConfig, LookaheadPolicy};
use crate::policy::{ModelMetadata, OracleConfig, ValueBound, ValueModel};
use crate::sim::{case_seed, run_episode, scenario, Metrics, Outcome, Phase, SimConfig, World};
use indicatif::{ProgressBar, ProgressStyle};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::Instant;
use tch::{Kind, Tensor};

/// Seed streams of [`derive_seed`].
const STREAM_EXPLORE: u64 = 1;
const STREAM_BATCHES: u64 = 2;
const STREAM_IL_SHUFFLE: u64 = 3;

/// Options of one `train` invocation that are not part of the experiment.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Continue from the run directory's checkpoint (error when there is none).
    pub resume: bool,
    /// Stop (after checkpointing) once this many RL episodes are done in total; `None` = all.
    pub stop_after: Option<usize>,
    /// Draw progress bars.
    pub progress: bool,
    /// Git commit recorded in the model metadata.
    pub git_commit: String,
}

/// What a finished (or stopped) run produced.
#[derive(Clone, Debug)]
pub struct TrainSummary {
    /// The run directory.
    pub run_dir: PathBuf,
    /// The final model file.
    pub model_path: PathBuf,
    /// The best-validation model file, if any validation ran.
    pub best_model_path: Option<PathBuf>,
    /// Imitation statistics (when imitation ran in this invocation).
    pub demos: Option<DemoStats>,
    /// Mean imitation loss of the first and last epoch (when it ran in this invocation).
    pub imitation_loss: Option<(f64, f64)>,
    /// RL episodes done in total.
    pub rl_episodes_done: usize,
    /// Last validation metrics.
    pub last_validation: Option<Metrics>,
}

/// Trains per `cfg`; see the module docs for the phases.
pub fn train(cfg: &TrainConfig, opts: &RunOptions) -> Result<TrainSummary, TrainError> {
    let mut run = Run::open(cfg, opts)?;
    let (demos, imitation_loss) = if run.progress.imitation_done {
        (None, None)
    } else {
        let (stats, loss) = run.imitation(opts)?;
        (Some(stats), Some(loss))
    };
    let last_validation = run.reinforce(opts)?;
    run.finish(demos, imitation_loss, last_validation)
}

/// Everything a run holds between its phases: the learner, its target network, the memory,
/// the optimiser, the log and the progress a checkpoint restores.
struct Run<'a> {
    cfg: &'a TrainConfig,
    /// Training episodes' simulation (the preset with `train_sim`).
    sim: SimConfig,
    /// Validation's simulation (the preset as it is).
    val_sim: SimConfig,
    look: LookaheadConfig,
    /// γ̄ = γ^{Δt·v_pref} of the TD targets.
    discount: f64,
    /// The cap of the TD targets' bootstrapped values (`rl.value_bound`).
    bound: Option<ValueBound>,
    run_dir: PathBuf,
    meta: ModelMetadata,
    model: ValueModel,
    target: ValueModel,
    memory: ReplayMemory,
    progress: Progress,
    optimizer: Optimizer,
    csv: CsvLog,
    started: Instant,
    /// Seconds spent before this invocation (from the checkpoint).
    elapsed0: f64,
}

impl<'a> Run<'a> {
    /// Phase 1: validates the configuration, writes it into the run directory and builds a
    /// fresh learner, or restores everything from the checkpoint with `opts.resume`.
    fn open(cfg: &'a TrainConfig, opts: &RunOptions) -> Result<Self, TrainError> {
        cfg.validate()?;
        let run_dir = cfg.run_dir();
        std::fs::create_dir_all(&run_dir).map_err(|source| TrainError::Io {
            path: run_dir.clone(),
            source,
        })?;
        let config_path = run_dir.join("config.yaml");
        let yaml = serde_yaml_ng::to_string(cfg)?;
        std::fs::write(&config_path, &yaml).map_err(|source| TrainError::Io {
            path: config_path,
            source,
        })?;
        log::info!("training configuration:\n{yaml}");
        let net_cfg = cfg.net_config();
        let mut meta = ModelMetadata::new(&net_cfg, cfg.preset, cfg.scenario, cfg.humans);
        meta.training = serde_json::to_value(cfg).unwrap_or(serde_json::Value::Null);
        meta.git_commit = opts.git_commit.clone();
        meta.il_episodes = cfg.imitation.episodes as u64;
        let look = cfg.lookahead_config();
        meta.lookahead = Some(look.clone());

        let (model, mut target, memory, progress, opt_state) = if opts.resume {
            let r = checkpoint::load(&run_dir)?.ok_or_else(|| TrainError::NoCheckpoint {
                path: checkpoint::checkpoint_dir(&run_dir),
            })?;
            log::info!(
                "resuming at RL episode {} (imitation done: {})",
                r.progress.rl_episodes_done,
                r.progress.imitation_done
            );
            (
                r.model,
                r.target,
                r.memory,
                r.progress,
                Some(r.optimizer_state),
            )
        } else {
            let _ = std::fs::remove_dir_all(checkpoint::checkpoint_dir(&run_dir));
            let model = ValueModel::new(&net_cfg, derive_seed(cfg.seed, 0, 0) as i64)?;
            let target = model.try_clone()?;
            (
                model,
                target,
                ReplayMemory::new(cfg.memory_capacity, cfg.humans),
                Progress::default(),
                None,
            )
        };
        target.set_trainable(false);
        let csv = CsvLog::open(&run_dir.join("log.csv"), progress.log_bytes)?;
        let mut optimizer = Optimizer::new(
            model.var_store(),
            cfg.optimizer,
            cfg.imitation.learning_rate,
            cfg.momentum,
        );
        if let Some(state) = opt_state {
            optimizer
                .load_state(state)
                .map_err(|e| TrainError::Checkpoint {
                    path: checkpoint::checkpoint_dir(&run_dir),
                    source: e.into(),
                })?;
        }
        let sim = cfg.train_sim_config();
        Ok(Run {
            cfg,
            discount: cfg.gamma.powf(sim.time_step * sim.robot_v_pref),
            bound: cfg
                .rl
                .value_bound
                .then(|| ValueBound::new(&sim.reward, cfg.gamma, sim.time_step)),
            sim,
            val_sim: cfg.sim_config(),
            look,
            run_dir,
            meta,
            model,
            target,
            memory,
            elapsed0: progress.elapsed_s,
            progress,
            optimizer,
            csv,
            started: Instant::now(),
        })
    }

    fn elapsed(&self) -> f64 {
        self.elapsed0 + self.started.elapsed().as_secs_f64()
    }

    /// Phase 2: ORCA demonstrations fill the memory, then `epochs` passes of MSE (or the
    /// weights of `imitation.from_model`); the imitation model is validated and kept as the
    /// baseline RL must beat. Returns the demonstrations and the first and last epoch's loss.
    fn imitation(&mut self, opts: &RunOptions) -> Result<(DemoStats, (f64, f64)), TrainError> {
        let cfg = self.cfg;
        let bar = progress_bar(opts.progress, cfg.imitation.episodes, "demos");
        let stats = collect_demonstrations(cfg, &mut self.memory, 2, &bar)?;
        bar.finish_and_clear();
        log::info!(
            "demonstrations: {} episodes, {} kept ({} successes), {} transitions",
            stats.episodes,
            stats.kept,
            stats.successes,
            stats.transitions
        );
        if cfg.rl.demonstrations_kept > 0 {
            let kept = self.memory.pin(cfg.rl.demonstrations_kept);
            log::info!("{kept} demonstration transitions kept in the memory for good");
        }
        let epochs = if let Some(path) = &cfg.imitation.from_model {
            start_from_model(&mut self.model, path)?;
            log::info!(
                "imitation weights from {} (epochs skipped; the demonstrations fill the memory)",
                path.display()
            );
            0
        } else {
            cfg.imitation.epochs
        };
        let bar = progress_bar(opts.progress, epochs, "IL");
        let mut first_last = (f64::NAN, f64::NAN);
        for epoch in 0..epochs {
            let loss = imitation_epoch(cfg, &self.model, &mut self.optimizer, &self.memory, epoch);
            if epoch == 0 {
                first_last.0 = loss;
            }
            first_last.1 = loss;
            let elapsed_s = self.elapsed();
            self.csv.write(&LogRow {
                phase: "il_epoch".into(),
                episode: epoch,
                loss: Some(loss),
                elapsed_s,
                ..Default::default()
            })?;
            bar.set_message(format!("loss {loss:.5}"));
            log::info!("imitation epoch {}/{epochs}: loss {loss:.5}", epoch + 1);
            bar.inc(1);
        }
        bar.finish_and_clear();
        if epochs > 0 {
            log::info!(
                "imitation loss: epoch 0 {:.5} → epoch {} {:.5}",
                first_last.0,
                epochs - 1,
                first_last.1
            );
        }
        self.target.copy_weights_from(&self.model)?;
        if cfg.rl.validation_cases > 0 {
            self.validate_and_record()?;
            self.save_model("imitation.safetensors")?;
            self.save_model("best.safetensors")?;
        }
        self.progress.imitation_done = true;
        self.checkpoint()?;
        Ok((stats, first_last))
    }

    /// Phase 3: RL episodes up to `rl.episodes` (or `opts.stop_after`), each collected,
    /// stored and learned from ([`Run::rl_episode`]), logged, validated every
    /// `validation_interval` and checkpointed every `checkpoint_interval`. Returns the last
    /// validation of this invocation.
    fn reinforce(&mut self, opts: &RunOptions) -> Result<Option<Metrics>, TrainError> {
        let cfg = self.cfg;
        self.optimizer.set_lr(cfg.rl.learning_rate);
        let mut sampler = Sampler::new(&self.model, &self.target, &self.look, cfg)?;
        let end = cfg.rl.episodes.min(opts.stop_after.unwrap_or(usize::MAX));
        let bar = progress_bar(opts.progress, cfg.rl.episodes, "RL");
        bar.set_position(self.progress.rl_episodes_done as u64);
        let mut last_validation = None;
        let mut recent: VecDeque<Outcome> = VecDeque::new();
        let mut window = (Instant::now(), self.progress.rl_episodes_done);
        while self.progress.rl_episodes_done < end {
            let k = self.progress.rl_episodes_done;
            let (episode, loss, eps) = self.rl_episode(&mut sampler, k)?;
            // log
            recent.push_back(episode.outcome);
            if recent.len() > 100 {
                recent.pop_front();
            }
            let flag = |o: Outcome| Some(f64::from(u8::from(episode.outcome == o)));
            let elapsed_s = self.elapsed();
            self.csv.write(&LogRow {
                phase: "rl".into(),
                episode: k,
                epsilon: Some(eps),
                success: flag(Outcome::Success),
                collision: flag(Outcome::Collision),
                timeout: flag(Outcome::Timeout),
                reward: Some(episode.discounted_return),
                loss: loss.is_finite().then_some(loss),
                mean_time: None,
                elapsed_s,
            })?;
            let done = self.progress.rl_episodes_done;
            let sr = recent.iter().filter(|o| **o == Outcome::Success).count() as f64
                / recent.len() as f64;
            bar.set_message(format!("ε {eps:.2} SR(100) {sr:.2} loss {loss:.4}"));
            if done.is_multiple_of(50) {
                let per_s = (done - window.1) as f64 / window.0.elapsed().as_secs_f64().max(1e-9);
                let left = (end - done) as f64 / per_s.max(1e-9);
                log::info!(
                    "RL episode {done}: ε {eps:.2}, success rate of the last 100 {sr:.2}, \
                     loss {loss:.5}, {:.1} episodes/min, {:.0} min to episode {end}",
                    per_s * 60.0,
                    left / 60.0
                );
                window = (Instant::now(), done);
            }
            bar.inc(1);
            // validate
            if done.is_multiple_of(cfg.rl.validation_interval) || done == cfg.rl.episodes {
                let (m, better) = self.validate_and_record()?;
                if better {
                    self.save_model("best.safetensors")?;
                }
                last_validation = Some(m);
            }
            // checkpoint
            if done.is_multiple_of(cfg.checkpoint_interval) || done == end {
                self.checkpoint()?;
            }
        }
        bar.finish_and_clear();
        Ok(last_validation)
    }

    /// RL episode `k`: *collect* one ε-greedy episode while the learner *updates* on the
    /// memory as it was (with `rl.pipeline`), *store* its states with their targets, copy the
    /// learner into the sampler and *sync* the target network on its interval. Returns the
    /// episode, the mean loss of its updates and its ε.
    fn rl_episode(
        &mut self,
        sampler: &mut Sampler,
        k: usize,
    ) -> Result<(SampledEpisode, f64, f64), TrainError> {
        let cfg = self.cfg;
        let eps = epsilon(
            k,
            cfg.rl.epsilon_start,
            cfg.rl.epsilon_end,
            cfg.rl.epsilon_decay_episodes,
        );
        sampler.policy.set_epsilon(eps)?;
        sampler
            .policy
            .seed(derive_seed(cfg.seed, STREAM_EXPLORE, k as u64));
        let mut world = scenario::generate(
            cfg.scenario,
            &self.sim,
            cfg.humans,
            case_seed(Phase::Train, cfg.imitation.episodes + k),
        );
        let mut batch_rng = StdRng::seed_from_u64(derive_seed(cfg.seed, STREAM_BATCHES, k as u64));
        let sim = &self.sim;
        let (episode, loss) = if cfg.rl.pipeline {
            let (model, optimizer, memory) = (&self.model, &mut self.optimizer, &self.memory);
            std::thread::scope(|s| {
                let handle = s.spawn(|| {
                    tch::set_num_threads(1);
                    sampler.sample(&mut world, sim, cfg.gamma, k)
                });
                let loss = update(cfg, model, optimizer, memory, &mut batch_rng);
                let episode = handle
                    .join()
                    .unwrap_or(Err(EpisodeError::Panicked("sampler")));
                (episode, loss)
            })
        } else {
            (sampler.sample(&mut world, sim, cfg.gamma, k), f64::NAN)
        };
        let mut episode = episode?;
        // store (timeouts only with `store_timeouts` (bootstrapped), `timeout_penalty`,
        // greedy backups or the oracle's values)
        if episode.outcome.is_terminal() || cfg.rl.stores_timeouts() {
            let targets = match cfg.rl.targets {
                TargetKind::GreedyBackup => std::mem::take(&mut episode.backups),
                TargetKind::Td => td_targets(
                    &episode,
                    self.target.net(),
                    self.discount,
                    cfg.rl.timeout_target(),
                    self.bound.as_ref(),
                ),
                TargetKind::MonteCarlo => mc_targets(
                    &episode,
                    self.target.net(),
                    self.discount,
                    cfg.rl.timeout_target(),
                    self.bound.as_ref(),
                ),
                TargetKind::Oracle => {
                    // Only the relabelled states go in.
                    let relabelled = std::mem::take(&mut episode.relabelled);
                    episode.states = relabelled
                        .iter()
                        .map(|&(i, _)| episode.states[i].clone())
                        .collect();
                    relabelled.into_iter().map(|(_, v)| v).collect()
                }
            };
            self.memory.push(&episode.states, &targets);
        }
        let loss = if cfg.rl.pipeline {
            loss
        } else {
            update(
                cfg,
                &self.model,
                &mut self.optimizer,
                &self.memory,
                &mut batch_rng,
            )
        };
        sampler.vs.copy(self.model.var_store())?;
        self.progress.rl_episodes_done += 1;
        if self
            .progress
            .rl_episodes_done
            .is_multiple_of(cfg.rl.target_update_interval)
        {
            self.target.copy_weights_from(&self.model)?;
            if let Some(b) = sampler.backup.as_mut() {
                b.sync(self.target.var_store())?;
            }
        }
        Ok((episode, loss, eps))
    }

    /// Validates the learner after `progress.rl_episodes_done` RL episodes and logs it: the
    /// validation that counts (humans at constant velocity, as deployed: it picks
    /// `best.safetensors`) through [`record_validation`], returned with whether it is the
    /// best so far; and when the model trains with the simulator's forecast, the same cases
    /// with it too (CrowdNav's test protocol), logged as `val_forecast`.
    fn validate_and_record(&mut self) -> Result<(Metrics, bool), TrainError> {
        let episode = self.progress.rl_episodes_done;
        if self.look.humans == HumanPrediction::Simulator {
            let m = validate(self.cfg, &self.val_sim, &self.look, &self.model)?;
            log::info!(
                "validation with the simulator's forecast: SR {:.2} CR {:.2} TO {:.2}",
                m.success_rate,
                m.collision_rate,
                m.timeout_rate
            );
            let elapsed_s = self.elapsed();
            self.csv
                .write(&validation_row("val_forecast", episode, &m, elapsed_s))?;
        }
        let deployed = LookaheadConfig {
            humans: HumanPrediction::ConstantVelocity,
            ..self.look.clone()
        };
        let m = validate(self.cfg, &self.val_sim, &deployed, &self.model)?;
        let elapsed_s = self.elapsed();
        let better = record_validation(&mut self.csv, &mut self.progress, &m, elapsed_s)?;
        Ok((m, better))
    }

    /// Saves the learner as `name` in the run directory, with metadata describing the
    /// current progress and last validation.
    fn save_model(&self, name: &str) -> Result<(), TrainError> {
        let mut m = self.meta.clone();
        m.rl_episodes = self.progress.rl_episodes_done as u64;
        m.validation = self.progress.last_validation.clone();
        Ok(self.model.save(self.run_dir.join(name), &m)?)
    }

    /// Writes the checkpoint: learner, target, optimiser, memory, progress (with the log's
    /// length and the time spent, so a resumed run continues both).
    fn checkpoint(&mut self) -> Result<(), TrainError> {
        self.progress.log_bytes = self.csv.bytes()?;
        self.progress.elapsed_s = self.elapsed();
        self.meta.rl_episodes = self.progress.rl_episodes_done as u64;
        self.meta.validation = self.progress.last_validation.clone();
        checkpoint::save(
            &self.run_dir,
            &self.model,
            &self.target,
            &self.optimizer,
            &self.memory,
            &self.progress,
            &self.meta,
        )
    }

    /// Saves the final model and sums the run up.
    fn finish(
        mut self,
        demos: Option<DemoStats>,
        imitation_loss: Option<(f64, f64)>,
        last_validation: Option<Metrics>,
    ) -> Result<TrainSummary, TrainError> {
        self.progress.log_bytes = self.csv.bytes()?;
        self.meta.rl_episodes = self.progress.rl_episodes_done as u64;
        self.meta.validation = self.progress.last_validation.clone();
        let model_path = self.run_dir.join("model.safetensors");
        self.model.save(&model_path, &self.meta)?;
        let best = self.run_dir.join("best.safetensors");
        Ok(TrainSummary {
            model_path,
            best_model_path: best.exists().then_some(best),
            demos,
            imitation_loss,
            rl_episodes_done: self.progress.rl_episodes_done,
            last_validation,
            run_dir: self.run_dir,
        })
    }
}

/// The RL sampler: an acting copy of the learner (its own variables, so it can run on the
/// second core while the learner updates) and, with `rl.targets: greedy_backup`, the backup
/// with its copy of the target network.
struct Sampler {
    vs: tch::nn::VarStore,
    policy: LookaheadPolicy,
    backup: Option<GreedyBackup>,
    /// `rl.targets: oracle`: the relabelling oracle and its stride.
    oracle: Option<(OracleConfig, usize)>,
}

impl Sampler {
    fn new(
        model: &ValueModel,
        target: &ValueModel,
        look: &LookaheadConfig,
        cfg: &TrainConfig,
    ) -> Result<Self, TrainError> {
        let (vs, net) = acting_copy(model)?;
        let policy = LookaheadPolicy::new(net, look)?;
        let backup = match cfg.rl.targets {
            TargetKind::Td | TargetKind::MonteCarlo | TargetKind::Oracle => None,
            TargetKind::GreedyBackup => {
                let (vs, net) = acting_copy(target)?;
                Some(GreedyBackup::new(vs, net, look)?)
            }
        };
        let oracle = (cfg.rl.targets == TargetKind::Oracle).then(|| {
            (
                demonstrating_oracle(&cfg.imitation, cfg.robot_limits),
                cfg.rl.oracle_stride,
            )
        });
        Ok(Sampler {
            vs,
            policy,
            backup,
            oracle,
        })
    }

    /// Samples episode `k`; with the relabelling oracle, values every stride-th state (from
    /// an offset that turns with `k`, so every phase of an episode gets its share) on this
    /// thread too.
    fn sample(
        &mut self,
        world: &mut World,
        sim: &SimConfig,
        gamma: f64,
        k: usize,
    ) -> Result<SampledEpisode, EpisodeError> {
        let mut snapshots = Vec::new();
        let record = self.oracle.is_some().then_some(&mut snapshots);
        let mut ep = sample_episode(
            world,
            sim,
            &mut self.policy,
            gamma,
            self.backup.as_mut(),
            record,
        )?;
        if let Some((oracle, stride)) = &self.oracle {
            let discount = gamma.powf(sim.time_step * sim.robot_v_pref);
            ep.relabelled = relabel(&snapshots, sim, oracle, discount, *stride, k % stride)?;
        }
        Ok(ep)
    }
}

/// Loads the weights of the model file at `path` into `model` (same architecture and
/// dimensions, or an error).
fn start_from_model(model: &mut ValueModel, path: &std::path::Path) -> Result<(), TrainError> {
    let (loaded, meta) = ValueModel::load(path).map_err(|e| TrainError::FromModel {
        path: path.to_path_buf(),
        source: Box::new(e),
    })?;
    if &meta.net_config != model.config() {
        return Err(TrainError::FromModelMismatch {
            path: path.to_path_buf(),
            found: Box::new(meta.net_config),
            expected: Box::new(model.config().clone()),
        });
    }
    Ok(model.copy_weights_from(&loaded)?)
}

/// Logs a validation of the model after `progress.rl_episodes_done` RL episodes; returns
/// whether it is the best so far (then `progress.best_validation` points at it).
fn record_validation(
    csv: &mut CsvLog,
    progress: &mut Progress,
    m: &Metrics,
    elapsed_s: f64,
) -> Result<bool, TrainError> {
    let episode = progress.rl_episodes_done;
    log::info!(
        "validation after {episode} RL episodes: SR {:.2} CR {:.2} TO {:.2}",
        m.success_rate,
        m.collision_rate,
        m.timeout_rate
    );
    csv.write(&validation_row("val", episode, m, elapsed_s))?;
    progress.last_validation = serde_json::to_value(m).ok();
    let better = progress
        .best_validation
        .is_none_or(|(best, _)| m.success_rate > best);
    if better {
        progress.best_validation = Some((m.success_rate, episode));
    }
    Ok(better)
}

/// The log row of a validation (`phase` `val` or `val_forecast`).
fn validation_row(phase: &str, episode: usize, m: &Metrics, elapsed_s: f64) -> LogRow {
    LogRow {
        phase: phase.into(),
        episode,
        success: Some(m.success_rate),
        collision: Some(m.collision_rate),
        timeout: Some(m.timeout_rate),
        reward: Some(m.mean_return),
        mean_time: m.mean_time,
        elapsed_s,
        ..Default::default()
    }
}

/// One pass over the memory in shuffled mini-batches; returns the mean MSE.
fn imitation_epoch(
    cfg: &TrainConfig,
    model: &ValueModel,
    opt: &mut Optimizer,
    memory: &ReplayMemory,
    epoch: usize,
) -> f64 {
    let mut order: Vec<i64> = (0..memory.len() as i64).collect();
    order.shuffle(&mut StdRng::seed_from_u64(derive_seed(
        cfg.seed,
        STREAM_IL_SHUFFLE,
        epoch as u64,
    )));
    let mut total = 0.0;
    let mut count = 0;
    for chunk in order.chunks(cfg.batch_size) {
        let (batch, targets) = memory.gather(&Tensor::from_slice(chunk));
        total += sgd_step(model, opt, &batch, &targets, cfg.max_grad_norm);
        count += 1;
    }
    if count == 0 {
        f64::NAN
    } else {
        total / count as f64
    }
}

/// `batches_per_episode` random mini-batches; returns the mean MSE (NaN with an empty memory).
fn update(
    cfg: &TrainConfig,
    model: &ValueModel,
    opt: &mut Optimizer,
    memory: &ReplayMemory,
    rng: &mut StdRng,
) -> f64 {
    let mut total = 0.0;
    let mut count = 0;
    for _ in 0..cfg.rl.batches_per_episode {
        let Some((batch, targets)) = memory.sample(cfg.batch_size, rng) else {
            break;
        };
        total += sgd_step(model, opt, &batch, &targets, cfg.max_grad_norm);
        count += 1;
    }
    if count == 0 {
        f64::NAN
    } else {
        total / count as f64
    }
}

/// One MSE gradient step; returns the loss.
fn sgd_step(
    model: &ValueModel,
    opt: &mut Optimizer,
    batch: &crate::policy::nets::StateBatch,
    targets: &Tensor,
    max_grad_norm: Option<f64>,
) -> f64 {
    opt.zero_grad();
    // The network's fused step where it has one (CAM-RL, SARL), else autograd below; a failed fused
    // step may leave partial gradients, so autograd then starts from zero again.
    match model.net().mse_backward(batch, targets) {
        Some(Ok(loss)) => {
            if let Some(max) = max_grad_norm {
                opt.clip_grad_norm(max);
            }
            opt.step();
            return loss;
        }
        Some(Err(_)) => opt.zero_grad(),
        None => {}
    }
    let values = model.net().forward(batch);
    let loss = (values - targets).square().mean(Kind::Float);
    loss.backward();
    if let Some(max) = max_grad_norm {
        opt.clip_grad_norm(max);
    }
    opt.step();
    loss.double_value(&[])
}

/// Greedy episodes on the validation cases (seeds 0..n).
fn validate(
    cfg: &TrainConfig,
    sim: &SimConfig,
    look: &LookaheadConfig,
    model: &ValueModel,
) -> Result<Metrics, TrainError> {
    let (_vs, net) = acting_copy(model)?;
    let mut policy = LookaheadPolicy::new(net, look)?;
    let mut records = Vec::with_capacity(cfg.rl.validation_cases);
    for i in 0..cfg.rl.validation_cases {
        let seed = case_seed(Phase::Val, i);
        let mut world = scenario::generate(cfg.scenario, sim, cfg.humans, seed);
        let (rec, _) = run_episode(&mut world, sim, &mut policy, i, seed, false)
            .map_err(EpisodeError::from)?;
        records.push(rec);
    }
    Ok(Metrics::from_records(&records))
}

/// A copy of `model`'s network for acting on another thread, in its own VarStore (returned so
/// that the learner's weights can be copied in after each update).
fn acting_copy(
    model: &ValueModel,
) -> Result<(tch::nn::VarStore, Box<dyn crate::policy::nets::ValueNet>), TrainError> {
    let mut vs = tch::nn::VarStore::new(tch::Device::Cpu);
    let net = crate::policy::nets::build(&vs.root(), model.config());
    vs.copy(model.var_store())?;
    vs.freeze();
    Ok((vs, net))
}

fn progress_bar(show: bool, len: usize, what: &str) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len as u64);
    b.set_style(
        ProgressStyle::with_template(
            "{prefix:>6} [{bar:30}] {pos}/{len} {per_sec} eta {eta} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    b.set_prefix(what.to_string());
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::nets::NetKind;

    #[test]
    fn every_architecture_imitates_with_a_finite_falling_loss() {
        for kind in [
            NetKind::CamRl,
            NetKind::Sarl,
            NetKind::LstmRl,
            NetKind::Cadrl,
        ] {
            let dir = tempfile::tempdir().unwrap();
            // The baselines clip the gradient norm, as their shipped configs do (without it
            // their ReLU MLPs diverge at the imitation lr 0.01 on 16 m crossings).
            let mut cfg = TrainConfig {
                model: kind,
                output_dir: dir.path().to_path_buf(),
                humans: 5,
                max_grad_norm: (kind != NetKind::CamRl).then_some(10.0),
                ..TrainConfig::default()
            };
            cfg.imitation.episodes = 30;
            cfg.imitation.epochs = 4;
            cfg.rl.episodes = 0;
            cfg.rl.validation_cases = 0;
            let s = train(&cfg, &RunOptions::default()).unwrap();
            let (first, last) = s.imitation_loss.unwrap();
            assert!(
                first.is_finite() && last.is_finite(),
                "{kind:?}: {first} → {last}"
            );
            assert!(last < first, "{kind:?}: {first} → {last}");
        }
    }
}
