//! [`OsqpSolver`]: set up once, update values in place, warm start, solve.

use crate::settings::osqp_settings;
use crate::stacking::Stacking;
use crate::status::map_status;
use mpc_traits::pattern::BoundPattern;
use mpc_traits::qp::{check_bounds, QpBounds, QpProblem};
use mpc_traits::solver::{
    check_values, check_warm_start, DualWarmStart, QpSettings, QpSolver, SolveInfo, SolverStatus,
};
use mpc_traits::SolverError;
use osqp::{CscMatrix, Problem, Status};
use std::borrow::Cow;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

const BACKEND: &str = "osqp";

/// The OSQP backend: a [`QpSolver`] over OSQP 0.6's ADMM.
///
/// See the [crate docs](crate) for the stacking of bounds, the status mapping, the warm start,
/// what allocates and what each call costs.
pub struct OsqpSolver {
    prob: Problem,
    n: usize,
    m: usize,
    stacking: Stacking,
    pattern: BoundPattern,
    p_colptr: Vec<usize>,
    p_rowval: Vec<usize>,
    a_nnz: usize,
    /// Stacked bounds and duals, rewritten in place.
    l: Vec<f64>,
    u: Vec<f64>,
    y: Vec<f64>,
    zeros: Vec<f64>,
    /// Our own copies of the last iterate, so reading it never touches OSQP or allocates.
    primal: Vec<f64>,
    dual_bounds: Vec<f64>,
    dual_rows: Vec<f64>,
    polish: bool,
    pending_setup: Duration,
    last: SolveInfo,
}

/// A CSC view borrowing our arrays: building it allocates nothing.
fn csc_view<'a>(
    nrows: usize,
    ncols: usize,
    colptr: &'a [usize],
    rowval: &'a [usize],
    values: &'a [f64],
) -> CscMatrix<'a> {
    CscMatrix {
        nrows,
        ncols,
        indptr: Cow::Borrowed(colptr),
        indices: Cow::Borrowed(rowval),
        data: Cow::Borrowed(values),
    }
}

/// The `osqp` crate asserts on a non-zero return code of a matrix update (a zero pivot in the
/// refactorisation); turn that into an error instead of a panic.
fn guarded(what: &str, f: impl FnOnce()) -> Result<(), SolverError> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|_| SolverError::Setup {
        backend: BACKEND,
        message: format!("{what}: OSQP could not refactor the KKT matrix with the new values"),
    })
}

impl OsqpSolver {
    /// Validates `problem` and `settings` and sets OSQP up (allocates; call once).
    ///
    /// The sparsity of `P` and `A` and which bound sides are infinite are fixed from here on.
    ///
    /// Refused with what [`QpProblem::validate`] and [`QpSettings::validate`] refuse (naming
    /// the field), and with [`SolverError::Setup`] when OSQP's setup fails (for example a `P`
    /// that is not positive semidefinite). Allocates (setup time), as the crate docs' *Cost*
    /// says.
    pub fn setup(problem: &QpProblem, settings: &QpSettings) -> Result<Self, SolverError> {
        let start = Instant::now();
        problem.validate()?;
        let osqp = osqp_settings(settings)?;
        let (n, m) = (problem.n(), problem.m());
        let stacking = Stacking::new(problem);
        let ms = stacking.m_stacked;
        let (mut l, mut u) = (vec![0.0; ms], vec![0.0; ms]);
        stacking.fill_bounds(problem.bounds(), &mut l, &mut u);
        let p = &problem.p;
        let prob = Problem::new(
            csc_view(n, n, &p.colptr, &p.rowval, &p.nzval),
            &problem.q,
            csc_view(ms, n, &stacking.colptr, &stacking.rowval, &stacking.values),
            &l,
            &u,
            &osqp,
        )
        .map_err(|e| SolverError::Setup {
            backend: BACKEND,
            message: e.to_string(),
        })?;
        Ok(Self {
            prob,
            n,
            m,
            pattern: BoundPattern::of(problem.bounds()),
            p_colptr: p.colptr.clone(),
            p_rowval: p.rowval.clone(),
            a_nnz: problem.a.nnz(),
            stacking,
            l,
            u,
            y: vec![0.0; ms],
            zeros: vec![0.0; n],
            primal: vec![0.0; n],
            dual_bounds: vec![0.0; n],
            dual_rows: vec![0.0; m],
            polish: settings.polish,
            pending_setup: start.elapsed(),
            last: SolveInfo::default(),
        })
    }

