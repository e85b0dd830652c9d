//! A [`StageTerms`] provider for the controller: a frame's task outputs (and, optionally, its
//! Cartesian rows) linearised at each stage's planned state, every cycle.
//!
//! For stage `k` (`u_k` and the state `x_{k+1}` it leads to) the provider takes the planned
//! state `x̄_k` — point `k + age` of the last usable plan (the plan shifted by the steps it
//! has aged, the last point repeated past its end), or the measured state when there is no
//! plan — and writes, into the general terms the solver was built with:
//!
//! * rows `out..out+ny` of `C_k`: `∂h/∂x (x̄_k)` ([`FrameTask::linearize`]);
//! * the same entries of the output offset `e_k`: `h(x̄_k) − C_k x̄_k − ŷ_k`, so that the
//!   output `C_k x + e_k` is the linearised *tracking error* `h(x) − ŷ_k` and its entries of
//!   the controller's reference are 0 — the stage's pose reference `ŷ_k` is folded into the
//!   offset, since the orientation error is measured against it anyway;
//! * with rows, rows `row..row+nc` of `G_k` and their upper bounds `h_k`
//!   ([`CartesianRows::linearize`]), leaving every other row to other providers.
//!
//! When the cycle keeps the prediction model's later stages
//! ([`StagePoint::keep_later_stages`]: a `per_step_batched` model between the hand-overs of
//! its sweeps), each of stages `1 … N−1` whose planned state is within 10⁻² (rad or m, every
//! entry) of the one it was last linearised at keeps its linearisation too: its `C_k` and rows
//! stay as they are (bitwise, so that the solver refactors stage 0 alone), and only the offset
//! follows the new path — the outputs evaluated again at the stage's last linearisation point
//! for the stage's new pose ([`FrameTask::outputs_at`]), `O(ny)` per stage instead of the
//! kinematics. Stage 0, and a stage that moved further, are linearised again.
//! (An orientation row's `C_k` then holds the right Jacobian of the pose it was linearised
//! for; the pose moves little between two sweeps, and the next sweep renews it.)
//!
//! The pose to track at each stage comes from a [`TaskPathWriter`] (a wait-free triple
//! buffer): the caller writes `N` poses for the grid's times and publishes; each cycle reads
//! the newest. Nothing allocates per cycle.

use crate::error::TaskError;
use crate::output::{FramePoint, FrameTask};
use crate::reference::{PoseReference, TwistReference};
use crate::rows::CartesianRows;
use crate::workspace::{StateLayout, TaskWorkspace};
use model_urdf::RigidBodyModel;
use mpc_traits::terms::{GeneralTerms, ReferenceSpace, StagePoint, StageTerms};
use mpc_traits::ModelError;
use nalgebra::DMatrix;
use triple_buffer::{Input, Output};

/// The pose (and twist) to track at each of the `N` stages.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskPath {
    /// Stage `k`'s pose (for `x_{k+1}`), `N` of them.
    pub poses: Vec<PoseReference>,
    /// Stage `k`'s twist (read by velocity terms only), `N` of them.
    pub twists: Vec<TwistReference>,
}

/// Writes the path the provider tracks, from any thread (the provider reads the newest one
/// at its next cycle, wait-free).
pub struct TaskPathWriter {
    input: Input<TaskPath>,
}

impl std::fmt::Debug for TaskPathWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TaskPathWriter").finish_non_exhaustive()
    }
}

impl TaskPathWriter {
    /// The path being written: the triple buffer's input buffer, which after a
    /// [`publish`](Self::publish) holds an earlier path (the initial one or one published
    /// before), not necessarily the last one. Write every pose you rely on, then publish. No
    /// allocation.
    pub fn path_mut(&mut self) -> &mut TaskPath {
        self.input.input_buffer_mut()
    }

    /// Hands the path written to the provider. No allocation, no lock.
    pub fn publish(&mut self) {
        self.input.publish();
    }

