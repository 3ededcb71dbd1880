//! Faults over loopback DDS around an in-process `camrl_nav` (`policy: orca`, decisions every
//! 0.1 s, inputs stale after 0.3 s): odometry or humans alone stopping and coming back; the
//! node started before any publisher (a peer joining late); the publishing participant
//! vanishing (a killed simulator) and a new one appearing (its restart). Each time the robot
//! gets exactly one zero within `input_timeout` + one period (+ delivery slack), then nothing,
//! ERROR diagnostics naming the input, and commands again once inputs are back. Domain ids
//! 44–46; every wait bounded (`WAIT`).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use camrl::ros::msgs::builtin_interfaces::Time;
use camrl::ros::msgs::camrl_msgs::TrackedHumanArray;
use camrl::ros::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus};
use camrl::ros::msgs::geometry_msgs::{PoseStamped, Twist};
use camrl::ros::msgs::nav_msgs::Odometry;
use camrl::ros::qos;
use tokio::task::JoinHandle;

use super::harness::{
    count_nonzero, fast, goal, humans, is_zero, odometry, Collected, Peer, Rig, Scene, SLACK,
};

/// `input_timeout` + `control_period` of [`fast`], s: the latest a zero may come after the
/// last input, before delivery slack.
const DEADLINE: f64 = 0.3 + 0.1;

/// Publishes the crossing scene every 50 ms, each input switchable on its own.
struct Inputs {
    odom: Arc<AtomicBool>,
    humans: Arc<AtomicBool>,
    task: JoinHandle<()>,
}

impl Inputs {
    fn start(peer: &mut Peer) -> Self {
        let odom_pub = peer.publisher::<Odometry>("/odom", &qos::SENSOR_DATA);
        let humans_pub = peer.publisher::<TrackedHumanArray>("/humans", &qos::SENSOR_DATA);
        let goal_pub = peer.publisher::<PoseStamped>("/goal_pose", &qos::RELIABLE);
        let odom = Arc::new(AtomicBool::new(true));
        let humans_on = Arc::new(AtomicBool::new(true));
        let (o, h) = (Arc::clone(&odom), Arc::clone(&humans_on));
        let scene = Scene::crossing();
        let task = tokio::spawn(async move {
            loop {
                let now = Time::now_system();
                let _ = goal_pub.publish(goal(now, scene.goal));
                if h.load(Ordering::Relaxed) {
                    let _ = humans_pub.publish(humans(now, &scene));
                }
                if o.load(Ordering::Relaxed) {
                    let _ = odom_pub.publish(odometry(now, scene.robot));
                }
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        });
        Inputs {
            odom,
            humans: humans_on,
            task,
        }
    }
}

impl Drop for Inputs {
    fn drop(&mut self) {
        self.task.abort();
    }
}

/// After `since`: exactly one zero, within [`DEADLINE`] + slack, and nothing after it
/// (observed for 1.2 s).
async fn assert_one_zero_then_silence(cmds: &Collected<Twist>, since: Instant, what: &str) {
    tokio::time::sleep(Duration::from_millis(1200)).await;
    let after = cmds.since(since);
    let zeros: Vec<_> = after.iter().filter(|(_, t)| is_zero(t)).collect();
    assert_eq!(zeros.len(), 1, "{what}: want exactly one zero: {after:?}");
    let at = zeros[0].0.duration_since(since).as_secs_f64();
    assert!(at <= DEADLINE + SLACK, "{what}: zero after {at:.3} s");
    let last = after.last().map(|(t, _)| *t);
    assert_eq!(
        last,
        Some(zeros[0].0),
        "{what}: something followed the zero: {after:?}"
    );
}

/// Some diagnostics since `since` are ERROR and say `needle`.
fn error_says(diags: &Collected<DiagnosticArray>, since: Instant, needle: &str) -> bool {
    diags.since(since).iter().any(|(_, a)| {
        a.status
            .iter()
            .any(|s| s.level == DiagnosticStatus::ERROR && s.message.contains(needle))
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn odometry_or_humans_stopping_alone_stops_the_robot_and_it_recovers() {
    const DOMAIN: u16 = 44;
    let mut rig = Rig::start(DOMAIN, &fast(&[]));
    let cmds = rig.cmd_vel();
    let diags = rig.diagnostics();
    let inputs = Inputs::start(&mut rig.peer);
    rig.peer.spin();
    let t0 = Instant::now();
    assert!(
        cmds.wait_since(t0, |c| count_nonzero(c) >= 3).await,
        "no commands while fed"
    );
    for (name, switch) in [("odom", &inputs.odom), ("humans", &inputs.humans)] {
        let stopped = Instant::now();
        switch.store(false, Ordering::Relaxed);
        assert_one_zero_then_silence(&cmds, stopped, name).await;
        assert!(
            error_says(&diags, stopped, &format!("{name} is stale")),
            "{name}: no ERROR diagnostics saying it is stale: {:?}",
            diags.since(stopped).last()
        );
        let back = Instant::now();
        switch.store(true, Ordering::Relaxed);
        assert!(
            cmds.wait_since(back, |c| count_nonzero(c) >= 2).await,
            "{name} back: commands did not resume"
        );
    }
    assert!(rig.nav.is_running());
    drop(inputs);
    rig.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_node_started_before_its_peers_stays_silent_then_commands_when_they_join() {
    const DOMAIN: u16 = 45;
    let mut rig = Rig::start(DOMAIN, &fast(&[]));
    let cmds = rig.cmd_vel();
    let diags = rig.diagnostics();
    rig.peer.spin();
    // No publisher for 1.5 s: no fresh command, diagnostics say what is missing.
    let t0 = Instant::now();
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let early = cmds.since(t0);
    assert_eq!(
        count_nonzero(&early),
        0,
        "commands without inputs: {early:?}"
    );
    assert!(
        diags.since(t0).iter().any(|(_, a)| a
            .status
            .iter()
            .any(|s| s.level >= DiagnosticStatus::WARN && s.message.contains("received yet"))),
        "no diagnostics about missing inputs: {:?}",
        diags.since(t0).last()
    );
    // The peers join late, on a participant of their own.
    let mut late = Peer::new(DOMAIN);
    let inputs = Inputs::start(&mut late);
    late.spin();
    let joined = Instant::now();
    assert!(
        cmds.wait_since(joined, |c| count_nonzero(c) >= 3).await,
        "no commands after the peers joined"
    );
    drop(inputs);
    late.shutdown().await;
    rig.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_vanished_publisher_stops_the_robot_and_its_restart_resumes_it() {
    const DOMAIN: u16 = 46;
    let mut rig = Rig::start(DOMAIN, &fast(&[]));
    let cmds = rig.cmd_vel();
    let diags = rig.diagnostics();
    rig.peer.spin();
    for run in 0..2 {
        // A simulator process: its own participant, publishing every input.
        let mut sim = Peer::new(DOMAIN);
        let inputs = Inputs::start(&mut sim);
        sim.spin();
        let started = Instant::now();
        assert!(
            cmds.wait_since(started, |c| count_nonzero(c) >= 3).await,
            "run {run}: no commands from the (re)started publisher"
        );
        // It vanishes: endpoints and participant gone at once.
        let gone = Instant::now();
        drop(inputs);
        sim.shutdown().await;
        assert_one_zero_then_silence(&cmds, gone, &format!("run {run}")).await;
        assert!(
            error_says(&diags, gone, "stale"),
            "run {run}: no ERROR diagnostics for stale inputs"
        );
    }
    assert!(rig.nav.is_running());
    rig.stop().await;
}
