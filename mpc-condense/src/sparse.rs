//! The sparse formulation: states kept as variables, dynamics as equality rows,
//! `z = [U, X, ε]`.
//!
//! # Math
//!
//! With `X = [x₁; …; x_N]` the cost of the [`mpc`](mpc_traits::mpc) docs is
//! `½ zᵀPz + qᵀz + const` with
//!
//! ```text
//! P_UU = 2 (R̄ + Dᵀ S̄ D)    (block tridiagonal)      q_U = −2 [S u₋₁; 0; …]
//! P_XX = 2 Q̄               (block diagonal)         q_X = −2 Q̄ r
//! P_εε = 2 ρ₂ I                                      q_ε = ρ₁ 1
//! const = rᵀ Q̄ r + u₋₁ᵀ S u₋₁
//! ```
//!
//! Rows (step-major blocks): dynamics `x_{k+1} − A_k x_k − B_k u_k = c_k` (for `k = 0` the
//! right-hand side is `A_0 x₀ + c_0`), then the soft state rows `x_k[i] ± ε_{k,s}`, then the rate
//! rows, then, with general terms ([`mpc_traits::terms`]), their rows of every step and the
//! terminal rows. Hard state bounds are variable bounds on `X`. On a non-uniform prediction grid
//! ([`crate::grid`]) the first dynamics block is stage 0 over the control period and the
//! weights are scaled as in the condensed form. The Hessian does not depend on the
//! model, and only the first dynamics block's bounds depend on `x₀`.

use crate::blocks::{Block, BlockLayout};
use crate::grid::{GridModel, PredictionGrid};
use crate::quad::fill_values_from_dense;
use crate::rows::{
    rate_inputs, state_row_bounds, state_rows_per_step, write_rate_bounds, StateRow, StateRowKind,
};
use crate::weights::{copy_weights, state_weight_entry, terminal_weight};
use mpc_traits::error::{ConfigError, SolverError};
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::{MpcDims, MpcSpec, Weights};
use mpc_traits::qp::{CscMatrix, QpProblem};
use nalgebra::{DMatrix, DVector};

mod general;
mod update;

use general::SparseGeneral;
use update::csc_position;

/// The sparse QP and what is needed to refresh it.
#[derive(Debug, Clone)]
pub struct SparseQp {
    dims: MpcDims,
    spec: MpcSpec,
    grid: PredictionGrid,
    /// `A_0 x₀ + c_0` needs `A_0` and `c_0` every cycle.
    a0: DMatrix<f64>,
    c0: DVector<f64>,
    /// `P_N` (weight-dependent, cached).
    terminal: DMatrix<f64>,
    soft_rows: Vec<StateRow>,
    rate_inputs: Vec<usize>,
    problem: QpProblem,
    vars: BlockLayout,
    rows: BlockLayout,
    constant: f64,
    /// For a model that changes ([`SparseQp::time_varying`]): where each stored entry of `A`
    /// comes from in the stage matrices.
    a_sources: Option<Vec<ModelEntry>>,
    /// The general terms ([`general`]); `None` without any.
    general: Option<Box<SparseGeneral>>,
    /// `P`'s values from the weights and slack penalties alone (a retune's data); `P` adds
    /// the general terms' share to them.
    p_weights: Vec<f64>,
}

/// The origin of a stored entry of the constraint matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ModelEntry {
    /// Not from the model (`1` on `x_{k+1}`, slack and rate coefficients).
    Constant,
    /// `−A_k[i, j]` (`at` = column-major index in `A_k`).
    NegA { k: usize, at: usize },
    /// `−B_k[i, j]`.
    NegB { k: usize, at: usize },
}

/// Indices of the variables `z = [U, X, ε]` (`X` holds `x₁ … x_N`).
struct VarIndex {
    u: Block,
    x: Block,
    e: Block,
    dims: MpcDims,
}