    /// Sets stage `k`'s pose from a position (m) and a quaternion `[w, x, y, z]`; refuses a
    /// non-finite value or a non-unit quaternion naming `path[k].position` or
    /// `path[k].orientation` (the error allocates; success does not), and `k ≥ N`. Writes the
    /// buffer of [`path_mut`](Self::path_mut): after a publish the other stages hold an
    /// earlier path, so set every stage before publishing.
    pub fn set_pose(
        &mut self,
        k: usize,
        position: [f64; 3],
        wxyz: [f64; 4],
    ) -> Result<(), TaskError> {
        let poses = &mut self.input.input_buffer_mut().poses;
        let n = poses.len();
        if k >= n {
            return Err(TaskError::Dimension {
                argument: "k (a stage of the path)",
                expected: crate::error::Size::Len(n),
                got: crate::error::Size::Len(k + 1),
            });
        }
        let check = PoseReference::new(position, wxyz);
        poses[k] = check.map_err(|e| rename(e, k))?;
        Ok(())
    }
}

/// The field of a pose error, with its stage (`path[3].orientation`).
fn rename(e: TaskError, k: usize) -> TaskError {
    match e {
        TaskError::NonUnitQuaternion { field, norm } => TaskError::NonUnitQuaternion {
            field: format!("path[{k}].{field}"),
            norm,
        },
        TaskError::InvalidValue {
            field,
            index,
            value,
            expected,
        } => TaskError::InvalidValue {
            field: format!("path[{k}].{field}"),
            index,
            value,
            expected,
        },
        other => other,
    }
}

/// Where the provider's terms go in the general terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TaskPlacement {
    /// The first of the task's `ny` output rows (of `C`, `W` and the offset; they must be
    /// among the outputs that track the reference).
    pub output_start: usize,
    /// The first of the rows' `nc` general rows (with [`TaskStageTerms::with_rows`]).
    pub row_start: usize,
}

/// The provider of the [module docs](self).
pub struct TaskStageTerms {
    model: RigidBodyModel,
    ws: TaskWorkspace,
    task: FrameTask,
    rows: Option<CartesianRows>,
    at: TaskPlacement,
    horizon: usize,
    path: Output<TaskPath>,
    y: Vec<f64>,
    y_ref: Vec<f64>,
    c: DMatrix<f64>,
    g: DMatrix<f64>,
    h: Vec<f64>,
    /// Per stage, where the frame was at its last linearisation and `C_k x̄_k` of the task's
    /// rows (`N · ny`), for the offsets of a stage that keeps its linearisation.
    points: Vec<FramePoint>,
    cx: Vec<f64>,
    /// Per stage, the state it was last linearised at (`N · nx`).
    linearized_at: Vec<f64>,
    /// True once every stage has been linearised (and none failed since).
    linearized: bool,
}

impl std::fmt::Debug for TaskStageTerms {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TaskStageTerms")
            .field("frame", &self.task.frame_name())
            .field("placement", &self.at)
            .field("horizon", &self.horizon)
            .finish()
    }
}

/// A structure error of [`TaskStageTerms::new`]: the general-terms field and what it must be.
fn structure(field: &str, expected: String) -> TaskError {
    TaskError::Structure {
        field: field.to_owned(),
        expected,
    }
}

impl TaskStageTerms {
    /// A provider of `task`'s outputs for a controller of `horizon` stages whose state is
    /// `model`'s in `layout` (the controller's URDF state is [`StateLayout::Interleaved`]),
    /// holding `initial` as the pose of every stage until a path is written. `general` is the
    /// configured general terms it will update: it needs an output cost with an
    /// output-space reference whose offset is present and whose reference values cover
    /// outputs `at.output_start .. + task.ny()`, and whose `C` has the state's `nx` columns;
    /// refused naming the field otherwise ([`TaskError::Structure`]). Allocates (setup time),
    /// `O(N (n + ny) + ny n)`. Returns the writer of the path it tracks.
    pub fn new(
        model: RigidBodyModel,
        layout: StateLayout,
        task: FrameTask,
        at: TaskPlacement,
        horizon: usize,
        initial: PoseReference,
        general: &GeneralTerms,
    ) -> Result<(Self, TaskPathWriter), TaskError> {
        let ws = TaskWorkspace::new(&model, layout);
        let nx = ws.nx();
        check_output_structure(general, &task, at.output_start, nx)?;
        let path = TaskPath {
            poses: vec![initial; horizon],
            twists: vec![TwistReference::default(); horizon],
        };
        let (input, output) = triple_buffer::triple_buffer(&path);
        let ny = task.ny();
        Ok((
            Self {
                model,
                ws,
                task,
                rows: None,
                at,
                horizon,
                path: output,
                y: vec![0.0; ny],
                y_ref: vec![0.0; ny],
                c: DMatrix::zeros(ny, nx),
                g: DMatrix::zeros(0, nx),
                h: Vec::new(),
                points: vec![
                    FramePoint {
                        position: nalgebra::Vector3::zeros(),
                        rotation: nalgebra::Matrix3::identity(),
                        linear: nalgebra::Vector3::zeros(),
                        angular: nalgebra::Vector3::zeros(),
                    };
                    horizon
                ],
                cx: vec![0.0; horizon * ny],
                linearized_at: vec![0.0; horizon * nx],
                linearized: false,
            },
            TaskPathWriter { input },
        ))
    }

