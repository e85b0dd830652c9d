//! # rrbot
//!
//! The RRBot demo: the MPC controller in closed loop with a nonlinear simulation of the
//! two-link arm, shaped like ros2_control, recorded as rosbag2 bags. What the original did
//! with Gazebo, `ros2 bag record` and a Python plotting script, in one binary (`rrbot`, see
//! `rrbot --help`).
//!
//! The pieces, one module each:
//!
//! - [`plant`]: the RRBot's rigid-body dynamics from its URDF (model-urdf), RK4 at 1 kHz,
//!   joint damping, gravity, effort saturated at the URDF limit, joint stops at the URDF
//!   position limits;
//! - [`hardware`]: a simulated ros2_control `SystemInterface` around the plant
//!   (`joint*/position`, `joint*/velocity` state interfaces, `joint*/effort` commands);
//! - [`manager`]: a controller-manager-shaped loop: read → `update()` → write;
//! - [`prediction`]: the controller's prediction model, linearised from the same URDF;
//! - [`scenario`]: named YAML scenarios (ros2_control parameter files plus a `sim:` section)
//!   shipped in the crate, or the user's own;
//! - [`reference`](mod@reference): the sine reference, as a setpoint or a preview over the horizon;
//! - [`sim`]: the closed loop on one simulated clock, optionally paced to the wall clock;
//! - [`record`]: the run log and the rosbag2 folder it becomes;
//! - [`output`]: a run's folder: bag, scenario, metrics table and plots (mpc-report);
//! - [`bench`](mod@bench): alternating A/B closed-loop benchmarks of backends × formulations × scenarios;
//! - [`solve`]: one MPC cycle outside the loop, as JSON;
//! - `live` (feature `dds`): the closed loop across processes over DDS, the controller as an
//!   `mpc-ros2` node and this crate's plant as its hardware.
//!
//! ```
//! use rrbot::scenario::{Overrides, Scenario};
//! use rrbot::sim::Simulation;
//!
//! let over = Overrides { duration: Some(0.05), ..Default::default() };
//! let scenario = Scenario::builtin("tracking", &over).unwrap();
//! let mut sim = Simulation::new(scenario).unwrap();
//! let summary = sim.run(false, None).unwrap();
//! assert_eq!(summary.cycles, 5); // 50 ms at 100 Hz
//! assert!(summary.all_finite);
//! ```
//!
//! ## The command line
//!
//! ```text
//! rrbot                                   the `tracking` demo → ./rrbot-out/tracking-<timestamp>/
//! rrbot sim --scenario seed|hard-baseline|tracking | --config FILE
//!           [--solver activeset|clarabel|osqp] [--formulation condensed|sparse]
//!           [--duration S] [--rate HZ] [--out DIR] [--realtime] [--no-plots]
//! rrbot report --bags DIR... [--plot OUT]   |   rrbot report --demo --plot OUT
//! rrbot bench [--scenarios ...] [--solvers ...] [--formulations ...] [--runs N] [--duration S]
//! rrbot solve [--scenario NAME | --config FILE] [--x0 ...] [--reference ...] [--u-prev ...]
//! rrbot model [--urdf FILE] [--q ...] [--qd ...] [--u ...] [--dt ...]
//! rrbot live [--role both|hardware|controller] [--domain-id ID] [scenario options]  (feature dds)
//! ```
//!
//! ## What the scenarios show
//!
//! `q = 0` is upright: the RRBot is an inverted double pendulum (open-loop poles at
//! +3.39 and +2.65 rad/s). With ±3 N·m joint 1 can hold itself only within ~±0.17 rad; the
//! 0.05 rad, 0.5 Hz sine needs about 2 N·m and 6 N·m/s of the ±10 N·m/s effort-rate limit.
//! `seed` (the original's settings: N = 20 at 10 ms, no terminal cost) does not keep the arm
//! up — it falls in the first seconds and the run goes on for its 65 s with every failed cycle
//! held and flagged. `tracking` (DARE terminal cost, preview, velocity-weighted) keeps it up
//! and tracks within 10 % of the amplitude. The URDF position limits (±π) are joint stops, as
//! in Gazebo: a falling arm ends up on them (counted as stop hits, largest |q| ≤ π).
//!
//! ## Dependencies
//!
//! model-urdf (dynamics, linearisation), mpc-traits (vocabulary), mpc-config (configuration),
//! mpc-diagnostics (diagnostics layout),
//! mpc-controller (the controller), mpc-rosbag (bags); clap and indicatif for the command
//! line; serde, serde_norway, serde_json for the scenario files and JSON output; thiserror
//! for errors that name what is wrong; nalgebra for the model matrices.
// docs.rs (`--cfg docsrs`, nightly): badges naming the cargo feature each gated item needs.
#![cfg_attr(docsrs, feature(doc_cfg))]
#![warn(missing_docs)]
#![forbid(unsafe_code)]
// Index loops mirror the math (joint i, step k).
#![allow(clippy::needless_range_loop)]

pub mod bench;
#[cfg(feature = "dds")]
pub mod live;
pub mod output;
pub mod prediction;
pub mod reference;
pub mod scenario;
pub mod sim;
pub mod solve;

// The generic closed-loop machinery lives in mpc-sim (shared with every other arm); the
// paths `rrbot::plant`, `rrbot::hardware`, … stay as they were.
pub use mpc_sim::{hardware, joint_stops, manager, plant, record};

/// The RRBot description (`rrbot/description/rrbot.urdf`), embedded.
pub const RRBOT_URDF: &str = include_str!("../description/rrbot.urdf");
