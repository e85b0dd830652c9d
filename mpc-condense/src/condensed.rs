//! The condensed formulation: states substituted out, `z = [U, ε]`.
//!
//! # Math
//!
//! Stacking `X = [x₁; …; x_N]`, `U = [u₀; …; u_{N−1}]`, the dynamics give
//! `X = Φ x₀ + Γ U + w` with, for stage matrices `(A_k, B_k, c_k)`,
//!
//! ```text
//! Φ_k = A_k Φ_{k−1}              (Φ_{−1} = I)            rows of x_{k+1}
//! Γ_{k,j} = A_k ⋯ A_{j+1} B_j    (j ≤ k, 0 otherwise)
//! w_k = A_k w_{k−1} + c_k        (w_{−1} = 0)
//! ```
//!
//! With `Q̄ = blkdiag(Q, …, Q, Q + P_N)`, `R̄ = blkdiag(R)`, `S̄ = blkdiag(S)`, `D` the
//! first-difference operator (`(DU)_k = u_k − u_{k−1}`, `(DU)_0 = u_0`) and the deviation of the
//! free response from the reference `d = Φ x₀ + w − r`, the cost of the module [`mpc`] docs is
//! `½ zᵀPz + qᵀz + const` with
//!
//! ```text
//! P_UU = 2 (Γᵀ Q̄ Γ + R̄ + Dᵀ S̄ D)          P_εε = 2 ρ₂ I
//! q_U  = G d − 2 [S u₋₁; 0; …; 0]         q_ε  = ρ₁ 1,        G = 2 Γᵀ Q̄
//! const = dᵀ Q̄ d + u₋₁ᵀ S u₋₁
//! ```
//!
//! On the prediction grid of a loop not at `1/dt` ([`crate::grid`]), stage 0 of `Φ`, `Γ`, `w`
//! spans the control period, `Q̄` and `R̄` weigh stage 0 by `σ = T/dt` and `S̄` weighs the
//! first two moves by `1/σ` and `2/(1+σ)` (in `q_U` and `const` too); at `σ = 1` nothing
//! changes.
//!
//! `P` and `G` depend only on the model, the grid and the weights: they are computed once (and on a
//! retune, off the real-time thread) and cached. Each cycle only computes `Φx₀ + w` (nx·N·nx
//! flops), `q_U = G d` (nu·N·nx·N flops) and the row bounds.
//!
//! Rows (step-major): for each step `k = 1..N` the state rows of [`rows::state_rows_per_step`]
//! (`Γ_row U` with, for soft rows, `± ε_{k,s}`), then for each step the rate rows `(DU)_k`,
//! then, with general terms ([`mpc_traits::terms`]), their rows of every step and the
//! terminal rows. Variable bounds: `u_lo ≤ u_k ≤ u_hi`, `ε ≥ 0`.
//!
//! [`mpc`]: mpc_traits::mpc
//! [`rows::state_rows_per_step`]: crate::rows::state_rows_per_step

use crate::blocks::BlockLayout;
use crate::grid::{GridModel, PredictionGrid};
use crate::quad::fill_values_from_dense;
use crate::rows::{
    rate_inputs, state_row_bounds, state_rows_per_step, write_rate_bounds, StateRow, StateRowKind,
};
use crate::weights::{copy_weights, state_weight_entry, terminal_weight};
use mpc_traits::error::ConfigError;
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::{MpcDims, MpcSpec, Weights};
use mpc_traits::qp::{CscMatrix, QpProblem};
use nalgebra::{DMatrix, DVector};

mod general;
mod recondense;

use general::CondensedGeneral;

/// The condensed QP and everything needed to refresh it cheaply.
#[derive(Debug, Clone)]
pub struct CondensedQp {
    dims: MpcDims,
    spec: MpcSpec,
    grid: PredictionGrid,
    phi: DMatrix<f64>,
    gamma: DMatrix<f64>,
    w: DVector<f64>,
    /// `G = 2 Γᵀ Q̄` (weight-dependent, cached).
    g: DMatrix<f64>,
    /// `P_N` (weight-dependent, cached).
    terminal: DMatrix<f64>,
    state_rows: Vec<StateRow>,
    rate_inputs: Vec<usize>,
    problem: QpProblem,
    vars: BlockLayout,
    rows: BlockLayout,
    // Per-cycle scratch.
    free: DVector<f64>,
    dev: DVector<f64>,
    q_u: DVector<f64>,
    constant: f64,
    /// Storage for [`update_model`](Self::update_model); `None` for a formulation built for
    /// a fixed model.
    ltv: Option<Box<recondense::Scratch>>,
    /// The general terms ([`general`]); `None` without any.
    general: Option<Box<CondensedGeneral>>,
}

