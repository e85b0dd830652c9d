//! What the `~/follow_joint_trajectory` action makes of a `FollowJointTrajectory` goal, of an
//! outcome and of the controller's trajectory feedback: pure conversions between the
//! `mpc-msgs` messages and the controller's trajectory API, apart from the server's DDS loop
//! ([`crate::action`]).
//!
//! - A goal becomes a [`JointTrajectory`] (the stamp onto the loop's clock, as
//!   `~/joint_trajectory` does: [`crate::trajectory`]) and [`TrajectoryTolerances`]; a goal
//!   this node cannot take is a [`Refusal`] with joint_trajectory_controller's result code
//!   (`INVALID_JOINTS`, `INVALID_GOAL`, `OLD_HEADER_TIMESTAMP`) and a message naming the field.
//! - An outcome becomes the result (code and string as joint_trajectory_controller words
//!   them) and the goal's end status.
//! - The feedback the real-time side publishes fills the action's feedback and
//!   `~/controller_state` in place (their vectors reused).

use mpc_controller::trajectory::{
    JointTolerance, JointTrajectory, TrajectoryError, TrajectoryFeedback, TrajectoryOutcome,
    TrajectoryTolerances,
};
use mpc_msgs::{
    Duration as RosDuration, FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult as Res, JointTolerance as JointToleranceMsg,
    JointTrajectoryControllerState, JointTrajectoryPoint, Time,
};
use std::time::{Duration, SystemTime};

/// Why a goal is not executed: the result code and the message of its result.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refusal {
    /// `INVALID_JOINTS`, `INVALID_GOAL` or `OLD_HEADER_TIMESTAMP`.
    pub code: i32,
    /// What is wrong, naming the field.
    pub message: String,
}

impl Refusal {
    fn invalid_goal(message: String) -> Self {
        Self {
            code: Res::INVALID_GOAL,
            message,
        }
    }
}

impl From<TrajectoryError> for Refusal {
    fn from(e: TrajectoryError) -> Self {
        Self {
            code: e.error_code().code(),
            message: e.to_string(),
        }
    }
}

/// How a goal ended, in the action's terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// `STATUS_SUCCEEDED`.
    Succeeded,
    /// `STATUS_ABORTED`.
    Aborted,
    /// `STATUS_CANCELED`.
    Canceled,
}

/// Converts a goal into the controller's trajectory and tolerances. Refused: a multi-DOF
/// trajectory or component tolerance (the controller moves single-DOF joints only,
/// `INVALID_JOINTS`), efforts, negative or unnormalised times, a negative
/// `goal_time_tolerance` (`INVALID_GOAL`). The controller validates the rest when the
/// trajectory is set (its refusals carry their own codes, [`Refusal::from`]).
pub fn goal_to_trajectory(
    goal: &FollowJointTrajectoryGoal,
    origin: SystemTime,
) -> Result<(JointTrajectory, TrajectoryTolerances), Refusal> {
    let multi = &goal.multi_dof_trajectory;
    if !multi.joint_names.is_empty() || !multi.points.is_empty() {
        return Err(Refusal {
            code: Res::INVALID_JOINTS,
            message: format!(
                "goal rejected: multi_dof_trajectory has {} joints and {} points; this controller moves single-DOF joints only, leave it empty",
                multi.joint_names.len(),
                multi.points.len()
            ),
        });
    }
    for (field, list) in [
        ("component_path_tolerance", &goal.component_path_tolerance),
        ("component_goal_tolerance", &goal.component_goal_tolerance),
    ] {
        if let Some(t) = list.first() {
            return Err(Refusal {
                code: Res::INVALID_JOINTS,
                message: format!(
                    "goal rejected: {field}[0] names multi-DOF joint `{}`; this controller has single-DOF joints only, leave {field} empty",
                    t.joint_name
                ),
            });
        }
    }
    let trajectory = crate::trajectory::trajectory_from_message(&goal.trajectory, origin)
        .map_err(Refusal::invalid_goal)?;
    let tolerances = TrajectoryTolerances {
        path: goal.path_tolerance.iter().map(tolerance).collect(),
        goal: goal.goal_tolerance.iter().map(tolerance).collect(),
        goal_time: duration("goal_time_tolerance", goal.goal_time_tolerance)?,
    };
    Ok((trajectory, tolerances))
}

fn tolerance(t: &JointToleranceMsg) -> JointTolerance {
    JointTolerance {
        name: t.name.clone(),
        position: t.position,
        velocity: t.velocity,
        acceleration: t.acceleration,
    }
}

fn duration(field: &str, d: RosDuration) -> Result<Duration, Refusal> {
    let ns = d.as_nanos();
    if ns < 0 || d.nanosec >= 1_000_000_000 {
        return Err(Refusal::invalid_goal(format!(
            "goal rejected: {field} ({} s {} ns) is negative or not normalised",
            d.sec, d.nanosec
        )));
    }
    Ok(Duration::from_nanos(ns as u64))
}

