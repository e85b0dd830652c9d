//! The backend contract of `mpc_traits::conformance`, run on the `QpSolver` adapter.

use mpc_traits::conformance;
use mpc_traits::qp::QpProblem;
use mpc_traits::solver::{QpSettings, QpSolver};
use mpc_traits::SolverError;
use solver_activeset::ActiveSetSolver;

fn setup(p: &QpProblem, s: &QpSettings) -> Result<Box<dyn QpSolver>, SolverError> {
    Ok(Box::new(ActiveSetSolver::setup(p, s)?))
}

/// The active-set answer is exact up to rounding, so the default settings already meet
/// a tight comparison; 1e-9 leaves room only for floating-point error.
#[test]
fn known_solutions_and_dual_signs() {
    conformance::check_known_solutions(&setup, &QpSettings::default(), 1e-9);
}

#[test]
fn primal_infeasible_is_never_solved() {
    conformance::check_primal_infeasible(&setup, &QpSettings::default());
}

#[test]
fn updates_match_a_fresh_setup() {
    conformance::check_updates_match_fresh_setup(&setup, &QpSettings::default(), 1e-9);
}

#[test]
fn misuse_is_an_error() {
    conformance::check_misuse_errors(&setup, &QpSettings::default());
}
