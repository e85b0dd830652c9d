//! A frame's task outputs `y = h(x)` and their linearisation `(y, ∂y/∂x)`.

use crate::error::{check_len, check_shape, check_values, TaskError};
use crate::reference::{PoseReference, TwistReference};
use crate::so3::{log3, right_jacobian_inverse};
use crate::workspace::TaskWorkspace;
use model_urdf::{FrameId, FrameMotion, ReferenceFrame, RigidBodyModel};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Where a frame was when its outputs were linearised, as [`FrameTask::linearize`] found it:
/// what [`FrameTask::outputs_at`] needs to evaluate the outputs again for another reference
/// without the kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FramePoint {
    /// The frame's position in the world (m).
    pub position: Vector3<f64>,
    /// Its orientation in the world.
    pub rotation: Matrix3<f64>,
    /// Its linear and angular velocity in the world (zero unless a velocity term is tracked).
    pub linear: Vector3<f64>,
    /// See [`linear`](Self::linear).
    pub angular: Vector3<f64>,
}

/// One three-row output of a frame (all in world axes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskTerm {
    /// The frame origin's position `p(q)`, m. Reference: the pose's position.
    Position,
    /// The orientation error `log(R_refᵀ R(q))`, rad (a rotation vector in the frame's axes,
    /// `|e| ≤ π`, see [`so3`](crate::so3)). Reference: 0.
    Orientation,
    /// The frame origin's velocity `ṗ = J_v(q) v`, m/s. Reference: the twist's linear part.
    LinearVelocity,
    /// The angular velocity `ω = J_ω(q) v`, rad/s. Reference: the twist's angular part.
    AngularVelocity,
}

impl TaskTerm {
    fn needs_velocity_derivative(self) -> bool {
        matches!(self, TaskTerm::LinearVelocity | TaskTerm::AngularVelocity)
    }
}

/// The outputs of one link frame, three rows per [`TaskTerm`] in the order given, each row
/// with its weight.
///
/// ```
/// use mpc_task::{FrameTask, PoseReference, StateLayout, TaskTerm, TaskWorkspace};
/// # let urdf = include_str!("../../rrbot/description/rrbot.urdf");
/// let model = model_urdf::RigidBodyModel::from_urdf_str(urdf).unwrap();
/// let task = FrameTask::new(&model, "tool_link", &[
///     (TaskTerm::Position, [100.0, 100.0, 100.0]),
///     (TaskTerm::Orientation, [1.0, 1.0, 1.0]),
/// ]).unwrap();
/// let mut ws = TaskWorkspace::new(&model, StateLayout::Stacked);
/// let (mut y, mut c) = (vec![0.0; task.ny()], nalgebra::DMatrix::zeros(task.ny(), 4));
/// let pose = PoseReference::new([0.0, 0.1, 1.9], [1.0, 0.0, 0.0, 0.0]).unwrap();
/// ws.set_state(&model, &[0.1, -0.2, 0.0, 0.0]).unwrap();
/// task.linearize(&model, &mut ws, &pose, &mut y, &mut c).unwrap();
/// // y ≈ ȳ + C (x − x̄) near x̄ = [0.1, −0.2, 0, 0].
/// assert_eq!(task.weights()[0], 100.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTask {
    frame_name: String,
    frame: FrameId,
    terms: Vec<TaskTerm>,
    weights: Vec<f64>,
    velocity_derivative: bool,
}

impl FrameTask {
    /// The outputs `terms` (each with its three per-axis weights, finite and `≥ 0`) of the
    /// URDF link `frame`. Refuses an unknown link (field `frame`, with the nearest names), no
    /// terms (field `terms`) and a bad weight (field `weights`). Allocates (setup time).
    pub fn new(
        model: &RigidBodyModel,
        frame: &str,
        terms: &[(TaskTerm, [f64; 3])],
    ) -> Result<Self, TaskError> {
        let id = model
            .frame_id(frame)
            .map_err(|source| TaskError::UnknownFrame {
                field: "frame".into(),
                source,
            })?;
        if terms.is_empty() {
            return Err(TaskError::Empty {
                field: "terms".into(),
                expected: "task term (position, orientation, linear or angular velocity)",
            });
        }
        let weights: Vec<f64> = terms.iter().flat_map(|(_, w)| *w).collect();
        check_values("weights", &weights, true)?;
        Ok(Self {
            frame_name: frame.to_owned(),
            frame: id,
            terms: terms.iter().map(|(t, _)| *t).collect(),
            velocity_derivative: terms.iter().any(|(t, _)| t.needs_velocity_derivative()),
            weights,
        })
    }

    /// The number of outputs, three per term.
    pub fn ny(&self) -> usize {
        3 * self.terms.len()
    }

    /// The frame's link name.
    pub fn frame_name(&self) -> &str {
        &self.frame_name
    }

    /// The frame.
    pub fn frame(&self) -> FrameId {
        self.frame
    }

    /// The terms, in output order.
    pub fn terms(&self) -> &[TaskTerm] {
        &self.terms
    }