/// The end status and result of an outcome; `joints` (the controller's, in order) names the
/// joint of a violation. `Replaced` is joint_trajectory_controller's preemption (`ABORTED`,
/// `INVALID_GOAL`); `Cancelled` is `CANCELED` with an empty result, as it sends one.
pub fn result_of(outcome: TrajectoryOutcome, joints: &[String]) -> (End, Res) {
    let name = |j: usize| joints.get(j).map_or("?", String::as_str).to_owned();
    let (end, error_string) = match outcome {
        TrajectoryOutcome::Succeeded => (End::Succeeded, "Goal successfully reached!".into()),
        TrajectoryOutcome::PathToleranceViolated { joint } => (
            End::Aborted,
            format!(
                "Aborted due to path tolerance violation (joint `{}`)",
                name(joint)
            ),
        ),
        TrajectoryOutcome::GoalToleranceViolated { joint } => (
            End::Aborted,
            format!(
                "Aborted due to goal_time_tolerance exceeded (joint `{}` outside the goal tolerance)",
                name(joint)
            ),
        ),
        TrajectoryOutcome::Replaced => (End::Aborted, PREEMPTED.into()),
        TrajectoryOutcome::Cancelled => return (End::Canceled, Res::default()),
    };
    let error_code = outcome.error_code().code();
    (
        end,
        Res {
            error_code,
            error_string,
        },
    )
}

/// The result string of a goal a newer goal, trajectory or reference took over from (as
/// joint_trajectory_controller words it).
pub const PREEMPTED: &str = "Current goal preempted by new incoming action.";

/// The loop's time `t` (s since its start) as a ROS stamp (wall clock).
pub fn stamp(origin: SystemTime, t: f64) -> Time {
    let at = origin + Duration::from_secs_f64(t.max(0.0));
    Time::from_duration(
        at.duration_since(SystemTime::UNIX_EPOCH)
            .unwrap_or_default(),
    )
}

fn fill_point(p: &mut JointTrajectoryPoint, positions: &[f64], velocities: &[f64], acc: &[f64]) {
    for (v, src) in [
        (&mut p.positions, positions),
        (&mut p.velocities, velocities),
        (&mut p.accelerations, acc),
    ] {
        v.clear();
        v.extend_from_slice(src);
    }
}

/// The feedback's three points — desired (positions, velocities, accelerations), measured and
/// their difference (positions, velocities) — into `desired`, `actual`, `error`: what both the
/// action's feedback and `~/controller_state` carry.
fn fill_points(fb: &TrajectoryFeedback, [desired, actual, error]: [&mut JointTrajectoryPoint; 3]) {
    fill_point(
        desired,
        &fb.desired_positions,
        &fb.desired_velocities,
        &fb.desired_accelerations,
    );
    fill_point(actual, &fb.actual_positions, &fb.actual_velocities, &[]);
    fill_point(error, &fb.error_positions, &fb.error_velocities, &[]);
}

/// Fills `out` (the action's feedback) from the controller's feedback: desired, actual,
/// error per joint (positions, velocities; desired accelerations), stamped `stamp`.
pub fn fill_feedback(
    fb: &TrajectoryFeedback,
    joints: &[String],
    stamp: Time,
    out: &mut FollowJointTrajectoryFeedback,
) {
    out.header.stamp = stamp;
    assign_names(&mut out.joint_names, joints);
    fill_points(fb, [&mut out.desired, &mut out.actual, &mut out.error]);
}

/// Fills `out` (`~/controller_state`) as joint_trajectory_controller does: `reference` the
/// desired state, `feedback` the measured one, `error` their difference; `output` stays
/// empty (the command is on the command topic), `speed_scaling_factor` 1.
pub fn fill_state(
    fb: &TrajectoryFeedback,
    joints: &[String],
    stamp: Time,
    out: &mut JointTrajectoryControllerState,
) {
    out.header.stamp = stamp;
    assign_names(&mut out.joint_names, joints);
    fill_points(fb, [&mut out.reference, &mut out.feedback, &mut out.error]);
    out.speed_scaling_factor = 1.0;
}

