//! Pairing two evaluation reports case by case and testing them metric by metric with the
//! Wilcoxon signed-rank test, as the paper's Table 5.
//!
//! Owns the pairing rules and the comparison table. It does not own the test itself
//! (`wilcoxon.rs`) nor running evaluations (`runner.rs`).
//!
//! How it works:
//! 1. the two reports must describe the same case set: same scenario, preset, number of
//!    humans and phase, the same number of episodes, and episode `i` of both the same case
//!    index and seed (else a [`CompareError`] naming the first difference);
//! 2. per [`PairedMetric`], the paired samples are: success 1/0 and collision 1/0 for every
//!    case; time to goal and path length for the cases that *both* methods finished
//!    successfully (the others have no time to goal);
//! 3. each metric is tested with `x` = the first report ("pair 1"), `y` = the second, under the
//!    given alternative (the paper: one-sided `less`, H1 "pair 1 is less than pair 2");
//! 4. [`ComparisonTable`] renders comparisons as Markdown: the paper's layout (z and p per
//!    metric) and a detailed one (pairs, means, W, method).
//!
//! Reading the paper's direction: with `less` and CAM-RL as pair 1, a small p for collision,
//! time or path length supports "CAM-RL's values are lower"; for success a small p would mean
//! CAM-RL succeeds *less* often. Use `greater` for "pair 1 succeeds more often".

use super::report::EvalReport;
use super::wilcoxon::{wilcoxon, Alternative, WilcoxonError, WilcoxonOptions, WilcoxonResult};
use crate::sim::{EpisodeRecord, Outcome, Phase, Preset, ScenarioKind};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

/// Errors pairing two reports.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CompareError {
    /// The reports differ in their setting, so their cases are different worlds.
    #[error("`{first_policy}` and `{second_policy}` were evaluated in different settings: {what} {first} vs {second}")]
    Setting {
        /// Which setting (`scenario`, `preset`, `humans`, `phase`).
        what: &'static str,
        /// The first report's value.
        first: String,
        /// The second report's value.
        second: String,
        /// The first report's policy.
        first_policy: String,
        /// The second report's policy.
        second_policy: String,
    },
    /// The reports hold different numbers of episodes.
    #[error("`{first_policy}` has {first} episodes but `{second_policy}` has {second}: evaluate both on the same cases")]
    CaseCount {
        /// Episodes of the first report.
        first: usize,
        /// Episodes of the second report.
        second: usize,
        /// The first report's policy.
        first_policy: String,
        /// The second report's policy.
        second_policy: String,
    },
    /// Episode `index` is not the same case in both reports.
    #[error(
        "episode {index} is case {first_case} (seed {first_seed}) in the first report but case {second_case} \
         (seed {second_seed}) in the second: the reports do not pair"
    )]
    SeedMismatch {
        /// Position in the episode lists.
        index: usize,
        /// Case index in the first report.
        first_case: usize,
        /// Seed in the first report.
        first_seed: u64,
        /// Case index in the second report.
        second_case: usize,
        /// Seed in the second report.
        second_seed: u64,
    },
    /// A report file could not be read.
    #[error("{path}: {reason}")]
    Read {
        /// The file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// The test failed on a metric's samples (e.g. a non-finite time).
    #[error("{metric}: {source}")]
    Test {
        /// The metric.
        metric: PairedMetric,
        /// The test's error.
        source: WilcoxonError,
    },
}

/// A per-case quantity compared between two methods (the columns of Table 5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PairedMetric {
    /// 1 when the case ended in success, else 0 (every case).
    Success,
    /// 1 when the case ended in a collision, else 0 (every case).
    Collision,
    /// Time to goal, s (cases both methods finished successfully).
    Time,
    /// Path length, m (cases both methods finished successfully).
    PathLength,
}