impl VarIndex {
    /// `u_k[j]`.
    fn u(&self, k: usize, j: usize) -> usize {
        self.u.start + k * self.dims.nu + j
    }
    /// `x_{k+1}[i]`.
    fn x(&self, k: usize, i: usize) -> usize {
        self.x.start + k * self.dims.nx + i
    }
    /// `ε_{k,s}`.
    fn e(&self, k: usize, s: usize) -> usize {
        self.e.start + k * self.dims.n_soft + s
    }
    /// The terminal slack `s` (after the per-step ones).
    fn et(&self, s: usize) -> usize {
        self.e.end() + s
    }
}

/// The row blocks: dynamics, soft state rows, rate rows, and with general terms the general
/// rows of every step and the terminal rows.
struct RowBlocks {
    dynamics: Block,
    soft: Block,
    rate: Block,
    general: Option<(Block, Block)>,
}

/// The constraint matrix (`m` rows) of the module docs, with exactly the structurally set
/// entries kept (zeros of `A_k`, `B_k` left out), so the pattern is fixed by the model — or,
/// with `structural`, every entry of `A_k` and `B_k`, for a model that changes.
#[allow(clippy::too_many_arguments)]
fn constraint_matrix(
    staged: &GridModel<'_>,
    soft_rows: &[StateRow],
    rate_inputs: &[usize],
    idx: &VarIndex,
    rb: &RowBlocks,
    m: usize,
    structural: bool,
    general_rows: impl FnOnce(&mut dyn FnMut(usize, usize, f64)),
) -> CscMatrix {
    let (nx, nu, n) = (idx.dims.nx, idx.dims.nu, idx.dims.horizon);
    let nz = idx.et(idx.dims.n_soft_terminal);
    let mut a = DMatrix::zeros(m, nz);
    let mut keep = vec![false; m * nz];
    let mut set = |a: &mut DMatrix<f64>, r: usize, c: usize, v: f64| {
        a[(r, c)] = v;
        keep[c * m + r] = true;
    };
    for k in 0..n {
        let st = staged.stage(k);
        for i in 0..nx {
            let r = rb.dynamics.start + k * nx + i;
            set(&mut a, r, idx.x(k, i), 1.0);
            for j in 0..nu {
                if structural || st.b[(i, j)] != 0.0 {
                    set(&mut a, r, idx.u(k, j), -st.b[(i, j)]);
                }
            }
            if k > 0 {
                for c in 0..nx {
                    if structural || st.a[(i, c)] != 0.0 {
                        set(&mut a, r, idx.x(k - 1, c), -st.a[(i, c)]);
                    }
                }
            }
        }
        for (s, row) in soft_rows.iter().enumerate() {
            let r = rb.soft.start + k * soft_rows.len() + s;
            set(&mut a, r, idx.x(k, row.state), 1.0);
            match row.kind {
                StateRowKind::SoftLower(e) => set(&mut a, r, idx.e(k, e), 1.0),
                StateRowKind::SoftUpper(e) => set(&mut a, r, idx.e(k, e), -1.0),
                StateRowKind::Hard => {}
            }
        }
        for (s, &j) in rate_inputs.iter().enumerate() {
            let r = rb.rate.start + k * rate_inputs.len() + s;
            set(&mut a, r, idx.u(k, j), 1.0);
            if k > 0 {
                set(&mut a, r, idx.u(k - 1, j), -1.0);
            }
        }
    }
    general_rows(&mut |r, c, v| set(&mut a, r, c, v));
    CscMatrix::from_fn_pattern(m, nz, |r, c| keep[c * m + r], |r, c| a[(r, c)])
}