    /// Adds Cartesian rows, written into general rows `at.row_start .. + rows.nc()` of every
    /// stage (upper bounds; at build their lower bounds must be `−∞` and their upper bounds
    /// finite). Refused ([`TaskError::Structure`]) naming `general.rows` when the configured
    /// rows do not hold them, `general.rows.lower/upper` when those bounds are otherwise.
    /// Allocates (setup time), `O(N nc + nc n)`.
    pub fn with_rows(
        mut self,
        rows: CartesianRows,
        general: &GeneralTerms,
    ) -> Result<Self, TaskError> {
        let nc = rows.nc();
        let Some(r) = &general.rows else {
            return Err(structure(
                "general.rows",
                format!("general rows (at least {} of them)", self.at.row_start + nc),
            ));
        };
        if r.nc() < self.at.row_start + nc {
            return Err(structure(
                "general.rows",
                format!(
                    "at least {} rows per stage (the Cartesian rows at {}..{}), got {}",
                    self.at.row_start + nc,
                    self.at.row_start,
                    self.at.row_start + nc,
                    r.nc()
                ),
            ));
        }
        for k in 0..r.lower.values().len() {
            let lower = &r.lower.values()[k][self.at.row_start..self.at.row_start + nc];
            let upper = &r.upper.values()[k][self.at.row_start..self.at.row_start + nc];
            if lower.iter().any(|l| *l != f64::NEG_INFINITY) || upper.iter().any(|u| !u.is_finite())
            {
                return Err(structure(
                    "general.rows.lower/upper",
                    format!(
                        "rows {}..{}: lower −∞ and a finite upper bound (a half-space row a·p ≤ b)",
                        self.at.row_start,
                        self.at.row_start + nc
                    ),
                ));
            }
        }
        let nx = self.ws.nx();
        self.g = DMatrix::zeros(nc, nx);
        self.h = vec![0.0; nc];
        self.rows = Some(rows);
        Ok(self)
    }

    /// The task it provides.
    pub fn task(&self) -> &FrameTask {
        &self.task
    }

