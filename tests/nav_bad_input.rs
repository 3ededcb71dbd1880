//! Bad input along the node's pure path: messages (`TrackedHumanArray`, `Odometry`,
//! `PoseStamped`) with NaN/∞/huge values, wrong frames and stamps in the past, the future or
//! out of order, 0 to 10 000 humans with duplicate ids, inputs that stop — converted as
//! `camrl_nav` converts them (`nodes/nav/inputs.rs`; a rejected message replaced by an
//! invalid input as the control thread does) and decided by the `Navigator` every control
//! period. The property: every command is finite and within `max_speed` and `max_accel`, and
//! within one control period of an input going stale (older than `input_timeout`) or invalid
//! the robot gets one zero and no fresh command until it is healthy again.

use camrl::geometry::{vec2, Vec2};
use camrl::nav::{
    GoalInput, HumansInput, NavConfig, NavTime, Navigator, OdomInput, TickAction, TickOutput,
};
use camrl::nodes::nav::{check_frame, goal_input, humans_input, odom_input};
use camrl::nodes::{BASE_FRAME, ODOM_FRAME};
use camrl::policy::PolicyModel;
use camrl::ros::msgs::camrl_msgs::{TrackedHuman, TrackedHumanArray};
use camrl::ros::msgs::geometry_msgs::{
    Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance, Vector3,
};
use camrl::ros::msgs::nav_msgs::Odometry;
use camrl::ros::msgs::std_msgs::Header;
use camrl::ros::time_from_secs;
use camrl::sim::{Observation, OrcaParams, OrcaRobot, PolicyError, RobotPolicy};
use proptest::prelude::*;

/// The steady clock runs this far ahead of the ROS clock, so that mixing them up fails.
const STEADY_OFFSET: f64 = 5000.0;
/// ROS time of the first tick, s.
const T0: f64 = 1000.0;

/// A number as a sensor or a broken driver may send it.
fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        12 => -20.0f64..20.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(-1e300),
        1 => Just(1e9),
    ]
}

/// A stamp relative to the tick's ROS time, s: recent, or far in the past or future.
fn stamp_offset() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -0.2f64..0.0,
        1 => Just(-100.0),
        1 => Just(100.0),
        1 => Just(-1e9),
        1 => -1.0f64..1.0,
    ]
}

fn frame() -> impl Strategy<Value = &'static str> {
    prop_oneof![6 => Just("odom"), 2 => Just(""), 1 => Just("map")]
}

#[derive(Debug, Clone)]
struct Human {
    id: u64,
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
    radius: f32,
}

fn human() -> impl Strategy<Value = Human> {
    (
        0u64..4, // few ids: duplicates are common
        number(),
        number(),
        prop_oneof![8 => -1.5f64..1.5, 1 => number()],
        prop_oneof![8 => -1.5f64..1.5, 1 => number()],
        prop_oneof![Just(0.3f32), Just(-1.0), Just(f32::NAN), Just(1e6)],
    )
        .prop_map(|(id, x, y, vx, vy, radius)| Human {
            id,
            x,
            y,
            vx,
            vy,
            radius,
        })
}

/// One message (or its absence) delivered before a tick.
#[derive(Debug, Clone)]
enum Msg {
    Odom {
        frame: &'static str,
        child: &'static str,
        dt: f64,
        x: f64,
        y: f64,
        yaw: f64,
        vx: f64,
        vy: f64,
    },
    Humans {
        frame: &'static str,
        dt: f64,
        humans: Vec<Human>,
    },
    Goal {
        frame: &'static str,
        dt: f64,
        x: f64,
        y: f64,
    },
}

fn msg() -> impl Strategy<Value = Msg> {
    let odom = (
        frame(),
        prop_oneof![6 => Just("base_link"), 1 => Just(""), 1 => Just("laser")],
        stamp_offset(),
        number(),
        number(),
        number(),
        prop_oneof![6 => -1.0f64..1.0, 1 => number()],
        prop_oneof![6 => -1.0f64..1.0, 1 => number()],
    )
        .prop_map(|(frame, child, dt, x, y, yaw, vx, vy)| Msg::Odom {
            frame,
            child,
            dt,
            x,
            y,
            yaw,
            vx,
            vy,
        });
    let humans = (
        frame(),
        stamp_offset(),
        prop::collection::vec(human(), 0..8),
    )
        .prop_map(|(frame, dt, humans)| Msg::Humans { frame, dt, humans });
    let goal = (
        frame(),
        stamp_offset(),
        prop_oneof![4 => 2.0f64..8.0, 1 => number()],
        prop_oneof![4 => -3.0f64..3.0, 1 => number()],
    )
        .prop_map(|(frame, dt, x, y)| Msg::Goal { frame, dt, x, y });
    prop_oneof![odom, humans, goal]
}

