//! Scenarios for the pure navigation core (`camrl::nav`): the output rule under stale, invalid
//! and reached-goal conditions, the velocity limits (property test), frames, human selection
//! and prediction, and closed loops with the simulator.

use camrl::geometry::{vec2, Vec2};
use camrl::nav::{
    base_to_odom, odom_to_base, Command, GoalInput, HumanTrack, HumansInput, InputKind, NavConfig,
    NavError, NavTime, Navigator, OdomInput, TickAction, TickOutput,
};
use camrl::sim::{
    run_episode, scenario, ObservableState, Observation, OrcaParams, OrcaRobot, Outcome,
    PolicyError, Preset, RobotPolicy, ScenarioKind, SimConfig, Simulator, StepEvent, World,
};
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_2;
use std::sync::{Arc, Mutex};

/// The steady clock runs 1000 s ahead of the ROS clock in these tests, so mixing them up fails.
const STEADY_OFFSET: f64 = 1000.0;

fn at(t: f64) -> NavTime {
    NavTime {
        stamp: t,
        steady: t + STEADY_OFFSET,
    }
}

/// What the scripted policy returns and what it last saw.
#[derive(Default)]
struct Script {
    velocity: Vec2,
    attention: Option<Vec<f32>>,
    seen: Vec<ObservableState>,
}

/// A policy returning a scripted velocity (odom frame) and recording the humans it was shown.
struct ScriptedPolicy {
    script: Arc<Mutex<Script>>,
    attention: Option<Vec<f32>>,
}

impl RobotPolicy for ScriptedPolicy {
    fn name(&self) -> String {
        "scripted".into()
    }

    fn act(&mut self, obs: &Observation<'_>) -> Result<Vec2, PolicyError> {
        let mut s = self
            .script
            .lock()
            .map_err(|e| PolicyError::Backend(e.to_string()))?;
        s.seen = obs.humans.to_vec();
        self.attention = s.attention.clone();
        Ok(s.velocity)
    }

    fn attention(&self) -> Option<&[f32]> {
        self.attention.as_deref()
    }
}

fn scripted(config: NavConfig, velocity: Vec2) -> (Navigator, Arc<Mutex<Script>>) {
    let script = Arc::new(Mutex::new(Script {
        velocity,
        ..Script::default()
    }));
    let policy = ScriptedPolicy {
        script: Arc::clone(&script),
        attention: None,
    };
    (Navigator::new(config, Box::new(policy)).unwrap(), script)
}

fn odom(t: f64, x: f64, y: f64, yaw: f64) -> OdomInput {
    OdomInput {
        stamp: t,
        x,
        y,
        yaw,
        vx: 0.0,
        vy: 0.0,
        wz: 0.0,
    }
}

fn human(id: u64, x: f64, y: f64, t: f64) -> HumanTrack {
    HumanTrack::at(id, vec2(x, y), vec2(0.0, 0.0), t)
}

/// Feeds all three inputs stamped and received at `t`.
fn feed(nav: &mut Navigator, t: f64, o: OdomInput, humans: Vec<HumanTrack>, goal: (f64, f64)) {
    let rx = t + STEADY_OFFSET;
    nav.set_odom(o, rx).unwrap();
    nav.set_humans(HumansInput { stamp: t, humans }, rx)
        .unwrap();
    nav.set_goal(
        GoalInput {
            stamp: t,
            x: goal.0,
            y: goal.1,
        },
        rx,
    )
    .unwrap();
}

fn is_command(out: &TickOutput) -> bool {
    matches!(out.action, TickAction::Command(_))
}

fn is_zero_stop(out: &TickOutput) -> bool {
    matches!(out.action, TickAction::Stop(c) if c.vx == 0.0 && c.vy == 0.0 && c.wz == 0.0)
}

fn assert_finite(c: &Command) {
    assert!(
        c.vx.is_finite() && c.vy.is_finite() && c.wz.is_finite() && c.stamp.is_finite(),
        "{c:?}"
    );
}

/// The goal freshness check of streaming planners (opt-in): stale after 0.5 s, as odometry.
const STREAMED_GOAL: NavConfig = NavConfig {
    goal_timeout: 0.5,
    ..NavConfig::DEFAULT
};