impl PairedMetric {
    /// The four metrics, in Table 5's order.
    pub const ALL: [PairedMetric; 4] = [
        PairedMetric::Success,
        PairedMetric::Collision,
        PairedMetric::Time,
        PairedMetric::PathLength,
    ];

    /// Whether only cases that both methods finished successfully are paired.
    pub fn successes_only(self) -> bool {
        matches!(self, PairedMetric::Time | PairedMetric::PathLength)
    }

    /// The value of one episode.
    pub fn value(self, r: &EpisodeRecord) -> f64 {
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        match self {
            PairedMetric::Success => flag(r.outcome == Outcome::Success),
            PairedMetric::Collision => flag(r.outcome == Outcome::Collision),
            PairedMetric::Time => r.time,
            PairedMetric::PathLength => r.path_length,
        }
    }
}

impl fmt::Display for PairedMetric {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PairedMetric::Success => "success",
            PairedMetric::Collision => "collision",
            PairedMetric::Time => "time",
            PairedMetric::PathLength => "path length",
        })
    }
}

/// The test of one metric.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricTest {
    /// The metric.
    pub metric: PairedMetric,
    /// Pairs tested (all cases, or those both methods finished successfully).
    pub pairs: usize,
    /// Mean of the first method over the tested pairs (`None` without pairs).
    pub mean_first: Option<f64>,
    /// Mean of the second method over the tested pairs (`None` without pairs).
    pub mean_second: Option<f64>,
    /// The signed-rank test (`None` without pairs).
    pub result: Option<WilcoxonResult>,
}

/// Two methods compared on the same cases.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// The first method ("pair 1", `x`).
    pub first: String,
    /// The second method ("pair 2", `y`).
    pub second: String,
    /// The scenario.
    pub scenario: ScenarioKind,
    /// The preset.
    pub preset: Preset,
    /// Number of humans.
    pub n_humans: usize,
    /// The case set.
    pub phase: Phase,
    /// Cases paired.
    pub cases: usize,
    /// The test's options (alternative, correction, method).
    pub options: WilcoxonOptions,
    /// One test per metric, in [`PairedMetric::ALL`] order.
    pub tests: Vec<MetricTest>,
}

impl Comparison {
    /// The test of `metric`.
    pub fn test(&self, metric: PairedMetric) -> Option<&MetricTest> {
        self.tests.iter().find(|t| t.metric == metric)
    }
}

/// Checks that `first` and `second` pair case by case (see the module docs).
pub fn check_pairing(first: &EvalReport, second: &EvalReport) -> Result<(), CompareError> {
    let setting = |what: &'static str, a: String, b: String| {
        if a == b {
            Ok(())
        } else {
            Err(CompareError::Setting {
                what,
                first: a,
                second: b,
                first_policy: first.policy.clone(),
                second_policy: second.policy.clone(),
            })
        }
    };
    setting(
        "scenario",
        first.scenario.to_string(),
        second.scenario.to_string(),
    )?;
    setting(
        "preset",
        first.preset.to_string(),
        second.preset.to_string(),
    )?;
    setting(
        "humans",
        first.n_humans.to_string(),
        second.n_humans.to_string(),
    )?;
    setting(
        "phase",
        format!("{:?}", first.phase),
        format!("{:?}", second.phase),
    )?;
    if first.episodes.len() != second.episodes.len() {
        return Err(CompareError::CaseCount {
            first: first.episodes.len(),
            second: second.episodes.len(),
            first_policy: first.policy.clone(),
            second_policy: second.policy.clone(),
        });
    }
    for (index, (a, b)) in first.episodes.iter().zip(&second.episodes).enumerate() {
        if a.seed != b.seed || a.case != b.case {
            return Err(CompareError::SeedMismatch {
                index,
                first_case: a.case,
                first_seed: a.seed,
                second_case: b.case,
                second_seed: b.seed,
            });
        }
    }
    Ok(())
}

