//! Joint trajectories through the controller (the mock solver; the state fed in by hand):
//! validation and its result codes, joint order by name, partial goals, sampling as
//! joint_trajectory_controller samples (cases of its `test_trajectory.cpp`), the prediction
//! grid, replacement from the start time, cancel, a raw reference against a trajectory,
//! tolerances and outcomes.

mod common;

use common::{mock_controller, RRBOT_YAML};
use mpc_config::params::ParamValue;
use mpc_controller::trajectory::{
    JointTolerance, JointTrajectory, PointField, TrajectoryError, TrajectoryErrorCode,
    TrajectoryFeedback, TrajectoryOutcome, TrajectoryPoint, TrajectoryTolerances,
};
use mpc_controller::{LoanedInterfaces, MpcController, TrajectoryHandle};
use std::time::Duration;

const EPS: f64 = 1e-9;

fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(s)
}

/// A point of both joints at the same position (velocities / accelerations if given).
fn pt(q: f64, v: Option<f64>, a: Option<f64>, t: f64) -> TrajectoryPoint {
    TrajectoryPoint {
        positions: vec![q, q],
        velocities: v.map(|v| vec![v, v]).unwrap_or_default(),
        accelerations: a.map(|a| vec![a, a]).unwrap_or_default(),
        time_from_start: secs(t),
    }
}

fn traj(points: Vec<TrajectoryPoint>, start: f64) -> JointTrajectory {
    JointTrajectory {
        joint_names: vec!["joint1".into(), "joint2".into()],
        points,
        start_time: secs(start),
    }
}

/// An active mock controller (RRBot sizes, horizon 10, dt = T = 10 ms) with `extra`
/// parameters, at rest at 0.
fn active(extra: &[(&str, ParamValue)]) -> (MpcController, TrajectoryHandle) {
    let (mut c, _) = mock_controller(RRBOT_YAML);
    for (name, value) in extra {
        c.set_parameter(name, value.clone()).unwrap();
    }
    c.on_configure().unwrap();
    c.on_activate(&[0.0; 4], None).unwrap();
    let h = c.trajectory_handle();
    (c, h)
}

/// One cycle at `time` with the measured state `x`; the feedback after it.
fn cycle(
    c: &mut MpcController,
    h: &TrajectoryHandle,
    time: f64,
    x: &[f64; 4],
) -> TrajectoryFeedback {
    let mut u = [0.0; 2];
    let io = LoanedInterfaces {
        state: x,
        command: &mut u,
    };
    c.try_update(secs(time), secs(0.01), io).unwrap();
    h.feedback().unwrap()
}

fn good() -> JointTrajectory {
    traj(
        vec![pt(1.0, None, None, 1.0), pt(2.0, Some(0.0), None, 2.0)],
        0.0,
    )
}

/// Refused with `code`, the message saying `text`.
fn refused(
    h: &TrajectoryHandle,
    t: JointTrajectory,
    code: TrajectoryErrorCode,
    text: &str,
) -> TrajectoryError {
    let e = h.set_trajectory(&t).unwrap_err();
    assert_eq!(e.error_code(), code, "{e}");
    assert!(e.to_string().contains(text), "`{e}` should say `{text}`");
    e
}

#[test]
fn joint_name_refusals_are_invalid_joints() {
    let (c, h) = active(&[]);
    let mut t = good();
    t.joint_names[1] = "elbow".into();
    refused(
        &h,
        t,
        TrajectoryErrorCode::InvalidJoints,
        "joint_names[1] `elbow` is not one of the controller's joints (joint1, joint2)",
    );
    let mut t = good();
    t.joint_names[1] = "joint1".into();
    refused(
        &h,
        t,
        TrajectoryErrorCode::InvalidJoints,
        "joint_names[1] `joint1` is listed twice",
    );
    let mut t = good();
    t.joint_names.pop();
    for p in &mut t.points {
        p.positions.pop();
        p.velocities.truncate(1);
    }
    refused(
        &h,
        t,
        TrajectoryErrorCode::InvalidJoints,
        "joints joint2 are missing",
    );
    let mut t = good();
    t.joint_names.clear();
    refused(
        &h,
        t,
        TrajectoryErrorCode::InvalidJoints,
        "joint_names is empty",
    );
    // Nothing was taken: the hold of the activation state stays.
    assert_eq!(c.reference().unwrap(), &[0.0; 4]);
}