#[test]
fn stale_inputs_give_one_zero_then_silence_and_resume_when_fresh() {
    for stale in [InputKind::Odom, InputKind::Humans, InputKind::Goal] {
        let (mut nav, _) = scripted(STREAMED_GOAL, vec2(1.0, 0.0));
        feed(&mut nav, 0.0, odom(0.0, 0.0, 0.0, 0.0), vec![], (10.0, 0.0));
        assert!(is_command(&nav.tick(at(0.25))), "{stale}");
        // Refresh everything but `stale` until it is older than 0.5 s.
        let mut outputs = Vec::new();
        for k in 1..=6 {
            let t = 0.25 * k as f64;
            let rx = t + STEADY_OFFSET;
            if stale != InputKind::Odom {
                nav.set_odom(odom(t, 0.0, 0.0, 0.0), rx).unwrap();
            }
            if stale != InputKind::Humans {
                nav.set_humans(
                    HumansInput {
                        stamp: t,
                        humans: vec![],
                    },
                    rx,
                )
                .unwrap();
            }
            if stale != InputKind::Goal {
                nav.set_goal(
                    GoalInput {
                        stamp: t,
                        x: 10.0,
                        y: 0.0,
                    },
                    rx,
                )
                .unwrap();
            }
            outputs.push(nav.tick(at(t)));
        }
        // Ages 0.25, 0.5 are fresh; 0.75 is the first stale period.
        assert!(
            is_command(&outputs[0]) && is_command(&outputs[1]),
            "{stale}"
        );
        assert!(is_zero_stop(&outputs[2]), "{stale}: {:?}", outputs[2]);
        assert!(
            matches!(outputs[2].reason, Some(NavError::StaleInput { input, .. }) if input == stale),
            "{stale}: {:?}",
            outputs[2].reason
        );
        for out in &outputs[3..] {
            assert_eq!(out.action, TickAction::Silent, "{stale}");
            assert!(out.command().is_none());
        }
        // Fresh again: a command at once, ramping from the measured velocity (zero).
        feed(&mut nav, 2.0, odom(2.0, 0.0, 0.0, 0.0), vec![], (10.0, 0.0));
        let out = nav.tick(at(2.0));
        let Some(c) = out.command() else {
            panic!("{stale}: no command after resume")
        };
        assert!(
            is_command(&out) && (c.vx - 0.5).abs() < 1e-12,
            "{stale}: {c:?}"
        );
    }
}

#[test]
fn a_goal_sent_once_drives_until_reached_by_default_and_a_new_goal_replaces_it() {
    let (mut nav, _) = scripted(NavConfig::default(), vec2(1.0, 0.0));
    // One goal at t = 0 (RViz's "2D Goal Pose"), then only odometry and humans for 60 s.
    feed(&mut nav, 0.0, odom(0.0, 0.0, 0.0, 0.0), vec![], (10.0, 0.0));
    for k in 1..=240 {
        let t = 0.25 * k as f64;
        nav.set_odom(odom(t, 0.0, 0.0, 0.0), t + STEADY_OFFSET)
            .unwrap();
        nav.set_humans(
            HumansInput {
                stamp: t,
                humans: vec![],
            },
            t + STEADY_OFFSET,
        )
        .unwrap();
        let out = nav.tick(at(t));
        assert!(is_command(&out), "t = {t}: {:?}", out.reason);
    }
    // Reached: one zero, then silence while the goal is kept.
    nav.set_odom(odom(60.25, 9.9, 0.0, 0.0), 60.25 + STEADY_OFFSET)
        .unwrap();
    nav.set_humans(
        HumansInput {
            stamp: 60.25,
            humans: vec![],
        },
        60.25 + STEADY_OFFSET,
    )
    .unwrap();
    let out = nav.tick(at(60.25));
    assert!(is_zero_stop(&out) && out.reason == Some(NavError::GoalReached));
    assert_eq!(nav.tick(at(60.3)).action, TickAction::Silent);
    // Replaced by a goal elsewhere: driving again, toward the new goal.
    nav.set_goal(
        GoalInput {
            stamp: 61.0,
            x: 0.0,
            y: 0.0,
        },
        61.0 + STEADY_OFFSET,
    )
    .unwrap();
    nav.set_odom(odom(61.0, 9.9, 0.0, 0.0), 61.0 + STEADY_OFFSET)
        .unwrap();
    nav.set_humans(
        HumansInput {
            stamp: 61.0,
            humans: vec![],
        },
        61.0 + STEADY_OFFSET,
    )
    .unwrap();
    assert!(is_command(&nav.tick(at(61.0))));

    // The same one-shot goal with the streaming check opted in: stale after 0.5 s.
    let (mut nav, _) = scripted(STREAMED_GOAL, vec2(1.0, 0.0));
    feed(&mut nav, 0.0, odom(0.0, 0.0, 0.0, 0.0), vec![], (10.0, 0.0));
    nav.set_odom(odom(0.75, 0.0, 0.0, 0.0), 0.75 + STEADY_OFFSET)
        .unwrap();
    nav.set_humans(
        HumansInput {
            stamp: 0.75,
            humans: vec![],
        },
        0.75 + STEADY_OFFSET,
    )
    .unwrap();
    let out = nav.tick(at(0.75));
    assert!(
        matches!(
            out.reason,
            Some(NavError::StaleInput {
                input: InputKind::Goal,
                ..
            })
        ),
        "{:?}",
        out.reason
    );
}

