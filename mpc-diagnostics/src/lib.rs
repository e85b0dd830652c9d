//! # mpc-diagnostics
//!
//! The diagnostics array the controller publishes every cycle, in one place for its writer (the
//! controller) and its readers (the report, the DDS node, bag tools): the [`layout`] of the
//! array, [`Diagnostics`] (preallocated once, refilled in place each cycle) and
//! [`DiagnosticsLayout::from_array`], which checks a received array against its own header.
//!
//! Why a crate of its own and not part of the configuration crate: the array is the controller's
//! *output*, a wire format read by tools that know nothing of models, solvers or YAML. Kept
//! here with no dependency but `thiserror`, a reader (e.g. `mpc-report`) cannot drift from the
//! writer and does not link what it does not use.
//!
//! ```
//! use mpc_diagnostics::{Diagnostics, DiagnosticsLayout, TailField};
//! let mut d = Diagnostics::new(4, 2);
//! d.set_solver(12.5, 7, true);
//! d.set(TailField::Objective, 0.25);
//! let received = d.as_slice().to_vec(); // e.g. the data of a Float64MultiArray
//! let layout = DiagnosticsLayout::from_array(&received).unwrap();
//! assert_eq!(layout.len(), 34);
//! assert_eq!(received[layout.tail(TailField::Objective)], 0.25);
//! ```
#![warn(missing_docs)]

pub mod error;
pub mod layout;

pub use error::DiagnosticsError;
pub use layout::{Diagnostics, DiagnosticsLayout, TailField, SLACK_ACTIVE_THRESHOLD};

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
