//! Analytic first derivatives of inverse and forward dynamics, by forward-mode (tangent)
//! differentiation of the RNEA — exact up to rounding, allocation-free.
//!
//! For a direction `qⱼ`, differentiating the RNEA recursions (using `∂Xᵢ/∂qᵢ = −Sᵢ× Xᵢ`) gives
//!
//! ```text
//! dvᵢ = Xᵢ dvᵢ₋₁ + δᵢⱼ (Xᵢ vᵢ₋₁) × Sᵢ
//! daᵢ = Xᵢ daᵢ₋₁ + δᵢⱼ (Xᵢ aᵢ₋₁) × Sᵢ + dvᵢ × Sᵢ q̇ᵢ
//! dfᵢ = Iᵢ daᵢ + dvᵢ ×* Iᵢ vᵢ + vᵢ ×* Iᵢ dvᵢ
//! dτᵢ = Sᵢᵀ dfᵢ ,  dfᵢ₋₁ += Xᵢᵀ (dfᵢ + δᵢⱼ Sᵢ ×* fᵢ)      (fᵢ the accumulated force)
//! ```
//!
//! and for a direction `q̇ⱼ`
//!
//! ```text
//! dvᵢ = Xᵢ dvᵢ₋₁ + δᵢⱼ Sᵢ
//! daᵢ = Xᵢ daᵢ₋₁ + dvᵢ × Sᵢ q̇ᵢ + δᵢⱼ vᵢ × Sᵢ
//! dfᵢ as above ,  dτᵢ = Sᵢᵀ dfᵢ ,  dfᵢ₋₁ += Xᵢᵀ dfᵢ
//! ```
//!
//! plus the joint friction slope on the diagonal of `∂τ/∂q̇`. The forward-dynamics
//! derivatives follow from differentiating `ID(q, q̇, FD(q, q̇, τ)) = τ`:
//!
//! ```text
//! ∂q̈/∂q = −M⁻¹ ∂ID/∂q ,   ∂q̈/∂q̇ = −M⁻¹ ∂ID/∂q̇ ,   ∂q̈/∂τ = M⁻¹ ,
//! ```
//!
//! with the ID derivatives taken at `q̈ = FD(q, q̇, τ)`.

use crate::cholesky;
use crate::dynamics::{check_arg, check_out, check_square, DynamicsWorkspace, RigidBodyModel};
use crate::error::DynamicsError;
use crate::spatial::{cross_force, cross_motion, SpatialVector};
use nalgebra::DMatrix;

/// Which variable a tangent pass differentiates with respect to.
#[derive(Clone, Copy)]
enum Direction {
    Position(usize),
    Velocity(usize),
}

impl RigidBodyModel {
    /// One tangent pass; `ws` holds a completed RNEA at the point. Writes column `j` of `out`.
    // The recursion reads several per-body arrays at the same index: indices say it plainest.
    #[allow(clippy::needless_range_loop)]
    fn tangent_pass(&self, ws: &mut DynamicsWorkspace, dir: Direction, out: &mut DMatrix<f64>) {
        let nb = self.body_count();
        let a0 = self.base_acceleration(true);
        let col = match dir {
            Direction::Position(j) | Direction::Velocity(j) => j,
        };
        // ∂q_b/∂q_col: the multiplier of a body following coordinate `col`, else 0.
        let weight = |i: usize| match self.coupling(i) {
            (c, k) if c == col => k,
            _ => 0.0,
        };
        for i in 0..nb {
            let s = self.subspace(i);
            let x = ws.x[i];
            let parent = self.parent(i);
            let (dvp, dap) = match parent {
                None => (SpatialVector::zeros(), SpatialVector::zeros()),
                Some(p) => (ws.dv[p], ws.da[p]),
            };
            let mut dv = x.motion(&dvp);
            let mut da = x.motion(&dap);
            let w = weight(i);
            if w != 0.0 {
                match dir {
                    Direction::Position(_) => {
                        let (vp, ap) = match parent {
                            None => (SpatialVector::zeros(), a0),
                            Some(p) => (ws.v[p], ws.a[p]),
                        };
                        dv += cross_motion(&x.motion(&vp), s) * w;
                        da += cross_motion(&x.motion(&ap), s) * w;
                    }
                    Direction::Velocity(_) => {
                        dv += s * w;
                        da += cross_motion(&ws.v[i], s) * w;
                    }
                }
            }
            da += cross_motion(&dv, &(s * ws.qdb[i]));
            let inertia = self.body_inertia(i);
            let v = ws.v[i];
            ws.df[i] =
                inertia * da + cross_force(&dv, &(inertia * v)) + cross_force(&v, &(inertia * dv));
            ws.dv[i] = dv;
            ws.da[i] = da;
        }
        out.column_mut(col).fill(0.0);
        for i in (0..nb).rev() {
            let (c, k) = self.coupling(i);
            out[(c, col)] += k * self.subspace(i).dot(&ws.df[i]);
            if let Some(p) = self.parent(i) {
                let mut df = ws.df[i];
                if let Direction::Position(_) = dir {
                    let w = weight(i);
                    if w != 0.0 {
                        df += cross_force(self.subspace(i), &ws.f[i]) * w;
                    }
                }
                let dfp = ws.x[i].inv_force(&df);
                ws.df[p] += dfp;
            }
        }
    }