#[test]
fn a_silent_publisher_is_stale_by_the_steady_clock_even_when_the_ros_clock_is_paused() {
    let (mut nav, _) = scripted(NavConfig::default(), vec2(1.0, 0.0));
    feed(&mut nav, 5.0, odom(5.0, 0.0, 0.0, 0.0), vec![], (10.0, 0.0));
    // ROS clock paused at 5.0 (e.g. a stopped `/clock`), steady clock runs on.
    let paused = |steady_dt: f64| NavTime {
        stamp: 5.0,
        steady: 5.0 + STEADY_OFFSET + steady_dt,
    };
    assert!(is_command(&nav.tick(paused(0.4))));
    let out = nav.tick(paused(0.6));
    assert!(is_zero_stop(&out), "{out:?}");
}

#[test]
fn missing_inputs_at_start_give_one_zero_then_silence() {
    let (mut nav, _) = scripted(NavConfig::default(), vec2(1.0, 0.0));
    let first = nav.tick(at(0.0));
    assert!(is_zero_stop(&first));
    assert_eq!(first.reason, Some(NavError::MissingInput(InputKind::Odom)));
    assert_eq!(nav.tick(at(0.25)).action, TickAction::Silent);
}

#[test]
fn goal_reached_gives_one_zero_then_silence_until_a_new_goal() {
    let (mut nav, _) = scripted(NavConfig::default(), vec2(1.0, 0.0));
    feed(&mut nav, 0.0, odom(0.0, 4.8, 0.0, 0.0), vec![], (5.0, 0.0));
    let out = nav.tick(at(0.0));
    assert!(is_zero_stop(&out));
    assert_eq!(out.reason, Some(NavError::GoalReached));
    assert!(nav.is_goal_reached());
    // Drifting out of the tolerance with the same goal re-published: still stopped, silent.
    for k in 1..4 {
        let t = 0.25 * k as f64;
        feed(&mut nav, t, odom(t, 4.5, 0.0, 0.0), vec![], (5.0, 0.0));
        let out = nav.tick(at(t));
        assert_eq!(out.action, TickAction::Silent);
        assert_eq!(out.reason, Some(NavError::GoalReached));
    }
    // A new goal: moving again.
    feed(&mut nav, 1.0, odom(1.0, 4.5, 0.0, 0.0), vec![], (9.0, 0.0));
    assert!(is_command(&nav.tick(at(1.0))));
    assert!(!nav.is_goal_reached());
    // Clearing the goal stops once.
    nav.clear_goal();
    let out = nav.tick(at(1.25));
    assert!(is_zero_stop(&out));
    assert_eq!(out.reason, Some(NavError::MissingInput(InputKind::Goal)));
}

