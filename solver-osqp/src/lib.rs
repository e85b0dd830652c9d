//! OSQP (ADMM) backend for the MPC QP solver trait.
#![warn(missing_docs)]
