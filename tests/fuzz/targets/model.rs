//! Model target: a model file loaded as every entry point loads it (`PolicyModel::load`:
//! safetensors structure, `camrl` metadata, the architecture rebuilt, every tensor checked
//! for name, dtype, shape and finiteness), and — when it loads — one decision of its
//! lookahead policy on a small crowd. Properties: no panic (in Rust or as a libtorch
//! exception surfacing as one); every rejection names the file; an accepted model decides a
//! finite velocity or reports a policy error.

use camrl::geometry::Vec2;
use camrl::policy::PolicyModel;
use camrl::sim::{AgentState, ObservableState, Observation, RobotPolicy};

use super::params::scratch;
use crate::fuzz::runner::{Target, Verdict};

/// safetensors/JSON header syntax and the values that break it.
const DICTIONARY: &[&[u8]] = &[
    b"\"dtype\":\"F16\"",
    b"\"dtype\":\"I64\"",
    b"\"dtype\":\"BOOL\"",
    b"\"shape\":[",
    b"\"shape\":[]",
    b"\"data_offsets\":[0,",
    b"\"__metadata__\"",
    b"\"architecture\":\"sarl\"",
    b"\"architecture\":\"cam_rl\"",
    b"\"architecture\":\"lstm_rl\"",
    b"\"architecture\":\"cadrl\"",
    b"\"format_version\":99",
    b"1024",
    b"1025",
    b"-1",
    b"99999999999999999999",
    b"[1024,1024,1024,1024]",
    b"null",
    b"\\u0000",
    &[0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x7f],
    &[0x08, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00],
];

pub const TARGETS: &[Target] = &[Target {
    name: "model_file",
    dictionary: DICTIONARY,
    run: model_file,
    clear: clear_model,
}];

/// Model errors name the file.
fn clear_model(msg: &str) -> bool {
    msg.contains("fuzz.safetensors")
}

fn model_file(bytes: &[u8]) -> Verdict {
    let file = scratch("fuzz.safetensors");
    std::fs::write(&file, bytes).unwrap_or_else(|e| panic!("cannot write fuzz input: {e}"));
    let model = match PolicyModel::load(&file) {
        Ok(m) => m,
        Err(e) => return Verdict::Rejected(e.to_string()),
    };
    let mut policy = match model.policy() {
        Ok(p) => p,
        Err(e) => return Verdict::Rejected(e.to_string()),
    };
    let robot = AgentState {
        position: Vec2::new(0.0, -4.0),
        velocity: Vec2::zeros(),
        radius: 0.3,
        goal: Vec2::new(0.0, 4.0),
        v_pref: 1.0,
        heading: 0.0,
    };
    let humans = [
        ObservableState {
            position: Vec2::new(0.5, 0.0),
            velocity: Vec2::new(0.0, -1.0),
            radius: 0.3,
        },
        ObservableState {
            position: Vec2::new(-2.0, 1.0),
            velocity: Vec2::new(0.5, 0.0),
            radius: 0.3,
        },
    ];
    let obs = Observation {
        robot: &robot,
        humans: &humans,
        time: 0.0,
        time_step: 0.25,
        next_humans: None,
        human_ids: None,
    };
    match policy.act(&obs) {
        Ok(v) => {
            assert!(
                v.x.is_finite() && v.y.is_finite(),
                "non-finite action {v:?}"
            );
            Verdict::Accepted
        }
        // A policy error stops the robot (NavError::PolicyFailed); it need not name the file.
        Err(e) => Verdict::Rejected(format!("fuzz.safetensors: policy failed: {e}")),
    }
}
