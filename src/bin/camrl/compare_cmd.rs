//! `camrl compare A.json B.json [C.json …]`: the metrics table of every report, then the
//! Wilcoxon signed-rank test of the first report against each other one (the paper's Table 5).
//!
//! 1. read every report (`camrl eval` / `camrl reproduce` JSON);
//! 2. print the metrics table of all of them;
//! 3. pair the first with each other case by case (same cases required) and print the z and p
//!    of success, collision, time and path length, with the hypothesis' direction stated;
//! 4. optionally write both tables to a Markdown file and the comparisons to JSON.

use anyhow::{bail, Context, Result};
use camrl::eval::{
    compare_reports, metrics_table, read_report, Alternative, ComparisonTable, EvalReport,
    WilcoxonMethod, WilcoxonOptions,
};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `camrl compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Evaluation reports (JSON); the first is "pair 1" of every test.
    #[arg(required = true, num_args = 2..)]
    reports: Vec<PathBuf>,
    /// Alternative hypothesis about pair 1 − pair 2: `less` (the paper), `greater` or `two-sided`.
    #[arg(long, default_value = "less")]
    alternative: Alternative,
    /// Apply the continuity correction to z (SciPy's `correction=True`; default off, as SciPy).
    #[arg(long)]
    correction: bool,
    /// p-value method: `auto` (SciPy's rule), `exact` or `asymptotic`.
    #[arg(long, default_value = "auto", value_parser = parse_method)]
    method: WilcoxonMethod,
    /// Also print one row per metric (pairs, means, W, method).
    #[arg(long)]
    details: bool,
    /// Write the tables to this Markdown file.
    #[arg(long)]
    markdown: Option<PathBuf>,
    /// Write the comparisons to this JSON file.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// Parses `auto`, `exact` or `asymptotic`.
pub fn parse_method(s: &str) -> Result<WilcoxonMethod, String> {
    match s {
        "auto" => Ok(WilcoxonMethod::Auto),
        "exact" => Ok(WilcoxonMethod::Exact),
        "asymptotic" | "normal" => Ok(WilcoxonMethod::Asymptotic),
        other => Err(format!(
            "unknown method `{other}` (expected auto, exact or asymptotic)"
        )),
    }
}

/// Runs `camrl compare`.
pub fn run(a: CompareArgs) -> Result<()> {
    if a.reports.len() < 2 {
        bail!("compare needs at least two reports");
    }
    let mut reports = a
        .reports
        .iter()
        .map(|p| read_report(p).with_context(|| format!("reading report {}", p.display())))
        .collect::<Result<Vec<_>>>()?;
    label_duplicates(&mut reports, &a.reports);
    let options = WilcoxonOptions {
        alternative: a.alternative,
        correction: a.correction,
        method: a.method,
    };
    let mut table = ComparisonTable::default();
    for (path, other) in a.reports.iter().zip(&reports).skip(1) {
        let c = compare_reports(&reports[0], other, &options).with_context(|| {
            format!("pairing {} with {}", a.reports[0].display(), path.display())
        })?;
        table.comparisons.push(c);
    }
    let refs: Vec<&EvalReport> = reports.iter().collect();
    let text = render(&refs, &table, a.details);
    print!("{text}");
    if let Some(path) = &a.markdown {
        write(path, &text)?;
        eprintln!("tables written to {}", path.display());
    }
    if let Some(path) = &a.json {
        write(path, &serde_json::to_string_pretty(&table)?)?;
        eprintln!("comparisons written to {}", path.display());
    }
    Ok(())
}

/// Reports of the same policy (e.g. two ORCA settings) get their file stem appended to the
/// name, so that the table rows can be told apart.
fn label_duplicates(reports: &mut [EvalReport], paths: &[PathBuf]) {
    let names: Vec<String> = reports.iter().map(|r| r.policy.clone()).collect();
    for (r, path) in reports.iter_mut().zip(paths) {
        if names.iter().filter(|n| **n == r.policy).count() > 1 {
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            r.policy = format!("{} ({stem})", r.policy);
        }
    }
}

/// The metrics table and the comparison table (with its hypothesis note) as Markdown.
pub fn render(reports: &[&EvalReport], table: &ComparisonTable, details: bool) -> String {
    let mut s = format!(
        "## Metrics\n\n{}\n## Wilcoxon signed-rank test\n\n",
        metrics_table(reports)
    );
    s.push_str(&table.hypothesis_note());
    s.push('\n');
    s.push_str(&table.to_markdown());
    if details {
        s.push('\n');
        s.push_str(&table.details_markdown());
    }
    s
}

/// Writes `text` to `path`, creating its folder.
pub fn write(path: &std::path::Path, text: &str) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}
