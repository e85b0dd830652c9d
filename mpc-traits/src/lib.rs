//! # mpc-traits
//!
//! The shared vocabulary of the MPC framework. Every other crate depends on this one and on
//! nothing above it:
//!
//! - [`model`]: the prediction model trait ([`model::ModelBase`], the original's `ModelBase`)
//!   and the LTI / LTV models most users need;
//! - [`mpc`]: the MPC problem ([`mpc::MpcSpec`]: weights, bounds, horizon, terminal cost) with
//!   its exact cost convention, and the [`mpc::MpcSolver`] trait the controller talks to;
//! - [`qp`]: the QP a formulation hands to a backend ([`qp::QpProblem`], CSC matrices);
//! - [`pattern`]: which bounds are finite, fixed at setup and checked on every bound update;
//! - [`kkt`]: KKT residuals of a primal-dual point (backends' residuals, tests of the duals);
//! - [`solver`]: the backend trait ([`solver::QpSolver`], the original's `SolverBase`), its
//!   settings and its typed outcome ([`solver::SolverStatus`], kept apart from errors);
//! - [`params`] and [`config`]: the parameter table (names, defaults, descriptions, which ones
//!   hot-reload) and the validated configuration read from YAML;
//! - [`conformance`]: the contract every QP backend must meet, as checks backend tests run;
//! - [`diagnostics`]: the self-describing per-cycle diagnostics array;
//! - [`error`]: error types that name what is wrong.
//!
//! ```
//! use mpc_traits::{config::MpcConfig, model::ModelBase};
//! let cfg = MpcConfig::from_yaml_str(
//!     "A_data: [1.0, 0.1, 0.0, 1.0]\nB_data: [0.005, 0.1]\n\
//!      Q_diag: [1.0, 0.1]\nR_diag: [0.01]\ninput_lower: [-1]\ninput_upper: [1]\n",
//!     None,
//! ).unwrap();
//! let model = cfg.model.unwrap();
//! assert_eq!((model.nx(), model.nu()), (2, 1));
//! ```
#![warn(missing_docs)]
// Index loops mirror the math (row i, column j, step k) in this numerical code.
#![allow(clippy::needless_range_loop)]

pub mod config;
pub mod conformance;
pub mod diagnostics;
pub mod error;
pub mod kkt;
pub mod model;
pub mod mpc;
pub mod params;
pub mod pattern;
pub mod qp;
pub mod solver;

pub use error::{ConfigError, ModelError, SolverError};

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
