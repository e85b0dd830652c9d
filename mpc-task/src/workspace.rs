//! The state a task is linearised at, its layout, and the kinematics scratch it needs.

use crate::error::{check_len, TaskError};
use model_urdf::{KinematicsWorkspace, RigidBodyModel};
use nalgebra::DMatrix;

/// How the state `x` orders the joint positions `q` and velocities `v` (`n` joints).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StateLayout {
    /// `x = [q; v]` = `[q₁ … qₙ, v₁ … vₙ]`.
    #[default]
    Stacked,
    /// `x = [q₁, v₁, q₂, v₂, …]`: the controller's state of a URDF arm
    /// (`model_urdf::interleave`).
    Interleaved,
}

impl StateLayout {
    /// The index in `x` of `q_j`.
    #[inline]
    pub fn q_index(self, j: usize) -> usize {
        match self {
            StateLayout::Stacked => j,
            StateLayout::Interleaved => 2 * j,
        }
    }

    /// The index in `x` of `v_j` (`n` joints).
    #[inline]
    pub fn v_index(self, j: usize, n: usize) -> usize {
        match self {
            StateLayout::Stacked => n + j,
            StateLayout::Interleaved => 2 * j + 1,
        }
    }
}

/// Scratch storage for the task outputs and rows of one model, and the state they are
/// linearised at: [`set_state`](Self::set_state) once per state (one forward-kinematics pass
/// with velocities), then any number of [`FrameTask`](crate::FrameTask)s and
/// [`CartesianRows`](crate::CartesianRows) read it. Built once (allocates); nothing after.
#[derive(Debug, Clone)]
pub struct TaskWorkspace {
    layout: StateLayout,
    n: usize,
    pub(crate) kinematics: KinematicsWorkspace,
    pub(crate) q: Vec<f64>,
    pub(crate) v: Vec<f64>,
    /// `6 × n` scratch: the frame Jacobian (world-aligned).
    pub(crate) jacobian: DMatrix<f64>,
    /// `6 × n` scratch: `∂(J v)/∂q`.
    pub(crate) velocity_derivative: DMatrix<f64>,
}

impl TaskWorkspace {
    /// A workspace for `model` with states laid out as `layout` (`nx = 2n`). Allocates
    /// (setup time), `O(n + b)`.
    pub fn new(model: &RigidBodyModel, layout: StateLayout) -> Self {
        let n = model.dof();
        Self {
            layout,
            n,
            kinematics: model.kinematics_workspace(),
            q: vec![0.0; n],
            v: vec![0.0; n],
            jacobian: DMatrix::zeros(6, n),
            velocity_derivative: DMatrix::zeros(6, n),
        }
    }

    /// The state layout.
    pub fn layout(&self) -> StateLayout {
        self.layout
    }

    /// The state dimension `nx = 2n`.
    pub fn nx(&self) -> usize {
        2 * self.n
    }

    /// Sets the state `x` (`2n`, in [`layout`](Self::layout)) every output and row is
    /// linearised at, and runs the forward kinematics there (velocities included, joint
    /// accelerations zero). Refuses a wrong length ([`TaskError::Dimension`]) or a non-finite
    /// entry ([`TaskError::NonFinite`]), naming `x`, and a workspace sized for another model
    /// ([`TaskError::Kinematics`]); `O(b)`, allocates nothing. After a refusal the workspace
    /// holds no state (the outputs and rows refuse to read it).
    pub fn set_state(&mut self, model: &RigidBodyModel, x: &[f64]) -> Result<(), TaskError> {
        self.split(x)?;
        model.forward_kinematics_with_rates(&mut self.kinematics, &self.q, &self.v, None)?;
        Ok(())
    }

    /// [`set_state`](Self::set_state) without the velocities: enough for
    /// [`TaskTerm::Position`](crate::TaskTerm::Position),
    /// [`TaskTerm::Orientation`](crate::TaskTerm::Orientation) and
    /// [`CartesianRows`](crate::CartesianRows), which do not depend on `v` (velocity terms
    /// then refuse with [`TaskError::Kinematics`]). Cheaper: the velocity pass is skipped.
    /// Refuses as `set_state` does; `O(b)`, allocates nothing.
    pub fn set_positions(&mut self, model: &RigidBodyModel, x: &[f64]) -> Result<(), TaskError> {
        self.split(x)?;
        model.forward_kinematics(&mut self.kinematics, &self.q)?;
        Ok(())
    }

    /// Checks `x` and splits it into `q` and `v`; forgets the previous state first.
    fn split(&mut self, x: &[f64]) -> Result<(), TaskError> {
        self.kinematics.clear();
        check_len("x", x, self.nx())?;
        if let Some(index) = x.iter().position(|v| !v.is_finite()) {
            return Err(TaskError::NonFinite {
                argument: "x",
                index,
                value: x[index],
            });
        }
        for j in 0..self.n {
            self.q[j] = x[self.layout.q_index(j)];
            self.v[j] = x[self.layout.v_index(j, self.n)];
        }
        Ok(())
    }

    /// Adds the `3 × n` block `m` (rows `r0..r0+3` of a `6 × n` matrix, or of the
    /// velocity derivative) into row `row` of `c`, at the position (`velocity = false`) or
    /// velocity columns of the layout.
    pub(crate) fn write_block(
        &self,
        source: &DMatrix<f64>,
        r0: usize,
        c: &mut DMatrix<f64>,
        row: usize,
        velocity: bool,
    ) {
        for j in 0..self.n {
            let col = if velocity {
                self.layout.v_index(j, self.n)
            } else {
                self.layout.q_index(j)
            };
            for r in 0..3 {
                c[(row + r, col)] = source[(r0 + r, j)];
            }
        }
    }
}