    /// Derivatives of [`inverse_dynamics`](Self::inverse_dynamics) at `(q, q̇, q̈)`:
    /// `∂τ/∂q` into `dtau_dq` and `∂τ/∂q̇` (including damping and friction) into `dtau_dqd`,
    /// both `n × n`. Allocates nothing.
    pub fn inverse_dynamics_derivatives(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        dtau_dq: &mut DMatrix<f64>,
        dtau_dqd: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        self.check_workspace(ws)?;
        check_arg("q", q, n)?;
        check_arg("qd", qd, n)?;
        check_arg("qdd", qdd, n)?;
        check_square("dtau_dq", dtau_dq, n)?;
        check_square("dtau_dqd", dtau_dqd, n)?;
        self.id_derivatives_unchecked(ws, q, qd, qdd, dtau_dq, dtau_dqd);
        Ok(())
    }

    fn id_derivatives_unchecked(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        dtau_dq: &mut DMatrix<f64>,
        dtau_dqd: &mut DMatrix<f64>,
    ) {
        let n = self.dof();
        // The RNEA writes τ somewhere; the derivative column buffer is free for it.
        let mut tau = std::mem::take(&mut ws.rhs);
        self.rnea(ws, q, Some(qd), Some(qdd), true, &mut tau);
        ws.rhs = tau;
        for j in 0..n {
            self.tangent_pass(ws, Direction::Position(j), dtau_dq);
            self.tangent_pass(ws, Direction::Velocity(j), dtau_dqd);
        }
        self.add_friction_slopes(qd, dtau_dqd);
    }

    /// Forward dynamics and its derivatives at `(q, q̇, τ)`: `q̈` into `qdd`, `∂q̈/∂q` into
    /// `dqdd_dq`, `∂q̈/∂q̇` into `dqdd_dqd` and `∂q̈/∂τ = M⁻¹` into `minv` (all `n × n`).
    /// Allocates nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn forward_dynamics_derivatives(
        &self,
        ws: &mut DynamicsWorkspace,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
        dqdd_dq: &mut DMatrix<f64>,
        dqdd_dqd: &mut DMatrix<f64>,
        minv: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        check_out("qdd", qdd, n)?;
        check_square("dqdd_dq", dqdd_dq, n)?;
        check_square("dqdd_dqd", dqdd_dqd, n)?;
        check_square("minv", minv, n)?;
        // Leaves L (M = L Lᵀ) in ws.mass, which the derivative passes do not touch.
        self.forward_dynamics(ws, q, qd, tau, qdd)?;
        self.id_derivatives_unchecked(ws, q, qd, qdd, dqdd_dq, dqdd_dqd);
        // Column-major storage: each column is a contiguous slice to solve in place.
        for m in [&mut *dqdd_dq, &mut *dqdd_dqd] {
            for col in m.as_mut_slice().chunks_exact_mut(n) {
                col.iter_mut().for_each(|x| *x = -*x);
                cholesky::solve_in_place(&ws.mass, col);
            }
        }
        minv.fill_with_identity();
        for col in minv.as_mut_slice().chunks_exact_mut(n) {
            cholesky::solve_in_place(&ws.mass, col);
        }
        Ok(())
    }
}
