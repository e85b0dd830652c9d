//! The general terms ([`mpc_traits::terms`]) in the condensed form: what they add to the
//! Hessian, the linear term, the constant and the rows, with the states substituted out.
//!
//! With the stage blocks of [`crate::general`] stacked block-diagonally (`Q̄g`, `M̄` the
//! `Qxu_k` on `(x_{k+1}, u_k)`, `R̄g`, `L̄x`, `L̄u`, `K̄`), the full rate weight
//! `S̄f = blkdiag(v_k S_full)`, `X = F + ΓU` (`F` the free response) and the expanded
//! reference `r`:
//!
//! ```text
//! P_UU  += 2 (ΓᵀQ̄gΓ + ΓᵀM̄ + M̄ᵀΓ + R̄g + DᵀS̄fD)
//! q_U   += G_F F + G_r r − 2 [v₀ S_full u₋₁; 0; …],   G_F = 2 (ΓᵀQ̄g + M̄ᵀ),  G_r = −2 (ΓᵀL̄x + L̄u)
//! const += FᵀQ̄gF − 2 FᵀL̄x r + rᵀK̄r + v₀ u₋₁ᵀ S_full u₋₁
//! ```
//!
//! A general row of step `k`, `G_k x_{k+1} + H_k u_k`, is `(G_k Γ_k + H_k E_k) U` with bounds
//! shifted by `G_k F_k` (`Γ_k`, `F_k` the block row of `x_{k+1}`); a terminal row is
//! `G_N Γ_{N−1} U` shifted by `G_N F_{N−1}`. All of it depends on the model (through `Γ`) and
//! not on the diagonal weights, so it is built once and a retune leaves it alone.

use crate::general::{GeneralRowList, StageCosts};
use crate::grid::PredictionGrid;
use mpc_traits::mpc::{MpcDims, MpcSpec};
use nalgebra::{DMatrix, DVector};

/// The condensed general terms (built once; per cycle only products with `F`, `r`, `u₋₁`).
#[derive(Debug, Clone)]
pub(super) struct CondensedGeneral {
    costs: Option<StageCosts>,
    /// `v₀ S_full` (the first move's full rate weight), if any.
    rate0: Option<DMatrix<f64>>,
    /// The general Hessian of `U` (`½`-form, the `2·(…)` above).
    pub(super) hessian: DMatrix<f64>,
    g_free: DMatrix<f64>,
    g_ref: DMatrix<f64>,
    pub(super) rows: GeneralRowList,
    scratch: DVector<f64>,
}

impl CondensedGeneral {
    /// The terms of `spec` on `grid` for the prediction matrix `gamma`. Allocates.
    pub(super) fn new(
        spec: &MpcSpec,
        grid: &PredictionGrid,
        gamma: &DMatrix<f64>,
        dims: MpcDims,
    ) -> Self {
        let (nx, nu, n, nr) = (dims.nx, dims.nu, dims.horizon, dims.reference_dim);
        let costs = StageCosts::new(spec, grid, nx, nu);
        let mut qg = DMatrix::zeros(nx * n, nx * n);
        let mut m = DMatrix::zeros(nx * n, nu * n);
        let mut rg = DMatrix::zeros(nu * n, nu * n);
        let mut lx = DMatrix::zeros(nx * n, nr * n);
        let mut lu = DMatrix::zeros(nu * n, nr * n);
        if let Some(c) = &costs {
            for k in 0..n {
                let s = c.stage(k);
                qg.view_mut((k * nx, k * nx), (nx, nx)).copy_from(&s.qxx);
                m.view_mut((k * nx, k * nu), (nx, nu)).copy_from(&s.qxu);
                rg.view_mut((k * nu, k * nu), (nu, nu)).copy_from(&s.quu);
                lx.view_mut((k * nx, k * nr), (nx, nr)).copy_from(&s.lx);
                lu.view_mut((k * nu, k * nr), (nu, nr)).copy_from(&s.lu);
            }
        }
        let gt_q = gamma.transpose() * &qg;
        let cross = gamma.transpose() * &m;
        let mut h = &gt_q * gamma + &cross + cross.transpose() + rg;
        if let Some(s) = &spec.general.rate_weight {
            h += rate_hessian(s, grid, nu, n);
        }
        // 2·(…) of the docs, symmetrised: h + hᵀ = 2·h for a symmetric h.
        let hessian = &h + h.transpose();
        let g_free = (gt_q + m.transpose()) * 2.0;
        let g_ref = (gamma.transpose() * lx + lu) * -2.0;
        Self {
            costs,
            rate0: spec
                .general
                .rate_weight
                .as_ref()
                .map(|s| s * grid.move_weight_scale(0)),
            hessian,
            g_free,
            g_ref,
            rows: GeneralRowList::new(spec),
            scratch: DVector::zeros(nu * n),
        }
    }

