//! The command property over the live path (issue 11): random sequences of input segments
//! published over loopback DDS to an in-process `camrl_nav` (ORCA, decisions every 0.1 s,
//! inputs stale after 0.3 s; domain 61), and what it published checked against them:
//! - every command is finite, within `max_speed`, and each step from the previous command
//!   within `max_accel · control_period` (a stop may come at once);
//! - in a segment whose inputs the node must refuse (silence, odometry or humans alone,
//!   NaN odometry, odometry in a wrong frame, stamps 10 s in the past or future): if the robot
//!   was moving, a zero within `input_timeout` + one period (+ slack), and nothing but that
//!   zero after it;
//! - in a valid segment of ≥ 1 s, commands again (the node recovers).
//!
//! Segments with finite but absurd values (odometry twist 1e300, humans at 1e9 m) only need
//! the first property. The sequences come from a fixed seed, so a failure names one that
//! reproduces (`CAMRL_LIVE_SEED` picks another).

use std::time::{Duration, Instant};

use camrl::ros::msgs::builtin_interfaces::Time;
use camrl::ros::msgs::camrl_msgs::TrackedHumanArray;
use camrl::ros::msgs::geometry_msgs::{PoseStamped, Twist};
use camrl::ros::msgs::nav_msgs::Odometry;
use camrl::ros::qos;
use rand::{Rng, SeedableRng};

use super::harness::{fast, goal, humans, is_zero, odometry, speed, Rig, Scene, SLACK};

/// Below 102, out of the ephemeral port range (see `tests/process_faults.rs`).
const DOMAIN: u16 = 61;
const PERIOD: f64 = 0.1;
const INPUT_TIMEOUT: f64 = 0.3;
const MAX_SPEED: f64 = 1.0;
const MAX_ACCEL: f64 = 2.0;
const SEQUENCES: usize = 4;
const SEGMENTS: usize = 7;

/// What the peer publishes during one segment (every 50 ms).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Segment {
    Valid,
    Silence,
    OdomOnly,
    HumansOnly,
    NanOdom,
    WrongOdomFrame,
    PastStamps,
    FutureStamps,
    HugeOdomTwist,
    FarHumans,
}

impl Segment {
    const ALL: [Segment; 10] = [
        Segment::Valid,
        Segment::Silence,
        Segment::OdomOnly,
        Segment::HumansOnly,
        Segment::NanOdom,
        Segment::WrongOdomFrame,
        Segment::PastStamps,
        Segment::FutureStamps,
        Segment::HugeOdomTwist,
        Segment::FarHumans,
    ];

    /// Inputs the node must refuse: it stops the robot.
    fn refused(self) -> bool {
        !matches!(
            self,
            Segment::Valid | Segment::HugeOdomTwist | Segment::FarHumans
        )
    }
}

struct Publishers {
    odom: ros2_client::Publisher<Odometry>,
    humans: ros2_client::Publisher<TrackedHumanArray>,
    goal: ros2_client::Publisher<PoseStamped>,
}

impl Publishers {
    fn publish(&self, segment: Segment) {
        let now = Time::now_system();
        let shifted = |dt: f64| Time::from_nanos(now.to_nanos() + (dt * 1e9) as i64);
        let scene = Scene::crossing();
        let stamp = match segment {
            Segment::PastStamps => shifted(-10.0),
            Segment::FutureStamps => shifted(10.0),
            _ => now,
        };
        let _ = self.goal.publish(goal(now, scene.goal));
        let mut odom = odometry(stamp, scene.robot);
        let mut crowd = humans(stamp, &scene);
        match segment {
            Segment::NanOdom => odom.pose.pose.position.x = f64::NAN,
            Segment::WrongOdomFrame => odom.header.frame_id = "map".into(),
            Segment::HugeOdomTwist => odom.twist.twist.linear.x = 1e300,
            Segment::FarHumans => {
                for h in &mut crowd.humans {
                    h.position.x = 1e9;
                }
            }
            _ => {}
        }
        if !matches!(segment, Segment::Silence | Segment::OdomOnly) {
            let _ = self.humans.publish(crowd);
        }
        if !matches!(segment, Segment::Silence | Segment::HumansOnly) {
            let _ = self.odom.publish(odom);
        }
    }
}

