//! The [`SolverBuilder`] seam: what the controller calls at configure to get its
//! [`MpcSolver`].

use crate::error::ControllerError;
use mpc_config::config::MpcConfig;
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::MpcSolver;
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
