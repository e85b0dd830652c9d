//! Linearisation of the state-space dynamics `ẋ = f(x, u)` at an operating point.
//!
//! The state is **interleaved** per joint, as the controller orders it:
//! `x = [q₁, q̇₁, q₂, q̇₂, …]`, and `u = τ` (joint efforts). Then
//!
//! ```text
//! f(x, u) = [q̇₁, q̈₁, q̇₂, q̈₂, …],   q̈ = FD(q, q̇, τ)
//!
//! A_c[2i,   2j]   = 0            A_c[2i,   2j+1] = δᵢⱼ          B_c[2i,   j] = 0
//! A_c[2i+1, 2j]   = ∂q̈ᵢ/∂qⱼ      A_c[2i+1, 2j+1] = ∂q̈ᵢ/∂q̇ⱼ      B_c[2i+1, j] = (M⁻¹)ᵢⱼ
//! ```
//!
//! so that near `(x₀, u₀)`
//!
//! ```text
//! ẋ ≈ f₀ + A_c (x − x₀) + B_c (u − u₀) = A_c x + B_c u + c_c,   c_c = f₀ − A_c x₀ − B_c u₀.
//! ```
//!
//! The derivatives are [analytic](DerivativeMethod::Analytic) by default (tangent RNEA, see
//! [`crate::derivatives`]); [central differences](DerivativeMethod::CentralDifference) of the
//! forward dynamics are available as a cross-check, and the tests hold the two together.

use crate::dynamics::{check_arg, DynamicsWorkspace, RigidBodyModel};
use crate::error::{DynamicsError, LinearizeError};
use crate::zoh::{zoh_discretize, DiscreteLinearization};
use nalgebra::{DMatrix, DVector};

/// How the Jacobians of the forward dynamics are computed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum DerivativeMethod {
    /// Exact (to rounding) forward-mode differentiation of the RNEA.
    #[default]
    Analytic,
    /// Central differences of the forward dynamics with step `h = relative_step · max(1, |xⱼ|)`
    /// per variable (truncation error O(h²)).
    CentralDifference {
        /// Relative step; `f64::EPSILON.cbrt()` (≈ 6·10⁻⁶) balances truncation and rounding.
        relative_step: f64,
    },
}

impl DerivativeMethod {
    /// Central differences with the usual step `ε^{1/3}`.
    pub fn central_difference() -> Self {
        DerivativeMethod::CentralDifference {
            relative_step: f64::EPSILON.cbrt(),
        }
    }
}

/// The continuous-time linearisation at `(q₀, q̇₀, u₀)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousLinearization {
    /// Joint positions of the operating point.
    pub q0: DVector<f64>,
    /// Joint velocities of the operating point.
    pub qd0: DVector<f64>,
    /// Efforts of the operating point.
    pub u0: DVector<f64>,
    /// The interleaved state `[q₁, q̇₁, …]` of the operating point.
    pub x0: DVector<f64>,
    /// `A_c = ∂f/∂x`, `2n × 2n`.
    pub a: DMatrix<f64>,
    /// `B_c = ∂f/∂u`, `2n × n`.
    pub b: DMatrix<f64>,
    /// The drift `f(x₀, u₀)` (zero at an equilibrium).
    pub f0: DVector<f64>,
    /// `M(q₀)`.
    pub mass_matrix: DMatrix<f64>,
    /// `g(q₀)`.
    pub gravity: DVector<f64>,
}

impl ContinuousLinearization {
    /// The affine term in absolute coordinates, `c_c = f₀ − A_c x₀ − B_c u₀`. Allocates,
    /// `O(n²)`; panics if the public fields' shapes were edited out of agreement.
    pub fn affine_term(&self) -> DVector<f64> {
        &self.f0 - &self.a * &self.x0 - &self.b * &self.u0
    }

    /// Exact zero-order-hold discretisation with sampling time `dt` (see [`crate::zoh`]);
    /// refuses what [`zoh_discretize`] refuses (a `dt` that is not positive and finite, a
    /// non-finite result). Allocates (setup time), dense products of the `(3n + 1)`-square
    /// augmented matrix, `O(n³)` each.
    pub fn discretize(&self, dt: f64) -> Result<DiscreteLinearization, LinearizeError> {
        let (a, b, c) = zoh_discretize(&self.a, &self.b, &self.affine_term(), dt)?;
        Ok(DiscreteLinearization {
            dt,
            a,
            b,
            c,
            x0: self.x0.clone(),
            u0: self.u0.clone(),
        })
    }

    /// The linear model's prediction of `ẋ` at `(x, u)`. Allocates, `O(n²)`; panics if `x`
    /// is not of length `2n` or `u` of length `n`.
    pub fn eval(&self, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        &self.f0 + &self.a * (x - &self.x0) + &self.b * (u - &self.u0)
    }
}

