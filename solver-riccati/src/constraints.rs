//! The inequality constraints of the MPC problem, stage by stage: what each one reads from a
//! trajectory, its bounds this cycle, and how its multiplier enters the linear terms.
//!
//! Every stage `k = 0 … N−1` has the same list of rows ([`RowKind`]): input bounds on
//! `u_k`, rate rows on `u_k − u_{k−1}` (for `k = 0` the row is `u₀` and `u₋₁` moves into the
//! bounds), hard bounds on `x_{k+1}`, and the soft rows `x_{k+1}[i] ∓ ε_{k,s}` of the soft
//! indices, then the general rows `G_k x_{k+1} + H_k u_k` (a soft one as two rows, one per
//! side, sharing the slack: `mpc_condense::general::GeneralRowList`). A constraint's id is
//! `k · per_stage + local`; the terminal set's rows `G_N x_N` follow, after the `N` stages
//! (they belong to stage `N − 1`, whose state is `x_N`).
//!
//! Slacks are numbered as `MpcSolver::slacks` lays them out: `k · n_soft + s` for the step
//! ones, `N · n_soft + t` for the terminal ones.

use mpc_condense::general::{GeneralRowList, RowSide};
use mpc_condense::grid::PredictionGrid;
use mpc_condense::rows::{
    rate_inputs, rate_row_bounds, state_row_bounds, state_rows_per_step, StateRow, StateRowKind,
};
use mpc_traits::error::SolverError;
use mpc_traits::mpc::{MpcSpec, Weights};
use mpc_traits::terms::{GeneralRows, GeneralTerms, PerStage};
use nalgebra::DMatrix;
use std::borrow::Borrow;

/// One row of a stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum RowKind {
    /// `u_k[j]`.
    Input(usize),
    /// `u_k[j] − u_{k−1}[j]`.
    Rate(usize),
    /// `x_{k+1}[i]`, hard.
    Hard(usize),
    /// `x_{k+1}[i] − ε` (`upper`) or `x_{k+1}[i] + ε` with slack `s`.
    Soft {
        state: usize,
        slack: usize,
        upper: bool,
    },
    /// Row `row` of `G_k x_{k+1} + H_k u_k`, with its slack and the slack's coefficient
    /// (`+1` on a lower side, `−1` on an upper one) when soft.
    General {
        row: usize,
        soft: Option<(usize, f64)>,
    },
    /// Row `row` of the terminal set `G_N x_N` (stage `N − 1`), with its terminal slack.
    Terminal {
        row: usize,
        soft: Option<(usize, f64)>,
    },
}

impl RowKind {
    /// The row's slack (its index within its block: the step's or the terminal ones) and the
    /// slack's coefficient (`−1` on an upper soft row, `+1` on a lower one).
    pub(crate) fn slack(&self) -> Option<(usize, f64)> {
        match *self {
            RowKind::Soft { slack, upper, .. } => Some((slack, if upper { -1.0 } else { 1.0 })),
            RowKind::General { soft, .. } | RowKind::Terminal { soft, .. } => soft,
            _ => None,
        }
    }

    /// The state-bound row this is, in the formulations' terms (whose bounds
    /// `mpc_condense::rows::state_row_bounds` gives), or `None` for another kind.
    fn state_row(&self) -> Option<StateRow> {
        let (state, kind) = match *self {
            RowKind::Hard(i) => (i, StateRowKind::Hard),
            RowKind::Soft {
                state,
                slack,
                upper: true,
            } => (state, StateRowKind::SoftUpper(slack)),
            RowKind::Soft { state, slack, .. } => (state, StateRowKind::SoftLower(slack)),
            _ => return None,
        };
        Some(StateRow { state, kind })
    }
}

/// The slack and coefficient of a general row's side.
fn soft_of(side: RowSide) -> Option<(usize, f64)> {
    match side {
        RowSide::Hard => None,
        RowSide::SoftLower(e) => Some((e, 1.0)),
        RowSide::SoftUpper(e) => Some((e, -1.0)),
    }
}

