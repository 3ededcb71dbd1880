//! `camrl reproduce --models DIR`: the paper's evaluation matrix, tables and Fig. 5 plots.
//!
//! 1. methods: `orca` always, the `oracle` reference (robot invisible only: it plans through
//!    the humans' known future, "what any policy could achieve here"), and `cadrl`, `lstm_rl`, `sarl`, `cam_rl` where
//!    `DIR/<name>.safetensors` exists (a missing one is skipped with a loud warning), and
//!    `<name>_5h` rows in Table 4 where a model trained for that crowd size,
//!    `DIR/<name>_5h.safetensors`, exists (the "5-human models"); every policy is
//!    built once up front so that a broken model file fails before any evaluation;
//! 2. worlds: Table 3 = circle and square crossing with 10 humans (the models were trained on
//!    circle crossing with 10 humans), Table 4 = the same with 5 humans; `--cases` test cases
//!    each (seeds 1000 + i, the paper: 500);
//! 3. every (world, method) is evaluated with `eval::evaluate` and its report written to
//!    `<out>/<method>_<scenario>_<n>h.json` (`--resume` reuses a report that matches); with
//!    `--nav-params` CAM-RL and the oracle again as deployed (`_deployed`: the node's
//!    limits), with `--add-visible` every method but the oracle again with humans that react
//!    to the robot (`_visible`);
//! 4. Table 5: CAM-RL ("pair 1") against each other method on circle crossing with 10 humans,
//!    one-sided `less`, z and p per metric;
//! 5. Tables 3–5 are printed and written to `<out>/tables.md`; Fig. 5: one test case
//!    (`--case`) of circle crossing with 10 humans is run by every method and drawn to
//!    `<out>/fig5_<method>.png`.

use crate::common::{PolicyArgs, PreparedPolicy};
use crate::compare_cmd::write;
use anyhow::{Context, Result};
use camrl::eval::{
    compare_reports, evaluate, metrics_table, plot_trajectory, read_report, ComparisonTable,
    EvalError, EvalReport, EvalSpec, WilcoxonOptions,
};
use camrl::sim::{case_seed, run_episode, scenario, Phase, Preset, ScenarioKind, SimConfig};
use clap::Args;
use std::path::{Path, PathBuf};

/// Arguments of `camrl reproduce`.
#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Folder of the trained models: `cam_rl.safetensors`, `sarl.safetensors`,
    /// `lstm_rl.safetensors`, `cadrl.safetensors` (any missing is skipped).
    #[arg(long)]
    models: PathBuf,
    /// Test cases per (world, method) (the paper: 500).
    #[arg(long, default_value_t = 500)]
    cases: usize,
    /// Output folder for the reports, `tables.md` and the Fig. 5 plots.
    #[arg(long, default_value = "runs/reproduce")]
    out: PathBuf,
    /// Test case drawn for Fig. 5 (circle crossing, 10 humans).
    #[arg(long, default_value_t = 0)]
    case: usize,
    /// Preset: `paper` or `crowdnav`.
    #[arg(long, default_value = "paper")]
    preset: Preset,
    /// Humans react to the robot (default: the robot is invisible to them).
    #[arg(long, conflicts_with = "add_visible")]
    visible: bool,
    /// Also evaluate every method but the oracle with humans that react to the robot: rows
    /// `<method>_visible` in every table, and their own Wilcoxon test.
    #[arg(long)]
    add_visible: bool,
    /// Add CAM-RL-as-deployed rows: its commands through camrl_nav's speed and acceleration
    /// limits from this node parameter file (e.g. `params/camrl_nav.yaml`), and the oracle's
    /// row for the same base (it plans within the limits).
    #[arg(long, value_name = "FILE")]
    nav_params: Option<PathBuf>,
    /// Add rows of every learned method with the simulator's forecast in its lookahead
    /// (CrowdNav's `query_env = true`, the test protocol of the paper's code base).
    #[arg(long)]
    forecast: bool,
    /// Safety space of the ORCA baseline robot, m.
    #[arg(long, default_value_t = 0.0)]
    orca_safety_space: f64,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Reuse a report already in `--out` when it holds exactly the requested cases.
    #[arg(long)]
    resume: bool,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

