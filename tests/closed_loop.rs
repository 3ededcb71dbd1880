//! The closed loop over DDS with separate processes: `camrl_crowd_sim` (lockstep) and
//! `camrl_nav` (`tick_on_input`) on a loopback domain of their own reproduce the in-process
//! evaluation (`camrl::eval::evaluate`) of the same pipeline case by case — outcome and
//! time, and in fact the whole episode record bit for bit.
//!
//! The in-process reference is [`LockstepNavPolicy`]: `camrl_nav`'s own navigator, policy
//! and message conversions without DDS, so it applies exactly the node's limits (the shipped
//! defaults: speed 1 m/s, acceleration 2 m/s²), which change the raw policy's commands
//! (docs/closed_loop.md says why the reference goes through the navigator rather than
//! loosening the limits). Cases run in order on one worker, as the node sees them.
//!
//! Two policies: ORCA (no model needed) and the learned CAM-RL lookahead — the shipped
//! `models/cam_rl.safetensors` when the checkout has it (what users run), else a
//! default-initialised CAM-RL network saved to a temporary model file (the learned path —
//! model file, tch, lookahead — is still exercised over DDS; its episodes mostly time out,
//! which is fine for an equality test).
//!
//! Run inside a loopback-only network namespace (DESIGN §8); every participant binds to
//! 127.0.0.1 anyway (`ROS_LOCALHOST_ONLY=1` is set for the children too).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use camrl::eval::{evaluate, read_report, EvalError, EvalReport};
use camrl::nodes::crowd_sim::{eval_spec, CrowdSimConfig, LockstepNavPolicy, SIM_PARAMS};
use camrl::nodes::nav::{build_policy, NavNodeConfig};
use camrl::policy::nets::{NetConfig, NetKind};
use camrl::policy::{ModelMetadata, ValueModel};
use camrl::ros::{ParamSet, ParamSource, ParamValue};
use camrl::sim::{Preset, ScenarioKind};

/// Cases compared per policy (the first of the test set).
const CASES: usize = 20;
/// Humans per case (paper preset, circle crossing).
const HUMANS: usize = 5;
/// Wall-clock limit of one closed-loop run.
const RUN_LIMIT: Duration = Duration::from_secs(300);

/// Kills a child process however the test ends.
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The `camrl_crowd_sim` parameters of these tests, as `-p` arguments.
fn sim_args(results: &Path) -> Vec<String> {
    [
        "scenario:=circle".to_string(),
        "preset:=paper".to_string(),
        format!("humans:={HUMANS}"),
        format!("episodes:={CASES}"),
        "first_case:=0".to_string(),
        "lockstep:=true".to_string(),
        "step_timeout:=30.0".to_string(),
        "startup_timeout:=30.0".to_string(),
        "report_policy:=camrl_nav".to_string(),
        format!("results_json:={}", results.display()),
    ]
    .into_iter()
    .flat_map(|p| ["-p".to_string(), p])
    .collect()
}

/// The `camrl_nav` overrides of these tests (lockstep; the goal never goes stale by the wall
/// clock, so a slow machine cannot make the node stop where the reference does not).
fn nav_overrides(policy: &NavPolicy) -> Vec<(&'static str, ParamValue)> {
    let s = |v: &str| ParamValue::String(v.to_string());
    let mut o = vec![
        ("tick_on_input", ParamValue::Bool(true)),
        ("use_sim_time", ParamValue::Bool(true)),
        ("goal_timeout", ParamValue::Double(f64::INFINITY)),
        ("publish_markers", ParamValue::Bool(false)),
    ];
    match policy {
        NavPolicy::Orca => o.push(("policy", s("orca"))),
        NavPolicy::Learned(path) => {
            o.push(("policy", s("learned")));
            o.push(("model_path", s(&path.display().to_string())));
        }
    }
    o
}

enum NavPolicy {
    Orca,
    Learned(PathBuf),
}

