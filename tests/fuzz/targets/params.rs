//! Parameter targets: a ROS parameter file (`--params-file`) read as both nodes read it
//! (`ParamSet::load` of `NAV_PARAMS` → `NavNodeConfig`, of `SIM_PARAMS` → `CrowdSimConfig`),
//! and an argv after `--ros-args` (`RosArgs::parse` → `NavNodeSetup::from_ros_args` and
//! `SimNodeSetup::from_ros_args`, which resolve names, read the parameter files and validate).
//! Properties: no panic; every rejection names the file, the parameter, the flag or the name
//! at fault.

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use camrl::nodes::crowd_sim::{CrowdSimConfig, SimNodeSetup, SIM_PARAMS};
use camrl::nodes::nav::{NavNodeConfig, NavNodeSetup, NAV_PARAMS};
use camrl::ros::{ParamSet, RosArgs};

use crate::fuzz::runner::{Target, Verdict};

/// YAML syntax and the values that stress a parameter table.
const YAML_DICTIONARY: &[&[u8]] = &[
    b"/**:\n  ros__parameters:\n",
    b"camrl_nav:\n  ros__parameters:\n",
    b"ros__parameters",
    b"    max_speed: ",
    b"    input_timeout: ",
    b"    max_humans: ",
    b"    policy: ",
    b".nan",
    b".inf",
    b"-.inf",
    b"1e400",
    b"-1",
    b"99999999999999999999",
    b"[1, 2, 3]",
    b"{a: {b: {c: 1}}}",
    b"&a [*a]",
    b"*a",
    b"!!binary aGVsbG8=",
    b"? [x]\n: 1\n",
    b"\"\\u0000\"",
    b"\n  ",
    b": ",
    b"- ",
    b"~",
    b"true",
];

/// `--ros-args` flags and values (tokens are separated by NUL in the input).
const ARGS_DICTIONARY: &[&[u8]] = &[
    b"\0--ros-args\0",
    b"\0-r\0",
    b"\0--remap\0",
    b"\0-p\0",
    b"\0--param\0",
    b"\0--params-file\0",
    b"\0--log-level\0",
    b"\0-e\0",
    b"\0--\0",
    b"__ns:=/robot1",
    b"__ns:=",
    b"__node:=",
    b"__node:=a/b",
    b"cmd_vel:=~/x",
    b"max_speed:=.nan",
    b"max_speed:=1e400",
    b"max_humans:=-5",
    b"input_timeout:=[1,2]",
    b":=",
    b"~/",
    b"//",
    b"{}",
];

pub const TARGETS: &[Target] = &[
    Target {
        name: "params_file",
        dictionary: YAML_DICTIONARY,
        run: params_file,
        clear: clear_params,
    },
    Target {
        name: "ros_args",
        dictionary: ARGS_DICTIONARY,
        run: ros_args,
        clear: clear_args,
    },
];

thread_local! {
    /// A scratch folder per fuzzing thread (removed when the thread ends).
    static SCRATCH: RefCell<Option<tempfile::TempDir>> = const { RefCell::new(None) };
}

/// `name` inside this thread's scratch folder.
pub fn scratch(name: &str) -> PathBuf {
    SCRATCH.with(|s| {
        let mut s = s.borrow_mut();
        let dir = s.get_or_insert_with(|| {
            tempfile::Builder::new()
                .prefix("camrl_fuzz")
                .tempdir()
                .unwrap_or_else(|e| panic!("no scratch folder for fuzzing: {e}"))
        });
        dir.path().join(name)
    })
}

fn write(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes)
        .unwrap_or_else(|e| panic!("cannot write fuzz input {}: {e}", path.display()));
}

/// Every parameter name of both tables.
fn param_names() -> impl Iterator<Item = &'static str> {
    NAV_PARAMS.iter().chain(SIM_PARAMS).map(|s| s.name)
}

fn clear_params(msg: &str) -> bool {
    msg.contains("fuzz.yaml") || param_names().any(|n| msg.contains(n))
}

fn params_file(bytes: &[u8]) -> Verdict {
    let file = scratch("fuzz.yaml");
    write(&file, bytes);
    let files = [file];
    let nav = ParamSet::load(NAV_PARAMS, "/camrl_nav", &files, &[])
        .map_err(|e| e.to_string())
        .and_then(|set| {
            NavNodeConfig::try_from(&set)
                .map(|_| ())
                .map_err(|e| e.to_string())
        });
    let sim = ParamSet::load(SIM_PARAMS, "/camrl_crowd_sim", &files, &[])
        .map_err(|e| e.to_string())
        .and_then(|set| {
            CrowdSimConfig::from_params(&set)
                .map(|_| ())
                .map_err(|e| e.to_string())
        });
    match (nav, sim) {
        (Ok(()), Ok(())) => Verdict::Accepted,
        (Err(e), _) | (_, Err(e)) => Verdict::Rejected(e),
    }
}

fn clear_args(msg: &str) -> bool {
    // A flag, a name, a parameter or a file is named; RosArgsError and NameError say which.
    !msg.is_empty()
        && (msg.contains('`')
            || msg.contains('"')
            || msg.contains("--")
            || msg.contains("name")
            || msg.contains("file")
            || param_names().any(|n| msg.contains(n)))
}

/// Parameter files the fuzzed argv may name: only files of this folder's corpus, so that a
/// mutated path cannot make the test read a device or a large file. Any other path is
/// replaced by a missing file of the scratch folder (the "cannot read" error path).
fn sandbox_path(arg: &str) -> String {
    let allowed =
        arg.starts_with("tests/data/fuzz/") && !arg.contains("..") && Path::new(arg).is_file();
    if allowed {
        arg.to_string()
    } else {
        scratch("missing.yaml").display().to_string()
    }
}

fn ros_args(bytes: &[u8]) -> Verdict {
    let text = String::from_utf8_lossy(bytes);
    let mut argv: Vec<String> = vec!["camrl_nav".into()];
    let mut after_params_file = false;
    for token in text.split('\0') {
        let token = if after_params_file {
            sandbox_path(token)
        } else {
            token.to_string()
        };
        after_params_file = token == "--params-file";
        argv.push(token);
    }
    let args = match RosArgs::parse(argv) {
        Ok(a) => a,
        Err(e) => return Verdict::Rejected(e.to_string()),
    };
    let nav = NavNodeSetup::from_ros_args(&args).map(|_| ());
    let sim = SimNodeSetup::from_ros_args(&args).map(|_| ());
    match (nav, sim) {
        (Ok(()), Ok(())) => Verdict::Accepted,
        (Err(e), _) => Verdict::Rejected(e.to_string()),
        (_, Err(e)) => Verdict::Rejected(e.to_string()),
    }
}
