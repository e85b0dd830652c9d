//! Clarabel's `SolverStatus` → our [`SolverStatus`] (table in the crate docs).

use clarabel::solver::SolverStatus as Native;
use mpc_traits::solver::SolverStatus;

/// Our status and the native code (Clarabel's enum discriminant).
pub(crate) fn map_status(native: Native) -> (SolverStatus, i64) {
    let ours = match native {
        Native::Unsolved => SolverStatus::Unsolved,
        Native::Solved => SolverStatus::Solved,
        Native::AlmostSolved => SolverStatus::SolvedInaccurate,
        Native::PrimalInfeasible | Native::AlmostPrimalInfeasible => SolverStatus::PrimalInfeasible,
        Native::DualInfeasible | Native::AlmostDualInfeasible => SolverStatus::DualInfeasible,
        Native::MaxIterations => SolverStatus::MaxIterations,
        Native::MaxTime => SolverStatus::TimeLimit,
        Native::NumericalError | Native::InsufficientProgress | Native::CallbackTerminated => {
            SolverStatus::NumericalError
        }
    };
    (ours, native as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn native_codes_are_the_enum_order() {
        assert_eq!(map_status(Native::Solved), (SolverStatus::Solved, 1));
        assert_eq!(
            map_status(Native::AlmostSolved),
            (SolverStatus::SolvedInaccurate, 4)
        );
        assert_eq!(map_status(Native::MaxTime), (SolverStatus::TimeLimit, 8));
        assert_eq!(
            map_status(Native::InsufficientProgress),
            (SolverStatus::NumericalError, 10)
        );
        assert_eq!(
            map_status(Native::AlmostPrimalInfeasible).0,
            SolverStatus::PrimalInfeasible
        );
    }
}