#[test]
fn point_refusals_name_the_point_and_the_field() {
    let (_c, h) = active(&[]);
    let code = TrajectoryErrorCode::InvalidGoal;
    refused(&h, traj(vec![], 0.0), code, "no points");
    let mut t = good();
    t.points[1].positions.push(0.0);
    let e = refused(&h, t, code, "points[1].positions has 3 values, expected 2");
    assert!(matches!(
        e,
        TrajectoryError::WrongLength {
            point: 1,
            field: PointField::Positions,
            ..
        }
    ));
    let mut t = good();
    t.points[0].velocities = vec![1.0];
    refused(
        &h,
        t,
        code,
        "points[0].velocities has 1 values, expected 2 (one per joint name, or none)",
    );
    let mut t = good();
    t.points[1].velocities[1] = f64::NAN;
    refused(
        &h,
        t,
        code,
        "points[1].velocities[1] (joint `joint2`) is not finite (NaN)",
    );
    let mut t = good();
    t.points[0].positions[0] = f64::INFINITY;
    refused(
        &h,
        t,
        code,
        "points[0].positions[0] (joint `joint1`) is not finite (inf)",
    );
    let mut t = good();
    t.points[1].time_from_start = secs(1.0);
    refused(
        &h,
        t,
        code,
        "points[1].time_from_start (1s) is not after points[0].time_from_start (1s)",
    );
    let mut t = good();
    t.points[0].accelerations = vec![0.0, 0.0];
    refused(
        &h,
        t,
        code,
        "points[0] gives accelerations without velocities",
    );
    let mut t = good();
    t.points[1].velocities[0] = 0.1;
    refused(
        &h,
        t,
        code,
        "the last point's velocity of joint `joint1` is 0.1",
    );
    let long = traj(
        (1..=257).map(|k| pt(0.0, None, None, k as f64)).collect(),
        0.0,
    );
    refused(
        &h,
        long,
        code,
        "257 points, but trajectory_max_points is 256",
    );
}

#[test]
fn tolerance_refusals_name_the_field() {
    let (_c, h) = active(&[]);
    let tol = TrajectoryTolerances {
        path: vec![JointTolerance {
            name: "joint2".into(),
            position: -2.0,
            ..Default::default()
        }],
        ..Default::default()
    };
    let e = h.set_trajectory_with_tolerances(&good(), &tol).unwrap_err();
    assert!(e.to_string().contains("path_tolerance[0].position"), "{e}");
    assert_eq!(e.error_code(), TrajectoryErrorCode::InvalidGoal);
    let tol = TrajectoryTolerances {
        goal: vec![JointTolerance {
            name: "wrist".into(),
            ..Default::default()
        }],
        ..Default::default()
    };
    let e = h.set_trajectory_with_tolerances(&good(), &tol).unwrap_err();
    assert!(e.to_string().contains("goal_tolerance[0].name"), "{e}");
}

#[test]
fn a_trajectory_that_ended_before_the_controllers_time_is_an_old_header_timestamp() {
    let (mut c, h) = active(&[]);
    cycle_untracked(&mut c, 10.0);
    let e = h
        .set_trajectory(&traj(vec![pt(1.0, None, None, 1.0)], 5.0))
        .unwrap_err();
    assert_eq!(
        e.error_code(),
        TrajectoryErrorCode::OldHeaderTimestamp,
        "{e}"
    );
    // ending later is accepted (it started in the past: it is sampled where it is now)
    h.set_trajectory(&traj(
        vec![pt(1.0, None, None, 1.0), pt(2.0, None, None, 7.0)],
        5.0,
    ))
    .unwrap();
    let fb = cycle(&mut c, &h, 10.5, &[0.0; 4]);
    // 5.5 s into the segment 1 s → 7 s from 1 to 2
    assert!(
        (fb.desired_positions[0] - (1.0 + 4.5 / 6.0)).abs() < EPS,
        "{fb:?}"
    );
}

