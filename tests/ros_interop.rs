//! `camrl_nav` against an independent DDS implementation: a Cyclone DDS peer in Python
//! (`scripts/cyclone_peer.py`, PyPI `cyclonedds` in `.venv`) publishes `/clock`, odometry,
//! tracked humans and a goal, and decodes `cmd_vel` (Twist, then TwistStamped), the markers
//! and the diagnostics of an in-process node with `use_sim_time`. The peer prints a JSON
//! verdict; the test checks it. Domains 50–51; ≤ 10 s each.
//!
//! The test command installs the peer (`scripts/setup.sh`); a missing venv or `cyclonedds`
//! is a failure with the reason, never a skip. Run inside a loopback-only network namespace;
//! the peer gets the loopback-only Cyclone config (DESIGN §8).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use camrl::nodes::nav::{NavNode, NavNodeSetup};
use camrl::ros::{DdsConfig, ParamValue};

fn python() -> std::path::PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = root.join(".venv/bin/python");
    assert!(
        python.exists(),
        "no {} — the interop test needs the project venv: run scripts/setup.sh",
        python.display()
    );
    let probe = Command::new(&python)
        .args(["-c", "import cyclonedds.domain"])
        .output()
        .expect("run the venv's python");
    assert!(
        probe.status.success(),
        "cyclonedds is not importable from {}: {} — run scripts/setup.sh",
        python.display(),
        String::from_utf8_lossy(&probe.stderr).trim()
    );
    python
}

fn cyclone_uri() -> String {
    std::env::var("CYCLONEDDS_URI").unwrap_or_else(|_| {
        let xml = Path::new(env!("CARGO_MANIFEST_DIR")).join("params/cyclone-loopback.xml");
        format!("file://{}", xml.display())
    })
}

async fn cyclone_peer_drives_camrl_nav(domain: u16, stamped: bool) {
    let python = python();
    let ctx = DdsConfig::loopback(domain).context().expect("context");
    let setup = NavNodeSetup::with_overrides(
        "/",
        "camrl_nav",
        &[
            ("policy", ParamValue::String("orca".into())),
            ("use_sim_time", ParamValue::Bool(true)),
            ("enable_stamped_cmd_vel", ParamValue::Bool(stamped)),
            ("control_period", ParamValue::Double(0.1)),
            ("diagnostics_period", ParamValue::Double(0.3)),
        ],
    )
    .expect("setup");
    let nav = NavNode::start(&ctx, setup).expect("start camrl_nav");

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/cyclone_peer.py");
    let mut cmd = Command::new(&python);
    cmd.arg(&script)
        .args(["--domain", &domain.to_string(), "--timeout", "8"])
        .env("CYCLONEDDS_URI", cyclone_uri())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if stamped {
        cmd.arg("--stamped");
    }
    let child = cmd.spawn().expect("start the Cyclone peer");
    let pid = child.id();
    let output = tokio::time::timeout(
        Duration::from_secs(10),
        tokio::task::spawn_blocking(move || child.wait_with_output()),
    )
    .await;
    let output = match output {
        Ok(joined) => joined.expect("join").expect("peer output"),
        Err(_) => {
            let _ = Command::new("kill")
                .args(["-KILL", &pid.to_string()])
                .status();
            panic!("the Cyclone peer did not finish within 10 s");
        }
    };
    nav.shutdown().await;
    drop(ctx);

    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    let verdict: serde_json::Value = stdout
        .lines()
        .last()
        .and_then(|l| serde_json::from_str(l).ok())
        .unwrap_or_else(|| panic!("no JSON verdict from the peer:\n{stdout}\n{stderr}"));
    assert_eq!(
        verdict["ok"],
        serde_json::Value::Bool(true),
        "Cyclone peer verdict: {verdict}\nstderr:\n{stderr}"
    );
    assert!(output.status.success());
    assert!(
        verdict["counts"]["nonzero"].as_u64().unwrap_or(0) >= 3,
        "{verdict}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cyclone_dds_peer_exchanges_twist_markers_and_diagnostics_with_camrl_nav() {
    cyclone_peer_drives_camrl_nav(50, false).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cyclone_dds_peer_decodes_twist_stamped_in_sim_time() {
    cyclone_peer_drives_camrl_nav(51, true).await;
}
