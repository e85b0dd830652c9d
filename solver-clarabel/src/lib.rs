//! Clarabel (pure Rust interior point) backend for the MPC QP solver trait.
#![warn(missing_docs)]
