//! `~/follow_joint_trajectory` (`control_msgs/action/FollowJointTrajectory`) and
//! `~/controller_state` (`control_msgs/msg/JointTrajectoryControllerState`), served by the
//! `mpc-action` thread over the controller's trajectory API
//! ([`TrajectoryHandle`](mpc_controller::TrajectoryHandle)), as joint_trajectory_controller
//! serves them:
//!
//! - **Goal**: refused (`accepted: false`) while the controller is not active (no joint
//!   state yet, activation failed, deactivated), as joint_trajectory_controller refuses goals
//!   while inactive; stale joint states only pause the control loop and do not refuse. A
//!   goal the controller cannot take (unknown joint, wrong lengths, a NaN, a trajectory in the
//!   past, a bad tolerance, a multi-DOF part) is accepted and at once aborted with the result
//!   code (`INVALID_JOINTS`, `INVALID_GOAL`, `OLD_HEADER_TIMESTAMP`) and an `error_string`
//!   naming the field: joint_trajectory_controller only refuses such a goal, without a reason.
//!   A valid goal replaces what is in force from its start time.
//! - **Preemption**: a newer goal, a `~/joint_trajectory` message or a raw `~/reference` ends
//!   the goal in force `ABORTED` with `INVALID_GOAL` ("Current goal preempted by new incoming
//!   action.").
//! - **Cancel**: the controller holds the measured positions; the goal ends `CANCELED` at once
//!   (empty result), as joint_trajectory_controller's.
//! - **End**: the controller's tolerance outcome: `SUCCEEDED` / `SUCCESSFUL`, or `ABORTED`
//!   with `PATH_TOLERANCE_VIOLATED` or `GOAL_TOLERANCE_VIOLATED` (the joint named); the
//!   result goes to every `get_result` request, also one that came before the end. A
//!   lifecycle deactivation (or cleanup, shutdown, stop) ends it `ABORTED` with
//!   `INVALID_GOAL`, as joint_trajectory_controller's deactivate does; stale joint states
//!   only pause it.
//! - **Feedback**: desired, actual and error per joint, every [`FEEDBACK_PERIOD`] while a goal
//!   executes. **`~/controller_state`**: the same values every [`POLL_PERIOD`] while the
//!   control loop runs (at most the control rate).
//!
//! The thread polls every [`POLL_PERIOD`]; it reads the real-time side's feedback wait-free
//! and never blocks the control loop. RustDDS cannot send a service reply larger than one
//! datagram (the README's known limitation): the replies here (goal response, result with its
//! `error_string`, cancel response) are far smaller; feedback and state go on topics, which
//! are not affected.

use crate::dds;
use crate::goal::{self, End, Refusal};
use crate::rosout::{node_log, NodeLog};
use crate::rt::{NodeStatus, Shared};
use log::Level;
use mpc_controller::trajectory::{TrajectoryFeedback, TrajectoryId};
use mpc_controller::TrajectoryHandle;
use mpc_msgs::{
    FollowJointTrajectoryFeedback as Feedback, FollowJointTrajectoryGoal as Goal,
    FollowJointTrajectoryResult as Res, JointTrajectoryControllerState,
};
use ros2_client::action::{
    ActionServer, ActionServerQosPolicies, GetResultRequest, GetResultResponse, SendGoalRequest,
    SendGoalResponse,
};
use ros2_client::action_msgs::{
    CancelGoalRequest, CancelGoalResponse, CancelGoalResponseEnum, GoalId, GoalInfo, GoalStatus,
    GoalStatusArray, GoalStatusEnum,
};
use ros2_client::builtin_interfaces::Time as RosTime;
use ros2_client::service::request_id::RmwRequestId;
use ros2_client::{Name, Node, Publisher};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

/// How often the thread serves requests and publishes `~/controller_state`.
pub const POLL_PERIOD: Duration = Duration::from_millis(10);
/// How often an executing goal's feedback is published (joint_trajectory_controller's
/// default `action_monitor_rate`, 20 Hz).
pub const FEEDBACK_PERIOD: Duration = Duration::from_millis(50);
/// Ended goals whose result is kept for a late `get_result` request.
const KEPT_RESULTS: usize = 16;

type Server = ActionServer<Goal, Res, Feedback>;

/// The action server and the `~/controller_state` publisher, created on the node.
pub(crate) type ActionEndpoints = (Server, Publisher<JointTrajectoryControllerState>);

/// The goal in force.
struct Active {
    info: GoalInfo,
    trajectory: TrajectoryId,
}

/// An ended goal and its result.
struct Ended {
    info: GoalInfo,
    status: GoalStatusEnum,
    result: Res,
}

