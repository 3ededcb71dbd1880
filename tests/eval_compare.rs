//! Comparing two real evaluations case by case: ORCA robots with safety space 0 and 0.15 on 20
//! paper-preset test cases with 5 humans. Checks the pairing, the counts, that reports of
//! other cases are refused, that the Wilcoxon outputs agree with a direct computation from the
//! episodes, and the `camrl compare` command on the written JSON.

use camrl::eval::{
    compare_reports, evaluate, normal_cdf, paired_samples, wilcoxon, CompareError, EvalError,
    EvalReport, EvalSpec, PValueMethod, PairedMetric, WilcoxonOptions,
};
use camrl::sim::{
    EpisodeRecord, OrcaParams, OrcaRobot, Outcome, Phase, Preset, RobotPolicy, ScenarioKind,
    SimConfig,
};

const CASES: usize = 20;

fn spec(first_case: usize) -> EvalSpec {
    EvalSpec {
        sim: SimConfig::preset(Preset::Paper),
        scenario: ScenarioKind::Circle,
        n_humans: 5,
        phase: Phase::Test,
        first_case,
        cases: CASES,
    }
}

fn orca(spec: &EvalSpec, safety_space: f64, name: &str) -> EvalReport {
    let params = OrcaParams {
        safety_space,
        ..spec.sim.orca
    };
    let factory =
        move || -> Result<Box<dyn RobotPolicy>, EvalError> { Ok(Box::new(OrcaRobot::new(params))) };
    evaluate(spec, name, &factory, 2, false).expect("evaluation runs")
}

/// Average ranks of |d| over the non-zero d, by counting (independent of the library's sort).
fn direct_ranks(d: &[f64]) -> Vec<f64> {
    d.iter()
        .map(|a| {
            let less = d.iter().filter(|b| b.abs() < a.abs()).count() as f64;
            let equal = d.iter().filter(|b| b.abs() == a.abs()).count() as f64;
            less + (equal + 1.0) / 2.0
        })
        .collect()
}

/// R+, and the tie-corrected z of the normal approximation, straight from the definitions.
fn direct_z(x: &[f64], y: &[f64]) -> (f64, f64, bool) {
    let d: Vec<f64> = x
        .iter()
        .zip(y)
        .map(|(a, b)| a - b)
        .filter(|v| *v != 0.0)
        .collect();
    let ranks = direct_ranks(&d);
    let r_plus: f64 = d
        .iter()
        .zip(&ranks)
        .filter(|(v, _)| **v > 0.0)
        .map(|(_, r)| r)
        .sum();
    let n = d.len() as f64;
    let mut ties = 0.0;
    for (i, a) in d.iter().enumerate() {
        // Count each tie group once, at its first member.
        if d[..i].iter().all(|b| b.abs() != a.abs()) {
            let t = d.iter().filter(|b| b.abs() == a.abs()).count() as f64;
            ties += t * t * t - t;
        }
    }
    let var = (n * (n + 1.0) * (2.0 * n + 1.0) - ties / 2.0) / 24.0;
    (
        r_plus,
        (r_plus - n * (n + 1.0) / 4.0) / var.sqrt(),
        ties > 0.0,
    )
}

/// The one-sided `less` p value by enumerating every sign assignment of the non-zero
/// differences (exact without ties; SciPy's exhaustive permutation test with them).
fn brute_force_less(x: &[f64], y: &[f64]) -> f64 {
    let d: Vec<f64> = x
        .iter()
        .zip(y)
        .map(|(a, b)| a - b)
        .filter(|v| *v != 0.0)
        .collect();
    let ranks = direct_ranks(&d);
    let r_plus: f64 = d
        .iter()
        .zip(&ranks)
        .filter(|(v, _)| **v > 0.0)
        .map(|(_, r)| r)
        .sum();
    let n = d.len();
    let hits = (0u32..1 << n)
        .filter(|m| {
            (0..n)
                .filter(|i| m >> i & 1 == 1)
                .map(|i| ranks[i])
                .sum::<f64>()
                <= r_plus
        })
        .count();
    hits as f64 / f64::from(1u32 << n)
}