/// The learned methods, in the paper's order (Fig. 5 a–d), each read from `<name>.safetensors`.
const LEARNED: [&str; 4] = ["cadrl", "lstm_rl", "sarl", "cam_rl"];

/// The reference planner (not a method: it knows the humans' future), left out of Table 5.
const ORACLE: &str = "oracle";

/// Suffix of the rows with humans that react to the robot (`--add-visible`).
const VISIBLE: &str = "_visible";

/// Suffix of the as-deployed rows (`--nav-params`).
const DEPLOYED: &str = "_deployed";

/// The method every Table 5 row starts from.
const PROPOSED: &str = "cam_rl";

/// (table, scenario, humans) of the evaluation matrix.
const WORLDS: [(u8, ScenarioKind, usize); 4] = [
    (3, ScenarioKind::Circle, 10),
    (3, ScenarioKind::Square, 10),
    (4, ScenarioKind::Circle, 5),
    (4, ScenarioKind::Square, 5),
];

/// Runs `camrl reproduce`.
pub fn run(a: ReproduceArgs) -> Result<()> {
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut sim = SimConfig::preset(a.preset);
    sim.robot_visible = a.visible;
    let (methods, skipped) = methods(&a)?;
    // Every model file is read once; fail early if one cannot make a policy.
    let mut prepared = Vec::with_capacity(methods.len());
    for (p, humans) in &methods {
        let policy = p
            .prepare(&sim)
            .with_context(|| format!("building `{}`", p.policy))?;
        policy
            .build()
            .with_context(|| format!("building `{}`", p.policy))?;
        prepared.push(Method::new(policy, *humans));
    }
    let methods = prepared;
    let names: Vec<&str> = methods.iter().map(|m| m.name.as_str()).collect();
    log::info!(
        "reproduce: methods {names:?}, {} cases per world, preset {}, output {}",
        a.cases,
        a.preset,
        a.out.display()
    );

    // Order of work (each report is written as it is done, so `--resume` continues): every
    // method in every world, the as-deployed rows in Table 3's circle world only (the node's
    // world), then the `_visible` rows, then the as-deployed rows of the other worlds (the
    // deployed oracle is the slowest row of all); the tables list them in world order.
    let spec = |sim: &SimConfig, kind, n_humans| EvalSpec {
        sim: sim.clone(),
        scenario: kind,
        n_humans,
        phase: Phase::Test,
        first_case: 0,
        cases: a.cases,
    };
    let deployed = |m: &Method| m.name.ends_with(DEPLOYED);
    let mut reports: Vec<EvalReport> = Vec::new();
    let mut later = Vec::new();
    for (w, &(_, kind, humans)) in WORLDS.iter().enumerate() {
        for m in methods.iter().filter(|m| m.runs_in(humans)) {
            if deployed(m) && w > 0 {
                later.push((kind, humans, m));
                continue;
            }
            reports.push(report_for(
                &a,
                &spec(&sim, kind, humans),
                &m.policy,
                &m.name,
            )?);
        }
    }
    if a.add_visible {
        let visible = SimConfig {
            robot_visible: true,
            ..sim.clone()
        };
        for &(_, kind, humans) in &WORLDS {
            for m in methods
                .iter()
                .filter(|m| m.runs_in(humans) && !m.name.starts_with(ORACLE) && !deployed(m))
            {
                let name = format!("{}{VISIBLE}", m.name);
                reports.push(report_for(
                    &a,
                    &spec(&visible, kind, humans),
                    &m.policy,
                    &name,
                )?);
            }
        }
    }
    for (kind, humans, m) in later {
        reports.push(report_for(
            &a,
            &spec(&sim, kind, humans),
            &m.policy,
            &m.name,
        )?);
    }
    // World order, then plain, as deployed, visible (stable: method order kept within).
    reports.sort_by_key(|r| {
        let world = WORLDS
            .iter()
            .position(|w| w.1 == r.scenario && w.2 == r.n_humans)
            .unwrap_or(WORLDS.len());
        let kind = if r.policy.ends_with(VISIBLE) {
            2
        } else {
            usize::from(r.policy.ends_with(DEPLOYED))
        };
        (world, kind)
    });

    let text = tables(&a, &reports, &skipped)?;
    print!("{text}");
    let plots = fig5(&a, &sim, &methods)?;
    let mut md = text;
    md.push_str(&format!(
        "\n## Fig. 5 — test case {} (seed {}), circle crossing, 10 humans\n\n",
        a.case,
        case_seed(Phase::Test, a.case)
    ));
    for (name, path) in &plots {
        md.push_str(&format!(
            "- {name}: `{}`\n",
            path.file_name().unwrap_or_default().to_string_lossy()
        ));
    }
    let tables_path = a.out.join("tables.md");
    write(&tables_path, &md)?;
    eprintln!(
        "tables written to {}; reports and plots in {}",
        tables_path.display(),
        a.out.display()
    );
    warn_skipped(&skipped, &a.models);
    Ok(())
}

