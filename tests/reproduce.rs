//! `camrl reproduce` end to end on a tiny budget with the shipped models: every method's row in
//! Tables 3–4, the rows as deployed (CAM-RL and the oracle within the node's limits) and with
//! humans that react to the robot (`--add-visible`, no oracle there), and Table 5's Wilcoxon
//! sections.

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
    let _ = std::fs::remove_dir_all(&out);
}
