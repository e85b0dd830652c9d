//! The RRBot as a preset of the generic machinery ([`mpc_sim::robot::Robot`]): its embedded
//! URDF, its built-in scenarios, and the defaults a scenario file's `sim:` section overrides
//! (65 s, physics at 1 kHz, upright at rest with zero initial effort, a 0.05 rad 0.5 Hz sine
//! sent as a setpoint, linearised upright with the affine term; the controller at 100 Hz).
//! Its scenarios bring their whole controller section: the preset has no default parameters.

use model_urdf::RigidBodyModel;
use mpc_sim::robot::Robot;
use mpc_sim::settings::{
    InitialEffort, PredictionModel, PredictionModelSettings, ReferenceSettings, ReferenceVelocity,
    SimSettings,
};
use std::sync::{Arc, OnceLock};

/// The built-in scenarios: name and YAML text (`rrbot/config/*.yaml`, embedded).
pub const BUILTIN: &[(&str, &str)] = &[
    ("seed", include_str!("../config/seed.yaml")),
    (
        "hard-baseline",
        include_str!("../config/hard-baseline.yaml"),
    ),
    ("tracking", include_str!("../config/tracking.yaml")),
    ("robust", include_str!("../config/robust.yaml")),
];

/// The `sim:` defaults of an RRBot scenario (module docs). Allocates.
pub fn sim_defaults() -> SimSettings {
    SimSettings {
        duration: 65.0,
        physics_rate: 1000.0,
        initial_state: vec![0.0; 4],
        initial_effort: InitialEffort::Zero,
        reference: ReferenceSettings {
            amplitude: vec![0.05, 0.05],
            frequency: 0.5,
            offset: vec![0.0, 0.0],
            velocity: ReferenceVelocity::Derivative,
            preview: false,
        },
        prediction_model: PredictionModelSettings {
            kind: PredictionModel::Fixed,
            linearize_at: vec![0.0, 0.0],
            affine: true,
        },
        plant: Default::default(),
        sensors: Default::default(),
        task: None,
    }
}

/// The embedded RRBot description's dynamics. Allocates (setup time); panics only if the
/// embedded URDF does not parse (the crate's tests parse it).
pub fn rrbot_model() -> RigidBodyModel {
    // The description is part of the binary and parsed by this crate's tests: it cannot fail
    // at run time.
    RigidBodyModel::from_urdf_str(crate::RRBOT_URDF).expect("the embedded RRBot URDF parses")
}

/// The RRBot preset (built once per process on first use, then shared: later calls clone
/// the `Arc`).
pub fn robot() -> Arc<Robot> {
    static ROBOT: OnceLock<Arc<Robot>> = OnceLock::new();
    Arc::clone(ROBOT.get_or_init(|| {
        Robot {
            name: "rrbot".into(),
            model: rrbot_model(),
            parameters: None,
            update_rate: 100.0,
            sim: sim_defaults(),
            builtins: BUILTIN
                .iter()
                .map(|(n, t)| (n.to_string(), t.to_string()))
                .collect(),
            description: None,
            metadata_prefix: "rrbot".into(),
            position_note: Some((0.5, "the arm left the upright region".into())),
        }
        .shared()
    }))
}