/// Replaces a vector of names with `joints`, reusing its strings.
fn assign_names(out: &mut Vec<String>, joints: &[String]) {
    out.truncate(joints.len());
    for (i, j) in joints.iter().enumerate() {
        match out.get_mut(i) {
            Some(name) => name.clone_from(j),
            None => out.push(j.clone()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mpc_msgs::{JointComponentTolerance, JointTrajectory as Msg, MultiDOFJointTrajectory};

    fn goal() -> FollowJointTrajectoryGoal {
        FollowJointTrajectoryGoal {
            trajectory: Msg {
                joint_names: vec!["joint1".into()],
                points: vec![JointTrajectoryPoint {
                    positions: vec![0.5],
                    time_from_start: RosDuration { sec: 1, nanosec: 0 },
                    ..Default::default()
                }],
                ..Default::default()
            },
            goal_tolerance: vec![JointToleranceMsg {
                name: "joint1".into(),
                position: 0.01,
                velocity: -1.0,
                acceleration: 0.0,
            }],
            goal_time_tolerance: RosDuration {
                sec: 0,
                nanosec: 250_000_000,
            },
            ..Default::default()
        }
    }

    #[test]
    fn a_goal_becomes_a_trajectory_with_its_tolerances() {
        let (t, tol) = goal_to_trajectory(&goal(), SystemTime::UNIX_EPOCH).unwrap();
        assert_eq!(t.joint_names, ["joint1"]);
        assert_eq!(t.start_time, Duration::ZERO, "stamp zero: now");
        assert_eq!(tol.goal[0].position, 0.01);
        assert_eq!(tol.goal[0].velocity, -1.0);
        assert!(tol.path.is_empty());
        assert_eq!(tol.goal_time, Duration::from_millis(250));
    }

    #[test]
    fn what_the_controller_cannot_take_is_refused_with_the_code_and_the_field() {
        let mut g = goal();
        g.multi_dof_trajectory = MultiDOFJointTrajectory {
            joint_names: vec!["base".into()],
            ..Default::default()
        };
        let r = goal_to_trajectory(&g, SystemTime::UNIX_EPOCH).unwrap_err();
        assert_eq!(r.code, Res::INVALID_JOINTS);
        assert!(r.message.contains("multi_dof_trajectory"), "{}", r.message);

        let mut g = goal();
        g.component_goal_tolerance = vec![JointComponentTolerance::default()];
        let r = goal_to_trajectory(&g, SystemTime::UNIX_EPOCH).unwrap_err();
        assert!(
            r.message.contains("component_goal_tolerance[0]"),
            "{}",
            r.message
        );

        let mut g = goal();
        g.goal_time_tolerance.sec = -1;
        let r = goal_to_trajectory(&g, SystemTime::UNIX_EPOCH).unwrap_err();
        assert_eq!(r.code, Res::INVALID_GOAL);
        assert!(r.message.contains("goal_time_tolerance"), "{}", r.message);

        let mut g = goal();
        g.trajectory.points[0].effort = vec![1.0];
        let r = goal_to_trajectory(&g, SystemTime::UNIX_EPOCH).unwrap_err();
        assert_eq!(r.code, Res::INVALID_GOAL);
        assert!(r.message.contains("points[0].effort"), "{}", r.message);
    }

    #[test]
    fn outcomes_map_to_joint_trajectory_controllers_results() {
        let joints = ["a".to_string(), "b".to_string()];
        let (end, r) = result_of(TrajectoryOutcome::Succeeded, &joints);
        assert_eq!((end, r.error_code), (End::Succeeded, Res::SUCCESSFUL));
        let (end, r) = result_of(
            TrajectoryOutcome::PathToleranceViolated { joint: 1 },
            &joints,
        );
        assert_eq!(
            (end, r.error_code),
            (End::Aborted, Res::PATH_TOLERANCE_VIOLATED)
        );
        assert!(r.error_string.contains("`b`"), "{}", r.error_string);
        let (end, r) = result_of(
            TrajectoryOutcome::GoalToleranceViolated { joint: 0 },
            &joints,
        );
        assert_eq!(
            (end, r.error_code),
            (End::Aborted, Res::GOAL_TOLERANCE_VIOLATED)
        );
        let (end, r) = result_of(TrajectoryOutcome::Replaced, &joints);
        assert_eq!((end, r.error_code), (End::Aborted, Res::INVALID_GOAL));
        assert_eq!(r.error_string, PREEMPTED);
        let (end, r) = result_of(TrajectoryOutcome::Cancelled, &joints);
        assert_eq!((end, r), (End::Canceled, Res::default()));
    }

    #[test]
    fn feedback_and_state_carry_the_controllers_values_per_joint() {
        let fb = TrajectoryFeedback {
            time: 2.5,
            desired_positions: vec![1.0, 2.0],
            desired_velocities: vec![0.1, 0.2],
            desired_accelerations: vec![0.0, 0.0],
            actual_positions: vec![0.9, 2.1],
            actual_velocities: vec![0.0, 0.0],
            error_positions: vec![0.1, -0.1],
            error_velocities: vec![0.1, 0.2],
            ..Default::default()
        };
        let joints = ["a".to_string(), "b".to_string()];
        let at = stamp(SystemTime::UNIX_EPOCH + Duration::from_secs(100), fb.time);
        assert_eq!((at.sec, at.nanosec), (102, 500_000_000));
        let mut out = FollowJointTrajectoryFeedback::default();
        fill_feedback(&fb, &joints, at, &mut out);
        assert_eq!(out.joint_names, joints);
        assert_eq!(out.desired.positions, [1.0, 2.0]);
        assert_eq!(out.actual.positions, [0.9, 2.1]);
        assert_eq!(out.error.velocities, [0.1, 0.2]);
        let mut state = JointTrajectoryControllerState::default();
        fill_state(&fb, &joints, at, &mut state);
        assert_eq!(state.reference.velocities, [0.1, 0.2]);
        assert_eq!(state.feedback.positions, [0.9, 2.1]);
        assert_eq!(state.speed_scaling_factor, 1.0);
        assert!(state.output.positions.is_empty());
    }
}