/// What the policy does: ORCA, or a scripted velocity (possibly absurd) every decision.
#[derive(Debug, Clone)]
enum PolicyChoice {
    Orca,
    Wild(Vec<(f64, f64)>),
}

/// Returns its script's velocities in turn (odom frame), NaN and 1e300 included.
struct Wild {
    script: Vec<(f64, f64)>,
    k: usize,
}

impl RobotPolicy for Wild {
    fn name(&self) -> String {
        "wild".into()
    }

    fn act(&mut self, _obs: &Observation<'_>) -> Result<Vec2, PolicyError> {
        let (x, y) = self.script[self.k % self.script.len()];
        self.k += 1;
        Ok(vec2(x, y))
    }
}

fn header(frame: &str, stamp: f64) -> Header {
    Header::new(time_from_secs(stamp), frame)
}

/// Whether all of `values` are finite.
fn finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// Inputs of one kind: the last message's receipt and stamp, and whether it must stop the
/// robot whatever the time.
#[derive(Debug, Default, Clone, Copy)]
struct Seen {
    received: Option<f64>,
    stamp: f64,
    /// The last message was known-bad by construction: wrong frame or a non-finite checked
    /// value (a bad track alone is dropped, not bad).
    bad: bool,
}

impl Seen {
    /// Whether this input must stop the robot at ROS time `now`: bad, never received,
    /// received longer than the timeout ago, or stamped more than the timeout away from
    /// `now` (stale in the past, clock skew in the future).
    fn must_stop(&self, now: f64, timeout: f64) -> bool {
        let Some(received) = self.received else {
            return true;
        };
        self.bad || (now + STEADY_OFFSET) - received > timeout || (now - self.stamp).abs() > timeout
    }
}

/// Delivers `m` at ROS time `now` (steady `now + STEADY_OFFSET`) as `camrl_nav` would, and
/// returns which input it was, whether it is known-bad, and its stamp offset from `now`.
fn deliver(nav: &mut Navigator, m: &Msg, now: f64) -> (usize, bool, f64) {
    let received = now + STEADY_OFFSET;
    match m {
        Msg::Odom {
            frame,
            child,
            dt,
            x,
            y,
            yaw,
            vx,
            vy,
        } => {
            let stamp = now + dt;
            let msg = Odometry {
                header: header(frame, stamp),
                child_frame_id: child.to_string(),
                pose: PoseWithCovariance {
                    pose: Pose {
                        position: Point::new(*x, *y, 0.0),
                        orientation: Quaternion::from_yaw(*yaw),
                    },
                    ..PoseWithCovariance::default()
                },
                twist: TwistWithCovariance {
                    twist: Twist {
                        linear: Vector3::new(*vx, *vy, 0.0),
                        angular: Vector3::default(),
                    },
                    ..TwistWithCovariance::default()
                },
            };
            let frames = check_frame("odom", &msg.header.frame_id, ODOM_FRAME)
                .and_then(|()| check_frame("odom child", &msg.child_frame_id, BASE_FRAME));
            let converted = odom_input(&msg);
            let bad =
                frames.is_err() || !finite(&[converted.x, converted.y, converted.yaw, *vx, *vy]);
            // A rejected message becomes an invalid input (the control thread's `reject`).
            let input = if frames.is_ok() {
                converted
            } else {
                OdomInput {
                    stamp: f64::NAN,
                    ..converted
                }
            };
            let _ = nav.set_odom(input, received);
            (0, bad, *dt)
        }
        Msg::Humans { frame, dt, humans } => {
            let msg = TrackedHumanArray {
                header: header(frame, now + dt),
                humans: humans
                    .iter()
                    .map(|h| TrackedHuman {
                        id: h.id,
                        position: Point::new(h.x, h.y, 0.0),
                        velocity: Vector3::new(h.vx, h.vy, 0.0),
                        radius: h.radius,
                        confidence: 1.0,
                        is_occluded: false,
                    })
                    .collect(),
            };
            // A bad track (non-finite, too fast, too large) is dropped and counted, the rest of
            // the message used: only a message in the wrong frame is bad as a whole.
            let frame_ok = check_frame("humans", &msg.header.frame_id, ODOM_FRAME).is_ok();
            let bad = !frame_ok;
            let input = if frame_ok {
                humans_input(&msg)
            } else {
                HumansInput {
                    stamp: f64::NAN,
                    humans: Vec::new(),
                }
            };
            let _ = nav.set_humans(input, received);
            (1, bad, *dt)
        }
        Msg::Goal { frame, dt, x, y } => {
            let msg = PoseStamped {
                header: header(frame, now + dt),
                pose: Pose {
                    position: Point::new(*x, *y, 0.0),
                    orientation: Quaternion::IDENTITY,
                },
            };
            let frame_ok = check_frame("goal_pose", &msg.header.frame_id, ODOM_FRAME).is_ok();
            let bad = !frame_ok || !finite(&[*x, *y]);
            let input = if frame_ok {
                goal_input(&msg)
            } else {
                GoalInput {
                    stamp: f64::NAN,
                    x: f64::NAN,
                    y: f64::NAN,
                }
            };
            let _ = nav.set_goal(input, received);
            (2, bad, *dt)
        }
    }
}