/// Dense first-difference operator `D` (nu·N square).
fn difference_operator(nu: usize, n: usize) -> DMatrix<f64> {
    let mut d = DMatrix::identity(nu * n, nu * n);
    for k in 1..n {
        for j in 0..nu {
            d[(k * nu + j, (k - 1) * nu + j)] = -1.0;
        }
    }
    d
}

/// `Φ`, `Γ` and `w` by the recursions in the module docs, into storage of the right size
/// (`nx·N × nx`, `nx·N × nu·N` lower block triangular, `nx·N`). No allocation: each new
/// block row is a product of the stage matrix with the block row above it, read through a
/// split borrow.
fn fill_prediction_matrices(
    staged: &dyn ModelBase,
    phi: &mut DMatrix<f64>,
    gamma: &mut DMatrix<f64>,
    w: &mut DVector<f64>,
) {
    let (nx, nu) = (staged.nx(), staged.nu());
    let n = phi.nrows() / nx;
    for k in 0..n {
        let st = staged.stage(k);
        if k == 0 {
            phi.rows_mut(0, nx).copy_from(st.a);
            gamma.view_mut((0, 0), (nx, nu)).copy_from(st.b);
            w.rows_mut(0, nx).copy_from(st.c);
            continue;
        }
        let (above, mut below) = phi.rows_range_pair_mut(..k * nx, k * nx..);
        let prev = above.rows((k - 1) * nx, nx);
        crate::small::mul_into(&mut below.rows_mut(0, nx), st.a, &prev);
        let (above, mut below) = gamma.rows_range_pair_mut(..k * nx, k * nx..);
        let prev = above.view(((k - 1) * nx, 0), (nx, nu * k));
        crate::small::mul_into(&mut below.view_mut((0, 0), (nx, nu * k)), st.a, &prev);
        below.view_mut((0, k * nu), (nx, nu)).copy_from(st.b);
        let (above, mut below) = w.rows_range_pair_mut(..k * nx, k * nx..);
        let prev = above.rows((k - 1) * nx, nx);
        let mut next = below.rows_mut(0, nx);
        next.copy_from(st.c);
        crate::small::mul_add_vec(&mut next, st.a, &prev);
    }
}

/// `Φ`, `Γ` and `w` of a staged model (allocates the storage).
fn prediction_matrices(
    staged: &dyn ModelBase,
    n: usize,
) -> (DMatrix<f64>, DMatrix<f64>, DVector<f64>) {
    let (nx, nu) = (staged.nx(), staged.nu());
    let mut phi = DMatrix::zeros(nx * n, nx);
    let mut gamma = DMatrix::zeros(nx * n, nu * n);
    let mut w = DVector::zeros(nx * n);
    fill_prediction_matrices(staged, &mut phi, &mut gamma, &mut w);
    (phi, gamma, w)
}

/// The constraint matrix: state rows `Γ_row U (± ε)`, then rate rows `(DU)_k`.
///
/// Built dense first (sizes are small), then compressed. For a fixed model only the entries
/// that are non-zero are kept: A depends on the model alone, so its pattern is fixed. With
/// `structural`, for a model that changes, every entry a stage-varying model can make
/// non-zero is kept (the full lower block triangle of `Γ` on state rows).
fn constraint_matrix(
    gamma: &DMatrix<f64>,
    state_rows: &[StateRow],
    rate_inputs: &[usize],
    rows: &BlockLayout,
    dims: MpcDims,
    structural: bool,
    general_rows: impl FnOnce(&mut DMatrix<f64>),
) -> CscMatrix {
    let (nx, nu, n, ns) = (dims.nx, dims.nu, dims.horizon, dims.n_soft);
    let (m, nz) = (rows.len(), nu * n + dims.slack_len());
    let mut a = DMatrix::zeros(m, nz);
    for k in 0..n {
        for (r, row) in state_rows.iter().enumerate() {
            let ri = k * state_rows.len() + r;
            let gi = k * nx + row.state;
            for c in 0..nu * (k + 1) {
                a[(ri, c)] = gamma[(gi, c)];
            }
            match row.kind {
                StateRowKind::Hard => {}
                StateRowKind::SoftLower(s) => a[(ri, nu * n + k * ns + s)] = 1.0,
                StateRowKind::SoftUpper(s) => a[(ri, nu * n + k * ns + s)] = -1.0,
            }
        }
        for (r, &j) in rate_inputs.iter().enumerate() {
            let ri = rows.blocks()[1].start + k * rate_inputs.len() + r;
            a[(ri, k * nu + j)] = 1.0;
            if k > 0 {
                a[(ri, (k - 1) * nu + j)] = -1.0;
            }
        }
    }
    general_rows(&mut a);
    let state_end = rows.blocks()[0].end();
    let per_step = state_rows.len().max(1);
    let in_gamma = |r: usize, c: usize| r < state_end && c < nu * (r / per_step + 1);
    CscMatrix::from_fn_pattern(
        m,
        nz,
        |r, c| a[(r, c)] != 0.0 || (structural && in_gamma(r, c)),
        |r, c| a[(r, c)],
    )
}

