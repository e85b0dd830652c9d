//! [`ActiveSetSolver`]: the framework's [`QpSolver`] trait on top of [`Solver`].
//!
//! The CSC data of a [`QpProblem`] is scattered into dense buffers once at setup and
//! again on a Hessian or matrix update (both preallocated, so updates do not allocate).
//! Warm starts map to hot starts: the signs of the warm-start duals give the working
//! set (OSQP convention) and their values the initial multipliers; without duals the
//! previous solve's own working set is kept. The primal warm start carries no
//! information a dual method can use and is only checked.

use std::time::Instant;

use mpc_traits::pattern::BoundPattern;
use mpc_traits::qp::{check_bounds, CscMatrix, QpBounds, QpProblem};
use mpc_traits::solver::{
    check_values, check_warm_start, DualWarmStart, QpSettings, QpSolver, SolveInfo as TraitInfo,
    SolverStatus as TraitStatus,
};
use mpc_traits::SolverError as TraitError;

use crate::info::SolverStatus;
use crate::problem::DenseQp;
use crate::settings::Settings;
use crate::solver::{Solver, SolverError};

/// Multipliers of magnitude at most this count as zero when a dual warm start is turned
/// into a working set: our own shifted duals are exact zeros off the working set, and
/// another backend's near-zero interior-point duals should not flag a constraint.
pub const DUAL_ACTIVE_THRESHOLD: f64 = 1e-9;

/// The dense dual active-set backend behind the framework's [`QpSolver`] trait.
///
/// [`setup`](Self::setup) allocates (dense `H` and `A` twice: here and in the [`Solver`]);
/// nothing after it does ([`allocates_in_solve`](QpSolver::allocates_in_solve) is false).
/// `update_hessian`, `update_constraint_matrix` and `update_matrices` scatter the CSC
/// values (`O(n² + m·n)`) and refactor as the [`Solver`] methods of those names do;
/// `update_linear_term`, `update_bounds` and `warm_start` check and copy (`O(n + m)`); each
/// solve also computes the dual residual (`n²`, [`settings_from`]).
#[derive(Debug, Clone)]
pub struct ActiveSetSolver {
    inner: Solver,
    pattern: BoundPattern,
    /// Pattern of `P` (upper triangle) and of `A`, as set up.
    p_pattern: CscMatrix,
    a_pattern: CscMatrix,
    /// Dense `H` (full symmetric) and `A` (row-major), rewritten on updates.
    h_dense: Vec<f64>,
    a_dense: Vec<f64>,
    /// Setup / update time not yet reported by a solve.
    pending_setup: std::time::Duration,
}

/// Maps the framework settings onto this solver's.
///
/// * `max_iter` → [`Settings::max_iter`], `time_limit` → [`Settings::time_limit`];
/// * `eps_abs` → [`Settings::primal_tol`] (the accepted constraint violation; `eps_rel`
///   is used if `eps_abs` is 0). The active-set solution is otherwise exact, so there is
///   no dual or gap tolerance to map;
/// * `polish`, `adaptive_rho`, `rho`, `scaling`, `verbose` are ignored (OSQP knobs);
/// * [`Settings::compute_dual_residual`] is on (the trait reports a dual residual), the
///   other fields keep their defaults.
///
/// Refused with what [`QpSettings::validate`] refuses (a [`TraitError::InvalidSetting`]
/// naming the field). `O(1)`, no allocation.
pub fn settings_from(qs: &QpSettings) -> Result<Settings, TraitError> {
    qs.validate()?;
    let tol = if qs.eps_abs > 0.0 {
        qs.eps_abs
    } else {
        qs.eps_rel
    };
    let s = Settings {
        max_iter: qs.max_iter as usize,
        time_limit: qs.time_limit,
        primal_tol: tol,
        // The trait reports a dual residual; computing it costs one n² product.
        compute_dual_residual: true,
        ..Settings::default()
    };
    s.validate().map_err(|e| TraitError::InvalidSetting {
        field: "eps_abs",
        message: e.to_string(),
    })?;
    Ok(s)
}

fn to_trait_error(e: SolverError) -> TraitError {
    match e {
        SolverError::NotPositiveDefinite { .. } => TraitError::Setup {
            backend: "activeset",
            message: e.to_string(),
        },
        SolverError::Length {
            field,
            expected,
            actual,
        } => TraitError::Dimension {
            what: field,
            expected,
            got: actual,
        },
        other => TraitError::InvalidData(other.to_string()),
    }
}