fn both_succeeded(a: &EpisodeRecord, b: &EpisodeRecord) -> bool {
    a.outcome == Outcome::Success && b.outcome == Outcome::Success
}

#[test]
fn compares_two_real_evaluations_case_by_case() {
    let s = spec(0);
    let tight = orca(&s, 0.0, "orca_ss0");
    let wide = orca(&s, 0.15, "orca_ss015");
    let c = compare_reports(&tight, &wide, &WilcoxonOptions::paper()).expect("same cases pair");
    assert_eq!(
        (c.first.as_str(), c.second.as_str(), c.cases, c.n_humans),
        ("orca_ss0", "orca_ss015", CASES, 5)
    );
    assert_eq!(
        c.tests.iter().map(|t| t.metric).collect::<Vec<_>>(),
        PairedMetric::ALL.to_vec()
    );

    // Counts: outcomes pair every case, time and path only common successes.
    let common = tight
        .episodes
        .iter()
        .zip(&wide.episodes)
        .filter(|(a, b)| both_succeeded(a, b))
        .count();
    let success = c.test(PairedMetric::Success).unwrap();
    assert_eq!(success.pairs, CASES);
    assert_eq!(success.mean_first, Some(tight.metrics.success_rate));
    assert_eq!(success.mean_second, Some(wide.metrics.success_rate));
    assert_eq!(
        c.test(PairedMetric::Collision).unwrap().mean_first,
        Some(tight.metrics.collision_rate)
    );
    assert_eq!(c.test(PairedMetric::Time).unwrap().pairs, common);
    assert_eq!(c.test(PairedMetric::PathLength).unwrap().pairs, common);
    assert!(
        common >= 5,
        "ORCA should reach the goal in most of the 20 cases (got {common})"
    );

    // Every metric agrees with the test computed straight from the episodes.
    for t in &c.tests {
        let pairs: Vec<(&EpisodeRecord, &EpisodeRecord)> = tight
            .episodes
            .iter()
            .zip(&wide.episodes)
            .filter(|(a, b)| !t.metric.successes_only() || both_succeeded(a, b))
            .collect();
        assert!(pairs
            .iter()
            .all(|(a, b)| a.seed == b.seed && a.case == b.case));
        let (x, y): (Vec<f64>, Vec<f64>) = pairs
            .iter()
            .map(|(a, b)| (t.metric.value(a), t.metric.value(b)))
            .unzip();
        assert_eq!(
            paired_samples(&tight, &wide, t.metric).unwrap(),
            (x.clone(), y.clone())
        );
        let r = t.result.expect("pairs exist");
        assert_eq!(r, wilcoxon(&x, &y, &WilcoxonOptions::paper()).unwrap());
        let (r_plus, z, ties) = direct_z(&x, &y);
        if r.n_nonzero == 0 {
            assert_eq!((r.z, r.p), (0.0, 1.0), "{}", t.metric);
            continue;
        }
        assert!(
            (r.r_plus - r_plus).abs() < 1e-9,
            "{}: R+ {} vs {r_plus}",
            t.metric,
            r.r_plus
        );
        assert_eq!(r.statistic, r.r_plus, "one-sided: W = R+");
        assert!((r.z - z).abs() < 1e-12, "{}: z {} vs {z}", t.metric, r.z);
        assert_eq!(r.ties, ties);
        match r.method {
            PValueMethod::Asymptotic => {
                assert!((r.p - normal_cdf(z)).abs() < 1e-15, "{}", t.metric)
            }
            // Exact (no ties) and the permutation test (ties or zeros, ≤ 13 pairs) both count
            // sign assignments: the enumeration reproduces either.
            PValueMethod::Exact | PValueMethod::Permutation => {
                let p = brute_force_less(&x, &y);
                assert!(
                    (r.p - p).abs() < 1e-12,
                    "{}: {} p {} vs enumeration {p}",
                    t.metric,
                    r.method,
                    r.p
                );
            }
        }
    }
    // Outcomes are 0/1: tied, so the p values come from the normal approximation (n = 20 > 13).
    let s_res = success.result.unwrap();
    assert!(s_res.n_nonzero == 0 || s_res.method == PValueMethod::Asymptotic);

    // The other direction mirrors: z flips sign.
    let back = compare_reports(&wide, &tight, &WilcoxonOptions::paper()).unwrap();
    for (f, b) in c.tests.iter().zip(&back.tests) {
        let (f, b) = (f.result.unwrap(), b.result.unwrap());
        assert!((f.z + b.z).abs() < 1e-12);
    }
}

