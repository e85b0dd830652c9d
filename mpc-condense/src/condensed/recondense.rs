//! Re-condensing for a prediction model that changes every cycle
//! ([`CondensedQp::update_model`]).
//!
//! # What is recomputed, and how
//!
//! A new model `(A_k, B_k, c_k)` changes `Φ`, `Γ`, `w`, `G = 2ΓᵀQ̄`, the Hessian's `U` block
//! and the constraint rows of the states (`Γ_row`); the weights, the rate rows and the bounds'
//! structure do not change. With `Q̄_k` the weight on `x_{k+1}` (terminal weight in the last
//! one) and `T(k, j) = A_k ⋯ A_{j+1}` (`I` for `k = j`), `Γ_{k,j} = T(k, j) B_j` and for
//! `i ≤ j`
//!
//! ```text
//! (ΓᵀQ̄Γ)_{ij} = Σ_{k ≥ j} Γ_{k,i}ᵀ Q̄_k Γ_{k,j} = B_iᵀ A_{i+1}ᵀ ⋯ A_jᵀ P_j B_j,
//! P_{N−1} = Q̄_{N−1},      P_j = Q̄_j + A_{j+1}ᵀ P_{j+1} A_{j+1}
//! ```
//!
//! so one backward sweep over `j` (a Lyapunov-like recursion for `P_j`) and, inside it, a
//! sweep down `i` carrying `Y = A_{i+1}ᵀ ⋯ A_jᵀ P_j B_j` give every block of the upper
//! triangle for `N·(2nx³) + N²/2·(nx²nu + nx·nu²)` flops, instead of the `(nx·N)·(nu·N)²`
//! of the dense product. `Φ`, `Γ`, `w` cost `N·nx³ + N²/2·nx²nu`, `G` `N²·nx·nu` (diagonal
//! `Q`; `N·nx²·nu` more for the terminal block).
//! Everything is written into storage allocated when the formulation was built
//! ([`CondensedQp::time_varying`]).

use super::{fill_prediction_matrices, CondensedQp};
use crate::small::{mul_into, mul_tr_into};
use mpc_traits::error::SolverError;
use mpc_traits::model::ModelBase;
use nalgebra::DMatrix;

/// Marks a stored entry of `A` that does not depend on the model (the `±1` of slacks and
/// rate rows).
const CONSTANT: usize = usize::MAX;

/// Storage of the re-condensing, allocated at build.
#[derive(Debug, Clone)]
pub(super) struct Scratch {
    /// For each stored entry of `A`, its index in `Γ`'s column-major storage, or
    /// [`CONSTANT`].
    a_source: Vec<usize>,
    /// `P_j` and the next one (`nx × nx`).
    lyap: DMatrix<f64>,
    lyap_next: DMatrix<f64>,
    /// `P_{j+1} A_{j+1}` (`nx × nx`).
    product: DMatrix<f64>,
    /// `Y` and the next one (`nx × nu`).
    y: DMatrix<f64>,
    y_next: DMatrix<f64>,
    /// One Hessian block `B_iᵀ Y` (`nu × nu`).
    block: DMatrix<f64>,
}

impl Scratch {
    /// Storage for `qp`, whose constraint matrix has the structural pattern.
    pub(super) fn new(qp: &CondensedQp) -> Self {
        let (nx, nu) = (qp.dims.nx, qp.dims.nu);
        Self {
            a_source: gamma_sources(qp),
            lyap: DMatrix::zeros(nx, nx),
            lyap_next: DMatrix::zeros(nx, nx),
            product: DMatrix::zeros(nx, nx),
            y: DMatrix::zeros(nx, nu),
            y_next: DMatrix::zeros(nx, nu),
            block: DMatrix::zeros(nu, nu),
        }
    }
}

/// Where each stored entry of `qp`'s constraint matrix comes from in `Γ`.
fn gamma_sources(qp: &CondensedQp) -> Vec<usize> {
    let a = &qp.problem.a;
    let (nx, nu, n) = (qp.dims.nx, qp.dims.nu, qp.dims.horizon);
    let per_step = qp.state_rows.len();
    let state_end = qp.rows.blocks()[0].end();
    let mut out = vec![CONSTANT; a.nnz()];
    for c in 0..a.ncols {
        for p in a.colptr[c]..a.colptr[c + 1] {
            let r = a.rowval[p];
            if r < state_end && c < nu * n {
                let (k, row) = (r / per_step, &qp.state_rows[r % per_step]);
                if c < nu * (k + 1) {
                    out[p] = c * nx * n + k * nx + row.state;
                }
            }
        }
    }
    out
}

impl CondensedQp {
    /// True when built by [`time_varying`](Self::time_varying), so that
    /// [`update_model`](Self::update_model) can run.
    pub fn supports_model_update(&self) -> bool {
        self.ltv.is_some()
    }