/// The rows of every stage and their bounds, over the spec they were built from (`S`: the
/// solver's own copy, or a borrowed one for an estimate). The general rows' coefficients are
/// read from a row-major copy of `G_k`, `H_k` (contiguous per row), the terminal set's in
/// place from the spec's `G_N`.
#[derive(Debug, Clone)]
pub(crate) struct Constraints<S = MpcSpec> {
    spec: S,
    pub(crate) nx: usize,
    pub(crate) nu: usize,
    pub(crate) ns: usize,
    /// Terminal slacks (after the `N · ns` step ones).
    pub(crate) nst: usize,
    pub(crate) horizon: usize,
    pub(crate) rows: Vec<RowKind>,
    /// The terminal set's rows (ids from `N · per_stage`).
    pub(crate) terminal: Vec<RowKind>,
    /// The QP rows made from the general rows and the terminal set (their sides and slacks).
    list: GeneralRowList,
    /// Bounds per constraint id, refreshed each cycle.
    pub(crate) lo: Vec<f64>,
    pub(crate) hi: Vec<f64>,
    /// The general rows' values in force, row-major per stage: `G_k` (`N · nc · nx`) and
    /// `H_k` (`N · nc · nu`; empty without `H`). After [`Constraints::take_general`] these
    /// are the only copy: the spec's `G_k`, `H_k` keep the values of the build.
    g_rows: Vec<f64>,
    h_rows: Vec<f64>,
    /// Rows per stage of the general rows (0 without them).
    nc: usize,
}

/// `rows`' `G_k` and `H_k` of `horizon` stages, row-major per stage, into `g` and `h`
/// (resized only when their length differs: at build). `O(N·nc·(nx + nu))`.
fn rows_row_major(rows: &GeneralRows, horizon: usize, g: &mut Vec<f64>, h: &mut Vec<f64>) {
    fn into(m: &PerStage<DMatrix<f64>>, horizon: usize, out: &mut Vec<f64>) {
        let (nc, n) = m.at(0).shape();
        out.resize(horizon * nc * n, 0.0);
        for k in 0..horizon {
            let mk = m.at(k);
            for r in 0..nc {
                for (j, v) in out[(k * nc + r) * n..][..n].iter_mut().enumerate() {
                    *v = mk[(r, j)];
                }
            }
        }
    }
    into(&rows.g, horizon, g);
    match &rows.h {
        Some(hm) => into(hm, horizon, h),
        None => h.clear(),
    }
}

impl<S: Borrow<MpcSpec>> Constraints<S> {
    /// The rows of `spec`, with the bounds that do not change between cycles.
    pub(crate) fn new(spec_of: S, nx: usize, nu: usize) -> Self {
        let spec = spec_of.borrow();
        let mut rows: Vec<RowKind> = (0..nu)
            .filter(|&j| spec.input_lower[j].is_finite() || spec.input_upper[j].is_finite())
            .map(RowKind::Input)
            .collect();
        rows.extend(rate_inputs(spec).into_iter().map(RowKind::Rate));
        for r in state_rows_per_step(spec, true) {
            rows.push(match r.kind {
                StateRowKind::Hard => RowKind::Hard(r.state),
                StateRowKind::SoftLower(s) => RowKind::Soft {
                    state: r.state,
                    slack: s,
                    upper: false,
                },
                StateRowKind::SoftUpper(s) => RowKind::Soft {
                    state: r.state,
                    slack: s,
                    upper: true,
                },
            });
        }
        let list = GeneralRowList::new(spec);
        rows.extend(list.stage.iter().map(|r| RowKind::General {
            row: r.row,
            soft: soft_of(r.side),
        }));
        let terminal: Vec<RowKind> = list
            .terminal
            .iter()
            .map(|r| RowKind::Terminal {
                row: r.row,
                soft: soft_of(r.side),
            })
            .collect();
        let n = spec.horizon;
        let total = rows.len() * n + terminal.len();
        let (ns, nst) = (spec.n_soft(), spec.n_soft_terminal());
        let mut lo = vec![0.0; total];
        let mut hi = vec![0.0; total];
        for k in 0..n {
            for (local, row) in rows.iter().enumerate() {
                let id = k * rows.len() + local;
                (lo[id], hi[id]) = match *row {
                    RowKind::Input(j) => (spec.input_lower[j], spec.input_upper[j]),
                    RowKind::Rate(_) => (0.0, 0.0), // per cycle
                    RowKind::Hard(_) | RowKind::Soft { .. } => {
                        state_row_bounds(spec, row.state_row().expect("a state row"), 0.0)
                    }
                    // Written by `write_general_bounds` below.
                    RowKind::General { .. } => continue,
                    RowKind::Terminal { .. } => unreachable!("terminal rows are not per stage"),
                };
            }
        }
        let (mut g_rows, mut h_rows) = (Vec::new(), Vec::new());
        let nc = spec.general.rows.as_ref().map_or(0, |r| {
            rows_row_major(r, n, &mut g_rows, &mut h_rows);
            r.g.at(0).nrows()
        });
        let mut c = Self {
            spec: spec_of,
            nx,
            nu,
            ns,
            nst,
            horizon: n,
            rows,
            terminal,
            list,
            lo,
            hi,
            g_rows,
            h_rows,
            nc,
        };
        c.write_general_bounds();
        c
    }