    /// The outcome of the last solve ([`SolveInfo::default`] before the first one). `O(1)`.
    pub fn last_info(&self) -> &SolveInfo {
        &self.last
    }

    /// Number of rows OSQP works with: general rows and variable bounds with a finite side.
    /// `O(1)`.
    pub fn stacked_rows(&self) -> usize {
        self.stacking.m_stacked
    }

    /// Resets OSQP's iterate to zero (primal and dual).
    fn reset_iterate(&mut self) {
        self.y.fill(0.0);
        self.prob.warm_start(&self.zeros, &self.y);
    }
}

/// Registered as `osqp` (the `solver` parameter); `setup` is [`OsqpSolver::setup`].
impl mpc_traits::solver::QpBackend for OsqpSolver {
    const NAME: &'static str = BACKEND;

    fn setup(problem: &QpProblem, settings: &QpSettings) -> Result<Self, SolverError> {
        OsqpSolver::setup(problem, settings)
    }
}

impl QpSolver for OsqpSolver {
    fn backend(&self) -> &'static str {
        BACKEND
    }

    fn dimensions(&self) -> (usize, usize) {
        (self.n, self.m)
    }

    fn update_linear_term(&mut self, q: &[f64]) -> Result<(), SolverError> {
        let start = Instant::now();
        check_values("q", q, self.n)?;
        self.prob.update_lin_cost(q);
        self.pending_setup += start.elapsed();
        Ok(())
    }

    /// Replaces the bounds. Finite sides must stay finite and infinite ones infinite; any
    /// bound may switch between equality and interval. Refused, nothing changed, for wrong
    /// lengths ([`SolverError::Dimension`]) and bad values or another shape
    /// ([`SolverError::InvalidData`] naming the entry). No allocation; `O(n + m)`, and a
    /// numerical refactorisation when a row switched between equality and interval. Panics if
    /// that refactorisation fails (the `osqp` crate asserts on it; the matrix updates catch
    /// the same failure as an error).
    fn update_bounds(&mut self, bounds: QpBounds<'_>) -> Result<(), SolverError> {
        let start = Instant::now();
        check_bounds(bounds, self.n, self.m)?;
        self.pattern.check(bounds, false)?;
        self.stacking.fill_bounds(bounds, &mut self.l, &mut self.u);
        self.prob.update_bounds(&self.l, &self.u);
        self.pending_setup += start.elapsed();
        Ok(())
    }

    /// Replaces the values of `P` (OSQP refactors its KKT matrix in place, no new setup; no
    /// allocation). Refused for a wrong length or a value that is not finite (naming
    /// `P values`), nothing changed, and with [`SolverError::Setup`] when OSQP cannot refactor
    /// with the new values (OSQP then holds them: set up again).
    fn update_hessian(&mut self, p_values: &[f64]) -> Result<(), SolverError> {
        let start = Instant::now();
        check_values("P values", p_values, self.p_rowval.len())?;
        let p = csc_view(self.n, self.n, &self.p_colptr, &self.p_rowval, p_values);
        let prob = &mut self.prob;
        guarded("update_hessian", || prob.update_P(p))?;
        self.pending_setup += start.elapsed();
        Ok(())
    }

    fn update_constraint_matrix(&mut self, a_values: &[f64]) -> Result<(), SolverError> {
        let start = Instant::now();
        check_values("A values", a_values, self.a_nnz)?;
        self.stacking.fill_values(a_values);
        let s = &self.stacking;
        let a = csc_view(s.m_stacked, self.n, &s.colptr, &s.rowval, &s.values);
        let prob = &mut self.prob;
        guarded("update_constraint_matrix", || prob.update_A(a))?;
        self.pending_setup += start.elapsed();
        Ok(())
    }

    /// Sets OSQP's primal iterate and its duals (stacked from `dual.rows` and `dual.bounds`).
    /// Without duals they start at zero: stale duals from an earlier solve are never kept.
    /// Refused, nothing changed, for wrong lengths or values that are not finite. No
    /// allocation; `O(n + m)`.
    fn warm_start(
        &mut self,
        primal: &[f64],
        dual: Option<DualWarmStart<'_>>,
    ) -> Result<(), SolverError> {
        check_warm_start(primal, dual, self.n, self.m)?;
        self.y.fill(0.0);
        if let Some(d) = dual {
            self.stacking.join_duals(d.bounds, d.rows, &mut self.y);
        }
        self.prob.warm_start(primal, &self.y);
        Ok(())
    }

    fn cold_start(&mut self) {
        self.reset_iterate();
    }

    /// Solves from the current iterate (the previous solution, or what `warm_start` /
    /// `cold_start` set). After an infeasible or failed solve the iterate is reset to zero,
    /// so a diverged iterate never seeds the next solve. Allocates only with `polish` on
    /// ([`allocates_in_solve`](QpSolver::allocates_in_solve)); cost in the crate docs.
    fn solve(&mut self) -> SolveInfo {
        let start = Instant::now();
        let status = self.prob.solve();
        let solve_time = start.elapsed();
        let (ours, native_status) = map_status(&status);
        let mut info = SolveInfo {
            status: ours,
            native_status,
            iterations: status.iter(),
            setup_time: std::mem::take(&mut self.pending_setup),
            solve_time,
            ..SolveInfo::default()
        };
        // `Status::x()` is only `Some` for `Solved`: take the iterate from every variant that
        // carries one (inaccurate, iteration cap, time limit) — the best available point.
        let has_iterate = match &status {
            Status::Solved(s)
            | Status::SolvedInaccurate(s)
            | Status::MaxIterationsReached(s)
            | Status::TimeLimitReached(s) => {
                self.primal.copy_from_slice(s.x());
                self.stacking
                    .split_duals(s.y(), &mut self.dual_bounds, &mut self.dual_rows);
                info.objective = s.obj_val();
                info.primal_residual = s.pri_res();
                info.dual_residual = s.dua_res();
                true
            }
            _ => false,
        };
        let finite = has_iterate
            && self.primal.iter().all(|v| v.is_finite())
            && self.dual_rows.iter().all(|v| v.is_finite())
            && self.dual_bounds.iter().all(|v| v.is_finite());
        if has_iterate && !finite {
            info.status = SolverStatus::NumericalError;
        }
        if !finite {
            self.primal.fill(f64::NAN);
            self.dual_bounds.fill(f64::NAN);
            self.dual_rows.fill(f64::NAN);
            info.objective = f64::NAN;
            self.reset_iterate();
        }
        self.last = info;
        info
    }

    fn primal(&self) -> &[f64] {
        &self.primal
    }

    fn dual_bounds(&self) -> &[f64] {
        &self.dual_bounds
    }

    fn dual_rows(&self) -> &[f64] {
        &self.dual_rows
    }

    /// `false` with polishing off. With `polish` on, OSQP's C code `malloc`s the reduced KKT
    /// system inside every solve that reaches `Solved` (`polish.c`), so this returns `true`.
    /// Updates, warm starts and unpolished solves allocate nothing.
    fn allocates_in_solve(&self) -> bool {
        self.polish
    }
}

impl std::fmt::Debug for OsqpSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OsqpSolver")
            .field("n", &self.n)
            .field("m", &self.m)
            .field("stacked_rows", &self.stacking.m_stacked)
            .field("polish", &self.polish)
            .field("last", &self.last)
            .finish_non_exhaustive()
    }
}
