//! The fuzz loop: every corpus entry once, then mutants of random entries until the budget
//! (executions and seconds, both bounded) is spent. The oracle is `catch_unwind` around each
//! execution plus the target's own check that a rejection is a clear error; a panic or an
//! unclear error is a [`Finding`] whose input is written to `target/…/fuzz-findings/` so it
//! can be committed as a regression seed.
//!
//! Panics are caught silently on the fuzzing thread only (a thread-local flag in a chained
//! panic hook): the message and location are kept for the report, and panics of other tests
//! in the same binary still print as usual.

use std::cell::{Cell, RefCell};
use std::panic::{self, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::Once;
use std::time::{Duration, Instant};

use super::mutate::{mutate, Rng};

/// What one execution of a target did with its input.
#[derive(Debug)]
pub enum Verdict {
    /// The input was accepted (and, where the target goes on, used without failing).
    Accepted,
    /// The input was rejected with this error text (checked by [`Target::clear`]).
    Rejected(String),
}

/// One fuzz target: an entry point of camrl fed raw bytes.
pub struct Target {
    /// Name; also the corpus folder `tests/data/fuzz/<name>/`.
    pub name: &'static str,
    /// Tokens the mutator inserts (syntax of the format).
    pub dictionary: &'static [&'static [u8]],
    /// Runs the entry point on one input. A failed property other than "clear error" (e.g. a
    /// non-finite command) is reported by panicking, so it is a finding too.
    pub run: fn(&[u8]) -> Verdict,
    /// Whether a rejection message is a clear error (names the type, file or parameter).
    pub clear: fn(&str) -> bool,
}

/// How much fuzzing one call of [`fuzz`] does.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Mutants run whatever the clock says, so that a loaded machine (the other tests of
    /// the binary run beside this one) still exercises the target.
    pub min_mutants: u64,
    pub max_execs: u64,
    pub max_time: Duration,
    pub seed: u64,
}

/// A property violation and the input that caused it.
#[derive(Debug)]
pub struct Finding {
    pub what: String,
    pub input_file: PathBuf,
}

/// Counts of one run.
#[derive(Debug, Default)]
pub struct Stats {
    pub execs: u64,
    pub accepted: u64,
    pub rejected: u64,
    /// Executions that violated a property (all of them; `findings` keeps the first few).
    pub failed: u64,
    pub seconds: f64,
    pub findings: Vec<Finding>,
}

/// At most this many findings are kept per run (the first ones; the rest are counted).
const MAX_FINDINGS: usize = 8;

thread_local! {
    static SILENT: Cell<bool> = const { Cell::new(false) };
    static LAST_PANIC: RefCell<String> = const { RefCell::new(String::new()) };
}

fn install_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if SILENT.with(Cell::get) {
                let at = info
                    .location()
                    .map(|l| format!("{}:{}", l.file(), l.line()))
                    .unwrap_or_default();
                let msg = info
                    .payload()
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| info.payload().downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "<non-string payload>".into());
                LAST_PANIC.with(|p| *p.borrow_mut() = format!("{msg} at {at}"));
            } else {
                previous(info);
            }
        }));
    });
}

/// Runs `target` on `input` once; `Err(what)` when a property failed.
pub fn execute(target: &Target, input: &[u8]) -> Result<Verdict, String> {
    install_hook();
    SILENT.with(|s| s.set(true));
    let result = panic::catch_unwind(AssertUnwindSafe(|| (target.run)(input)));
    SILENT.with(|s| s.set(false));
    match result {
        Err(_) => Err(format!(
            "panicked: {}",
            LAST_PANIC.with(|p| p.borrow().clone())
        )),
        Ok(Verdict::Rejected(msg)) if msg.trim().is_empty() || !(target.clear)(&msg) => {
            Err(format!("unclear error: {msg:?}"))
        }
        Ok(verdict) => Ok(verdict),
    }
}

/// Where findings are written: `$CAMRL_FUZZ_FINDINGS`, else the test target's temp folder.
fn findings_dir(target: &str) -> PathBuf {
    let root = std::env::var_os("CAMRL_FUZZ_FINDINGS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fuzz-findings"));
    root.join(target)
}

/// FNV-1a of the input: a stable file name.
fn fingerprint(input: &[u8]) -> u64 {
    input.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn record(target: &Target, input: &[u8], what: String, stats: &mut Stats) {
    stats.failed += 1;
    if stats.findings.len() >= MAX_FINDINGS {
        return;
    }
    let dir = findings_dir(target.name);
    let file = dir.join(format!("finding-{:016x}.bin", fingerprint(input)));
    // The finding is reported even if it cannot be written; the write error goes with it.
    let what = match std::fs::create_dir_all(&dir).and_then(|()| std::fs::write(&file, input)) {
        Ok(()) => what,
        Err(e) => format!("{what} (input not written: {e})"),
    };
    stats.findings.push(Finding {
        what,
        input_file: file,
    });
}

/// Runs every corpus entry, then mutants until `budget` is spent (see the module docs).
pub fn fuzz(target: &Target, corpus: &[Vec<u8>], budget: Budget) -> Stats {
    let start = Instant::now();
    let mut stats = Stats::default();
    let mut rng = Rng::new(budget.seed ^ fingerprint(target.name.as_bytes()));
    let tally = |input: &[u8], stats: &mut Stats| {
        stats.execs += 1;
        match execute(target, input) {
            Ok(Verdict::Accepted) => stats.accepted += 1,
            Ok(Verdict::Rejected(_)) => stats.rejected += 1,
            Err(what) => record(target, input, what, stats),
        }
    };
    for seed in corpus {
        tally(seed, &mut stats);
    }
    let mut mutants = 0u64;
    while !corpus.is_empty()
        && (mutants < budget.min_mutants
            || (stats.execs < budget.max_execs && start.elapsed() < budget.max_time))
    {
        mutants += 1;
        let parent = &corpus[rng.below(corpus.len())];
        let input = mutate(&mut rng, parent, corpus, target.dictionary);
        tally(&input, &mut stats);
    }
    stats.seconds = start.elapsed().as_secs_f64();
    stats
}