    /// The spec the rows were built from, with the general terms' values in force.
    #[inline]
    pub(crate) fn spec(&self) -> &MpcSpec {
        self.spec.borrow()
    }

    /// The bounds of the general rows of every stage (the last rows of each stage) and of the
    /// terminal set.
    fn write_general_bounds(&mut self) {
        let (p, per) = (self.rows.len(), self.list.stage.len());
        let spec = self.spec.borrow();
        for k in 0..self.horizon {
            for r in 0..per {
                let id = k * p + (p - per) + r;
                (self.lo[id], self.hi[id]) = self.list.stage_bounds(spec, k, r, 0.0);
            }
        }
        let first = self.horizon * p;
        for r in 0..self.terminal.len() {
            (self.lo[first + r], self.hi[first + r]) = self.list.terminal_bounds(spec, r, 0.0);
        }
    }

    /// Rows per stage.
    pub(crate) fn per_stage(&self) -> usize {
        self.rows.len()
    }

    /// Number of constraints.
    pub(crate) fn len(&self) -> usize {
        self.lo.len()
    }

    /// Stage and row of constraint `id`.
    #[inline]
    pub(crate) fn split(&self, id: usize) -> (usize, RowKind) {
        let p = self.rows.len();
        let k = id / p;
        if k < self.horizon {
            (k, self.rows[id % p])
        } else {
            (self.horizon - 1, self.terminal[id - self.horizon * p])
        }
    }

    /// True for a row of the terminal set.
    pub(crate) fn is_terminal(&self, id: usize) -> bool {
        id >= self.horizon * self.rows.len()
    }

    /// The global slack index of a row's slack (`local` within its block).
    fn slack_index(&self, k: usize, row: RowKind, local: usize) -> usize {
        match row {
            RowKind::Terminal { .. } => self.horizon * self.ns + local,
            _ => k * self.ns + local,
        }
    }

    /// Row `r` of stage `k`'s `G_k` (`nx` values) and `H_k` (`nu`, empty without `H`).
    #[inline]
    fn general_row(&self, k: usize, r: usize) -> (&[f64], &[f64]) {
        let (nx, nu, i) = (self.nx, self.nu, k * self.nc + r);
        let h = if self.h_rows.is_empty() {
            &[][..]
        } else {
            &self.h_rows[i * nu..(i + 1) * nu]
        };
        (&self.g_rows[i * nx..(i + 1) * nx], h)
    }

    /// `G_N` (present whenever a row of kind [`RowKind::Terminal`] is).
    #[inline]
    fn terminal_g(&self) -> &DMatrix<f64> {
        let set = self.spec().general.terminal_set.as_ref();
        &set.expect("terminal rows without `general.terminal_set`").g
    }

