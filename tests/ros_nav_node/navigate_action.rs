//! `camrl_nav`'s `navigate_to_pose` action server over loopback DDS, driven by a
//! ros2-client action client (`create_action_client`, Enhanced mapping) as a Nav2 client
//! would: a goal accepted, feedback with a shrinking `distance_remaining`, commands toward
//! the goal; cancel (Canceled, then a zero `cmd_vel`); a second goal that succeeds when the
//! odometry reaches it; a third replaced by a `goal_pose` message (Aborted); a goal in an
//! unknown frame (Aborted with the reason); with the lifecycle, a goal rejected while
//! unconfigured and one aborted by `deactivate`. Domains 31 and 32; every wait bounded by
//! `WAIT`.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use camrl::ros::msgs::geometry_msgs::PoseStamped;
use camrl::ros::msgs::nav2_msgs::{
    NavigateToPose, NavigateToPoseFeedback, NavigateToPoseGoal, NavigateToPoseResult,
};
use camrl::ros::{create_action_client, TopicName};
use ros2_client::action::GoalStatusEnum;
use ros2_client::ActionClient;

use super::harness::{count_nonzero, fast_one_shot_goal, goal, is_zero, Feeder, Rig, Scene, WAIT};

type Client = ActionClient<NavigateToPoseGoal, NavigateToPoseResult, NavigateToPoseFeedback>;
type GoalId = ros2_client::action::GoalId;
/// Every feedback message received, with its goal and arrival time.
type Feedbacks = Arc<Mutex<Vec<(Instant, GoalId, NavigateToPoseFeedback)>>>;

/// Collects all feedback of `client` (one reader for every goal: readers of one
/// subscription would take each other's messages).
fn collect_feedback(client: &Arc<Client>) -> Feedbacks {
    let feedbacks: Feedbacks = Arc::default();
    let (c, sink) = (Arc::clone(client), Arc::clone(&feedbacks));
    tokio::spawn(async move {
        loop {
            match c.feedback_subscription().async_take().await {
                Ok((m, _)) => {
                    sink.lock()
                        .expect("lock")
                        .push((Instant::now(), m.goal_id, m.feedback))
                }
                Err(ros2_client::ReadError::Closed) => return,
                Err(e) => eprintln!("feedback read error: {e:?}"),
            }
        }
    });
    feedbacks
}

/// The feedback of goal `id` so far.
fn feedback_of(all: &Feedbacks, id: GoalId) -> Vec<(Instant, NavigateToPoseFeedback)> {
    all.lock()
        .expect("lock")
        .iter()
        .filter(|(_, g, _)| *g == id)
        .map(|(t, _, f)| (*t, f.clone()))
        .collect()
}

/// Waits (≤ `WAIT`) for the three services of `client` to match the server's.
async fn matched(client: &Client, node: &ros2_client::Node) {
    let end = Instant::now() + WAIT;
    let slice = Duration::from_millis(200);
    for which in ["send_goal", "get_result", "cancel_goal"] {
        loop {
            let wait = async {
                match which {
                    "send_goal" => client.goal_client().wait_for_service(node).await,
                    "get_result" => client.result_client().wait_for_service(node).await,
                    _ => client.cancel_client().wait_for_service(node).await,
                }
            };
            if tokio::time::timeout(slice, wait).await.is_ok() {
                break;
            }
            assert!(
                Instant::now() < end,
                "{which} did not match within {WAIT:?}"
            );
        }
    }
}

/// Sends a goal at `pose`; asserts it is accepted; asks for its result at once (the server
/// answers the request when the goal ends).
async fn send(
    client: &Arc<Client>,
    pose: PoseStamped,
) -> (
    GoalId,
    tokio::task::JoinHandle<(GoalStatusEnum, NavigateToPoseResult)>,
) {
    let request = NavigateToPoseGoal {
        pose,
        behavior_tree: String::new(),
    };
    let (id, response) = match tokio::time::timeout(WAIT, client.async_send_goal(request)).await {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => panic!("send_goal failed: {e:?}"),
        Err(_) => panic!("no send_goal answer within {WAIT:?}"),
    };
    assert!(response.accepted, "goal rejected");
    let c = Arc::clone(client);
    let result = tokio::spawn(async move {
        match tokio::time::timeout(WAIT * 2, c.async_request_result(id)).await {
            Ok(Ok(r)) => r,
            Ok(Err(e)) => panic!("get_result failed: {e:?}"),
            Err(_) => panic!("no result within {:?}", WAIT * 2),
        }
    });
    (id, result)
}

/// The result of a goal, within `WAIT`.
async fn result_of(
    task: tokio::task::JoinHandle<(GoalStatusEnum, NavigateToPoseResult)>,
) -> (GoalStatusEnum, NavigateToPoseResult) {
    tokio::time::timeout(WAIT, task)
        .await
        .expect("result within WAIT")
        .expect("result task")
}

