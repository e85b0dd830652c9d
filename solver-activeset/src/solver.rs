//! The solver object (setup, updates, hot/cold start, accessors) and the dual
//! active-set iteration itself. The method is described in the crate docs.

use std::time::{Duration, Instant};

use thiserror::Error;

use crate::info::{SolveInfo, SolverStatus, StartKind};
use crate::ldl::Singular;
use crate::linalg::dot;
use crate::problem::{DenseQp, ProblemError};
use crate::settings::{Settings, SettingsError};
use crate::transform::Transform;
use crate::working_set::{ActiveState, Kind};
use crate::workspace::{Workspace, NOT_IN_W};

/// Errors of setup and of the `update_*` / `set_*` methods (bad input). The outcome
/// of a solve is never an error: it is a [`SolverStatus`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolverError {
    /// Invalid problem data.
    #[error("invalid problem data: {0}")]
    Problem(#[from] ProblemError),
    /// Invalid settings.
    #[error("invalid settings: {0}")]
    Settings(#[from] SettingsError),
    /// The Cholesky factorisation of `H` failed: `H` is not positive definite.
    #[error("`h` is not positive definite: Cholesky pivot {index} is {pivot}")]
    NotPositiveDefinite {
        /// Index of the failing pivot.
        index: usize,
        /// Its value.
        pivot: f64,
    },
    /// A working-set or dual slice has the wrong length.
    #[error("`{field}` has length {actual}, expected {expected}")]
    Length {
        /// Field name.
        field: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        actual: usize,
    },
    /// A warm-start value is NaN or infinite.
    #[error("`{field}[{index}]` is {value}, expected a finite number")]
    NotFinite {
        /// Field name.
        field: &'static str,
        /// Index.
        index: usize,
        /// Value.
        value: f64,
    },
}

/// Dense dual active-set QP solver. See the crate docs for the method.
///
/// [`Solver::new`] allocates every buffer and factors `H`; after it nothing allocates: the
/// refactorisations ([`Solver::update_hessian`], [`Solver::update_constraint_matrix`],
/// [`Solver::update_matrices`]) work in place, as do [`Solver::solve`] and the other updates.
#[derive(Debug, Clone)]
pub struct Solver {
    problem: DenseQp,
    settings: Settings,
    transform: Transform,
    ws: Workspace,
    /// Working-set flags in the joint numbering (bounds `0..n`, rows `n..n+m`).
    states: Vec<ActiveState>,
    y_bound: Vec<f64>,
    y_row: Vec<f64>,
    /// Initial multipliers for the next hot start (joint numbering), if given.
    warm_duals: Vec<f64>,
    use_warm_duals: bool,
    next_start: StartKind,
    info: SolveInfo,
}

fn check_len(field: &'static str, actual: usize, expected: usize) -> Result<(), SolverError> {
    if actual != expected {
        return Err(SolverError::Length {
            field,
            expected,
            actual,
        });
    }
    Ok(())
}

impl Solver {
    /// Validates the settings, factors `H` and sizes every buffer. The first solve is cold.
    /// Refused with [`SolverError::Settings`] (naming the field) and
    /// [`SolverError::NotPositiveDefinite`]. Allocates about
    /// [`required_f64s`](Self::required_f64s) values; cost `n³/3 + nnz(A)·n/2`, and
    /// `(n + m)²/2` row products with the Gram cache.
    pub fn new(problem: DenseQp, settings: Settings) -> Result<Self, SolverError> {
        settings.validate()?;
        let start = Instant::now();
        let (n, m) = (problem.num_variables(), problem.num_rows());
        let mut transform = Transform::new(n, m, settings.gram_cache_bytes);
        transform
            .refactor(problem.hessian(), problem.constraint_matrix())
            .map_err(|e| SolverError::NotPositiveDefinite {
                index: e.index,
                pivot: e.pivot,
            })?;
        Ok(Self {
            problem,
            settings,
            transform,
            ws: Workspace::new(n, m),
            states: vec![ActiveState::Inactive; n + m],
            y_bound: vec![0.0; n],
            y_row: vec![0.0; m],
            warm_duals: vec![0.0; n + m],
            use_warm_duals: false,
            next_start: StartKind::Cold,
            info: SolveInfo::unsolved(start.elapsed()),
        })
    }

    /// An estimate, in 8-byte words, of what [`Solver::new`] allocates for `n` variables and
    /// `m` rows, the problem copy excluded: the factors and transformed rows
    /// (`3n² + (n + m)·n + m·n`, the working-set factor included), the `O(n + m)` vectors
    /// and, when `settings` allow it, the Gram cache (`(n + m)²`). `O(1)`, no allocation.
    pub fn required_f64s(n: usize, m: usize, settings: &Settings) -> usize {
        let k = n + m;
        let gram = if k * k * std::mem::size_of::<f64>() <= settings.gram_cache_bytes {
            k * k
        } else {
            0
        };
        Workspace::required_f64s(n, m) + k * n + 2 * n * n + m * n + 2 * k + n + m + gram
    }

    /// The problem data.
    pub fn problem(&self) -> &DenseQp {
        &self.problem
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Replaces the settings (validated first: refused with [`SolverError::Settings`] naming
    /// the field, nothing changed). [`Settings::gram_cache_bytes`] only takes effect in
    /// [`new`](Self::new). `O(1)`, no allocation.
    pub fn update_settings(&mut self, settings: Settings) -> Result<(), SolverError> {
        settings.validate()?;
        self.settings = settings;
        Ok(())
    }

    /// Replaces `f`. No allocation, `O(n)`; the working set is kept for a hot start. Refused
    /// ([`SolverError::Problem`] naming `f`: wrong length, a value not finite), nothing
    /// changed.
    pub fn update_linear_term(&mut self, f: &[f64]) -> Result<(), SolverError> {
        self.problem.update_linear_term(f)?;
        Ok(())
    }

    /// Replaces the row bounds `l`, `u`. No allocation, `O(m)`. Refused
    /// ([`SolverError::Problem`] naming `l` or `u` and the index: wrong length, NaN, an
    /// infinity on the wrong side, crossed bounds), nothing changed.
    pub fn update_row_bounds(&mut self, l: &[f64], u: &[f64]) -> Result<(), SolverError> {
        self.problem.update_row_bounds(l, u)?;
        Ok(())
    }

    /// Replaces the variable bounds `lb`, `ub`. No allocation, `O(n)`. Refused as
    /// [`update_row_bounds`](Self::update_row_bounds) is, naming `lb` or `ub`.
    pub fn update_var_bounds(&mut self, lb: &[f64], ub: &[f64]) -> Result<(), SolverError> {
        self.problem.update_var_bounds(lb, ub)?;
        Ok(())
    }

    /// Replaces `H` and refactors (`O(n³ + nnz(A)·n)`, and `(n + m)²/2` row products with
    /// the Gram cache; no allocation). Refused with [`SolverError::Problem`] (naming `h`:
    /// length, a value not finite, not symmetric), nothing changed, and with
    /// [`SolverError::NotPositiveDefinite`], the previous `H` staying in force.
    pub fn update_hessian(&mut self, h: &[f64]) -> Result<(), SolverError> {
        let start = Instant::now();
        crate::problem::validate_hessian(self.problem.num_variables(), h)?;
        self.refactor_with(Some(h))?;
        self.info.setup_time = start.elapsed();
        Ok(())
    }

    /// Refactors with the new `h` (or the `H` in force) and the `A` in force; on failure
    /// refactors the previous `H` again and keeps it. No allocation.
    fn refactor_with(&mut self, h: Option<&[f64]>) -> Result<(), SolverError> {
        self.ws.factor_valid = false;
        let a = self.problem.constraint_matrix();
        let result = match h {
            Some(h) => self.transform.refactor(h, a),
            None => self.transform.refactor(self.problem.hessian(), a),
        };
        if let Err(e) = result {
            self.transform
                .refactor(self.problem.hessian(), self.problem.constraint_matrix())
                .expect("the previous Hessian factored before");
            return Err(SolverError::NotPositiveDefinite {
                index: e.index,
                pivot: e.pivot,
            });
        }
        if let Some(h) = h {
            self.problem.update_hessian(h)?;
        }
        Ok(())
    }

    /// Replaces `A` (row-major) and recomputes the transformed rows, refactoring `H` with
    /// them (`O(n³ + nnz(A)·n)`, and `(n + m)²/2` row products with the Gram cache; no
    /// allocation: the segment lists are sized for the densest `A` at
    /// [`new`](Self::new)). Refused ([`SolverError::Problem`] naming `a`: length, a value
    /// not finite), nothing changed.
    pub fn update_constraint_matrix(&mut self, a: &[f64]) -> Result<(), SolverError> {
        let start = Instant::now();
        self.problem.update_constraint_matrix(a)?;
        // H is unchanged and factored before: this cannot fail.
        self.refactor_with(None)?;
        self.info.setup_time = start.elapsed();
        Ok(())
    }

    /// Replaces `H` and/or `A` (row-major) with one refactorisation, as a prediction model
    /// that changes every cycle needs (`O(n³ + nnz(A)·n)`, no allocation). The Gram cache
    /// is switched off for good on the first call: with matrices that change every cycle,
    /// its `(n + m)²/2` products per refactor cost more than they save in the iterations.
    /// Refused with [`SolverError::Problem`] (naming `h` or `a`), nothing changed; on
    /// [`SolverError::NotPositiveDefinite`] the previous `H` stays in force, with the new
    /// `A`.
    pub fn update_matrices(
        &mut self,
        h: Option<&[f64]>,
        a: Option<&[f64]>,
    ) -> Result<(), SolverError> {
        if let Some(h) = h {
            crate::problem::validate_hessian(self.problem.num_variables(), h)?;
        }
        if let Some(a) = a {
            self.problem.update_constraint_matrix(a)?;
        }
        self.update_matrices_prechecked(h, None)
    }

    /// [`update_matrices`](Self::update_matrices) for data checked by the caller: `h`
    /// symmetric, finite and `n × n`, `a` finite and `m × n` (the `QpSolver` adapter scatters
    /// checked CSC values, symmetric by construction), without repeating those
    /// `O(n² + m·n)` passes every cycle.
    pub(crate) fn update_matrices_prechecked(
        &mut self,
        h: Option<&[f64]>,
        a: Option<&[f64]>,
    ) -> Result<(), SolverError> {
        let start = Instant::now();
        if let Some(a) = a {
            self.problem.set_constraint_matrix_unchecked(a);
        }
        self.transform.disable_gram_cache();
        self.refactor_with(h)?;
        self.info.setup_time = start.elapsed();
        Ok(())
    }

    /// The next solve starts from the equalities only. `O(1)`.
    pub fn cold_start(&mut self) {
        self.next_start = StartKind::Cold;
        self.use_warm_duals = false;
    }

    /// The next solve starts hot from these flags (bounds and rows separately).
    ///
    /// A flag naming an infinite side is ignored (that side can never be active);
    /// equalities are always in the working set. Refused ([`SolverError::Length`] naming
    /// `bounds` or `rows`), nothing changed. No allocation, `O(n + m)`.
    pub fn set_working_set(
        &mut self,
        bounds: &[ActiveState],
        rows: &[ActiveState],
    ) -> Result<(), SolverError> {
        let n = self.problem.num_variables();
        check_len("bounds", bounds.len(), n)?;
        check_len("rows", rows.len(), self.problem.num_rows())?;
        self.states[..n].copy_from_slice(bounds);
        self.states[n..].copy_from_slice(rows);
        self.next_start = StartKind::Hot;
        self.use_warm_duals = false;
        Ok(())
    }

    /// The next solve starts hot from the working set implied by the signs of the
    /// given multipliers (OSQP convention: `y > threshold` ⇒ upper bound active,
    /// `y < −threshold` ⇒ lower bound active), and the iteration starts from these
    /// multiplier values instead of zero.
    ///
    /// Any sign-consistent multiplier vector is dual feasible, so a good guess (the
    /// previous solution shifted along the horizon) lets the first dual steps make
    /// real progress rather than dropping wrong constraints one at a time at `λ = 0`.
    ///
    /// Refused ([`SolverError::Length`], [`SolverError::NotFinite`], naming `bound_duals` or
    /// `row_duals`), nothing changed. No allocation, `O(n + m)`.
    pub fn set_working_set_from_duals(
        &mut self,
        bound_duals: &[f64],
        row_duals: &[f64],
        threshold: f64,
    ) -> Result<(), SolverError> {
        let n = self.problem.num_variables();
        check_len("bound_duals", bound_duals.len(), n)?;
        check_len("row_duals", row_duals.len(), self.problem.num_rows())?;
        for (field, v) in [("bound_duals", bound_duals), ("row_duals", row_duals)] {
            if let Some(index) = v.iter().position(|x| !x.is_finite()) {
                return Err(SolverError::NotFinite {
                    field,
                    index,
                    value: v[index],
                });
            }
        }
        for (s, &y) in self
            .states
            .iter_mut()
            .zip(bound_duals.iter().chain(row_duals))
        {
            *s = ActiveState::from_dual(y, threshold);
        }
        self.warm_duals[..n].copy_from_slice(bound_duals);
        self.warm_duals[n..].copy_from_slice(row_duals);
        self.use_warm_duals = true;
        self.next_start = StartKind::Hot;
        Ok(())
    }

    /// Validated elsewhere (the adapter): replaces `f` and/or the bounds.
    pub(crate) fn set_data_unchecked(
        &mut self,
        f: Option<&[f64]>,
        bounds: Option<crate::problem::BoundSlices<'_>>,
    ) {
        self.problem.set_unchecked(f, bounds);
    }

    /// Validated elsewhere (the adapter): [`Self::set_working_set_from_duals`] without
    /// the length and finiteness checks.
    pub(crate) fn set_duals_unchecked(
        &mut self,
        bound_duals: &[f64],
        row_duals: &[f64],
        threshold: f64,
    ) {
        let n = bound_duals.len();
        for (s, &y) in self
            .states
            .iter_mut()
            .zip(bound_duals.iter().chain(row_duals))
        {
            *s = ActiveState::from_dual(y, threshold);
        }
        self.warm_duals[..n].copy_from_slice(bound_duals);
        self.warm_duals[n..].copy_from_slice(row_duals);
        self.use_warm_duals = true;
        self.next_start = StartKind::Hot;
    }

    /// Primal solution `z` of the last solve (the best iterate if it stopped early).
    pub fn solution(&self) -> &[f64] {
        &self.ws.v[..self.problem.num_variables()]
    }

    /// `A z` at the last solution.
    pub fn row_values(&self) -> &[f64] {
        &self.ws.v[self.problem.num_variables()..]
    }

    /// Multipliers of the general rows (`y > 0` ⇒ upper active, `y < 0` ⇒ lower active).
    pub fn row_duals(&self) -> &[f64] {
        &self.y_row
    }

    /// Multipliers of the simple bounds (same sign convention).
    pub fn bound_duals(&self) -> &[f64] {
        &self.y_bound
    }

    /// Final working-set flags of the simple bounds.
    pub fn bound_working_set(&self) -> &[ActiveState] {
        &self.states[..self.problem.num_variables()]
    }

    /// Final working-set flags of the general rows.
    pub fn row_working_set(&self) -> &[ActiveState] {
        &self.states[self.problem.num_variables()..]
    }

    /// Report of the last solve.
    pub fn info(&self) -> &SolveInfo {
        &self.info
    }

    /// Solves the QP in place and returns the report (also kept: [`info`](Self::info)); the
    /// outcome is its [`SolverStatus`], never an error. Never allocates. Cost: `n² + nnz(A)`
    /// to refresh, then per iteration as in the crate docs (*Cost*), `n²` more with
    /// [`Settings::compute_dual_residual`]. After a status other than `Solved` the next
    /// solve starts cold if [`Settings::cold_start_after_failure`] is set (the default);
    /// otherwise it starts hot from this working set.
    pub fn solve(&mut self) -> SolveInfo {
        let start = Instant::now();
        let kind = self.next_start;
        let p = &self.problem;
        let tr = &self.transform;
        let ws = &mut self.ws;
        refresh_unconstrained(p, tr, ws);
        match kind {
            StartKind::Cold => start_cold(p, tr, ws, self.settings.singular_tol),
            StartKind::Hot => {
                let duals = self.use_warm_duals.then_some(&self.warm_duals[..]);
                start_hot(
                    p,
                    tr,
                    ws,
                    &mut self.states,
                    duals,
                    self.settings.singular_tol,
                )
            }
        }
        self.use_warm_duals = false;
        let outcome = iterate(p, tr, ws, &self.settings, start);
        let info = finish(
            p,
            tr,
            ws,
            &self.settings,
            &mut self.states,
            &mut self.y_bound,
            &mut self.y_row,
            outcome,
        );
        self.info = SolveInfo {
            start: kind,
            solve_time: start.elapsed(),
            setup_time: self.info.setup_time,
            ..info
        };
        self.next_start = if self.info.status.is_solved() || !self.settings.cold_start_after_failure
        {
            StartKind::Hot
        } else {
            StartKind::Cold
        };
        self.info
    }
}

/// `b̃_c` for side `kind`: the bound minus the constraint's value at the
/// unconstrained minimiser, so that `m_cᵀ u = b̃_c` ⇔ `a_cᵀ z = bound`.
#[inline]
fn shifted_rhs(p: &DenseQp, ws: &Workspace, c: usize, kind: Kind) -> f64 {
    let (lo, hi) = p.bounds_of(c);
    let bound = if kind == Kind::Lower { lo } else { hi };
    bound - ws.v_unc[c]
}

/// Which side of `c` a hot start should hold, if any.
fn desired_kind(p: &DenseQp, c: usize, state: ActiveState) -> Option<Kind> {
    let (lo, hi) = p.bounds_of(c);
    if lo == hi {
        return Some(Kind::Equality);
    }
    match state {
        ActiveState::Upper if hi.is_finite() => Some(Kind::Upper),
        ActiveState::Lower if lo.is_finite() => Some(Kind::Lower),
        _ => None,
    }
}

/// `z_unc = −H⁻¹ f = −R⁻¹ R⁻ᵀ f` and `A z_unc`: the per-solve refresh, `n² + nnz(A)`.
fn refresh_unconstrained(p: &DenseQp, tr: &Transform, ws: &mut Workspace) {
    let n = p.num_variables();
    tr.apply_rinv_transpose(p.linear_term(), &mut ws.t);
    let (z_unc, az_unc) = ws.v_unc.split_at_mut(n);
    tr.apply_rinv(&ws.t, z_unc);
    for v in z_unc.iter_mut() {
        *v = -*v;
    }
    tr.apply_a(z_unc, az_unc);
}

/// Working set = the equalities (dependent ones are skipped: they are either
/// implied, or the iteration finds them violated and reports infeasibility).
fn start_cold(p: &DenseQp, tr: &Transform, ws: &mut Workspace, tol: f64) {
    ws.clear();
    for c in 0..p.num_variables() + p.num_rows() {
        let (lo, hi) = p.bounds_of(c);
        if lo == hi {
            let rhs = shifted_rhs(p, ws, c, Kind::Equality);
            let _ = ws.try_add(tr, c, Kind::Equality, rhs, tol);
        }
    }
}

/// Working set = the flagged constraints (plus equalities). Reuses the current
/// factorisation when it is valid and most of it survives: removals and additions
/// are low-rank updates, cheaper than refactoring.
fn start_hot(
    p: &DenseQp,
    tr: &Transform,
    ws: &mut Workspace,
    states: &mut [ActiveState],
    duals: Option<&[f64]>,
    tol: f64,
) {
    if ws.factor_valid {
        let w = ws.len();
        let dropped = (0..w)
            .filter(|&i| desired_kind(p, ws.con[i], states[ws.con[i]]).is_none())
            .count();
        if 2 * dropped > w {
            ws.clear();
        } else {
            for i in (0..w).rev() {
                match desired_kind(p, ws.con[i], states[ws.con[i]]) {
                    None => ws.remove(i),
                    Some(k) => ws.kind[i] = k,
                }
            }
        }
    } else {
        ws.clear();
    }
    // Equalities first so a dependent inequality, not an equality, is the one skipped.
    for c in 0..states.len() {
        let (lo, hi) = p.bounds_of(c);
        if lo == hi && ws.pos_of[c] == NOT_IN_W {
            let rhs = shifted_rhs(p, ws, c, Kind::Equality);
            let _ = ws.try_add(tr, c, Kind::Equality, rhs, tol);
        }
    }
    for c in 0..states.len() {
        if states[c] == ActiveState::Inactive || ws.pos_of[c] != NOT_IN_W {
            continue;
        }
        if let Some(kind) = desired_kind(p, c, states[c]) {
            let rhs = shifted_rhs(p, ws, c, kind);
            if ws.try_add(tr, c, kind, rhs, tol).is_err() {
                states[c] = ActiveState::Inactive;
            }
        }
    }
    // f and the bounds changed since the factorisation was built: refresh b̃_W.
    // Initial multipliers: zero, or the given ones with their sign made consistent
    // with the side held (either choice is dual feasible).
    for i in 0..ws.len() {
        let b = shifted_rhs(p, ws, ws.con[i], ws.kind[i]);
        ws.ldl.rhs_mut()[i] = -b;
        let y = duals.map_or(0.0, |d| d[ws.con[i]]);
        ws.lam[i] = match ws.kind[i] {
            Kind::Upper => y.max(0.0),
            Kind::Lower => y.min(0.0),
            Kind::Equality => y,
        };
    }
    ws.ldl.refresh_forward(0);
}

/// Result of the iteration, before the report is assembled.
#[derive(Debug, Clone, Copy)]
struct Outcome {
    status: SolverStatus,
    iterations: usize,
    additions: usize,
    removals: usize,
    /// Whether `ws.v` already corresponds to `ws.lam`.
    primal_current: bool,
}

/// The primal iterate `z = z_unc − R⁻¹ M_Wᵀ λ = −H⁻¹(f + A_Wᵀ λ)` and `A z`, as the
/// joint value vector `v = [z; A z]`.
///
/// With the Gram cache, `v = v_unc − Σ_W λ_i G[:, c_i]` (`G = T Tᵀ` over all
/// constraints, each column a segmented axpy; columns of bounds on decoupled slacks
/// have a handful of entries). Without it, `t = M_Wᵀλ`, `z = z_unc − R⁻¹ t`, `A z`.
fn compute_primal(tr: &Transform, ws: &mut Workspace) {
    let n = tr.n();
    if tr.has_gram_cache() {
        ws.v.copy_from_slice(&ws.v_unc);
        for i in 0..ws.len() {
            if ws.lam[i] != 0.0 {
                tr.sub_gram_column(ws.lam[i], ws.con[i], &mut ws.v);
            }
        }
        return;
    }
    ws.t.fill(0.0);
    for i in 0..ws.len() {
        if ws.lam[i] != 0.0 {
            tr.add_row(ws.lam[i], ws.con[i], &mut ws.t);
        }
    }
    let (z, az) = ws.v.split_at_mut(n);
    tr.apply_rinv(&ws.t, z);
    for (zi, zu) in z.iter_mut().zip(&ws.v_unc[..n]) {
        *zi = zu - *zi;
    }
    tr.apply_a(z, az);
}

/// The constraint outside the working set with the largest violation measured as a
/// distance in `u`-space (violation / ‖m_c‖), among those violated by more than
/// `primal_tol`; ties go to the lowest index. Returns `(c, side, σ, violation)` where
/// `σ = +1` if the upper side is violated. Constraints set aside as redundant are skipped.
fn most_violated(
    p: &DenseQp,
    tr: &Transform,
    ws: &Workspace,
    tol: f64,
) -> Option<(usize, Kind, f64, f64)> {
    let n = p.num_variables();
    let mut best: Option<(usize, Kind, f64, f64)> = None;
    let mut best_score = 0.0;
    let mut scan = |c: usize, v: f64, lo: f64, hi: f64| {
        if ws.pos_of[c] != NOT_IN_W || ws.redundant[c] {
            return;
        }
        let (viol, sigma) = if v > hi {
            (v - hi, 1.0)
        } else if v < lo {
            (lo - v, -1.0)
        } else {
            return;
        };
        if viol > tol {
            let score = viol * tr.inv_norm(c);
            if score > best_score {
                best_score = score;
                let kind = if lo == hi {
                    Kind::Equality
                } else if sigma > 0.0 {
                    Kind::Upper
                } else {
                    Kind::Lower
                };
                best = Some((c, kind, sigma, viol));
            }
        }
    };
    let (lb, ub) = (p.var_lower(), p.var_upper());
    for k in 0..n {
        scan(k, ws.v[k], lb[k], ub[k]);
    }
    let (l, u) = (p.row_lower(), p.row_upper());
    for i in 0..p.num_rows() {
        scan(n + i, ws.v[n + i], l[i], u[i]);
    }
    best
}

/// The dual active-set loop (see the crate docs). On entry the working set is
/// factored and `λ = 0`, which is dual feasible for any working set.
///
/// Longer than a screen on purpose: one iteration (pick the most violated constraint, step
/// direction, partial/full step, drop or add, refactor) reads top to bottom as the algorithm
/// in the crate docs, and its state (step lengths, the blocking index, the last addition that
/// guards against cycling) is shared across those phases; split into functions it would be
/// passed around as a bundle of `&mut`s without making any phase testable on its own.
fn iterate(
    p: &DenseQp,
    tr: &Transform,
    ws: &mut Workspace,
    settings: &Settings,
    start: Instant,
) -> Outcome {
    let mut out = Outcome {
        status: SolverStatus::MaxIterations,
        iterations: 0,
        additions: 0,
        removals: 0,
        primal_current: false,
    };
    ws.clear_redundant();
    let mut last_added = usize::MAX;
    loop {
        if out.iterations >= settings.max_iter {
            out.status = SolverStatus::MaxIterations;
            return out;
        }
        if let Some(limit) = settings.time_limit {
            if start.elapsed() >= limit {
                out.status = SolverStatus::TimeLimit;
                return out;
            }
        }
        out.iterations += 1;
        out.primal_current = false;

        // Subproblem: M_W M_Wᵀ λ* = −b̃_W.
        let w = ws.len();
        ws.ldl.solve(&mut ws.lam_star[..w]);
        if !ws.lam_star[..w].iter().all(|v| v.is_finite()) {
            out.status = SolverStatus::NumericalError;
            return out;
        }

        // Dual step: walk from λ towards λ*; the first wrong-signed multiplier to
        // reach zero blocks and leaves the working set. Ties (typically several
        // multipliers already at zero after a hot start, α = 0) go to the most
        // wrong-signed λ*_i, the choice that most often leaves the others right-signed.
        let mut block = None;
        let mut alpha = f64::INFINITY;
        let mut worst = 0.0;
        for i in 0..w {
            let s = ws.kind[i].sign();
            if s == 0.0 {
                continue;
            }
            let target = s * ws.lam_star[i];
            if target < -settings.dual_tol {
                let current = (s * ws.lam[i]).max(0.0);
                let a = current / (current - target);
                if a < alpha || (a == alpha && target < worst) {
                    alpha = a;
                    worst = target;
                    block = Some(i);
                }
            }
        }
        if let Some(k) = block {
            if alpha == 0.0 && ws.con[k] == last_added && ws.lam[k] == 0.0 {
                // The constraint that just entered at λ = 0 leaves at once: in exact
                // arithmetic its multiplier must grow (GI's step-length argument), so
                // this is rounding, and the next iteration would repeat this one.
                out.status = SolverStatus::NumericalError;
                return out;
            }
            for i in 0..w {
                ws.lam[i] += alpha * (ws.lam_star[i] - ws.lam[i]);
            }
            ws.lam[k] = 0.0;
            ws.remove(k);
            // The span of the working set shrank: set-aside rows may be independent now.
            ws.clear_redundant();
            out.removals += 1;
            continue;
        }

        // Full step: λ = λ*, the primal iterate follows, and the most violated
        // constraint enters.
        ws.lam[..w].copy_from_slice(&ws.lam_star[..w]);
        compute_primal(tr, ws);
        out.primal_current = true;
        let Some((j, kind, sigma, viol)) = most_violated(p, tr, ws, settings.primal_tol) else {
            out.status = SolverStatus::Solved;
            return out;
        };
        let rhs = shifted_rhs(p, ws, j, kind);
        let mut lam_j = 0.0;
        loop {
            match ws.try_add(tr, j, kind, rhs, settings.singular_tol) {
                Ok(()) => {
                    let last = ws.len() - 1;
                    ws.lam[last] = lam_j;
                    last_added = j;
                    out.additions += 1;
                    break;
                }
                Err(Singular) => {
                    // m_j = M_Wᵀ c: along p = σ(−c, 1) the dual objective grows
                    // linearly without bound unless a multiplier hits zero.
                    let w = ws.len();
                    ws.ldl.singular_direction(&mut ws.scratch[..w]);
                    let cmax = ws.scratch[..w].iter().fold(0.0f64, |a, v| a.max(v.abs()));
                    let mut block = None;
                    let mut alpha = f64::INFINITY;
                    for i in 0..w {
                        let s = ws.kind[i].sign();
                        let pi = -sigma * ws.scratch[i];
                        if s == 0.0 || pi.abs() <= 1e-12 * cmax {
                            continue;
                        }
                        let rate = s * pi;
                        if rate < 0.0 {
                            let a = (s * ws.lam[i]).max(0.0) / -rate;
                            if a < alpha {
                                alpha = a;
                                block = Some(i);
                            }
                        }
                    }
                    let Some(k) = block else {
                        // No multiplier can make room: the dual is unbounded along p,
                        // unless the violation is rounding noise on a redundant row (a
                        // dependent equality that holds up to floating-point error).
                        let (lo, hi) = p.bounds_of(j);
                        let bound = if sigma > 0.0 { hi } else { lo };
                        if viol <= settings.infeasibility_tol * (1.0 + bound.abs()) {
                            ws.set_redundant(j);
                            break;
                        }
                        out.status = SolverStatus::PrimalInfeasible;
                        out.primal_current = false;
                        return out;
                    };
                    for i in 0..w {
                        ws.lam[i] += alpha * (-sigma * ws.scratch[i]);
                    }
                    lam_j += alpha * sigma;
                    ws.lam[k] = 0.0;
                    ws.remove(k);
                    ws.clear_redundant();
                    out.removals += 1;
                    out.primal_current = false;
                }
            }
        }
    }
}

/// Assembles duals, working-set flags, objective and residuals.
#[allow(clippy::too_many_arguments)]
fn finish(
    p: &DenseQp,
    tr: &Transform,
    ws: &mut Workspace,
    settings: &Settings,
    states: &mut [ActiveState],
    y_bound: &mut [f64],
    y_row: &mut [f64],
    outcome: Outcome,
) -> SolveInfo {
    let n = p.num_variables();
    if !outcome.primal_current {
        compute_primal(tr, ws);
    }
    let mut status = outcome.status;
    if !ws.v.iter().all(|v| v.is_finite()) {
        status = SolverStatus::NumericalError;
    }
    y_bound.fill(0.0);
    y_row.fill(0.0);
    states.fill(ActiveState::Inactive);
    // ½ zᵀHz = −½ zᵀ(f + A_Wᵀλ) because z = −H⁻¹(f + A_Wᵀλ) exactly.
    let mut objective = 0.5 * dot(p.linear_term(), &ws.v[..n]);
    for i in 0..ws.len() {
        let (c, lam) = (ws.con[i], ws.lam[i]);
        objective -= 0.5 * lam * ws.v[c];
        if c < n {
            y_bound[c] = lam;
        } else {
            y_row[c - n] = lam;
        }
        states[c] = match ws.kind[i] {
            Kind::Upper => ActiveState::Upper,
            Kind::Lower => ActiveState::Lower,
            Kind::Equality if lam >= 0.0 => ActiveState::Upper,
            Kind::Equality => ActiveState::Lower,
        };
    }
    let mut primal_residual: f64 = 0.0;
    let mut certified = true;
    for c in 0..n + p.num_rows() {
        let (lo, hi) = p.bounds_of(c);
        let v = ws.v[c];
        let excess = (lo - v).max(v - hi);
        primal_residual = primal_residual.max(excess);
        // A member holds its bound and a row set aside as redundant holds it to
        // `infeasibility_tol`, but only as accurately as the multipliers are known: on an
        // ill-conditioned infeasible problem they can grow through nearly dependent rows
        // until the iterate is cancellation noise (seen: 5e-3 over a bound, "solved").
        let bound = if excess == lo - v { lo } else { hi };
        certified &=
            excess <= settings.primal_tol + settings.infeasibility_tol * (1.0 + bound.abs());
    }
    if status == SolverStatus::Solved && !certified {
        status = SolverStatus::NumericalError;
    }
    let dual_residual = settings.compute_dual_residual.then(|| {
        // With H z at hand the objective is computed directly, free of the
        // cancellation in the formula above when multipliers are large.
        let f = p.linear_term();
        let z = &ws.v[..n];
        tr.apply_h(z, &mut ws.t);
        objective = 0.5 * dot(z, &ws.t) + dot(f, z);
        for r in 0..n {
            ws.t[r] += f[r] + y_bound[r];
        }
        // H z + f + Aᵀ y + y_b
        tr.add_a_transpose(y_row, &mut ws.t);
        ws.t.iter().fold(0.0f64, |a, v| a.max(v.abs()))
    });
    SolveInfo {
        status,
        start: StartKind::Cold,
        iterations: outcome.iterations,
        additions: outcome.additions,
        removals: outcome.removals,
        working_set_size: ws.len(),
        objective,
        primal_residual,
        dual_residual,
        solve_time: Duration::ZERO,
        setup_time: Duration::ZERO,
    }
}
