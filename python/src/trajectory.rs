//! Joint trajectories on `rust_mpc.Controller` (mpc-controller's trajectory module): numpy
//! arrays in as a `JointTrajectory` with its tolerances, refusals out as `TrajectoryError`
//! (the field, point and joint named, the `FollowJointTrajectory` result code attached), the
//! real-time side's feedback out as a dict.

use crate::convert::{matrix_values, vector, vector_out};
use crate::errors::{MpcError, TrajectoryError as PyTrajectoryError};
use mpc_controller::trajectory::{
    JointTolerance, PointField, TrajectoryError, TrajectoryErrorCode, TrajectoryFeedback,
    TrajectoryOutcome, TrajectoryTolerances,
};
use mpc_controller::{JointTrajectory, TrajectoryPoint};
use nalgebra::DMatrix;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyInt};
use std::time::Duration;

/// The arguments of `Controller.set_trajectory` as Python gave them.
pub(crate) struct TrajectoryArgs<'a, 'py> {
    pub joint_names: Vec<String>,
    pub times: &'a Bound<'py, PyAny>,
    pub positions: &'a Bound<'py, PyAny>,
    pub velocities: Option<&'a Bound<'py, PyAny>>,
    pub accelerations: Option<&'a Bound<'py, PyAny>>,
    pub start_time: f64,
    pub path_tolerance: Option<&'a Bound<'py, PyDict>>,
    pub goal_tolerance: Option<&'a Bound<'py, PyDict>>,
    pub goal_time: f64,
}

/// Where a refusal points: the Python argument, the point index, the joint.
#[derive(Default)]
struct Blame {
    field: Option<String>,
    point: Option<usize>,
    joint: Option<String>,
}

/// A `TrajectoryError` exception with its attributes (`code`, `code_name`, `field`,
/// `point`, `joint`).
fn refusal(py: Python<'_>, message: String, code: TrajectoryErrorCode, blame: Blame) -> PyErr {
    let err = PyTrajectoryError::new_err(message);
    let value = err.value(py);
    // Setting attributes on a fresh exception instance cannot fail but for memory.
    let _ = value.setattr("code", code.code());
    let _ = value.setattr("code_name", code_name(code));
    let _ = value.setattr("field", blame.field);
    let _ = value.setattr("point", blame.point);
    let _ = value.setattr("joint", blame.joint);
    err
}

/// The `FollowJointTrajectory` constant's name of a result code.
fn code_name(code: TrajectoryErrorCode) -> &'static str {
    match code {
        TrajectoryErrorCode::Successful => "SUCCESSFUL",
        TrajectoryErrorCode::InvalidGoal => "INVALID_GOAL",
        TrajectoryErrorCode::InvalidJoints => "INVALID_JOINTS",
        TrajectoryErrorCode::OldHeaderTimestamp => "OLD_HEADER_TIMESTAMP",
        TrajectoryErrorCode::PathToleranceViolated => "PATH_TOLERANCE_VIOLATED",
        TrajectoryErrorCode::GoalToleranceViolated => "GOAL_TOLERANCE_VIOLATED",
    }
}

