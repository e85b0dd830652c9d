//! The built-in solvers as this build has them: which are compiled in (their cargo features)
//! and how each QP backend stores the problem (for the memory budget). Names and aliases are
//! [`SolverKind`]'s ([`SolverKind::name`], [`SolverKind::parse`]), so that they are spelled in
//! one place.

use mpc_condense::footprint::BackendClass;
use mpc_config::config::{MpcConfig, SolverKind};

/// True when the built-in solver is compiled in (its cargo feature of this crate is on).
pub fn is_available(kind: SolverKind) -> bool {
    match kind {
        SolverKind::Riccati => cfg!(feature = "riccati"),
        SolverKind::ActiveSet => cfg!(feature = "activeset"),
        SolverKind::Clarabel => cfg!(feature = "clarabel"),
        SolverKind::Osqp => cfg!(feature = "osqp"),
    }
}

/// The built-in solvers compiled in, in default order (riccati, activeset, clarabel, osqp):
/// the entries of [`BackendRegistry::builtin`](super::BackendRegistry::builtin). Allocates the
/// list.
pub fn available() -> Vec<SolverKind> {
    SolverKind::ALL
        .into_iter()
        .filter(|k| is_available(*k))
        .collect()
}

/// The name of the built-in solver `config` selects: its `solver` as written, or when that is
/// empty the default (the first compiled in; allocates a small list to find it); `"none"` in a
/// build without any solver feature.
pub fn backend_name(config: &MpcConfig) -> &str {
    match &config.solver {
        Some(name) => name,
        None => available().first().map_or("none", |k| k.name()),
    }
}

/// The built-in solver a name stands for, aliases included (`daqp` → activeset); `None` for
/// any other name.
pub fn builtin_kind(name: &str) -> Option<SolverKind> {
    SolverKind::parse(name).ok()
}

/// How the built-in QP backend named `solver` stores and factors the QP; `None` for the
/// structured solver and for a backend this table does not know (only the formulation is then
/// counted).
pub fn backend_class(solver: &str) -> Option<BackendClass> {
    match builtin_kind(solver)? {
        SolverKind::Riccati => None,
        SolverKind::ActiveSet => Some(BackendClass::DenseActiveSet),
        SolverKind::Clarabel => Some(BackendClass::InteriorPoint),
        SolverKind::Osqp => Some(BackendClass::Admm),
    }
}
