//! `camrl reproduce` end to end on a tiny budget with the shipped models: every method's row in
//! Tables 3–4, the rows as deployed (CAM-RL and the oracle within the node's limits) and with
//! humans that react to the robot (`--add-visible`, no oracle there), Table 5's Wilcoxon
//! sections, and the 5-human model's rows (`cam_rl_5h`) in Table 4 alone.

use std::path::Path;
use std::process::Command;

#[test]
fn reproduce_writes_every_row_deployed_and_visible_included() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("camrl_reproduce_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let status = Command::new(env!("CARGO_BIN_EXE_camrl"))
        .current_dir(root)
        .env("RUST_LOG", "warn")
        .args([
            "reproduce",
            "--models",
            "models",
            "--cases",
            "2",
            "--threads",
            "2",
        ])
        .args([
            "--nav-params",
            "params/camrl_nav.yaml",
            "--add-visible",
            "--quiet",
        ])
        .arg("--out")
        .arg(&out)
        .status()
        .expect("running camrl reproduce");
    assert!(status.success(), "camrl reproduce failed: {status}");
    let tables = std::fs::read_to_string(out.join("tables.md")).expect("tables.md");
    let row = |name: &str| {
        tables
            .lines()
            .any(|l| l.starts_with(&format!("| {name} |")))
    };
    for name in ["orca", "oracle", "cadrl", "lstm_rl", "sarl", "cam_rl"] {
        assert!(row(name), "no `{name}` row in\n{tables}");
        if name != "oracle" {
            assert!(
                row(&format!("{name}_visible")),
                "no `{name}_visible` row in\n{tables}"
            );
        }
    }
    assert!(row("cam_rl_deployed") && row("oracle_deployed"), "{tables}");
    for name in [
        "oracle_visible",
        "cam_rl_deployed_visible",
        "oracle_deployed_visible",
    ] {
        assert!(!row(name), "unexpected `{name}` row:\n{tables}");
    }
    // Every world's table lists the plain rows, then as deployed, then visible.
    let order: Vec<&str> = tables
        .lines()
        .filter_map(|l| l.strip_prefix("| ")?.split(" |").next())
        .filter(|n| ["cam_rl", "cam_rl_deployed", "cam_rl_visible"].contains(n))
        .collect();
    assert!(
        order.starts_with(&["cam_rl", "cam_rl_deployed", "cam_rl_visible"]),
        "rows out of order: {order:?}"
    );
    assert!(
        tables.contains("humans that react to the robot"),
        "{tables}"
    );
    for world in ["circle_10h", "square_10h", "circle_5h", "square_5h"] {
        for name in [
            "cam_rl",
            "cam_rl_deployed",
            "oracle_deployed",
            "sarl_visible",
        ] {
            let f = out.join(format!("{name}_{world}.json"));
            assert!(f.is_file(), "missing {}", f.display());
        }
    }
    // The 5-human model (models/cam_rl_5h.safetensors): its rows in Table 4 only.
    let table3 = tables
        .split("## Table 4")
        .next()
        .expect("text before Table 4");
    let table4 = tables
        .split("## Table 4")
        .nth(1)
        .and_then(|t| t.split("## Table 5").next())
        .expect("Table 4");
    for name in ["cam_rl_5h", "cam_rl_5h_deployed", "cam_rl_5h_visible"] {
        let line = format!("| {name} |");
        assert!(
            table4.contains(&line),
            "no `{name}` row in Table 4:\n{tables}"
        );
        assert!(!table3.contains(&line), "`{name}` in Table 3:\n{tables}");
        for world in ["circle_5h", "square_5h"] {
            assert!(out.join(format!("{name}_{world}.json")).is_file());
        }
        for world in ["circle_10h", "square_10h"] {
            assert!(!out.join(format!("{name}_{world}.json")).exists());
        }
    }
    assert!(!out.join("fig5_cam_rl_5h.png").exists());
    let _ = std::fs::remove_dir_all(&out);
}
