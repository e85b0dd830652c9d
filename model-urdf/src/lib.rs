//! URDF to rigid-body dynamics, linearisation and zero-order-hold discrete LTI models.
#![warn(missing_docs)]

pub mod chain;
mod cholesky;
pub mod derivatives;
pub mod dynamics;
pub mod error;
mod parse;
pub mod spatial;

pub use chain::{Chain, ChainJoint, JointDynamics, JointKind, JointLimits};
pub use dynamics::{CoulombFriction, DynamicsWorkspace, RigidBodyModel, STANDARD_GRAVITY};
pub use error::{DynamicsError, LinearizeError, UrdfError};
