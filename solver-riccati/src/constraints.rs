//! The inequality constraints of the MPC problem, stage by stage: what each one reads from a
//! trajectory, its bounds this cycle, and how its multiplier enters the linear terms.
//!
//! Every stage `k = 0 … N−1` has the same list of rows ([`RowKind`]): input bounds on
//! `u_k`, rate rows on `u_k − u_{k−1}` (for `k = 0` the row is `u₀` and `u₋₁` moves into the
//! bounds), hard bounds on `x_{k+1}`, and the soft rows `x_{k+1}[i] ∓ ε_{k,s}` of the soft
//! indices. A constraint's id is `k · per_stage + local`.

use mpc_condense::grid::PredictionGrid;
use mpc_condense::rows::{rate_inputs, rate_row_bounds, state_rows_per_step, StateRowKind};
use mpc_traits::mpc::MpcSpec;

/// One row of a stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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
}

impl RowKind {
    /// The coefficient of the row's slack (`−1` on an upper soft row, `+1` on a lower one).
    pub(crate) fn slack(&self) -> Option<(usize, f64)> {
        match *self {
            RowKind::Soft { slack, upper, .. } => Some((slack, if upper { -1.0 } else { 1.0 })),
            _ => None,
        }
    }
}

/// The rows of every stage and their bounds.
#[derive(Debug, Clone)]
pub(crate) struct Constraints {
    pub(crate) nx: usize,
    pub(crate) nu: usize,
    pub(crate) ns: usize,
    pub(crate) horizon: usize,
    pub(crate) rows: Vec<RowKind>,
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
        let total = rows.len() * spec.horizon;
        let mut c = Self {
            nx,
            nu,
            ns: spec.n_soft(),
            horizon: spec.horizon,
            rows,
            lo: vec![0.0; total],
            hi: vec![0.0; total],
        };
        for k in 0..spec.horizon {
            for (local, row) in c.rows.clone().iter().enumerate() {
                let id = k * c.rows.len() + local;
                let (lo, hi) = match *row {
                    RowKind::Input(j) => (spec.input_lower[j], spec.input_upper[j]),
                    RowKind::Rate(_) => (0.0, 0.0), // per cycle
                    RowKind::Hard(i) => (spec.state_lower[i], spec.state_upper[i]),
                    RowKind::Soft { state, upper, .. } => {
                        if upper {
                            (f64::NEG_INFINITY, spec.state_upper[state])
                        } else {
                            (spec.state_lower[state], f64::INFINITY)
                        }
                    }
                };
                c.lo[id] = lo;
                c.hi[id] = hi;
            }
        }
        c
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
    pub(crate) fn split(&self, id: usize) -> (usize, RowKind) {
        let p = self.rows.len();
        (id / p, self.rows[id % p])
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
        }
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
        }
    }

    /// The slack index (`k · ns + s`) and coefficient of a soft constraint.
    pub(crate) fn slack_of(&self, id: usize) -> Option<(usize, f64)> {
        let (k, row) = self.split(id);
        row.slack().map(|(s, coef)| (k * self.ns + s, coef))
    }

    /// The last stage whose linear terms a multiplier on `id` touches.
    pub(crate) fn stage_of(&self, id: usize) -> usize {
        id / self.rows.len()
    }
}