fn cycle_untracked(c: &mut MpcController, time: f64) {
    let mut u = [0.0; 2];
    let io = LoanedInterfaces {
        state: &[0.0; 4],
        command: &mut u,
    };
    c.try_update(secs(time), secs(0.01), io).unwrap();
}

/// joint_trajectory_controller's `sample_trajectory_positions`: from the state before (0 at
/// the first sample) through 1, 2, 3 at 1, 2, 3 s, linear; the last point held.
#[test]
fn positions_only_are_linear_as_in_joint_trajectory_controller() {
    let (mut c, h) = active(&[]);
    let t0 = 100.0;
    h.set_trajectory(&traj(
        vec![
            pt(1.0, None, None, 1.0),
            pt(2.0, None, None, 2.0),
            pt(3.0, None, None, 3.0),
        ],
        0.0,
    ))
    .unwrap();
    for (dt, q, v) in [
        (0.0, 0.0, 1.0),
        (0.5, 0.5, 1.0),
        (1.0, 1.0, 1.0),
        (1.5, 1.5, 1.0),
        (2.5, 2.5, 1.0),
        (3.0, 3.0, 0.0),
        (3.125, 3.0, 0.0),
        (30.0, 3.0, 0.0),
    ] {
        let fb = cycle(&mut c, &h, t0 + dt, &[0.0; 4]);
        assert!((fb.desired_positions[0] - q).abs() < EPS, "at {dt}: {fb:?}");
        assert!(
            (fb.desired_velocities[1] - v).abs() < EPS,
            "at {dt}: {fb:?}"
        );
        assert!((fb.time_from_start - dt).abs() < 1e-9);
    }
}

/// joint_trajectory_controller's `skip_interpolation`: with `none`, the state before until
/// the first point, then each next point's value.
#[test]
fn interpolation_none_steps_to_the_next_point_as_in_joint_trajectory_controller() {
    let (mut c, h) = active(&[("interpolation_method", ParamValue::String("none".into()))]);
    h.set_trajectory(&traj(
        vec![
            pt(1.0, None, None, 1.0),
            pt(2.0, None, None, 2.0),
            pt(3.0, None, None, 3.0),
        ],
        0.0,
    ))
    .unwrap();
    for (dt, q) in [
        (0.0, 0.0),
        (0.5, 0.0),
        (1.0, 2.0),
        (1.5, 2.0),
        (2.5, 3.0),
        (3.0, 3.0),
        (3.125, 3.0),
    ] {
        let fb = cycle(&mut c, &h, dt, &[0.0; 4]);
        assert!((fb.desired_positions[0] - q).abs() < EPS, "at {dt}: {fb:?}");
    }
}

/// Stage k of the reference is the sample at t + T + k·dt as [q1, v1, q2, v2]; joint order
/// by name.
#[test]
fn the_prediction_grid_gets_the_samples_in_the_controllers_joint_order() {
    let (mut c, h) = active(&[]);
    let t = JointTrajectory {
        joint_names: vec!["joint2".into(), "joint1".into()],
        points: vec![TrajectoryPoint {
            positions: vec![2.0, 1.0],
            time_from_start: secs(1.0),
            ..Default::default()
        }],
        start_time: Duration::ZERO,
    };
    h.set_trajectory(&t).unwrap();
    cycle(&mut c, &h, 0.0, &[0.0; 4]);
    let r = c.reference().unwrap();
    assert_eq!(r.len(), 40);
    for k in 0..10 {
        let s = 0.01 + 0.01 * k as f64;
        let want = [s, 1.0, 2.0 * s, 2.0];
        for i in 0..4 {
            assert!(
                (r[4 * k + i] - want[i]).abs() < EPS,
                "stage {k} state {i}: {} vs {}",
                r[4 * k + i],
                want[i]
            );
        }
    }
}