/// Interleaves positions and velocities into `[q₁, q̇₁, q₂, q̇₂, …]` (length `2 · q.len()`;
/// entries of `qd` beyond `q.len()` are ignored). Allocates, `O(n)`.
///
/// # Panics
///
/// If `qd` is shorter than `q`.
pub fn interleave(q: &[f64], qd: &[f64]) -> DVector<f64> {
    DVector::from_iterator(2 * q.len(), q.iter().zip(qd).flat_map(|(&p, &v)| [p, v]))
}

/// Splits an interleaved state `[q₁, q̇₁, …]` into positions and velocities (an odd length
/// gives one position more than velocities). Allocates, `O(n)`.
pub fn deinterleave(x: &[f64]) -> (Vec<f64>, Vec<f64>) {
    (
        x.iter().step_by(2).copied().collect(),
        x.iter().skip(1).step_by(2).copied().collect(),
    )
}

/// The forward-dynamics Jacobians at one point, in preallocated storage: what both the
/// allocating [`RigidBodyModel::linearize`] and the real-time
/// [`UrdfLinearizer`](crate::UrdfLinearizer) fill, so that the state-space layout is
/// written in one place.
#[derive(Debug, Clone)]
pub(crate) struct FdJacobians {
    /// `q̈ = FD(q, q̇, τ)`.
    pub(crate) qdd: Vec<f64>,
    /// `∂q̈/∂q`.
    pub(crate) dq: DMatrix<f64>,
    /// `∂q̈/∂q̇`.
    pub(crate) dqd: DMatrix<f64>,
    /// `∂q̈/∂τ = M⁻¹`.
    pub(crate) minv: DMatrix<f64>,
}

impl FdJacobians {
    /// Storage for an `n`-joint chain.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            qdd: vec![0.0; n],
            dq: DMatrix::zeros(n, n),
            dqd: DMatrix::zeros(n, n),
            minv: DMatrix::zeros(n, n),
        }
    }

    /// Fills every field analytically at `(q, q̇, τ)` (allocation-free).
    pub(crate) fn analytic(
        &mut self,
        model: &RigidBodyModel,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<(), DynamicsError> {
        model.forward_dynamics_derivatives(
            ws,
            q,
            qd,
            tau,
            &mut self.qdd,
            &mut self.dq,
            &mut self.dqd,
            &mut self.minv,
        )
    }

    /// Writes the interleaved `A_c` (`2n × 2n`), `B_c` (`2n × n`) and `f₀ = f(x₀, u₀)` (the
    /// table in the [module docs](self)), every entry, so that reused storage needs no
    /// clearing. `qd` is the operating point's velocity. Allocation-free.
    pub(crate) fn write_state_space(
        &self,
        qd: &[f64],
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
        f0: &mut DVector<f64>,
    ) {
        let n = qd.len();
        // Column by column on the column-major storage: column 2j of A is [0, ∂q̈ᵢ/∂qⱼ]
        // interleaved, column 2j + 1 is [δᵢⱼ, ∂q̈ᵢ/∂q̇ⱼ], column j of B is [0, (M⁻¹)ᵢⱼ].
        let a_columns = a.as_mut_slice().chunks_exact_mut(2 * n);
        let b_columns = b.as_mut_slice().chunks_exact_mut(2 * n);
        let sources = [&self.dq, &self.dqd, &self.minv].map(|m| m.as_slice().chunks_exact(n));
        let [dq, dqd, minv] = sources;
        let a_sources = dq.zip(dqd).flat_map(|(p, v)| [p, v]);
        for (k, (column, source)) in a_columns
            .chain(b_columns)
            .zip(a_sources.chain(minv))
            .enumerate()
        {
            for (i, (pair, &x)) in column.chunks_exact_mut(2).zip(source).enumerate() {
                let unit = k < 2 * n && k == 2 * i + 1;
                (pair[0], pair[1]) = (if unit { 1.0 } else { 0.0 }, x);
            }
        }
        for ((pair, &v), &acc) in f0.as_mut_slice().chunks_exact_mut(2).zip(qd).zip(&self.qdd) {
            (pair[0], pair[1]) = (v, acc);
        }
    }
}

impl RigidBodyModel {
    /// The static-hold effort `u₀ = g(q₀)`: what keeps the chain at rest at `q₀`. Refuses a
    /// `q0` of the wrong length or not finite ([`DynamicsError`] naming `q`). Allocates (a
    /// workspace, setup time), `O(b + n²)`.
    pub fn static_hold(&self, q0: &[f64]) -> Result<DVector<f64>, DynamicsError> {
        let mut ws = self.workspace();
        let mut g = DVector::zeros(self.dof());
        self.gravity_torques(&mut ws, q0, g.as_mut_slice())?;
        Ok(g)
    }