/// The general and terminal rows' coefficients (`G_k` on `x_{k+1}`, `H_k` on `u_k`, `G_N` on
/// `x_N`, `±1` on a soft row's slack), through `set(row, column, value)`.
fn write_general_rows(
    spec: &MpcSpec,
    general: &SparseGeneral,
    idx: &VarIndex,
    (stage, terminal): (Block, Block),
    set: &mut dyn FnMut(usize, usize, f64),
) {
    let (nx, nu, n) = (idx.dims.nx, idx.dims.nu, idx.dims.horizon);
    if let Some(g) = &spec.general.rows {
        let per = general.rows.stage.len();
        for k in 0..n {
            for (r, row) in general.rows.stage.iter().enumerate() {
                let ri = stage.start + k * per + r;
                for i in 0..nx {
                    set(ri, idx.x(k, i), g.g.at(k)[(row.row, i)]);
                }
                if let Some(h) = &g.h {
                    for j in 0..nu {
                        set(ri, idx.u(k, j), h.at(k)[(row.row, j)]);
                    }
                }
                if let Some((e, v)) = row.side.slack() {
                    set(ri, idx.e(k, e), v);
                }
            }
        }
    }
    if let Some(t) = &spec.general.terminal_set {
        for (r, row) in general.rows.terminal.iter().enumerate() {
            let ri = terminal.start + r;
            for i in 0..nx {
                set(ri, idx.x(n - 1, i), t.g[(row.row, i)]);
            }
            if let Some((e, v)) = row.side.slack() {
                set(ri, idx.et(e), v);
            }
        }
    }
}

/// Where each stored entry of `a` (the dynamics rows of the module docs) comes from in the
/// stage matrices.
fn model_entries(a: &CscMatrix, idx: &VarIndex, rb: &RowBlocks) -> Vec<ModelEntry> {
    let (nx, nu) = (idx.dims.nx, idx.dims.nu);
    let mut out = vec![ModelEntry::Constant; a.nnz()];
    for c in 0..a.ncols {
        for p in a.colptr[c]..a.colptr[c + 1] {
            let r = a.rowval[p];
            if r < rb.dynamics.start || r >= rb.dynamics.end() {
                continue;
            }
            let (k, i) = ((r - rb.dynamics.start) / nx, (r - rb.dynamics.start) % nx);
            if c >= idx.u.start && c < idx.u.end() {
                let (kc, j) = ((c - idx.u.start) / nu, (c - idx.u.start) % nu);
                if kc == k {
                    out[p] = ModelEntry::NegB { k, at: j * nx + i };
                }
            } else if c >= idx.x.start && c < idx.x.end() {
                let (kc, j) = ((c - idx.x.start) / nx, (c - idx.x.start) % nx);
                if kc + 1 == k {
                    out[p] = ModelEntry::NegA { k, at: j * nx + i };
                }
            }
        }
    }
    out
}

/// Hessian pattern (values filled by the weights): U entries of the same input in the same or
/// adjacent steps; X diagonal plus the full last block (P_N); ε diagonal.
///
/// With `full` (general terms present) also every pair of inputs of the same or adjacent
/// steps, the full block of each state, and each state block with the inputs of its stage.
fn hessian_pattern(idx: &VarIndex, nz: usize, full: bool) -> CscMatrix {
    let (nx, nu, n) = (idx.dims.nx, idx.dims.nu, idx.dims.horizon);
    let (xb, eb) = (idx.x, idx.e);
    let p_keep = |r: usize, c: usize| {
        if r > c {
            return false;
        }
        if c < xb.start {
            let (kr, jr, kc, jc) = (r / nu, r % nu, c / nu, c % nu);
            (jr == jc || full) && kc - kr <= 1
        } else if c < eb.start {
            let kc = (c - xb.start) / nx;
            let same_block = r >= xb.start && (r - xb.start) / nx == kc;
            let own_inputs = r < xb.start && r / nu == kc;
            r == c || (r >= xb.start + (n - 1) * nx) || (full && (same_block || own_inputs))
        } else {
            r == c
        }
    };
    CscMatrix::from_fn_pattern(nz, nz, p_keep, |_, _| 0.0)
}

