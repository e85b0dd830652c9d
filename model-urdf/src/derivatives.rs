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
//!
//! Cost: `2n` tangent passes. Bodies before the first one that follows coordinate `j` do not
//! move with `qⱼ` or `q̇ⱼ` (`dvᵢ = daᵢ = dfᵢ = 0`), so a pass sweeps forward from that body
//! only — on a serial chain `n(n+1)/2` body steps per direction set instead of `n²` — and
//! back to the root. The momenta `Iᵢ vᵢ` are the RNEA's, kept in the workspace, so a body
//! step costs two inertia products (`Iᵢ daᵢ`, `Iᵢ dvᵢ`), not three, each applied through the
//! inertia's parts, `Iᵢ [ω; v] = [Īᵢ ω + (mc)ᵢ × v; mᵢ v − (mc)ᵢ × ω]` (24 multiplications
//! instead of 36). The transforms `Xᵢ(q)` are computed once, by the forward dynamics, and
//! reused by its CRBA, by the RNEA at `q̈` and by the passes. The `3n` Cholesky solves run
//! row by row across all right-hand sides (same operations, same order, as one solve per
//! column, but the columns' dependent divisions and subtractions overlap), `M⁻¹`'s column
//! `j` from row `j` (the forward substitution of `eⱼ` is zero above it). Only the inertia
//! products round differently from the 6 × 6 product (the Jacobians move in their last
//! bits); the rest gives the same operations in the same order as the plain passes.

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
    /// One tangent pass; `ws` holds a completed RNEA at the point (with its momenta
    /// `ws.h = Iᵢ vᵢ`). Writes column `j` of `out`.
    ///
    /// Only the bodies from the first one that follows coordinate `j` on (in the tree's
    /// parents-first order) can move with `qⱼ` or `q̇ⱼ`: before it `dvᵢ = daᵢ = dfᵢ = 0`, so
    /// the forward sweep starts there (on a serial chain, half the bodies on average), and
    /// the backward sweep carries the forces to the root.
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
        let first = (0..nb).find(|&i| self.coupling(i).0 == col).unwrap_or(nb);
        let zero = SpatialVector::zeros();
        ws.df[..first].fill(zero);
        for i in first..nb {
            let s = self.subspace(i);
            let x = ws.x[i];
            let parent = self.parent(i);
            // A parent before `first` has zero tangents.
            let (mut dv, mut da) = match parent {
                Some(p) if p >= first => (x.motion(&ws.dv[p]), x.motion(&ws.da[p])),
                _ => (zero, zero),
            };
            let w = weight(i);
            if w != 0.0 {
                match dir {
                    Direction::Position(_) => {
                        let (vp, ap) = match parent {
                            None => (zero, a0),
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
            let inertia = self.body_inertia_parts(i);
            let v = ws.v[i];
            ws.df[i] = inertia.apply(&da)
                + cross_force(&dv, &ws.h[i])
                + cross_force(&v, &inertia.apply(&dv));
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
    /// both `n × n`. `O(n b)` (an RNEA and `2n` tangent passes), no allocation; refuses bad
    /// lengths or shapes and non-finite inputs, naming the argument
    /// ([`dynamics`](crate::dynamics) module docs).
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
        self.update_transforms(ws, q);
        self.id_derivatives_unchecked(ws, qd, qdd, dtau_dq, dtau_dqd);
        Ok(())
    }

    /// The ID derivatives at `(q, q̇, q̈)`, with `ws.x` already holding the transforms of `q`.
    fn id_derivatives_unchecked(
        &self,
        ws: &mut DynamicsWorkspace,
        qd: &[f64],
        qdd: &[f64],
        dtau_dq: &mut DMatrix<f64>,
        dtau_dqd: &mut DMatrix<f64>,
    ) {
        let n = self.dof();
        // The RNEA writes τ somewhere; the derivative column buffer is free for it.
        let mut tau = std::mem::take(&mut ws.rhs);
        self.rnea_at_transforms(ws, Some(qd), Some(qdd), true, &mut tau);
        ws.rhs = tau;
        for j in 0..n {
            self.tangent_pass(ws, Direction::Position(j), dtau_dq);
            self.tangent_pass(ws, Direction::Velocity(j), dtau_dqd);
        }
        self.add_friction_slopes(qd, dtau_dqd);
    }

    /// Forward dynamics and its derivatives at `(q, q̇, τ)`: `q̈` into `qdd`, `∂q̈/∂q` into
    /// `dqdd_dq`, `∂q̈/∂q̇` into `dqdd_dqd` and `∂q̈/∂τ = M⁻¹` into `minv` (all `n × n`).
    /// `O(b d + n b + n³)`, no allocation; refuses bad lengths or shapes, non-finite inputs
    /// and a mass matrix that is not positive definite ([`dynamics`](crate::dynamics) module
    /// docs).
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
        // Leaves L (M = L Lᵀ) in ws.mass, which the derivative passes do not touch, and the
        // transforms of `q` in ws.x, which they reuse.
        self.forward_dynamics(ws, q, qd, tau, qdd)?;
        self.id_derivatives_unchecked(ws, qd, qdd, dqdd_dq, dqdd_dqd);
        for m in [&mut *dqdd_dq, &mut *dqdd_dqd] {
            m.iter_mut().for_each(|x| *x = -*x);
            cholesky::solve_columns_in_place(&ws.mass, m);
        }
        cholesky::inverse_in_place(&ws.mass, minv);
        Ok(())
    }
}