/// Cubic through velocities: the segment before the first point starts from the measured
/// state (position and velocity) and matches the first point's position and velocity.
#[test]
fn the_first_segment_starts_from_the_measured_state() {
    let (mut c, h) = active(&[]);
    h.set_trajectory(&traj(
        vec![pt(1.0, Some(0.5), None, 1.0), pt(1.5, Some(0.0), None, 2.0)],
        0.0,
    ))
    .unwrap();
    let x = [0.2, 0.3, 0.2, 0.3];
    let fb = cycle(&mut c, &h, 0.0, &x);
    assert!(
        (fb.desired_positions[0] - 0.2).abs() < EPS && (fb.desired_velocities[0] - 0.3).abs() < EPS
    );
    let fb = cycle(&mut c, &h, 1.0, &x);
    assert!(
        (fb.desired_positions[0] - 1.0).abs() < EPS && (fb.desired_velocities[0] - 0.5).abs() < EPS
    );
    assert!(
        (fb.error_positions[0] - 0.8).abs() < EPS && (fb.actual_velocities[1] - 0.3).abs() < EPS
    );
}

/// With interpolate_from_desired_state the segment starts from the reference in force.
#[test]
fn interpolate_from_desired_state_starts_from_the_reference() {
    let (mut c, h) = active(&[("interpolate_from_desired_state", ParamValue::Bool(true))]);
    h.set_trajectory(&traj(vec![pt(1.0, None, None, 1.0)], 0.0))
        .unwrap();
    let fb = cycle(&mut c, &h, 0.0, &[0.7, 0.0, 0.7, 0.0]);
    assert!(
        fb.desired_positions[0].abs() < EPS,
        "the activation's hold (0), not the measured 0.7: {fb:?}"
    );
}

#[test]
fn partial_goals_hold_the_other_joints_reference() {
    let (c, h) = active(&[]);
    let partial = JointTrajectory {
        joint_names: vec!["joint2".into()],
        points: vec![TrajectoryPoint {
            positions: vec![1.0],
            time_from_start: secs(1.0),
            ..Default::default()
        }],
        start_time: Duration::ZERO,
    };
    assert_eq!(
        h.set_trajectory(&partial).unwrap_err().error_code(),
        TrajectoryErrorCode::InvalidJoints
    );
    drop(c);
    let (mut c, h) = active(&[("allow_partial_joints_goal", ParamValue::Bool(true))]);
    c.reference_writer().write(&[0.4, 0.0, -0.2, 0.0]).unwrap();
    cycle_untracked(&mut c, 0.0);
    h.set_trajectory(&partial).unwrap();
    for t in [0.01, 0.5, 2.0] {
        let fb = cycle(&mut c, &h, t, &[0.0; 4]);
        assert!(
            (fb.desired_positions[0] - 0.4).abs() < EPS,
            "joint1 holds its reference: {fb:?}"
        );
    }
    let fb = h.feedback().unwrap();
    assert!((fb.desired_positions[1] - 1.0).abs() < EPS);
}

/// A later start: the one in force goes on until then; the grid previews the new one; it
/// starts from the old one's desired state at its start time.
#[test]
fn a_new_trajectory_replaces_the_remainder_from_its_start_time() {
    let (mut c, h) = active(&[]);
    let first = h
        .set_trajectory(&traj(
            vec![pt(1.0, None, None, 1.0), pt(2.0, None, None, 2.0)],
            0.0,
        ))
        .unwrap();
    cycle(&mut c, &h, 10.0, &[0.0; 4]);
    // starts at 10.5 s (the first is at 0.5 then), its first point 0 at 11.5 s
    let second = h
        .set_trajectory(&traj(vec![pt(0.0, None, None, 1.0)], 10.5))
        .unwrap();
    let fb = cycle(&mut c, &h, 10.2, &[0.0; 4]);
    assert_eq!((fb.active, fb.queued), (Some(first), Some(second)));
    assert!((fb.desired_positions[0] - 0.2).abs() < EPS, "{fb:?}");
    // the grid at 10.21 … 10.30 is still the first one's
    assert!((c.reference().unwrap()[36] - 0.3).abs() < EPS);
    let e = h
        .set_trajectory(&traj(vec![pt(0.0, None, None, 1.0)], 10.8))
        .unwrap_err();
    assert!(matches!(e, TrajectoryError::QueueFull { .. }), "{e}");
    let fb = cycle(&mut c, &h, 10.45, &[0.0; 4]);
    // stages at 10.46 … 10.55: from 10.5 the second, from the first's 0.5 towards 0
    let r = c.reference().unwrap();
    assert!(
        (r[0] - 0.46).abs() < EPS && (r[4 * 3] - 0.49).abs() < EPS,
        "{r:?}"
    );
    assert!((r[4 * 5] - 0.5 * (1.0 - 0.01)).abs() < EPS, "{r:?}");
    assert_eq!(fb.active, Some(first));
    let fb = cycle(&mut c, &h, 11.0, &[0.0; 4]);
    assert_eq!((fb.active, fb.queued), (Some(second), None));
    assert_eq!(fb.last_outcome, Some((first, TrajectoryOutcome::Replaced)));
    assert!((fb.desired_positions[0] - 0.25).abs() < EPS, "{fb:?}");
    // starting now replaces at once
    let third = h
        .set_trajectory(&traj(vec![pt(1.0, None, None, 1.0)], 0.0))
        .unwrap();
    let fb = cycle(&mut c, &h, 11.1, &[0.3, 0.0, 0.3, 0.0]);
    assert_eq!(fb.active, Some(third));
    assert_eq!(fb.last_outcome, Some((second, TrajectoryOutcome::Replaced)));
    assert!((fb.desired_positions[0] - 0.3).abs() < EPS);
}

