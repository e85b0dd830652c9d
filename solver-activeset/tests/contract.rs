//! The backend contract of `mpc_traits::conformance`, run on the `QpSolver` adapter.
//!
//! The active-set answer is exact up to rounding, so the default settings already meet a
//! tight comparison; 1e-9 leaves room only for floating-point error.

use solver_activeset::ActiveSetSolver;

mpc_traits::qp_solver_contract_tests!(
    ActiveSetSolver,
    settings = mpc_traits::solver::QpSettings::default(),
    tol = 1e-9
);
