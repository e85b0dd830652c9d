//! Task-space references from Python: a URDF link frame's pose (position and orientation)
//! tracked along the plan by mpc-task's [`TaskStageTerms`](mpc_task::TaskStageTerms), and its
//! path written through the provider's [`TaskPathWriter`](mpc_task::TaskPathWriter).
//!
//! `Controller.set_task(frame, …)` records the task; `configure()` builds the provider on the
//! controller's URDF (`set_urdf`): six outputs (position, orientation error) whose `C_k` and
//! offset `e_k` are rewritten at every stage's planned state each cycle, so that the output
//! cost is the linearised pose error. The controller's output-cost parameters (`C_data`,
//! `W_diag`, `output_offset`, `output_reference: outputs`) are the task's and written at
//! configure; a value of the user's there is refused, naming it. `activate(x0)` makes the
//! frame's pose at `x0` the pose held; `set_task_pose` / `set_task_path` replace it.
//!
//! Poses come in as positions (3,) or (N, 3), in metres in the URDF root frame, and unit
//! quaternions `[w, x, y, z]` (scalar first, as Pinocchio and mpc-task) (4,) or (N, 4):
//! one pose for every stage, or stage `k`'s pose for the state `x_{k+1}` (the prediction
//! grid's time `t + T + k·dt`). Anything else is refused naming the argument and the shape,
//! and a quaternion whose norm is further than 1e-6 from 1 naming its row.

use crate::convert::{matrix_values, shape_text, vector};
use crate::errors::parameter_error;
use model_urdf::{RigidBodyModel, UrdfModelSource};
use mpc_controller::MpcController;
use mpc_robot::SetupError;
use mpc_task::{ControllerTask, PoseReference, PoseTaskSpec, TaskError};
use nalgebra::DMatrix;
use numpy::{PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A `set_task` error as Python's: a parameter the task owns or needs as `ParameterError`
/// naming it, anything else as `ValueError`.
pub(crate) fn task_error(py: Python<'_>, e: TaskError) -> PyErr {
    match e {
        TaskError::Parameter { name, message } => parameter_error(py, name, message),
        other => PyValueError::new_err(format!("set_task: {other}")),
    }
}

/// The frame task of `spec` on `model`, checked (`ValueError` naming the frame or weight).
pub(crate) fn check_spec(spec: &PoseTaskSpec, model: &RigidBodyModel) -> PyResult<()> {
    spec.frame_task(model)
        .map(drop)
        .map_err(|e| PyValueError::new_err(format!("set_task: {e}")))
}

/// The URDF robot of a `set_urdf` source (parsed again: setup time).
pub(crate) fn robot(urdf: &UrdfModelSource) -> PyResult<RigidBodyModel> {
    RigidBodyModel::from_urdf_str(&urdf.urdf)
        .map_err(|e| PyValueError::new_err(format!("robot_description (URDF): {e}")))
}

/// Builds the task's provider on `model` and hands it to the (unconfigured) controller, with
/// the output-cost parameters it needs (mpc-robot's [`give_task`](mpc_robot::give_task), the
/// C ABI's rule). Refuses (`ParameterError` naming it) an output-cost parameter the user set
/// (`C_data`, `D_data`, `W_data`, `W_diag`, `output_offset`, `output_reference: states`),
/// and a missing `prediction_horizon`. Allocates (setup time).
pub(crate) fn give_task(
    py: Python<'_>,
    c: &mut MpcController,
    task: &mut ControllerTask,
    model: RigidBodyModel,
    linearize_at: &[f64],
) -> PyResult<()> {
    mpc_robot::give_task(c, task, model, linearize_at).map_err(|e| setup_error(py, e))
}

/// A URDF model's or a task's setup error as Python's: an unset `dt` and a URDF refusal as
/// `ParameterError` naming the field, a controller error by its class, a task error as
/// [`task_error`].
pub(crate) fn setup_error(py: Python<'_>, e: SetupError) -> PyErr {
    match e {
        SetupError::DtNotSet => parameter_error(py, "dt", "dt: not set".to_string()),
        SetupError::Urdf(e) => parameter_error(py, e.field, e.message),
        SetupError::Controller(e) => crate::errors::controller_error(py, e),
        SetupError::Task(e) => task_error(py, e),
    }
}

/// How many poses an argument holds: one (every stage) or the path's `N`.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Count {
    /// A position (3,) and a quaternion (4,).
    One,
    /// Positions (N, 3) and quaternions (N, 4).
    Path(usize),
}