/// Hessian pattern (values filled by the weights): the full upper triangle of the U block
/// (`nuu` wide), the diagonal of the ε block.
fn hessian_pattern(nz: usize, nuu: usize) -> CscMatrix {
    CscMatrix::from_fn_pattern(nz, nz, |r, c| r <= c && (c < nuu || r == c), |_, _| 0.0)
}

/// Variable bounds: `u_lo ≤ u_k ≤ u_hi`, `ε ≥ 0`.
fn variable_bounds(spec: &MpcSpec, nz: usize, nu: usize, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut lb = vec![0.0; nz];
    let mut ub = vec![f64::INFINITY; nz];
    for k in 0..n {
        for j in 0..nu {
            lb[k * nu + j] = spec.input_lower[j];
            ub[k * nu + j] = spec.input_upper[j];
        }
    }
    (lb, ub)
}

/// `q` before the first refresh: zero on U, each slack's L1 weight on ε.
fn linear_cost_template(spec: &MpcSpec, nz: usize, nuu: usize) -> Vec<f64> {
    let mut q = vec![0.0; nz];
    for (v, (l1, _)) in q[nuu..]
        .iter_mut()
        .zip(crate::general::slack_penalties_in_order(spec))
    {
        *v = l1;
    }
    q
}

impl CondensedQp {
    /// Builds the QP for `model` and `spec` (validated here) on the uniform grid. Refused
    /// ([`ConfigError`], naming the field) for what [`MpcSpec::validate`] refuses and a
    /// terminal weight that cannot be computed (`terminal`: `dare` without a solution).
    /// Allocates (setup time): it keeps `Φ`, `Γ` and `G` (`nx·N·(nx + 2·nu·N)` values) and
    /// the Hessian's upper triangle, and builds the constraint matrix (`m × n`), `Q̄`
    /// (`(nx·N)²`) and the Hessian (`n²`) dense on the way. Cost `O(N³·nu·(nx + nu)²)` to
    /// condense (the products `ΓᵀQ̄`, `GΓ`, `DᵀS̄D`), plus one DARE for `dare`.
    pub fn new(model: &dyn ModelBase, spec: &MpcSpec) -> Result<Self, ConfigError> {
        Self::on_grid(model, spec, PredictionGrid::uniform())
    }

    /// Builds the QP on `grid` ([`crate::grid`]): stage 0 of `model` resampled to the first
    /// interval, the stage weights and `S` scaled to it. `model` is the `dt` model. Refused
    /// as [`new`](Self::new) is, and (naming `A_data`) when stage 0 cannot be resampled
    /// ([`resample_stage`](crate::grid::resample_stage)). Allocates; cost as `new`.
    pub fn on_grid(
        model: &dyn ModelBase,
        spec: &MpcSpec,
        grid: PredictionGrid,
    ) -> Result<Self, ConfigError> {
        Self::build(model, spec, grid, false)
    }

