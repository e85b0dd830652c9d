//! # rust-mpc: linear MPC for robots, shaped for ros2_control
//!
//! A framework for constrained trajectory tracking at 100 Hz – 1 kHz: a linear model
//! predictive controller with a ros2_control-shaped lifecycle, a native allocation-free QP
//! solver, models derived from a URDF, rosbag2 recording and a ROS 2 node over DDS. Every
//! cycle it solves
//!
//! ```text
//!   minimise   Σₖ (xₖ − rₖ)ᵀ Q (xₖ − rₖ) + uₖᵀ R uₖ + Δuₖᵀ S Δuₖ  (+ terminal cost, slack penalties)
//!   subject to xₖ₊₁ = Aₖ xₖ + Bₖ uₖ + cₖ,   input, input-rate and (soft) state bounds
//! ```
//!
//! over a horizon of N steps, applies `u₀`, and starts again from the next measured state.
//! The exact cost convention is in [`traits::mpc`]; how the problem becomes a QP in
//! [`condense`].
//!
//! This crate has no code of its own: it is the front page, and one dependency that brings
//! the framework's crates in under short names. Depend on the individual crates instead when
//! you want fewer dependencies (each is published on its own).
//!
//! ## Which crate to start from
//!
//! | you want to… | start from | here as |
//! |---|---|---|
//! | run MPC in your control loop (the ros2_control shape: `on_configure`, `on_activate`, `update`) | [`mpc-controller`](mpc_controller) | [`controller`], [`MpcController`] |
//! | read and validate the controller's parameters (YAML, the ROS 2-style table) | [`mpc-config`](mpc_config) | [`config`] |
//! | read the per-cycle diagnostics array the controller publishes | [`mpc-diagnostics`](mpc_diagnostics) | [`diagnostics`] |
//! | describe your robot's prediction model | [`ModelBase`] / [`LtiModel`] in [`mpc-traits`](mpc_traits) | [`traits`] |
//! | get that model from a URDF (dynamics, linearisation, exact ZOH) | [`model-urdf`](https://docs.rs/model-urdf) | `urdf` (feature `urdf`, default) |
//! | signed distances between link capsules, obstacles and each other, with normals and gradients, for collision rows | [`mpc-collision`](https://docs.rs/mpc-collision) | `collision` (feature) |
//! | task-space terms of a URDF arm: a frame's pose and twist as linearised outputs, Cartesian rows | [`mpc-task`](https://docs.rs/mpc-task) | `task` (feature `urdf`, default) |
//! | give the controller a URDF's model and a tool pose task, by the rule the C ABI, Python and the DDS node use | [`mpc-robot`](https://docs.rs/mpc-robot) | `robot` (feature `urdf`, default) |
//! | build and solve the QP yourself, outside the controller | [`mpc-condense`](mpc_condense) ([`condense::QpMpc`]) | [`condense`] |
//! | a QP backend, or write your own | [`QpSolver`]; [`solver-activeset`](solver_activeset), [`solver-clarabel`](solver_clarabel), [`solver-osqp`](https://docs.rs/solver-osqp) | [`activeset`], [`clarabel`], `osqp` (feature) |
//! | the default solver, built for long horizons and many joints: the structured solver (`solver: riccati`, cost linear in N) | [`MpcSolver`]; [`solver-riccati`](solver_riccati) | [`riccati`] |
//! | record and read rosbag2 bags | [`mpc-rosbag`](https://docs.rs/mpc-rosbag) | `rosbag` (feature) |
//! | metrics and plots from a recording | [`mpc-report`](https://docs.rs/mpc-report) | `report` (feature) |
//! | the controller as a ROS 2 node over DDS | [`mpc-ros2`](https://docs.rs/mpc-ros2) | `ros2` (feature) |
//! | the ROS 2 message types for bags and DDS | [`mpc-msgs`](https://docs.rs/mpc-msgs) | through `rosbag` |
//! | simulate any serial arm from its URDF in the loop | [`mpc-sim`](https://docs.rs/mpc-sim) | — |
//! | call the controller from C or C++ (the ros2_control plugin) | [`mpc-capi`](https://docs.rs/mpc-capi) and its header `mpc_capi.h` | — |
//! | see it all in closed loop on a simulated arm | the [`rrbot`](https://docs.rs/rrbot) demo (`cargo install rrbot`, then `rrbot sim`) | — |
//!
//! Dependencies flow one way: `mpc-traits` (the vocabulary) at the bottom, the formulations
//! and the backends on it, the controller on those, bags, reports, the ROS 2 node and the demo
//! at the top. A backend never knows the controller; the controller never knows which loop
//! calls it.
//!
//! ## Example: a double integrator under MPC
//!
//! A one-joint double integrator (`x = [position, velocity]`, `u = effort`, dt = 10 ms),
//! given as a model in code, tracking a setpoint under effort and effort-rate limits. The loop
//! below stands in for ros2_control's controller manager; the plant is the model itself.
//!
//! ```
//! use rust_mpc::nalgebra::dmatrix;
//! use rust_mpc::{LoanedInterfaces, LtiModel, MpcController, ReturnType};
//! use std::time::Duration;
//!
//! let dt = 0.01;
//! let model = LtiModel::linear(
//!     dmatrix![1.0, dt; 0.0, 1.0],
//!     dmatrix![0.5 * dt * dt; dt],
//! )?;
//!
//! let mut controller = MpcController::new();
//! controller.on_init()?; // declares every parameter with its default
//! controller.set_model(Box::new(model))?;
//! controller.load_parameters_yaml(
//!     r#"
//! mpc_controller:
//!   ros__parameters:
//!     joints: [joint1]
//!     solver: activeset
//!     prediction_horizon: 20
//!     Q_diag: [100.0, 1.0]
//!     R_diag: [0.1]
//!     input_lower: [-3.0]
//!     input_upper: [3.0]
//!     input_rate_lower: [-50.0]
//!     input_rate_upper: [50.0]
//! "#,
//!     None,
//! )?;
//! controller.on_configure()?; // validates, builds QP + backend, allocates everything
//!
//! let mut state = [0.0, 0.0];
//! controller.on_activate(&state, None)?; // holds the current state, u₋₁ = 0
//! controller.reference_writer().write(&[0.2, 0.0])?; // from any thread
//!
//! let mut effort = [0.0];
//! for _ in 0..200 {
//!     // One cycle: read the state interfaces, solve, write the command interfaces.
//!     let io = LoanedInterfaces { state: &state, command: &mut effort };
//!     let period = Duration::from_secs_f64(dt);
//!     assert_eq!(controller.update(Duration::ZERO, period, io), ReturnType::Ok);
//!     assert!(effort[0].abs() <= 3.0);
//!     let (q, v, u) = (state[0], state[1], effort[0]);
//!     state = [q + dt * v + 0.5 * dt * dt * u, v + dt * u];
//! }
//! assert!((state[0] - 0.2).abs() < 0.01, "settled at {}", state[0]);
//! // Self-describing per-cycle diagnostics (solve time, iterations, status, errors, …).
//! assert!(controller.diagnostics().is_some());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Cargo features
//!
//! | feature | brings in | default |
//! |---|---|---|
//! | `urdf` | [`model-urdf`](https://docs.rs/model-urdf) as `urdf`, [`mpc-task`](https://docs.rs/mpc-task) as `task`, [`mpc-robot`](https://docs.rs/mpc-robot) as `robot` | yes |
//! | `collision` | [`mpc-collision`](https://docs.rs/mpc-collision) as `collision` | no |
//! | `osqp` | [`solver-osqp`](https://docs.rs/solver-osqp) as `osqp`, and the controller's `solver: osqp` (builds OSQP 0.6 from C, needs CMake < 4) | no |
//! | `rosbag` | [`mpc-rosbag`](https://docs.rs/mpc-rosbag) as `rosbag` | no |
//! | `sqlite` | `rosbag`, reading rosbag2's sqlite3 storage too (compiles SQLite) | no |
//! | `report` | [`mpc-report`](https://docs.rs/mpc-report) as `report` (and `rosbag`) | no |
//! | `ros2` | [`mpc-ros2`](https://docs.rs/mpc-ros2) as `ros2` (a full DDS stack) | no |
//!
//! The controller's backends `activeset` and `clarabel` and the structured `riccati` are always
//! in (they are `mpc-controller`'s default features); depend on `mpc-controller` directly with
//! `default-features = false` to choose them one by one.
//!
//! ## The guide
//!
//! The repository's `docs/` folder is the guide: the formulation with its math
//! (`formulation.md`), the architecture and its seams (`architecture.md`), every parameter
//! (`configuration.md`), the diagnostics layout (`diagnostics.md`), tuning (`tuning.md`),
//! measured numbers (`benchmarks.md`) and the checklist for publishing a crate
//! (`publishing.md`). Each crate's own documentation starts with what it is for and a
//! runnable example.
#![cfg_attr(docsrs, feature(doc_cfg))]
#![warn(missing_docs)]

pub use mpc_condense as condense;
pub use mpc_config as config;
pub use mpc_controller as controller;
pub use mpc_diagnostics as diagnostics;
pub use mpc_traits as traits;
/// The matrix types of models and weights are nalgebra's.
pub use nalgebra;
pub use solver_activeset as activeset;
pub use solver_clarabel as clarabel;
pub use solver_riccati as riccati;

#[cfg(feature = "urdf")]
pub use model_urdf as urdf;
#[cfg(feature = "collision")]
pub use mpc_collision as collision;
#[cfg(feature = "report")]
pub use mpc_report as report;
#[cfg(feature = "urdf")]
pub use mpc_robot as robot;
#[cfg(feature = "ros2")]
pub use mpc_ros2 as ros2;
#[cfg(feature = "rosbag")]
pub use mpc_rosbag as rosbag;
#[cfg(feature = "urdf")]
pub use mpc_task as task;
#[cfg(feature = "osqp")]
pub use solver_osqp as osqp;

pub use mpc_controller::{LoanedInterfaces, MpcController, ReturnType};
pub use mpc_traits::model::{LtiModel, ModelBase};
pub use mpc_traits::mpc::{MpcSolver, MpcSpec};
pub use mpc_traits::solver::QpSolver;

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