/// The `mpc-action` thread's state.
pub(crate) struct ActionSide {
    server: Server,
    state: Publisher<JointTrajectoryControllerState>,
    trajectories: TrajectoryHandle,
    clock_origin: SystemTime,
    shared: Arc<Shared>,
    log: Arc<NodeLog>,
    joints: Vec<String>,
    active: Option<Active>,
    ended: Vec<Ended>,
    waiting: Vec<(RmwRequestId, GoalId)>,
    feedback: Feedback,
    state_msg: JointTrajectoryControllerState,
    last_state_time: f64,
}

/// Creates the action server and the `~/controller_state` publisher on `node`.
pub(crate) fn create(
    node: &mut Node,
    action: &Name,
    state: &Name,
    mapping: ros2_client::ServiceMapping,
) -> Result<ActionEndpoints, crate::NodeError> {
    let qos = ActionServerQosPolicies {
        goal_service: dds::service(),
        result_service: dds::service(),
        cancel_service: dds::service(),
        feedback_publisher: dds::diagnostics_writer(),
        status_publisher: dds::action_status(),
    };
    let server = node
        .create_action_server(mapping, action, &Goal::action_type_name(), qos)
        .map_err(|e| crate::NodeError::dds("the ~/follow_joint_trajectory action server", e))?;
    let topic = node
        .create_topic(
            state,
            JointTrajectoryControllerState::type_name(),
            &dds::diagnostics_writer(),
        )
        .map_err(|e| crate::NodeError::dds(format!("topic {state}"), e))?;
    let publisher = node
        .create_publisher(&topic, None)
        .map_err(|e| crate::NodeError::dds("the ~/controller_state publisher", e))?;
    Ok((server, publisher))
}

impl ActionSide {
    /// The thread's state; `joints` are the controller's, in order.
    pub(crate) fn new(
        (server, state): ActionEndpoints,
        trajectories: TrajectoryHandle,
        clock_origin: SystemTime,
        shared: Arc<Shared>,
        log: Arc<NodeLog>,
        joints: Vec<String>,
    ) -> Self {
        Self {
            server,
            state,
            trajectories,
            clock_origin,
            shared,
            log,
            joints,
            active: None,
            ended: Vec::with_capacity(KEPT_RESULTS + 1),
            waiting: Vec::new(),
            feedback: Feedback::default(),
            state_msg: JointTrajectoryControllerState::default(),
            last_state_time: f64::NAN,
        }
    }

    /// Serves until the node stops.
    pub(crate) fn run(mut self) {
        let mut next_feedback = Instant::now();
        while !self.shared.stop.load(Ordering::Acquire) {
            self.serve_requests();
            let send_feedback = Instant::now() >= next_feedback;
            if send_feedback {
                next_feedback = Instant::now() + FEEDBACK_PERIOD;
            }
            self.follow_controller(send_feedback);
            std::thread::sleep(POLL_PERIOD);
        }
        if let Some(a) = self.active.take() {
            let r = Res {
                error_code: Res::INVALID_GOAL,
                error_string: "Current goal aborted: the node stopped.".into(),
            };
            self.end(a.info, GoalStatusEnum::Aborted, r);
        }
    }

    fn serve_requests(&mut self) {
        while let Ok(Some((id, req))) = self.server.receive_goal() {
            self.on_goal(id, req);
        }
        while let Ok(Some((id, req))) = self.server.receive_cancel_request() {
            self.on_cancel(id, req);
        }
        while let Ok(Some((id, GetResultRequest { goal_id }))) =
            self.server.receive_result_request()
        {
            self.on_result_request(id, goal_id);
        }
    }

    fn on_goal(&mut self, id: RmwRequestId, req: SendGoalRequest<Goal>) {
        let status = self.shared.status();
        if !matches!(status, NodeStatus::Active | NodeStatus::Stale) {
            node_log!(
                self.log,
                Level::Warn,
                "~/follow_joint_trajectory: goal rejected: the controller is not active ({status:?})"
            );
            self.respond(id, false, RosTime::now());
            return;
        }
        let info = GoalInfo {
            goal_id: req.goal_id,
            stamp: RosTime::now(),
        };
        self.respond(id, true, info.stamp);
        let set = goal::goal_to_trajectory(&req.goal, self.clock_origin).and_then(|(t, tol)| {
            self.trajectories
                .set_trajectory_with_tolerances(&t, &tol)
                .map_err(Refusal::from)
        });
        match set {
            Ok(trajectory) => {
                if let Some(old) = self.active.take() {
                    let r = Res {
                        error_code: Res::INVALID_GOAL,
                        error_string: goal::PREEMPTED.into(),
                    };
                    self.end(old.info, GoalStatusEnum::Aborted, r);
                }
                node_log!(
                    self.log,
                    Level::Info,
                    "~/follow_joint_trajectory: goal accepted ({} points)",
                    req.goal.trajectory.points.len()
                );
                self.active = Some(Active { info, trajectory });
                self.publish_statuses();
            }
            Err(r) => {
                node_log!(
                    self.log,
                    Level::Warn,
                    "~/follow_joint_trajectory: {}",
                    r.message
                );
                let result = Res {
                    error_code: r.code,
                    error_string: r.message,
                };
                self.end(info, GoalStatusEnum::Aborted, result);
            }
        }
    }