    /// [`on_grid`](Self::on_grid) for a model that will change every cycle
    /// ([`update_model`](Self::update_model)): the constraint matrix keeps every entry a
    /// stage-varying model can fill, and the storage of the re-condensing is allocated here.
    /// Until the first update the QP is that of `model` with stage 0 **not** resampled to
    /// the first interval (the first update brings stage 0 over it; on the uniform grid the
    /// QP is exactly `on_grid`'s). Refused as [`new`](Self::new) is, and (naming
    /// `formulation`) when `spec` has general terms: this form takes them with a fixed model
    /// only.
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
        if time_varying && !spec.general.is_empty() {
            return Err(ConfigError::new(
                "formulation",
                "the condensed formulation takes general terms (outputs, general rows, a \
                 terminal set, a full rate weight) with a fixed prediction model only; use \
                 `formulation: sparse` or the riccati solver with a time-varying one",
            ));
        }
        let staged = GridModel::for_build(model, grid, time_varying)?;
        let ns = spec.n_soft();
        let dims = spec.dims(nx, nu);

        let (phi, gamma, w) = prediction_matrices(&staged, n);
        let general_terms = (!spec.general.is_empty())
            .then(|| Box::new(CondensedGeneral::new(spec, &grid, &gamma, dims)));
        let mut vars = BlockLayout::new();
        vars.push(nu, n);
        vars.push(ns, n);
        if dims.n_soft_terminal > 0 {
            vars.push(dims.n_soft_terminal, 1);
        }
        let state_rows = state_rows_per_step(spec, true);
        let rate_inputs = rate_inputs(spec);
        let mut rows = BlockLayout::new();
        rows.push(state_rows.len(), n);
        rows.push(rate_inputs.len(), n);
        if let Some(g) = &general_terms {
            rows.push(g.rows.stage.len(), n);
            rows.push(g.rows.terminal.len(), 1);
        }
        let nuu = nu * n;
        let (lb, ub) = variable_bounds(spec, vars.len(), nu, n);
        let write_general = |a: &mut DMatrix<f64>| {
            if let Some(g) = &general_terms {
                let b = rows.blocks();
                let starts = (b[2].start, b[3].start);
                let slack_starts = (nuu, nuu + ns * n);
                g.write_rows(spec, &gamma, dims, a, starts, slack_starts);
            }
        };
        let problem = QpProblem {
            p: hessian_pattern(vars.len(), nuu),
            q: linear_cost_template(spec, vars.len(), nuu),
            a: constraint_matrix(
                &gamma,
                &state_rows,
                &rate_inputs,
                &rows,
                dims,
                time_varying,
                write_general,
            ),
            l: vec![0.0; rows.len()],
            u: vec![0.0; rows.len()],
            lb,
            ub,
        };
        let mut qp = Self {
            dims,
            spec: spec.clone(),
            grid,
            phi,
            gamma,
            w,
            g: DMatrix::zeros(nuu, nx * n),
            terminal: DMatrix::zeros(nx, nx),
            state_rows,
            rate_inputs,
            problem,
            vars,
            rows,
            free: DVector::zeros(nx * n),
            dev: DVector::zeros(nx * n),
            q_u: DVector::zeros(nuu),
            constant: 0.0,
            ltv: None,
            general: general_terms,
        };
        if time_varying {
            qp.ltv = Some(Box::new(recondense::Scratch::new(&qp)));
        }
        let mut data = vec![0.0; qp.weight_data_len()];
        qp.prepare_weights(model, &spec.weights, &mut data)?;
        qp.apply_weights(&data);
        // Row bounds for a zero state so that the problem is valid before the first refresh.
        let zeros_x = vec![0.0; nx];
        let zeros_u = vec![0.0; nu];
        let r0 = vec![0.0; dims.reference_dim * n];
        qp.refresh(&zeros_x, &r0, &zeros_u, 1.0);
        Ok(qp)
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

    /// Variable blocks `[U, ε]`, then the terminal slacks' block when there are soft
    /// terminal rows.
    pub fn variable_layout(&self) -> &BlockLayout {
        &self.vars
    }

    /// Row blocks `[state rows, rate rows]`, then with general terms `[general rows,
    /// terminal rows]`.
    pub fn row_layout(&self) -> &BlockLayout {
        &self.rows
    }

    /// Constant term of the cost at the last refresh.
    pub fn constant(&self) -> f64 {
        self.constant
    }

    /// `Φ` (nx·N × nx).
    pub fn phi(&self) -> &DMatrix<f64> {
        &self.phi
    }

    /// `Γ` (nx·N × nu·N).
    pub fn gamma(&self) -> &DMatrix<f64> {
        &self.gamma
    }