/// The paired samples `(x, y)` of `metric`, in case order (after [`check_pairing`]).
pub fn paired_samples(
    first: &EvalReport,
    second: &EvalReport,
    metric: PairedMetric,
) -> Result<(Vec<f64>, Vec<f64>), CompareError> {
    check_pairing(first, second)?;
    let both_succeeded = |a: &EpisodeRecord, b: &EpisodeRecord| {
        a.outcome == Outcome::Success && b.outcome == Outcome::Success
    };
    Ok(first
        .episodes
        .iter()
        .zip(&second.episodes)
        .filter(|(a, b)| !metric.successes_only() || both_succeeded(a, b))
        .map(|(a, b)| (metric.value(a), metric.value(b)))
        .unzip())
}

/// Compares `first` ("pair 1") with `second` ("pair 2") on every [`PairedMetric`].
///
/// ```no_run
/// use camrl::eval::{compare_reports, read_report, ComparisonTable, WilcoxonOptions};
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let a = read_report("runs/eval/cam_rl.json".as_ref())?;
/// let b = read_report("runs/eval/sarl.json".as_ref())?;
/// let table = ComparisonTable { comparisons: vec![compare_reports(&a, &b, &WilcoxonOptions::paper())?] };
/// println!("{}", table.to_markdown());
/// # Ok(()) }
/// ```
pub fn compare_reports(
    first: &EvalReport,
    second: &EvalReport,
    options: &WilcoxonOptions,
) -> Result<Comparison, CompareError> {
    check_pairing(first, second)?;
    let mut tests = Vec::with_capacity(PairedMetric::ALL.len());
    for metric in PairedMetric::ALL {
        let (x, y) = paired_samples(first, second, metric)?;
        let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
        let result = if x.is_empty() {
            None
        } else {
            Some(
                wilcoxon(&x, &y, options)
                    .map_err(|source| CompareError::Test { metric, source })?,
            )
        };
        tests.push(MetricTest {
            metric,
            pairs: x.len(),
            mean_first: mean(&x),
            mean_second: mean(&y),
            result,
        });
    }
    Ok(Comparison {
        first: first.policy.clone(),
        second: second.policy.clone(),
        scenario: first.scenario,
        preset: first.preset,
        n_humans: first.n_humans,
        phase: first.phase,
        cases: first.episodes.len(),
        options: *options,
        tests,
    })
}