    fn respond(&self, id: RmwRequestId, accepted: bool, stamp: RosTime) {
        let resp = SendGoalResponse { accepted, stamp };
        if let Err(e) = self.server.send_goal_response(id, resp) {
            node_log!(
                self.log,
                Level::Warn,
                "~/follow_joint_trajectory: goal response not sent: {e:?}"
            );
        }
    }

    /// Cancels the goal in force when the request names it (by id, by "all", or by a stamp
    /// after its acceptance); the controller holds the measured positions.
    fn on_cancel(&mut self, id: RmwRequestId, req: CancelGoalRequest) {
        let mut resp = CancelGoalResponse {
            return_code: CancelGoalResponseEnum::UnknownGoal,
            goals_canceling: vec![],
        };
        match requested(&req) {
            Some(wanted) => self.cancel(&wanted, &mut resp),
            None => resp.return_code = CancelGoalResponseEnum::Rejected,
        }
        if let Err(e) = self.server.send_cancel_response(id, resp) {
            node_log!(
                self.log,
                Level::Warn,
                "~/follow_joint_trajectory: cancel response not sent: {e:?}"
            );
        }
    }

    fn cancel(&mut self, wanted: &GoalInfo, resp: &mut CancelGoalResponse) {
        let matches = self.active.as_ref().is_some_and(|a| {
            let all = wanted.goal_id == GoalId::ZERO && wanted.stamp == RosTime::ZERO;
            let by_stamp = wanted.stamp != RosTime::ZERO && a.info.stamp <= wanted.stamp;
            all || wanted.goal_id == a.info.goal_id || by_stamp
        });
        if matches {
            match self.trajectories.cancel() {
                Ok(()) => {
                    let a = self.active.take().expect("matched");
                    resp.return_code = CancelGoalResponseEnum::None;
                    resp.goals_canceling.push(a.info.clone());
                    node_log!(
                        self.log,
                        Level::Info,
                        "~/follow_joint_trajectory: goal canceled, holding position"
                    );
                    self.end(a.info, GoalStatusEnum::Canceled, Res::default());
                }
                Err(e) => {
                    resp.return_code = CancelGoalResponseEnum::Rejected;
                    node_log!(
                        self.log,
                        Level::Warn,
                        "~/follow_joint_trajectory: cancel refused: {e}"
                    );
                }
            }
        } else if self.ended.iter().any(|e| e.info.goal_id == wanted.goal_id) {
            resp.return_code = CancelGoalResponseEnum::GoalTerminated;
        }
    }

    fn on_result_request(&mut self, id: RmwRequestId, goal_id: GoalId) {
        if let Some(e) = self.ended.iter().find(|e| e.info.goal_id == goal_id) {
            let resp = GetResultResponse {
                status: e.status,
                result: e.result.clone(),
            };
            self.send_result(id, resp);
        } else if self
            .active
            .as_ref()
            .is_some_and(|a| a.info.goal_id == goal_id)
        {
            self.waiting.push((id, goal_id));
        } else {
            let resp = GetResultResponse {
                status: GoalStatusEnum::Unknown,
                result: Res::default(),
            };
            self.send_result(id, resp);
        }
    }

    fn send_result(&self, id: RmwRequestId, resp: GetResultResponse<Res>) {
        if let Err(e) = self.server.send_result(id, resp) {
            node_log!(
                self.log,
                Level::Warn,
                "~/follow_joint_trajectory: result not sent: {e:?}"
            );
        }
    }

    /// Ends a goal: keeps its result, answers the requests waiting for it, publishes the
    /// statuses.
    fn end(&mut self, info: GoalInfo, status: GoalStatusEnum, result: Res) {
        let waiting = std::mem::take(&mut self.waiting);
        for (id, goal_id) in waiting {
            if goal_id == info.goal_id {
                let resp = GetResultResponse {
                    status,
                    result: result.clone(),
                };
                self.send_result(id, resp);
            } else {
                self.waiting.push((id, goal_id));
            }
        }
        self.ended.push(Ended {
            info,
            status,
            result,
        });
        if self.ended.len() > KEPT_RESULTS {
            self.ended.remove(0);
        }
        self.publish_statuses();
    }

