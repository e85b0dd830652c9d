//! From configuration to an [`MpcSolver`](mpc_traits::mpc::MpcSolver): the [`SolverBuilder`]
//! seam, the registry of backends by name ([`BackendRegistry`], open to user code), its
//! built-in contents and the default builder, and configure's memory [`budget`].
//!
//! Two seams, from narrow to wide:
//!
//! - **a QP backend** of your own (a type implementing
//!   [`QpSolver`](mpc_traits::solver::QpSolver) and
//!   [`QpBackend`](mpc_traits::solver::QpBackend), whose `setup` builds it from a `QpProblem`
//!   and `QpSettings`; or any [`BackendFactory`]): register it by name in a
//!   [`BackendRegistry`] and hand the registry to
//!   [`MpcController::set_solver_builder`](crate::MpcController::set_solver_builder); the
//!   `solver` parameter then selects it like a built-in one, with either formulation;
//! - **a whole [`MpcSolver`](mpc_traits::mpc::MpcSolver)** that is not a QP formulation (an
//!   OCP-structured solver, a test double): implement [`SolverBuilder`] (or pass a closure)
//!   and hand it to the same call, or register it by name with
//!   [`BackendRegistry::register_structured`]; the controller does not change.
//!
//! The built-in solvers are cargo features of this crate: `riccati` (default, the structured
//! solver), `activeset` (default), `clarabel` (default), `osqp` (off; needs CMake). A `solver`
//! left empty selects the first compiled in, in that order; naming one that is not compiled
//! in is [`SolverError::Unavailable`](mpc_traits::SolverError::Unavailable), reported by
//! `on_configure`; naming one that is not registered is a configuration error for `solver`
//! listing the registered names.
//!
//! The files, each importing only those listed before it: `builder` (the trait), `catalog`
//! (which built-ins this build has, by [`SolverKind`](mpc_config::config::SolverKind)'s
//! names), [`budget`], `registry` ([`BackendRegistry`], [`BackendFactory`]), `builtin`
//! ([`BackendRegistry::builtin`], [`DefaultSolverBuilder`]).

pub mod budget;
mod builder;
mod builtin;
mod catalog;
mod registry;

pub use builder::SolverBuilder;
pub use builtin::{qp_backend, DefaultSolverBuilder};
pub use catalog::{available, backend_name, is_available};
pub use registry::{BackendFactory, BackendRegistry, RegistryError};