/// Reads an evaluation report written by [`EvalReport::write_json`], as a [`CompareError`].
pub fn read_report(path: &Path) -> Result<EvalReport, CompareError> {
    EvalReport::read_json(path).map_err(|e| CompareError::Read {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

/// Comparisons rendered together (the paper's Table 5).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ComparisonTable {
    /// The comparisons, one row each.
    pub comparisons: Vec<Comparison>,
}

/// Significance level of the `*` marks.
const ALPHA: f64 = 0.05;

fn fmt_p(p: f64) -> String {
    let s = if p < 1e-3 {
        format!("{p:.2e}")
    } else {
        format!("{p:.4}")
    };
    if p < ALPHA {
        format!("{s} *")
    } else {
        s
    }
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.3}")).unwrap_or_else(|| "–".into())
}

impl ComparisonTable {
    /// One sentence stating the hypothesis of the rows (from the first comparison's options).
    pub fn hypothesis_note(&self) -> String {
        let o = self
            .comparisons
            .first()
            .map(|c| c.options)
            .unwrap_or_else(WilcoxonOptions::paper);
        let h1 = match o.alternative {
            Alternative::Less => {
                "pair 1's values are less than pair 2's (one-sided `less`, as the paper)"
            }
            Alternative::Greater => {
                "pair 1's values are greater than pair 2's (one-sided `greater`)"
            }
            Alternative::TwoSided => "pair 1's and pair 2's values differ (two-sided)",
        };
        format!(
            "Wilcoxon signed-rank test paired by test case (zeros dropped, tie-corrected{}); \
             H1: {h1}. `*`: p < {ALPHA}, H0 rejected. Time and path length pair only the cases both \
             methods reached the goal; `–`: no such case; p = 1 with z = 0 when all pairs are equal.\n",
            if o.correction { ", continuity-corrected" } else { "" }
        )
    }

    /// The paper's layout: one row per comparison, z and p per metric.
    pub fn to_markdown(&self) -> String {
        let mut s = String::from("| pair 1 | pair 2 | scenario | humans | cases |");
        for m in PairedMetric::ALL {
            s.push_str(&format!(" {m} z | {m} p |"));
        }
        s.push_str("\n|---|---|---|---|---|");
        s.push_str(&"---|---|".repeat(PairedMetric::ALL.len()));
        s.push('\n');
        for c in &self.comparisons {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} |",
                c.first, c.second, c.scenario, c.n_humans, c.cases
            ));
            for m in PairedMetric::ALL {
                match c.test(m).and_then(|t| t.result.as_ref()) {
                    Some(r) => s.push_str(&format!(" {:.3} | {} |", r.z, fmt_p(r.p))),
                    None => s.push_str(" – | – |"),
                }
            }
            s.push('\n');
        }
        s
    }

    /// One row per comparison and metric: pairs, non-zero differences, means, W, z, p, method.
    pub fn details_markdown(&self) -> String {
        let mut s = String::from(
            "| pair 1 | pair 2 | scenario | humans | metric | pairs | non-zero | mean 1 | mean 2 | W | z | p | p from |\n\
             |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for c in &self.comparisons {
            for t in &c.tests {
                let head = format!(
                    "| {} | {} | {} | {} | {} | {} |",
                    c.first, c.second, c.scenario, c.n_humans, t.metric, t.pairs
                );
                let means = format!(" {} | {} |", fmt_opt(t.mean_first), fmt_opt(t.mean_second));
                match &t.result {
                    Some(r) => s.push_str(&format!(
                        "{head} {} |{means} {:.1} | {:.3} | {} | {} |\n",
                        r.n_nonzero,
                        r.statistic,
                        r.z,
                        fmt_p(r.p),
                        r.method
                    )),
                    None => s.push_str(&format!("{head} 0 |{means} – | – | – | – |\n")),
                }
            }
        }
        s
    }
}

