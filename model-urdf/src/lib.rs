//! URDF to rigid-body dynamics, linearisation and zero-order-hold discrete LTI models.
#![warn(missing_docs)]
