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
use mpc_traits::mpc::MpcSpec;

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

/// The rows of every stage and their bounds.
#[derive(Debug, Clone)]
pub(crate) struct Constraints {
    pub(crate) nx: usize,
    pub(crate) nu: usize,
    pub(crate) ns: usize,
    /// Terminal slacks (after the `N · ns` step ones).
    pub(crate) nst: usize,
    pub(crate) horizon: usize,
    pub(crate) rows: Vec<RowKind>,
    /// The terminal set's rows (ids from `N · per_stage`).
    pub(crate) terminal: Vec<RowKind>,
    /// General rows per stage, and `G_k` (`N · nc · nx`), `H_k` (`N · nc · nu`, empty when
    /// absent), row-major.
    nc: usize,
    g: Vec<f64>,
    h: Vec<f64>,
    /// `G_N` (`nt · nx`), row-major.
    gt: Vec<f64>,
    /// The QP rows made from the general rows and the terminal set (their sides and slacks).
    list: GeneralRowList,
    /// Bounds per constraint id, refreshed each cycle.
    pub(crate) lo: Vec<f64>,
    pub(crate) hi: Vec<f64>,
}

impl Constraints {
    /// The rows of `spec`, with the bounds that do not change between cycles.
    pub(crate) fn new(spec: &MpcSpec, nx: usize, nu: usize) -> Self {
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
        let gen = &spec.general;
        let nc = gen.nc();
        let has_h = gen.rows.as_ref().is_some_and(|r| r.h.is_some());
        let total = rows.len() * n + terminal.len();
        let mut c = Self {
            nx,
            nu,
            ns: spec.n_soft(),
            nst: spec.n_soft_terminal(),
            horizon: n,
            rows,
            terminal,
            nc,
            g: vec![0.0; n * nc * nx],
            h: if has_h {
                vec![0.0; n * nc * nu]
            } else {
                Vec::new()
            },
            gt: vec![0.0; gen.nt() * nx],
            list,
            lo: vec![0.0; total],
            hi: vec![0.0; total],
        };
        c.copy_general(spec);
        for k in 0..spec.horizon {
            for (local, row) in c.rows.clone().iter().enumerate() {
                let id = k * c.rows.len() + local;
                let (lo, hi) = match *row {
                    RowKind::Input(j) => (spec.input_lower[j], spec.input_upper[j]),
                    RowKind::Rate(_) => (0.0, 0.0), // per cycle
                    RowKind::Hard(_) | RowKind::Soft { .. } => {
                        state_row_bounds(spec, row.state_row().expect("a state row"), 0.0)
                    }
                    // Written by `write_general_bounds` below.
                    RowKind::General { .. } => continue,
                    RowKind::Terminal { .. } => unreachable!("terminal rows are not per stage"),
                };
                c.lo[id] = lo;
                c.hi[id] = hi;
            }
        }
        c.write_general_bounds(spec);
        c
    }

    /// Takes the values of `spec`'s general rows and terminal set (the structure these rows
    /// were built with): their coefficients and bounds. No allocation.
    pub(crate) fn update_general(&mut self, spec: &MpcSpec) {
        self.copy_general(spec);
        self.write_general_bounds(spec);
    }

    /// `G_k`, `H_k`, `G_N` of `spec`, row-major, into the storage sized at build.
    fn copy_general(&mut self, spec: &MpcSpec) {
        let (nx, nu, nc) = (self.nx, self.nu, self.nc);
        if let Some(gr) = &spec.general.rows {
            for k in 0..self.horizon {
                let gk = gr.g.at(k);
                for r in 0..nc {
                    for i in 0..nx {
                        self.g[(k * nc + r) * nx + i] = gk[(r, i)];
                    }
                    if let Some(hs) = &gr.h {
                        let hk = hs.at(k);
                        for j in 0..nu {
                            self.h[(k * nc + r) * nu + j] = hk[(r, j)];
                        }
                    }
                }
            }
        }
        if let Some(t) = &spec.general.terminal_set {
            for r in 0..t.g.nrows() {
                for i in 0..nx {
                    self.gt[r * nx + i] = t.g[(r, i)];
                }
            }
        }
    }

    /// The bounds of the general rows of every stage (the last rows of each stage) and of the
    /// terminal set.
    fn write_general_bounds(&mut self, spec: &MpcSpec) {
        let (p, per) = (self.rows.len(), self.list.stage.len());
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

    /// `G_k` row `row`, `H_k` row `row` (empty without `H`).
    fn general_row(&self, k: usize, row: usize) -> (&[f64], &[f64]) {
        let (nx, nu, at) = (self.nx, self.nu, k * self.nc + row);
        let h = if self.h.is_empty() {
            &[][..]
        } else {
            &self.h[at * nu..(at + 1) * nu]
        };
        (&self.g[at * nx..(at + 1) * nx], h)
    }

    /// The rate-row bounds of this cycle (the only bounds that move: `u₋₁` and the first
    /// step's length). No allocation.
    pub(crate) fn refresh_rates(
        &mut self,
        spec: &MpcSpec,
        grid: &PredictionGrid,
        u_prev: &[f64],
        first_step_scale: f64,
    ) {
        let p = self.rows.len();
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
    pub(crate) fn shift_inputs(&mut self, spec: &MpcSpec, offset: &[f64]) {
        let p = self.rows.len();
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
                dot(&self.gt[r * nx..(r + 1) * nx], &x[k * nx..(k + 1) * nx]),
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
                let g = &self.gt[i * nx..(i + 1) * nx];
                axpy(&mut q[(k + 1) * nx..(k + 2) * nx], lambda, g);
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

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[inline]
fn axpy(y: &mut [f64], alpha: f64, x: &[f64]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}
