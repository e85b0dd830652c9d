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
//! and the rows `G_k x_{k+1} + H_k u_k (± ε)`, `G_N x_N (± ε)`, whose bounds change only
//! with new values ([`SparseQp::update_general`](super::SparseQp::update_general)).
//!
//! Their entries of `P` and `A` are found once, by position in the fixed patterns, so new
//! values are written in place: `P = P_weights + P_general`, the first from the weights (a
//! retune replaces it), the second from these terms.

use crate::general::{GeneralRowList, StageCosts};
use crate::grid::PredictionGrid;
use mpc_traits::mpc::{MpcDims, MpcSpec};
use nalgebra::DMatrix;

/// The sparse general terms: built once, their values rewritten by
/// [`refill`](SparseGeneral::refill).
#[derive(Debug, Clone)]
pub(super) struct SparseGeneral {
    pub(super) costs: Option<StageCosts>,
    /// `S_full` (unscaled) and `v₀ S_full`, if any.
    rate: Option<(DMatrix<f64>, DMatrix<f64>)>,
    pub(super) rows: GeneralRowList,
    /// The position in `P`'s values of each entry [`emit_hessian`](Self::emit_hessian)
    /// visits, in its order (filled once the pattern exists).
    pub(super) p_positions: Vec<usize>,
    /// The same for the entries of `A` the general rows write (`write_general_rows`).
    pub(super) a_positions: Vec<usize>,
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
            p_positions: Vec::new(),
            a_positions: Vec::new(),
        }
    }

    /// Rewrites the stage blocks and the rate weight for the values in `spec` (same
    /// structure as at build). No allocation.
    pub(super) fn refill(&mut self, spec: &MpcSpec, grid: &PredictionGrid) {
        if let (Some(costs), Some(o)) = (&mut self.costs, &spec.general.output) {
            costs.refill(o, grid);
        }
        if let (Some((s, s0)), Some(new)) = (&mut self.rate, &spec.general.rate_weight) {
            s.copy_from(new);
            s0.copy_from(new);
            *s0 *= grid.move_weight_scale(0);
        }
    }

    /// Visits the general Hessian's entries of the upper triangle (`row ≤ column`) in a fixed
    /// order, as `(row, column, value)`; `u(k)` and `x(k)` give the first index of `u_k` and
    /// `x_{k+1}` in `z`. An entry may be visited more than once (its values add up). No
    /// allocation.
    pub(super) fn emit_hessian(
        &self,
        grid: &PredictionGrid,
        dims: MpcDims,
        (u, x): (&dyn Fn(usize) -> usize, &dyn Fn(usize) -> usize),
        f: &mut dyn FnMut(usize, usize, f64),
    ) {
        let (nx, nu, n) = (dims.nx, dims.nu, dims.horizon);
        if let Some(costs) = &self.costs {
            for k in 0..n {
                let s = costs.stage(k);
                for j in 0..nx {
                    for i in 0..=j {
                        f(x(k) + i, x(k) + j, 2.0 * s.qxx[(i, j)]);
                    }
                }
                for j in 0..nu {
                    for i in 0..=j {
                        f(u(k) + i, u(k) + j, 2.0 * s.quu[(i, j)]);
                    }
                }
                // `u_k` precedes `x_{k+1}` in `z`: the cross block is above the diagonal.
                for i in 0..nx {
                    for j in 0..nu {
                        f(u(k) + j, x(k) + i, 2.0 * s.qxu[(i, j)]);
                    }
                }
            }
        }
        if let Some((s, _)) = &self.rate {
            crate::general::rate_blocks(grid, n, |r, c, w| {
                for b in 0..nu {
                    for a in 0..nu {
                        if u(r) + a <= u(c) + b {
                            f(u(r) + a, u(c) + b, 2.0 * w * s[(a, b)]);
                        }
                    }
                }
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
