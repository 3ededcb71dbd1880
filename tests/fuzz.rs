//! Fuzzing on stable, in the test command: every decoder and file reader a user or a peer
//! can feed — the CDR of each type `camrl_nav` and `camrl_crowd_sim` subscribe to (`/tf` and
//! `/tf_static` included), parameter files and `--ros-args`, bags (MCAP, `metadata.yaml`,
//! sqlite3 `.db3` plain and zstd-compressed), model files — runs over its
//! committed corpus (`tests/data/fuzz/<target>/`) and then a bounded, seeded mutation loop
//! (`fuzz/mutate.rs`). A panic or an unclear error fails the test and writes the input out
//! (`fuzz/runner.rs`); commit it as `regression_*.bin` in the target's corpus after the fix.
//!
//! Budget per target: `CAMRL_FUZZ_SECONDS` (default 1.5 s) and `CAMRL_FUZZ_EXECS` (default
//! 100 000), seed `CAMRL_FUZZ_SEED` (default 1). The targets take turns (one lock), so the
//! fuzzing uses one core beside the timing-sensitive DDS tests of this binary.
//!
//! The long run behind `docs/reliability.md` (counts printed and written as JSON to
//! `$CAMRL_FUZZ_REPORT`, default `target/…/fuzz-report.json`):
//! `CAMRL_FUZZ_SECONDS=150 nice -n 10 cargo test --release --test integration fuzz::long_run -- --ignored --nocapture`
//! (`CAMRL_FUZZ_TARGETS=bag_sqlite,bag_zstd`: only those targets).

mod corpus;
mod mutate;
mod runner;
mod targets;

use std::sync::Mutex;
use std::time::Duration;

use mutate::{mutate, Rng, MAX_LEN};
use runner::{execute, fuzz, Budget, Stats, Target, Verdict};

/// One target at a time (see the module docs).
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn env_f64(name: &str, default: f64) -> f64 {
    match std::env::var(name) {
        Ok(v) => v
            .parse()
            .unwrap_or_else(|e| panic!("{name}={v:?} is not a number: {e}")),
        Err(_) => default,
    }
}

fn budget() -> Budget {
    Budget {
        min_mutants: env_f64("CAMRL_FUZZ_MIN_MUTANTS", 50.0) as u64,
        max_execs: env_f64("CAMRL_FUZZ_EXECS", 100_000.0) as u64,
        max_time: Duration::from_secs_f64(env_f64("CAMRL_FUZZ_SECONDS", 1.5)),
        seed: env_f64("CAMRL_FUZZ_SEED", 1.0) as u64,
    }
}

fn target(name: &str) -> &'static Target {
    targets::all()
        .into_iter()
        .find(|t| t.name == name)
        .unwrap_or_else(|| panic!("no fuzz target {name}"))
}

fn seeds(name: &str) -> Vec<Vec<u8>> {
    corpus::load(name).into_iter().map(|(_, b)| b).collect()
}

fn report_findings(name: &str, stats: &Stats, budget: Budget) -> String {
    let lines: Vec<String> = stats
        .findings
        .iter()
        .map(|f| format!("  {} (input: {})", f.what, f.input_file.display()))
        .collect();
    format!(
        "fuzz target {name} (seed {}): {} finding(s) in {} executions:\n{}",
        budget.seed,
        stats.failed,
        stats.execs,
        lines.join("\n")
    )
}

/// The bounded run of one target: no finding, and both verdicts reached (a harness that
/// only ever rejects, or only accepts, is not exercising the entry point).
fn check(name: &str) {
    let _turn = ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let budget = budget();
    let corpus = seeds(name);
    let stats = fuzz(target(name), &corpus, budget);
    eprintln!(
        "fuzz {name}: {} executions ({} accepted, {} rejected, {} findings) in {:.1} s",
        stats.execs, stats.accepted, stats.rejected, stats.failed, stats.seconds
    );
    assert!(
        stats.findings.is_empty(),
        "{}",
        report_findings(name, &stats, budget)
    );
    assert!(
        stats.execs > corpus.len() as u64,
        "{name}: no mutant ran ({} executions)",
        stats.execs
    );
    assert!(
        stats.accepted > 0 && stats.rejected > 0,
        "{name}: accepted {} rejected {} of {}",
        stats.accepted,
        stats.rejected,
        stats.execs
    );
}

#[test]
fn cdr_tracked_human_array() {
    check("cdr_tracked_human_array");
}

#[test]
fn cdr_people() {
    check("cdr_people");
}

#[test]
fn cdr_odometry() {
    check("cdr_odometry");
}

#[test]
fn cdr_pose_stamped() {
    check("cdr_pose_stamped");
}

#[test]
fn cdr_clock() {
    check("cdr_clock");
}

#[test]
fn cdr_twist() {
    check("cdr_twist");
}

#[test]
fn cdr_twist_stamped() {
    check("cdr_twist_stamped");
}

#[test]
fn params_file() {
    check("params_file");
}

