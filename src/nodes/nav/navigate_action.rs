//! The `navigate_to_pose` action server of `camrl_nav` (`nav2_msgs/action/NavigateToPose`):
//! the DDS side of Nav2's "drive to this pose" interface, beside the `goal_pose` topic.
//!
//! One async task owns `ros2-client`'s [`AsyncActionServer`] and does only the protocol; what
//! a goal *means* is the control thread's (`control/action_goal.rs`), so the action and the
//! topic share one goal path:
//! 1. a new goal is rejected while the node is not `active` (lifecycle), as Nav2's servers
//!    do; otherwise accepted, set executing, numbered ([`ActionGoalId`]) and handed to the
//!    control thread as [`Event::ActionGoal`], converted exactly as a `goal_pose` message
//!    (`inputs.rs`: position, stamp, frame);
//! 2. a cancel request is accepted for the goals this task still runs and passed on as
//!    [`Event::ActionCancel`];
//! 3. the control thread answers with [`ActionUpdate`]s: feedback (published at once) and
//!    the end of a goal (succeeded, aborted, canceled), whose result is sent as soon as the
//!    client asks for it;
//! 4. when the control thread is gone (shutdown: it ends the active goal first) the task
//!    delivers the pending results, bounded by [`SHUTDOWN_RESULTS`], and ends.
//!
//! Why results go through their own tasks: `ros2-client`'s `send_result_response` waits
//! until the client's `get_result` request arrives; run inline it would stall new goals and
//! cancels. Each waits at most [`RESULT_TIMEOUT`] (rcl_action's default result timeout).
//! Two such waits can take each other's request (the crate reads them from one stream and
//! buffers only those it reads): every wait is retried each [`RESULT_RETRY`], which looks at
//! that buffer again.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ros2_client::action::{ExecutingGoalHandle, GoalEndStatus, GoalError};
use ros2_client::AsyncActionServer;
use tokio::sync::mpsc::UnboundedReceiver;
use tokio::task::JoinSet;

use super::control::Event;
use super::inputs::goal_input;
use super::throttle::{LogThrottle, LOG_PERIOD};
use crate::ros::msgs::nav2_msgs::{
    NavigateToPoseFeedback, NavigateToPoseGoal, NavigateToPoseResult,
};

/// The action server of `NavigateToPose`, as `ros2-client` types it.
pub(super) type NavigateServer =
    AsyncActionServer<NavigateToPoseGoal, NavigateToPoseResult, NavigateToPoseFeedback>;

type Handle = ExecutingGoalHandle<NavigateToPoseGoal>;

/// How long a result waits for the client's `get_result` request (rcl_action's default
/// `result_timeout`, 15 min).
pub(super) const RESULT_TIMEOUT: Duration = Duration::from_secs(900);

/// How often a waiting result looks again for a request another wait took.
const RESULT_RETRY: Duration = Duration::from_secs(1);

/// How long the task stays after the control thread ended, to deliver pending results.
pub(super) const SHUTDOWN_RESULTS: Duration = Duration::from_secs(1);

/// How long a goal or cancel waits for room in the control thread's queue.
const HANDOVER_TIMEOUT: Duration = Duration::from_secs(1);

/// A goal of the action, numbered by this task in order of acceptance: the control thread
/// never sees DDS goal ids.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(in crate::nodes::nav) struct ActionGoalId(pub u64);

impl std::fmt::Display for ActionGoalId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "NavigateToPose goal #{}", self.0)
    }
}

/// How a goal ended, as the control thread decided.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(in crate::nodes::nav) enum GoalEnd {
    /// The robot reached it.
    Succeeded,
    /// The node gave it up (why): preempted, replaced, deactivated, shut down, invalid.
    Aborted(String),
    /// A cancel request ended it.
    Canceled,
}

impl GoalEnd {
    /// The action status and result message of this end.
    pub(in crate::nodes::nav) fn status_and_result(&self) -> (GoalEndStatus, NavigateToPoseResult) {
        match self {
            GoalEnd::Succeeded => (GoalEndStatus::Succeeded, NavigateToPoseResult::default()),
            GoalEnd::Canceled => (GoalEndStatus::Canceled, NavigateToPoseResult::default()),
            GoalEnd::Aborted(why) => (
                GoalEndStatus::Aborted,
                NavigateToPoseResult {
                    error_code: NavigateToPoseResult::UNKNOWN,
                    error_msg: why.clone(),
                },
            ),
        }
    }
}

/// What the control thread tells the action server task.
#[derive(Debug)]
pub(in crate::nodes::nav) enum ActionUpdate {
    /// Progress of the running goal.
    Feedback {
        /// The goal.
        id: ActionGoalId,
        /// Its feedback.
        feedback: Box<NavigateToPoseFeedback>,
    },
    /// The goal ended.
    Finished {
        /// The goal.
        id: ActionGoalId,
        /// How.
        end: GoalEnd,
    },
}