#[test]
fn a_later_start_before_the_previous_trajectory_was_taken_is_busy() {
    let (mut c, h) = active(&[]);
    h.set_trajectory(&traj(vec![pt(1.0, None, None, 1.0)], 0.0))
        .unwrap();
    let e = h
        .set_trajectory(&traj(vec![pt(1.0, None, None, 1.0)], 5.0))
        .unwrap_err();
    assert_eq!(e, TrajectoryError::Busy);
    // one starting now replaces it whole: accepted
    let id = h
        .set_trajectory(&traj(vec![pt(0.5, None, None, 1.0)], 0.0))
        .unwrap();
    let fb = cycle(&mut c, &h, 1.0, &[0.0; 4]);
    assert_eq!(fb.active, Some(id));
    h.set_trajectory(&traj(vec![pt(1.0, None, None, 1.0)], 5.0))
        .unwrap();
}

#[test]
fn cancel_holds_the_measured_positions() {
    let (mut c, h) = active(&[]);
    let id = h
        .set_trajectory(&traj(vec![pt(1.0, None, None, 1.0)], 0.0))
        .unwrap();
    cycle(&mut c, &h, 0.0, &[0.0; 4]);
    cycle(&mut c, &h, 0.5, &[0.3, 0.6, 0.4, 0.6]);
    h.cancel().unwrap();
    let x = [0.35, 0.6, 0.45, 0.6];
    let fb = cycle(&mut c, &h, 0.6, &x);
    assert!(fb.holding && fb.active.is_none());
    assert_eq!(fb.last_outcome, Some((id, TrajectoryOutcome::Cancelled)));
    assert_eq!(&c.reference().unwrap()[..4], &[0.35, 0.0, 0.45, 0.0]);
    assert_eq!(&c.reference().unwrap()[36..], &[0.35, 0.0, 0.45, 0.0]);
}

#[test]
fn the_newer_of_a_raw_reference_and_a_trajectory_wins() {
    let (mut c, h) = active(&[]);
    let w = c.reference_writer();
    let id = h
        .set_trajectory(&traj(vec![pt(1.0, None, None, 1.0)], 0.0))
        .unwrap();
    w.write(&[0.5, 0.0, 0.5, 0.0]).unwrap();
    cycle_untracked(&mut c, 0.0);
    assert_eq!(c.reference().unwrap(), &[0.5, 0.0, 0.5, 0.0]);
    // taken and replaced by the newer reference in the same cycle
    assert_eq!(
        h.feedback().unwrap().last_outcome,
        Some((id, TrajectoryOutcome::Replaced))
    );
    w.write(&[0.1, 0.0, 0.1, 0.0]).unwrap();
    let id2 = h
        .set_trajectory(&traj(vec![pt(1.0, None, None, 1.0)], 0.0))
        .unwrap();
    let fb = cycle(&mut c, &h, 0.1, &[0.0; 4]);
    assert_eq!(fb.active, Some(id2));
    assert!(id2 > id);
    assert_eq!(c.reference().unwrap().len(), 40);
    w.write(&[0.2, 0.0, 0.2, 0.0]).unwrap();
    cycle_untracked(&mut c, 0.2);
    assert_eq!(c.reference().unwrap(), &[0.2, 0.0, 0.2, 0.0]);
    assert_eq!(
        h.feedback().unwrap().last_outcome,
        Some((id2, TrajectoryOutcome::Replaced))
    );
}