    /// Length of the weight-dependent data: P values, then `G`, then `P_N`.
    pub fn weight_data_len(&self) -> usize {
        let (nx, nu, n) = (self.dims.nx, self.dims.nu, self.dims.horizon);
        self.problem.p.nnz() + nu * n * nx * n + nx * nx
    }

    /// Computes the weight-dependent data for `weights` into `out`
    /// ([`weight_data_len`](Self::weight_data_len) values), to run off the real-time thread.
    /// Refused for what [`Weights::validate`] refuses (naming `weights.q`, `weights.r` or
    /// `weights.s`) and a terminal weight that cannot be computed (naming `terminal`).
    /// Allocates `Q̄` (`(nx·N)²`), `G`, the `(nu·N)²` products and the dense Hessian; cost
    /// `O(N³·nu·(nx + nu)²)`, plus one DARE for `dare`. Panics if `out` has another length.
    pub fn prepare_weights(
        &self,
        model: &dyn ModelBase,
        weights: &Weights,
        out: &mut [f64],
    ) -> Result<(), ConfigError> {
        let (nx, nu, n) = (self.dims.nx, self.dims.nu, self.dims.horizon);
        weights.validate(nx, nu)?;
        let terminal = terminal_weight(model, n, self.spec.terminal, weights)?;
        let mut qbar = DMatrix::zeros(nx * n, nx * n);
        for k in 0..n {
            for i in 0..nx {
                for j in 0..nx {
                    qbar[(k * nx + i, k * nx + j)] = state_weight_entry(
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
        let g = self.gamma.transpose() * &qbar * 2.0;
        let d = difference_operator(nu, n);
        let grid = self.grid;
        let rbar = DMatrix::from_fn(nu * n, nu * n, |r, c| {
            if r == c {
                weights.r[r % nu] * grid.stage_scale(r / nu)
            } else {
                0.0
            }
        });
        // Row k of D is the move Δu_k.
        let sbar = DMatrix::from_fn(nu * n, nu * n, |r, c| {
            if r == c {
                weights.s[r % nu] * grid.move_weight_scale(r / nu)
            } else {
                0.0
            }
        });
        let mut h_uu = (&g * &self.gamma) + (rbar + d.transpose() * sbar * &d) * 2.0;
        if let Some(general) = &self.general {
            h_uu += &general.hessian;
        }
        let nz = nu * n + self.dims.slack_len();
        let mut h = DMatrix::zeros(nz, nz);
        h.view_mut((0, 0), (nu * n, nu * n))
            .copy_from(&((&h_uu + h_uu.transpose()) * 0.5));
        for (i, (_, l2)) in (nu * n..nz).zip(crate::general::slack_penalties_in_order(&self.spec)) {
            h[(i, i)] = 2.0 * l2;
        }
        let mut p = self.problem.p.clone();
        fill_values_from_dense(&mut p, &h);
        let nnz = p.nnz();
        out[..nnz].copy_from_slice(&p.nzval);
        out[nnz..nnz + g.len()].copy_from_slice(g.as_slice());
        out[nnz + g.len()..].copy_from_slice(terminal.as_slice());
        Ok(())
    }

    /// Installs data made by [`prepare_weights`](Self::prepare_weights). No allocation;
    /// `O(len(data))`. Panics unless `data` has [`weight_data_len`](Self::weight_data_len)
    /// values.
    pub fn apply_weights(&mut self, data: &[f64]) {
        let nnz = self.problem.p.nnz();
        let gl = self.g.len();
        self.problem.p.nzval.copy_from_slice(&data[..nnz]);
        self.g.as_mut_slice().copy_from_slice(&data[nnz..nnz + gl]);
        self.terminal
            .as_mut_slice()
            .copy_from_slice(&data[nnz + gl..]);
    }

    /// Sets the weights the constant term uses (the vectors keep their lengths: no allocation;
    /// `O(nx + nu)`). Panics if a length differs from the problem's.
    pub fn set_weight_vectors(&mut self, weights: &Weights) {
        copy_weights(&mut self.spec.weights, weights);
    }

    /// Refreshes the linear term, the constant and the row bounds for a new state, reference
    /// trajectory (`reference_dim·N`, step-major, already expanded), previous input and
    /// first-step rate scale
    /// ([`MpcInput::first_step_scale`](mpc_traits::mpc::MpcInput::first_step_scale)). The
    /// cached matrices are untouched. No allocation; cost `O(N·nx² + N²·nu·nx)` (`Φx₀`, then
    /// `G d`), with an output cost also `O(N²·nu·reference_dim)`. Panics if `x0`,
    /// `reference` or `u_prev` is shorter than that.
    pub fn refresh(
        &mut self,
        x0: &[f64],
        reference: &[f64],
        u_prev: &[f64],
        first_step_scale: f64,
    ) {
        let (nx, nu, n) = (self.dims.nx, self.dims.nu, self.dims.horizon);
        // free = Φ x0 + w
        self.free.copy_from(&self.w);
        for c in 0..nx {
            let xc = x0[c];
            if xc != 0.0 {
                for r in 0..nx * n {
                    self.free[r] += self.phi[(r, c)] * xc;
                }
            }
        }
        if self.spec.state_tracks_reference() {
            for r in 0..nx * n {
                self.dev[r] = self.free[r] - reference[r];
            }
        } else {
            // An output-space reference: the diagonal weights weigh x itself.
            self.dev.copy_from(&self.free);
        }
        // q_U = G d − 2 [S₀ u_prev; 0], S₀ the first move's weight.
        let s0 = self.grid.move_weight_scale(0);
        self.q_u.gemv(1.0, &self.g, &self.dev, 0.0);
        for j in 0..nu {
            self.q_u[j] -= 2.0 * (self.spec.weights.s[j] * s0) * u_prev[j];
        }
        self.problem.q[..nu * n].copy_from_slice(self.q_u.as_slice());
        // const = dᵀ Q̄ d + u₋₁ᵀ S u₋₁
        let mut c = 0.0;
        for k in 0..n {
            let scale = self.grid.stage_scale(k);
            for i in 0..nx {
                let di = self.dev[k * nx + i];
                c += self.spec.weights.q[i] * scale * di * di;
                if k + 1 == n {
                    for j in 0..nx {
                        c += di * self.terminal[(i, j)] * self.dev[k * nx + j];
                    }
                }
            }
        }
        for j in 0..nu {
            c += self.spec.weights.s[j] * s0 * u_prev[j] * u_prev[j];
        }
        if let Some(general) = &mut self.general {
            c += general.add_linear(&self.free, reference, u_prev, &mut self.q_u, self.dims);
            self.problem.q[..nu * n].copy_from_slice(self.q_u.as_slice());
            let b = self.rows.blocks();
            let starts = (b[2].start, b[3].start);
            let (l, u) = (&mut self.problem.l, &mut self.problem.u);
            general.write_bounds(&self.spec, &self.free, self.dims, starts, l, u);
        }
        self.constant = c;
        // Row bounds.
        let ns_rows = self.state_rows.len();
        for k in 0..n {
            for (r, row) in self.state_rows.iter().enumerate() {
                let (l, u) = state_row_bounds(&self.spec, *row, self.free[k * nx + row.state]);
                self.problem.l[k * ns_rows + r] = l;
                self.problem.u[k * ns_rows + r] = u;
            }
        }
        write_rate_bounds(
            &self.spec,
            &self.grid,
            &self.rate_inputs,
            u_prev,
            first_step_scale,
            self.rows.blocks()[1].start,
            &mut self.problem.l,
            &mut self.problem.u,
        );
    }

    /// Predicted states `X = Φ x₀ + Γ U + w` for the `U` part of `z` (uses the free response
    /// of the last refresh) into `out[..nx·N]`. No allocation; `O(N²·nx·nu)`. Panics if `z`
    /// is shorter than `nu·N` or `out` than `nx·N`.
    pub fn predict_states(&self, z: &[f64], out: &mut [f64]) {
        let (nx, nu, n) = (self.dims.nx, self.dims.nu, self.dims.horizon);
        out[..nx * n].copy_from_slice(self.free.as_slice());
        for c in 0..nu * n {
            let zc = z[c];
            if zc != 0.0 {
                for r in (c / nu) * nx..nx * n {
                    out[r] += self.gamma[(r, c)] * zc;
                }
            }
        }
    }

    /// Index range of `U` in `z`.
    pub fn input_range(&self) -> std::ops::Range<usize> {
        0..self.dims.nu * self.dims.horizon
    }

    /// Index range of `ε` in `z` (the per-step slacks, then the terminal ones).
    pub fn slack_range(&self) -> std::ops::Range<usize> {
        let s = self.dims.nu * self.dims.horizon;
        s..s + self.dims.slack_len()
    }
}