#[test]
fn refuses_reports_of_other_cases() {
    let a = orca(&spec(0), 0.0, "a");
    let shifted = orca(&spec(1), 0.15, "b");
    match compare_reports(&a, &shifted, &WilcoxonOptions::paper()) {
        Err(CompareError::SeedMismatch {
            index: 0,
            first_seed: 1000,
            second_seed: 1001,
            ..
        }) => {}
        other => panic!("expected a seed mismatch at episode 0, got {other:?}"),
    }
    let mut short = a.clone();
    short.episodes.truncate(CASES - 1);
    assert!(matches!(
        compare_reports(&a, &short, &WilcoxonOptions::paper()),
        Err(CompareError::CaseCount {
            first: CASES,
            second: 19,
            ..
        })
    ));
    let mut square = a.clone();
    square.scenario = ScenarioKind::Square;
    let e = compare_reports(&a, &square, &WilcoxonOptions::paper()).unwrap_err();
    assert!(e.to_string().contains("scenario"), "{e}");
}

#[test]
fn compare_command_prints_both_tables() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec(0);
    let (pa, pb) = (dir.path().join("a.json"), dir.path().join("b.json"));
    orca(&s, 0.0, "orca_ss0").write_json(&pa).unwrap();
    orca(&s, 0.15, "orca_ss015").write_json(&pb).unwrap();
    let md = dir.path().join("t.md");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_camrl"))
        .args([
            "compare",
            pa.to_str().unwrap(),
            pb.to_str().unwrap(),
            "--details",
            "--markdown",
            md.to_str().unwrap(),
        ])
        .output()
        .expect("camrl runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("| orca_ss0 | circle | 5 | 20 |"),
        "metrics table: {stdout}"
    );
    assert!(
        stdout.contains("| orca_ss0 | orca_ss015 | circle | 5 | 20 |"),
        "Wilcoxon table: {stdout}"
    );
    assert!(stdout.contains("one-sided `less`"), "{stdout}");
    assert_eq!(std::fs::read_to_string(&md).unwrap(), stdout);

    // Other cases: a clear error, exit code 2.
    let pc = dir.path().join("c.json");
    orca(&spec(3), 0.15, "orca_ss015").write_json(&pc).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_camrl"))
        .args([
            "compare",
            pa.to_str().unwrap(),
            pc.to_str().unwrap(),
            "--alternative",
            "greater",
        ])
        .output()
        .expect("camrl runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("do not pair"), "{stderr}");
}

#[test]
fn sim_command_writes_one_csv_row_per_step() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("episode.csv");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_camrl"))
        .args(["sim", "--humans", "5", "--case", "0", "--csv"])
        .arg(&csv)
        .output()
        .expect("camrl runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    // "seed 1000: success after 17.25 s, …": one row per 0.25 s step plus the start
    let time: f64 = stdout
        .split(" after ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no episode time in {stdout}"));
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows[0].len(), 4 + 2 * 5, "{:?}", rows[0]);
    assert_eq!(rows.len(), 2 + (time / 0.25).round() as usize);
    assert!(rows[1..].iter().all(|r| r.len() == rows[0].len()));
    // the robot starts where the circle crossing puts it: on the circle, below the centre
    let y0: f64 = rows[1][3].parse().unwrap();
    assert!(y0 < -1.0, "{y0}");
}

#[test]
fn a_closed_pipe_ends_the_cli_without_a_panic() {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_camrl"))
        .args(["sim", "--humans", "5", "--case", "0"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("camrl runs");
    // `camrl sim | head -0`: the reader is gone before the first line is written
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{:?}", out.status);
}
