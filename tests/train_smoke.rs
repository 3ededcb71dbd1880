//! A tiny training run end to end: imitation lowers its loss, the model file loads back
//! bit-identically, and a run stopped and resumed equals an uninterrupted one.

use camrl::policy::ValueModel;
use camrl::train::{read_log, train, RunOptions, TargetKind, TrainConfig};
use std::path::Path;

fn tiny(dir: &Path, name: &str) -> TrainConfig {
    let mut c = TrainConfig {
        name: name.into(),
        output_dir: dir.to_path_buf(),
        humans: 5,
        ..Default::default()
    };
    c.imitation.episodes = 30;
    c.imitation.epochs = 4;
    c.rl.episodes = 8;
    c.rl.batches_per_episode = 5;
    c.rl.epsilon_decay_episodes = 4;
    c.rl.target_update_interval = 3;
    c.rl.validation_interval = 4;
    c.rl.validation_cases = 3;
    c.checkpoint_interval = 2;
    c.memory_capacity = 5000;
    c
}

fn weights(path: &Path) -> Vec<(String, Vec<u32>)> {
    let (m, _) = ValueModel::load(path).expect("model loads");
    m.variables()
        .into_iter()
        .map(|(k, t)| {
            let v: Vec<f32> = Vec::try_from(t.reshape([-1])).expect("f32 tensor");
            (k, v.iter().map(|x| x.to_bits()).collect())
        })
        .collect()
}

#[test]
fn tiny_training_run_learns_saves_and_resumes_identically() {
    tch::set_num_threads(1);
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        progress: false,
        ..Default::default()
    };

    // Uninterrupted.
    let full = train(&tiny(dir.path(), "full"), &opts).expect("training runs");
    let (first, last) = full.imitation_loss.expect("imitation ran");
    assert!(
        last < first,
        "imitation loss did not fall: {first} -> {last}"
    );
    assert_eq!(full.rl_episodes_done, 8);
    assert!(full.demos.as_ref().is_some_and(|d| d.transitions > 0));
    let rows = read_log(&full.run_dir.join("log.csv")).unwrap();
    assert_eq!(rows.iter().filter(|r| r.phase == "rl").count(), 8);
    assert_eq!(rows.iter().filter(|r| r.phase == "il_epoch").count(), 4);
    // Validations: after imitation (episode 0), then every 4 RL episodes.
    let val: Vec<usize> = rows
        .iter()
        .filter(|r| r.phase == "val")
        .map(|r| r.episode)
        .collect();
    assert_eq!(val, vec![0, 4, 8]);
    assert!(full.run_dir.join("imitation.safetensors").exists());
    assert!(full.best_model_path.as_ref().is_some_and(|p| p.exists()));

    // The saved model loads back bit-identically (save → load → save → load).
    let w = weights(&full.model_path);
    let (m, meta) = ValueModel::load(&full.model_path).unwrap();
    assert_eq!(meta.rl_episodes, 8);
    assert_eq!(meta.il_episodes, 30);
    let again = dir.path().join("again.safetensors");
    m.save(&again, &meta).unwrap();
    assert_eq!(weights(&again), w);

    // A kill between checkpoints: run to the episode-2 checkpoint, keep a copy of it, run on
    // (log rows and a checkpoint for episode 3 are written), then put the episode-2
    // checkpoint back, as if the process had died just before its next checkpoint.
    let cfg = tiny(dir.path(), "resumed");
    let part = train(
        &cfg,
        &RunOptions {
            stop_after: Some(2),
            ..opts.clone()
        },
    )
    .unwrap();
    assert_eq!(part.rl_episodes_done, 2);
    let ckpt = part.run_dir.join("checkpoint");
    let saved = dir.path().join("saved_checkpoint");
    copy_dir(&ckpt, &saved);
    let more = train(
        &cfg,
        &RunOptions {
            resume: true,
            stop_after: Some(3),
            ..opts.clone()
        },
    )
    .unwrap();
    assert_eq!(more.rl_episodes_done, 3);
    std::fs::remove_dir_all(&ckpt).unwrap();
    copy_dir(&saved, &ckpt);
    let done = train(
        &cfg,
        &RunOptions {
            resume: true,
            ..opts.clone()
        },
    )
    .unwrap();
    assert_eq!(done.rl_episodes_done, 8);
    assert_eq!(
        weights(&done.model_path),
        w,
        "resumed run differs from the uninterrupted one"
    );
    let rows2 = read_log(&done.run_dir.join("log.csv")).unwrap();
    let strip = |rs: &[camrl::train::LogRow]| {
        rs.iter()
            .map(|r| {
                (
                    r.phase.clone(),
                    r.episode,
                    r.success,
                    r.loss.map(|l| (l * 1e6).round()),
                )
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(&rows2), strip(&rows));

    // Resuming a run without a checkpoint is a clear error.
    let none = train(
        &tiny(dir.path(), "none"),
        &RunOptions {
            resume: true,
            ..opts
        },
    );
    assert!(none.unwrap_err().to_string().contains("no checkpoint"));
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

/// With greedy backups (their own copy of the target network on the sampling thread, synced
/// with it), a stopped and resumed run still equals an uninterrupted one, and the backups
/// change what is learned (the weights differ from a TD run's).
#[test]
fn a_greedy_backup_run_resumes_identically() {
    tch::set_num_threads(1);
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        progress: false,
        ..Default::default()
    };
    let cfg = |name: &str| {
        let mut c = tiny(dir.path(), name);
        c.rl.targets = TargetKind::GreedyBackup;
        c.rl.validation_cases = 0;
        c
    };
    let full = train(&cfg("full"), &opts).expect("training runs");
    assert_eq!(full.rl_episodes_done, 8);
    let part = train(
        &cfg("resumed"),
        &RunOptions {
            stop_after: Some(5),
            ..opts.clone()
        },
    )
    .unwrap();
    assert_eq!(part.rl_episodes_done, 5);
    let done = train(
        &cfg("resumed"),
        &RunOptions {
            resume: true,
            ..opts.clone()
        },
    )
    .unwrap();
    assert_eq!(done.rl_episodes_done, 8);
    assert_eq!(weights(&done.model_path), weights(&full.model_path));
    let mut td = tiny(dir.path(), "td");
    td.rl.validation_cases = 0;
    let td = train(&td, &opts).unwrap();
    assert_ne!(weights(&td.model_path), weights(&full.model_path));
}
