//! # mpc-sim
//!
//! The closed loop of any serial arm described by a URDF, without a robot: the machinery the
//! `rrbot` demo runs on, for every arm `model-urdf` reads (UR5, xArm7, Kinova, Z1, Panda
//! with its mimic finger, a Talos arm through `tip_link`, …).
//!
//! - [`plant`]: the nonlinear rigid-body dynamics from the URDF, RK4 with substeps sized to
//!   the joint damping's stiffness (xArm7's last joint damps at ~1.5·10⁴ s⁻¹, beyond plain RK4
//!   at 1 ms), effort saturated at the URDF limit, joint stops at the URDF position limits;
//! - [`joint_stops`]: the inelastic contact at a stop, resolved through the mass matrix;
//! - [`hardware`]: a simulated ros2_control `SystemInterface` around the plant;
//! - [`manager`]: a controller-manager-shaped loop, read → `update()` → write;
//! - [`record`]: the run log and the rosbag2 folder it becomes;
//! - [`model_cmd`]: `mpc-sim model` (and `rrbot model`): a URDF's dynamics, linearisation and
//!   damping stiffness at one operating point, as JSON.
//!
//! The `mpc-sim` binary: `mpc-sim model --urdf FILE [--tip-link LINK] [--q ...] [--dt S]`.
//! (The closed loop `mpc-sim sim --urdf FILE` is not there yet: the scenario and loop
//! modules still live in `rrbot` and move here next.)
//!
//! ```
//! use model_urdf::RigidBodyModel;
//! use mpc_sim::plant::Plant;
//! # let urdf = include_str!("../../rrbot/description/rrbot.urdf");
//! let model = RigidBodyModel::from_urdf_str(urdf).unwrap();
//! let mut plant = Plant::new(model, 1e-3, &[0.0, 0.0], &[0.0, 0.0]).unwrap();
//! plant.set_effort(&[1.0, 0.0]).unwrap();
//! plant.advance().unwrap();
//! assert!(plant.velocity()[0].abs() > 0.0);
//! ```
//!
//! ## Dependencies
//!
//! model-urdf (dynamics, limits), mpc-controller (the controller the manager drives),
//! mpc-rosbag (bags), nalgebra (matrices), thiserror (errors naming what is wrong); clap,
//! serde and serde_json for the command line and its JSON output.
#![warn(missing_docs)]
#![forbid(unsafe_code)]
// Index loops mirror the math (joint i, step k).
#![allow(clippy::needless_range_loop)]

pub mod hardware;
pub mod joint_stops;
pub mod manager;
pub mod model_cmd;
pub mod plant;
pub mod record;

/// The RRBot description, for the unit tests of the moved modules (the demo crate owns it).
#[cfg(test)]
pub(crate) const RRBOT_URDF_FOR_TESTS: &str = include_str!("../../rrbot/description/rrbot.urdf");

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