#[test]
fn a_bad_track_is_dropped_and_counted_and_the_robot_drives_around_the_good_ones() {
    let (mut nav, script) = scripted(NavConfig::default(), vec2(1.0, 0.0));
    feed(&mut nav, 0.0, odom(0.0, 0.0, 0.0, 0.0), vec![], (10.0, 0.0));
    let mut nan = human(4, 2.0, 0.0, 0.25);
    nan.velocity.y = f64::NAN;
    let mut fast = human(5, 2.0, 1.0, 0.25);
    fast.velocity.x = 40.0; // 40 m/s: not a person.
    let drops = nav
        .set_humans(
            HumansInput {
                stamp: 0.25,
                humans: vec![human(1, 3.0, 0.0, 0.25), nan, fast],
            },
            0.25 + STEADY_OFFSET,
        )
        .expect("a batch with bad tracks is still valid");
    assert_eq!(drops.invalid, 2);
    assert!(
        matches!(drops.first_invalid, Some(NavError::InvalidInput { ref what, .. }) if what == "humans[id=4].velocity.y"),
        "{drops:?}"
    );
    nav.set_odom(odom(0.25, 0.0, 0.0, 0.0), 0.25 + STEADY_OFFSET)
        .unwrap();
    let out = nav.tick(at(0.25));
    assert!(is_command(&out), "{:?}", out.reason);
    let seen = script.lock().unwrap().seen.clone();
    assert_eq!(seen.len(), 1, "only the good track is planned around");
    assert_eq!(seen[0].position, vec2(3.0, 0.0));
}

#[test]
fn nan_in_odom_or_humans_gives_zero_and_invalid_input_never_a_nan_command() {
    type Poison = fn(&mut Navigator, f64) -> Result<(), NavError>;
    let poisons: [Poison; 3] = [
        |nav, t| {
            nav.set_odom(
                OdomInput {
                    x: f64::NAN,
                    ..odom(t, 0.0, 0.0, 0.0)
                },
                t + STEADY_OFFSET,
            )
        },
        |nav, t| {
            nav.set_odom(
                OdomInput {
                    vx: f64::INFINITY,
                    ..odom(t, 0.0, 0.0, 0.0)
                },
                t + STEADY_OFFSET,
            )
        },
        |nav, t| {
            nav.set_humans(
                HumansInput {
                    stamp: f64::NAN,
                    humans: vec![human(1, 3.0, 0.0, t)],
                },
                t + STEADY_OFFSET,
            )
            .map(|_| ())
        },
    ];
    for (k, poison) in poisons.iter().enumerate() {
        let (mut nav, _) = scripted(NavConfig::default(), vec2(1.0, 0.0));
        feed(&mut nav, 0.0, odom(0.0, 0.0, 0.0, 0.0), vec![], (10.0, 0.0));
        assert!(is_command(&nav.tick(at(0.0))));
        assert!(
            matches!(poison(&mut nav, 0.25), Err(NavError::InvalidInput { .. })),
            "case {k}"
        );
        let out = nav.tick(at(0.25));
        assert!(is_zero_stop(&out), "case {k}: {out:?}");
        assert!(
            matches!(out.reason, Some(NavError::InvalidInput { .. })),
            "case {k}: {:?}",
            out.reason
        );
        assert_finite(out.command().unwrap());
        assert_eq!(nav.tick(at(0.5)).action, TickAction::Silent, "case {k}");
        // Valid inputs again: resume.
        feed(
            &mut nav,
            0.75,
            odom(0.75, 0.0, 0.0, 0.0),
            vec![],
            (10.0, 0.0),
        );
        assert!(is_command(&nav.tick(at(0.75))), "case {k}");
    }
}

#[test]
fn a_nan_policy_output_is_a_non_finite_command_error() {
    let (mut nav, _) = scripted(NavConfig::default(), vec2(f64::NAN, 0.0));
    feed(&mut nav, 0.0, odom(0.0, 0.0, 0.0, 0.0), vec![], (10.0, 0.0));
    let out = nav.tick(at(0.0));
    assert_eq!(out.reason, Some(NavError::NonFiniteCommand));
    assert!(is_zero_stop(&out));
    assert_finite(out.command().unwrap());
}