fn yaml(v: &ParamValue) -> String {
    match v {
        ParamValue::Bool(b) => b.to_string(),
        ParamValue::Double(d) if d.is_infinite() => ".inf".into(),
        ParamValue::Double(d) => format!("{d:?}"),
        ParamValue::Int(i) => i.to_string(),
        ParamValue::String(s) => s.clone(),
        ParamValue::StringArray(a) => format!("[{}]", a.join(", ")),
    }
}

fn tail(path: &Path) -> String {
    let mut text = String::new();
    let _ = std::fs::File::open(path).and_then(|mut f| f.read_to_string(&mut text));
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(30)..].join("\n")
}

/// Runs the two binaries on `domain` and returns the simulator's report.
fn closed_loop(domain: u16, policy: &NavPolicy, dir: &Path) -> EvalReport {
    let results = dir.join("closed_loop.json");
    let (nav_log, sim_log) = (dir.join("camrl_nav.log"), dir.join("camrl_crowd_sim.log"));
    let log = |p: &Path| std::fs::File::create(p).expect("log file");
    let env = |c: &mut Command| {
        c.env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_LOCALHOST_ONLY", "1")
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env("RUST_LOG", "info,rustdds=warn,ros2_client=warn")
            .stdin(Stdio::null());
    };
    let mut nav = Command::new(env!("CARGO_BIN_EXE_camrl_nav"));
    nav.arg("--ros-args");
    for (name, value) in nav_overrides(policy) {
        nav.args(["-p", &format!("{name}:={}", yaml(&value))]);
    }
    env(&mut nav);
    let _nav = Proc(
        nav.stdout(log(&nav_log))
            .stderr(log(&nav_log))
            .spawn()
            .expect("start camrl_nav"),
    );
    let mut sim = Command::new(env!("CARGO_BIN_EXE_camrl_crowd_sim"));
    sim.arg("--ros-args").args(sim_args(&results));
    env(&mut sim);
    let mut sim = Proc(
        sim.stdout(log(&sim_log))
            .stderr(log(&sim_log))
            .spawn()
            .expect("start camrl_crowd_sim"),
    );
    let start = Instant::now();
    let status = loop {
        if let Some(status) = sim.0.try_wait().expect("wait") {
            break status;
        }
        assert!(
            start.elapsed() < RUN_LIMIT,
            "closed loop still running after {RUN_LIMIT:?}\n--- camrl_crowd_sim ---\n{}\n--- camrl_nav ---\n{}",
            tail(&sim_log),
            tail(&nav_log)
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(
        status.success(),
        "camrl_crowd_sim exited with {status}\n--- camrl_crowd_sim ---\n{}\n--- camrl_nav ---\n{}",
        tail(&sim_log),
        tail(&nav_log)
    );
    eprintln!(
        "closed loop on domain {domain}: {CASES} cases in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    // NOTE: `read_report`, not `EvalReport::read_json`: the JSON holds `episodes` twice (the
    // metrics count and the records), which plain serde refuses.
    read_report(&results).expect("report")
}

/// The same cases in process, through `camrl_nav`'s pipeline ([`LockstepNavPolicy`]).
fn reference(policy: &NavPolicy, results: &Path) -> EvalReport {
    let mut params = ParamSet::new(SIM_PARAMS).expect("sim params");
    let mut args = sim_args(results).into_iter();
    while let (Some(_), Some(arg)) = (args.next(), args.next()) {
        let (name, value) = arg.split_once(":=").expect("name:=value");
        let value = ParamValue::parse_yaml(value).expect("value");
        params
            .set(name, value, ParamSource::CommandLine)
            .expect("sim param");
    }
    let sim = CrowdSimConfig::from_params(&params).expect("sim config");
    let nav = NavNodeConfig::from_overrides(&nav_overrides(policy)).expect("nav config");
    // As camrl_nav does (tch's intra-op threads could change float summation order).
    tch::set_num_threads(1);
    let factory = || {
        let p =
            build_policy(&nav.policy, &nav.nav).map_err(|e| EvalError::Policy(e.to_string()))?;
        let r = LockstepNavPolicy::new(nav.nav.clone(), p, &sim.odom_frame, &sim.base_frame)
            .map_err(|e| EvalError::Policy(e.to_string()))?;
        Ok(Box::new(r) as Box<dyn camrl::sim::RobotPolicy>)
    };
    let start = Instant::now();
    // One worker: the navigator carries state from case to case, as the node's does.
    let report = evaluate(&eval_spec(&sim), &sim.report_policy, &factory, 1, false)
        .expect("reference evaluation");
    eprintln!(
        "in-process reference: {CASES} cases in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    // Through the same JSON writer and reader as the node's report: serde_json's default
    // float parser is not always correctly rounded (1 ulp), so only equal texts compare
    // equal after parsing — which is what the bit-exact comparison wants.
    report.write_json(results).expect("write reference");
    read_report(results).expect("read reference")
}

fn assert_case_by_case(over_dds: &EvalReport, in_process: &EvalReport) {
    assert_eq!(over_dds.episodes.len(), CASES);
    assert_eq!(over_dds.seeds, in_process.seeds);
    for (a, b) in over_dds.episodes.iter().zip(&in_process.episodes) {
        assert_eq!(
            (a.case, a.seed, a.outcome, a.time, a.steps),
            (b.case, b.seed, b.outcome, b.time, b.steps),
            "case {}: DDS vs in-process",
            a.case
        );
        // Lockstep is bit-exact: the same floats go through the same code (both reports
        // went through the same JSON text format).
        assert_eq!(a, b, "case {}: full records differ", a.case);
    }
    assert_eq!(over_dds.metrics, in_process.metrics);
    let counts = |r: &EvalReport| {
        let n = |o| r.episodes.iter().filter(|e| e.outcome == o).count();
        use camrl::sim::Outcome::*;
        (n(Success), n(Collision), n(Timeout))
    };
    eprintln!(
        "success/collision/timeout: {:?} over DDS, {:?} in process",
        counts(over_dds),
        counts(in_process)
    );
}

#[test]
fn orca_over_dds_reproduces_the_in_process_evaluation_case_by_case() {
    let dir = tempfile::tempdir().expect("tmp");
    let policy = NavPolicy::Orca;
    let over_dds = closed_loop(52, &policy, dir.path());
    let in_process = reference(&policy, &dir.path().join("in_process.json"));
    assert_case_by_case(&over_dds, &in_process);
    // ORCA reaches most goals of the paper's 5-human circle: the loop really drives.
    assert!(
        over_dds.metrics.success_rate > 0.3,
        "{:?}",
        over_dds.metrics
    );
}

#[test]
fn learned_cam_rl_over_dds_reproduces_the_in_process_evaluation_case_by_case() {
    let dir = tempfile::tempdir().expect("tmp");
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/cam_rl.safetensors");
    let model = if shipped.is_file() {
        eprintln!("learned policy: {}", shipped.display());
        shipped
    } else {
        let cfg = NetConfig::default_for(NetKind::CamRl);
        let path = dir.path().join("cam_rl_default_init.safetensors");
        let meta = ModelMetadata::new(&cfg, Preset::Paper, ScenarioKind::Circle, HUMANS);
        ValueModel::new(&cfg, 7)
            .expect("model")
            .save(&path, &meta)
            .expect("save model");
        eprintln!("learned policy: no shipped model, default-initialised CAM-RL network");
        path
    };
    let policy = NavPolicy::Learned(model);
    let over_dds = closed_loop(53, &policy, dir.path());
    let in_process = reference(&policy, &dir.path().join("in_process.json"));
    assert_case_by_case(&over_dds, &in_process);
}
