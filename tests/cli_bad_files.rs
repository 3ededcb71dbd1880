//! Missing, corrupt, truncated and wrong model and bag files at the command line (`camrl
//! eval`, `camrl sim`, `camrl replay`, `camrl_nav -p model_path:=…`): each exits non-zero
//! (status 2) within a bounded time, names the file, and never panics. The damaged files
//! are the fuzz corpus's `bad_*` and `regression_*` seeds (`tests/data/fuzz/`).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// How long one command may take (a model or a bag of this corpus loads in milliseconds).
const LIMIT: Duration = Duration::from_secs(60);

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn seed(target: &str, name: &str) -> PathBuf {
    let p = root().join("tests/data/fuzz").join(target).join(name);
    assert!(p.is_file(), "missing fuzz seed {}", p.display());
    p
}

/// Runs `exe args` (≤ [`LIMIT`], killed and failed beyond) and returns status and stderr.
fn run(exe: &str, args: &[&str]) -> (Option<i32>, String) {
    let child = Command::new(exe)
        .args(args)
        .current_dir(root())
        .env("RUST_LOG", "warn")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run {exe}: {e}"));
    let pid = child.id();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(LIMIT) {
        Ok(Ok(out)) => (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        ),
        Ok(Err(e)) => panic!("waiting for {exe}: {e}"),
        Err(_) => {
            let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
            panic!("{exe} {args:?} still running after {LIMIT:?} (killed)");
        }
    }
}

/// Status 2, the file named, no panic.
fn assert_clean_failure(what: &str, (code, err): (Option<i32>, String), file: &str) {
    assert_eq!(code, Some(2), "{what}: status {code:?}, stderr:\n{err}");
    assert!(!err.contains("panicked"), "{what} panicked:\n{err}");
    assert!(
        err.contains(file),
        "{what}: the error does not name {file}:\n{err}"
    );
}

/// The model seeds every learned entry point must refuse.
const BAD_MODELS: &[&str] = &[
    "bad_wrong_architecture.safetensors",
    "bad_wrong_shape.safetensors",
    "bad_f16_dtype.safetensors",
    "bad_nan_weight.safetensors",
    "bad_no_metadata.safetensors",
    "bad_truncated.safetensors",
    "bad_garbage.safetensors",
    "bad_empty.safetensors",
    "regression_160_layers_of_1024.safetensors",
];

#[test]
fn eval_sim_and_camrl_nav_refuse_every_bad_model_file_with_status_2() {
    let camrl = env!("CARGO_BIN_EXE_camrl");
    let nav = env!("CARGO_BIN_EXE_camrl_nav");
    let missing = "/nonexistent/model.safetensors";
    let mut models: Vec<String> = BAD_MODELS
        .iter()
        .map(|m| seed("model_file", m).display().to_string())
        .collect();
    models.push(missing.into());
    for m in &models {
        let name = Path::new(m)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let eval = run(
            camrl,
            &[
                "eval",
                "--policy",
                "cam_rl",
                "--model",
                m,
                "--cases",
                "1",
                "--json",
                "/dev/null",
            ],
        );
        assert_clean_failure(&format!("camrl eval {name}"), eval, &name);
        let sim = run(
            camrl,
            &["sim", "--policy", "sarl", "--model", m, "--case", "0"],
        );
        assert_clean_failure(&format!("camrl sim {name}"), sim, &name);
        let node = run(nav, &["--ros-args", "-p", &format!("model_path:={m}")]);
        assert_clean_failure(&format!("camrl_nav {name}"), node, &name);
    }
}

/// Regression (found while writing the model fuzz target): the network of a file's metadata
/// is built before its tensors are read, so 160 layers of 1024 cost 0.8 GB before the file
/// was refused (10 000 layers: an out-of-memory kill). Now the layer count is refused first.
#[test]
fn a_model_declaring_too_many_layers_is_refused_by_its_metadata() {
    let m = seed("model_file", "regression_160_layers_of_1024.safetensors");
    let (code, err) = run(
        env!("CARGO_BIN_EXE_camrl"),
        &[
            "eval",
            "--policy",
            "cadrl",
            "--model",
            m.to_str().unwrap(),
            "--cases",
            "1",
        ],
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("value_hidden") && err.contains("160 layers") && err.contains("at most 16"),
        "{err}"
    );
}

#[test]
fn replay_refuses_missing_corrupt_and_truncated_bags_with_status_2() {
    let camrl = env!("CARGO_BIN_EXE_camrl");
    let cases = [
        ("/nonexistent/bag".to_string(), "nonexistent/bag"),
        (
            seed("bag_mcap", "bad_empty.mcap").display().to_string(),
            "bad_empty.mcap",
        ),
        (
            seed("bag_mcap", "bad_not_mcap.mcap").display().to_string(),
            "bad_not_mcap.mcap",
        ),
        (
            seed("bag_mcap", "bad_garbage_after_magic.mcap")
                .display()
                .to_string(),
            "bad_garbage_after_magic.mcap",
        ),
        (
            seed("bag_mcap", "edge_truncated_half.mcap")
                .display()
                .to_string(),
            "edge_truncated_half.mcap",
        ),
    ];
    for (bag, name) in &cases {
        let out = run(camrl, &["replay", bag, "--policy", "orca"]);
        assert_clean_failure(&format!("camrl replay {name}"), out, name);
    }
    // A truncated bag reads as far as it goes with --allow-truncated.
    let truncated = seed("bag_mcap", "edge_truncated_half.mcap");
    let (code, err) = run(
        camrl,
        &[
            "replay",
            truncated.to_str().unwrap(),
            "--policy",
            "orca",
            "--allow-truncated",
        ],
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(code == Some(0) || code == Some(2), "status {code:?}: {err}");
}

/// Regression (found while writing the bag fuzz target): one `cmd_vel` logged at 2^63 ns
/// made `replay` tick every 0.25 s up to it — 3.7·10¹⁰ ticks, unbounded time and memory.
/// Now it is refused naming the span; a bag logged entirely at u64::MAX ns replays one tick.
#[test]
fn replay_refuses_a_corrupt_log_time_span_instead_of_ticking_for_ever() {
    let camrl = env!("CARGO_BIN_EXE_camrl");
    let far = seed("bag_mcap", "regression_cmd_vel_at_2e63_ns.mcap");
    let out = run(
        camrl,
        &["replay", far.to_str().unwrap(), "--policy", "orca"],
    );
    assert!(out.1.contains("corrupt log time"), "{}", out.1);
    assert_clean_failure(
        "camrl replay (2^63 ns)",
        out,
        "regression_cmd_vel_at_2e63_ns.mcap",
    );
    let max = seed("bag_mcap", "regression_all_at_u64_max_ns.mcap");
    let (code, err) = run(
        camrl,
        &["replay", max.to_str().unwrap(), "--policy", "orca"],
    );
    assert_eq!(code, Some(0), "{err}");
}