    /// Linearises `ẋ = f(x, u)` at `(q₀, q̇₀, u₀)` (allocates: a setup-time operation).
    ///
    /// Refuses a `q0`, `qd0` or `u0` of the wrong length or not finite
    /// ([`LinearizeError::Dynamics`] naming it), a mass matrix that is not positive definite,
    /// and a central-difference `relative_step` that is not positive and finite
    /// ([`LinearizeError::InvalidStep`]). Cost: `O(b d + n b + n³)` analytic; `6n + 1`
    /// forward dynamics, `O(n (b d + n³))`, by central differences.
    pub fn linearize(
        &self,
        q0: &[f64],
        qd0: &[f64],
        u0: &[f64],
        method: DerivativeMethod,
    ) -> Result<ContinuousLinearization, LinearizeError> {
        let n = self.dof();
        check_arg("q0", q0, n)?;
        check_arg("qd0", qd0, n)?;
        check_arg("u0", u0, n)?;
        let mut ws = self.workspace();
        let mut jac = FdJacobians::new(n);
        match method {
            DerivativeMethod::Analytic => jac.analytic(self, &mut ws, q0, qd0, u0)?,
            DerivativeMethod::CentralDifference { relative_step } => {
                if !(relative_step > 0.0 && relative_step.is_finite()) {
                    return Err(LinearizeError::InvalidStep {
                        step: relative_step,
                    });
                }
                self.forward_dynamics(&mut ws, q0, qd0, u0, &mut jac.qdd)?;
                let mut fd = CentralDifferences {
                    model: self,
                    ws: &mut ws,
                    plus: vec![0.0; n],
                    minus: vec![0.0; n],
                    relative_step,
                };
                fd.jacobian(q0, qd0, u0, 0, &mut jac.dq)?;
                fd.jacobian(q0, qd0, u0, 1, &mut jac.dqd)?;
                fd.jacobian(q0, qd0, u0, 2, &mut jac.minv)?;
            }
        }
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        let mut b = DMatrix::zeros(2 * n, n);
        let mut f0 = DVector::zeros(2 * n);
        jac.write_state_space(qd0, &mut a, &mut b, &mut f0);
        let mut mass_matrix = DMatrix::zeros(n, n);
        self.mass_matrix(&mut ws, q0, &mut mass_matrix)?;
        let mut gravity = DVector::zeros(n);
        self.gravity_torques(&mut ws, q0, gravity.as_mut_slice())?;
        Ok(ContinuousLinearization {
            q0: DVector::from_column_slice(q0),
            qd0: DVector::from_column_slice(qd0),
            u0: DVector::from_column_slice(u0),
            x0: interleave(q0, qd0),
            a,
            b,
            f0,
            mass_matrix,
            gravity,
        })
    }

    /// Linearises at rest (`q̇₀ = 0`) with the static-hold effort `u₀ = g(q₀)`: an
    /// equilibrium, so `f₀ = 0`. Refuses and costs as [`linearize`](Self::linearize)
    /// (a bad `q0` is named `q`). Allocates (setup time).
    pub fn linearize_static_hold(
        &self,
        q0: &[f64],
        method: DerivativeMethod,
    ) -> Result<ContinuousLinearization, LinearizeError> {
        let u0 = self.static_hold(q0)?;
        self.linearize(q0, &vec![0.0; self.dof()], u0.as_slice(), method)
    }
}

/// Central differences of the forward dynamics, reusing one workspace.
struct CentralDifferences<'m, 'w> {
    model: &'m RigidBodyModel,
    ws: &'w mut DynamicsWorkspace,
    plus: Vec<f64>,
    minus: Vec<f64>,
    relative_step: f64,
}

impl CentralDifferences<'_, '_> {
    /// `∂q̈/∂(q | q̇ | τ)` for `which` = 0 | 1 | 2.
    fn jacobian(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        which: usize,
        out: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        let n = q.len();
        let mut args = [q.to_vec(), qd.to_vec(), tau.to_vec()];
        for j in 0..n {
            let x = args[which][j];
            let h = self.relative_step * x.abs().max(1.0);
            args[which][j] = x + h;
            self.model
                .forward_dynamics(self.ws, &args[0], &args[1], &args[2], &mut self.plus)?;
            args[which][j] = x - h;
            self.model
                .forward_dynamics(self.ws, &args[0], &args[1], &args[2], &mut self.minus)?;
            args[which][j] = x;
            for i in 0..n {
                out[(i, j)] = (self.plus[i] - self.minus[i]) / (2.0 * h);
            }
        }
        Ok(())
    }
}
