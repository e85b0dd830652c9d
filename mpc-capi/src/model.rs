//! The prediction model from a URDF string, built at configure.
//!
//! The URDF is linearised at rest at `q₀` with the static-hold effort `u₀ = g(q₀)` and
//! discretised exactly (zero-order hold) at the configured `dt`:
//! `x_{k+1} = A_d x_k + B_d u_k + c_d`, with the state interleaved per joint
//! (`[q₁, q̇₁, q₂, q̇₂, …]`, the order of the state interfaces). The URDF's joint order must be
//! the `joints` parameter's order, so that the model's state matches the interfaces.

use model_urdf::{DerivativeMethod, RigidBodyModel};
use mpc_traits::model::LtiModel;

/// Why the URDF gave no prediction model; the message names the parameter or the URDF element.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UrdfModelError(pub String);

impl std::fmt::Display for UrdfModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UrdfModelError {}

/// A URDF and the point its linearisation is taken at.
#[derive(Debug, Clone)]
pub struct UrdfModelSource {
    /// The URDF text (`robot_description`).
    pub urdf: String,
    /// Joint positions to linearise at; empty means all zero.
    pub linearize_at: Vec<f64>,
}

/// Builds the discrete affine model of `source` at step `dt`, checking that the URDF's joints
/// are `joints`, in that order.
pub fn urdf_prediction_model(
    source: &UrdfModelSource,
    joints: &[String],
    dt: f64,
) -> Result<LtiModel, UrdfModelError> {
    let config = UrdfModelError;
    let robot = RigidBodyModel::from_urdf_str(&source.urdf)
        .map_err(|e| config(format!("robot_description (URDF): {e}")))?;
    let urdf_joints = robot.chain().joint_names();
    if urdf_joints != joints.iter().map(String::as_str).collect::<Vec<_>>() {
        return Err(config(format!(
            "joints: the URDF's movable joints are {urdf_joints:?} (in chain order), the `joints` parameter lists {joints:?}; they must be the same, in the same order"
        )));
    }
    let q0 = if source.linearize_at.is_empty() {
        vec![0.0; robot.dof()]
    } else {
        source.linearize_at.clone()
    };
    if q0.len() != robot.dof() {
        return Err(config(format!(
            "linearisation point: expected {} joint positions, got {}",
            robot.dof(),
            q0.len()
        )));
    }
    let lin = robot
        .linearize_static_hold(&q0, DerivativeMethod::Analytic)
        .map_err(|e| config(format!("linearising the URDF: {e}")))?;
    let discrete = lin
        .discretize(dt)
        .map_err(|e| config(format!("discretising the URDF model at dt = {dt}: {e}")))?;
    discrete
        .to_lti_model()
        .map_err(|e| config(format!("URDF model: {e}")))
}