/// Variable bounds: input bounds on U, hard state bounds on X, `ε ≥ 0`.
fn variable_bounds(spec: &MpcSpec, idx: &VarIndex, nz: usize) -> (Vec<f64>, Vec<f64>) {
    let (nx, nu, n, ns) = (idx.dims.nx, idx.dims.nu, idx.dims.horizon, idx.dims.n_soft);
    let mut lb = vec![f64::NEG_INFINITY; nz];
    let mut ub = vec![f64::INFINITY; nz];
    for k in 0..n {
        for j in 0..nu {
            lb[idx.u(k, j)] = spec.input_lower[j];
            ub[idx.u(k, j)] = spec.input_upper[j];
        }
        for i in 0..nx {
            if !spec.soft_indices.contains(&i) {
                lb[idx.x(k, i)] = spec.state_lower[i];
                ub[idx.x(k, i)] = spec.state_upper[i];
            }
        }
        for s in 0..ns {
            lb[idx.e(k, s)] = 0.0;
        }
    }
    for s in 0..idx.dims.n_soft_terminal {
        lb[idx.et(s)] = 0.0;
    }
    (lb, ub)
}

impl SparseQp {
    /// Builds the QP for `model` and `spec` (validated here) on the uniform grid. Refused as
    /// [`CondensedQp::new`](crate::condensed::CondensedQp::new) is. Allocates (setup time):
    /// it keeps the `O(N·(nx + nu)²)` nonzeros of the stage-wise matrices, and builds the
    /// constraint matrix dense (`m × n`, with a mask of as many bytes) and then the Hessian
    /// dense (`n²`) on the way; cost `O(m·n + n²)`, quadratic in `N`.
    pub fn new(model: &dyn ModelBase, spec: &MpcSpec) -> Result<Self, ConfigError> {
        Self::on_grid(model, spec, PredictionGrid::uniform())
    }

    /// Builds the QP on `grid` (as [`CondensedQp::on_grid`](crate::condensed::CondensedQp::on_grid)).
    /// Refused as [`new`](Self::new) is, and (naming `A_data`) when stage 0 cannot be
    /// resampled. Allocates; cost as `new`.
    pub fn on_grid(
        model: &dyn ModelBase,
        spec: &MpcSpec,
        grid: PredictionGrid,
    ) -> Result<Self, ConfigError> {
        Self::build(model, spec, grid, false)
    }

    /// [`on_grid`](Self::on_grid) for a model that will change every cycle
    /// ([`update_model`](Self::update_model)): the constraint matrix keeps every entry of the
    /// stage matrices. Until the first update the QP is that of `model`, stage 0 not
    /// resampled (as [`CondensedQp::time_varying`](crate::condensed::CondensedQp::time_varying)).
    /// Refused as [`new`](Self::new) is; general terms are accepted.
    pub fn time_varying(
        model: &dyn ModelBase,
        spec: &MpcSpec,
        grid: PredictionGrid,
    ) -> Result<Self, ConfigError> {
        Self::build(model, spec, grid, true)
    }