/// Checks one tick against the property (module docs); `prev` is the previous tick's output.
fn check_tick(
    cfg: &NavConfig,
    out: &TickOutput,
    prev: Option<&TickOutput>,
    must_stop: bool,
) -> Result<(), TestCaseError> {
    if let Some(c) = out.command() {
        prop_assert!(
            finite(&[c.vx, c.vy, c.wz, c.stamp]),
            "non-finite command {c:?}"
        );
        prop_assert!(c.speed() <= cfg.max_speed + 1e-9, "speed {}", c.speed());
        prop_assert_eq!(c.wz, 0.0);
    }
    let was_commanding = prev.is_some_and(|p| matches!(p.action, TickAction::Command(_)));
    match out.action {
        TickAction::Command(_) => {
            prop_assert!(!must_stop, "a fresh command with stale or invalid input");
            let v = out
                .velocity_odom
                .ok_or_else(|| TestCaseError::fail("a command without its odom-frame velocity"))?;
            if let Some(p) = prev.and_then(|p| p.velocity_odom) {
                let step = (v - p).norm();
                prop_assert!(
                    step <= cfg.max_velocity_step() + 1e-9,
                    "velocity step {step} > {}",
                    cfg.max_velocity_step()
                );
            }
        }
        TickAction::Stop(c) => {
            prop_assert!(
                c.speed() == 0.0 && c.wz == 0.0,
                "a stop that is not zero: {c:?}"
            );
        }
        TickAction::Silent => {
            prop_assert!(
                !was_commanding,
                "silence right after a command: no zero was sent"
            );
        }
    }
    Ok(())
}

/// Runs `steps` control periods; before each, its messages are delivered (none: silence).
fn run(policy: PolicyChoice, steps: Vec<Vec<Msg>>) -> Result<(), TestCaseError> {
    let cfg = NavConfig::default();
    let policy: Box<dyn RobotPolicy> = match policy {
        PolicyChoice::Orca => Box::new(OrcaRobot::new(OrcaParams::default())),
        PolicyChoice::Wild(script) => Box::new(Wild { script, k: 0 }),
    };
    let mut nav =
        Navigator::new(cfg.clone(), policy).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let mut seen = [Seen::default(); 3];
    let mut prev: Option<TickOutput> = None;
    for (k, msgs) in steps.iter().enumerate() {
        let now = T0 + cfg.control_period * k as f64;
        for m in msgs {
            let (slot, bad, dt) = deliver(&mut nav, m, now);
            seen[slot] = Seen {
                received: Some(now + STEADY_OFFSET),
                stamp: now + dt,
                bad,
            };
        }
        let steady = now + STEADY_OFFSET;
        // the goal ages by its own `goal_timeout` (default ∞: a goal sent once stays valid)
        let timeouts = [cfg.input_timeout, cfg.input_timeout, cfg.goal_timeout];
        let must_stop = seen
            .iter()
            .zip(timeouts)
            .any(|(s, timeout)| s.must_stop(now, timeout));
        let out = nav.tick(NavTime { stamp: now, steady });
        check_tick(&cfg, &out, prev.as_ref(), must_stop)?;
        prev = Some(out);
    }
    Ok(())
}

fn policy_choice() -> impl Strategy<Value = PolicyChoice> {
    prop_oneof![
        Just(PolicyChoice::Orca),
        prop::collection::vec((number(), number()), 1..6).prop_map(PolicyChoice::Wild),
    ]
}

