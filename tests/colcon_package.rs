//! The colcon package, as a ROS 2 user builds it: `colcon build` of this repository
//! (package.xml, build type `ament_cargo`: colcon-ros-cargo + cargo-ament-build, both from
//! `.venv`, installed by `scripts/setup.sh`) into a temporary workspace, then the install tree
//! checked — the executables where `ros2 run camrl …` looks, `params/`, `launch/` and the
//! shipped models under `share/camrl/`, the ament index marker, colcon's setup scripts — and
//! the installed executables run from it the way the launch files start them, libtorch found
//! through the package's environment hook.
//!
//! The workspace's build directory is this test binary's own target directory (a symlink), so
//! the colcon build reuses what `cargo test` compiled instead of building everything again.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// The models `Cargo.toml`'s `[package.metadata.ros] install_to_share` ships.
const MODELS: [&str; 5] = [
    "cam_rl.safetensors",
    "cam_rl_5h.safetensors",
    "sarl.safetensors",
    "lstm_rl.safetensors",
    "cadrl.safetensors",
];
const LAUNCH_FILES: [&str; 3] = [
    "camrl_nav.launch.py",
    "camrl_nav.launch.xml",
    "camrl_sim.launch.py",
];

/// This test binary's target directory and profile (`target/release/deps/integration-…`).
fn target_dir_and_profile() -> (PathBuf, String) {
    let exe = std::env::current_exe().expect("current_exe");
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("the test binary lies in <target>/<profile>/deps");
    let profile = profile_dir
        .file_name()
        .unwrap()
        .to_string_lossy()
        .to_string();
    let target = profile_dir.parent().expect("target dir").to_path_buf();
    (target, profile)
}

fn venv_bin(name: &str) -> PathBuf {
    let p = Path::new(ROOT).join(".venv/bin").join(name);
    assert!(
        p.exists(),
        "{} is missing: the colcon tools are part of the test set-up — run scripts/setup.sh",
        p.display()
    );
    p
}

