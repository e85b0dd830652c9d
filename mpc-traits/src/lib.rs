//! # mpc-traits
//!
//! The shared vocabulary of the MPC framework: what a model, a QP, a backend and an MPC solver
//! are. Every other crate depends on this one and on nothing above it:
//!
//! - [`model`]: the prediction model trait ([`model::ModelBase`])
//!   and the LTI / LTV models most users need;
//! - [`mpc`]: the MPC problem ([`mpc::MpcSpec`]: weights, bounds, horizon, terminal cost) with
//!   its exact cost convention, and the [`mpc::MpcSolver`] trait the controller talks to;
//! - [`terms`]: the general terms of the problem (output cost with full weights, general
//!   rows, terminal set, soft rows with their own penalties);
//! - [`qp`]: the QP a formulation hands to a backend ([`qp::QpProblem`], CSC matrices);
//! - [`pattern`]: which bounds are finite, fixed at setup and checked on every bound update;
//! - [`kkt`]: KKT residuals of a primal-dual point (backends' residuals, tests of the duals);
//! - [`solver`]: the backend trait ([`solver::QpSolver`]), its
//!   settings and its typed outcome ([`solver::SolverStatus`], kept apart from errors);
//! - [`error`]: error types that name what is wrong;
//! - `conformance` (feature `testing`): the contract every QP backend must meet, as checks its
//!   tests run, with the fixtures and the seeded RNG they use. Backend crates enable the
//!   feature in `[dev-dependencies]` only, so no release build links test code.
//!
//! The rest lives in rooms of its own: the parameter table and the YAML configuration in
//! `mpc-config`, the per-cycle diagnostics array in `mpc-diagnostics`.
//!
//! ```
//! use mpc_traits::model::{LtiModel, ModelBase};
//! let model = LtiModel::from_row_major(2, 1, &[1.0, 0.1, 0.0, 1.0], &[0.005, 0.1], None).unwrap();
//! assert_eq!((model.nx(), model.nu()), (2, 1));
//! ```
#![warn(missing_docs)]
// Index loops mirror the math (row i, column j, step k) in this numerical code.
#![allow(clippy::needless_range_loop)]

mod check;
#[cfg(feature = "testing")]
pub mod conformance;
pub mod error;
pub mod kkt;
pub mod model;
pub mod mpc;
pub mod pattern;
pub mod qp;
pub mod solver;
pub mod terms;

pub use error::{ConfigError, ModelError, SolverError};

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
