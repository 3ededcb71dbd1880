//! `camrl load` end to end: a `camrl_nav` process (the shipped CAM-RL model, the shipped
//! parameter file) under the loads for a bounded 2 s each — humans at the nominal
//! 20 Hz × 10, at 1 kHz × 100 and at 30 Hz × 1 000 — over loopback DDS (domains 62–64: below
//! 102, so that none of their RTPS ports lies in Linux's ephemeral range, where another socket
//! of this busy test binary could hold it).
//! What must hold whatever the machine's speed: the node keeps deciding (at least half the
//! commands its period promises), every command is finite and within the limits, it accounts
//! for every input (taken ≤ sent since start, dropped ≤ received), its memory does not run
//! away, and SIGTERM under load still ends it with status 0 and a final zero. The figures (period
//! p50/p99, RSS) are `scripts/load.sh`'s, in docs/reliability.md — not asserted here.

use std::process::Command;

#[test]
fn camrl_nav_keeps_deciding_within_limits_under_1khz_and_1000_human_loads() {
    let dir = tempfile::tempdir().expect("tmp");
    let json = dir.path().join("load.json");
    let out = Command::new(env!("CARGO_BIN_EXE_camrl"))
        .args([
            "load",
            "--seconds",
            "2",
            "--domain",
            "62",
            "--nav-bin",
            env!("CARGO_BIN_EXE_camrl_nav"),
            "--json",
        ])
        .arg(&json)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .output()
        .expect("run camrl load");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("parse");
    let reports = doc["loads"].as_array().expect("loads").clone();
    let loads: Vec<(f64, u64)> = reports
        .iter()
        .map(|r| {
            (
                r["load"]["rate_hz"].as_f64().unwrap(),
                r["load"]["humans"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(loads, [(20.0, 10), (1000.0, 100), (30.0, 1000)], "{stdout}");
    for r in &reports {
        let what = format!("{}\n{stdout}", r["load"]);
        let n = |k: &str| r[k].as_u64().unwrap_or_else(|| panic!("{k}: {what}"));
        let f = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{k}: {what}"));
        // The generator itself may fall short of 1 kHz on a loaded machine; a tenth of it
        // is still ten times the nominal rate.
        assert!(
            n("humans_sent") as f64 >= 0.1 * f("seconds") * r["load"]["rate_hz"].as_f64().unwrap(),
            "generator: {what}"
        );
        assert!(
            f("commands") >= 0.5 * f("commands_expected"),
            "too few commands: {what}"
        );
        assert_eq!(r["commands_within_limits"], true, "{what}");
        assert!(n("received_messages") > 0, "{what}");
        // Exact over the node's life (the window figures are off by what is in flight at
        // either diagnostics report).
        assert!(n("received_total") <= n("inputs_sent_total"), "{what}");
        assert!(n("dropped_messages") <= n("received_messages"), "{what}");
        assert_eq!(n("rejected_messages"), 0, "{what}");
        assert!(n("rss_start_kib") > 0, "{what}");
        assert!(
            n("rss_peak_kib") < n("rss_start_kib") + 256 * 1024,
            "memory ran away: {what}"
        );
        assert_eq!(r["exit_status"], 0, "{what}");
        assert_eq!(r["final_zero"], true, "{what}");
    }
}