    /// The planned state for stage `k` (see the [module docs](self)).
    fn planned<'a>(&self, at: &StagePoint<'a>, k: usize) -> &'a [f64] {
        let nx = self.ws.nx();
        let points = at.plan_states.len() / nx;
        if points == 0 {
            return at.x0;
        }
        let i = (k + at.age).min(points - 1);
        &at.plan_states[i * nx..(i + 1) * nx]
    }

    /// Stage `k`'s values into `terms`. No allocation.
    fn write_stage(
        &mut self,
        x: &[f64],
        k: usize,
        terms: &mut GeneralTerms,
    ) -> Result<(), ModelError> {
        let velocity = self.task.terms().iter().any(|t| {
            matches!(
                t,
                crate::TaskTerm::LinearVelocity | crate::TaskTerm::AngularVelocity
            )
        });
        let set = if velocity {
            self.ws.set_state(&self.model, x)
        } else {
            self.ws.set_positions(&self.model, x)
        };
        set.map_err(|_| {
            failed("a planned state is not a state of the arm (length or a non-finite entry)")
        })?;
        let path = self.path.output_buffer();
        let (pose, twist) = (&path.poses[k], &path.twists[k]);
        self.points[k] = self
            .task
            .linearize(&self.model, &mut self.ws, pose, &mut self.y, &mut self.c)
            .map_err(|_| failed("the task's kinematics failed at a planned state"))?;
        self.task
            .reference(pose, twist, &mut self.y_ref)
            .map_err(|_| failed("the task's reference"))?;
        let o = terms
            .output
            .as_mut()
            .ok_or_else(|| failed("the general terms lost their output cost"))?;
        let (c, e) = (
            &mut o.c.values_mut()[k],
            &mut o
                .offset
                .as_mut()
                .ok_or_else(|| failed("the output cost lost its offset"))?
                .values_mut()[k],
        );
        let (s, ny) = (self.at.output_start, self.task.ny());
        for i in 0..ny {
            let mut cx = 0.0;
            for j in 0..self.c.ncols() {
                let v = self.c[(i, j)];
                c[(s + i, j)] = v;
                cx += v * x[j];
            }
            self.cx[k * ny + i] = cx;
            e[s + i] = self.y[i] - cx - self.y_ref[i];
        }
        if let Some(rows) = &self.rows {
            rows.linearize(&self.model, &mut self.ws, &mut self.g, &mut self.h)
                .map_err(|_| failed("the Cartesian rows' kinematics failed at a planned state"))?;
            let r = terms
                .rows
                .as_mut()
                .ok_or_else(|| failed("the general terms lost their rows"))?;
            let (g, upper) = (&mut r.g.values_mut()[k], &mut r.upper.values_mut()[k]);
            let s = self.at.row_start;
            for i in 0..rows.nc() {
                for j in 0..self.g.ncols() {
                    g[(s + i, j)] = self.g[(i, j)];
                }
                upper[s + i] = self.h[i];
            }
        }
        Ok(())
    }
}

impl TaskStageTerms {
    /// Stage `k`'s offset for the newest path at its last linearisation (module docs):
    /// `C_k` and the rows stay. No allocation, no kinematics.
    fn refresh_offset(&mut self, k: usize, terms: &mut GeneralTerms) -> Result<(), ModelError> {
        let path = self.path.output_buffer();
        let (pose, twist) = (&path.poses[k], &path.twists[k]);
        self.task
            .outputs_at(&self.points[k], pose, &mut self.y)
            .map_err(|_| failed("the task's outputs"))?;
        self.task
            .reference(pose, twist, &mut self.y_ref)
            .map_err(|_| failed("the task's reference"))?;
        let e = &mut terms
            .output
            .as_mut()
            .and_then(|o| o.offset.as_mut())
            .ok_or_else(|| failed("the output cost lost its offset"))?
            .values_mut()[k];
        let (s, ny) = (self.at.output_start, self.task.ny());
        for i in 0..ny {
            e[s + i] = self.y[i] - self.cx[k * ny + i] - self.y_ref[i];
        }
        Ok(())
    }
}

/// How far (rad or m, any entry of the state) a stage's planned state may have moved from the
/// one it was linearised at and still keep that linearisation (docs/formulation.md, "Kept
/// stages"). Other providers that keep stages on the same schedule, such as the collision
/// rows' (`mpc_collision::CollisionStageTerms::keeping_stages`), can use it too, so that the
/// stages they keep are the ones kept here.
pub const KEEP_TOLERANCE: f64 = 1e-2;

fn failed(what: &'static str) -> ModelError {
    ModelError::Linearization { what }
}

/// The output cost must hold the task's rows among those that track the reference, with an
/// offset.
fn check_output_structure(
    general: &GeneralTerms,
    task: &FrameTask,
    start: usize,
    nx: usize,
) -> Result<(), TaskError> {
    let Some(o) = &general.output else {
        return Err(structure(
            "general.output",
            "an output cost (C, W) holding the task's outputs".into(),
        ));
    };
    let end = start + task.ny();
    let ReferenceSpace::Outputs { dim } = o.reference else {
        return Err(structure(
            "general.output.reference",
            "an output-space reference (the task's entries of it are 0)".into(),
        ));
    };
    if end > dim {
        return Err(structure(
            "general.output.c",
            format!("the task's outputs {start}..{end} among the {dim} that track the reference"),
        ));
    }
    if o.c.at(0).ncols() != nx {
        return Err(structure(
            "general.output.c",
            format!("{nx} columns (the arm's state), got {}", o.c.at(0).ncols()),
        ));
    }
    if o.offset.is_none() {
        return Err(structure(
            "general.output.offset",
            format!(
                "an offset of {dim} values (output_offset), which the provider rewrites per stage"
            ),
        ));
    }
    Ok(())
}