/// A refusal of the library as the Python exception: `MpcError` when not configured, else
/// `TrajectoryError` naming the argument (`positions`, `velocities`, `accelerations`,
/// `times`, `joint_names`, `start_time`, or a tolerance's field), point and joint.
pub(crate) fn trajectory_error(py: Python<'_>, e: TrajectoryError, names: &[String]) -> PyErr {
    if e == TrajectoryError::NotConfigured {
        return MpcError::new_err(e.to_string());
    }
    let (code, message) = (e.error_code(), e.to_string());
    let field = |f: &str| Some(f.to_string());
    let joint_at = |i: usize| names.get(i).cloned();
    let blame = match e {
        TrajectoryError::NoJoints | TrajectoryError::MissingJoints { .. } => Blame {
            field: field("joint_names"),
            ..Blame::default()
        },
        TrajectoryError::UnknownJoint { index, name, .. }
        | TrajectoryError::DuplicateJoint { index, name } => Blame {
            field: Some(format!("joint_names[{index}]")),
            joint: Some(name),
            ..Blame::default()
        },
        TrajectoryError::NoPoints | TrajectoryError::TooManyPoints { .. } => Blame {
            field: field("times"),
            ..Blame::default()
        },
        TrajectoryError::WrongLength {
            point, field: f, ..
        } => Blame {
            field: Some(f.to_string()),
            point: Some(point),
            joint: None,
        },
        TrajectoryError::NonFinite {
            point,
            field: f,
            index,
            ..
        } => Blame {
            field: Some(f.to_string()),
            point: Some(point),
            joint: joint_at(index),
        },
        TrajectoryError::AccelerationsWithoutVelocities { point } => Blame {
            field: Some(PointField::Accelerations.to_string()),
            point: Some(point),
            joint: None,
        },
        TrajectoryError::NonMonotonic { point, .. } => Blame {
            field: field("times"),
            point: Some(point),
            joint: None,
        },
        TrajectoryError::NonZeroFinalVelocity { joint, .. } => Blame {
            field: field("velocities"),
            point: None,
            joint: Some(joint),
        },
        TrajectoryError::EndsInThePast { .. } | TrajectoryError::QueueFull { .. } => Blame {
            field: field("start_time"),
            ..Blame::default()
        },
        TrajectoryError::InvalidTolerance { field: f, .. } => Blame {
            field: Some(f),
            ..Blame::default()
        },
        _ => Blame::default(),
    };
    refusal(py, message, code, blame)
}

/// `seconds` as a duration, or a `TrajectoryError` (`INVALID_GOAL`) naming `field`/`point`.
fn duration(py: Python<'_>, s: f64, field: &str, point: Option<usize>) -> PyResult<Duration> {
    Duration::try_from_secs_f64(s).map_err(|_| {
        let at = point.map(|p| format!("[{p}]")).unwrap_or_default();
        refusal(
            py,
            format!("trajectory rejected: {field}{at} is {s} s, not a finite time >= 0"),
            TrajectoryErrorCode::InvalidGoal,
            Blame {
                field: Some(field.to_string()),
                point,
                joint: None,
            },
        )
    })
}

/// A shape refusal (`ValueError`) of argument `field` as a `TrajectoryError` (`INVALID_GOAL`);
/// a `TypeError` (dtype) stays one.
fn as_refusal<T>(py: Python<'_>, r: PyResult<T>, field: &str) -> PyResult<T> {
    r.map_err(|e| {
        if !e.is_instance_of::<PyValueError>(py) {
            return e;
        }
        let blame = Blame {
            field: Some(field.to_string()),
            ..Blame::default()
        };
        let message = format!("trajectory rejected: {}", e.value(py));
        refusal(py, message, TrajectoryErrorCode::InvalidGoal, blame)
    })
}

/// A (points, joints) array argument, or None: its rows as the points' values.
fn per_point(
    py: Python<'_>,
    obj: Option<&Bound<'_, PyAny>>,
    what: &str,
    points: usize,
    joints: usize,
) -> PyResult<Option<DMatrix<f64>>> {
    let m = obj.map(|o| matrix_values(o, what, Some(points), Some(joints)));
    as_refusal(py, m.transpose(), what)
}

/// The trajectory the arguments describe (shapes checked here; values by the library).
pub(crate) fn build(py: Python<'_>, args: &TrajectoryArgs<'_, '_>) -> PyResult<JointTrajectory> {
    let times = as_refusal(py, vector(args.times, "times", None), "times")?;
    let (p, j) = (times.len(), args.joint_names.len());
    let positions = per_point(py, Some(args.positions), "positions", p, j)?.unwrap_or_default();
    let velocities = per_point(py, args.velocities, "velocities", p, j)?;
    let accelerations = per_point(py, args.accelerations, "accelerations", p, j)?;
    let row = |m: &Option<DMatrix<f64>>, k: usize| {
        m.as_ref()
            .map(|m| m.row(k).iter().copied().collect())
            .unwrap_or_default()
    };
    let points = (0..p)
        .map(|k| {
            Ok(TrajectoryPoint {
                positions: positions.row(k).iter().copied().collect(),
                velocities: row(&velocities, k),
                accelerations: row(&accelerations, k),
                time_from_start: duration(py, times[k], "times", Some(k))?,
            })
        })
        .collect::<PyResult<_>>()?;
    Ok(JointTrajectory {
        joint_names: args.joint_names.clone(),
        points,
        start_time: duration(py, args.start_time, "start_time", None)?,
    })
}