    /// The per-output weights (`ny`, the diagonal of the output weight `W`).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The reference `ŷ` of every output into `out` (`ny`): the pose's position, 0 for the
    /// orientation error (its reference is already inside it), the twist's parts.
    /// Refuses an `out` of another length ([`TaskError::Dimension`]). `O(ny)`, allocates
    /// nothing.
    pub fn reference(
        &self,
        pose: &PoseReference,
        twist: &TwistReference,
        out: &mut [f64],
    ) -> Result<(), TaskError> {
        check_len("out", out, self.ny())?;
        for (k, term) in self.terms.iter().enumerate() {
            let r = match term {
                TaskTerm::Position => pose.position,
                TaskTerm::Orientation => Vector3::zeros(),
                TaskTerm::LinearVelocity => twist.linear,
                TaskTerm::AngularVelocity => twist.angular,
            };
            out[3 * k..3 * k + 3].copy_from_slice(r.as_slice());
        }
        Ok(())
    }

    /// The outputs at the workspace's state `x̄` into `y` (`ny`) and their Jacobian `∂y/∂x`
    /// into `c` (`ny × nx`, columns in the workspace's [`StateLayout`](crate::StateLayout)):
    /// `y(x) ≈ y + C (x − x̄)`. `pose` is read for the orientation error only. Rows:
    ///
    /// * position: `[J_v, 0]`;
    /// * orientation: `[J_r⁻¹(e) Rᵀ J_ω, 0]` (`e = log(R_refᵀ R)`);
    /// * linear / angular velocity: `[∂(J v)/∂q, J]` (the linear or angular half).
    ///
    /// Returns where the frame is ([`FramePoint`]). `O(ny n + d)` (`d` the frame's depth in
    /// the tree), allocates nothing; refuses wrong shapes ([`TaskError::Dimension`] naming `y`
    /// or `c`), and a workspace without a state, sized for another model, or (for the
    /// velocity terms) from [`TaskWorkspace::set_positions`] ([`TaskError::Kinematics`]).
    pub fn linearize(
        &self,
        model: &RigidBodyModel,
        ws: &mut TaskWorkspace,
        pose: &PoseReference,
        y: &mut [f64],
        c: &mut DMatrix<f64>,
    ) -> Result<FramePoint, TaskError> {
        check_len("y", y, self.ny())?;
        check_shape("c", c, self.ny(), ws.nx())?;
        let placement = model.frame_placement(&ws.kinematics, self.frame)?;
        let lwa = ReferenceFrame::LocalWorldAligned;
        model.frame_jacobian(&ws.kinematics, self.frame, lwa, &mut ws.jacobian)?;
        // Position and orientation terms read no velocity (a workspace from
        // `set_positions` has none).
        let velocity = if self.velocity_derivative {
            let dv = &mut ws.velocity_derivative;
            model.frame_velocity_derivative(&ws.kinematics, self.frame, dv)?;
            model.frame_velocity(&ws.kinematics, self.frame, lwa)?
        } else {
            FrameMotion {
                linear: Vector3::zeros(),
                angular: Vector3::zeros(),
            }
        };
        let point = FramePoint {
            position: placement.position,
            rotation: placement.rotation,
            linear: velocity.linear,
            angular: velocity.angular,
        };
        // The values first: the orientation rows' slope needs the error itself.
        self.outputs_at(&point, pose, y)?;
        c.fill(0.0);
        for (k, term) in self.terms.iter().enumerate() {
            let row = 3 * k;
            match term {
                TaskTerm::Position => ws.write_block(&ws.jacobian, 0, c, row, false),
                TaskTerm::Orientation => {
                    let e = Vector3::new(y[row], y[row + 1], y[row + 2]);
                    let m = right_jacobian_inverse(&e) * placement.rotation.transpose();
                    write_rotated(ws, &m, c, row);
                }
                TaskTerm::LinearVelocity | TaskTerm::AngularVelocity => {
                    let r0 = if *term == TaskTerm::LinearVelocity {
                        0
                    } else {
                        3
                    };
                    ws.write_block(&ws.velocity_derivative, r0, c, row, false);
                    ws.write_block(&ws.jacobian, r0, c, row, true);
                }
            }
        }
        Ok(point)
    }

    /// The outputs `y` (`ny`) of the frame at `point` for the reference `pose`: what
    /// [`linearize`](Self::linearize) wrote into `y` there, without the kinematics (position
    /// and velocities as found, the orientation error `log(R_refᵀ R)` against `pose`).
    /// Allocates nothing; `O(ny)`. Refuses a `y` of another length.
    pub fn outputs_at(
        &self,
        point: &FramePoint,
        pose: &PoseReference,
        y: &mut [f64],
    ) -> Result<(), TaskError> {
        check_len("y", y, self.ny())?;
        for (k, term) in self.terms.iter().enumerate() {
            let value = match term {
                TaskTerm::Position => point.position,
                TaskTerm::Orientation => log3(&(pose.rotation().transpose() * point.rotation)),
                TaskTerm::LinearVelocity => point.linear,
                TaskTerm::AngularVelocity => point.angular,
            };
            y[3 * k..3 * k + 3].copy_from_slice(value.as_slice());
        }
        Ok(())
    }
}

/// Writes `m J_ω` (`J_ω` the angular half of the workspace's Jacobian) into rows
/// `row..row+3` of `c` at the position columns.
fn write_rotated(ws: &TaskWorkspace, m: &Matrix3<f64>, c: &mut DMatrix<f64>, row: usize) {
    let n = ws.jacobian.ncols();
    for j in 0..n {
        let w = Vector3::new(
            ws.jacobian[(3, j)],
            ws.jacobian[(4, j)],
            ws.jacobian[(5, j)],
        );
        let col = ws.layout().q_index(j);
        let mw = m * w;
        for r in 0..3 {
            c[(row + r, col)] = mw[r];
        }
    }
}