    /// The rate-row bounds of this cycle (the only bounds that move: `u₋₁` and the first
    /// step's length). No allocation.
    pub(crate) fn refresh_rates(
        &mut self,
        grid: &PredictionGrid,
        u_prev: &[f64],
        first_step_scale: f64,
    ) {
        let p = self.rows.len();
        let spec = self.spec.borrow();
        for k in 0..self.horizon {
            for local in 0..p {
                if let RowKind::Rate(j) = self.rows[local] {
                    let (lo, hi) = rate_row_bounds(spec, grid, j, k, u_prev, first_step_scale);
                    self.lo[k * p + local] = lo;
                    self.hi[k * p + local] = hi;
                }
            }
        }
    }

    /// Input bounds shifted by `offset` (`u_lo + offset ≤ v ≤ u_hi + offset`, see
    /// `MpcSolver::set_input_offset`). No allocation.
    pub(crate) fn shift_inputs(&mut self, offset: &[f64]) {
        let p = self.rows.len();
        let spec = self.spec.borrow();
        for k in 0..self.horizon {
            for local in 0..p {
                if let RowKind::Input(j) = self.rows[local] {
                    self.lo[k * p + local] = spec.input_lower[j] + offset[j];
                    self.hi[k * p + local] = spec.input_upper[j] + offset[j];
                }
            }
        }
    }

    /// The row's value on a trajectory (`u`, `x = x₁ … x_N`, slacks `e`), without the
    /// bound shift: for `k = 0` a rate row reads `u₀` alone.
    pub(crate) fn value(&self, id: usize, u: &[f64], x: &[f64], e: &[f64]) -> f64 {
        let (k, row) = self.split(id);
        self.value_at(k, row, u, x, e)
    }

    /// [`Self::value`] of `row` at stage `k` (what `split` gives), for scans that walk the
    /// stages in order.
    #[inline]
    pub(crate) fn value_at(&self, k: usize, row: RowKind, u: &[f64], x: &[f64], e: &[f64]) -> f64 {
        let (nx, nu, ns) = (self.nx, self.nu, self.ns);
        match row {
            RowKind::Input(j) => u[k * nu + j],
            RowKind::Rate(j) => {
                if k == 0 {
                    u[j]
                } else {
                    u[k * nu + j] - u[(k - 1) * nu + j]
                }
            }
            RowKind::Hard(i) => x[k * nx + i],
            RowKind::Soft {
                state,
                slack,
                upper,
            } => {
                let eps = e[k * ns + slack];
                x[k * nx + state] + if upper { -eps } else { eps }
            }
            RowKind::General { .. } | RowKind::Terminal { .. } => {
                self.general_value(k, row, u, x, e)
            }
        }
    }

    /// The value of a general or terminal row (out of line: the box rows' scan stays small).
    #[inline(never)]
    fn general_value(&self, k: usize, row: RowKind, u: &[f64], x: &[f64], e: &[f64]) -> f64 {
        let (nx, nu) = (self.nx, self.nu);
        let (mut v, soft) = match row {
            RowKind::General { row: r, soft } => {
                let (g, h) = self.general_row(k, r);
                let mut v = dot(g, &x[k * nx..(k + 1) * nx]);
                if !h.is_empty() {
                    v += dot(h, &u[k * nu..(k + 1) * nu]);
                }
                (v, soft)
            }
            RowKind::Terminal { row: r, soft } => (
                dot_row(self.terminal_g(), r, &x[k * nx..(k + 1) * nx]),
                soft,
            ),
            _ => unreachable!("not a general row"),
        };
        if let Some((s, coef)) = soft {
            v += coef * e[self.slack_index(k, row, s)];
        }
        v
    }

    /// Calls `f(id, stage, row)` for every constraint, stage by stage, then the terminal set.
    #[inline]
    pub(crate) fn scan(&self, mut f: impl FnMut(usize, usize, RowKind)) {
        let p = self.rows.len();
        let mut id = 0;
        for k in 0..self.horizon {
            for &row in &self.rows {
                f(id, k, row);
                id += 1;
            }
        }
        for &row in &self.terminal {
            f(id, self.horizon - 1, row);
            id += 1;
        }
        debug_assert_eq!(id, self.horizon * p + self.terminal.len());
    }