#[test]
fn base_frame_rotation_yaw_90_odom_plus_y_is_base_plus_x() {
    let (mut nav, _) = scripted(NavConfig::default(), vec2(0.0, 1.0));
    // Robot yawed 90°, already moving +y in odom at 1 m/s, i.e. base +x.
    let o = OdomInput {
        vx: 1.0,
        ..odom(0.0, 0.0, 0.0, FRAC_PI_2)
    };
    feed(&mut nav, 0.0, o, vec![], (0.0, 10.0));
    let out = nav.tick(at(0.0));
    let c = out.command().unwrap();
    assert!(
        (c.vx - 1.0).abs() < 1e-12 && c.vy.abs() < 1e-12 && c.wz == 0.0,
        "{c:?}"
    );
    let v = out.velocity_odom.unwrap();
    assert!(v.x.abs() < 1e-12 && (v.y - 1.0).abs() < 1e-12, "{v:?}");
}

#[test]
fn measured_velocity_is_rotated_from_base_into_odom_for_the_acceleration_reference() {
    // Yaw 90°, moving base +x (= odom +y) at 1 m/s; the policy wants odom +y at 1 m/s: no
    // change, so the first command is the full 1 m/s despite the 0.5 m/s step limit.
    let (mut nav, _) = scripted(NavConfig::default(), vec2(0.0, 1.0));
    feed(
        &mut nav,
        0.0,
        OdomInput {
            vx: 1.0,
            ..odom(0.0, 0.0, 0.0, FRAC_PI_2)
        },
        vec![],
        (0.0, 9.0),
    );
    let v = nav.tick(at(0.0)).velocity_odom.unwrap();
    assert!((v - vec2(0.0, 1.0)).norm() < 1e-12, "{v:?}");
}

#[test]
fn max_humans_keeps_the_nearest_and_attention_maps_to_their_ids() {
    let cfg = NavConfig {
        max_humans: 2,
        ..NavConfig::default()
    };
    let (mut nav, script) = scripted(cfg, vec2(0.5, 0.0));
    script.lock().unwrap().attention = Some(vec![0.7, 0.3]);
    let humans = vec![
        human(10, 6.0, 0.0, 0.0),
        human(11, 1.0, 1.0, 0.0),
        human(12, -3.0, 0.0, 0.0),
        human(13, 0.0, 2.0, 0.0),
    ];
    feed(&mut nav, 0.0, odom(0.0, 0.0, 0.0, 0.0), humans, (10.0, 0.0));
    let out = nav.tick(at(0.0));
    assert!(is_command(&out));
    let seen: Vec<Vec2> = script
        .lock()
        .unwrap()
        .seen
        .iter()
        .map(|h| h.position)
        .collect();
    assert_eq!(seen, vec![vec2(1.0, 1.0), vec2(0.0, 2.0)]);
    let ids: Vec<(u64, f32)> = out.attention.iter().map(|a| (a.id, a.weight)).collect();
    assert_eq!(ids, vec![(11, 0.7), (13, 0.3)]);
    // Radii default from the config.
    assert!(script.lock().unwrap().seen.iter().all(|h| h.radius == 0.3));
}

#[test]
fn prediction_moves_humans_forward_by_velocity_times_age() {
    for predict in [true, false] {
        let cfg = NavConfig {
            predict_humans: predict,
            ..NavConfig::default()
        };
        let (mut nav, script) = scripted(cfg, vec2(0.5, 0.0));
        feed(&mut nav, 1.0, odom(1.0, 0.0, 0.0, 0.0), vec![], (10.0, 0.0));
        let h = HumanTrack {
            velocity: vec2(-1.0, 2.0),
            radius: Some(0.4),
            ..human(7, 3.0, 0.0, 1.0)
        };
        nav.set_humans(
            HumansInput {
                stamp: 1.0,
                humans: vec![h],
            },
            1.0 + STEADY_OFFSET,
        )
        .unwrap();
        assert!(is_command(&nav.tick(at(1.3))));
        let seen = script.lock().unwrap().seen.clone();
        assert_eq!(seen.len(), 1);
        let expected = if predict {
            vec2(3.0 - 0.3, 0.6)
        } else {
            vec2(3.0, 0.0)
        };
        assert!(
            (seen[0].position - expected).norm() < 1e-12,
            "predict {predict}: {:?}",
            seen[0]
        );
        assert_eq!(seen[0].velocity, vec2(-1.0, 2.0));
        assert_eq!(seen[0].radius, 0.4);
    }
}

