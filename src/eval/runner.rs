//! Running a fixed set of test cases, in parallel, with a progress bar.
//!
//! How it works:
//! 1. every worker thread builds its own policy from the factory (networks are not shared
//!    between threads, so no locks on the hot path);
//! 2. workers take the next case index from a shared counter, generate the case's world from
//!    its seed and run the episode;
//! 3. records are sorted by case, so the report is identical whatever the thread count.

use super::report::EvalReport;
use super::EvalError;
use crate::sim::{
    case_seed, run_episode, scenario, EpisodeRecord, Phase, RobotPolicy, ScenarioKind, SimConfig,
};
use indicatif::{ProgressBar, ProgressStyle};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Which cases to run and in which world.
#[derive(Clone, Debug)]
pub struct EvalSpec {
    /// The simulator configuration (a preset, possibly modified).
    pub sim: SimConfig,
    /// The crossing scenario.
    pub scenario: ScenarioKind,
    /// Number of humans.
    pub n_humans: usize,
    /// The case set (test cases use seeds 1000 + i).
    pub phase: Phase,
    /// Index of the first case (default: `0`).
    pub first_case: usize,
    /// Number of cases (the paper: `500`).
    pub cases: usize,
}

/// The case set of its name: `test` (seeds 1000 + i), `val` (seeds i) or `train` (seeds
/// 2000 + i), as the CLI's `--phase` and the simulator node's `phase` parameter spell it.
pub fn parse_phase(s: &str) -> Result<Phase, String> {
    match s {
        "test" => Ok(Phase::Test),
        "val" => Ok(Phase::Val),
        "train" => Ok(Phase::Train),
        other => Err(format!(
            "unknown case set `{other}` (expected test, val or train)"
        )),
    }
}

/// Builds one policy per worker thread.
pub type PolicyFactory<'a> = dyn Fn() -> Result<Box<dyn RobotPolicy>, EvalError> + Sync + 'a;

/// Runs the cases of `spec` on `threads` workers (0 = available cores); `progress` draws a bar
/// on stderr.
pub fn evaluate(
    spec: &EvalSpec,
    policy_name: &str,
    factory: &PolicyFactory<'_>,
    threads: usize,
    progress: bool,
) -> Result<EvalReport, EvalError> {
    spec.sim
        .validate()
        .map_err(|e| EvalError::Config(e.to_string()))?;
    let threads = if threads == 0 {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    } else {
        threads
    }
    .clamp(1, spec.cases.max(1));
    let bar = if progress {
        let b = ProgressBar::new(spec.cases as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{prefix} [{bar:30}] {pos}/{len} cases {per_sec} eta {eta} {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.set_prefix(format!(
            "eval {policy_name} {} {}h",
            spec.scenario, spec.n_humans
        ));
        b
    } else {
        ProgressBar::hidden()
    };
    let next = AtomicUsize::new(0);
    let records: Mutex<Vec<EpisodeRecord>> = Mutex::new(Vec::with_capacity(spec.cases));
    let first_error: Mutex<Option<EvalError>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                let mut policy = match factory() {
                    Ok(p) => p,
                    Err(e) => {
                        keep_first(&first_error, e);
                        return;
                    }
                };
                loop {
                    if first_error.lock().map(|g| g.is_some()).unwrap_or(true) {
                        return;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= spec.cases {
                        return;
                    }
                    let case = spec.first_case + k;
                    let seed = case_seed(spec.phase, case);
                    let mut world =
                        scenario::generate(spec.scenario, &spec.sim, spec.n_humans, seed);
                    match run_episode(&mut world, &spec.sim, policy.as_mut(), case, seed, false) {
                        Ok((rec, _)) => {
                            if let Ok(mut g) = records.lock() {
                                g.push(rec);
                            }
                            bar.inc(1);
                        }
                        Err(e) => {
                            keep_first(
                                &first_error,
                                EvalError::Episode {
                                    case,
                                    seed,
                                    reason: e.to_string(),
                                },
                            );
                            return;
                        }
                    }
                }
            });
        }
    });
    bar.finish_and_clear();
    if let Some(e) = first_error.into_inner().ok().flatten() {
        return Err(e);
    }
    let mut records = records
        .into_inner()
        .map_err(|_| EvalError::Config("a worker panicked".into()))?;
    records.sort_by_key(|r| r.case);
    Ok(EvalReport::new(spec, policy_name, records))
}

/// Keeps the first error a worker reports; later ones are dropped.
fn keep_first(slot: &Mutex<Option<EvalError>>, e: EvalError) {
    if let Ok(mut g) = slot.lock() {
        if g.is_none() {
            *g = Some(e);
        }
    }
}
