//! CDR targets: every message type `camrl_nav` and `camrl_crowd_sim` subscribe to, decoded
//! by `camrl::ros::from_cdr` (the RustDDS CDR deserializer the subscriptions use, behind the
//! same encapsulation-header check), and — when it decodes — taken further along the node's
//! own input path: the frame check and conversion of `nodes/nav/inputs.rs`, the navigator
//! (`set_*`, then one `tick` with ORCA), `RosClock::update`, the TF buffer (`/tf` and
//! `/tf_static`: inserted, then humans and a goal in the message's frames brought into odom
//! as `nodes/nav/frames.rs` does, and navigated), or the simulator's `sim_command`. Properties: no panic; a rejection is a clear error; every command the tick
//! gives is finite and within `max_speed`, and it is the zero stop when the input was
//! rejected.

use camrl::geometry::Vec2;
use camrl::nav::HumanTrack;
use camrl::nav::{GoalInput, HumansInput, NavConfig, NavTime, Navigator, OdomInput, TickAction};
use camrl::nodes::crowd_sim::sim_command;
use camrl::nodes::nav::{
    check_frame, goal_input, goal_to_odom, humans_input, humans_to_odom, odom_input, people_input,
    FramedGoal,
};
use camrl::nodes::{BASE_FRAME, ODOM_FRAME};
use camrl::ros::msgs::builtin_interfaces::Time;
use camrl::ros::msgs::camrl_msgs::TrackedHumanArray;
use camrl::ros::msgs::geometry_msgs::{PoseStamped, Twist, TwistStamped};
use camrl::ros::msgs::nav_msgs::Odometry;
use camrl::ros::msgs::people_msgs::People;
use camrl::ros::msgs::rosgraph_msgs::Clock;
use camrl::ros::msgs::tf2_msgs::TFMessage;
use camrl::ros::{from_cdr, secs_from_time, RosClock, RosMessage, TfBuffer};
use camrl::sim::{OrcaParams, OrcaRobot};

use crate::fuzz::runner::{Target, Verdict};

/// Tokens for binary CDR: lengths, strings, the two valid headers.
const DICTIONARY: &[&[u8]] = &[
    &[0x00, 0x01, 0x00, 0x00],
    &[0x00, 0x00, 0x00, 0x00],
    &[0x05, 0x00, 0x00, 0x00, b'o', b'd', b'o', b'm', 0x00],
    &[
        0x0a, 0x00, 0x00, 0x00, b'b', b'a', b's', b'e', b'_', b'l', b'i', b'n', b'k', 0x00,
    ],
    &[0x04, 0x00, 0x00, 0x00, b'm', b'a', b'p', 0x00],
    &[0x10, 0x27, 0x00, 0x00],
    &[0xff, 0xff, 0xff, 0xff],
];

/// The CDR targets, one per subscribed type.
pub const TARGETS: &[Target] = &[
    Target {
        name: "cdr_tracked_human_array",
        dictionary: DICTIONARY,
        run: tracked_humans,
        clear: clear_cdr,
    },
    Target {
        name: "cdr_people",
        dictionary: DICTIONARY,
        run: people,
        clear: clear_cdr,
    },
    Target {
        name: "cdr_odometry",
        dictionary: DICTIONARY,
        run: odometry,
        clear: clear_cdr,
    },
    Target {
        name: "cdr_pose_stamped",
        dictionary: DICTIONARY,
        run: pose_stamped,
        clear: clear_cdr,
    },
    Target {
        name: "cdr_clock",
        dictionary: DICTIONARY,
        run: clock,
        clear: clear_cdr,
    },
    Target {
        name: "cdr_tf_message",
        dictionary: DICTIONARY,
        run: tf_message,
        clear: clear_cdr,
    },
    Target {
        name: "cdr_twist",
        dictionary: DICTIONARY,
        run: twist,
        clear: clear_cdr,
    },
    Target {
        name: "cdr_twist_stamped",
        dictionary: DICTIONARY,
        run: twist_stamped,
        clear: clear_cdr,
    },
];

/// A decode error names CDR; a conversion error the frame; a TF error the transform; a
/// navigator error the field.
fn clear_cdr(msg: &str) -> bool {
    msg.contains("CDR")
        || msg.contains("frame")
        || msg.contains("transform")
        || msg.contains("invalid input")
}

fn decode<T: RosMessage + serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, Verdict> {
    from_cdr::<T>(bytes).map_err(|e| {
        let text = e.to_string();
        // Decode errors must name the type; header errors are about the header.
        assert!(
            text.contains(&T::type_name())
                || text.contains("encapsulation")
                || text.contains("header"),
            "decode error without the type name: {text}"
        );
        Verdict::Rejected(text)
    })
}