fn tolerances(path: f64, goal: f64, goal_time: f64) -> TrajectoryTolerances {
    let each = |p: f64| {
        ["joint1", "joint2"]
            .map(|n| JointTolerance {
                name: n.into(),
                position: p,
                ..Default::default()
            })
            .to_vec()
    };
    TrajectoryTolerances {
        path: each(path),
        goal: each(goal),
        goal_time: secs(goal_time),
    }
}

#[test]
fn tolerances_decide_the_outcome() {
    let line = || traj(vec![pt(1.0, None, None, 1.0)], 0.0);
    // within the path, reaching the goal: succeeded, the last point held
    let (mut c, h) = active(&[]);
    let id = h
        .set_trajectory_with_tolerances(&line(), &tolerances(0.1, 0.01, 0.5))
        .unwrap();
    for (t, q) in [(0.0, 0.0), (0.5, 0.45), (0.99, 0.95)] {
        let fb = cycle(&mut c, &h, t, &[q, 1.0, q, 1.0]);
        assert_eq!((fb.active, fb.last_outcome), (Some(id), None), "at {t}");
    }
    let fb = cycle(&mut c, &h, 1.2, &[0.995, 0.0, 1.0, 0.0]);
    assert_eq!(fb.last_outcome, Some((id, TrajectoryOutcome::Succeeded)));
    assert!(fb.holding && fb.active.is_none());
    assert_eq!(fb.last_outcome.unwrap().1.error_code().code(), 0);
    assert_eq!(c.reference().unwrap()[..4], [1.0, 0.0, 1.0, 0.0]);
    // leaving the path: violated, the measured positions held
    let (mut c, h) = active(&[]);
    let id = h
        .set_trajectory_with_tolerances(&line(), &tolerances(0.1, 0.01, 0.5))
        .unwrap();
    cycle(&mut c, &h, 0.0, &[0.0; 4]);
    let fb = cycle(&mut c, &h, 0.5, &[0.45, 0.0, 0.3, 0.0]);
    assert_eq!(
        fb.last_outcome,
        Some((id, TrajectoryOutcome::PathToleranceViolated { joint: 1 }))
    );
    assert_eq!(
        fb.last_outcome.unwrap().1.error_code(),
        TrajectoryErrorCode::PathToleranceViolated
    );
    assert_eq!(c.reference().unwrap()[..4], [0.45, 0.0, 0.3, 0.0]);
    // short of the goal after goal_time: goal tolerance violated; before it: waiting
    let (mut c, h) = active(&[]);
    let id = h
        .set_trajectory_with_tolerances(&line(), &tolerances(0.0, 0.01, 0.5))
        .unwrap();
    cycle(&mut c, &h, 0.0, &[0.0; 4]);
    let fb = cycle(&mut c, &h, 1.4, &[0.9, 0.0, 1.0, 0.0]);
    assert_eq!((fb.active, fb.last_outcome), (Some(id), None));
    let fb = cycle(&mut c, &h, 1.6, &[0.9, 0.0, 1.0, 0.0]);
    assert_eq!(
        fb.last_outcome,
        Some((id, TrajectoryOutcome::GoalToleranceViolated { joint: 0 }))
    );
    assert_eq!(c.reference().unwrap()[..4], [0.9, 0.0, 1.0, 0.0]);
    // -1 erases a tolerance
    let (mut c, h) = active(&[]);
    let id = h
        .set_trajectory_with_tolerances(&line(), &tolerances(-1.0, -1.0, 0.0))
        .unwrap();
    cycle(&mut c, &h, 0.0, &[0.0; 4]);
    let fb = cycle(&mut c, &h, 1.0, &[0.0; 4]);
    assert_eq!(fb.last_outcome, Some((id, TrajectoryOutcome::Succeeded)));
}

