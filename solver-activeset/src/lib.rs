//! Native dense dual active-set QP solver (Goldfarb-Idnani family), hot-started and allocation-free.
#![warn(missing_docs)]

mod backend;
mod info;
mod ldl;
mod linalg;
mod problem;
mod rows;
mod settings;
mod solver;
mod transform;
mod working_set;
mod workspace;

pub use backend::{settings_from, ActiveSetSolver, DUAL_ACTIVE_THRESHOLD};
pub use info::{SolveInfo, SolverStatus, StartKind};
pub use problem::{DenseQp, ProblemError};
pub use settings::{Settings, SettingsError};
pub use solver::{Solver, SolverError};
pub use working_set::ActiveState;
