//! The general terms ([`mpc_traits::terms`]) in the sparse form, where the states are
//! variables and every term stays on the stage it belongs to:
//!
//! ```text
//! P_{x_{k+1} x_{k+1}} += 2 Qxx_k    P_{u_k x_{k+1}} += 2 Qxuᵀ_k    P_{u_k u_k} += 2 Quu_k
//! P_UU += 2 Dᵀ blkdiag(v_k S_full) D
//! q_{x_{k+1}} += −2 Lx_k r_{k+1}    q_{u_k} += −2 Lu_k r_{k+1}    q_{u_0} += −2 v₀ S_full u₋₁
//! const += Σ r_{k+1}ᵀ K_k r_{k+1} + v₀ u₋₁ᵀ S_full u₋₁
//! ```
//!
//! and the rows `G_k x_{k+1} + H_k u_k (± ε)`, `G_N x_N (± ε)`, whose bounds never change.

use crate::general::{GeneralRowList, StageCosts};
use crate::grid::PredictionGrid;
use mpc_traits::mpc::{MpcDims, MpcSpec};
use nalgebra::DMatrix;

/// The sparse general terms (built once).
#[derive(Debug, Clone)]
pub(super) struct SparseGeneral {
    pub(super) costs: Option<StageCosts>,
    /// `S_full` (unscaled) and `v₀ S_full`, if any.
    rate: Option<(DMatrix<f64>, DMatrix<f64>)>,
    pub(super) rows: GeneralRowList,
}

impl SparseGeneral {
    /// The terms of `spec` on `grid`. Allocates.
    pub(super) fn new(spec: &MpcSpec, grid: &PredictionGrid, dims: MpcDims) -> Self {
        Self {
            costs: StageCosts::new(spec, grid, dims.nx, dims.nu),
            rate: spec
                .general
                .rate_weight
                .as_ref()
                .map(|s| (s.clone(), s * grid.move_weight_scale(0))),
            rows: GeneralRowList::new(spec),
        }
    }

    /// Adds the general Hessian to the dense `h`; `u(k)` and `x(k)` give the first index of
    /// `u_k` and `x_{k+1}` in `z`.
    pub(super) fn add_hessian(
        &self,
        h: &mut DMatrix<f64>,
        grid: &PredictionGrid,
        dims: MpcDims,
        u: impl Fn(usize) -> usize,
        x: impl Fn(usize) -> usize,
    ) {
        let (nx, nu, n) = (dims.nx, dims.nu, dims.horizon);
        if let Some(costs) = &self.costs {
            for k in 0..n {
                let s = costs.stage(k);
                let mut v = h.view_mut((x(k), x(k)), (nx, nx));
                v += &s.qxx * 2.0;
                let mut v = h.view_mut((u(k), u(k)), (nu, nu));
                v += &s.quu * 2.0;
                let mut v = h.view_mut((x(k), u(k)), (nx, nu));
                v += &s.qxu * 2.0;
                let mut v = h.view_mut((u(k), x(k)), (nu, nx));
                v += s.qxu.transpose() * 2.0;
            }
        }
        if let Some((s, _)) = &self.rate {
            crate::general::rate_blocks(grid, n, |r, c, w| {
                let mut v = h.view_mut((u(r), u(c)), (nu, nu));
                v += s * (2.0 * w);
            });
        }
    }

    /// Adds the general linear terms to `q` and returns the constant's share. No allocation.
    pub(super) fn add_linear(
        &self,
        q: &mut [f64],
        reference: &[f64],
        u_prev: &[f64],
        dims: MpcDims,
        (u, x): (usize, usize),
    ) -> f64 {
        let (nx, nu, n, nr) = (dims.nx, dims.nu, dims.horizon, dims.reference_dim);
        let mut c = 0.0;
        if let Some(costs) = &self.costs {
            for k in 0..n {
                let s = costs.stage(k);
                let r = &reference[k * nr..(k + 1) * nr];
                for i in 0..nx {
                    let lr: f64 = (0..nr).map(|j| s.lx[(i, j)] * r[j]).sum();
                    q[x + k * nx + i] -= 2.0 * lr;
                }
                for i in 0..nu {
                    let lr: f64 = (0..nr).map(|j| s.lu[(i, j)] * r[j]).sum();
                    q[u + k * nu + i] -= 2.0 * lr;
                }
                for i in 0..nr {
                    let kr: f64 = (0..nr).map(|j| s.k[(i, j)] * r[j]).sum();
                    c += r[i] * kr;
                }
            }
        }
        if let Some((_, s0)) = &self.rate {
            for i in 0..nu {
                let su: f64 = (0..nu).map(|j| s0[(i, j)] * u_prev[j]).sum();
                q[u + i] -= 2.0 * su;
                c += u_prev[i] * su;
            }
        }
        c
    }
}