/// Good inputs around `stamp`, each replaced by the fuzzed one where given.
struct Inputs {
    stamp: f64,
    odom: Option<OdomInput>,
    humans: Option<HumansInput>,
    goal: Option<GoalInput>,
}

/// Feeds the navigator (ORCA, default limits) and ticks once at `stamp + 0.05`; checks the
/// command. `Err(reason)` when the fuzzed input was refused by the navigator.
fn navigate(inputs: Inputs) -> Verdict {
    let cfg = NavConfig::default();
    let mut nav = match Navigator::new(cfg.clone(), Box::new(OrcaRobot::new(OrcaParams::default())))
    {
        Ok(nav) => nav,
        Err(e) => panic!("default navigator refused: {e}"),
    };
    let stamp = if inputs.stamp.is_finite() {
        inputs.stamp
    } else {
        0.0
    };
    let received = 100.0;
    let odom = inputs.odom.unwrap_or(OdomInput::at_rest(stamp));
    let humans = inputs.humans.unwrap_or(HumansInput {
        stamp,
        humans: vec![],
    });
    let goal = inputs.goal.unwrap_or(GoalInput {
        stamp,
        x: 5.0,
        y: 0.0,
    });
    let refused = [
        nav.set_odom(odom, received).err(),
        nav.set_humans(humans, received).err(),
        nav.set_goal(goal, received).err(),
    ]
    .into_iter()
    .flatten()
    .next();
    let out = nav.tick(NavTime {
        stamp: stamp + 0.05,
        steady: received + 0.05,
    });
    if let Some(c) = out.command() {
        assert!(
            c.vx.is_finite() && c.vy.is_finite() && c.wz.is_finite() && c.stamp.is_finite(),
            "non-finite command {c:?}"
        );
        assert!(
            c.speed() <= cfg.max_speed + 1e-9,
            "speed {} > max",
            c.speed()
        );
    }
    match refused {
        Some(e) => {
            assert!(
                matches!(out.action, TickAction::Stop(c) if c.speed() == 0.0),
                "refused input ({e}) but the tick gave {:?}",
                out.action
            );
            Verdict::Rejected(e.to_string())
        }
        None => Verdict::Accepted,
    }
}

fn tracked_humans(bytes: &[u8]) -> Verdict {
    let msg: TrackedHumanArray = match decode(bytes) {
        Ok(m) => m,
        Err(v) => return v,
    };
    if let Err(e) = check_frame("humans", &msg.header.frame_id, ODOM_FRAME) {
        return Verdict::Rejected(e.to_string());
    }
    let input = humans_input(&msg);
    navigate(Inputs {
        stamp: input.stamp,
        humans: Some(input),
        odom: None,
        goal: None,
    })
}

fn people(bytes: &[u8]) -> Verdict {
    let msg: People = match decode(bytes) {
        Ok(m) => m,
        Err(v) => return v,
    };
    if let Err(e) = check_frame("people", &msg.header.frame_id, ODOM_FRAME) {
        return Verdict::Rejected(e.to_string());
    }
    let input = people_input(&msg);
    navigate(Inputs {
        stamp: input.stamp,
        humans: Some(input),
        odom: None,
        goal: None,
    })
}

fn odometry(bytes: &[u8]) -> Verdict {
    let msg: Odometry = match decode(bytes) {
        Ok(m) => m,
        Err(v) => return v,
    };
    let frames = check_frame("odom", &msg.header.frame_id, ODOM_FRAME)
        .and_then(|()| check_frame("odom child", &msg.child_frame_id, BASE_FRAME));
    if let Err(e) = frames {
        return Verdict::Rejected(e.to_string());
    }
    let input = odom_input(&msg);
    navigate(Inputs {
        stamp: input.stamp,
        odom: Some(input),
        humans: None,
        goal: None,
    })
}

fn pose_stamped(bytes: &[u8]) -> Verdict {
    let msg: PoseStamped = match decode(bytes) {
        Ok(m) => m,
        Err(v) => return v,
    };
    if let Err(e) = check_frame("goal_pose", &msg.header.frame_id, ODOM_FRAME) {
        return Verdict::Rejected(e.to_string());
    }
    let input = goal_input(&msg);
    navigate(Inputs {
        stamp: input.stamp,
        goal: Some(input),
        odom: None,
        humans: None,
    })
}

