//! The QP backend trait ([`QpSolver`]), its settings and its outcome.
//!
//! A backend is set up once from a [`QpProblem`] — which fixes the sparsity of `P` and `A` and
//! which bounds are infinite — and then, every cycle, receives new values without a re-setup:
//!
//! ```text
//! QpBackend::setup(problem, settings) once (allocates)
//! loop {
//!     update_linear_term(q)            every cycle
//!     update_bounds(bounds)            every cycle
//!     update_hessian(p_values)         only after a retune
//!     update_matrices(p, a)            when the prediction model changed (LTV)
//!     warm_start(z, y) | cold_start()
//!     solve() -> SolveInfo             status is data, not an error
//!     primal(), dual_rows(), ...       best iterate, even when not optimal
//! }
//! ```
//!
//! Outcomes such as infeasibility are a typed [`SolverStatus`], never an `Err`: errors are for
//! misuse (wrong lengths, invalid data).

use crate::error::SolverError;
use crate::qp::{QpBounds, QpProblem};
use std::time::Duration;

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SolverStatus {
    /// Optimal to the requested tolerances.
    Solved,
    /// The backend stopped with a solution it calls inaccurate / approximate.
    SolvedInaccurate,
    /// The iteration cap was reached.
    MaxIterations,
    /// The constraints cannot all hold.
    PrimalInfeasible,
    /// The objective is unbounded below.
    DualInfeasible,
    /// The time budget ran out.
    TimeLimit,
    /// A numerical failure (factorisation, non-finite iterate, …).
    NumericalError,
    /// No solve has run yet.
    Unsolved,
}

impl SolverStatus {
    /// True for [`SolverStatus::Solved`].
    pub fn is_optimal(self) -> bool {
        self == SolverStatus::Solved
    }

    /// True when the solve stopped early with an iterate that might be usable (inaccurate,
    /// max iterations, time limit): whether to use it is the caller's decision, usually by
    /// looking at the residuals.
    pub fn is_early_stop(self) -> bool {
        matches!(
            self,
            SolverStatus::SolvedInaccurate | SolverStatus::MaxIterations | SolverStatus::TimeLimit
        )
    }

    /// True when the problem was proven infeasible (primal or dual).
    pub fn is_infeasible(self) -> bool {
        matches!(
            self,
            SolverStatus::PrimalInfeasible | SolverStatus::DualInfeasible
        )
    }
}

/// What one solve reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveInfo {
    /// Typed status.
    pub status: SolverStatus,
    /// The backend's own status code (OSQP's `status_val`, Clarabel's enum index, …).
    pub native_status: i64,
    /// Iterations taken.
    pub iterations: u32,
    /// QP objective `½ zᵀPz + qᵀz` at the returned iterate.
    pub objective: f64,
    /// Primal residual (backend-defined norm, usually ∞-norm of constraint violation).
    pub primal_residual: f64,
    /// Dual residual (∞-norm of the stationarity violation).
    pub dual_residual: f64,
    /// Time spent in the last setup / data update before this solve.
    pub setup_time: Duration,
    /// Time spent in the solve itself.
    pub solve_time: Duration,
}

impl Default for SolveInfo {
    fn default() -> Self {
        Self {
            status: SolverStatus::Unsolved,
            native_status: 0,
            iterations: 0,
            objective: f64::NAN,
            primal_residual: f64::NAN,
            dual_residual: f64::NAN,
            setup_time: Duration::ZERO,
            solve_time: Duration::ZERO,
        }
    }
}

/// Settings shared by all backends. Backend-specific knobs that a backend does not have are
/// ignored by it (documented per backend).
#[derive(Debug, Clone, PartialEq)]
pub struct QpSettings {
    /// Iteration cap (`max_iterations`). Default 4000.
    pub max_iter: u32,
    /// Absolute tolerance (`abs_tol`). Default `1e-5`.
    pub eps_abs: f64,
    /// Relative tolerance (`rel_tol`). Default `1e-5`.
    pub eps_rel: f64,
    /// Time budget for one solve; `None` (the default) = unlimited.
    pub time_limit: Option<Duration>,
    /// OSQP: solution polishing. Off by default: OSQP's polish step `malloc`s in every solve,
    /// which the real-time path must not do.
    pub polish: bool,
    /// OSQP: adaptive step-size ρ. Default on.
    pub adaptive_rho: bool,
    /// OSQP: initial ρ. Default 0.1.
    pub rho: f64,
    /// OSQP: number of Ruiz scaling iterations (0 = off). Default 10.
    pub scaling: u32,
    /// Print the backend's own log. Default off.
    pub verbose: bool,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            max_iter: 4000,
            eps_abs: 1e-5,
            eps_rel: 1e-5,
            time_limit: None,
            polish: false,
            adaptive_rho: true,
            rho: 0.1,
            scaling: 10,
            verbose: false,
        }
    }
}

