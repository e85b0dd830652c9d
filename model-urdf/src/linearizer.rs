//! The per-stage model of a time-varying (LTV) MPC: [`UrdfLinearizer`] linearises the
//! URDF's dynamics about any point and discretises them exactly, allocation-free, as
//! mpc-traits' [`Linearizer`] asks.
//!
//! For `prediction_model: at_state` (about the measured state) or `along_plan` (about each
//! stage of the previous cycle's shifted prediction), the controller calls
//! [`Linearizer::linearize`] once per stage and cycle. Each call is
//!
//! 1. the analytic forward-dynamics derivatives at `(q, q̇, τ)` (tangent RNEA, CRBA,
//!    Cholesky: [`RigidBodyModel::forward_dynamics_derivatives`]), laid out as the
//!    interleaved `A_c`, `B_c`, `f₀` of [`crate::linearize`] by the same code as
//!    [`RigidBodyModel::linearize`];
//! 2. the exact zero-order hold of [`crate::expm`] over `dt` with the drift `f₀` as the
//!    constant column: `A_d = e^{A_c dt}`, `B_d = Γ B_c`, and `Γ f₀`;
//! 3. the affine term in absolute coordinates, `c = x + Γ f₀ − A_d x − B_d u`, so that
//!    `A_d x + B_d u + c = x + Γ f₀` — the linearisation's one-step prediction from the point
//!    itself — holds to rounding. (This is `Γ c_c` with `c_c = f₀ − A_c x − B_c u`, because
//!    `Γ A_c = A_d − I`, without forming `c_c`'s large cancelling terms.)
//!
//! The state is the controller's interleaved `x = [q₁, q̇₁, q₂, q̇₂, …]`, `u = τ`. The
//! derivatives are analytic (central differences, the cross-check of
//! [`DerivativeMethod`](crate::DerivativeMethod), allocate and are not offered here).
//!
//! ```
//! use model_urdf::RigidBodyModel;
//! use mpc_traits::model::{Linearizer, LtvModel, ModelBase};
//! # let urdf = include_str!("../../rrbot/description/rrbot.urdf");
//! let model = RigidBodyModel::from_urdf_str(urdf).unwrap();
//! let mut lin = model.linearizer(); // allocates, once
//! let mut stages = LtvModel::zeros(lin.nx(), lin.nu(), 20).unwrap();
//!
//! // Every cycle, every stage k: about the plan's (x_k, u_k), no allocation.
//! let (x, u) = ([0.2, 0.1, -0.3, 0.0], [1.0, -0.5]);
//! lin.linearize(&x, &u, 0.01, stages.stage_mut(3)).unwrap();
//!
//! // The model reproduces the linearisation's prediction from the point itself.
//! let s = stages.stage(3);
//! let next = s.a * nalgebra::DVector::from_row_slice(&x)
//!     + s.b * nalgebra::DVector::from_row_slice(&u) + s.c;
//! assert!((next[0] - (x[0] + 0.01 * x[1])).abs() < 1e-3);
//!
//! // Bad input is a typed error naming the argument, not a panic.
//! let e = lin.linearize(&x[..3], &u, 0.01, stages.stage_mut(3)).unwrap_err();
//! assert!(e.to_string().starts_with("x must be 4x1"), "{e}");
//! ```

use crate::dynamics::{check_arg, DynamicsWorkspace, RigidBodyModel};
use crate::error::LinearizeError;
use crate::expm::{ExpmScaling, ZohDiscretizer};
use crate::linearize::FdJacobians;
use crate::zoh::check_sampling_time;
use mpc_traits::model::{Linearizer, StageMut};
use mpc_traits::ModelError;
use nalgebra::{DMatrix, DVector};
use std::sync::Arc;

/// A [`Linearizer`] for any chain [`RigidBodyModel`] reads: owns the model (shared through an
/// [`Arc`]), a [`DynamicsWorkspace`] and every buffer, so that
/// [`linearize`](Linearizer::linearize) allocates nothing.
#[derive(Debug, Clone)]
pub struct UrdfLinearizer {
    model: Arc<RigidBodyModel>,
    ws: DynamicsWorkspace,
    jacobians: FdJacobians,
    /// The point's positions and velocities, de-interleaved from `x`.
    q: Vec<f64>,
    qd: Vec<f64>,
    /// The continuous linearisation of the last call.
    a_c: DMatrix<f64>,
    b_c: DMatrix<f64>,
    f0: DVector<f64>,
    zoh: ZohDiscretizer,
    scaling: Option<ExpmScaling>,
}

impl RigidBodyModel {
    /// A [`UrdfLinearizer`] for a copy of this model (allocates, once).
    pub fn linearizer(&self) -> UrdfLinearizer {
        UrdfLinearizer::new(Arc::new(self.clone()))
    }
}

