//! Task-space references from Python: a URDF link frame's pose (position and orientation)
//! tracked along the plan by mpc-task's [`TaskStageTerms`], and its path written through the
//! provider's [`TaskPathWriter`].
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
use model_urdf::{FrameId, KinematicsWorkspace, RigidBodyModel, UrdfModelSource};
use mpc_config::params::ParamValue;
use mpc_controller::MpcController;
use mpc_task::stage_terms::task_general_terms;
use mpc_task::{
    FrameTask, PoseReference, StateLayout, TaskPathWriter, TaskPlacement, TaskStageTerms, TaskTerm,
};
use nalgebra::{DMatrix, UnitQuaternion};
use numpy::{PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// What `set_task` asked for: the frame and its per-axis weights.
#[derive(Debug, Clone)]
pub(crate) struct TaskSpec {
    pub(crate) frame: String,
    pub(crate) position_weight: [f64; 3],
    pub(crate) orientation_weight: [f64; 3],
}

impl TaskSpec {
    fn terms(&self) -> [(TaskTerm, [f64; 3]); 2] {
        [
            (TaskTerm::Position, self.position_weight),
            (TaskTerm::Orientation, self.orientation_weight),
        ]
    }

    /// The frame task on `model`; refuses an unknown frame (naming the nearest links) or a
    /// bad weight, as a `ValueError` naming `frame` or the weights.
    pub(crate) fn frame_task(&self, model: &RigidBodyModel) -> PyResult<FrameTask> {
        FrameTask::new(model, &self.frame, &self.terms())
            .map_err(|e| PyValueError::new_err(format!("set_task: {e}")))
    }
}

/// A task built at configure: the path's writer and what `activate` needs to hold the pose
/// of the start state.
pub(crate) struct LiveTask {
    writer: TaskPathWriter,
    model: RigidBodyModel,
    frame: FrameId,
    kin: KinematicsWorkspace,
    horizon: usize,
}

/// A task: its spec, the parameter values configure wrote for it (so that a second configure
/// recognises them), and the built provider's writer once configured.
pub(crate) struct Task {
    pub(crate) spec: TaskSpec,
    written: Vec<(&'static str, ParamValue)>,
    pub(crate) live: Option<LiveTask>,
}

impl Task {
    pub(crate) fn new(spec: TaskSpec) -> Self {
        Self {
            spec,
            written: Vec::new(),
            live: None,
        }
    }
}

/// The URDF robot of a `set_urdf` source (parsed again: setup time).
pub(crate) fn robot(urdf: &UrdfModelSource) -> PyResult<RigidBodyModel> {
    RigidBodyModel::from_urdf_str(&urdf.urdf)
        .map_err(|e| PyValueError::new_err(format!("robot_description (URDF): {e}")))
}

fn integer(c: &MpcController, name: &str) -> Option<usize> {
    match c.get_parameter(name) {
        Some(ParamValue::Integer(n)) => usize::try_from(n).ok(),
        _ => None,
    }
}

/// The output-cost parameters of `task`: six outputs of `C = 0` (rewritten per stage), the
/// task's weights, an offset of zeros (rewritten per stage), an output-space reference.
fn output_parameters(task: &FrameTask, nx: usize) -> Vec<(&'static str, ParamValue)> {
    let ny = task.ny();
    let d = ParamValue::DoubleArray;
    vec![
        ("C_data", d(vec![0.0; ny * nx])),
        ("W_diag", d(task.weights().to_vec())),
        ("output_offset", d(vec![0.0; ny])),
        ("output_reference", ParamValue::String("outputs".into())),
    ]
}

/// Whether `current` is the parameter's "unset" value: empty arrays, or the default
/// `output_reference` (`outputs`).
fn unset(current: &Option<ParamValue>) -> bool {
    match current {
        None => true,
        Some(ParamValue::DoubleArray(v)) => v.is_empty(),
        Some(ParamValue::String(s)) => s == "outputs",
        Some(_) => false,
    }
}

/// Builds the task's provider on `model` and hands it to the (unconfigured) controller, with
/// the output-cost parameters it needs. Refuses (`ParameterError` naming it) an output-cost
/// parameter the user set (`C_data`, `D_data`, `W_data`, `W_diag`, `output_offset`,
/// `output_reference: states`), and a missing `prediction_horizon`. Allocates (setup time).
pub(crate) fn give_task(
    py: Python<'_>,
    c: &mut MpcController,
    task: &mut Task,
    model: RigidBodyModel,
    linearize_at: &[f64],
) -> PyResult<()> {
    let frame_task = task.spec.frame_task(&model)?;
    let nx = 2 * model.dof();
    let values = output_parameters(&frame_task, nx);
    for name in [
        "C_data",
        "D_data",
        "W_data",
        "W_diag",
        "output_offset",
        "output_reference",
    ] {
        let current = c.get_parameter(name);
        let ours = task
            .written
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v);
        if !unset(&current) && current.as_ref() != ours {
            return Err(parameter_error(
                py,
                name,
                format!("{name}: set_task gives the output cost (the frame's pose error); leave {name} unset (C_data, D_data, W_data, W_diag, output_offset and output_reference are the task's)"),
            ));
        }
    }
    for (name, value) in &values {
        c.set_parameter(name, value.clone())
            .map_err(|e| crate::errors::controller_error(py, e))?;
    }
    task.written = values;
    let Some(horizon) = integer(c, "prediction_horizon") else {
        return Err(parameter_error(
            py,
            "prediction_horizon",
            "prediction_horizon: not set (set_task needs the horizon)".into(),
        ));
    };
    let mut kin = model.kinematics_workspace();
    let q0 = if linearize_at.is_empty() {
        vec![0.0; model.dof()]
    } else {
        linearize_at.to_vec()
    };
    let initial = frame_pose(&model, &mut kin, frame_task.frame(), &q0)?;
    let general = task_general_terms(&frame_task, nx, 0, horizon);
    let at = TaskPlacement {
        output_start: 0,
        row_start: 0,
    };
    let frame = frame_task.frame();
    let (provider, writer) = TaskStageTerms::new(
        model.clone(),
        StateLayout::Interleaved,
        frame_task,
        at,
        horizon,
        initial,
        &general,
    )
    .map_err(|e| PyValueError::new_err(format!("set_task: {e}")))?;
    c.set_stage_terms(Box::new(provider))
        .map_err(|e| crate::errors::controller_error(py, e))?;
    task.live = Some(LiveTask {
        writer,
        model,
        frame,
        kin,
        horizon,
    });
    Ok(())
}

/// The pose of `frame` at the joint positions `q`.
fn frame_pose(
    model: &RigidBodyModel,
    kin: &mut KinematicsWorkspace,
    frame: FrameId,
    q: &[f64],
) -> PyResult<PoseReference> {
    let bad =
        |e: model_urdf::DynamicsError| PyValueError::new_err(format!("the task frame's pose: {e}"));
    model.forward_kinematics(kin, q).map_err(bad)?;
    let p = model.frame_placement(kin, frame).map_err(bad)?;
    let r = nalgebra::Rotation3::from_matrix_unchecked(p.rotation);
    Ok(PoseReference {
        position: p.position,
        orientation: UnitQuaternion::from_rotation_matrix(&r),
    })
}

impl LiveTask {
    /// Holds the frame's pose at the state `x0` (interleaved `[q1, qd1, …]`) at every stage.
    pub(crate) fn hold_pose_of(&mut self, x0: &[f64]) -> PyResult<()> {
        let q: Vec<f64> = x0.iter().step_by(2).copied().collect();
        let pose = frame_pose(&self.model, &mut self.kin, self.frame, &q)?;
        self.writer.path_mut().poses.fill(pose);
        self.writer.publish();
        Ok(())
    }

    /// The horizon N: how many poses a path has.
    pub(crate) fn horizon(&self) -> usize {
        self.horizon
    }

    /// Publishes `poses` as the path: one pose for every stage, or N of them.
    pub(crate) fn publish(&mut self, poses: &[PoseReference]) {
        let path = &mut self.writer.path_mut().poses;
        match poses {
            [one] => path.fill(*one),
            all => path.copy_from_slice(all),
        }
        self.writer.publish();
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
/// three axes, or three values (None: `default` for the three); each finite and `>= 0`. Refuses another shape (`ValueError`
/// with the shape expected), a dtype other than float64 (`TypeError`) and a negative or
/// non-finite weight (`ValueError` naming `what`, or `what[i]` for the axis).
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