impl QpSettings {
    /// Checks ranges, naming the offending setting: `max_iter ≥ 1`, finite non-negative
    /// tolerances not both 0, a finite positive `rho`, a non-zero time limit if given.
    /// Returns the first problem as [`SolverError::InvalidSetting`]. `O(1)`; allocates only
    /// an error's text.
    pub fn validate(&self) -> Result<(), SolverError> {
        let bad = |field: &'static str, message: String| {
            Err(SolverError::InvalidSetting { field, message })
        };
        if self.max_iter == 0 {
            return bad("max_iter", "must be at least 1".into());
        }
        if !(self.eps_abs.is_finite() && self.eps_abs >= 0.0) {
            return bad(
                "eps_abs",
                format!("must be a finite value ≥ 0, got {}", self.eps_abs),
            );
        }
        if !(self.eps_rel.is_finite() && self.eps_rel >= 0.0) {
            return bad(
                "eps_rel",
                format!("must be a finite value ≥ 0, got {}", self.eps_rel),
            );
        }
        if self.eps_abs == 0.0 && self.eps_rel == 0.0 {
            return bad("eps_abs", "eps_abs and eps_rel cannot both be 0".into());
        }
        if !(self.rho.is_finite() && self.rho > 0.0) {
            return bad(
                "rho",
                format!("must be a finite value > 0, got {}", self.rho),
            );
        }
        if let Some(t) = self.time_limit {
            if t.is_zero() {
                return bad("time_limit", "must be > 0 (use None for no limit)".into());
            }
        }
        Ok(())
    }
}

/// Dual values for a warm start, in the sign convention of [`crate::qp`].
#[derive(Debug, Clone, Copy)]
pub struct DualWarmStart<'a> {
    /// Duals of the variable bounds (length n).
    pub bounds: &'a [f64],
    /// Duals of the general rows (length m).
    pub rows: &'a [f64],
}

/// Checks that `values` has length `expected` and only finite entries: the argument check of
/// every `update_*` and `warm_start` of a backend, so that all backends refuse bad data alike.
/// Allocates only when it fails.
pub fn check_values(
    what: &'static str,
    values: &[f64],
    expected: usize,
) -> Result<(), SolverError> {
    if values.len() != expected {
        return Err(SolverError::Dimension {
            what,
            expected,
            got: values.len(),
        });
    }
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(SolverError::InvalidData(format!(
            "{what}[{i}] is {}, expected a finite number",
            values[i]
        ))),
        None => Ok(()),
    }
}

/// Checks a warm start for a problem with `n` variables and `m` rows: the primal guess
/// (length n) and, when given, the bound duals (n) and row duals (m), all finite. Refuses the
/// first wrong length or non-finite entry, naming the vector and the index. `O(n + m)`; no
/// allocation unless refused.
pub fn check_warm_start(
    primal: &[f64],
    dual: Option<DualWarmStart<'_>>,
    n: usize,
    m: usize,
) -> Result<(), SolverError> {
    check_values("warm-start primal", primal, n)?;
    if let Some(d) = dual {
        check_values("warm-start bound duals", d.bounds, n)?;
        check_values("warm-start row duals", d.rows, m)?;
    }
    Ok(())
}

#[cfg(test)]
mod check_tests {
    use super::*;

    #[test]
    fn bad_lengths_and_non_finite_values_are_named() {
        assert!(check_values("q", &[1.0, 2.0], 2).is_ok());
        let e = check_values("q", &[1.0], 2).unwrap_err().to_string();
        assert!(
            e.contains("q") && e.contains("expected length 2, got 1"),
            "{e}"
        );
        let e = check_values("A values", &[1.0, f64::NAN], 2)
            .unwrap_err()
            .to_string();
        assert!(e.contains("A values[1] is NaN"), "{e}");
        let dual = DualWarmStart {
            bounds: &[0.0, 0.0],
            rows: &[0.0],
        };
        assert!(check_warm_start(&[0.0, 0.0], Some(dual), 2, 1).is_ok());
        let e = check_warm_start(&[0.0, 0.0], Some(dual), 2, 2)
            .unwrap_err()
            .to_string();
        assert!(e.contains("warm-start row duals"), "{e}");
    }
}

