//! The RRBot's scenarios: the generic [`mpc_sim::scenario`] with the RRBot
//! [preset](crate::preset) — its built-in scenarios ([`BUILTIN`]: `seed`, N = 20 at 10 ms
//! without a terminal cost, with which the upright arm falls; `hard-baseline`, the same with
//! hard velocity bounds; `tracking`, the framework's recommended setup; `robust`, `tracking`
//! on a heavier plant with friction, a step disturbance and velocity noise, with the
//! offset-free MPC) and its defaults.
//!
//! ```
//! use mpc_sim::scenario::Overrides;
//! use rrbot::scenario::builtin;
//! let s = builtin("tracking", &Overrides::default()).unwrap();
//! assert_eq!(s.config.spec.horizon, 20);
//! ```

use crate::preset::BUILTIN;
use mpc_sim::scenario::{Origin, Overrides, Scenario, ScenarioError};
use std::path::Path;

/// The names of the built-in scenarios, in [`BUILTIN`]'s order.
pub fn builtin_names() -> Vec<&'static str> {
    BUILTIN.iter().map(|(n, _)| *n).collect()
}

/// A built-in RRBot scenario by name; refuses an unknown name
/// ([`ScenarioError::Unknown`], listing the known ones) and what
/// [`Scenario::from_yaml_str`] refuses.
pub fn builtin(name: &str, overrides: &Overrides) -> Result<Scenario, ScenarioError> {
    Scenario::builtin(&crate::preset::robot(), name, overrides)
}

/// An RRBot scenario file; refuses an unreadable file ([`ScenarioError::Read`]) and what
/// [`Scenario::from_yaml_str`] refuses. The file must bring its controller section (the
/// preset has no default parameters).
pub fn from_file(path: &Path, overrides: &Overrides) -> Result<Scenario, ScenarioError> {
    Scenario::from_file(&crate::preset::robot(), path, overrides)
}

/// Parses and validates RRBot scenario YAML ([`Scenario::from_yaml_str`] over the preset,
/// refusing what it refuses).
pub fn from_yaml_str(
    name: &str,
    origin: Origin,
    text: &str,
    overrides: &Overrides,
) -> Result<Scenario, ScenarioError> {
    Scenario::from_yaml_str(&crate::preset::robot(), name, origin, text, overrides)
}

#[cfg(test)]
mod tests {
    use super::*;
    use mpc_config::config::SolverKind;

    #[test]
    fn builtins_load_with_the_documented_values() {
        let seed = builtin("seed", &Overrides::default()).unwrap();
        let c = &seed.config;
        assert_eq!(c.spec.horizon, 20);
        assert_eq!(c.dt, 0.01);
        assert_eq!(c.spec.weights.q, [100.0, 1.0, 100.0, 1.0]);
        assert_eq!(c.spec.weights.r, [0.1, 0.1]);
        assert_eq!(c.spec.weights.s, [1.0, 1.0]);
        assert_eq!(c.spec.state_upper, [3.10, 5.0, 3.10, 5.0]);
        assert_eq!(c.spec.soft_indices, [1, 3]);
        assert_eq!((c.spec.slack.rho1, c.spec.slack.rho2), (100.0, 10.0));
        assert_eq!(c.spec.input_upper, [3.0, 3.0]);
        assert!((c.spec.delta_upper[0] - 0.1).abs() < 1e-12); // 10 N m/s · 10 ms
        assert_eq!(seed.update_rate, 100.0);
        assert_eq!(seed.sim.duration, 65.0);
        assert_eq!(seed.cycles(), 6500);
        assert_eq!(seed.physics_steps_per_cycle(), 10);
        let hard = builtin("hard-baseline", &Overrides::default()).unwrap();
        assert!(hard.config.spec.soft_indices.is_empty());
        assert_eq!(hard.config.spec.weights, c.spec.weights);
        builtin("tracking", &Overrides::default()).unwrap();
    }

    #[test]
    fn unknown_names_and_bad_fields_are_named() {
        let e = builtin("sead", &Overrides::default()).unwrap_err();
        assert!(e.to_string().contains("unknown scenario `sead`"), "{e}");
        assert!(
            e.to_string().contains("seed, hard-baseline, tracking"),
            "{e}"
        );

        let base = BUILTIN[0].1;
        let load = |text: &str| {
            from_yaml_str(
                "t",
                Origin::Builtin("t".into()),
                text,
                &Overrides::default(),
            )
            .unwrap_err()
            .to_string()
        };
        let e = load(&base.replace("duration: 65.0", "duration: -1"));
        assert!(e.contains("`sim.duration`"), "{e}");
        let e = load(&base.replace("duration: 65.0", "durationn: 65.0"));
        assert!(e.contains("unknown field `durationn`"), "{e}");
        let e = load(&base.replace("Q_diag: [100.0, 1.0, 100.0, 1.0]", "Q_diag: [100.0, 1.0]"));
        assert!(e.contains("mpc_controller.ros__parameters."), "{e}");
        let e = load(&base.replace("update_rate: 100", "update_rate: 300"));
        assert!(e.contains("update_rate"), "{e}");
        let e = load(&base.replace("amplitude: [0.05, 0.05]", "amplitude: [0.05]"));
        assert!(e.contains("`sim.reference.amplitude`"), "{e}");
        let e = load("mpc_controller: [1, 2");
        assert!(e.contains("not valid YAML"), "{e}");
        let e = load(&format!("{base}\nextra: 1\n"));
        assert!(e.contains("`extra`"), "{e}");
    }

    #[test]
    fn overrides_apply() {
        let o = Overrides {
            solver: Some(SolverKind::Clarabel),
            duration: Some(2.0),
            rate: Some(1000.0),
            amplitude: Some(0.02),
            ..Default::default()
        };
        let s = builtin("tracking", &o).unwrap();
        assert_eq!(s.config.solver.as_deref(), Some("clarabel"));
        assert_eq!(s.cycles(), 2000);
        assert_eq!(s.physics_steps_per_cycle(), 1);
        assert_eq!(s.sim.reference.amplitude, [0.02, 0.02]);
    }
}
