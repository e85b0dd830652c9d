//! # rrbot
//!
//! The RRBot demo: the MPC controller in closed loop with a nonlinear simulation of the
//! two-link arm, shaped like ros2_control, recorded as rosbag2 bags, with metrics tables and
//! plots, in one binary (`rrbot`, see `rrbot --help`).
//!
//! The closed loop is the generic one of [`mpc_sim`], shared with every other arm; the RRBot
//! is a preset of it. This crate holds what is the RRBot's own:
//!
//! - [`preset`]: the RRBot as a [`mpc_sim::robot::Robot`] — its embedded URDF
//!   ([`RRBOT_URDF`]), its `sim:` defaults, its built-in scenarios;
//! - [`scenario`]: those scenarios (`rrbot/config/*.yaml`, ros2_control parameter files plus
//!   a `sim:` section) by name, or the user's own file, over the preset;
//! - `live` (feature `dds`): the closed loop across processes over DDS, the controller as an
//!   `mpc-ros2` node and the simulated plant as its hardware;
//! - the `rrbot` command line.
//!
//! The machinery is mpc-sim's: [`mpc_sim::plant`], [`mpc_sim::sim`], [`mpc_sim::record`], …
//!
//! ```
//! use mpc_sim::sim::Simulation;
//! use mpc_sim::scenario::Overrides;
//! use rrbot::scenario::builtin;
//!
//! let over = Overrides { duration: Some(0.05), ..Default::default() };
//! let scenario = builtin("tracking", &over).unwrap();
//! let mut sim = Simulation::new(scenario).unwrap();
//! let summary = sim.run(false, None).unwrap();
//! assert_eq!(summary.cycles, 5); // 50 ms at 100 Hz
//! assert!(summary.all_finite);
//! ```
//!
//! ## The command line
//!
//! ```text
//! rrbot                      the `tracking` demo → ./rrbot-out/tracking-<timestamp>/
//! rrbot sim --scenario seed|hard-baseline|tracking|robust | --config FILE
//!           [--solver riccati|activeset|clarabel|osqp] [--formulation condensed|sparse]
//!           [--duration S] [--rate HZ] [--out DIR] [--realtime] [--no-plots]
//! rrbot report --bags DIR... [--plot OUT]   |   rrbot report --demo --plot OUT
//! rrbot bench [--scenarios ...] [--solvers ...] [--formulations ...] [--prediction-models ...]
//!             [--rates ...] [--runs N] [--duration S]
//! rrbot solve [--scenario NAME | --config FILE] [--x0 ...] [--reference ...] [--u-prev ...]
//! rrbot model [--urdf FILE] [--q ...] [--qd ...] [--u ...] [--dt ...]
//! rrbot live [--role both|hardware|controller] [--domain-id ID] [scenario options]
//!            (feature dds)
//! ```
//!
//! ## What the scenarios show
//!
//! `q = 0` is upright: the RRBot is an inverted double pendulum (open-loop poles at
//! +3.39 and +2.65 rad/s). With ±3 N·m joint 1 can hold itself only within ~±0.17 rad; the
//! 0.05 rad, 0.5 Hz sine on both joints needs about 2.5 N·m and 8 N·m/s on joint 1, within
//! the ±3 N·m and ±10 N·m/s limits.
//! `seed` (N = 20 at 10 ms, no terminal cost) does not keep the arm
//! up — it falls in the first seconds and the run goes on for its 65 s with every failed cycle
//! held and flagged. `tracking` (DARE terminal cost, preview, velocity-weighted) keeps it up
//! and tracks within 10 % of the amplitude. The URDF position limits (±π) are joint stops, as
//! in Gazebo: a falling arm ends up on them (counted as stop hits, largest |q| ≤ π).
//!
//! ## Dependencies
//!
//! mpc-sim (the closed loop, scenarios, outputs, the shared subcommands), model-urdf (the
//! RRBot's dynamics), mpc-report (`report --demo`), clap for the command line, serde_json
//! for `model`'s JSON; with `dds`, mpc-ros2, mpc-diagnostics, mpc-controller, thiserror and
//! ctrlc for `rrbot live`.
// docs.rs (`--cfg docsrs`, nightly): badges naming the cargo feature each gated item needs.
#![cfg_attr(docsrs, feature(doc_cfg))]
#![warn(missing_docs)]
#![forbid(unsafe_code)]
// Index loops mirror the math (joint i, step k).
#![allow(clippy::needless_range_loop)]

#[cfg(feature = "dds")]
pub mod live;
pub mod preset;
pub mod scenario;

/// The RRBot description (`rrbot/description/rrbot.urdf`), embedded.
pub const RRBOT_URDF: &str = include_str!("../description/rrbot.urdf");
