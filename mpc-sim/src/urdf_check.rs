//! The controller configuration checked against the arm's URDF before a run: the bounds of an
//! [`MpcConfig`] handed to `model_urdf`'s [`check_bounds`], so every mismatch (unknown joints,
//! bounds beyond the URDF limits, an infeasible initial state) is a [`Finding`] naming the
//! parameter.

use model_urdf::validate::{check_bounds, BoundsCheck, Finding};
use model_urdf::Chain;
use mpc_config::config::MpcConfig;

/// [`check_bounds`] for `cfg`'s joints, state and input bounds, soft state indices and
/// `initial_state` (if it has one), against `chain`'s limits. Errors and warnings alike; a
/// run refuses a configuration with an error among them.
pub fn check_config(chain: &Chain, cfg: &MpcConfig) -> Vec<Finding> {
    check_bounds(
        chain,
        &BoundsCheck {
            joints: &cfg.joints,
            state_lower: &cfg.spec.state_lower,
            state_upper: &cfg.spec.state_upper,
            input_lower: &cfg.spec.input_lower,
            input_upper: &cfg.spec.input_upper,
            soft_state_indices: &cfg.spec.soft_indices,
            initial_state: cfg.initial_state.as_deref(),
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_urdf::validate::Severity;

    #[test]
    fn an_mpc_config_is_checked_against_the_urdf() {
        let yaml = "joints: [joint1, joint2]\n\
                    Q_diag: [100.0, 1.0, 100.0, 1.0]\nR_diag: [0.1, 0.1]\n\
                    state_lower: [-3.1, -5.0, -3.1, -5.0]\nstate_upper: [3.1, 5.0, 3.1, 5.0]\n\
                    velocity_indices: [1, 3]\n\
                    input_lower: [-3.0, -3.0]\ninput_upper: [4.0, 3.0]\n";
        let cfg = MpcConfig::from_yaml_str(yaml, None).unwrap();
        let chain = Chain::from_urdf_str(crate::RRBOT_URDF_FOR_TESTS).unwrap();
        let f = check_config(&chain, &cfg);
        let errors: Vec<&str> = f
            .iter()
            .filter(|f| f.severity == Severity::Error)
            .map(|f| f.field.as_str())
            .collect();
        assert_eq!(errors, ["input_upper[0]"], "{f:?}");
    }
}