/// A row of the matrix: a prepared policy, the name its reports carry, and the one crowd
/// size it runs in when its model was trained for that size (`<name>_<n>h.safetensors`).
struct Method {
    policy: PreparedPolicy,
    name: String,
    humans: Option<usize>,
}

impl Method {
    /// `policy`'s row; a crowd-size model's name is `<policy>_<n>h` + the policy's suffixes
    /// (`cam_rl_5h_deployed`).
    fn new(policy: PreparedPolicy, humans: Option<usize>) -> Self {
        let plain = policy.display_name();
        let name = match humans {
            Some(n) => {
                let base = policy.policy_name();
                let rest = plain.strip_prefix(base).unwrap_or("");
                format!("{base}_{n}h{rest}")
            }
            None => plain,
        };
        Method {
            policy,
            name,
            humans,
        }
    }

    fn runs_in(&self, humans: usize) -> bool {
        self.humans.is_none_or(|n| n == humans)
    }
}

/// The crowd sizes of the matrix other than the training one (10): those a
/// `<name>_<n>h.safetensors` model may be given for.
fn other_crowd_sizes() -> Vec<usize> {
    let mut sizes: Vec<usize> = WORLDS.iter().map(|w| w.2).filter(|&n| n != 10).collect();
    sizes.dedup();
    sizes
}

/// A method to run and the one crowd size it is limited to (`None`: every world).
type Planned = (PolicyArgs, Option<usize>);

/// The methods to run (ORCA first) and the learned ones skipped for want of a model file.
fn methods(a: &ReproduceArgs) -> Result<(Vec<Planned>, Vec<String>)> {
    if !a.models.is_dir() {
        anyhow::bail!("--models {} is not a folder", a.models.display());
    }
    let mut methods = vec![PolicyArgs {
        policy: "orca".into(),
        model: None,
        safety_space: a.orca_safety_space,
        ..PolicyArgs::default()
    }];
    // The reference row "what any policy could achieve here": only for an invisible robot,
    // whose crowd has a fixed future.
    if a.visible {
        eprintln!(
            "note: no `{ORACLE}` row with --visible (humans that react have no fixed future)"
        );
    } else {
        methods.push(PolicyArgs {
            policy: ORACLE.into(),
            ..PolicyArgs::default()
        });
    }
    let mut skipped = Vec::new();
    let mut sized = Vec::new();
    let learned = |name: &str, path: PathBuf| PolicyArgs {
        policy: name.into(),
        model: Some(path),
        safety_space: a.orca_safety_space,
        ..PolicyArgs::default()
    };
    for name in LEARNED {
        let path = a.models.join(format!("{name}.safetensors"));
        if path.is_file() {
            methods.push(learned(name, path));
        } else {
            skipped.push(name.to_string());
        }
        for n in other_crowd_sizes() {
            let path = a.models.join(format!("{name}_{n}h.safetensors"));
            if path.is_file() {
                sized.push((learned(name, path), Some(n)));
            }
        }
    }
    let mut methods: Vec<Planned> = methods.into_iter().map(|m| (m, None)).collect();
    methods.extend(sized);
    if a.forecast {
        let learned: Vec<_> = methods
            .iter()
            .filter(|(m, _)| m.model.is_some())
            .cloned()
            .collect();
        methods.extend(learned.into_iter().map(|(m, n)| {
            (
                PolicyArgs {
                    forecast: true,
                    ..m
                },
                n,
            )
        }));
    }
    if let Some(file) = &a.nav_params {
        let deployed: Vec<_> = methods
            .iter()
            .filter(|(m, _)| m.policy == PROPOSED || m.policy == ORACLE)
            .cloned()
            .collect();
        methods.extend(deployed.into_iter().map(|(m, n)| {
            (
                PolicyArgs {
                    nav_params: Some(file.clone()),
                    ..m
                },
                n,
            )
        }));
    }
    warn_skipped(&skipped, &a.models);
    Ok((methods, skipped))
}