/// A healthy set of messages for one period (so that runs also reach commanding states).
fn healthy() -> Vec<Msg> {
    vec![
        Msg::Goal {
            frame: "odom",
            dt: 0.0,
            x: 6.0,
            y: 0.0,
        },
        Msg::Odom {
            frame: "odom",
            child: "base_link",
            dt: 0.0,
            x: 0.0,
            y: 0.0,
            yaw: 0.3,
            vx: 0.2,
            vy: 0.0,
        },
        Msg::Humans {
            frame: "odom",
            dt: 0.0,
            humans: vec![],
        },
    ]
}

fn period() -> impl Strategy<Value = Vec<Msg>> {
    prop_oneof![
        3 => Just(healthy()),
        3 => prop::collection::vec(msg(), 0..4),
        1 => Just(Vec::new()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// The property of the module docs over random message sequences and policies.
    #[test]
    fn every_command_is_finite_limited_and_zero_within_a_period_of_bad_or_stale_input(
        policy in policy_choice(),
        steps in prop::collection::vec(period(), 1..40),
    ) {
        run(policy, steps)?;
    }
}

/// The property holds in a run that certainly commands, then goes stale, then gets a NaN
/// odometry (so the proptest above cannot pass by never reaching a command); a NaN track on
/// the way is dropped, not a reason to stop.
#[test]
fn a_healthy_run_commands_then_stops_on_silence_and_on_nan() {
    let mut steps: Vec<Vec<Msg>> = (0..6).map(|_| healthy()).collect();
    steps.extend((0..4).map(|_| Vec::new()));
    steps.extend((0..4).map(|_| healthy()));
    let mut nan_track = healthy();
    nan_track.push(Msg::Humans {
        frame: "odom",
        dt: 0.0,
        humans: vec![Human {
            id: 1,
            x: f64::NAN,
            y: 0.0,
            vx: 0.0,
            vy: 0.0,
            radius: 0.3,
        }],
    });
    steps.push(nan_track);
    let mut nan_odom = healthy();
    nan_odom.push(Msg::Odom {
        frame: "odom",
        child: "base_link",
        dt: 0.0,
        x: f64::NAN,
        y: 0.0,
        yaw: 0.3,
        vx: 0.2,
        vy: 0.0,
    });
    steps.push(nan_odom);
    run(PolicyChoice::Orca, steps.clone()).expect("the property");

    // And the actions are what the property implies: commands, one zero, silence, commands.
    let cfg = NavConfig::default();
    let mut nav =
        Navigator::new(cfg.clone(), Box::new(OrcaRobot::new(OrcaParams::default()))).unwrap();
    let mut actions = Vec::new();
    for (k, msgs) in steps.iter().enumerate() {
        let now = T0 + cfg.control_period * k as f64;
        for m in msgs {
            deliver(&mut nav, m, now);
        }
        let out = nav.tick(NavTime {
            stamp: now,
            steady: now + STEADY_OFFSET,
        });
        actions.push(match out.action {
            TickAction::Command(_) => 'C',
            TickAction::Stop(_) => 'Z',
            TickAction::Silent => '.',
        });
    }
    let actions: String = actions.into_iter().collect();
    // Silence at steps 6..10: stale after input_timeout 0.5 s = 2 periods, so the zero comes
    // at step 8 (age 0.5 s is not yet stale; 0.75 s is).
    assert_eq!(actions, "CCCCCCCCZ.CCCCCZ", "actions per period");
}

/// The crowd of a tracker gone wild: `n` humans on a grid around the robot, ids repeating.
fn crowd(n: usize, now: f64) -> TrackedHumanArray {
    TrackedHumanArray {
        header: header("odom", now),
        humans: (0..n)
            .map(|i| TrackedHuman {
                id: (i % 50) as u64,
                position: Point::new(
                    1.5 + (i % 100) as f64 * 0.7,
                    -35.0 + (i / 100) as f64 * 0.7,
                    0.0,
                ),
                velocity: Vector3::new(-0.5, 0.0, 0.0),
                radius: 0.3,
                confidence: 1.0,
                is_occluded: false,
            })
            .collect(),
    }
}

/// 0 and 10 000 humans (ids repeating), with ORCA and with the shipped CAM-RL model: every
/// decision is a finite command within the limits, and attention maps to kept track ids.
#[test]
fn zero_and_ten_thousand_humans_with_duplicate_ids_give_limited_commands() {
    let model = PolicyModel::load(std::path::Path::new("models/cam_rl.safetensors"))
        .expect("the shipped model (models/cam_rl.safetensors)");
    let cfg = NavConfig::default();
    let policies: Vec<(&str, Box<dyn RobotPolicy>)> = vec![
        ("orca", Box::new(OrcaRobot::new(OrcaParams::default()))),
        ("cam_rl", Box::new(model.policy().expect("policy"))),
    ];
    for (name, policy) in policies {
        let mut nav = Navigator::new(cfg.clone(), policy).unwrap();
        for (k, n) in [0usize, 10_000, 10_000, 0, 10_000].into_iter().enumerate() {
            let now = T0 + cfg.control_period * k as f64;
            let rx = now + STEADY_OFFSET;
            nav.set_odom(OdomInput::at_rest(now), rx).unwrap();
            nav.set_goal(
                GoalInput {
                    stamp: now,
                    x: 0.0,
                    y: 8.0,
                },
                rx,
            )
            .unwrap();
            nav.set_humans(humans_input(&crowd(n, now)), rx).unwrap();
            let out = nav.tick(NavTime {
                stamp: now,
                steady: rx,
            });
            let TickAction::Command(c) = out.action else {
                panic!("{name}, {n} humans: no command: {:?}", out.reason);
            };
            assert!(
                finite(&[c.vx, c.vy]) && c.speed() <= cfg.max_speed + 1e-9,
                "{c:?}"
            );
            if name == "cam_rl" && n > 0 {
                assert_eq!(
                    out.attention.len(),
                    cfg.max_humans,
                    "{name}: attention per kept human"
                );
                assert!(out
                    .attention
                    .iter()
                    .all(|a| a.id < 50 && a.weight.is_finite()));
            }
        }
    }
}

/// Huge but finite coordinates (1e300: valid numbers, absurd places) never give a NaN or an
/// over-limit command, with ORCA and the learned model.
#[test]
fn huge_coordinates_give_finite_commands_or_a_stop() {
    let model = PolicyModel::load(std::path::Path::new("models/cam_rl.safetensors"))
        .expect("the shipped model");
    let cfg = NavConfig::default();
    for big in [1e300, -1e300, 1e154, 1e9] {
        let policies: Vec<Box<dyn RobotPolicy>> = vec![
            Box::new(OrcaRobot::new(OrcaParams::default())),
            Box::new(model.policy().expect("policy")),
        ];
        for policy in policies {
            let mut nav = Navigator::new(cfg.clone(), policy).unwrap();
            let rx = T0 + STEADY_OFFSET;
            let odom = OdomInput {
                stamp: T0,
                x: big,
                y: 0.0,
                yaw: 0.0,
                vx: 0.0,
                vy: 0.0,
                wz: 0.0,
            };
            nav.set_odom(odom, rx).unwrap();
            nav.set_goal(
                GoalInput {
                    stamp: T0,
                    x: -big,
                    y: big,
                },
                rx,
            )
            .unwrap();
            let mut msg = crowd(3, T0);
            msg.humans[0].position = Point::new(big, 1.0, 0.0);
            msg.humans[1].position = Point::new(-big, -big, 0.0);
            nav.set_humans(humans_input(&msg), rx).unwrap();
            let out = nav.tick(NavTime {
                stamp: T0,
                steady: rx,
            });
            if let Some(c) = out.command() {
                assert!(
                    finite(&[c.vx, c.vy]) && c.speed() <= cfg.max_speed + 1e-9,
                    "{big}: {c:?}"
                );
            }
        }
    }
}

/// Stamps out of order (each message older than the one before, within the timeout) are
/// taken as they come: the navigator keeps deciding, never from the future.
#[test]
fn out_of_order_stamps_within_the_timeout_keep_commanding() {
    let cfg = NavConfig::default();
    let mut steps = Vec::new();
    for dt in [-0.05, -0.3, -0.1, -0.4, -0.2, -0.45] {
        let mut period = healthy();
        for m in &mut period {
            match m {
                Msg::Odom { dt: d, .. } | Msg::Humans { dt: d, .. } | Msg::Goal { dt: d, .. } => {
                    *d = dt
                }
            }
        }
        steps.push(period);
    }
    run(PolicyChoice::Orca, steps.clone()).expect("the property");
    let mut nav =
        Navigator::new(cfg.clone(), Box::new(OrcaRobot::new(OrcaParams::default()))).unwrap();
    for (k, msgs) in steps.iter().enumerate() {
        let now = T0 + cfg.control_period * k as f64;
        for m in msgs {
            deliver(&mut nav, m, now);
        }
        let out = nav.tick(NavTime {
            stamp: now,
            steady: now + STEADY_OFFSET,
        });
        assert!(
            matches!(out.action, TickAction::Command(_)),
            "step {k}: {:?}",
            out.reason
        );
    }
}
