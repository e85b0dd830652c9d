//! The controller's prediction model, derived from the same URDF as the plant: linearised at
//! rest at `q₀` with the static-hold effort `u₀ = g(q₀)`, discretised exactly (zero-order
//! hold) at the controller's `dt`:
//!
//! ```text
//! x_{k+1} = A_d x_k + B_d u_k + c_d
//! ```
//!
//! in absolute coordinates, `c_d = Γ (f₀ − A_c x₀ − B_c u₀)` (`Γ = ∫₀^dt e^{A_c s} ds`,
//! `f₀ = 0` at a static hold). With `affine: false` the model is `A_d, B_d` alone (`c_d`
//! dropped). `c_d` is zero when the operating point is the origin with `g(q₀) = 0` (the
//! RRBot upright at rest); elsewhere it carries the operating point's offset and gravity
//! hold, which a model without it gets wrong.
//!
//! That is [`PredictionModel::Fixed`](crate::settings::PredictionModel::Fixed). The
//! time-varying kinds (`at_state`, `along_plan`: re-linearised every cycle from the URDF by
//! `model_urdf::UrdfLinearizer`, scenario key `sim.prediction_model.kind`,
//! `--prediction-model`) start from the same model and are given to the controller in one
//! place, [`crate::sim::configured_controller`].

use crate::settings::PredictionModelSettings;
use model_urdf::{DerivativeMethod, DiscreteLinearization, LinearizeError, RigidBodyModel};
use mpc_traits::model::LtiModel;
use nalgebra::DVector;

/// The discretised linearisation and the model handed to the controller.
#[derive(Debug, Clone)]
pub struct LinearizedModel {
    /// The full ZOH linearisation (with `c_d`).
    pub discrete: DiscreteLinearization,
    /// What the controller gets (without `c_d` when `affine` is off).
    pub model: LtiModel,
}

/// Builds the prediction model for `settings` at step `dt`: the static-hold linearisation
/// at `settings.linearize_at` (analytic derivatives) and its exact ZOH (whatever
/// `settings.kind`: the time-varying kinds start from it). Refuses what model-urdf's
/// linearisation and discretisation refuse ([`LinearizeError`]: a `linearize_at` of the
/// wrong length or not finite, a `dt` that is not finite and positive, a non-finite result).
/// Allocates (setup time): one matrix exponential of the `(3n + 1)`-square augmented matrix
/// for `n` joints.
pub fn prediction_model(
    robot: &RigidBodyModel,
    settings: &PredictionModelSettings,
    dt: f64,
) -> Result<LinearizedModel, LinearizeError> {
    let lin = robot.linearize_static_hold(&settings.linearize_at, DerivativeMethod::Analytic)?;
    let discrete = lin.discretize(dt)?;
    let model = if settings.affine {
        discrete.to_lti_model()?
    } else {
        LtiModel::new(
            discrete.a.clone(),
            discrete.b.clone(),
            DVector::zeros(discrete.a.nrows()),
        )?
    };
    Ok(LinearizedModel { discrete, model })
}