#[test]
fn configurations_without_joints_or_capacity_refuse_trajectories() {
    let (mut c, _) = mock_controller(RRBOT_YAML);
    c.set_parameter("trajectory_max_points", ParamValue::Integer(0))
        .unwrap();
    let h = c.trajectory_handle();
    assert_eq!(
        h.set_trajectory(&traj(vec![], 0.0)).unwrap_err(),
        TrajectoryError::NotConfigured
    );
    c.on_configure().unwrap();
    let e = h
        .set_trajectory(&traj(vec![pt(1.0, None, None, 1.0)], 0.0))
        .unwrap_err();
    assert!(e.to_string().contains("trajectory_max_points is 0"), "{e}");
    assert!(h.feedback().is_none());
}

#[test]
fn a_trajectory_written_while_inactive_is_discarded_at_activation() {
    let (mut c, _) = mock_controller(RRBOT_YAML);
    c.on_configure().unwrap();
    let h = c.trajectory_handle();
    h.set_trajectory(&traj(vec![pt(1.0, None, None, 1.0)], 0.0))
        .unwrap();
    c.on_activate(&[0.0; 4], None).unwrap();
    cycle_untracked(&mut c, 0.0);
    assert_eq!(c.reference().unwrap(), &[0.0; 4]);
}

/// Quintic segments through velocities and accelerations: at each knot the sample is the
/// point, and position, velocity and acceleration are continuous across it.
#[test]
fn samples_are_continuous_across_knots_and_equal_the_points_at_them() {
    let (mut c, h) = active(&[]);
    let knots = [
        (0.4, 0.1, 0.5, 1.0),
        (0.9, 0.35, 0.4, -0.5),
        (1.3, 0.5, 0.1, -0.8),
        (1.8, 0.55, 0.0, 0.0),
    ];
    let points = knots
        .iter()
        .map(|&(t, q, v, a)| pt(q, Some(v), Some(a), t))
        .collect();
    h.set_trajectory(&traj(points, 0.0)).unwrap();
    cycle(&mut c, &h, 0.0, &[0.0; 4]);
    let eps = 1e-6;
    for &(t, q, v, a) in &knots[..3] {
        let at = cycle(&mut c, &h, t, &[0.0; 4]);
        assert!((at.desired_positions[0] - q).abs() < 1e-9, "{t}: {at:?}");
        assert!((at.desired_velocities[0] - v).abs() < 1e-9, "{t}: {at:?}");
        assert!(
            (at.desired_accelerations[0] - a).abs() < 1e-7,
            "{t}: {at:?}"
        );
        let left = cycle(&mut c, &h, t - eps, &[0.0; 4]);
        let right = cycle(&mut c, &h, t + eps, &[0.0; 4]);
        let jump = |f: fn(&TrajectoryFeedback) -> f64| (f(&left) - f(&right)).abs();
        assert!(jump(|f| f.desired_positions[0]) < 1e-5, "{t}");
        assert!(jump(|f| f.desired_velocities[0]) < 1e-4, "{t}");
        assert!(jump(|f| f.desired_accelerations[0]) < 1e-3, "{t}");
    }
}

/// A trajectory starting later while a raw reference is in force waits (reported queued) and
/// takes over at its start time.
#[test]
fn a_later_trajectory_over_a_raw_reference_takes_over_at_its_start() {
    let (mut c, h) = active(&[]);
    c.reference_writer().write(&[0.2, 0.0, 0.2, 0.0]).unwrap();
    cycle_untracked(&mut c, 1.0);
    let id = h
        .set_trajectory(&traj(vec![pt(1.0, None, None, 1.0)], 2.0))
        .unwrap();
    let fb = cycle(&mut c, &h, 1.5, &[0.0; 4]);
    assert_eq!((fb.active, fb.queued), (None, Some(id)));
    assert_eq!(c.reference().unwrap(), &[0.2, 0.0, 0.2, 0.0]);
    let fb = cycle(&mut c, &h, 2.5, &[0.0; 4]);
    assert_eq!((fb.active, fb.queued), (Some(id), None));
    // from the raw reference's 0.2 at 2 s to 1 at 3 s
    assert!((fb.desired_positions[0] - 0.6).abs() < EPS, "{fb:?}");
}
