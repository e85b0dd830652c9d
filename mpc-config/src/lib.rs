//! # mpc-config
//!
//! How an MPC controller is configured, apart from what it computes:
//!
//! - [`params`]: the ROS 2–style parameter table (names, types, defaults, descriptions, which
//!   ones hot-reload), typed values, and YAML loading (flat, or ros2_control's
//!   `<controller_name>: ros__parameters: {…}` form);
//! - [`config`]: the typed, validated [`MpcConfig`](config::MpcConfig) built from those
//!   parameters — model, [`MpcSpec`](mpc_traits::mpc::MpcSpec), solver settings, loop timing;
//! - [`estimator`]: the state estimator's section (`estimator`, `disturbance`, the noise
//!   covariances);
//! - [`trajectory`]: the joint-trajectory settings.
//!
//! Everything here is setup time (reading and validating allocate), and every refusal is a
//! [`ConfigError`](mpc_traits::error::ConfigError) naming the parameter (with its index for
//! a list entry).
//!
//! It sits directly above `mpc-traits` (the vocabulary it validates into) so that the core
//! model / QP / solver types carry no YAML parser, and a user who builds an `MpcSpec` in code
//! never links one.
//!
//! ```
//! use mpc_config::config::MpcConfig;
//! use mpc_traits::model::ModelBase;
//! let cfg = MpcConfig::from_yaml_str(
//!     "A_data: [1.0, 0.1, 0.0, 1.0]\nB_data: [0.005, 0.1]\n\
//!      Q_diag: [1.0, 0.1]\nR_diag: [0.01]\ninput_lower: [-1]\ninput_upper: [1]\n",
//!     None,
//! ).unwrap();
//! let model = cfg.model.unwrap();
//! assert_eq!((model.nx(), model.nu()), (2, 1));
//! ```
#![warn(missing_docs)]

pub mod config;
pub mod estimator;
mod general;
pub mod params;
pub mod trajectory;

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
