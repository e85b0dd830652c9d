//! The registry's built-in contents ([`BackendRegistry::builtin`]), the default builder and the
//! built-in structured solver's builder.

use super::builder::SolverBuilder;
use super::registry::BackendRegistry;
use crate::error::ControllerError;
use mpc_config::config::{MpcConfig, SolverKind};
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::MpcSolver;
use mpc_traits::qp::QpProblem;
use mpc_traits::solver::{QpSettings, QpSolver};
use mpc_traits::SolverError;
use std::sync::Arc;

impl BackendRegistry {
    /// The solvers compiled into this build, in default order: the structured solver
    /// riccati (cargo feature `riccati`), then the QP backends activeset, clarabel, osqp
    /// (features `activeset`, `clarabel`, `osqp`; all but osqp on by default), each under its
    /// [`SolverKind::name`]. Riccati comes first, so an empty `solver` selects it
    /// (docs/benchmarks.md compares the solvers against the horizon and with general rows).
    /// Allocates the entries; never panics (the built-in names are distinct and valid).
    pub fn builtin() -> Self {
        #[allow(unused_mut)] // a build without any solver feature registers nothing
        let mut r = Self::new();
        #[cfg(feature = "riccati")]
        r.register_structured(SolverKind::Riccati.name(), build_riccati)
            .expect("the built-in solvers have distinct, valid names");
        #[cfg(feature = "activeset")]
        r.insert::<solver_activeset::ActiveSetSolver>(SolverKind::ActiveSet);
        #[cfg(feature = "clarabel")]
        r.insert::<solver_clarabel::ClarabelSolver>(SolverKind::Clarabel);
        #[cfg(feature = "osqp")]
        r.insert::<solver_osqp::OsqpSolver>(SolverKind::Osqp);
        r
    }

    #[allow(dead_code)] // unused in a build without any QP backend feature
    fn insert<B: mpc_traits::solver::QpBackend>(&mut self, kind: SolverKind) {
        debug_assert_eq!(
            B::NAME,
            kind.name(),
            "a backend registered under its own name"
        );
        self.register::<B>()
            .expect("the built-in backends have distinct, valid names");
    }
}

/// Sets up the built-in backend `kind` for `problem` (which fixes the sparsity) with
/// `settings`, through [`BackendRegistry::builtin`]. A backend not compiled in is
/// [`SolverError::Unavailable`], as is [`SolverKind::Riccati`] (a structured solver, not a
/// QP backend); a setup failure is the backend's error. Allocates (configure time).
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
/// of riccati, activeset, clarabel, osqp), reference preview as configured, after the memory
/// budget ([`budget::check`](super::budget::check)). Errors as
/// [`BackendRegistry::resolve`] and the build's. For a registry with backends of your own,
/// pass the registry itself to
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

/// The built-in structured solver (`solver: riccati`) on the configured prediction grid,
/// time-varying when the prediction model is, after the memory budget
/// ([`budget::check`](super::budget::check)). `formulation` does not apply to it.
#[cfg(feature = "riccati")]
fn build_riccati(
    model: Arc<dyn ModelBase>,
    config: &MpcConfig,
) -> Result<Box<dyn MpcSolver>, ControllerError> {
    // Refuse what would not fit before allocating it (`max_solver_memory_mb`).
    super::budget::check(config, SolverKind::Riccati.name(), model.nx(), model.nu())?;
    let grid = mpc_condense::PredictionGrid::with_first_interval(config.first_interval_steps())?;
    let mut mpc = solver_riccati::RiccatiMpc::new(
        model,
        &config.spec,
        grid,
        &config.qp,
        config.prediction_model.is_time_varying(),
    )?;
    mpc.set_reference_preview(config.reference_preview);
    Ok(Box::new(mpc))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backends::catalog::available;

    #[test]
    fn the_builtin_registry_follows_the_features_in_default_order() {
        let expected: Vec<&str> = [
            (cfg!(feature = "riccati"), "riccati"),
            (cfg!(feature = "activeset"), "activeset"),
            (cfg!(feature = "clarabel"), "clarabel"),
            (cfg!(feature = "osqp"), "osqp"),
        ]
        .into_iter()
        .filter_map(|(on, name)| on.then_some(name))
        .collect();
        let r = BackendRegistry::builtin();
        assert_eq!(r.names(), expected);
        assert_eq!(r.default_name(), expected.first().copied());
        let listed: Vec<&str> = available().into_iter().map(SolverKind::name).collect();
        assert_eq!(listed, expected, "the catalog and the registry agree");
        if cfg!(feature = "activeset") {
            assert_eq!(r.resolve(Some("daqp")).unwrap(), "activeset");
        }
    }

    /// A built-in whose feature is off is unavailable, the message naming the solver, the
    /// feature and the registered names apart.
    #[cfg(not(feature = "osqp"))]
    #[test]
    fn a_builtin_not_compiled_in_names_its_feature() {
        let r = BackendRegistry::builtin();
        let e = r.resolve(Some("osqp")).unwrap_err().to_string();
        let expected = format!(
            "solver `osqp` is not available in this build (cargo feature `osqp` of \
             mpc-controller); registered: {}",
            r.names().join(", ")
        );
        assert!(e.ends_with(&expected), "{e}");
    }

    /// A structured solver is selected by name like a QP backend, but refuses to be set up on
    /// a QP.
    #[cfg(feature = "riccati")]
    #[test]
    fn riccati_is_a_structured_entry() {
        let r = BackendRegistry::builtin();
        assert_eq!(r.resolve(Some("riccati")).unwrap(), "riccati");
        let p = QpProblem {
            p: mpc_traits::qp::CscMatrix::from_fn_pattern(1, 1, |_, _| true, |_, _| 1.0),
            q: vec![0.0],
            a: mpc_traits::qp::CscMatrix::zeros(0, 1),
            l: vec![],
            u: vec![],
            lb: vec![-1.0],
            ub: vec![1.0],
        };
        let e = r
            .setup(Some("riccati"), &p, &QpSettings::default())
            .err()
            .expect("not a QP backend")
            .to_string();
        assert!(e.contains("structured MPC solver"), "{e}");
    }
}