    fn build(
        model: &dyn ModelBase,
        spec: &MpcSpec,
        grid: PredictionGrid,
        time_varying: bool,
    ) -> Result<Self, ConfigError> {
        let (nx, nu, n) = (model.nx(), model.nu(), spec.horizon);
        spec.validate(nx, nu)?;
        let staged = GridModel::for_build(model, grid, time_varying)?;
        let ns = spec.n_soft();
        let dims = spec.dims(nx, nu);
        let general_terms =
            (!spec.general.is_empty()).then(|| Box::new(SparseGeneral::new(spec, &grid, dims)));
        let mut vars = BlockLayout::new();
        let idx = VarIndex {
            u: vars.push(nu, n),
            x: vars.push(nx, n),
            e: vars.push(ns, n),
            dims,
        };
        if dims.n_soft_terminal > 0 {
            vars.push(dims.n_soft_terminal, 1);
        }
        let soft_rows = state_rows_per_step(spec, false);
        let rate_inputs = rate_inputs(spec);
        let mut rows = BlockLayout::new();
        let row_blocks = RowBlocks {
            dynamics: rows.push(nx, n),
            soft: rows.push(soft_rows.len(), n),
            rate: rows.push(rate_inputs.len(), n),
            general: general_terms.as_ref().map(|g| {
                (
                    rows.push(g.rows.stage.len(), n),
                    rows.push(g.rows.terminal.len(), 1),
                )
            }),
        };
        let m = rows.len();
        let write_general = |set: &mut dyn FnMut(usize, usize, f64)| {
            if let (Some(g), Some(blocks)) = (&general_terms, row_blocks.general) {
                write_general_rows(spec, g, &idx, blocks, set);
            }
        };
        let a_csc = constraint_matrix(
            &staged,
            &soft_rows,
            &rate_inputs,
            &idx,
            &row_blocks,
            m,
            time_varying,
            write_general,
        );
        let a_sources = time_varying.then(|| model_entries(&a_csc, &idx, &row_blocks));
        let p_csc = hessian_pattern(&idx, vars.len(), general_terms.is_some());
        let mut general_terms = general_terms;
        if let (Some(g), Some(blocks)) = (general_terms.as_mut(), row_blocks.general) {
            let mut at = Vec::new();
            write_general_rows(spec, g, &idx, blocks, &mut |r, c, _| {
                at.push(csc_position(&a_csc, r, c));
            });
            g.a_positions = at;
            let mut at = Vec::new();
            let (u, x) = (|k| idx.u(k, 0), |k| idx.x(k, 0));
            g.emit_hessian(&grid, dims, (&u, &x), &mut |r, c, _| {
                at.push(csc_position(&p_csc, r, c));
            });
            g.p_positions = at;
        }
        let (lb, ub) = variable_bounds(spec, &idx, vars.len());
        let mut q = vec![0.0; vars.len()];
        let penalties = crate::general::slack_penalties_in_order(spec);
        for (v, (l1, _)) in q[idx.e.start..].iter_mut().zip(penalties) {
            *v = l1;
        }
        let st0 = staged.stage(0);
        let mut qp = Self {
            dims,
            spec: spec.clone(),
            grid,
            a0: st0.a.clone(),
            c0: st0.c.clone(),
            terminal: DMatrix::zeros(nx, nx),
            soft_rows,
            rate_inputs,
            problem: QpProblem {
                p: p_csc,
                q,
                a: a_csc,
                l: vec![0.0; m],
                u: vec![0.0; m],
                lb,
                ub,
            },
            vars,
            rows,
            constant: 0.0,
            a_sources,
            general: general_terms,
            p_weights: Vec::new(),
        };
        qp.p_weights = vec![0.0; qp.problem.p.nnz()];
        qp.write_fixed_row_bounds(&staged, &row_blocks);
        let mut data = vec![0.0; qp.weight_data_len()];
        qp.prepare_weights(model, &spec.weights, &mut data)?;
        qp.apply_weights(&data);
        let r0 = vec![0.0; dims.reference_dim * n];
        qp.refresh(&vec![0.0; nx], &r0, &vec![0.0; nu], 1.0);
        Ok(qp)
    }

    /// True when built by [`time_varying`](Self::time_varying).
    pub fn supports_model_update(&self) -> bool {
        self.a_sources.is_some()
    }

    /// Takes a new model: `staged.stage(k)` is stage `k` on this QP's grid (stage 0 over the
    /// first interval, as the caller discretised it). Rewrites the dynamics rows' values of
    /// `A`, their right-hand sides `c_k` and the `A_0`, `c_0` the next
    /// [`refresh`](Self::refresh) uses; the Hessian does not depend on the model. Pass the
    /// new `A` values ([`problem`](Self::problem)) to the backend. Refused with
    /// [`SolverError::Dimension`] (naming `model (nx)` or `model (nu)`) for a model of other
    /// sizes and [`SolverError::InvalidData`] for a QP built for a fixed model, nothing
    /// changed. No allocation; `O(nnz(A) + N·nx)`.
    pub fn update_model(&mut self, staged: &dyn ModelBase) -> Result<(), SolverError> {
        crate::grid::check_model_size(staged, self.dims.nx, self.dims.nu)?;
        let Some(sources) = &self.a_sources else {
            return Err(SolverError::InvalidData(
                "this sparse QP was built for a fixed model (use SparseQp::time_varying)".into(),
            ));
        };
        for (v, src) in self.problem.a.nzval.iter_mut().zip(sources) {
            match *src {
                ModelEntry::Constant => {}
                ModelEntry::NegA { k, at } => *v = -staged.stage(k).a.as_slice()[at],
                ModelEntry::NegB { k, at } => *v = -staged.stage(k).b.as_slice()[at],
            }
        }
        let st0 = staged.stage(0);
        self.a0.copy_from(st0.a);
        self.c0.copy_from(st0.c);
        self.write_dynamics_offsets(staged);
        Ok(())
    }