/// Serves `server` until the control thread is gone (see the module docs). `enabled` is
/// whether the node is `active` (goals are rejected while it is not); `epoch` the steady
/// clock's origin, shared with the subscription tasks.
pub(super) async fn serve(
    server: Arc<NavigateServer>,
    events: SyncSender<Event>,
    mut updates: UnboundedReceiver<ActionUpdate>,
    enabled: Arc<AtomicBool>,
    epoch: Instant,
) {
    let mut next = 0u64;
    let mut running: HashMap<ActionGoalId, Handle> = HashMap::new();
    let mut results = JoinSet::new();
    let mut throttle = LogThrottle::new(LOG_PERIOD);
    loop {
        tokio::select! {
            new = server.receive_new_goal() => {
                let handle = match new {
                    Ok(handle) => handle,
                    Err(e) => {
                        if let Some(n) = throttle.allow("goal_read") {
                            log::warn!("camrl_nav: navigate_to_pose: cannot read a goal: {e:?} ({n} more suppressed)");
                        }
                        tokio::time::sleep(Duration::from_millis(50)).await;
                        continue;
                    }
                };
                let Some(goal) = server.get_new_goal(handle.clone()) else {
                    continue;
                };
                let received = epoch.elapsed().as_secs_f64();
                if !enabled.load(Ordering::Acquire) {
                    log::info!("camrl_nav: navigate_to_pose: goal rejected: the node is not active");
                    if let Err(e) = server.reject_goal(handle).await {
                        log::warn!("camrl_nav: navigate_to_pose: cannot reject a goal: {e:?}");
                    }
                    continue;
                }
                let executing = match server.accept_goal(handle).await {
                    Ok(accepted) => server.start_executing_goal(accepted).await,
                    Err(e) => Err(e),
                };
                let executing = match executing {
                    Ok(h) => h,
                    Err(e) => {
                        log::warn!("camrl_nav: navigate_to_pose: cannot accept a goal: {e:?}");
                        continue;
                    }
                };
                let id = ActionGoalId(next);
                next += 1;
                let p = &goal.pose.pose.position;
                log::info!(
                    "camrl_nav: {id} accepted: ({:.3}, {:.3}) in {:?}",
                    p.x, p.y, goal.pose.header.frame_id
                );
                running.insert(id, executing.clone());
                let event = Event::ActionGoal {
                    id,
                    input: goal_input(&goal.pose),
                    frame: goal.pose.header.frame_id,
                    received,
                };
                if let Err(why) = hand_over(&events, event).await {
                    running.remove(&id);
                    let end = GoalEnd::Aborted(format!("camrl_nav cannot take the goal: {why}"));
                    results.spawn(send_result(Arc::clone(&server), id, executing, end));
                }
            }
            cancel = server.receive_cancel_request() => {
                let cancel = match cancel {
                    Ok(c) => c,
                    Err(e) => {
                        if let Some(n) = throttle.allow("cancel_read") {
                            log::warn!("camrl_nav: navigate_to_pose: cannot read a cancel request: {e:?} ({n} more suppressed)");
                        }
                        tokio::time::sleep(Duration::from_millis(50)).await;
                        continue;
                    }
                };
                let canceling: Vec<(ActionGoalId, Handle)> = running
                    .iter()
                    .filter(|(_, h)| cancel.contains_goal(&h.goal_id()))
                    .map(|(id, h)| (*id, h.clone()))
                    .collect();
                if let Err(e) = server
                    .respond_to_cancel_requests(&cancel, canceling.iter().map(|(_, h)| h.goal_id()))
                    .await
                {
                    log::warn!("camrl_nav: navigate_to_pose: cannot answer a cancel request: {e:?}");
                }
                for (id, handle) in canceling {
                    log::info!("camrl_nav: {id}: cancel requested");
                    if let Err(why) = hand_over(&events, Event::ActionCancel { id }).await {
                        // The control thread is gone: it cannot drive, the goal is over.
                        running.remove(&id);
                        let end = GoalEnd::Aborted(format!("camrl_nav cannot cancel: {why}"));
                        results.spawn(send_result(Arc::clone(&server), id, handle, end));
                    }
                }
            }
            update = updates.recv() => match update {
                Some(ActionUpdate::Feedback { id, feedback }) => {
                    let Some(handle) = running.get(&id) else { continue };
                    if let Err(e) = server.publish_feedback(handle.clone(), *feedback).await {
                        if let Some(n) = throttle.allow("feedback") {
                            log::warn!("camrl_nav: {id}: cannot publish feedback: {} ({n} more suppressed)", goal_error(&e));
                        }
                    }
                }
                Some(ActionUpdate::Finished { id, end }) => {
                    if let Some(handle) = running.remove(&id) {
                        log::info!("camrl_nav: {id} {}", describe(&end));
                        results.spawn(send_result(Arc::clone(&server), id, handle, end));
                    }
                }
                None => break,
            },
            Some(_) = results.join_next(), if !results.is_empty() => {}
        }
    }
    // The control thread ended (it finished the running goal first): deliver what is pending.
    let drain = async { while results.join_next().await.is_some() {} };
    if tokio::time::timeout(SHUTDOWN_RESULTS, drain).await.is_err() {
        log::warn!("camrl_nav: navigate_to_pose: results still unclaimed at shutdown");
    }
}