#[test]
fn ros_args() {
    check("ros_args");
}

#[test]
fn bag_mcap() {
    check("bag_mcap");
}

#[test]
fn bag_metadata() {
    check("bag_metadata");
}

#[test]
fn cdr_tf_message() {
    check("cdr_tf_message");
}

#[test]
fn bag_sqlite() {
    check("bag_sqlite");
}

#[test]
fn bag_zstd() {
    check("bag_zstd");
}

#[test]
fn model_file() {
    check("model_file");
}

/// Every target has a corpus, and each seed gets the verdict its name promises (see
/// `fuzz/corpus.rs`): `valid_*` accepted, `bad_*` rejected, `edge_*`/`regression_*` no
/// finding. Regression seeds are the inputs that once broke an entry point.
#[test]
fn corpus_seeds_get_the_verdict_their_names_promise() {
    let mut wrong = Vec::new();
    for t in targets::all() {
        let seeds = corpus::load(t.name);
        let has = |prefix: &str| seeds.iter().any(|(n, _)| n.starts_with(prefix));
        assert!(
            has("valid_") && has("bad_"),
            "{}: the corpus needs valid_ and bad_ seeds",
            t.name
        );
        for (name, bytes) in &seeds {
            let verdict = execute(t, bytes);
            let is = |prefix: &str| name.starts_with(prefix);
            let ok = match &verdict {
                Ok(Verdict::Accepted) => is("valid_") || is("edge_") || is("regression_"),
                Ok(Verdict::Rejected(_)) => is("bad_") || is("edge_") || is("regression_"),
                Err(_) => false,
            };
            if !ok {
                wrong.push(format!("{}/{name}: {verdict:?}", t.name));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "seeds with the wrong verdict:\n{}",
        wrong.join("\n")
    );
}

/// The mutator is a function of its seed (a failure is reproducible from the seed printed
/// with it), changes its input, and stays within `MAX_LEN`.
#[test]
fn mutator_is_deterministic_changes_its_input_and_is_bounded() {
    let corpus = seeds("cdr_odometry");
    let run = |seed| {
        let mut rng = Rng::new(seed);
        (0..500)
            .map(|i| mutate(&mut rng, &corpus[i % corpus.len()], &corpus, &[b"tok"]))
            .collect::<Vec<_>>()
    };
    let (a, b, c) = (run(3), run(3), run(4));
    assert_eq!(a, b);
    assert_ne!(a, c);
    let changed = a
        .iter()
        .enumerate()
        .filter(|(i, m)| **m != corpus[i % corpus.len()])
        .count();
    assert!(changed > 450, "only {changed} of 500 mutants differ");
    let big = vec![0u8; MAX_LEN];
    let mut rng = Rng::new(5);
    assert!(
        (0..200).all(|_| mutate(&mut rng, &big, std::slice::from_ref(&big), &[]).len() <= MAX_LEN)
    );
}

/// The long run (see the module docs): every target for `CAMRL_FUZZ_SECONDS` each, the
/// counts printed as a table and written as JSON; fails on any finding.
#[test]
#[ignore = "long: CAMRL_FUZZ_SECONDS per target (docs/reliability.md)"]
fn long_run() {
    let budget = Budget {
        max_execs: u64::MAX,
        ..budget()
    };
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    println!("| target | seeds | executions | accepted | rejected | findings | seconds |");
    println!("|---|---|---|---|---|---|---|");
    // `CAMRL_FUZZ_TARGETS=a,b`: only these targets (default: every one).
    let only: Option<Vec<String>> = std::env::var("CAMRL_FUZZ_TARGETS")
        .ok()
        .map(|v| v.split(',').map(|t| t.trim().to_string()).collect());
    for t in targets::all()
        .into_iter()
        .filter(|t| only.as_ref().is_none_or(|o| o.iter().any(|n| n == t.name)))
    {
        let corpus = seeds(t.name);
        let stats = fuzz(t, &corpus, budget);
        println!(
            "| {} | {} | {} | {} | {} | {} | {:.0} |",
            t.name,
            corpus.len(),
            stats.execs,
            stats.accepted,
            stats.rejected,
            stats.failed,
            stats.seconds
        );
        rows.push(serde_json::json!({
            "target": t.name,
            "seeds": corpus.len(),
            "executions": stats.execs,
            "accepted": stats.accepted,
            "rejected": stats.rejected,
            "findings": stats.failed,
            "seconds": stats.seconds,
            "seed": budget.seed,
        }));
        if !stats.findings.is_empty() {
            failures.push(report_findings(t.name, &stats, budget));
        }
    }
    let report = std::env::var_os("CAMRL_FUZZ_REPORT")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-report.json")
        });
    let text = serde_json::to_string_pretty(&rows).unwrap_or_default();
    std::fs::write(&report, text)
        .unwrap_or_else(|e| panic!("cannot write {}: {e}", report.display()));
    println!("report: {}", report.display());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