fn clock(bytes: &[u8]) -> Verdict {
    let msg: Clock = match decode(bytes) {
        Ok(m) => m,
        Err(v) => return v,
    };
    let clock = RosClock::sim();
    clock.update(&msg);
    let now = clock.now();
    // A message may carry `nanosec` ≥ 1e9 (not normalised) and then lie past the i32
    // seconds range: the clock holds it normalised, saturating (`Time::from_nanos`).
    assert_eq!(
        now,
        Time::from_nanos(msg.clock.to_nanos()),
        "the clock did not take the message's time"
    );
    assert!(secs_from_time(now).is_finite());
    Verdict::Accepted
}

fn check_sim_command(twist: &Twist) {
    let cmd = sim_command(twist, 0.3);
    assert!(
        cmd.velocity_odom.x.is_finite()
            && cmd.velocity_odom.y.is_finite()
            && cmd.yaw_rate.is_finite(),
        "non-finite simulator command {cmd:?} from {twist:?}"
    );
    let used = [twist.linear.x, twist.linear.y, twist.angular.z];
    if used.iter().any(|v| !v.is_finite()) {
        assert!(
            cmd.replaced && cmd.velocity_odom == Vec2::zeros(),
            "{cmd:?}"
        );
    }
}

fn twist(bytes: &[u8]) -> Verdict {
    match decode::<Twist>(bytes) {
        Ok(t) => {
            check_sim_command(&t);
            Verdict::Accepted
        }
        Err(v) => v,
    }
}

fn twist_stamped(bytes: &[u8]) -> Verdict {
    match decode::<TwistStamped>(bytes) {
        Ok(t) => {
            check_sim_command(&t.twist);
            Verdict::Accepted
        }
        Err(v) => v,
    }
}

/// `/tf` and `/tf_static`: the transforms go into a buffer (dynamic and static), then two
/// humans and a goal in the frames the message names (other than odom) are brought into
/// odom at its first stamp, as the control thread does, and navigated. Rejected when the
/// buffer refused a transform (the node counts it) or nothing reached odom; accepted when
/// every transform went in and something reached odom.
fn tf_message(bytes: &[u8]) -> Verdict {
    let msg: TFMessage = match decode(bytes) {
        Ok(m) => m,
        Err(v) => return v,
    };
    let mut refused = None;
    let mut unavailable = None;
    let mut reached = false;
    let Some(first) = msg.transforms.first() else {
        return Verdict::Rejected("no transform in the message: no frame reaches odom".into());
    };
    let stamp = secs_from_time(first.header.stamp);
    let mut frames: Vec<&str> = msg
        .transforms
        .iter()
        .flat_map(|t| [t.child_frame_id.as_str(), t.header.frame_id.as_str()])
        .filter(|f| f.trim_start_matches('/') != ODOM_FRAME)
        .collect();
    frames.sort_unstable();
    frames.dedup();
    frames.truncate(4);
    for is_static in [false, true] {
        let mut tf = TfBuffer::new();
        for e in tf.insert_msgs(&msg.transforms, is_static) {
            refused.get_or_insert(e.to_string());
        }
        for &frame in &frames {
            let humans = HumansInput {
                stamp,
                humans: vec![
                    HumanTrack::at(1, Vec2::new(1.0, 2.0), Vec2::new(0.5, 0.0), stamp),
                    HumanTrack::at(2, Vec2::new(-3.0, 0.5), Vec2::new(0.0, -0.4), stamp),
                ],
            };
            match humans_to_odom(&tf, &humans, frame, ODOM_FRAME, 0.2) {
                Ok(input) => {
                    reached = true;
                    let _ = navigate(Inputs {
                        stamp,
                        humans: Some(input),
                        odom: None,
                        goal: None,
                    });
                }
                Err(e) => {
                    unavailable.get_or_insert(e.to_string());
                }
            }
            let goal = FramedGoal {
                goal: GoalInput {
                    stamp,
                    x: 4.0,
                    y: -1.0,
                },
                frame: frame.to_string(),
                received: 0.0,
            };
            match goal_to_odom(&tf, &goal, ODOM_FRAME, stamp, 0.2) {
                Ok(p) => {
                    reached = true;
                    let _ = navigate(Inputs {
                        stamp,
                        goal: Some(GoalInput {
                            stamp,
                            x: p.x,
                            y: p.y,
                        }),
                        odom: None,
                        humans: None,
                    });
                }
                Err(e) => {
                    unavailable.get_or_insert(e.to_string());
                }
            }
        }
    }
    match (refused, reached, unavailable) {
        (Some(e), _, _) => Verdict::Rejected(e),
        (None, true, _) => Verdict::Accepted,
        (None, false, Some(e)) => Verdict::Rejected(e),
        (None, false, None) => Verdict::Rejected("no frame of the message reaches odom".into()),
    }
}
