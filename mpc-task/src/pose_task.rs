//! A frame's pose tracked by a controller through its output cost: what a front end (the
//! Python package, the C ABI, the DDS node) needs to hand a [`TaskStageTerms`] to the
//! controller and to write its poses afterwards.
//!
//! The task owns the controller's output-cost parameters ([`OWNED_PARAMETERS`]): six outputs
//! (position, orientation error) of `C = 0`, `W_diag` the task's weights, an offset of zeros
//! (the provider rewrites `C_k` and the offset per stage) and `output_reference: outputs`.
//! [`ControllerTask::parameters`] lists the values to write and refuses a value of the
//! user's in any of them; [`ControllerTask::build`] makes the provider (to give the
//! controller) and keeps its writer ([`PoseTask`]): the pose of the start state held
//! ([`PoseTask::hold_pose_of`]), one pose or a path of `N` published
//! ([`PoseTask::publish`]). Everything here is setup time and allocates, except
//! [`frame_pose`] (forward kinematics, no allocation) and [`PoseTask::publish`], which only
//! copies and hands over (wait-free, no allocation).

use crate::error::{Size, TaskError};
use crate::output::{FrameTask, TaskTerm};
use crate::reference::PoseReference;
use crate::stage_terms::{task_general_terms, TaskPathWriter, TaskPlacement, TaskStageTerms};
use crate::workspace::StateLayout;
use model_urdf::{FrameId, KinematicsWorkspace, RigidBodyModel};
use mpc_config::params::ParamValue;
use nalgebra::{Rotation3, UnitQuaternion};

/// The controller parameters a pose task owns: a value of the user's in any of them is
/// refused (the task gives the output cost).
pub const OWNED_PARAMETERS: [&str; 6] = [
    "C_data",
    "D_data",
    "W_data",
    "W_diag",
    "output_offset",
    "output_reference",
];

/// The front ends' default position weight (the DDS node, Python, the C ABI), 1/m² per axis.
pub const DEFAULT_POSITION_WEIGHT: f64 = 1.0e6;
/// The front ends' default orientation weight, 1/rad² per axis.
pub const DEFAULT_ORIENTATION_WEIGHT: f64 = 1.0e4;

/// What a front end asks for: the frame (a URDF link) and its per-axis weights.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseTaskSpec {
    /// The link whose origin and axes are tracked.
    pub frame: String,
    /// Weights of the position error along world x, y, z, 1/m².
    pub position_weight: [f64; 3],
    /// Weights of the orientation error (a rotation vector in the frame's axes), 1/rad².
    pub orientation_weight: [f64; 3],
}

impl PoseTaskSpec {
    /// The frame task on `model`: position and orientation error with the spec's weights.
    /// Refuses an unknown frame (naming `frame` and the nearest links) and a negative or
    /// non-finite weight (naming the weight). Allocates.
    pub fn frame_task(&self, model: &RigidBodyModel) -> Result<FrameTask, TaskError> {
        check_weights("position_weight", &self.position_weight)?;
        check_weights("orientation_weight", &self.orientation_weight)?;
        FrameTask::new(
            model,
            &self.frame,
            &[
                (TaskTerm::Position, self.position_weight),
                (TaskTerm::Orientation, self.orientation_weight),
            ],
        )
    }
}

fn check_weights(field: &str, w: &[f64; 3]) -> Result<(), TaskError> {
    crate::error::check_values(field, w, true)
}

/// The owned parameter `name` set by the user: the error naming it.
fn owned(name: &'static str) -> TaskError {
    TaskError::Parameter {
        name,
        message: format!(
            "{name}: the pose task gives the output cost (the frame's pose error); leave {name} unset (C_data, D_data, W_data, W_diag, output_offset and output_reference are the task's)"
        ),
    }
}

/// Whether `current` is the parameter's "unset" value: absent, an empty array, or the default
/// `output_reference` (`outputs`).
fn unset(current: &Option<ParamValue>) -> bool {
    match current {
        None => true,
        Some(ParamValue::DoubleArray(v)) => v.is_empty(),
        Some(ParamValue::String(s)) => s == "outputs",
        Some(_) => false,
    }
}

/// The output-cost parameters of `task` for a state of `nx` values.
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