impl StageTerms for TaskStageTerms {
    /// Reads the newest path, then writes every stage's `C_k` rows, offset entries and (with
    /// rows) `G_k` rows and upper bounds at its planned state — or, when the cycle keeps the
    /// later stages ([module docs](self)), stage 0 in full and only the offsets of the later
    /// stages that did not move. Refuses ([`ModelError::Linearization`]: a fallback cycle)
    /// general terms that are not given once per stage, and a planned state the kinematics
    /// refuse. `O(N (b + (ny + nc) n))`, no allocation.
    fn update(&mut self, at: &StagePoint<'_>, terms: &mut GeneralTerms) -> Result<(), ModelError> {
        self.path.update();
        let per_stage = terms.output.as_ref().is_some_and(|o| {
            o.c.values().len() == self.horizon
                && o.offset
                    .as_ref()
                    .is_some_and(|e| e.values().len() == self.horizon)
        });
        if !per_stage {
            return Err(failed("the task's output terms must be given once per stage (GeneralTerms::per_stage; the controller does this at configure)"));
        }
        if self.rows.is_some()
            && terms.rows.as_ref().is_none_or(|r| {
                r.g.values().len() != self.horizon || r.upper.values().len() != self.horizon
            })
        {
            return Err(failed("the task's rows must be given once per stage"));
        }
        let keep = at.keep_later_stages && self.linearized;
        self.linearized = false;
        let nx = self.ws.nx();
        for k in 0..self.horizon {
            let x = self.planned(at, k);
            let point = &mut self.linearized_at[k * nx..(k + 1) * nx];
            let moved = x
                .iter()
                .zip(point.iter())
                .any(|(a, b)| (a - b).abs() > KEEP_TOLERANCE);
            if keep && k > 0 && !moved {
                self.refresh_offset(k, terms)?;
            } else {
                point.copy_from_slice(x);
                self.write_stage(x, k, terms)?;
            }
        }
        self.linearized = true;
        Ok(())
    }
}

/// General terms that hold `task`'s outputs (rows `0..ny` of an output cost tracking an
/// output-space reference of `ny` values, `W = diag(task weights)`, `C = 0` and offset 0
/// until the provider's first cycle) and, with `nc > 0`, `nc` general rows on the state
/// (`G = 0`, `−∞ ≤ · ≤ 0` until then), every value once per stage for `horizon` stages: the
/// structure a solver is built with for a [`TaskStageTerms`] at
/// `TaskPlacement { output_start: 0, row_start: 0 }`. Allocates (setup time),
/// `O(N ((ny + nc) nx + ny²))`.
pub fn task_general_terms(task: &FrameTask, nx: usize, nc: usize, horizon: usize) -> GeneralTerms {
    use mpc_traits::terms::{GeneralRows, OutputCost, PerStage};
    let ny = task.ny();
    let w = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(task.weights()));
    let output = OutputCost {
        c: PerStage::same(DMatrix::zeros(ny, nx)),
        d: None,
        w: PerStage::same(w),
        reference: ReferenceSpace::Outputs { dim: ny },
        terminal: None,
        offset: Some(PerStage::same(nalgebra::DVector::zeros(ny))),
    };
    let rows = (nc > 0).then(|| GeneralRows {
        g: PerStage::same(DMatrix::zeros(nc, nx)),
        h: None,
        lower: PerStage::same(vec![f64::NEG_INFINITY; nc]),
        upper: PerStage::same(vec![0.0; nc]),
        soft: vec![],
    });
    GeneralTerms {
        output: Some(output),
        rows,
        ..Default::default()
    }
    .per_stage(horizon)
}
