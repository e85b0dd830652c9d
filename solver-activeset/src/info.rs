//! What a solve reports: a typed status (kept apart from `Result` errors, which are
//! for bad input) and the numbers that describe the run.

use std::time::Duration;

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SolverStatus {
    /// No solve has run since setup (data and matrix updates leave the last status in
    /// place).
    Unsolved,
    /// Optimal: primal feasible within `primal_tol`, multipliers of the right sign
    /// within `dual_tol`, stationarity exact by construction.
    Solved,
    /// The dual became unbounded along a ray: the constraints cannot all hold.
    PrimalInfeasible,
    /// `max_iter` reached; the best iterate (dual feasible, primal infeasible) is kept.
    MaxIterations,
    /// `time_limit` reached; the best iterate is kept.
    TimeLimit,
    /// A NaN or infinity appeared (for example a badly conditioned `H`), or the final
    /// iterate could not be certified feasible (see the crate docs).
    NumericalError,
}

impl SolverStatus {
    /// True only for [`SolverStatus::Solved`].
    pub fn is_solved(self) -> bool {
        self == SolverStatus::Solved
    }
}

/// How the working set was initialised for a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StartKind {
    /// From the equalities only.
    Cold,
    /// From a given or previous working set.
    Hot,
}

/// Report of the last solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveInfo {
    /// How it ended.
    pub status: SolverStatus,
    /// How the working set was initialised.
    pub start: StartKind,
    /// Iterations (working-set subproblem solves).
    pub iterations: usize,
    /// Constraints added to the working set during the iterations.
    pub additions: usize,
    /// Constraints removed from the working set during the iterations.
    pub removals: usize,
    /// Size of the final working set.
    pub working_set_size: usize,
    /// `½ zᵀ H z + fᵀ z` at the returned iterate. Computed directly when
    /// [`crate::Settings::compute_dual_residual`] is set; otherwise, to spare the `H z`
    /// product, as `½ fᵀz − ½ Σ λᵢ aᵢᵀz` (equal in exact arithmetic, since
    /// `z = −H⁻¹(f + A_Wᵀλ)`), whose rounding error grows with `Σ |λᵢ aᵢᵀz|`: large
    /// multipliers cost digits. The MPC layer reports its own cost, evaluated directly.
    pub objective: f64,
    /// Largest constraint violation `max(l − Az, Az − u, lb − z, z − ub, 0)` (∞-norm).
    pub primal_residual: f64,
    /// `‖H z + f + Aᵀ y + y_b‖∞` if [`crate::Settings::compute_dual_residual`] is set.
    pub dual_residual: Option<f64>,
    /// Wall time of the last solve (refresh of the transformed data included).
    pub solve_time: Duration,
    /// Wall time of the last setup or Hessian / matrix update.
    pub setup_time: Duration,
}

impl SolveInfo {
    pub(crate) fn unsolved(setup_time: Duration) -> Self {
        Self {
            status: SolverStatus::Unsolved,
            start: StartKind::Cold,
            iterations: 0,
            additions: 0,
            removals: 0,
            working_set_size: 0,
            objective: f64::NAN,
            primal_residual: f64::NAN,
            dual_residual: None,
            solve_time: Duration::ZERO,
            setup_time,
        }
    }
}
