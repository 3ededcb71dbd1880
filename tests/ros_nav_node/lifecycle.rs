//! `camrl_nav` as a managed node over loopback DDS: with `autostart: false` it starts
//! unconfigured and silent; `~/change_state` (a ros2-client service client, Enhanced
//! mapping, as rclcpp on Fast DDS) brings it up and down; `~/get_state` and the other
//! queries answer at every step; `~/transition_event` reports each step. Domain 30.

use std::time::{Duration, Instant};

use camrl::ros::msgs::diagnostic_msgs::DiagnosticArray;
use camrl::ros::msgs::lifecycle_msgs::{
    ChangeState, ChangeStateRequest, EmptyRequest, GetAvailableStates, GetAvailableTransitions,
    GetState, Transition, TransitionEvent,
};
use camrl::ros::{create_client, qos, RosService, TopicName};
use ros2_client::Client;

use super::harness::{b, count_nonzero, fast, is_zero, Collected, Feeder, Rig, Scene, WAIT};

pub(super) type ClientOf<S> = Client<<S as RosService>::Request, <S as RosService>::Response>;

pub(super) fn client<S: RosService>(rig: &mut Rig, name: &str) -> ClientOf<S> {
    let name = TopicName::new(&format!("/camrl_nav/{name}")).expect("name");
    create_client::<S>(rig.peer.node(), &name, &qos::SERVICES).expect("client")
}

/// One call, answered within `WAIT`.
pub(super) async fn call<S: RosService>(client: &ClientOf<S>, request: S::Request) -> S::Response {
    match tokio::time::timeout(WAIT, client.async_call_service(request)).await {
        Ok(Ok(response)) => response,
        Ok(Err(e)) => panic!("{}: call failed: {e:?}", S::NAME),
        Err(_) => panic!("{}: no answer within {WAIT:?}", S::NAME),
    }
}

/// Waits (until `end`) for `client`'s request and reply topics to match the node's.
/// `wait_for_service` is retried in short slices: concurrent waits of one node share its
/// status events, and a wait created after the match returns at once.
pub(super) async fn matched<S: RosService>(
    client: &ClientOf<S>,
    node: &ros2_client::Node,
    end: Instant,
) {
    while Instant::now() < end {
        let slice = Duration::from_millis(200);
        if tokio::time::timeout(slice, client.wait_for_service(node))
            .await
            .is_ok()
        {
            return;
        }
    }
    panic!("{}: the service did not match within {WAIT:?}", S::NAME);
}

pub(super) fn transition(id: u8, label: &str) -> ChangeStateRequest {
    ChangeStateRequest {
        transition: Transition {
            id,
            label: label.into(),
        },
    }
}