    /// `q_U += G_F F + G_r r − 2 v₀ S_full u₋₁`; returns the constant's share. No allocation.
    pub(super) fn add_linear(
        &mut self,
        free: &DVector<f64>,
        reference: &[f64],
        u_prev: &[f64],
        q_u: &mut DVector<f64>,
        dims: MpcDims,
    ) -> f64 {
        let (nx, nu, n, nr) = (dims.nx, dims.nu, dims.horizon, dims.reference_dim);
        let mut c = 0.0;
        if let Some(costs) = &self.costs {
            q_u.gemv(1.0, &self.g_free, free, 1.0);
            let r = nalgebra::DVectorView::from_slice(reference, nr * n);
            self.scratch.gemv(1.0, &self.g_ref, &r, 0.0);
            *q_u += &self.scratch;
            for k in 0..n {
                let s = costs.stage(k);
                let f = &free.as_slice()[k * nx..(k + 1) * nx];
                let rk = &reference[k * nr..(k + 1) * nr];
                c += quad(&s.qxx, f, f) - 2.0 * quad(&s.lx, f, rk) + quad(&s.k, rk, rk);
            }
        }
        if let Some(s0) = &self.rate0 {
            for i in 0..nu {
                let mut su = 0.0;
                for j in 0..nu {
                    su += s0[(i, j)] * u_prev[j];
                }
                q_u[i] -= 2.0 * su;
                c += u_prev[i] * su;
            }
        }
        c
    }

    /// The coefficients of the general and terminal rows in `a` (rows from `stage_start` and
    /// `terminal_start`, slack columns from `slack_start` per step and `terminal_slack_start`).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn write_rows(
        &self,
        spec: &MpcSpec,
        gamma: &DMatrix<f64>,
        dims: MpcDims,
        a: &mut DMatrix<f64>,
        (stage_start, terminal_start): (usize, usize),
        (slack_start, terminal_slack_start): (usize, usize),
    ) {
        let (nx, nu, n, ns) = (dims.nx, dims.nu, dims.horizon, dims.n_soft);
        let per = self.rows.stage.len();
        if let Some(g) = &spec.general.rows {
            for k in 0..n {
                let gk = g.g.at(k);
                let gg = gk * gamma.view((k * nx, 0), (nx, nu * (k + 1)));
                for (r, row) in self.rows.stage.iter().enumerate() {
                    let ri = stage_start + k * per + r;
                    for c in 0..nu * (k + 1) {
                        a[(ri, c)] = gg[(row.row, c)];
                    }
                    if let Some(h) = &g.h {
                        for j in 0..nu {
                            a[(ri, k * nu + j)] += h.at(k)[(row.row, j)];
                        }
                    }
                    if let Some((e, v)) = row.side.slack() {
                        a[(ri, slack_start + k * ns + e)] = v;
                    }
                }
            }
        }
        if let Some(t) = &spec.general.terminal_set {
            let gg = &t.g * gamma.view(((n - 1) * nx, 0), (nx, nu * n));
            for (r, row) in self.rows.terminal.iter().enumerate() {
                let ri = terminal_start + r;
                for c in 0..nu * n {
                    a[(ri, c)] = gg[(row.row, c)];
                }
                if let Some((e, v)) = row.side.slack() {
                    a[(ri, terminal_slack_start + e)] = v;
                }
            }
        }
    }

    /// The bounds of the general and terminal rows for the free response `free`. No
    /// allocation.
    pub(super) fn write_bounds(
        &self,
        spec: &MpcSpec,
        free: &DVector<f64>,
        dims: MpcDims,
        (stage_start, terminal_start): (usize, usize),
        l: &mut [f64],
        u: &mut [f64],
    ) {
        let (nx, n) = (dims.nx, dims.horizon);
        let per = self.rows.stage.len();
        if let Some(g) = &spec.general.rows {
            for k in 0..n {
                let f = &free.as_slice()[k * nx..(k + 1) * nx];
                for (r, row) in self.rows.stage.iter().enumerate() {
                    let off = row_dot(g.g.at(k), row.row, f);
                    let (lo, hi) = self.rows.stage_bounds(spec, k, r, off);
                    l[stage_start + k * per + r] = lo;
                    u[stage_start + k * per + r] = hi;
                }
            }
        }
        if let Some(t) = &spec.general.terminal_set {
            let f = &free.as_slice()[(n - 1) * nx..];
            for (r, row) in self.rows.terminal.iter().enumerate() {
                let off = row_dot(&t.g, row.row, f);
                let (lo, hi) = self.rows.terminal_bounds(spec, r, off);
                l[terminal_start + r] = lo;
                u[terminal_start + r] = hi;
            }
        }
    }
}

/// `aᵀ M b` by plain loops (nalgebra's products of views allocate their result). No
/// allocation.
fn quad(m: &DMatrix<f64>, a: &[f64], b: &[f64]) -> f64 {
    let mut acc = 0.0;
    for (j, bj) in b.iter().enumerate() {
        let col = m.column(j);
        let mut s = 0.0;
        for (i, ai) in a.iter().enumerate() {
            s += ai * col[i];
        }
        acc += s * bj;
    }
    acc
}

/// Row `r` of `m` times `x`. No allocation.
fn row_dot(m: &DMatrix<f64>, r: usize, x: &[f64]) -> f64 {
    x.iter().enumerate().map(|(j, v)| m[(r, j)] * v).sum()
}

/// `Dᵀ blkdiag(v_k S_full) D` (`D` the first difference, `(DU)₀ = u₀`).
fn rate_hessian(s: &DMatrix<f64>, grid: &PredictionGrid, nu: usize, n: usize) -> DMatrix<f64> {
    let mut h = DMatrix::zeros(nu * n, nu * n);
    crate::general::rate_blocks(grid, n, |r, c, w| {
        let mut v = h.view_mut((r * nu, c * nu), (nu, nu));
        v += s * w;
    });
    h
}
