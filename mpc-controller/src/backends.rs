//! From configuration to an [`MpcSolver`]: the [`SolverBuilder`] seam, the QP backend
//! registry ([`BackendRegistry`]: backends by name, open to user code) and the default builder
//! (a QP formulation from `mpc-condense` with the compiled-in backend named by `solver`).
//!
//! Two seams, from narrow to wide:
//!
//! - **a QP backend** of your own (a type implementing [`QpSolver`] and
//!   [`QpBackend`](mpc_traits::solver::QpBackend), whose `setup` builds it from a `QpProblem`
//!   and `QpSettings`; or any [`BackendFactory`]): register it by name in a
//!   [`BackendRegistry`] and hand the registry to
//!   [`MpcController::set_solver_builder`](crate::MpcController::set_solver_builder); the
//!   `solver` parameter then selects it like a built-in one, with either formulation;
//! - **a whole [`MpcSolver`]** that is not a QP formulation (an OCP-structured Riccati solver,
//!   a test double): implement [`SolverBuilder`] (or pass a closure) and hand it to the same
//!   call; the controller does not change.
//!
//! The built-in backends are cargo features of this crate: `activeset` (default), `clarabel`
//! (default), `osqp` (off; needs CMake). A `solver` left empty selects the first compiled in,
//! in that order; naming one that is not compiled in is [`SolverError::Unavailable`], reported
//! by `on_configure`; naming one that is not registered is a configuration error for
//! `solver` listing the registered names.

use crate::error::ControllerError;
use mpc_config::config::{MpcConfig, SolverKind};
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::MpcSolver;
use mpc_traits::qp::QpProblem;
use mpc_traits::solver::{QpSettings, QpSolver};
use mpc_traits::SolverError;
use std::sync::Arc;

pub use crate::registry::{BackendFactory, BackendRegistry, RegistryError};

/// Builds the solver at `on_configure` from the model and the validated configuration.
pub trait SolverBuilder: Send {
    /// Builds (and allocates) everything the solver needs. A configuration problem is
    /// [`ControllerError::Config`] (naming the parameter), a backend problem
    /// [`ControllerError::Solver`].
    fn build(
        &self,
        model: Arc<dyn ModelBase>,
        config: &MpcConfig,
    ) -> Result<Box<dyn MpcSolver>, ControllerError>;
}

impl<F> SolverBuilder for F
where
    F: Fn(Arc<dyn ModelBase>, &MpcConfig) -> Result<Box<dyn MpcSolver>, ControllerError> + Send,
{
    fn build(
        &self,
        model: Arc<dyn ModelBase>,
        config: &MpcConfig,
    ) -> Result<Box<dyn MpcSolver>, ControllerError> {
        self(model, config)
    }
}

/// True when the built-in solver is compiled in.
pub fn is_available(kind: SolverKind) -> bool {
    match kind {
        SolverKind::Riccati => cfg!(feature = "riccati"),
        SolverKind::ActiveSet => cfg!(feature = "activeset"),
        SolverKind::Clarabel => cfg!(feature = "clarabel"),
        SolverKind::Osqp => cfg!(feature = "osqp"),
    }
}

/// The built-in solvers compiled in, in default order (riccati, activeset, clarabel, osqp):
/// the entries of [`BackendRegistry::builtin`].
pub fn available() -> Vec<SolverKind> {
    SolverKind::ALL
        .into_iter()
        .filter(|k| is_available(*k))
        .collect()
}

/// The name of the built-in backend `config` selects: its `solver`, or when that is empty the
/// default (the first compiled in); `"none"` in a build without any backend feature.
pub fn backend_name(config: &MpcConfig) -> &str {
    match &config.solver {
        Some(name) => name,
        None => available().first().map_or("none", |k| k.name()),
    }
}

/// Sets up the built-in backend `kind` for `problem` (which fixes the sparsity) with
/// `settings`, through [`BackendRegistry::builtin`]. A backend not compiled in is
/// [`SolverError::Unavailable`].
pub fn qp_backend(
    kind: SolverKind,
    problem: &QpProblem,
    settings: &QpSettings,
) -> Result<Box<dyn QpSolver>, SolverError> {
    BackendRegistry::builtin().setup(Some(kind.name()), problem, settings)
}

/// The default builder: [`BackendRegistry::builtin`] — the structured solver when `solver`
/// names riccati, else [`QpMpc`](mpc_condense::QpMpc) with the formulation named by
/// `formulation` and the compiled-in backend named by `solver` (empty = the first compiled in
/// of riccati, activeset, clarabel, osqp), reference preview as configured. For a registry
/// with backends of your own, pass the registry itself to
/// [`MpcController::set_solver_builder`](crate::MpcController::set_solver_builder).
#[derive(Debug, Clone, Copy, Default)]
pub struct DefaultSolverBuilder;

impl SolverBuilder for DefaultSolverBuilder {
    fn build(
        &self,
        model: Arc<dyn ModelBase>,
        config: &MpcConfig,
    ) -> Result<Box<dyn MpcSolver>, ControllerError> {
        BackendRegistry::builtin().build(model, config)
    }
}