    fn publish_statuses(&self) {
        let active = self.active.iter().map(|a| GoalStatus {
            goal_info: a.info.clone(),
            status: GoalStatusEnum::Executing,
        });
        let ended = self.ended.iter().map(|e| GoalStatus {
            goal_info: e.info.clone(),
            status: e.status,
        });
        let msg = GoalStatusArray {
            status_list: ended.chain(active).collect(),
        };
        if let Err(e) = self.server.send_goal_statuses(msg) {
            node_log!(
                self.log,
                Level::Warn,
                "~/follow_joint_trajectory: status not published: {e:?}"
            );
        }
    }

    /// Reads the controller's feedback: ends the goal in force on its outcome (or when
    /// something newer replaced it, or the node was deactivated), publishes the goal's
    /// feedback (`send_feedback`) and `~/controller_state`.
    fn follow_controller(&mut self, send_feedback: bool) {
        let mut fb = std::mem::take(&mut self.feedback);
        let mut state = std::mem::take(&mut self.state_msg);
        let (origin, joints) = (self.clock_origin, &self.joints);
        let seen = self.trajectories.with_feedback(|f| {
            let at = goal::stamp(origin, f.time);
            goal::fill_feedback(f, joints, at, &mut fb);
            goal::fill_state(f, joints, at, &mut state);
            (f.time, progress(f))
        });
        if let Some((time, progress)) = seen {
            if time != self.last_state_time {
                self.last_state_time = time;
                if let Err(e) = self.state.publish(state.clone()) {
                    node_log!(self.log, Level::Debug, "~/controller_state: {e:?}");
                }
            }
            self.follow_goal(&progress, send_feedback, &fb);
        }
        self.feedback = fb;
        self.state_msg = state;
    }

    fn follow_goal(&mut self, p: &Progress, send_feedback: bool, fb: &Feedback) {
        let Some(a) = self.active.as_ref() else {
            return;
        };
        let id = a.trajectory;
        if let Some((_, outcome)) = p.last_outcome.filter(|(i, _)| *i == id) {
            let (end, result) = goal::result_of(outcome, &self.joints);
            let info = self.active.take().expect("active").info;
            node_log!(
                self.log,
                Level::Info,
                "~/follow_joint_trajectory: goal ended {end:?}: {}",
                result.error_string
            );
            self.end(info, status_of(end), result);
        } else if p.newest.is_some_and(|n| n > id) {
            let info = self.active.take().expect("active").info;
            let r = Res {
                error_code: Res::INVALID_GOAL,
                error_string: goal::PREEMPTED.into(),
            };
            self.end(info, GoalStatusEnum::Aborted, r);
        } else if deactivated(self.shared.status()) {
            let info = self.active.take().expect("active").info;
            let r = Res {
                error_code: Res::INVALID_GOAL,
                error_string: "Current goal cancelled during deactivate transition.".into(),
            };
            self.end(info, GoalStatusEnum::Aborted, r);
        } else if send_feedback && (p.active == Some(id) || p.queued == Some(id)) {
            let goal_id = a.info.goal_id;
            if let Err(e) = self.server.send_feedback(goal_id, fb.clone()) {
                node_log!(
                    self.log,
                    Level::Debug,
                    "~/follow_joint_trajectory feedback: {e:?}"
                );
            }
        }
    }
}

/// What the feedback says about the trajectories.
struct Progress {
    active: Option<TrajectoryId>,
    queued: Option<TrajectoryId>,
    last_outcome: Option<(TrajectoryId, mpc_controller::trajectory::TrajectoryOutcome)>,
    /// The newest trajectory the real-time side knows of.
    newest: Option<TrajectoryId>,
}

fn progress(f: &TrajectoryFeedback) -> Progress {
    let newest = [f.active, f.queued, f.last_outcome.map(|(i, _)| i)]
        .into_iter()
        .flatten()
        .max();
    Progress {
        active: f.active,
        queued: f.queued,
        last_outcome: f.last_outcome,
        newest,
    }
}

/// The goal a cancel request names. ros2-client keeps `CancelGoalRequest`'s field private;
/// its serde form gives it (a few microseconds, once per cancel).
fn requested(req: &CancelGoalRequest) -> Option<GoalInfo> {
    let v = serde_json::to_value(req).ok()?;
    serde_json::from_value(v.get("goal_info")?.clone()).ok()
}

/// The node was deactivated, cleaned up or stopped (a goal in force ends); stale joint
/// states only pause the control loop, the goal goes on when they are fresh again.
fn deactivated(status: NodeStatus) -> bool {
    matches!(
        status,
        NodeStatus::Inactive
            | NodeStatus::Unconfigured
            | NodeStatus::Finalized
            | NodeStatus::Stopped
    )
}

fn status_of(end: End) -> GoalStatusEnum {
    match end {
        End::Succeeded => GoalStatusEnum::Succeeded,
        End::Aborted => GoalStatusEnum::Aborted,
        End::Canceled => GoalStatusEnum::Canceled,
    }
}