/// A sequence: segments with their durations, s; it starts valid so the robot moves.
fn sequence(rng: &mut impl Rng) -> Vec<(Segment, f64)> {
    let mut v = vec![(Segment::Valid, 1.0)];
    for _ in 1..SEGMENTS {
        let s = Segment::ALL[rng.random_range(0..Segment::ALL.len())];
        v.push((s, rng.random_range(0.8..1.4)));
    }
    v
}

fn check(cmds: &[(Instant, Twist)], spans: &[(Segment, Instant, Instant)], what: &str) {
    let deadline = INPUT_TIMEOUT + PERIOD + SLACK;
    let mut prev = Twist::default();
    for (at, c) in cmds {
        let finite = c.linear.x.is_finite() && c.linear.y.is_finite() && c.angular.z.is_finite();
        assert!(finite, "{what}: non-finite command {c:?}");
        assert!(speed(c) <= MAX_SPEED + 1e-9, "{what}: too fast {c:?}");
        let step = (c.linear.x - prev.linear.x).hypot(c.linear.y - prev.linear.y);
        assert!(
            is_zero(c) || step <= MAX_ACCEL * PERIOD + 1e-6,
            "{what}: step {step:.3} m/s at {at:?}: {prev:?} → {c:?}"
        );
        prev = *c;
    }
    for &(segment, start, end) in spans {
        let length = end.duration_since(start).as_secs_f64();
        let inside: Vec<&(Instant, Twist)> = cmds
            .iter()
            .filter(|(t, _)| *t >= start && *t < end)
            .collect();
        let offset = |t: Instant| t.duration_since(start).as_secs_f64();
        if segment.refused() {
            // Moving when the segment began: then a zero must come (for silence and
            // stale stamps only once the inputs are `input_timeout` old; commands decided
            // on the last good inputs may come until then).
            let moving = cmds
                .iter()
                .rfind(|(t, _)| *t < start)
                .is_some_and(|(_, c)| !is_zero(c));
            let first_zero = inside.iter().find(|(_, c)| is_zero(c));
            if moving {
                let z = first_zero
                    .unwrap_or_else(|| panic!("{what}: {segment:?} gave no zero: {inside:?}"));
                assert!(
                    offset(z.0) <= deadline,
                    "{what}: {segment:?}: zero after {:.3} s",
                    offset(z.0)
                );
            }
            let late: Vec<_> = inside
                .iter()
                .filter(|(t, c)| offset(*t) > deadline && !is_zero(c))
                .collect();
            assert!(late.is_empty(), "{what}: {segment:?}: commands: {late:?}");
            let zeros = inside.iter().filter(|(_, c)| is_zero(c)).count();
            assert!(zeros <= 1, "{what}: {segment:?}: {zeros} zeros: {inside:?}");
        } else if segment == Segment::Valid && length >= 1.0 {
            let resumed = inside
                .iter()
                .any(|(t, c)| offset(*t) > deadline && !is_zero(c));
            assert!(resumed, "{what}: no command in a valid segment: {inside:?}");
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_published_command_is_limited_and_refused_inputs_stop_the_robot() {
    let seed: u64 = std::env::var("CAMRL_LIVE_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20261223);
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut rig = Rig::start(DOMAIN, &fast(&[]));
    let cmds = rig.cmd_vel();
    let publishers = Publishers {
        odom: rig.peer.publisher("/odom", &qos::SENSOR_DATA),
        humans: rig.peer.publisher("/humans", &qos::SENSOR_DATA),
        goal: rig.peer.publisher("/goal_pose", &qos::RELIABLE),
    };
    rig.peer.spin();
    // Discovery first: valid inputs until the node commands.
    let t0 = Instant::now();
    while cmds.since(t0).iter().all(|(_, c)| is_zero(c)) {
        assert!(t0.elapsed() < Duration::from_secs(10), "no command at all");
        publishers.publish(Segment::Valid);
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    for k in 0..SEQUENCES {
        let plan = sequence(&mut rng);
        let mut spans = Vec::new();
        for &(segment, seconds) in &plan {
            let start = Instant::now();
            while start.elapsed().as_secs_f64() < seconds {
                publishers.publish(segment);
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
            spans.push((segment, start, Instant::now()));
        }
        let what = format!("seed {seed}, sequence {k}: {plan:?}");
        // The limits over everything since the node started (it starts from rest).
        check(&cmds.all(), &spans, &what);
    }
    assert!(rig.nav.is_running());
    drop(publishers);
    rig.stop().await;
}