/// Writes the upper-triangle CSC `p` as a full symmetric dense `n × n` array.
fn scatter_symmetric(p: &CscMatrix, values: &[f64], out: &mut [f64]) {
    let n = p.ncols;
    out.fill(0.0);
    for c in 0..n {
        for k in p.colptr[c]..p.colptr[c + 1] {
            let r = p.rowval[k];
            out[r * n + c] = values[k];
            out[c * n + r] = values[k];
        }
    }
}

/// Writes CSC `a` as a dense row-major array.
fn scatter_row_major(a: &CscMatrix, values: &[f64], out: &mut [f64]) {
    let n = a.ncols;
    out.fill(0.0);
    for c in 0..n {
        for k in a.colptr[c]..a.colptr[c + 1] {
            out[a.rowval[k] * n + c] = values[k];
        }
    }
}

/// Native status code reported as `native_status`.
fn native_code(s: SolverStatus) -> i64 {
    match s {
        SolverStatus::Unsolved => 0,
        SolverStatus::Solved => 1,
        SolverStatus::PrimalInfeasible => 2,
        SolverStatus::MaxIterations => 3,
        SolverStatus::TimeLimit => 4,
        SolverStatus::NumericalError => 5,
    }
}

fn map_status(s: SolverStatus) -> TraitStatus {
    match s {
        SolverStatus::Unsolved => TraitStatus::Unsolved,
        SolverStatus::Solved => TraitStatus::Solved,
        SolverStatus::PrimalInfeasible => TraitStatus::PrimalInfeasible,
        SolverStatus::MaxIterations => TraitStatus::MaxIterations,
        SolverStatus::TimeLimit => TraitStatus::TimeLimit,
        SolverStatus::NumericalError => TraitStatus::NumericalError,
    }
}

impl ActiveSetSolver {
    /// Validates `problem` and `settings`, converts the CSC data to dense and factors `P`.
    /// `P` must be positive definite (the condensed MPC Hessian is).
    ///
    /// Refused with what [`QpProblem::validate`] and [`settings_from`] refuse (naming the
    /// field), and with [`TraitError::Setup`] when `P` is not positive definite. Allocates
    /// (setup time): the dense copies (`2·(n² + m·n)`) and [`Solver::new`]'s buffers; cost
    /// as `Solver::new`.
    pub fn setup(problem: &QpProblem, settings: &QpSettings) -> Result<Self, TraitError> {
        let start = Instant::now();
        problem.validate()?;
        let settings = settings_from(settings)?;
        let (n, m) = (problem.n(), problem.m());
        let mut h_dense = vec![0.0; n * n];
        let mut a_dense = vec![0.0; m * n];
        scatter_symmetric(&problem.p, &problem.p.nzval, &mut h_dense);
        scatter_row_major(&problem.a, &problem.a.nzval, &mut a_dense);
        let dense = DenseQp::new(
            h_dense.clone(),
            problem.q.clone(),
            a_dense.clone(),
            problem.l.clone(),
            problem.u.clone(),
            problem.lb.clone(),
            problem.ub.clone(),
        )
        .map_err(|e| TraitError::InvalidData(e.to_string()))?;
        let inner = Solver::new(dense, settings).map_err(to_trait_error)?;
        Ok(Self {
            inner,
            pattern: BoundPattern::of(problem.bounds()),
            p_pattern: problem.p.clone(),
            a_pattern: problem.a.clone(),
            h_dense,
            a_dense,
            pending_setup: start.elapsed(),
        })
    }

    /// The underlying solver (working-set flags, [`crate::SolveInfo`] with hot/cold detail).
    /// `O(1)`.
    pub fn inner(&self) -> &Solver {
        &self.inner
    }

    /// The underlying solver, mutably (to set a working set directly, change settings).
    /// `O(1)`.
    pub fn inner_mut(&mut self) -> &mut Solver {
        &mut self.inner
    }
}

/// Registered as `activeset` (the `solver` parameter); `setup` is [`ActiveSetSolver::setup`].
impl mpc_traits::solver::QpBackend for ActiveSetSolver {
    const NAME: &'static str = "activeset";

    fn setup(problem: &QpProblem, settings: &QpSettings) -> Result<Self, TraitError> {
        ActiveSetSolver::setup(problem, settings)
    }
}