    /// Right-hand sides `c_k` of the dynamics rows `k ≥ 1` (row block 0).
    fn write_dynamics_offsets(&mut self, staged: &dyn ModelBase) {
        let (nx, n) = (self.dims.nx, self.dims.horizon);
        let start = self.rows.blocks()[0].start;
        for k in 1..n {
            let c = staged.stage(k).c;
            for i in 0..nx {
                self.problem.l[start + k * nx + i] = c[i];
                self.problem.u[start + k * nx + i] = c[i];
            }
        }
    }

    /// Row bounds that do not change with the cycle: dynamics `k ≥ 1` (`= c_k`), the soft
    /// rows and the general rows.
    fn write_fixed_row_bounds(&mut self, staged: &GridModel<'_>, rb: &RowBlocks) {
        let n = self.dims.horizon;
        self.write_dynamics_offsets(staged);
        for k in 0..n {
            for (s, row) in self.soft_rows.iter().enumerate() {
                let (l, u) = state_row_bounds(&self.spec, *row, 0.0);
                self.problem.l[rb.soft.start + k * self.soft_rows.len() + s] = l;
                self.problem.u[rb.soft.start + k * self.soft_rows.len() + s] = u;
            }
        }
        self.write_general_bounds();
    }

    /// The general and terminal rows' bounds (from the values in `spec`). No allocation.
    fn write_general_bounds(&mut self) {
        let n = self.dims.horizon;
        if let (Some(g), Some((stage, terminal))) = (&self.general, self.general_row_blocks()) {
            let (l, u) = (&mut self.problem.l, &mut self.problem.u);
            for k in 0..n {
                for r in 0..g.rows.stage.len() {
                    let at = stage.start + k * g.rows.stage.len() + r;
                    (l[at], u[at]) = g.rows.stage_bounds(&self.spec, k, r, 0.0);
                }
            }
            for r in 0..g.rows.terminal.len() {
                (l[terminal.start + r], u[terminal.start + r]) =
                    g.rows.terminal_bounds(&self.spec, r, 0.0);
            }
        }
    }

    /// Problem sizes.
    pub fn dims(&self) -> MpcDims {
        self.dims
    }

    /// The general terms with their current values (those of the last general update).
    pub fn general(&self) -> &mpc_traits::terms::GeneralTerms {
        &self.spec.general
    }

    /// The prediction grid it was built on.
    pub fn grid(&self) -> PredictionGrid {
        self.grid
    }
    /// The QP with the data of the last refresh.
    pub fn problem(&self) -> &QpProblem {
        &self.problem
    }
    /// Variable blocks `[U, X, ε]`, then the terminal slacks' block when there are soft
    /// terminal rows.
    pub fn variable_layout(&self) -> &BlockLayout {
        &self.vars
    }
    /// Row blocks `[dynamics, soft state rows, rate rows]`, then with general terms
    /// `[general rows, terminal rows]`.
    pub fn row_layout(&self) -> &BlockLayout {
        &self.rows
    }
    /// Constant term of the cost at the last refresh.
    pub fn constant(&self) -> f64 {
        self.constant
    }