/// Says loudly which methods were skipped (at the start and again at the end).
fn warn_skipped(skipped: &[String], models: &Path) {
    for name in skipped {
        eprintln!(
            "WARNING: no {} — `{name}` is SKIPPED in every table and plot",
            models.join(format!("{name}.safetensors")).display()
        );
    }
}

/// Evaluates `p` on `spec` as row `name` (or reuses its report under `--resume`) and
/// writes it to `<out>/<name>_<scenario>_<n>h.json`.
fn report_for(
    a: &ReproduceArgs,
    spec: &EvalSpec,
    p: &PreparedPolicy,
    name: &str,
) -> Result<EvalReport> {
    let path = &a
        .out
        .join(format!("{name}_{}_{}h.json", spec.scenario, spec.n_humans));
    if a.resume && path.is_file() {
        match read_report(path) {
            Ok(r) if matches(&r, spec, name) => {
                eprintln!("reusing {}", path.display());
                return Ok(r);
            }
            Ok(_) => eprintln!("{} holds other cases; evaluating again", path.display()),
            Err(e) => eprintln!("{e}; evaluating again"),
        }
    }
    let factory = || p.build().map_err(|e| EvalError::Policy(format!("{e:#}")));
    let report = evaluate(spec, name, &factory, a.threads, !a.quiet).with_context(|| {
        format!(
            "evaluating {name} on {} crossing with {} humans",
            spec.scenario, spec.n_humans
        )
    })?;
    report
        .write_json(path)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(report)
}

/// Whether `r` is the report of `name` on exactly the cases of `spec`.
fn matches(r: &EvalReport, spec: &EvalSpec, name: &str) -> bool {
    let seeds: Vec<u64> = (spec.first_case..spec.first_case + spec.cases)
        .map(|i| case_seed(spec.phase, i))
        .collect();
    r.policy == name
        && r.scenario == spec.scenario
        && r.n_humans == spec.n_humans
        && r.preset == spec.sim.preset
        && r.phase == spec.phase
        && r.seeds == seeds
}

