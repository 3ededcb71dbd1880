//! `camrl bench` as a user runs it, on a tiny budget (structure, not speed: figures are
//! benchmarks, never timed tests): every figure stands next to a yardstick of the same run,
//! the "decision as shipped" row runs the shipped file's own lookahead mid-crossing (the
//! speeding-up paths included), and a missing file says so and drops only that row.

use serde_json::Value;

fn bench(model: &str, json: &std::path::Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_camrl"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "bench",
            "--seconds",
            "0.02",
            "--no-train",
            "--nets",
            "cam_rl",
            "--sim-humans",
            "1",
            "--decision-humans",
            "5",
            "--model",
            model,
            "--json",
        ])
        .arg(json)
        .output()
        .expect("camrl runs")
}

fn rows(json: &std::path::Path) -> Vec<Value> {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    assert!(v["machine"].is_object() && v["load"].is_object(), "{v}");
    v["rows"].as_array().unwrap().clone()
}

#[test]
fn bench_runs_the_shipped_decision_next_to_the_same_weights_without_the_horizon() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let out = bench("models/cam_rl.safetensors", &json);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows = rows(&json);
    let shipped: Vec<&Value> = rows
        .iter()
        .filter(|r| {
            r["name"]
                .as_str()
                .unwrap()
                .starts_with("decision as shipped")
        })
        .collect();
    assert_eq!(shipped.len(), 1, "{rows:?}");
    let r = shipped[0];
    let name = r["name"].as_str().unwrap();
    assert!(name.contains("models/cam_rl.safetensors"), "{name}");
    // the shipped file records the speeding-up check, and 2 s in Social Force humans still
    // gain speed: the row measures that path, not the first decision where all stand
    assert!(name.contains("speeding-up paths checked"), "{name}");
    assert_eq!(r["size"], "5 humans");
    let p50 = r["values"][0]["value"].as_f64().unwrap();
    let yard = r["yardstick"]["value"].as_f64().unwrap();
    assert!(p50 > 0.0 && yard > 0.0, "{r}");
    assert!(
        (r["ratio"].as_f64().unwrap() - p50 / yard).abs() < 1e-9,
        "{r}"
    );
    // every row of the table has its yardstick and ratio but the simulator's
    for r in &rows {
        if !r["name"].as_str().unwrap().starts_with("sim step") {
            assert!(r["yardstick"].is_object() && r["ratio"].is_number(), "{r}");
        }
    }
}

#[test]
fn bench_without_the_shipped_file_warns_and_drops_only_that_row() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let missing = dir.path().join("none.safetensors");
    let out = bench(missing.to_str().unwrap(), &json);
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no \"decision as shipped\" rows") && stderr.contains("none.safetensors"),
        "{stderr}"
    );
    let rows = rows(&json);
    assert!(rows.iter().all(|r| !r["name"]
        .as_str()
        .unwrap()
        .starts_with("decision as shipped")));
    assert!(rows
        .iter()
        .any(|r| r["name"].as_str().unwrap().starts_with("decision, CamRl")));
}
