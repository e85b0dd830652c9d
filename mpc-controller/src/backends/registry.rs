//! The registry: QP backends and structured solvers by name, open to user code. Its built-in
//! contents are [`BackendRegistry::builtin`] (module `builtin`).

use super::budget;
use super::builder::SolverBuilder;
use super::catalog::{builtin_kind, is_available};
use crate::error::ControllerError;
use mpc_condense::{PredictionGrid, QpMpc};
use mpc_config::config::MpcConfig;
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::MpcSolver;
use mpc_traits::qp::QpProblem;
use mpc_traits::solver::{is_backend_name, QpBackend, QpSettings, QpSolver};
use mpc_traits::{ConfigError, SolverError};
use std::fmt;
use std::marker::PhantomData;
use std::sync::Arc;

/// Builds a QP backend for a problem: the object a registry entry holds. Implemented for every
/// `Fn(&QpProblem, &QpSettings) -> Result<Box<dyn QpSolver>, SolverError>` closure, and by the
/// registry itself for any [`QpBackend`] type ([`BackendRegistry::register`]).
///
/// `setup` runs at configure (not on the real-time path): it may allocate. Everything the
/// backend's `solve` needs should be allocated here.
pub trait BackendFactory: Send + Sync {
    /// Sets a backend up for `problem` (which fixes the sparsity) with `settings`.
    fn setup(
        &self,
        problem: &QpProblem,
        settings: &QpSettings,
    ) -> Result<Box<dyn QpSolver>, SolverError>;
}

impl<F> BackendFactory for F
where
    F: Fn(&QpProblem, &QpSettings) -> Result<Box<dyn QpSolver>, SolverError> + Send + Sync,
{
    fn setup(
        &self,
        problem: &QpProblem,
        settings: &QpSettings,
    ) -> Result<Box<dyn QpSolver>, SolverError> {
        self(problem, settings)
    }
}

/// The factory of a [`QpBackend`] type: its `setup`, boxed.
struct Typed<B>(PhantomData<fn() -> B>);

impl<B: QpBackend> BackendFactory for Typed<B> {
    fn setup(
        &self,
        problem: &QpProblem,
        settings: &QpSettings,
    ) -> Result<Box<dyn QpSolver>, SolverError> {
        Ok(Box::new(B::setup(problem, settings)?))
    }
}

/// A registration the registry refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RegistryError {
    /// The name is taken (names are unique: the `solver` parameter must mean one backend).
    #[error("a QP backend named `{0}` is already registered")]
    Duplicate(String),
    /// The name could not be written as the `solver` parameter.
    #[error("`{0}` cannot name a QP backend: use ASCII letters, digits, `_`, `-` or `.`")]
    InvalidName(String),
}

/// What a name stands for: a QP backend (paired with the configured formulation) or a whole
/// structured MPC solver (which has its own form of the problem).
#[derive(Clone)]
enum Kind {
    Qp(Arc<dyn BackendFactory>),
    Structured(Arc<dyn SolverBuilder + Sync>),
}

#[derive(Clone)]
struct Entry {
    name: String,
    kind: Kind,
}

/// QP backends and structured solvers by name, in registration order (the first is the
/// default). Cloning shares the factories.
///
/// A [`BackendRegistry`] maps names (the values of the `solver` parameter) to
/// [`BackendFactory`]s and [`SolverBuilder`]s, in registration order.
/// [`BackendRegistry::builtin`] holds the solvers compiled in — the structured `riccati`, then
/// the QP backends `activeset`, `clarabel`, `osqp`, each behind its cargo feature, in that
/// order — and a user's backend is added with [`register`](BackendRegistry::register) (a type
/// implementing [`QpBackend`], whose `setup` is in the trait) or
/// [`register_factory`](BackendRegistry::register_factory) (an object or closure, for a
/// backend that needs state of its own to be built). The registry is itself a
/// [`SolverBuilder`]: hand it to
/// [`MpcController::set_solver_builder`](crate::MpcController::set_solver_builder) and the
/// controller builds its QP formulation with the backend the configuration names.
///
/// At configure, the name is resolved ([`resolve`](BackendRegistry::resolve)):
///
/// - empty (`solver: ""`, the parameter's default) → the first registered entry: with
///   [`builtin`](BackendRegistry::builtin), the first compiled-in one of riccati, activeset,
///   clarabel, osqp — so a build with only `--features clarabel` needs no `solver:` line;
/// - a registered name → that backend (`active_set` and `daqp` are accepted for `activeset`);
/// - a built-in name whose cargo feature is off → [`SolverError::Unavailable`], saying which
///   feature to enable and which backends are registered;
/// - any other name → [`ConfigError`] for the field `solver`, listing the registered names.
///
/// ```
/// use mpc_controller::backends::BackendRegistry;
/// use mpc_controller::MpcController;
/// use mpc_traits::qp::QpProblem;
/// use mpc_traits::solver::{QpSettings, QpSolver};
/// use mpc_traits::SolverError;
///
/// let mut backends = BackendRegistry::builtin();
/// // Any constructor from (problem, settings) can be registered by name; here a built-in one,
/// // a user's own backend would return its own type.
/// backends
///     .register_factory("mine", |p: &QpProblem, s: &QpSettings| {
///         BackendRegistry::builtin().setup(None, p, s)
///     })
///     .unwrap();
/// assert_eq!(backends.names().last(), Some(&"mine"));
/// let e = backends.resolve(Some("qpoases")).unwrap_err().to_string();
/// assert!(e.contains("`solver`") && e.contains("mine"), "{e}");
///
/// let mut c = MpcController::new();
/// c.set_solver_builder(Box::new(backends)).unwrap();
/// ```
#[derive(Clone, Default)]
pub struct BackendRegistry {
    entries: Vec<Entry>,
}

