//! The built-in `robust` scenario of every arm ([`crate::arm`]): the arm's defaults on a plant
//! that is not the model, with the offset-free MPC — the RRBot's `robust` suite (links 20 %
//! heavier, 0.05 N·m Coulomb friction per joint, a 0.3 N·m step on the first joint at
//! t = 5 s, velocity noise σ = 0.01 rad/s) plus an unmodelled 2 kg payload on the last link.

/// The scenario's name.
pub const NAME: &str = "robust";

/// The payload on the last link (kg).
pub const PAYLOAD_KG: f64 = 2.0;

/// The `robust` scenario for an arm of `dof` joints (YAML over the arm's defaults).
pub fn arm_robust_scenario(dof: usize) -> String {
    let list = |v: f64| vec![format!("{v:e}"); dof].join(", ");
    let per_state = |q: f64, qd: f64| vec![format!("{q:e}, {qd:e}"); dof].join(", ");
    let mut step = vec!["0.0".to_string(); dof];
    if let Some(first) = step.first_mut() {
        *first = "0.3".into();
    }
    format!(
        "# `robust`: the arm's defaults on a plant 20 % heavier than its URDF, with a {PAYLOAD_KG} kg
# payload on the last link, 0.05 N m Coulomb friction per joint, a 0.3 N m step on the first
# joint at t = 5 s and velocity noise sigma = 0.01 rad/s; the controller estimates a constant
# effort per joint (estimator: kalman, disturbance: input).
mpc_controller:
  ros__parameters:
    estimator: kalman
    disturbance: input
    estimator_process_noise: [{process}]
    estimator_disturbance_noise: [{disturbance}]
    estimator_measurement_noise: [{measurement}]
sim:
  duration: 10.0
  plant:
    link_mass_scale: 1.2
    payload: {{ mass: {PAYLOAD_KG} }}
    coulomb_friction: [{coulomb}]
    disturbance: {{ effort: [{step}], start: 5.0 }}
  sensors:
    velocity_noise: 0.01
    seed: 1
",
        process = per_state(1e-10, 1e-6),
        disturbance = list(1e-3),
        measurement = per_state(1e-10, 1e-4),
        coulomb = list(0.05),
        step = step.join(", "),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lists_have_one_entry_per_joint_or_state() {
        let y = arm_robust_scenario(3);
        assert!(y.contains("coulomb_friction: [5e-2, 5e-2, 5e-2]"), "{y}");
        assert!(y.contains("effort: [0.3, 0.0, 0.0]"), "{y}");
        assert!(
            y.contains("estimator_measurement_noise: [1e-10, 1e-4, 1e-10, 1e-4, 1e-10, 1e-4]"),
            "{y}"
        );
    }
}