/// Waits (≤ `WAIT`) until `done` holds for the feedback of `id` so far.
async fn wait_feedback(
    feedbacks: &Feedbacks,
    id: GoalId,
    done: impl Fn(&[(Instant, NavigateToPoseFeedback)]) -> bool,
) -> bool {
    let end = Instant::now() + WAIT;
    loop {
        if done(&feedback_of(feedbacks, id)) {
            return true;
        }
        if Instant::now() >= end {
            return false;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

fn scene(robot: (f64, f64), publish_goal: bool) -> Scene {
    Scene {
        robot,
        humans: vec![],
        publish_goal,
        ..Scene::crossing()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn navigate_to_pose_gives_feedback_cancels_succeeds_and_aborts() {
    const DOMAIN: u16 = 31;
    // No goal_timeout: an action goal holds until reached, canceled or replaced.
    let mut rig = Rig::start(DOMAIN, &fast_one_shot_goal());
    let cmds = rig.cmd_vel();
    let name = TopicName::new("/navigate_to_pose").expect("name");
    let client = Arc::new(
        create_action_client::<NavigateToPose>(rig.peer.node(), &name).expect("action client"),
    );
    let feedbacks = collect_feedback(&client);
    // Odometry and (no) humans only: the goal comes from the action.
    let feeder = Feeder::start(&mut rig.peer, "", scene((0.0, 0.0), false));
    rig.peer.spin();
    matched(&client, rig.peer.node_ref()).await;
    // Let the feedback and status topics match too.
    tokio::time::sleep(Duration::from_millis(300)).await;
    let now = || camrl::ros::msgs::builtin_interfaces::Time::now_system();

    // (a) A goal 6 m ahead: accepted, feedback, commands forward; the robot advances
    // (odometry moved by the test) and distance_remaining shrinks.
    let t0 = Instant::now();
    let (id, result) = send(&client, goal(now(), (0.0, 6.0))).await;
    assert!(
        cmds.wait_since(t0, |c| count_nonzero(c) >= 3).await,
        "no commands for the action goal: {:?}",
        cmds.since(t0)
    );
    let forward = cmds
        .since(t0)
        .iter()
        .filter(|(_, t)| t.linear.x > 0.05)
        .count();
    assert!(forward >= 3, "not toward the goal: {:?}", cmds.since(t0));
    assert!(
        wait_feedback(&feedbacks, id, |f| f.iter().any(|(_, fb)| (fb
            .distance_remaining
            - 6.0)
            .abs()
            < 0.05))
        .await,
        "no feedback at 6 m: {:?}",
        feedback_of(&feedbacks, id).last()
    );
    feeder.set(Some(scene((0.0, 2.0), false)));
    assert!(
        wait_feedback(&feedbacks, id, |f| f.iter().any(|(_, fb)| (fb
            .distance_remaining
            - 4.0)
            .abs()
            < 0.05))
        .await,
        "distance_remaining did not shrink to 4 m: {:?}",
        feedback_of(&feedbacks, id).last()
    );
    {
        let f = feedback_of(&feedbacks, id);
        let last = &f.last().expect("feedback").1;
        assert_eq!(last.current_pose.header.frame_id, "odom");
        assert!((last.current_pose.pose.position.y - 2.0).abs() < 1e-9);
        assert!(last.navigation_time.to_nanos() > 0);
        // Feedback is rate-bounded (0.2 s): no more than one per 0.1 s on average.
        let span = f.last().expect("last").0 - f[0].0;
        assert!(
            (f.len() as f64) <= span.as_secs_f64() / 0.1 + 2.0,
            "{} feedbacks in {span:?}",
            f.len()
        );
    }

    // Cancel: Canceled, and a zero cmd_vel follows, then silence.
    let canceled_at = Instant::now();
    let response = tokio::time::timeout(
        WAIT,
        client.async_cancel_goal(id, ros2_client::builtin_interfaces::Time::ZERO),
    )
    .await
    .expect("cancel answered within WAIT")
    .expect("cancel call");
    assert_eq!(response.goals_canceling.len(), 1, "cancel not accepted");
    let (status, _) = result_of(result).await;
    assert_eq!(status, GoalStatusEnum::Canceled);
    assert!(
        cmds.wait_since(canceled_at, |c| c.iter().any(|(_, t)| is_zero(t)))
            .await,
        "no zero after the cancel: {:?}",
        cmds.since(canceled_at)
    );
    tokio::time::sleep(Duration::from_millis(500)).await;
    let after = cmds.since(canceled_at);
    let zero = after.iter().position(|(_, t)| is_zero(t)).expect("zero");
    assert!(
        after[zero..].iter().all(|(_, t)| is_zero(t)),
        "commands after the cancel's zero: {after:?}"
    );

    // (b) A goal 1 m ahead; the odometry reaches it (within goal_tolerance 0.3 m): Succeeded.
    let t1 = Instant::now();
    let (id, result) = send(&client, goal(now(), (0.0, 3.0))).await;
    assert!(
        cmds.wait_since(t1, |c| count_nonzero(c) >= 2).await,
        "no commands for the second goal"
    );
    assert!(
        wait_feedback(&feedbacks, id, |f| !f.is_empty()).await,
        "no feedback for the second goal"
    );
    feeder.set(Some(scene((0.0, 2.9), false)));
    let (status, res) = result_of(result).await;
    assert_eq!(status, GoalStatusEnum::Succeeded, "{res:?}");
    assert_eq!(res.error_code, NavigateToPoseResult::NONE);

    // (c) A goal replaced by a goal_pose message: Aborted, with the reason.
    let (_, result) = send(&client, goal(now(), (0.0, 6.0))).await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    feeder.set(Some(scene((0.0, 2.9), true)));
    let (status, res) = result_of(result).await;
    assert_eq!(status, GoalStatusEnum::Aborted, "{res:?}");
    assert!(res.error_msg.contains("goal_pose"), "{res:?}");
    feeder.set(Some(scene((0.0, 2.9), false)));

    // (d) A goal in a frame no transform reaches, and one at NaN: Aborted with the reason.
    let mut nowhere = goal(now(), (0.0, 6.0));
    nowhere.header.frame_id = "nowhere".into();
    let (_, result) = send(&client, nowhere).await;
    let (status, res) = result_of(result).await;
    assert_eq!(status, GoalStatusEnum::Aborted, "{res:?}");
    assert!(res.error_msg.contains("nowhere"), "{res:?}");
    let (_, result) = send(&client, goal(now(), (f64::NAN, 6.0))).await;
    let (status, res) = result_of(result).await;
    assert_eq!(status, GoalStatusEnum::Aborted, "{res:?}");
    assert!(res.error_msg.contains("invalid goal"), "{res:?}");

    assert!(rig.nav.is_running());
    drop(feeder);
    drop(client);
    rig.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn navigate_to_pose_is_rejected_while_inactive_and_aborted_by_deactivate() {
    use super::harness::b;
    use super::lifecycle::{
        call, client as service_client, matched as service_matched, transition,
    };
    use camrl::ros::msgs::lifecycle_msgs::{ChangeState, Transition};
    const DOMAIN: u16 = 32;
    let mut overrides = fast_one_shot_goal();
    overrides.push(("autostart", b(false)));
    let mut rig = Rig::start(DOMAIN, &overrides);
    let cmds = rig.cmd_vel();
    let change = service_client::<ChangeState>(&mut rig, "change_state");
    let name = TopicName::new("/navigate_to_pose").expect("name");
    let client = Arc::new(
        create_action_client::<NavigateToPose>(rig.peer.node(), &name).expect("action client"),
    );
    let feeder = Feeder::start(&mut rig.peer, "", scene((0.0, 0.0), false));
    rig.peer.spin();
    matched(&client, rig.peer.node_ref()).await;
    service_matched::<ChangeState>(&change, rig.peer.node_ref(), Instant::now() + WAIT).await;
    let now = || camrl::ros::msgs::builtin_interfaces::Time::now_system();

    // Unconfigured: the goal is rejected.
    let request = NavigateToPoseGoal {
        pose: goal(now(), (0.0, 6.0)),
        behavior_tree: String::new(),
    };
    let (_, response) = tokio::time::timeout(WAIT, client.async_send_goal(request))
        .await
        .expect("send_goal answered within WAIT")
        .expect("send_goal");
    assert!(!response.accepted, "a goal accepted while unconfigured");

    // Configure + activate: accepted, commands.
    for t in [
        Transition::TRANSITION_CONFIGURE,
        Transition::TRANSITION_ACTIVATE,
    ] {
        assert!(
            call::<ChangeState>(&change, transition(t, ""))
                .await
                .success
        );
    }
    // The activation reaches the control thread (and the server's gate) after its reply.
    tokio::time::sleep(Duration::from_millis(200)).await;
    let t0 = Instant::now();
    let (_, result) = send(&client, goal(now(), (0.0, 6.0))).await;
    assert!(
        cmds.wait_since(t0, |c| count_nonzero(c) >= 2).await,
        "no commands for the action goal once active"
    );

    // Deactivate: aborted with the reason, and one zero.
    let off = Instant::now();
    assert!(
        call::<ChangeState>(&change, transition(Transition::TRANSITION_DEACTIVATE, ""))
            .await
            .success
    );
    let (status, res) = result_of(result).await;
    assert_eq!(status, GoalStatusEnum::Aborted, "{res:?}");
    assert!(res.error_msg.contains("deactivated"), "{res:?}");
    assert!(
        cmds.wait_since(off, |c| c.iter().any(|(_, t)| is_zero(t)))
            .await,
        "no zero on deactivate"
    );
    drop(feeder);
    drop(client);
    rig.stop().await;
}