    /// Re-condenses for a new model: `staged.stage(k)` is stage `k` **on this QP's grid**
    /// (stage 0 over the first interval, as the caller discretised it). Recomputes `Φ`, `Γ`,
    /// `w`, `G`, the Hessian values (by the backward sweep of docs/formulation.md) and the
    /// state rows' values of `A` with the weights and terminal weight in force; the next
    /// [`refresh`](Self::refresh) uses them. Pass the new `P` and `A` values
    /// ([`problem`](Self::problem)) to the backend.
    ///
    /// Refused with [`SolverError::Dimension`] (naming `model (nx)` or `model (nu)`) for a
    /// model of other sizes and [`SolverError::InvalidData`] for a QP built for a fixed model,
    /// nothing changed. No allocation; cost `O(N·nx³ + N²·nx·nu·(nx + nu) + nnz(A))`.
    pub fn update_model(&mut self, staged: &dyn ModelBase) -> Result<(), SolverError> {
        crate::grid::check_model_size(staged, self.dims.nx, self.dims.nu)?;
        let Some(mut scratch) = self.ltv.take() else {
            return Err(SolverError::InvalidData(
                "this condensed QP was built for a fixed model (use CondensedQp::time_varying)"
                    .into(),
            ));
        };
        fill_prediction_matrices(staged, &mut self.phi, &mut self.gamma, &mut self.w);
        self.fill_gain();
        self.fill_hessian(staged, &mut scratch);
        for (v, &src) in self.problem.a.nzval.iter_mut().zip(&scratch.a_source) {
            if src != CONSTANT {
                *v = self.gamma.as_slice()[src];
            }
        }
        self.ltv = Some(scratch);
        Ok(())
    }

    /// `Q̄_k[i][j]`: the weight on `x_{k+1}`, scaled by the grid, terminal weight in the last.
    fn stage_weight(&self, k: usize, i: usize, j: usize) -> f64 {
        crate::weights::state_weight_entry(
            &self.spec.weights.q,
            &self.terminal,
            k,
            self.dims.horizon,
            self.grid.stage_scale(k),
            (i, j),
        )
    }

    /// `G = 2 Γᵀ Q̄` (`Q̄` diagonal but for the terminal block).
    fn fill_gain(&mut self) {
        let (nx, nu, n) = (self.dims.nx, self.dims.nu, self.dims.horizon);
        for k in 0..n {
            for i in 0..nx {
                let col = k * nx + i;
                for c in 0..nu * n {
                    let mut v = 0.0;
                    if k + 1 == n {
                        for j in 0..nx {
                            v += self.gamma[(k * nx + j, c)] * self.stage_weight(k, j, i);
                        }
                    } else {
                        v = self.gamma[(col, c)] * self.stage_weight(k, i, i);
                    }
                    self.g[(c, col)] = 2.0 * v;
                }
            }
        }
    }

    /// The Hessian's values: `2 (ΓᵀQ̄Γ + R̄ + DᵀS̄D)` on the `U` block by the backward sweep,
    /// `2ρ₂` on the slacks.
    fn fill_hessian(&mut self, staged: &dyn ModelBase, s: &mut Scratch) {
        let n = self.dims.horizon;
        let nx = self.dims.nx;
        s.lyap.fill(0.0);
        for i in 0..nx {
            for j in 0..nx {
                s.lyap[(i, j)] = self.stage_weight(n - 1, i, j);
            }
        }
        for j in (0..n).rev() {
            if j + 1 < n {
                let a = staged.stage(j + 1).a;
                mul_into(&mut s.product, &s.lyap, a);
                mul_tr_into(&mut s.lyap_next, a, &s.product);
                for i in 0..nx {
                    s.lyap_next[(i, i)] += self.stage_weight(j, i, i);
                }
                std::mem::swap(&mut s.lyap, &mut s.lyap_next);
            }
            mul_into(&mut s.y, &s.lyap, staged.stage(j).b);
            for i in (0..=j).rev() {
                mul_tr_into(&mut s.block, staged.stage(i).b, &s.y);
                self.write_block(i, j, &s.block);
                if i > 0 {
                    mul_tr_into(&mut s.y_next, staged.stage(i).a, &s.y);
                    std::mem::swap(&mut s.y, &mut s.y_next);
                }
            }
        }
        self.add_input_weights();
    }

    /// Writes `2·block` as block `(i, j)`, `i ≤ j`, of the upper triangle of `P_UU` (column
    /// `c < nu·N` of the pattern holds rows `0..=c`).
    fn write_block(&mut self, i: usize, j: usize, block: &DMatrix<f64>) {
        let nu = self.dims.nu;
        let p = &mut self.problem.p;
        for b in 0..nu {
            let c = j * nu + b;
            for a in 0..nu {
                let r = i * nu + a;
                if r <= c {
                    p.nzval[p.colptr[c] + r] = 2.0 * block[(a, b)];
                }
            }
        }
    }

    /// Adds `2 (R̄ + DᵀS̄D)` (banded: same input, same or next step) to `P_UU`.
    fn add_input_weights(&mut self) {
        let (nu, n) = (self.dims.nu, self.dims.horizon);
        let w = &self.spec.weights;
        let p = &mut self.problem.p;
        for k in 0..n {
            for j in 0..nu {
                let c = k * nu + j;
                let s_k = w.s[j] * self.grid.move_weight_scale(k);
                let s_next = if k + 1 < n {
                    w.s[j] * self.grid.move_weight_scale(k + 1)
                } else {
                    0.0
                };
                p.nzval[p.colptr[c] + c] +=
                    2.0 * (w.r[j] * self.grid.stage_scale(k) + s_k + s_next);
                if k > 0 {
                    // Δu_k couples u_k with u_{k−1}: the entry above the diagonal block.
                    p.nzval[p.colptr[c] + c - nu] -= 2.0 * s_k;
                }
            }
        }
    }
}