fn describe(end: &GoalEnd) -> String {
    match end {
        GoalEnd::Succeeded => "succeeded".into(),
        GoalEnd::Canceled => "canceled".into(),
        GoalEnd::Aborted(why) => format!("aborted: {why}"),
    }
}

fn goal_error<T: std::fmt::Debug>(e: &GoalError<T>) -> String {
    match e {
        GoalError::NoSuchGoal => "no such goal".into(),
        GoalError::WrongGoalState => "goal in the wrong state".into(),
        GoalError::DDSReadError(e) => format!("DDS read: {e:?}"),
        GoalError::DDSWriteError(e) => format!("DDS write: {e:?}"),
    }
}

/// Hands `event` to the control thread, waiting up to [`HANDOVER_TIMEOUT`] for room in its
/// queue (it drains quickly: a goal must not be lost to a burst of sensor messages).
async fn hand_over(events: &SyncSender<Event>, mut event: Event) -> Result<(), &'static str> {
    let start = Instant::now();
    loop {
        match events.try_send(event) {
            Ok(()) => return Ok(()),
            Err(TrySendError::Disconnected(_)) => return Err("the control thread is gone"),
            Err(TrySendError::Full(back)) => {
                if start.elapsed() >= HANDOVER_TIMEOUT {
                    return Err("the control thread is busy");
                }
                event = back;
                tokio::time::sleep(Duration::from_millis(5)).await;
            }
        }
    }
}

/// Sends the result of `id` once its client asks for it (see the module docs), for at most
/// [`RESULT_TIMEOUT`].
async fn send_result(server: Arc<NavigateServer>, id: ActionGoalId, handle: Handle, end: GoalEnd) {
    let (status, result) = end.status_and_result();
    let start = Instant::now();
    loop {
        let attempt = server.send_result_response(handle.clone(), status, result.clone());
        match tokio::time::timeout(RESULT_RETRY, attempt).await {
            Ok(Ok(())) => return,
            Ok(Err(e)) => {
                log::warn!(
                    "camrl_nav: {id}: cannot send the result: {}",
                    goal_error(&e)
                );
                return;
            }
            Err(_) if start.elapsed() >= RESULT_TIMEOUT => {
                log::warn!(
                    "camrl_nav: {id}: no client asked for the result within {} s; dropped",
                    RESULT_TIMEOUT.as_secs()
                );
                return;
            }
            Err(_) => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_map_to_nav2_statuses_and_results() {
        let (status, result) = GoalEnd::Succeeded.status_and_result();
        assert_eq!(status, GoalEndStatus::Succeeded);
        assert_eq!(result.error_code, NavigateToPoseResult::NONE);
        assert!(result.error_msg.is_empty());
        let (status, result) = GoalEnd::Canceled.status_and_result();
        assert_eq!(status, GoalEndStatus::Canceled);
        assert_eq!(result.error_code, NavigateToPoseResult::NONE);
        let (status, result) = GoalEnd::Aborted("preempted".into()).status_and_result();
        assert_eq!(status, GoalEndStatus::Aborted);
        assert_eq!(result.error_code, NavigateToPoseResult::UNKNOWN);
        assert_eq!(result.error_msg, "preempted");
    }

    #[tokio::test]
    async fn a_goal_waits_for_room_in_the_queue_and_fails_when_the_thread_is_gone() {
        let (tx, rx) = std::sync::mpsc::sync_channel(1);
        tx.try_send(Event::Shutdown).expect("fill the queue");
        let id = ActionGoalId(0);
        // The queue is full; the "control thread" drains it a little later.
        let drain = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(50));
            let first = rx.recv().expect("first");
            let second = rx.recv().expect("second");
            (first, second)
        });
        assert_eq!(hand_over(&tx, Event::ActionCancel { id }).await, Ok(()));
        let (first, second) = drain.join().expect("drain");
        assert!(matches!(first, Event::Shutdown));
        assert!(matches!(
            second,
            Event::ActionCancel {
                id: ActionGoalId(0)
            }
        ));
        // The receiver is gone now.
        assert_eq!(
            hand_over(&tx, Event::ActionCancel { id }).await,
            Err("the control thread is gone")
        );
    }
}