    /// Length of the weight-dependent data: P values, then `P_N`.
    pub fn weight_data_len(&self) -> usize {
        self.problem.p.nnz() + self.dims.nx * self.dims.nx
    }

    /// Computes the weight-dependent data for `weights` into `out`
    /// ([`weight_data_len`](Self::weight_data_len) values), to run off the real-time thread.
    /// Refused as [`CondensedQp::prepare_weights`](crate::condensed::CondensedQp::prepare_weights)
    /// is (naming `weights.*` or `terminal`). Allocates the dense Hessian (`n²`); cost
    /// `O(n² + N·nx²)`, plus one DARE for `dare`. Panics if `out` has another length.
    pub fn prepare_weights(
        &self,
        model: &dyn ModelBase,
        weights: &Weights,
        out: &mut [f64],
    ) -> Result<(), ConfigError> {
        let (nx, nu, n) = (self.dims.nx, self.dims.nu, self.dims.horizon);
        weights.validate(nx, nu)?;
        let terminal = terminal_weight(model, n, self.spec.terminal, weights)?;
        let nz = self.vars.len();
        let mut h = DMatrix::zeros(nz, nz);
        for k in 0..n {
            for j in 0..nu {
                let i = k * nu + j;
                // Δu_k = u_k − u_{k−1} puts S_k on (k,k) and, for k+1 < N, Δu_{k+1} puts S_{k+1}
                // on (k,k) and −S_{k+1} on (k, k+1); S_k = S · the grid's move weight.
                let g = &self.grid;
                let s_k = weights.s[j] * g.move_weight_scale(k);
                let s_next = weights.s[j] * g.move_weight_scale(k + 1);
                let next = if k + 1 < n { s_next } else { 0.0 };
                h[(i, i)] = 2.0 * (weights.r[j] * g.stage_scale(k) + s_k + next);
                if k + 1 < n {
                    h[(i, i + nu)] = -2.0 * s_next;
                    h[(i + nu, i)] = -2.0 * s_next;
                }
            }
            let xs = self.vars.blocks()[1].start + k * nx;
            for i in 0..nx {
                for j in 0..nx {
                    h[(xs + i, xs + j)] = 2.0
                        * state_weight_entry(
                            &weights.q,
                            &terminal,
                            k,
                            n,
                            self.grid.stage_scale(k),
                            (i, j),
                        );
                }
            }
        }
        let penalties = crate::general::slack_penalties_in_order(&self.spec);
        for (i, (_, l2)) in (self.vars.blocks()[2].start..nz).zip(penalties) {
            h[(i, i)] = 2.0 * l2;
        }
        let mut p = self.problem.p.clone();
        fill_values_from_dense(&mut p, &h);
        let nnz = p.nnz();
        out[..nnz].copy_from_slice(&p.nzval);
        out[nnz..].copy_from_slice(terminal.as_slice());
        Ok(())
    }

    /// Installs data made by [`prepare_weights`](Self::prepare_weights) (the weights' share of
    /// `P`; the general terms' share is added to it). `data` holds
    /// [`weight_data_len`](Self::weight_data_len) values (a shorter one panics: it comes from
    /// `prepare_weights` on this problem). No allocation; `O(nnz(P))`.
    pub fn apply_weights(&mut self, data: &[f64]) {
        let nnz = self.problem.p.nnz();
        self.p_weights.copy_from_slice(&data[..nnz]);
        self.terminal.as_mut_slice().copy_from_slice(&data[nnz..]);
        self.write_hessian_values();
    }

    /// `P = P_weights + P_general` (module [`general`]). No allocation.
    fn write_hessian_values(&mut self) {
        let idx = self.var_index();
        let p = &mut self.problem.p.nzval;
        p.copy_from_slice(&self.p_weights);
        let Some(g) = &self.general else {
            return;
        };
        let (u, x) = (|k| idx.u(k, 0), |k| idx.x(k, 0));
        let mut at = g.p_positions.iter();
        g.emit_hessian(&self.grid, self.dims, (&u, &x), &mut |_, _, v| {
            if let Some(&i) = at.next() {
                p[i] += v;
            }
        });
    }

