//! A controller's prediction model from a URDF string: what a controller built from a
//! `robot_description` (the C ABI, the Python package) needs at configure.
//!
//! The URDF is linearised at rest at `q₀` with the static-hold effort `u₀ = g(q₀)` and
//! discretised exactly (zero-order hold) at the configured `dt`:
//! `x_{k+1} = A_d x_k + B_d u_k + c_d`, with the state interleaved per joint
//! (`[q₁, q̇₁, q₂, q̇₂, …]`, the order of the state interfaces). The URDF's joint order must be
//! the `joints` parameter's order, so that the model's state matches the interfaces.
//!
//! A time-varying prediction model (`prediction_model: at_state | along_plan`) needs, besides
//! that model, the URDF's [`UrdfLinearizer`]: [`urdf_time_varying_model`] gives both from one
//! parse.

use crate::{DerivativeMethod, RigidBodyModel, UrdfLinearizer};
use mpc_traits::model::LtiModel;

/// Why the URDF gave no prediction model.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct UrdfModelError {
    /// The input at fault, as a controller names it: `robot_description` (the URDF refused,
    /// or no model at the point: the linearisation failed, a non-finite `linearize_at`
    /// included), `joints` (not the URDF's movable joints), `linearize_at` (not one position
    /// per joint), `dt` (the discretisation failed).
    pub field: &'static str,
    /// What is wrong, naming the field or the step that failed (`linearising the URDF: …`).
    pub message: String,
}

/// A URDF and the point its linearisation is taken at.
#[derive(Debug, Clone)]
pub struct UrdfModelSource {
    /// The URDF text (`robot_description`).
    pub urdf: String,
    /// Joint positions to linearise at; empty means all zero.
    pub linearize_at: Vec<f64>,
}

/// Builds the discrete affine model of `source` at step `dt`, checking that the URDF's joints
/// are `joints`, in that order (so an empty `joints` is always refused: a URDF without a
/// movable joint is refused as `robot_description`). Refusals are [`UrdfModelError`]s naming
/// the field. Allocates (parsing, linearisation, the exponential): a setup-time call, costing
/// what [`Chain::from_robot_with`](crate::Chain::from_robot_with),
/// [`RigidBodyModel::linearize`] and
/// [`ContinuousLinearization::discretize`](crate::ContinuousLinearization::discretize) cost.
pub fn urdf_prediction_model(
    source: &UrdfModelSource,
    joints: &[String],
    dt: f64,
) -> Result<LtiModel, UrdfModelError> {
    let robot = robot_with_joints(&source.urdf, joints)?;
    fixed_model(&robot, source, dt)
}

/// The fixed model of [`urdf_prediction_model`] and the URDF's allocation-free
/// [`UrdfLinearizer`], from one parse: what a time-varying prediction model
/// (`prediction_model: at_state | along_plan`) needs — the linearizer re-linearises every
/// stage each cycle, the fixed model is the first cycle's and the one a `dare` terminal weight
/// is computed for. Refuses what [`urdf_prediction_model`] refuses. Allocates (setup time).
pub fn urdf_time_varying_model(
    source: &UrdfModelSource,
    joints: &[String],
    dt: f64,
) -> Result<(LtiModel, UrdfLinearizer), UrdfModelError> {
    let robot = robot_with_joints(&source.urdf, joints)?;
    let model = fixed_model(&robot, source, dt)?;
    Ok((model, robot.linearizer()))
}

fn config(field: &'static str, message: String) -> UrdfModelError {
    UrdfModelError { field, message }
}

/// Parses `urdf` and checks its movable joints are `joints`, in that order.
fn robot_with_joints(urdf: &str, joints: &[String]) -> Result<RigidBodyModel, UrdfModelError> {
    let robot = RigidBodyModel::from_urdf_str(urdf).map_err(|e| {
        config(
            "robot_description",
            format!("robot_description (URDF): {e}"),
        )
    })?;
    let urdf_joints = robot.chain().joint_names();
    if urdf_joints != joints.iter().map(String::as_str).collect::<Vec<_>>() {
        return Err(config("joints", format!(
            "joints: the URDF's movable joints are {urdf_joints:?} (in chain order), the `joints` parameter lists {joints:?}; they must be the same, in the same order"
        )));
    }
    Ok(robot)
}

/// The robot linearised at `source.linearize_at` and discretised at `dt`.
fn fixed_model(
    robot: &RigidBodyModel,
    source: &UrdfModelSource,
    dt: f64,
) -> Result<LtiModel, UrdfModelError> {
    let q0 = if source.linearize_at.is_empty() {
        vec![0.0; robot.dof()]
    } else {
        source.linearize_at.clone()
    };
    if q0.len() != robot.dof() {
        return Err(config(
            "linearize_at",
            format!(
                "linearisation point: expected {} joint positions, got {}",
                robot.dof(),
                q0.len()
            ),
        ));
    }
    let lin = robot
        .linearize_static_hold(&q0, DerivativeMethod::Analytic)
        .map_err(|e| config("robot_description", format!("linearising the URDF: {e}")))?;
    let discrete = lin.discretize(dt).map_err(|e| {
        config(
            "dt",
            format!("discretising the URDF model at dt = {dt}: {e}"),
        )
    })?;
    discrete
        .to_lti_model()
        .map_err(|e| config("robot_description", format!("URDF model: {e}")))
}