impl QpSolver for ActiveSetSolver {
    fn backend(&self) -> &'static str {
        "activeset"
    }

    fn dimensions(&self) -> (usize, usize) {
        let p = self.inner.problem();
        (p.num_variables(), p.num_rows())
    }

    fn update_linear_term(&mut self, q: &[f64]) -> Result<(), TraitError> {
        check_values("q", q, self.dimensions().0)?;
        self.inner.set_data_unchecked(Some(q), None);
        Ok(())
    }

    fn update_bounds(&mut self, bounds: QpBounds<'_>) -> Result<(), TraitError> {
        let (n, m) = self.dimensions();
        check_bounds(bounds, n, m)?;
        // Equalities are re-detected every solve, so an equality may open up again.
        self.pattern.check(bounds, false)?;
        // check_bounds verified exactly what DenseQp's own checks would.
        self.inner
            .set_data_unchecked(None, Some((bounds.lb, bounds.ub, bounds.l, bounds.u)));
        Ok(())
    }

    fn update_hessian(&mut self, p_values: &[f64]) -> Result<(), TraitError> {
        check_values("P values", p_values, self.p_pattern.nnz())?;
        let start = Instant::now();
        scatter_symmetric(&self.p_pattern, p_values, &mut self.h_dense);
        let result = self.inner.update_hessian(&self.h_dense);
        if result.is_err() {
            // Keep the dense copy in step with the Hessian still in force.
            self.h_dense.copy_from_slice(self.inner.problem().hessian());
        }
        result.map_err(to_trait_error)?;
        self.pending_setup += start.elapsed();
        Ok(())
    }

    fn update_constraint_matrix(&mut self, a_values: &[f64]) -> Result<(), TraitError> {
        check_values("A values", a_values, self.a_pattern.nnz())?;
        let start = Instant::now();
        scatter_row_major(&self.a_pattern, a_values, &mut self.a_dense);
        self.inner
            .update_constraint_matrix(&self.a_dense)
            .map_err(to_trait_error)?;
        self.pending_setup += start.elapsed();
        Ok(())
    }

    /// Both matrices with one refactorisation ([`Solver::update_matrices`], which also
    /// switches the Gram cache off: the matrices now change every cycle).
    fn update_matrices(
        &mut self,
        p_values: Option<&[f64]>,
        a_values: Option<&[f64]>,
    ) -> Result<(), TraitError> {
        if let Some(p) = p_values {
            check_values("P values", p, self.p_pattern.nnz())?;
        }
        if let Some(a) = a_values {
            check_values("A values", a, self.a_pattern.nnz())?;
        }
        let start = Instant::now();
        if let Some(p) = p_values {
            scatter_symmetric(&self.p_pattern, p, &mut self.h_dense);
        }
        if let Some(a) = a_values {
            scatter_row_major(&self.a_pattern, a, &mut self.a_dense);
        }
        let h = p_values.map(|_| self.h_dense.as_slice());
        let result = self
            .inner
            .update_matrices_prechecked(h, a_values.map(|_| self.a_dense.as_slice()));
        if result.is_err() {
            // Keep the dense copy in step with the Hessian still in force.
            self.h_dense.copy_from_slice(self.inner.problem().hessian());
        }
        result.map_err(to_trait_error)?;
        self.pending_setup += start.elapsed();
        Ok(())
    }

    /// Checks the primal guess (unused by a dual method); with duals, hot-starts from
    /// the working set their signs imply and from their values.
    fn warm_start(
        &mut self,
        primal: &[f64],
        dual: Option<DualWarmStart<'_>>,
    ) -> Result<(), TraitError> {
        let (n, m) = self.dimensions();
        check_warm_start(primal, dual, n, m)?;
        if let Some(d) = dual {
            self.inner
                .set_duals_unchecked(d.bounds, d.rows, DUAL_ACTIVE_THRESHOLD);
        }
        Ok(())
    }

    fn cold_start(&mut self) {
        self.inner.cold_start();
    }

    fn solve(&mut self) -> TraitInfo {
        let info = self.inner.solve();
        TraitInfo {
            status: map_status(info.status),
            native_status: native_code(info.status),
            iterations: info.iterations.min(u32::MAX as usize) as u32,
            objective: info.objective,
            primal_residual: info.primal_residual,
            dual_residual: info.dual_residual.unwrap_or(0.0),
            setup_time: std::mem::take(&mut self.pending_setup),
            solve_time: info.solve_time,
        }
    }

    fn primal(&self) -> &[f64] {
        self.inner.solution()
    }

    fn dual_bounds(&self) -> &[f64] {
        self.inner.bound_duals()
    }

    fn dual_rows(&self) -> &[f64] {
        self.inner.row_duals()
    }

    fn allocates_in_solve(&self) -> bool {
        false
    }
}