/// A pose task of a controller: its spec, the parameter values written for it (so that a
/// second configure recognises them as the task's, not the user's), and the live writer once
/// built.
#[derive(Debug)]
pub struct ControllerTask {
    /// What was asked for.
    pub spec: PoseTaskSpec,
    written: Vec<(&'static str, ParamValue)>,
    live: Option<PoseTask>,
}

/// What the controller must be given for a task: the parameter values and the horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskParameters {
    /// The output-cost parameters to set, in order.
    pub values: Vec<(&'static str, ParamValue)>,
    /// The controller's `prediction_horizon`: the path's length `N`.
    pub horizon: usize,
}

impl ControllerTask {
    /// A task not yet built.
    pub fn new(spec: PoseTaskSpec) -> Self {
        Self {
            spec,
            written: Vec::new(),
            live: None,
        }
    }

    /// Replaces what is asked for by `spec` (a front end's second `set_task`), keeping the
    /// record of the values written for the earlier spec, so that the next
    /// [`parameters`](Self::parameters) still recognises them as the task's and not the
    /// user's. Drops the writer of an earlier build. `O(1)`, no allocation.
    pub fn replace_spec(&mut self, spec: PoseTaskSpec) {
        self.spec = spec;
        self.live = None;
    }

    /// A front end's `set_task`: gives `spec` to the task in `slot` with
    /// [`replace_spec`](Self::replace_spec) (its record kept), or puts a
    /// [`new`](Self::new) one there. `O(1)`, no allocation.
    pub fn set_in(slot: &mut Option<Self>, spec: PoseTaskSpec) {
        match slot.as_mut() {
            Some(t) => t.replace_spec(spec),
            None => *slot = Some(Self::new(spec)),
        }
    }

    /// The parameter values to write on a controller whose parameters `current` reads, for
    /// `model` (the state is its `2·dof` interleaved positions and velocities). Drops the
    /// writer of an earlier build. Refuses (naming the parameter, [`TaskError::Parameter`])
    /// a value of the user's in an [owned parameter](OWNED_PARAMETERS) and a
    /// `prediction_horizon` that is not a positive integer, and what
    /// [`PoseTaskSpec::frame_task`] refuses. Allocates, `O(ny · n)` (the zero `C_data`).
    pub fn parameters(
        &mut self,
        model: &RigidBodyModel,
        current: impl Fn(&str) -> Option<ParamValue>,
    ) -> Result<TaskParameters, TaskError> {
        self.live = None;
        let task = self.spec.frame_task(model)?;
        for name in OWNED_PARAMETERS {
            let now = current(name);
            let ours = self
                .written
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v);
            if !unset(&now) && now.as_ref() != ours {
                return Err(owned(name));
            }
        }
        let horizon = match current("prediction_horizon") {
            Some(ParamValue::Integer(n)) if n > 0 => n as usize,
            _ => {
                return Err(TaskError::Parameter {
                    name: "prediction_horizon",
                    message: "prediction_horizon: not set (a pose task needs the horizon)".into(),
                })
            }
        };
        let values = output_parameters(&task, 2 * model.dof());
        self.written = values.clone();
        Ok(TaskParameters { values, horizon })
    }

    /// Builds the provider for `horizon` stages on `model`, holding the frame's pose at the
    /// joint positions `q0` (empty: all zero) until a pose is published; keeps the writer
    /// ([`live`](Self::live)). Give the returned provider to the controller
    /// (`set_stage_terms`) after writing [`parameters`](Self::parameters)' values. Refuses
    /// what [`PoseTaskSpec::frame_task`] and the kinematics refuse (a non-empty `q0` of the
    /// wrong length or not finite, as [`TaskError::Kinematics`]). Allocates,
    /// `O(N ny (n + ny))`.
    pub fn build(
        &mut self,
        model: RigidBodyModel,
        horizon: usize,
        q0: &[f64],
    ) -> Result<TaskStageTerms, TaskError> {
        self.live = None;
        let task = self.spec.frame_task(&model)?;
        let nx = 2 * model.dof();
        let mut kin = model.kinematics_workspace();
        let zeros = vec![0.0; model.dof()];
        let q0 = if q0.is_empty() { &zeros[..] } else { q0 };
        let frame = task.frame();
        let initial = frame_pose(&model, &mut kin, frame, q0)?;
        let general = task_general_terms(&task, nx, 0, horizon);
        let at = TaskPlacement {
            output_start: 0,
            row_start: 0,
        };
        let (provider, writer) = TaskStageTerms::new(
            model.clone(),
            StateLayout::Interleaved,
            task,
            at,
            horizon,
            initial,
            &general,
        )?;
        self.live = Some(PoseTask {
            writer,
            model,
            frame,
            kin,
            horizon,
        });
        Ok(provider)
    }

    /// The writer of the last build, if any.
    pub fn live(&mut self) -> Option<&mut PoseTask> {
        self.live.as_mut()
    }
}