impl UrdfLinearizer {
    /// A linearizer for `model`, with all its storage (allocates, once).
    pub fn new(model: Arc<RigidBodyModel>) -> Self {
        let n = model.dof();
        Self {
            ws: model.workspace(),
            jacobians: FdJacobians::new(n),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            a_c: DMatrix::zeros(2 * n, 2 * n),
            b_c: DMatrix::zeros(2 * n, n),
            f0: DVector::zeros(2 * n),
            zoh: ZohDiscretizer::new(2 * n, n),
            scaling: None,
            model,
        }
    }

    /// The model linearised.
    pub fn model(&self) -> &RigidBodyModel {
        &self.model
    }

    /// `A_c = ∂f/∂x` (`2n × 2n`) of the last [`linearize`](Linearizer::linearize) whose
    /// derivatives succeeded (also when its exponential then failed, e.g. on `out`'s shape).
    pub fn continuous_a(&self) -> &DMatrix<f64> {
        &self.a_c
    }

    /// `B_c = ∂f/∂u` (`2n × n`), from the same call as [`continuous_a`](Self::continuous_a).
    pub fn continuous_b(&self) -> &DMatrix<f64> {
        &self.b_c
    }

    /// The drift `f₀ = f(x, u)` (length `2n`), from the same call as
    /// [`continuous_a`](Self::continuous_a).
    pub fn drift(&self) -> &DVector<f64> {
        &self.f0
    }

    /// The Padé degree and squarings of the last call's exponential; `None` before the first
    /// call and after one that failed.
    pub fn last_scaling(&self) -> Option<ExpmScaling> {
        self.scaling
    }

    /// [`Linearizer::linearize`] with this crate's error (which converts into
    /// [`ModelError`] without allocating).
    fn linearize_checked(
        &mut self,
        x: &[f64],
        u: &[f64],
        dt: f64,
        out: StageMut<'_>,
    ) -> Result<(), LinearizeError> {
        let n = self.model.dof();
        check_arg("x", x, 2 * n)?;
        check_arg("u", u, n)?;
        check_sampling_time(dt)?;
        for ((q, qd), pair) in self.q.iter_mut().zip(&mut self.qd).zip(x.chunks_exact(2)) {
            (*q, *qd) = (pair[0], pair[1]);
        }
        self.scaling = None;
        self.jacobians
            .analytic(&self.model, &mut self.ws, &self.q, &self.qd, u)?;
        self.jacobians
            .write_state_space(&self.qd, &mut self.a_c, &mut self.b_c, &mut self.f0);
        let StageMut { a, b, c } = out;
        let scaling = self.zoh.discretize(
            &self.a_c,
            &self.b_c,
            &self.f0,
            dt,
            StageMut {
                a: &mut *a,
                b: &mut *b,
                c: &mut *c,
            },
        )?;
        make_absolute(a, b, c, x, u);
        self.scaling = Some(scaling);
        Ok(())
    }
}

/// Turns `c = Γ f₀` into the absolute affine term `x + Γ f₀ − A x − B u`.
fn make_absolute(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &mut DVector<f64>, x: &[f64], u: &[f64]) {
    for (ci, xi) in c.iter_mut().zip(x) {
        *ci += xi;
    }
    // Column by column: contiguous in nalgebra's column-major storage.
    for (m, v) in [(a, x), (b, u)] {
        for (column, vj) in m.column_iter().zip(v) {
            for (ci, mij) in c.iter_mut().zip(column.iter()) {
                *ci -= mij * vj;
            }
        }
    }
}

impl Linearizer for UrdfLinearizer {
    fn nx(&self) -> usize {
        2 * self.model.dof()
    }

    fn nu(&self) -> usize {
        self.model.dof()
    }

    /// Linearises about `(x, u)` and discretises over `dt` (see the [module docs](self)).
    /// Errors, all without allocating: a wrong length of `x`, `u` or of `out`'s matrices is
    /// [`ModelError::Shape`] naming it; a non-finite entry of `x` or `u`
    /// [`ModelError::NonFinite`] with its index as `row`; a `dt` that is not positive and
    /// finite, a mass matrix that is not positive definite or a non-finite result
    /// [`ModelError::Linearization`]. Cost: the derivatives, `O(b d + n b + n³)`, and the
    /// exponential, `O((6 + s) n³)` for `s` squarings ([`last_scaling`](Self::last_scaling)).
    fn linearize(
        &mut self,
        x: &[f64],
        u: &[f64],
        dt: f64,
        out: StageMut<'_>,
    ) -> Result<(), ModelError> {
        self.linearize_checked(x, u, dt, out)
            .map_err(ModelError::from)
    }
}