    /// The variable indices of `z` (from the layout).
    fn var_index(&self) -> VarIndex {
        let b = self.vars.blocks();
        VarIndex {
            u: b[0],
            x: b[1],
            e: b[2],
            dims: self.dims,
        }
    }

    /// Sets the weights the linear term and constant use (lengths unchanged: no allocation;
    /// `O(nx + nu)`). Panics if a length differs from the problem's.
    pub fn set_weight_vectors(&mut self, weights: &Weights) {
        copy_weights(&mut self.spec.weights, weights);
    }

    /// Refreshes the linear term, the constant and the bounds (arguments as in
    /// [`CondensedQp::refresh`](crate::condensed::CondensedQp::refresh)). No allocation; cost
    /// `O(N·nx²)`, with an output cost also `O(N·(nx + nu + reference_dim)·reference_dim)`.
    /// Panics if `x0`, `reference` or `u_prev` is shorter than its size.
    pub fn refresh(
        &mut self,
        x0: &[f64],
        reference: &[f64],
        u_prev: &[f64],
        first_step_scale: f64,
    ) {
        let (nx, nu, n) = (self.dims.nx, self.dims.nu, self.dims.horizon);
        let xs = self.vars.blocks()[1].start;
        let s0 = self.grid.move_weight_scale(0);
        // The general terms add to every input's entry (`−2 L_u r`): start from 0 each cycle.
        let inputs = self.input_range();
        self.problem.q[inputs].fill(0.0);
        for j in 0..nu {
            self.problem.q[j] = -2.0 * (self.spec.weights.s[j] * s0) * u_prev[j];
        }
        let mut c = 0.0;
        let tracks = self.spec.state_tracks_reference();
        for k in 0..n {
            let scale = self.grid.stage_scale(k);
            for i in 0..nx {
                if !tracks {
                    // An output-space reference: the diagonal weights weigh x itself.
                    self.problem.q[xs + k * nx + i] = 0.0;
                    continue;
                }
                let mut qr = 0.0;
                for j in 0..nx {
                    let w = &self.spec.weights.q;
                    qr += state_weight_entry(w, &self.terminal, k, n, scale, (i, j))
                        * reference[k * nx + j];
                }
                self.problem.q[xs + k * nx + i] = -2.0 * qr;
                c += reference[k * nx + i] * qr;
            }
        }
        for j in 0..nu {
            c += self.spec.weights.s[j] * s0 * u_prev[j] * u_prev[j];
        }
        if let Some(g) = &self.general {
            let starts = (self.vars.blocks()[0].start, xs);
            c += g.add_linear(&mut self.problem.q, reference, u_prev, self.dims, starts);
        }
        self.constant = c;
        // First dynamics block: x₁ − B₀u₀ = A₀x₀ + c₀.
        for i in 0..nx {
            let mut v = self.c0[i];
            for j in 0..nx {
                v += self.a0[(i, j)] * x0[j];
            }
            self.problem.l[i] = v;
            self.problem.u[i] = v;
        }
        write_rate_bounds(
            &self.spec,
            &self.grid,
            &self.rate_inputs,
            u_prev,
            first_step_scale,
            self.rows.blocks()[2].start,
            &mut self.problem.l,
            &mut self.problem.u,
        );
    }

    /// Index range of `U` in `z`.
    pub fn input_range(&self) -> std::ops::Range<usize> {
        let b = self.vars.blocks()[0];
        b.start..b.end()
    }
    /// Index range of `X` in `z`.
    pub fn state_range(&self) -> std::ops::Range<usize> {
        let b = self.vars.blocks()[1];
        b.start..b.end()
    }
    /// Index range of `ε` in `z` (the per-step slacks, then the terminal ones).
    pub fn slack_range(&self) -> std::ops::Range<usize> {
        let b = self.vars.blocks()[2];
        b.start..b.end() + self.dims.n_soft_terminal
    }
}
