//! From configuration to an [`MpcSolver`]: the [`SolverBuilder`] seam and the default builder
//! (a QP formulation from `mpc-condense` with the backend named by the `solver` parameter).
//!
//! Backends are cargo features of this crate: `activeset` (default), `clarabel` (default),
//! `osqp` (off; needs CMake). Asking for a backend that is not compiled in is
//! [`SolverError::Unavailable`], reported by `on_configure`.
//!
//! A solver that is not a QP formulation (an OCP-structured Riccati solver, a test double)
//! plugs in through [`MpcController::set_solver_builder`](crate::MpcController::set_solver_builder)
//! without touching the controller.

use mpc_traits::config::{MpcConfig, SolverKind};
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::MpcSolver;
use mpc_traits::SolverError;
use std::sync::Arc;

/// Builds the solver at `on_configure` from the model and the validated configuration.
pub trait SolverBuilder: Send {
    /// Builds (and allocates) everything the solver needs.
    fn build(
        &self,
        model: Arc<dyn ModelBase>,
        config: &MpcConfig,
    ) -> Result<Box<dyn MpcSolver>, SolverError>;
}

impl<F> SolverBuilder for F
where
    F: Fn(Arc<dyn ModelBase>, &MpcConfig) -> Result<Box<dyn MpcSolver>, SolverError> + Send,
{
    fn build(
        &self,
        model: Arc<dyn ModelBase>,
        config: &MpcConfig,
    ) -> Result<Box<dyn MpcSolver>, SolverError> {
        self(model, config)
    }
}

/// True when the backend is compiled in.
pub fn is_available(kind: SolverKind) -> bool {
    match kind {
        SolverKind::ActiveSet => cfg!(feature = "activeset"),
        SolverKind::Clarabel => cfg!(feature = "clarabel"),
        SolverKind::Osqp => cfg!(feature = "osqp"),
    }
}

/// The backends compiled in.
pub fn available() -> Vec<SolverKind> {
    [
        SolverKind::ActiveSet,
        SolverKind::Clarabel,
        SolverKind::Osqp,
    ]
    .into_iter()
    .filter(|k| is_available(*k))
    .collect()
}

fn unavailable(kind: SolverKind) -> SolverError {
    SolverError::Unavailable(format!(
        "{} (cargo feature `{}` of mpc-controller)",
        kind.name(),
        kind.name()
    ))
}

/// The default builder: the formulation named by `formulation` with the backend named by
/// `solver`.
#[derive(Debug, Clone, Copy, Default)]
pub struct DefaultSolverBuilder;

impl SolverBuilder for DefaultSolverBuilder {
    fn build(
        &self,
        _model: Arc<dyn ModelBase>,
        config: &MpcConfig,
    ) -> Result<Box<dyn MpcSolver>, SolverError> {
        if !is_available(config.solver) {
            return Err(unavailable(config.solver));
        }
        Err(SolverError::Unavailable(format!(
            "{} (the QP formulation crate is not wired in yet)",
            config.solver.name()
        )))
    }
}