#[test]
fn an_old_track_stamp_in_a_fresh_batch_is_stale() {
    let (mut nav, _) = scripted(NavConfig::default(), vec2(0.5, 0.0));
    feed(
        &mut nav,
        2.0,
        odom(2.0, 0.0, 0.0, 0.0),
        vec![human(3, 2.0, 0.0, 1.0)],
        (10.0, 0.0),
    );
    let out = nav.tick(at(2.0));
    assert!(
        matches!(
            out.reason,
            Some(NavError::StaleInput {
                input: InputKind::Humans,
                ..
            })
        ),
        "{out:?}"
    );
}

#[test]
fn sim_stamps_under_a_wall_clock_stop_the_robot() {
    let (mut nav, _) = scripted(NavConfig::default(), vec2(0.5, 0.0));
    feed(&mut nav, 3.0, odom(3.0, 0.0, 0.0, 0.0), vec![], (10.0, 0.0));
    let out = nav.tick(NavTime {
        stamp: 1.7e9,
        steady: 3.0 + STEADY_OFFSET,
    });
    assert!(matches!(
        out.reason,
        Some(NavError::StaleInput {
            input: InputKind::Odom,
            ..
        })
    ));
    let (mut nav, _) = scripted(NavConfig::default(), vec2(0.5, 0.0));
    feed(
        &mut nav,
        1.7e9,
        odom(1.7e9, 0.0, 0.0, 0.0),
        vec![],
        (10.0, 0.0),
    );
    let out = nav.tick(NavTime {
        stamp: 3.0,
        steady: 1.7e9 + STEADY_OFFSET,
    });
    assert!(matches!(
        out.reason,
        Some(NavError::ClockSkew {
            input: InputKind::Odom,
            ..
        })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// For random limits, poses, measured velocities and policy outputs: every command keeps
    /// the speed cap, and the change from the previous command (or the capped measured velocity
    /// after a stop) keeps the acceleration limit.
    #[test]
    fn speed_and_acceleration_limits_hold(
        max_speed in 0.1f64..3.0,
        max_accel in 0.1f64..10.0,
        yaw in -7.0f64..7.0,
        measured in (-4.0f64..4.0, -4.0f64..4.0),
        wanted in prop::collection::vec((-6.0f64..6.0, -6.0f64..6.0), 1..12),
    ) {
        let cfg = NavConfig { max_speed, max_accel, ..NavConfig::default() };
        let max_dv = max_accel * cfg.control_period;
        let (mut nav, script) = scripted(cfg, vec2(0.0, 0.0));
        let mut prev: Option<Vec2> = None;
        for (k, (wx, wy)) in wanted.iter().enumerate() {
            let t = 0.25 * k as f64;
            script.lock().unwrap().velocity = vec2(*wx, *wy);
            let o = OdomInput { vx: measured.0, vy: measured.1, ..odom(t, 0.0, 0.0, yaw) };
            feed(&mut nav, t, o, vec![], (100.0, 100.0));
            let out = nav.tick(at(t));
            let c = *out.command().unwrap();
            let v = out.velocity_odom.unwrap();
            prop_assert!(c.speed() <= max_speed + 1e-9, "speed {} > {}", c.speed(), max_speed);
            prop_assert!((v.norm() - c.speed()).abs() < 1e-9);
            prop_assert!((odom_to_base(v, yaw) - vec2(c.vx, c.vy)).norm() < 1e-9);
            let reference = prev.unwrap_or_else(|| {
                let m = base_to_odom(vec2(measured.0, measured.1), yaw);
                if m.norm() > max_speed { m * (max_speed / m.norm()) } else { m }
            });
            prop_assert!((v - reference).norm() <= max_dv + 1e-9, "step {} > {}", (v - reference).norm(), max_dv);
            prev = Some(v);
        }
    }
}

/// Drives `world` with a navigator over the simulator: odometry and humans from the world,
/// the command rotated back into the world (odom) frame with a fixed body yaw.
fn closed_loop(
    nav: &mut Navigator,
    world: &mut World,
    cfg: &SimConfig,
    yaw: f64,
) -> (StepEvent, usize) {
    let mut sim = Simulator::new();
    let goal = world.robot.goal;
    for step in 0..400 {
        let t = world.time;
        let v_base = odom_to_base(world.robot.velocity, yaw);
        let o = OdomInput {
            vx: v_base.x,
            vy: v_base.y,
            ..odom(t, world.robot.position.x, world.robot.position.y, yaw)
        };
        let humans = world
            .humans
            .iter()
            .enumerate()
            .map(|(i, h)| HumanTrack {
                radius: Some(h.state.radius),
                ..HumanTrack::at(i as u64, h.state.position, h.state.velocity, t)
            })
            .collect();
        feed(nav, t, o, humans, (goal.x, goal.y));
        let out = nav.tick(at(t));
        let Some(c) = out.command() else {
            panic!("silent at step {step}: {:?}", out.reason)
        };
        assert!(out.reason.is_none(), "step {step}: {:?}", out.reason);
        let action = base_to_odom(vec2(c.vx, c.vy), yaw);
        let r = sim.step(world, cfg, action).unwrap();
        if r.event.outcome().is_some() {
            return (r.event, step + 1);
        }
    }
    panic!("closed loop did not end");
}

#[test]
fn navigator_driving_orca_reaches_the_goal_with_no_humans() {
    let cfg = SimConfig::default();
    let mut world = scenario::generate(ScenarioKind::Circle, &cfg, 0, 1000);
    let policy = OrcaRobot::new(OrcaParams::default());
    let mut nav = Navigator::new(NavConfig::default(), Box::new(policy)).unwrap();
    let (event, steps) = closed_loop(&mut nav, &mut world, &cfg, 0.7);
    assert_eq!(event, StepEvent::ReachedGoal);
    // 16 m at 1 m/s is 64 steps; the 2 m/s² ramp costs one more.
    assert!((64..=66).contains(&steps), "{steps} steps");
    // The robot then stops: one zero command.
    let t = world.time;
    let o = odom(t, world.robot.position.x, world.robot.position.y, 0.7);
    feed(
        &mut nav,
        t,
        o,
        vec![],
        (world.robot.goal.x, world.robot.goal.y),
    );
    let out = nav.tick(at(t));
    assert!(is_zero_stop(&out));
    assert_eq!(out.reason, Some(NavError::GoalReached));
}

#[test]
fn navigator_with_loose_limits_reproduces_the_in_process_orca_episode() {
    // With the acceleration limit out of the way and an exact rotation (yaw 0), the node's
    // code path must give the same episode as `run_episode`, human for human.
    let cfg = SimConfig::preset(Preset::CrowdNav);
    let seed = scenario::case_seed(scenario::Phase::Test, 3);
    let mut reference = scenario::generate(ScenarioKind::Circle, &cfg, 5, seed);
    let mut orca = OrcaRobot::new(OrcaParams::default());
    let (record, _) = run_episode(&mut reference, &cfg, &mut orca, 3, seed, false).unwrap();

    let mut world = scenario::generate(ScenarioKind::Circle, &cfg, 5, seed);
    let nav_cfg = NavConfig {
        max_accel: 100.0,
        ..NavConfig::default()
    };
    let mut nav = Navigator::new(nav_cfg, Box::new(OrcaRobot::new(OrcaParams::default()))).unwrap();
    let (event, steps) = closed_loop(&mut nav, &mut world, &cfg, 0.0);
    assert_eq!(event.outcome(), Some(record.outcome));
    assert_eq!(steps, record.steps);
    assert!(
        record.steps > 20,
        "a trivial episode proves nothing: {record:?}"
    );
    assert!((world.robot.position - reference.robot.position).norm() < 1e-9);
    for (a, b) in world.humans.iter().zip(&reference.humans) {
        assert!((a.state.position - b.state.position).norm() < 1e-9);
    }
    assert!(matches!(
        record.outcome,
        Outcome::Success | Outcome::Collision | Outcome::Timeout
    ));
}
