//! ros2_control-shaped MPC controller: lifecycle, real-time reference buffer, live retuning, diagnostics, fallback.
#![warn(missing_docs)]