impl fmt::Debug for BackendRegistry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("BackendRegistry")
            .field("names", &self.names())
            .finish()
    }
}

impl BackendRegistry {
    /// A registry without any backend. No allocation.
    pub fn new() -> Self {
        Self::default()
    }

    /// Registers the backend type `B` under [`B::NAME`](QpBackend::NAME). Returns the
    /// registry for chaining; refused as [`register_factory`](Self::register_factory) refuses.
    pub fn register<B: QpBackend>(&mut self) -> Result<&mut Self, RegistryError> {
        self.register_factory(B::NAME, Typed::<B>(PhantomData))
    }

    /// Registers `factory` under `name`. The name must be new and spelled as a `solver`
    /// parameter value can be ([`is_backend_name`]): refused otherwise
    /// ([`RegistryError::InvalidName`], [`RegistryError::Duplicate`]), the registry unchanged.
    /// Returns the registry for chaining. Cost: a scan of the names registered; allocates
    /// the entry.
    pub fn register_factory(
        &mut self,
        name: &str,
        factory: impl BackendFactory + 'static,
    ) -> Result<&mut Self, RegistryError> {
        self.push(name, Kind::Qp(Arc::new(factory)))
    }

    /// Registers a whole structured MPC solver under `name`: `solver: <name>` then builds it
    /// with `builder` from the model and the configuration, instead of pairing a QP backend
    /// with the `formulation` (which such a solver ignores). The built-in `riccati` is one.
    /// Refused, and returns, as [`register_factory`](Self::register_factory).
    pub fn register_structured(
        &mut self,
        name: &str,
        builder: impl SolverBuilder + Sync + 'static,
    ) -> Result<&mut Self, RegistryError> {
        self.push(name, Kind::Structured(Arc::new(builder)))
    }

    fn push(&mut self, name: &str, kind: Kind) -> Result<&mut Self, RegistryError> {
        if !is_backend_name(name) {
            return Err(RegistryError::InvalidName(name.to_string()));
        }
        if self.contains(name) {
            return Err(RegistryError::Duplicate(name.to_string()));
        }
        self.entries.push(Entry {
            name: name.to_string(),
            kind,
        });
        Ok(self)
    }

    /// The registered names, in registration order (allocates the list).
    pub fn names(&self) -> Vec<&str> {
        self.entries.iter().map(|e| e.name.as_str()).collect()
    }

    /// True when `name` is registered (exactly; aliases are resolved by
    /// [`resolve`](Self::resolve)). A scan of the names; no allocation.
    pub fn contains(&self, name: &str) -> bool {
        self.entry(name).is_some()
    }

    /// The backend used when the configuration names none: the first registered.
    pub fn default_name(&self) -> Option<&str> {
        self.entries.first().map(|e| e.name.as_str())
    }

    fn entry(&self, name: &str) -> Option<&Entry> {
        self.entries.iter().find(|e| e.name == name)
    }

    fn listing(&self) -> String {
        match self.names().as_slice() {
            [] => "none".to_string(),
            names => names.join(", "),
        }
    }

    /// The registered name that the `solver` parameter `requested` selects (`None` = the
    /// default). Errors as in the [type docs](Self): a [`ConfigError`] for `solver` listing
    /// the registered names (also for `None` on an empty registry), or
    /// [`SolverError::Unavailable`] for a built-in backend whose cargo feature is off. A scan
    /// of the names; allocates only for an error.
    pub fn resolve(&self, requested: Option<&str>) -> Result<&str, ControllerError> {
        let Some(name) = requested else {
            return self.default_name().ok_or_else(|| {
                ConfigError::new(
                    "solver",
                    "no solver is registered: enable a solver feature of mpc-controller \
                     (riccati, activeset, clarabel, osqp) or register one (BackendRegistry::register)",
                )
                .into()
            });
        };
        if let Some(e) = self.entry(name) {
            return Ok(&e.name);
        }
        // The built-ins' other spellings (`active_set`, `daqp`), and the feature to enable
        // for a built-in that is not compiled in.
        if let Some(kind) = builtin_kind(name) {
            if let Some(e) = self.entry(kind.name()) {
                return Ok(&e.name);
            }
            if !is_available(kind) {
                return Err(SolverError::Unavailable(format!(
                    "solver `{0}` is not available in this build (cargo feature `{0}` of \
                     mpc-controller); registered: {1}",
                    kind.name(),
                    self.listing()
                ))
                .into());
            }
        }
        Err(ConfigError::new(
            "solver",
            format!(
                "unknown QP backend `{name}`; registered: {} (empty = the first)",
                self.listing()
            ),
        )
        .into())
    }

