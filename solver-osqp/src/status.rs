//! `osqp::Status` → our [`SolverStatus`] (table in the crate docs).

use mpc_traits::solver::SolverStatus;
use osqp::Status;
use osqp_sys as ffi;

/// Our status and OSQP's `status_val`.
pub(crate) fn map_status(status: &Status<'_>) -> (SolverStatus, i64) {
    let (ours, native) = match status {
        Status::Solved(_) => (SolverStatus::Solved, ffi::OSQP_SOLVED),
        Status::SolvedInaccurate(_) => {
            (SolverStatus::SolvedInaccurate, ffi::OSQP_SOLVED_INACCURATE)
        }
        Status::MaxIterationsReached(_) => {
            (SolverStatus::MaxIterations, ffi::OSQP_MAX_ITER_REACHED)
        }
        Status::TimeLimitReached(_) => (SolverStatus::TimeLimit, ffi::OSQP_TIME_LIMIT_REACHED),
        Status::PrimalInfeasible(_) => {
            (SolverStatus::PrimalInfeasible, ffi::OSQP_PRIMAL_INFEASIBLE)
        }
        Status::PrimalInfeasibleInaccurate(_) => (
            SolverStatus::PrimalInfeasible,
            ffi::OSQP_PRIMAL_INFEASIBLE_INACCURATE,
        ),
        Status::DualInfeasible(_) => (SolverStatus::DualInfeasible, ffi::OSQP_DUAL_INFEASIBLE),
        Status::DualInfeasibleInaccurate(_) => (
            SolverStatus::DualInfeasible,
            ffi::OSQP_DUAL_INFEASIBLE_INACCURATE,
        ),
        Status::NonConvex(_) => (SolverStatus::NumericalError, ffi::OSQP_NON_CVX),
        // `Status` has a hidden variant to prevent exhaustive matching; never produced.
        _ => (SolverStatus::NumericalError, ffi::OSQP_UNSOLVED),
    };
    (ours, i64::from(native))
}