/// Tables 3, 4 and 5 as Markdown.
fn tables(a: &ReproduceArgs, reports: &[EvalReport], skipped: &[String]) -> Result<String> {
    let mut s = format!(
        "# CAM-RL evaluation matrix\n\n{} test cases per row (seeds 1000 + i), preset `{}`, models from `{}`.\n",
        a.cases,
        a.preset,
        a.models.display()
    );
    if !skipped.is_empty() {
        s.push_str(&format!(
            "\n**Skipped (no model file): {}.**\n",
            skipped.join(", ")
        ));
    }
    let pick = |table: u8| -> Vec<&EvalReport> {
        let worlds: Vec<_> = WORLDS.iter().filter(|w| w.0 == table).collect();
        worlds
            .iter()
            .flat_map(|&&(_, kind, humans)| {
                reports
                    .iter()
                    .filter(move |r| r.scenario == kind && r.n_humans == humans)
            })
            .collect()
    };
    s.push_str(&format!(
        "\n## Table 3 — trained on circle crossing with 10 humans, tested on circle and square crossing with 10 \
         humans\n\n{}",
        metrics_table(&pick(3))
    ));
    s.push_str(&format!(
        "\n## Table 4 — circle and square crossing with 5 humans\n\n{}",
        metrics_table(&pick(4))
    ));
    s.push_str("\n## Table 5 — Wilcoxon signed-rank test, CAM-RL vs each baseline, circle crossing, 10 humans\n\n");
    let circle10: Vec<&EvalReport> = reports
        .iter()
        .filter(|r| r.scenario == ScenarioKind::Circle && r.n_humans == 10)
        .collect();
    match circle10.iter().find(|r| r.policy == PROPOSED) {
        None => s.push_str(&format!(
            "**Skipped: no `{PROPOSED}` model, nothing to compare against.**\n"
        )),
        Some(first) => {
            let mut table = ComparisonTable::default();
            // Like with like: the deployable rows here (the forecast rows get their own test).
            for other in circle10.iter().filter(|r| {
                r.policy != PROPOSED
                    && !r.policy.starts_with(ORACLE)
                    && !r.policy.ends_with("_forecast")
                    && !r.policy.ends_with(VISIBLE)
            }) {
                table
                    .comparisons
                    .push(compare_reports(first, other, &WilcoxonOptions::paper())?);
            }
            s.push_str(&table.hypothesis_note());
            s.push('\n');
            s.push_str(&table.to_markdown());
            s.push('\n');
            s.push_str(&table.details_markdown());
        }
    }
    let forecast_first = format!("{PROPOSED}_forecast");
    if let Some(first) = circle10.iter().find(|r| r.policy == forecast_first) {
        s.push_str(
            "\n### Table 5 with the simulator's forecast (CrowdNav's `query_env` test protocol)\n\n",
        );
        let mut table = ComparisonTable::default();
        for other in circle10
            .iter()
            .filter(|r| r.policy.ends_with("_forecast") && r.policy != forecast_first)
        {
            table
                .comparisons
                .push(compare_reports(first, other, &WilcoxonOptions::paper())?);
        }
        s.push_str(&table.to_markdown());
        s.push('\n');
    }
    let visible_first = format!("{PROPOSED}{VISIBLE}");
    if let Some(first) = circle10.iter().find(|r| r.policy == visible_first) {
        s.push_str("\n### Table 5 with humans that react to the robot (`_visible` rows)\n\n");
        let mut table = ComparisonTable::default();
        for other in circle10.iter().filter(|r| {
            r.policy.ends_with(VISIBLE) && r.policy != visible_first && !r.policy.contains(DEPLOYED)
        }) {
            table
                .comparisons
                .push(compare_reports(first, other, &WilcoxonOptions::paper())?);
        }
        s.push_str(&table.to_markdown());
        s.push('\n');
    }
    Ok(s)
}

/// Runs test case `a.case` of circle crossing with 10 humans with every method and plots it.
fn fig5(a: &ReproduceArgs, sim: &SimConfig, methods: &[Method]) -> Result<Vec<(String, PathBuf)>> {
    let seed = case_seed(Phase::Test, a.case);
    let mut out = Vec::new();
    for m in methods.iter().filter(|m| m.runs_in(10)) {
        let name = m.name.clone();
        let mut world = scenario::generate(ScenarioKind::Circle, sim, 10, seed);
        let mut policy = m.policy.build()?;
        let (rec, traj) = run_episode(&mut world, sim, policy.as_mut(), a.case, seed, true)
            .with_context(|| format!("{name} on case {}", a.case))?;
        let traj = traj.context("run_episode returned no trajectory although asked for one")?;
        let title = format!(
            "{name} — circle crossing, 10 humans, case {} (seed {seed}): {} in {:.2} s",
            a.case, rec.outcome, rec.time
        );
        let path = a.out.join(format!("fig5_{name}.png"));
        plot_trajectory(&traj, &title, &path, 4)?;
        println!(
            "Fig. 5 {name}: {} after {:.2} s -> {}",
            rec.outcome,
            rec.time,
            path.display()
        );
        out.push((name, path));
    }
    Ok(out)
}