/// A QP backend. Object safe: formulations hold a `Box<dyn QpSolver>`.
///
/// After setup the formulations call the updates and [`solve`](Self::solve) on the
/// controller's real-time thread: an implementation allocates nothing there unless
/// [`allocates_in_solve`](Self::allocates_in_solve) says so. Every update checks its input
/// (lengths, finiteness, the pattern) and refuses misuse with an `Err` naming it, leaving the
/// data in force unchanged — never a panic (`conformance::check_misuse_errors` holds a
/// backend to this). Accessors are `O(1)` borrows.
pub trait QpSolver: Send {
    /// Short backend name (`"clarabel"`, `"osqp"`, `"activeset"`).
    fn backend(&self) -> &'static str;
    /// `(n, m)`: variables and general rows, as set up.
    fn dimensions(&self) -> (usize, usize);
    /// Replaces the linear term `q` (`n` finite values). `O(n)`.
    fn update_linear_term(&mut self, q: &[f64]) -> Result<(), SolverError>;
    /// Replaces the bounds (`n` variable and `m` row intervals, `lo ≤ hi`). Which entries
    /// are infinite must not change (refused, naming the index). `O(n + m)`.
    fn update_bounds(&mut self, bounds: QpBounds<'_>) -> Result<(), SolverError>;
    /// Replaces the values of `P` (upper triangle) in the pattern given at setup (`nnz(P)`
    /// finite values). Costs the backend's refactorisation (a dense one: `O(n³)`).
    fn update_hessian(&mut self, p_values: &[f64]) -> Result<(), SolverError>;
    /// Replaces the values of `A` in the pattern given at setup (`nnz(A)` finite values).
    /// Costs what the backend keeps of `A` (a refactorisation for a direct KKT solver).
    fn update_constraint_matrix(&mut self, a_values: &[f64]) -> Result<(), SolverError>;
    /// Replaces `P` and `A` together, as a prediction model that changes every cycle does
    /// (`None` leaves that matrix as it is). The default calls
    /// [`update_hessian`](Self::update_hessian) then
    /// [`update_constraint_matrix`](Self::update_constraint_matrix); a backend that factors
    /// both at once overrides it to factor once. Backends may also drop caches that only pay
    /// off when the matrices stay fixed over many solves.
    fn update_matrices(
        &mut self,
        p_values: Option<&[f64]>,
        a_values: Option<&[f64]>,
    ) -> Result<(), SolverError> {
        if let Some(p) = p_values {
            self.update_hessian(p)?;
        }
        if let Some(a) = a_values {
            self.update_constraint_matrix(a)?;
        }
        Ok(())
    }
    /// Starts the next solve from this primal (and, if given, dual) point: `n` values and
    /// `n` + `m` duals, checked ([`check_warm_start`]). Backends without warm start ignore
    /// it (and say so in their docs). `O(n + m)`.
    fn warm_start(
        &mut self,
        primal: &[f64],
        dual: Option<DualWarmStart<'_>>,
    ) -> Result<(), SolverError>;
    /// Forgets any previous iterate / working set: the next solve starts cold. `O(1)` or
    /// `O(n + m)`, no allocation.
    fn cold_start(&mut self);
    /// Solves with the current data; returns the status (typed, [`SolverStatus`]), the
    /// iterations, residuals and timings. Never fails: infeasibility, an iteration or time
    /// limit and numerical trouble are statuses, with the best iterate in
    /// [`primal`](Self::primal). Cost: the backend's per iteration.
    fn solve(&mut self) -> SolveInfo;
    /// Primal iterate of the last solve (best available even when not optimal), length n.
    fn primal(&self) -> &[f64];
    /// Duals of the variable bounds, length n.
    fn dual_bounds(&self) -> &[f64];
    /// Duals of the general rows, length m.
    fn dual_rows(&self) -> &[f64];
    /// True when `solve()` may allocate on the heap (not real-time safe).
    fn allocates_in_solve(&self) -> bool;
}

/// A [`QpSolver`] with its construction in the trait: set up from the problem it will solve
/// and the shared settings. This is what lets a backend be chosen by name at configure (the
/// controller's backend registry calls `setup` for the name in the `solver` parameter) — the
/// way Clarabel's `DefaultSolver::new(P, q, A, b, cones, settings)` or argmin's solvers are
/// constructed, but behind one trait so that any crate can add a backend.
///
/// A backend that needs state of its own at construction (a shared counter, a license handle,
/// a thread pool) registers a factory object instead (`mpc_controller::backends::BackendFactory`).
///
/// ```
/// use mpc_traits::solver::{is_backend_name, QpBackend};
/// fn name_of<B: QpBackend>() -> &'static str { B::NAME }
/// assert!(is_backend_name("activeset") && !is_backend_name("two words"));
/// ```
pub trait QpBackend: QpSolver + Sized + 'static {
    /// The name the backend is registered under: the value of the `solver` parameter that
    /// selects it, and what [`QpSolver::backend`] returns. Must satisfy [`is_backend_name`].
    const NAME: &'static str;

    /// Sets the backend up for `problem`, which fixes the sparsity of `P` and `A` and which
    /// bounds are infinite; allocates everything later solves need. Invalid problem data or
    /// settings are an `Err` naming what is wrong.
    fn setup(problem: &QpProblem, settings: &QpSettings) -> Result<Self, SolverError>;
}

/// True when `name` can name a backend: non-empty, ASCII letters, digits, `_`, `-` or `.`
/// (a YAML scalar and a ROS parameter value without quoting).
pub fn is_backend_name(name: &str) -> bool {
    !name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_are_validated_with_field_names() {
        assert!(QpSettings::default().validate().is_ok());
        let s = QpSettings {
            eps_abs: f64::NAN,
            ..Default::default()
        };
        assert!(matches!(
            s.validate(),
            Err(SolverError::InvalidSetting {
                field: "eps_abs",
                ..
            })
        ));
    }

    #[test]
    fn early_stops_are_not_optimal() {
        assert!(SolverStatus::MaxIterations.is_early_stop());
        assert!(!SolverStatus::MaxIterations.is_optimal());
        assert!(SolverStatus::PrimalInfeasible.is_infeasible());
    }
}