fn value(a: &DiagnosticArray, key: &str) -> Option<String> {
    a.status[0]
        .values
        .iter()
        .find(|kv| kv.key == key)
        .map(|kv| kv.value.clone())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_managed_node_is_silent_until_activated_and_sends_one_zero_when_deactivated() {
    const DOMAIN: u16 = 30;
    let mut rig = Rig::start(DOMAIN, &fast(&[("autostart", b(false))]));
    let cmds = rig.cmd_vel();
    let diags = rig.diagnostics();
    let events = Collected::start(
        rig.peer
            .subscription::<TransitionEvent>("/camrl_nav/transition_event", &qos::SERVICES),
    );
    let change = client::<ChangeState>(&mut rig, "change_state");
    let get = client::<GetState>(&mut rig, "get_state");
    let states = client::<GetAvailableStates>(&mut rig, "get_available_states");
    let available = client::<GetAvailableTransitions>(&mut rig, "get_available_transitions");
    let graph = client::<GetAvailableTransitions>(&mut rig, "get_transition_graph");
    let feeder = Feeder::start(&mut rig.peer, "", Scene::crossing());
    rig.peer.spin();
    let node = rig.peer.node_ref();
    let end = Instant::now() + WAIT;
    matched::<ChangeState>(&change, node, end).await;
    matched::<GetState>(&get, node, end).await;
    matched::<GetAvailableStates>(&states, node, end).await;
    matched::<GetAvailableTransitions>(&available, node, end).await;
    matched::<GetAvailableTransitions>(&graph, node, end).await;
    // Our side matched; give the node's reply writers the same (discovery ≈ 120 ms).
    tokio::time::sleep(Duration::from_millis(500)).await;
    let state = |s: camrl::ros::msgs::lifecycle_msgs::GetStateResponse| {
        (s.current_state.id, s.current_state.label)
    };

    // Unconfigured: the navigator decides (healthy inputs), nothing is published.
    assert_eq!(
        state(call::<GetState>(&get, EmptyRequest::default()).await),
        (1, "unconfigured".into())
    );
    let t0 = Instant::now();
    assert!(
        diags
            .wait_since(t0, |d| d.iter().any(|(_, a)| {
                value(a, "state").as_deref() == Some("inactive")
                    && value(a, "reason").as_deref() == Some("none")
                    && value(a, "commands_enabled").as_deref() == Some("false")
                    && a.status[0].message.starts_with("inactive (lifecycle)")
            }))
            .await,
        "no diagnostics of a healthy, inactive node: {:?}",
        diags.all().last()
    );
    tokio::time::sleep(Duration::from_millis(800)).await;
    assert_eq!(
        cmds.all().len(),
        0,
        "cmd_vel while unconfigured: {:?}",
        cmds.all()
    );
    let from_unconfigured =
        call::<GetAvailableTransitions>(&available, EmptyRequest::default()).await;
    let ids: Vec<u8> = from_unconfigured
        .available_transitions
        .iter()
        .map(|d| d.transition.id)
        .collect();
    assert_eq!(ids, [1, 5], "configure, shutdown");
    let all = call::<GetAvailableStates>(&states, EmptyRequest::default()).await;
    let labels: Vec<&str> = all
        .available_states
        .iter()
        .map(|s| s.label.as_str())
        .collect();
    assert_eq!(
        labels[..5],
        ["unknown", "unconfigured", "inactive", "active", "finalized"]
    );
    assert_eq!(all.available_states.len(), 11);
    let g = call::<GetAvailableTransitions>(&graph, EmptyRequest::default()).await;
    assert_eq!(g.available_transitions.len(), 25);

    // Not from here: refused, nothing changes.
    assert!(
        !call::<ChangeState>(&change, transition(Transition::TRANSITION_ACTIVATE, ""))
            .await
            .success
    );
    assert_eq!(
        state(call::<GetState>(&get, EmptyRequest::default()).await).0,
        1
    );

    // configure (by id): inactive, still silent.
    assert!(
        call::<ChangeState>(&change, transition(Transition::TRANSITION_CONFIGURE, ""))
            .await
            .success
    );
    assert_eq!(
        state(call::<GetState>(&get, EmptyRequest::default()).await),
        (2, "inactive".into())
    );
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert_eq!(
        cmds.all().len(),
        0,
        "cmd_vel while inactive: {:?}",
        cmds.all()
    );

    // activate (by label, id 0 as `ros2 service call` sends it): commands.
    let activated = Instant::now();
    assert!(
        call::<ChangeState>(&change, transition(0, "activate"))
            .await
            .success
    );
    assert_eq!(
        state(call::<GetState>(&get, EmptyRequest::default()).await),
        (3, "active".into())
    );
    assert_eq!(rig.nav.lifecycle_state().label(), "active");
    assert!(
        cmds.wait_since(activated, |c| count_nonzero(c) >= 3).await,
        "no commands once active: {:?}",
        cmds.all()
    );
    assert!(
        diags
            .wait_since(activated, |d| d.iter().any(|(_, a)| {
                value(a, "state").as_deref() == Some("commanding")
                    && value(a, "commands_enabled").as_deref() == Some("true")
            }))
            .await,
        "no diagnostics of an active, commanding node"
    );
    assert!(
        cmds.all().iter().all(|(_, t)| !is_zero(t)),
        "a zero before deactivation: {:?}",
        cmds.all()
    );

    // deactivate: one zero, then nothing while the inputs stay healthy.
    let deactivated = Instant::now();
    assert!(
        call::<ChangeState>(&change, transition(Transition::TRANSITION_DEACTIVATE, ""))
            .await
            .success
    );
    assert_eq!(
        state(call::<GetState>(&get, EmptyRequest::default()).await),
        (2, "inactive".into())
    );
    tokio::time::sleep(Duration::from_millis(1000)).await;
    let after = cmds.since(deactivated);
    let zeros: Vec<_> = after.iter().filter(|(_, t)| is_zero(t)).collect();
    assert_eq!(zeros.len(), 1, "want exactly one zero: {after:?}");
    assert_eq!(
        after.last().map(|(at, _)| *at),
        Some(zeros[0].0),
        "nothing after the zero: {after:?}"
    );
    assert!(
        count_nonzero(&after) <= 1,
        "commands in flight at most one period: {after:?}"
    );

    // shutdown (by label: transition 6 from inactive): finalized, with a zero.
    let shut = Instant::now();
    assert!(
        call::<ChangeState>(&change, transition(0, "shutdown"))
            .await
            .success
    );
    assert_eq!(
        state(call::<GetState>(&get, EmptyRequest::default()).await),
        (4, "finalized".into())
    );
    assert!(
        cmds.wait_since(shut, |c| c.iter().filter(|(_, t)| is_zero(t)).count() == 1)
            .await,
        "no zero at shutdown"
    );
    let none_left = call::<GetAvailableTransitions>(&available, EmptyRequest::default()).await;
    assert!(none_left.available_transitions.is_empty());
    assert!(
        !call::<ChangeState>(&change, transition(0, "configure"))
            .await
            .success
    );

    // Every step on ~/transition_event, in order.
    let steps = |e: &[(Instant, TransitionEvent)]| -> Vec<(u8, u8, u8)> {
        e.iter()
            .map(|(_, e)| (e.transition.id, e.start_state.id, e.goal_state.id))
            .collect()
    };
    let want = [
        (1, 1, 10),
        (10, 10, 2),
        (3, 2, 13),
        (30, 13, 3),
        (4, 3, 14),
        (40, 14, 2),
        (6, 2, 12),
        (50, 12, 4),
    ];
    assert!(
        events.wait_since(t0, |e| e.len() >= want.len()).await,
        "transition events: {:?}",
        steps(&events.all())
    );
    assert_eq!(steps(&events.all()), want);
    assert!(
        rig.nav.is_running(),
        "finalized, the node still answers (until SIGTERM)"
    );
    drop(feeder);
    // SIGINT/SIGTERM's final zero goes out in any state, finalized included.
    let stopping = Instant::now();
    rig.stop().await;
    let last = cmds.since(stopping);
    assert!(
        !last.is_empty() && last.iter().all(|(_, t)| is_zero(t)),
        "want the final zero after shutdown: {last:?}"
    );
}