fn show(out: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Runs `colcon build` of the repository into `ws`; returns the package's install prefix.
fn colcon_build(ws: &Path) -> PathBuf {
    let (target, profile) = target_dir_and_profile();
    std::fs::create_dir_all(ws.join("build")).unwrap();
    std::os::unix::fs::symlink(&target, ws.join("build/camrl")).unwrap();
    let colcon = venv_bin("colcon");
    venv_bin("cargo-ament-build");
    let path = format!(
        "{}:{}",
        Path::new(ROOT).join(".venv/bin").display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut cmd = Command::new(colcon);
    cmd.current_dir(ws)
        .env("PATH", path)
        .env("COLCON_HOME", ws.join(".colcon"))
        .env_remove("COLCON_DEFAULTS_FILE")
        .env_remove("AMENT_PREFIX_PATH")
        .env_remove("COLCON_PREFIX_PATH")
        .args(["build", "--event-handlers", "console_direct-"])
        .arg("--paths")
        .arg(ROOT)
        .arg("--build-base")
        .arg(ws.join("build"))
        .arg("--install-base")
        .arg(ws.join("install"))
        // cargo-ament-build installs a binary only when its `required-features` are named
        // (it does not know the default ones): `ros` for the two nodes.
        .args(["--cargo-args", "--features", "ros"]);
    if profile == "release" {
        cmd.arg("--release");
    }
    let out = cmd.output().expect("run colcon");
    let log = std::fs::read_to_string(ws.join("log/latest_build/camrl/stdout_stderr.log"))
        .unwrap_or_default();
    assert!(
        out.status.success(),
        "colcon build failed: {}\n--- package log\n{log}",
        show(&out)
    );
    ws.join("install/camrl")
}

fn assert_file(p: &Path) {
    assert!(
        p.is_file(),
        "missing from the install tree: {}",
        p.display()
    );
}

#[test]
fn colcon_builds_the_package_and_installs_what_ros2_run_and_launch_need() {
    let ws = tempfile::tempdir().unwrap();
    let prefix = colcon_build(ws.path());
    let share = prefix.join("share/camrl");
    let lib = prefix.join("lib/camrl");

    // `ros2 run camrl <exe>` looks in lib/<package>/; ament finds the package by its marker.
    for exe in ["camrl_nav", "camrl_crowd_sim", "camrl"] {
        let p = lib.join(exe);
        assert_file(&p);
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&p).unwrap().permissions().mode();
        assert!(mode & 0o111 != 0, "{} is not executable", p.display());
    }
    assert_file(&prefix.join("share/ament_index/resource_index/packages/camrl"));
    assert_file(&share.join("package.xml"));
    let xml = std::fs::read_to_string(share.join("package.xml")).unwrap();
    assert!(
        xml.contains("<build_type>ament_cargo</build_type>"),
        "{xml}"
    );

    // params/ and launch/ as in the repository, the shipped models byte for byte.
    for f in ["camrl_nav.yaml", "camrl_crowd_sim.yaml", "camrl.rviz"] {
        let installed = std::fs::read(share.join("params").join(f)).unwrap();
        assert_eq!(
            installed,
            std::fs::read(Path::new(ROOT).join("params").join(f)).unwrap()
        );
    }
    for f in LAUNCH_FILES {
        assert_file(&share.join("launch").join(f));
    }
    for m in MODELS {
        let installed = std::fs::read(share.join(m)).unwrap();
        assert_eq!(
            installed,
            std::fs::read(Path::new(ROOT).join("models").join(m)).unwrap(),
            "{m}"
        );
    }

    // colcon's setup scripts put the package on AMENT_PREFIX_PATH (FindPackageShare's source).
    let script = format!(
        ". '{}' && printf '%s' \"$AMENT_PREFIX_PATH\"",
        ws.path().join("install/setup.sh").display()
    );
    let out = Command::new("sh")
        .arg("-c")
        .arg(&script)
        .env_remove("AMENT_PREFIX_PATH")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", show(&out));
    let ament = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        ament.split(':').any(|p| Path::new(p) == prefix),
        "AMENT_PREFIX_PATH after sourcing: {ament:?}, want {}",
        prefix.display()
    );

    // libtorch through the package's environment hook (colcon.pkg), not the build's rpath:
    // with CAMRL_LIBTORCH naming another path to it, that is where the loader finds it.
    let elsewhere = ws.path().join("libtorch");
    let venv_torch = Path::new(ROOT).join(".venv/torch").canonicalize().unwrap();
    std::os::unix::fs::symlink(&venv_torch, &elsewhere).unwrap();
    let script = format!(
        ". '{}' && printf '%s\\n' \"$LD_LIBRARY_PATH\" && ldd '{}' && '{}' --print-param-table",
        ws.path().join("install/setup.sh").display(),
        lib.join("camrl_nav").display(),
        lib.join("camrl_nav").display()
    );
    let out = Command::new("sh")
        .arg("-c")
        .arg(&script)
        .env("CAMRL_LIBTORCH", &elsewhere)
        .env_remove("LD_LIBRARY_PATH")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", show(&out));
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let want = elsewhere.join("lib");
    assert!(
        text.lines()
            .next()
            .unwrap_or("")
            .split(':')
            .any(|p| Path::new(p) == want),
        "LD_LIBRARY_PATH after sourcing lacks {}:\n{text}",
        want.display()
    );
    let torch_line = text
        .lines()
        .find(|l| l.contains("libtorch_cpu.so"))
        .unwrap_or_else(|| panic!("ldd shows no libtorch_cpu.so:\n{text}"));
    assert!(
        torch_line.contains(&want.display().to_string()),
        "libtorch not found through the hook: {torch_line}"
    );
    assert!(
        text.contains("max_speed"),
        "the installed node did not run:\n{text}"
    );

    // The launch files: valid Python / XML, and every installed file they name is installed.
    let python = venv_bin("python");
    for f in LAUNCH_FILES {
        let path = share.join("launch").join(f);
        let check = if f.ends_with(".py") {
            "import ast, sys; ast.parse(open(sys.argv[1]).read(), sys.argv[1])"
        } else {
            "import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])"
        };
        let out = Command::new(&python)
            .args(["-c", check])
            .arg(&path)
            .output()
            .unwrap();
        assert!(out.status.success(), "{f}: {}", show(&out));
        let text = std::fs::read_to_string(&path).unwrap();
        for exe in ["camrl_nav", "camrl_crowd_sim"] {
            if text.contains(&format!("\"{exe}\"")) {
                assert_file(&lib.join(exe));
            }
        }
        let mut named = 0;
        for word in text.split(|c: char| !(c.is_alphanumeric() || "._-".contains(c))) {
            let file = match word.rsplit_once('.') {
                Some((_, "yaml" | "rviz" | "safetensors")) => word,
                _ => continue,
            };
            let found = [share.join(file), share.join("params").join(file)]
                .iter()
                .any(|p| p.is_file());
            assert!(
                found || file.starts_with("my_"),
                "{f} names {file}, not installed"
            );
            named += 1;
        }
        assert!(named >= 2, "{f} names only {named} installed files");
    }

    // The node from the install tree, started as camrl_nav.launch.py starts it: the installed
    // parameter file, then launch_ros's own file of the launch arguments (`/**:`), libtorch
    // found by the installed binary itself.
    let overrides = ws.path().join("launch_params.yaml");
    let model = share.join("cam_rl.safetensors");
    std::fs::write(
        &overrides,
        format!(
            "/**:\n  ros__parameters:\n    model_path: {}\n    use_sim_time: true\n    autostart: false\n",
            model.display()
        ),
    )
    .unwrap();
    let out = Command::new(lib.join("camrl_nav"))
        .current_dir(ws.path())
        .arg("--print-params")
        .args([
            "--ros-args",
            "-r",
            "__node:=camrl_nav",
            "-r",
            "__ns:=/robot1",
        ])
        .arg("--params-file")
        .arg(share.join("params/camrl_nav.yaml"))
        .arg("--params-file")
        .arg(&overrides)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", show(&out));
    let printed = String::from_utf8_lossy(&out.stdout).to_string();
    for want in [
        format!("model_path: '{}'", model.display()),
        "use_sim_time: true".to_string(),
        "autostart: false".to_string(),
        "/robot1/camrl_nav".to_string(),
    ] {
        assert!(printed.contains(&want), "want {want:?} in\n{printed}");
    }
    // The installed CLI evaluates the installed model (the file loads, libtorch runs).
    let report = ws.path().join("eval.json");
    let out = Command::new(lib.join("camrl"))
        .current_dir(ws.path())
        .args([
            "eval",
            "--policy",
            "cam_rl",
            "--cases",
            "2",
            "--threads",
            "1",
            "--quiet",
        ])
        .arg("--model")
        .arg(&model)
        .arg("--json")
        .arg(&report)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", show(&out));
    let json = std::fs::read_to_string(&report).unwrap();
    assert!(json.contains("\"success_rate\""), "{json}");
}