/// The tolerances of the arguments (none given: none checked).
pub(crate) fn tolerances(
    py: Python<'_>,
    args: &TrajectoryArgs<'_, '_>,
) -> PyResult<TrajectoryTolerances> {
    Ok(TrajectoryTolerances {
        path: joint_tolerances(args.path_tolerance, "path_tolerance")?,
        goal: joint_tolerances(args.goal_tolerance, "goal_tolerance")?,
        goal_time: duration(py, args.goal_time, "goal_time", None)?,
    })
}

/// `{joint: position}` or `{joint: (position, velocity[, acceleration])}` as the library's
/// tolerances (the library validates the values and the names).
fn joint_tolerances(d: Option<&Bound<'_, PyDict>>, what: &str) -> PyResult<Vec<JointTolerance>> {
    let Some(d) = d else {
        return Ok(Vec::new());
    };
    d.iter()
        .map(|(name, value)| {
            let name: String = name
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("{what}: the keys are joint names")))?;
            let at = format!("{what}[{name:?}]");
            let v = if value.is_instance_of::<PyFloat>() || value.is_instance_of::<PyInt>() {
                vec![value.extract::<f64>()?]
            } else {
                vector(&value, &at, None)?
            };
            if v.is_empty() || v.len() > 3 {
                return Err(PyValueError::new_err(format!(
                    "{at}: expected a position tolerance or (position, velocity[, acceleration]), got {} values",
                    v.len()
                )));
            }
            Ok(JointTolerance {
                name,
                position: v[0],
                velocity: v.get(1).copied().unwrap_or(0.0),
                acceleration: v.get(2).copied().unwrap_or(0.0),
            })
        })
        .collect()
}

/// An outcome as `{"id", "outcome", "code", "code_name", "joint"}`.
fn outcome_dict<'py>(
    py: Python<'py>,
    id: u64,
    outcome: TrajectoryOutcome,
    joints: &[String],
) -> PyResult<Bound<'py, PyDict>> {
    let (name, joint) = match outcome {
        TrajectoryOutcome::Succeeded => ("succeeded", None),
        TrajectoryOutcome::PathToleranceViolated { joint } => {
            ("path_tolerance_violated", joints.get(joint))
        }
        TrajectoryOutcome::GoalToleranceViolated { joint } => {
            ("goal_tolerance_violated", joints.get(joint))
        }
        TrajectoryOutcome::Replaced => ("replaced", None),
        TrajectoryOutcome::Cancelled => ("cancelled", None),
    };
    let d = PyDict::new(py);
    d.set_item("id", id)?;
    d.set_item("outcome", name)?;
    d.set_item("code", outcome.error_code().code())?;
    d.set_item("code_name", code_name(outcome.error_code()))?;
    d.set_item("joint", joint)?;
    Ok(d)
}

/// The real-time side's feedback as a dict (see the stub of `trajectory_feedback`).
pub(crate) fn feedback_dict<'py>(
    py: Python<'py>,
    f: &TrajectoryFeedback,
    joints: &[String],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time", f.time)?;
    d.set_item("joints", joints.to_vec())?;
    d.set_item("active", f.active.map(|i| i.0))?;
    d.set_item("queued", f.queued.map(|i| i.0))?;
    d.set_item("holding", f.holding)?;
    d.set_item("time_from_start", f.time_from_start)?;
    let last = match f.last_outcome {
        Some((id, o)) => Some(outcome_dict(py, id.0, o, joints)?),
        None => None,
    };
    d.set_item("last_outcome", last)?;
    let arrays: [(&str, &[f64]); 7] = [
        ("desired_positions", &f.desired_positions),
        ("desired_velocities", &f.desired_velocities),
        ("desired_accelerations", &f.desired_accelerations),
        ("actual_positions", &f.actual_positions),
        ("actual_velocities", &f.actual_velocities),
        ("error_positions", &f.error_positions),
        ("error_velocities", &f.error_velocities),
    ];
    for (name, v) in arrays {
        d.set_item(name, vector_out(py, v))?;
    }
    Ok(d)
}
