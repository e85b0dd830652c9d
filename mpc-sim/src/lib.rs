//! # mpc-sim
//!
//! The closed loop of any serial arm described by a URDF, without a robot: the nonlinear
//! plant behind emulated ros2_control hardware, the MPC controller updated by a simulated
//! controller manager, a reference, a recording and its report. The `mpc-sim` binary runs it
//! for any arm `model-urdf` reads (UR5, xArm7, Kinova, Z1, Panda with its mimic finger, a
//! Talos arm through `tip_link`, …); the `rrbot` demo is one preset of the same machinery.
//!
//! ```
//! use model_urdf::RigidBodyModel;
//! use mpc_sim::arm::arm_robot;
//! use mpc_sim::scenario::{Overrides, Scenario};
//! use mpc_sim::sim::Simulation;
//! # let urdf = include_str!("../../rrbot/description/rrbot.urdf");
//! // let urdf = std::fs::read_to_string("ur5_robot.urdf")?;
//! let robot = arm_robot(RigidBodyModel::from_urdf_str(urdf).unwrap()).unwrap().shared();
//! // The arm's defaults: start at mid-range, track a 0.3 rad, 0.25 Hz sine on every joint.
//! let over = Overrides { duration: Some(0.05), ..Default::default() };
//! let scenario = Scenario::defaults(&robot, "demo", &over).unwrap();
//! let mut sim = Simulation::new(scenario).unwrap();
//! let summary = sim.run(false, None).unwrap();
//! assert_eq!(summary.cycles, 5); // 50 ms at 100 Hz
//! assert!(summary.all_finite);
//! ```
//!
//! The pieces, one module each:
//!
//! - [`plant`]: the nonlinear rigid-body dynamics from the URDF, RK4 with substeps sized to
//!   the joint damping's stiffness (xArm7's last joint damps at ~1.5·10⁴ s⁻¹, beyond plain RK4
//!   at 1 ms), effort saturated at the URDF limit, joint stops at the URDF position limits;
//! - [`joint_stops`]: the inelastic contact at a stop, resolved through the mass matrix;
//! - [`hardware`]: a simulated ros2_control `SystemInterface` around the plant;
//! - [`manager`]: a controller-manager-shaped loop, read → `update()` → write;
//! - [`robot`]: a preset — the robot's model and the defaults its scenarios start from;
//! - [`arm`]: the defaults of any serial arm from its URDF (reference, weights, limits);
//! - [`scenario`]: a YAML scenario (ros2_control parameter file plus a `sim:` section) over
//!   a robot's defaults, the `sim:` section's settings in [`settings`];
//! - [`realism`]: what the plant has and the model lacks (heavier links, a payload,
//!   friction, a disturbance) and what the sensors do (delay, quantisation, noise);
//! - [`robust`]: the built-in `robust` scenario of every arm, on such a plant;
//! - [`prediction`]: the controller's prediction model, linearised from the same URDF;
//! - [`reference`](mod@reference): the sine reference, as a setpoint or a preview;
//! - [`sim`]: the closed loop on one simulated clock, optionally paced to the wall clock,
//!   with [`Attachments`](sim::Attachments): a stage-terms provider and a hook before each
//!   update;
//! - [`task`]: the task-space scenarios `cartesian`, `obstacle`, `table`, `self_collision` (a
//!   tool path through mpc-task's outputs, mpc-collision's rows, a Cartesian row; a joint
//!   fold against self-collision rows) and their measurement;
//! - [`record`]: the run log and the rosbag2 folder it becomes;
//! - `output` (feature `report`, part of `cli`): a run's folder: bag, scenario, metrics table
//!   and plots (mpc-report);
//! - [`effective`]: the scenario in effect as YAML (for a run from a robot's defaults);
//! - `bench` (feature `cli`): alternating A/B closed-loop runs of variants, side by side;
//! - [`solve`]: one MPC cycle outside the loop, as JSON;
//! - [`trajectory`](mod@trajectory): planned joint trajectories (quintic waypoints, replaced,
//!   cancelled) handed to the controller as a planner hands them, and the PID baselines on the
//!   same plant;
//! - [`urdf_check`]: the controller configuration checked against the URDF's limits;
//! - `model_cmd` (feature `cli`): `model`: a URDF's dynamics, linearisation and damping
//!   stiffness at one operating point, as JSON;
//! - `cli` (feature `cli`): the subcommands both binaries share.
//!
//! Without features the crate is the library alone: the plant, the loop, scenarios and the
//! recording, without clap, indicatif, serde_json or mpc-report (plotters). Feature `report`
//! adds `output` and mpc-report (a run folder as the CLI writes it, for a library caller such
//! as the Python package); feature `cli` adds it and the command line: the `mpc-sim` binary
//! (`cargo install mpc-sim --features cli`, `cargo run -p mpc-sim --features cli -- …`) and
//! the modules it runs on.
//!
//! ## The command line
//!
//! ```text
//! mpc-sim sim    --urdf FILE [--tip-link LINK] [--lock JOINT=POS]... [--config SCENARIO.yaml]
//!                [--scenario robust|cartesian|obstacle|table|self_collision]
//!                [--solver B] [--formulation F] [--prediction-model fixed|at_state|along_plan]
//!                [--duration S] [--rate HZ] [--amplitude RAD] [--frequency HZ]
//!                [--initial-state ...] [--out DIR] [--realtime [--rt-priority P]] [--no-plots]
//! mpc-sim bench  --urdf FILE [...] [--configs A.yaml,B.yaml] [--prediction-models fixed,...]
//!                [--solvers ... | --scenario-solver] [--formulations ...] [--rates ...]
//!                [--runs N] [--duration S]
//! mpc-sim report --bags DIR... [--plot OUT] [--markdown] [--max-failed-rate F]
//! mpc-sim solve  --urdf FILE [...] [--config FILE] [--x0 ...] [--reference ...] [--u-prev ...]
//! mpc-sim model  --urdf FILE [--tip-link LINK] [--q ...] [--qd ...] [--u ...] [--dt S]
//! mpc-sim trajectory --urdf FILE [--config SCENARIO.yaml] [--rate HZ] [--prediction-model K]
//!                [--waypoints N] [--amplitude-scale F] [--min-segment S] [--no-cancel]
//!                [--compare [--bandwidth HZ]] [--out DIR]
//! ```
//!
//! ## Dependencies
//!
//! model-urdf (dynamics, limits, linearisation), mpc-traits / mpc-config / mpc-diagnostics
//! (vocabulary, configuration, diagnostics layout), mpc-controller (the controller the
//! manager drives), mpc-task (the tool-pose outputs and Cartesian rows of the task
//! scenarios), mpc-collision (their link capsules, obstacle and collision rows), mpc-rosbag
//! (bags), nalgebra (matrices), thiserror (errors naming what is wrong); serde and
//! serde_norway for scenario files; with feature `report`, mpc-report (tables, plots); with
//! feature `cli`, also serde_json for JSON output, clap and indicatif for the command lines.
// docs.rs (`--cfg docsrs`, nightly): badges naming the cargo feature each gated item needs.
#![cfg_attr(docsrs, feature(doc_cfg))]
#![warn(missing_docs)]
#![forbid(unsafe_code)]
// Index loops mirror the math (joint i, step k).
#![allow(clippy::needless_range_loop)]

pub mod arm;
mod attachments;
#[cfg(feature = "cli")]
pub mod bench;
#[cfg(feature = "cli")]
pub mod cli;
pub mod effective;
mod error;
pub mod hardware;
pub mod joint_stops;
pub mod manager;
#[cfg(feature = "cli")]
pub mod model_cmd;
#[cfg(feature = "report")]
pub mod output;
pub mod plant;
pub mod prediction;
pub mod realism;
pub mod record;
pub mod reference;
pub mod robot;
pub mod robust;
pub mod scenario;
pub mod settings;
pub mod sim;
pub mod solve;
pub mod task;
mod task_settings;
pub mod trajectory;
pub mod urdf_check;

/// The RRBot description, for the unit tests of the moved modules (the demo crate owns it).
#[cfg(test)]
pub(crate) const RRBOT_URDF_FOR_TESTS: &str = include_str!("../../rrbot/description/rrbot.urdf");

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