/// The pose of `frame` at the joint positions `q`. Refuses, as [`TaskError::Kinematics`], a
/// wrong length or a non-finite position (naming `q`), a workspace sized for another model
/// and a frame out of the model's range. `O(b)`, allocates nothing.
pub fn frame_pose(
    model: &RigidBodyModel,
    kin: &mut KinematicsWorkspace,
    frame: FrameId,
    q: &[f64],
) -> Result<PoseReference, TaskError> {
    model.forward_kinematics(kin, q)?;
    let p = model.frame_placement(kin, frame)?;
    let r = Rotation3::from_matrix_unchecked(p.rotation);
    Ok(PoseReference {
        position: p.position,
        orientation: UnitQuaternion::from_rotation_matrix(&r),
    })
}

/// The writer of a built task's path, with what holding the start pose needs.
#[derive(Debug)]
pub struct PoseTask {
    writer: TaskPathWriter,
    model: RigidBodyModel,
    frame: FrameId,
    kin: KinematicsWorkspace,
    horizon: usize,
}

impl PoseTask {
    /// Holds the frame's pose at the state `x0` (interleaved `[q1, qd1, …]`) at every stage.
    /// Refuses a state of the wrong length (naming `x0`) or with a non-finite position (the
    /// kinematics' error, naming `q`; the velocities are not read). Allocates (setup time:
    /// call it before activation); `O(b + N)`.
    pub fn hold_pose_of(&mut self, x0: &[f64]) -> Result<(), TaskError> {
        if x0.len() != 2 * self.model.dof() {
            return Err(TaskError::Dimension {
                argument: "x0",
                expected: Size::Len(2 * self.model.dof()),
                got: Size::Len(x0.len()),
            });
        }
        let q: Vec<f64> = x0.iter().step_by(2).copied().collect();
        let pose = frame_pose(&self.model, &mut self.kin, self.frame, &q)?;
        self.publish(&[pose])
    }

    /// The URDF's root link: the frame the poses are in.
    pub fn root_frame(&self) -> &str {
        &self.model.chain().root_link
    }

    /// The horizon `N`: how many poses a path has.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// Publishes `poses` as the path: one pose for every stage, or `N` of them (stage `k`'s
    /// pose for the state `x_{k+1}`). Refuses another count (naming `poses`), changing
    /// nothing. Wait-free, `O(N)`, no allocation.
    pub fn publish(&mut self, poses: &[PoseReference]) -> Result<(), TaskError> {
        let path = &mut self.writer.path_mut().poses;
        match poses {
            [one] => path.fill(*one),
            all if all.len() == path.len() => path.copy_from_slice(all),
            all => {
                return Err(TaskError::Dimension {
                    argument: "poses",
                    expected: Size::Len(self.horizon),
                    got: Size::Len(all.len()),
                })
            }
        }
        self.writer.publish();
        Ok(())
    }
}

/// The poses of `positions` (`3·n` values, `x, y, z` per pose, metres) and `quaternions`
/// (`4·n`, `w, x, y, z` per pose), named `{positions}[k]` / `{quaternions}[k]` in the errors
/// when `n > 1` (the bare names for one pose). Refuses lengths that are not `3·n` and `4·n`
/// for the same `n ≥ 1`, a non-finite value and a non-unit quaternion (see
/// [`PoseReference::named`]). Allocates (the poses and an error's text), `O(n)`.
pub fn poses_from_values(
    positions_name: &'static str,
    positions: &[f64],
    quaternions_name: &'static str,
    quaternions: &[f64],
) -> Result<Vec<PoseReference>, TaskError> {
    let n = positions.len() / 3;
    if n == 0 || positions.len() % 3 != 0 {
        return Err(TaskError::Dimension {
            argument: positions_name,
            expected: Size::Len(3 * n.max(1)),
            got: Size::Len(positions.len()),
        });
    }
    if quaternions.len() != 4 * n {
        return Err(TaskError::Dimension {
            argument: quaternions_name,
            expected: Size::Len(4 * n),
            got: Size::Len(quaternions.len()),
        });
    }
    let name = |base: &str, k: usize| {
        if n == 1 {
            base.to_string()
        } else {
            format!("{base}[{k}]")
        }
    };
    (0..n)
        .map(|k| {
            let p = &positions[3 * k..3 * k + 3];
            let q = &quaternions[4 * k..4 * k + 4];
            PoseReference::named(
                &name(positions_name, k),
                &name(quaternions_name, k),
                [p[0], p[1], p[2]],
                [q[0], q[1], q[2], q[3]],
            )
        })
        .collect()
}
