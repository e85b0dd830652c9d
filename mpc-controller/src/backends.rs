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

use crate::lifecycle::ControllerError;
use mpc_condense::{BuildError, PredictionGrid, QpMpc};
use mpc_traits::config::{MpcConfig, SolverKind};
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::MpcSolver;
use mpc_traits::qp::QpProblem;
use mpc_traits::solver::{QpSettings, QpSolver};
use mpc_traits::SolverError;
use std::sync::Arc;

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

/// Sets up the QP backend `kind` for `problem` (which fixes the sparsity) with `settings`.
/// A backend not compiled in is [`SolverError::Unavailable`].
pub fn qp_backend(
    kind: SolverKind,
    problem: &QpProblem,
    settings: &QpSettings,
) -> Result<Box<dyn QpSolver>, SolverError> {
    match kind {
        SolverKind::ActiveSet => activeset(problem, settings),
        SolverKind::Clarabel => clarabel(problem, settings),
        SolverKind::Osqp => osqp(problem, settings),
    }
}

// One constructor per backend, each with a stand-in when its feature is off.

#[cfg(feature = "activeset")]
fn activeset(p: &QpProblem, s: &QpSettings) -> Result<Box<dyn QpSolver>, SolverError> {
    Ok(Box::new(solver_activeset::ActiveSetSolver::setup(p, s)?))
}
#[cfg(not(feature = "activeset"))]
fn activeset(_: &QpProblem, _: &QpSettings) -> Result<Box<dyn QpSolver>, SolverError> {
    Err(unavailable(SolverKind::ActiveSet))
}

#[cfg(feature = "clarabel")]
fn clarabel(p: &QpProblem, s: &QpSettings) -> Result<Box<dyn QpSolver>, SolverError> {
    Ok(Box::new(solver_clarabel::ClarabelSolver::setup(p, s)?))
}
#[cfg(not(feature = "clarabel"))]
fn clarabel(_: &QpProblem, _: &QpSettings) -> Result<Box<dyn QpSolver>, SolverError> {
    Err(unavailable(SolverKind::Clarabel))
}

#[cfg(feature = "osqp")]
fn osqp(p: &QpProblem, s: &QpSettings) -> Result<Box<dyn QpSolver>, SolverError> {
    Ok(Box::new(solver_osqp::OsqpSolver::setup(p, s)?))
}
#[cfg(not(feature = "osqp"))]
fn osqp(_: &QpProblem, _: &QpSettings) -> Result<Box<dyn QpSolver>, SolverError> {
    Err(unavailable(SolverKind::Osqp))
}

/// The default builder: [`QpMpc`] with the formulation named by `formulation` and the
/// backend named by `solver` ([`qp_backend`]), reference preview as configured, on the
/// prediction grid of the configuration's `control_period` ([`PredictionGrid`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct DefaultSolverBuilder;

impl SolverBuilder for DefaultSolverBuilder {
    fn build(
        &self,
        model: Arc<dyn ModelBase>,
        config: &MpcConfig,
    ) -> Result<Box<dyn MpcSolver>, ControllerError> {
        let kind = config.solver;
        if !is_available(kind) {
            return Err(unavailable(kind).into());
        }
        // The first prediction interval is the control period (docs/formulation.md).
        let grid = PredictionGrid::with_first_interval(config.first_interval_steps())?;
        let mut mpc = QpMpc::on_grid(model, &config.spec, config.formulation, grid, |p| {
            qp_backend(kind, p, &config.qp)
        })
        .map_err(|e| match e {
            BuildError::Config(c) => ControllerError::Config(c),
            BuildError::Solver(s) => ControllerError::Solver(s),
        })?;
        mpc.set_reference_preview(config.reference_preview);
        Ok(Box::new(mpc))
    }
}