    /// Sets up the backend `requested` selects ([`resolve`](Self::resolve)) for `problem`.
    /// A name that does not resolve, or names a structured solver, is
    /// [`SolverError::Unavailable`] with the reason; a setup failure is the backend's error.
    /// Allocates what the backend's setup allocates (configure time).
    pub fn setup(
        &self,
        requested: Option<&str>,
        problem: &QpProblem,
        settings: &QpSettings,
    ) -> Result<Box<dyn QpSolver>, SolverError> {
        let factory = self.factory(requested).map_err(|e| match e {
            ControllerError::Solver(s) => s,
            other => SolverError::Unavailable(other.to_string()),
        })?;
        factory.setup(problem, settings)
    }

    fn factory(&self, requested: Option<&str>) -> Result<&dyn BackendFactory, ControllerError> {
        match self.kind_of(requested)? {
            (_, Kind::Qp(f)) => Ok(f.as_ref()),
            (name, Kind::Structured(_)) => Err(SolverError::Unavailable(format!(
                "solver `{name}` is a structured MPC solver, not a QP backend: it builds from the model and the configuration (SolverBuilder), not from a QpProblem"
            ))
            .into()),
        }
    }

    /// The registered name `requested` resolves to, and what it stands for.
    fn kind_of(&self, requested: Option<&str>) -> Result<(&str, &Kind), ControllerError> {
        let name = self.resolve(requested)?;
        let entry = self.entry(name).expect("resolve returns registered names");
        Ok((&entry.name, &entry.kind))
    }
}

/// The entry `solver` names: a structured solver builds itself; a QP backend is paired with
/// the formulation named by `formulation` ([`QpMpc`]), reference preview as configured, after
/// the memory budget ([`budget::check`]) of this registry's entry.
impl SolverBuilder for BackendRegistry {
    fn build(
        &self,
        model: Arc<dyn ModelBase>,
        config: &MpcConfig,
    ) -> Result<Box<dyn MpcSolver>, ControllerError> {
        let (name, factory) = match self.kind_of(config.solver.as_deref())? {
            (name, Kind::Qp(f)) => (name, f.as_ref()),
            (_, Kind::Structured(builder)) => return builder.build(model, config),
        };
        // Refuse what would not fit before allocating it (`max_solver_memory_mb`).
        budget::check(config, name, model.nx(), model.nu())?;
        // The first prediction interval is the control period (docs/formulation.md).
        let grid = PredictionGrid::with_first_interval(config.first_interval_steps())?;
        let setup = |p: &QpProblem| factory.setup(p, &config.qp);
        let built = if config.prediction_model.is_time_varying() {
            QpMpc::time_varying(model, &config.spec, config.formulation, grid, setup)
        } else {
            QpMpc::on_grid(model, &config.spec, config.formulation, grid, setup)
        };
        let mut mpc = built?;
        mpc.set_reference_preview(config.reference_preview);
        Ok(Box::new(mpc))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refuse(_: &QpProblem, _: &QpSettings) -> Result<Box<dyn QpSolver>, SolverError> {
        Err(SolverError::InvalidData("test factory".into()))
    }

    #[test]
    fn names_are_unique_and_spelled_as_parameters() {
        let mut r = BackendRegistry::new();
        assert!(r.default_name().is_none());
        r.register_factory("first", refuse).unwrap();
        r.register_factory("second", refuse).unwrap();
        assert_eq!(
            r.register_factory("first", refuse).unwrap_err(),
            RegistryError::Duplicate("first".into())
        );
        assert_eq!(
            r.register_factory("two words", refuse).unwrap_err(),
            RegistryError::InvalidName("two words".into())
        );
        assert_eq!(r.names(), ["first", "second"]);
        assert_eq!(r.default_name(), Some("first"));
        assert_eq!(r.resolve(None).unwrap(), "first");
        assert_eq!(r.resolve(Some("second")).unwrap(), "second");
    }

    #[test]
    fn an_unknown_name_is_a_config_error_listing_the_registered_names() {
        let mut r = BackendRegistry::new();
        match r.resolve(None).unwrap_err() {
            ControllerError::Config(e) => assert_eq!(e.field, "solver"),
            e => panic!("{e}"),
        }
        r.register_factory("mine", refuse).unwrap();
        match r.resolve(Some("qpoases")).unwrap_err() {
            ControllerError::Config(e) => {
                assert_eq!(e.field, "solver");
                assert!(
                    e.message.contains("qpoases") && e.message.contains("mine"),
                    "{e}"
                );
            }
            e => panic!("{e}"),
        }
    }
}
