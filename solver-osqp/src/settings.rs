//! [`QpSettings`] → `osqp::Settings` (table in the crate docs).

use mpc_traits::solver::QpSettings;
use mpc_traits::SolverError;

/// Builds OSQP settings from [`QpSettings`] (validated here).
pub(crate) fn osqp_settings(s: &QpSettings) -> Result<osqp::Settings, SolverError> {
    s.validate()?;
    Ok(osqp::Settings::default()
        .max_iter(s.max_iter)
        .eps_abs(s.eps_abs)
        .eps_rel(s.eps_rel)
        .time_limit(s.time_limit)
        .polish(s.polish)
        .adaptive_rho(s.adaptive_rho)
        .rho(s.rho)
        .scaling((s.scaling > 0).then_some(s.scaling))
        .verbose(s.verbose)
        // Successive solves start from the previous iterate unless told otherwise; the
        // backend resets it itself after a failed solve (see `OsqpSolver::solve`).
        .warm_start(true))
}