impl fmt::Display for ComparisonTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}\n{}", self.hypothesis_note(), self.to_markdown())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(case: usize, outcome: Outcome, time: f64, path: f64) -> EpisodeRecord {
        EpisodeRecord {
            case,
            seed: 1000 + case as u64,
            outcome,
            time,
            path_length: path,
            min_separation: 0.5,
            discomfort_steps: 0,
            steps: (time / 0.25) as usize,
            discounted_return: 0.0,
        }
    }

    fn report(policy: &str, episodes: Vec<EpisodeRecord>) -> EvalReport {
        EvalReport {
            policy: policy.into(),
            scenario: ScenarioKind::Circle,
            preset: Preset::Paper,
            n_humans: 5,
            phase: Phase::Test,
            seeds: episodes.iter().map(|r| r.seed).collect(),
            metrics: crate::sim::Metrics::from_records(&episodes),
            episodes,
        }
    }

    fn pair() -> (EvalReport, EvalReport) {
        use Outcome::*;
        let a = (0..20)
            .map(|i| match i % 5 {
                4 => rec(i, Collision, 5.0, 4.0),
                _ => rec(i, Success, 17.0 + 0.1 * i as f64, 16.2 + 0.05 * i as f64),
            })
            .collect();
        let b = (0..20)
            .map(|i| match i % 4 {
                3 => rec(i, Timeout, 30.0, 20.0),
                _ => rec(i, Success, 18.0 + 0.07 * i as f64, 16.5 + 0.03 * i as f64),
            })
            .collect();
        (report("a", a), report("b", b))
    }

    #[test]
    fn pairs_every_case_for_outcomes_and_common_successes_for_time() {
        let (a, b) = pair();
        let c = compare_reports(&a, &b, &WilcoxonOptions::paper()).unwrap();
        assert_eq!(
            (c.first.as_str(), c.second.as_str(), c.cases),
            ("a", "b", 20)
        );
        let t = |m| c.test(m).unwrap();
        assert_eq!(t(PairedMetric::Success).pairs, 20);
        assert_eq!(t(PairedMetric::Collision).pairs, 20);
        // a fails on i % 5 == 4, b on i % 4 == 3: both succeed on 20 − 4 − 5 + 1 (i = 19) = 12.
        assert_eq!(t(PairedMetric::Time).pairs, 12);
        assert_eq!(t(PairedMetric::PathLength).pairs, 12);
        assert_eq!(t(PairedMetric::Success).mean_first, Some(16.0 / 20.0));
        assert_eq!(t(PairedMetric::Success).mean_second, Some(15.0 / 20.0));
        // a is faster on every common success: `less` is significant for time.
        let time = t(PairedMetric::Time).result.unwrap();
        assert!(time.z < 0.0 && time.p < 0.01, "{time:?}");
        let (x, y) = paired_samples(&a, &b, PairedMetric::Time).unwrap();
        assert_eq!(time, wilcoxon(&x, &y, &WilcoxonOptions::paper()).unwrap());
    }

    #[test]
    fn refuses_reports_that_do_not_pair() {
        let (a, mut b) = pair();
        b.episodes[3].seed = 7;
        let e = compare_reports(&a, &b, &WilcoxonOptions::paper()).unwrap_err();
        assert!(
            matches!(
                e,
                CompareError::SeedMismatch {
                    index: 3,
                    first_seed: 1003,
                    second_seed: 7,
                    ..
                }
            ),
            "{e}"
        );
        let (a, mut b) = pair();
        b.episodes.pop();
        assert!(matches!(
            compare_reports(&a, &b, &WilcoxonOptions::paper()),
            Err(CompareError::CaseCount { .. })
        ));
        let (a, mut b) = pair();
        b.scenario = ScenarioKind::Square;
        let e = compare_reports(&a, &b, &WilcoxonOptions::paper()).unwrap_err();
        assert!(e.to_string().contains("scenario circle vs square"), "{e}");
    }

    #[test]
    fn reads_back_written_reports() {
        let (a, _) = pair();
        let dir = std::env::temp_dir().join(format!("camrl_compare_{}", std::process::id()));
        let path = dir.join("a.json");
        a.write_json(&path).unwrap();
        let back = read_report(&path);
        std::fs::remove_dir_all(&dir).ok();
        assert_eq!(back.unwrap(), a);
        let e = read_report(Path::new("/nonexistent/report.json")).unwrap_err();
        assert!(matches!(e, CompareError::Read { .. }), "{e}");
    }

    #[test]
    fn renders_both_layouts() {
        let (a, b) = pair();
        let mut none = b.clone();
        none.policy = "never".into();
        for r in &mut none.episodes {
            r.outcome = Outcome::Timeout;
        }
        let table = ComparisonTable {
            comparisons: vec![
                compare_reports(&a, &b, &WilcoxonOptions::paper()).unwrap(),
                compare_reports(&a, &none, &WilcoxonOptions::paper()).unwrap(),
            ],
        };
        let md = table.to_markdown();
        assert_eq!(md.lines().count(), 4, "{md}");
        assert!(md.lines().all(|l| l.matches('|').count() == 14), "{md}");
        assert!(md.contains("| a | never | circle | 5 | 20 |"), "{md}");
        let details = table.details_markdown();
        assert_eq!(details.lines().count(), 2 + 8, "{details}");
        assert!(
            details.contains("| a | never | circle | 5 | time | 0 | 0 |"),
            "{details}"
        );
        assert!(table.to_string().contains("one-sided `less`"));
    }
}