/// The values of `what`: `width` values (`Count::One`) or an (N, `width`) array, as `n` rows.
fn rows(obj: &Bound<'_, PyAny>, what: &str, width: usize, count: Count) -> PyResult<DMatrix<f64>> {
    let expected = match count {
        Count::One => format!("({width},)"),
        Count::Path(n) => format!("({n}, {width}), one row per stage (N = {n})"),
    };
    let refuse = |got: String| {
        PyValueError::new_err(format!("{what}: expected shape {expected}, got {got}"))
    };
    let ndim = obj
        .cast::<PyUntypedArray>()
        .ok()
        .map(|a| (a.ndim(), shape_text(a.shape())));
    match (count, ndim) {
        (Count::One, None | Some((1, _))) => {
            let v = vector(obj, what, None)?;
            if v.len() != width {
                return Err(refuse(format!("({},)", v.len())));
            }
            Ok(DMatrix::from_row_slice(1, width, &v))
        }
        (Count::Path(n), None | Some((2, _))) => {
            let m = matrix_values(obj, what, None, None)?;
            if m.nrows() != n || m.ncols() != width {
                return Err(refuse(format!("({}, {})", m.nrows(), m.ncols())));
            }
            Ok(m)
        }
        (_, Some((_, got))) => Err(refuse(got)),
    }
}

/// The poses of `positions` and `quaternions` (see the [module docs](self)): one, or the
/// path's N, each checked (finite, unit quaternion) and named by its row when refused.
/// Validates everything before anything is handed over.
pub(crate) fn poses(
    positions: &Bound<'_, PyAny>,
    quaternions: &Bound<'_, PyAny>,
    count: Count,
) -> PyResult<Vec<PoseReference>> {
    let (pn, qn) = match count {
        Count::One => ("position", "quaternion"),
        Count::Path(_) => ("positions", "quaternions"),
    };
    let p = rows(positions, pn, 3, count)?;
    let q = rows(quaternions, qn, 4, count)?;
    let name = |base: &str, k: usize| match count {
        Count::One => base.to_string(),
        Count::Path(_) => format!("{base}[{k}]"),
    };
    (0..p.nrows())
        .map(|k| {
            PoseReference::named(
                &name(pn, k),
                &name(qn, k),
                [p[(k, 0)], p[(k, 1)], p[(k, 2)]],
                [q[(k, 0)], q[(k, 1)], q[(k, 2)], q[(k, 3)]],
            )
            .map_err(|e| PyValueError::new_err(e.to_string()))
        })
        .collect()
}

/// A weight per axis of `what` (`position_weight`, `orientation_weight`): one number for the
/// three axes, or three values (None: `default` for the three); each finite and `>= 0`.
/// Refuses another shape (`ValueError` with the shape expected), a dtype other than float64
/// (`TypeError`) and a negative or non-finite weight (`ValueError` naming `what`, or
/// `what[i]` for the axis).
pub(crate) fn axis_weights(
    obj: Option<&Bound<'_, PyAny>>,
    what: &str,
    default: f64,
) -> PyResult<[f64; 3]> {
    let Some(obj) = obj else {
        return Ok([default; 3]);
    };
    let (w, one) = match obj.extract::<f64>() {
        Ok(w) => ([w; 3], true),
        Err(_) => {
            let v = vector(obj, what, Some(3))?;
            ([v[0], v[1], v[2]], false)
        }
    };
    if let Some(i) = w.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
        let name = if one {
            what.to_string()
        } else {
            format!("{what}[{i}]")
        };
        return Err(PyValueError::new_err(format!(
            "{name} = {} is invalid: a weight must be finite and >= 0",
            w[i]
        )));
    }
    Ok(w)
}