    /// Adds `λ · a_id` to the linear terms: `q` on `x_k` (`(N + 1) · nx`, `x_{k+1}` of stage
    /// `k` at index `k + 1`), `r` on `u_k`, `el` on the slacks.
    pub(crate) fn inject(
        &self,
        id: usize,
        lambda: f64,
        q: &mut [f64],
        r: &mut [f64],
        el: &mut [f64],
    ) {
        let (k, row) = self.split(id);
        let (nx, nu, ns) = (self.nx, self.nu, self.ns);
        match row {
            RowKind::Input(j) => r[k * nu + j] += lambda,
            RowKind::Rate(j) => {
                r[k * nu + j] += lambda;
                if k > 0 {
                    r[(k - 1) * nu + j] -= lambda;
                }
            }
            RowKind::Hard(i) => q[(k + 1) * nx + i] += lambda,
            RowKind::Soft {
                state,
                slack,
                upper,
            } => {
                q[(k + 1) * nx + state] += lambda;
                el[k * ns + slack] += if upper { -lambda } else { lambda };
            }
            RowKind::General { row: i, soft } => {
                let (g, h) = self.general_row(k, i);
                axpy(&mut q[(k + 1) * nx..(k + 2) * nx], lambda, g);
                axpy(&mut r[k * nu..(k + 1) * nu], lambda, h);
                if let Some((s, coef)) = soft {
                    el[self.slack_index(k, row, s)] += coef * lambda;
                }
            }
            RowKind::Terminal { row: i, soft } => {
                axpy_row(
                    &mut q[(k + 1) * nx..(k + 2) * nx],
                    lambda,
                    self.terminal_g(),
                    i,
                );
                if let Some((s, coef)) = soft {
                    el[self.slack_index(k, row, s)] += coef * lambda;
                }
            }
        }
    }

    /// The slack index (`k · ns + s`, terminal: `N · ns + t`) and coefficient of a soft
    /// constraint.
    pub(crate) fn slack_of(&self, id: usize) -> Option<(usize, f64)> {
        let (k, row) = self.split(id);
        row.slack()
            .map(|(s, coef)| (self.slack_index(k, row, s), coef))
    }

    /// The last stage whose linear terms a multiplier on `id` touches.
    pub(crate) fn stage_of(&self, id: usize) -> usize {
        (id / self.rows.len()).min(self.horizon - 1)
    }
}

impl Constraints<MpcSpec> {
    /// Takes new values of the general terms for the cycles to come (the structure these rows
    /// were built with, checked: [`GeneralTerms::check_update`]): one copy of each value —
    /// the rows' `G_k`, `H_k` into the row-major copy the rows read, everything else into the
    /// spec — and the general rows' bounds rewritten. Refused with the check's error, nothing
    /// changed. No allocation unless refused; `O(N·nc·(nx + nu))`.
    pub(crate) fn take_general(&mut self, terms: &GeneralTerms) -> Result<(), SolverError> {
        self.spec.general.check_update(terms)?;
        self.spec
            .general
            .copy_values_except_row_matrices_from(terms);
        if let Some(rows) = &terms.rows {
            rows_row_major(rows, self.horizon, &mut self.g_rows, &mut self.h_rows);
        }
        self.write_general_bounds();
        Ok(())
    }

    /// The weights, to be retuned in place (the rows do not read them).
    pub(crate) fn weights_mut(&mut self) -> &mut Weights {
        &mut self.spec.weights
    }
}

/// `a · b` over the common length, summed in order (the order `dot_row` sums a column-major
/// row in).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `y += alpha · x` over the common length.
#[inline]
fn axpy(y: &mut [f64], alpha: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Row `r` of `m` (column-major: entry `r` of each column) dotted with `v`, summed in column
/// order.
#[inline]
fn dot_row(m: &DMatrix<f64>, r: usize, v: &[f64]) -> f64 {
    let columns = m.as_slice().chunks_exact(m.nrows());
    columns.zip(v).map(|(col, b)| col[r] * b).sum()
}

/// `y += alpha · (row r of m)`.
#[inline]
fn axpy_row(y: &mut [f64], alpha: f64, m: &DMatrix<f64>, r: usize) {
    for (yi, col) in y.iter_mut().zip(m.as_slice().chunks_exact(m.nrows())) {
        *yi += alpha * col[r];
    }
}
