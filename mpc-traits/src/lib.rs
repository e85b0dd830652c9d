//! Shared vocabulary of the MPC framework: models, QP problems, solver trait, configuration, diagnostics, errors.
#![warn(missing_docs)]
