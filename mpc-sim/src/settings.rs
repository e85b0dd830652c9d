//! The settings of the simulation around the controller: the `sim:` section of a scenario
//! ([`SimSettings`]) and its parts, as a [robot](crate::robot::Robot) holds them for defaults
//! and a [scenario](crate::scenario) overrides them key by key.

use crate::realism::{PlantErrors, SensorSettings};
use serde::Deserialize;

/// How the controller's prediction model follows the arm (`sim.prediction_model.kind`): the
/// controller's own choice (`prediction_model`), read from scenario files and the command line
/// under the same names.
pub use mpc_config::config::PredictionModel;

/// How the reference velocity is formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceVelocity {
    /// The derivative of the position reference: a consistent trajectory.
    Derivative,
    /// Zero: only positions are referenced.
    Zero,
}

/// The sine reference `q_ref(t) = offset + amplitude · sin(2π f t)` per joint.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceSettings {
    /// Amplitude per joint (rad).
    pub amplitude: Vec<f64>,
    /// Frequency (Hz), the same for every joint.
    pub frequency: f64,
    /// Offset per joint (rad).
    pub offset: Vec<f64>,
    /// Velocity reference.
    pub velocity: ReferenceVelocity,
    /// Send the sine sampled at the N future prediction steps (`N·nx` values) instead of one
    /// setpoint (`nx` values, the sine now).
    pub preview: bool,
}

/// How the controller's prediction model is derived from the URDF.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictionModelSettings {
    /// `kind`: linearised once at the start (`fixed`), or re-linearised from the URDF every
    /// cycle (`at_state`, `along_plan`).
    pub kind: PredictionModel,
    /// Joint positions `q₀` of the operating point (rad); at rest, with the static-hold
    /// effort `u₀ = g(q₀)`.
    pub linearize_at: Vec<f64>,
    /// Keep the affine term `c_d` of the discretised model (`false`: `A_d`, `B_d` only).
    pub affine: bool,
}

/// The effort the drives hold before the controller's first command.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialEffort {
    /// None: an arm not in equilibrium starts to move under gravity at once.
    #[default]
    Zero,
    /// The static hold `g(q(0))`: the arm is at rest until the controller acts, as a real
    /// arm held by its drives before the MPC takes over; the controller's previous input
    /// (the start of its effort-rate limit) is that hold too.
    StaticHold,
}

/// The `sim:` section.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSettings {
    /// Simulated time (s).
    pub duration: f64,
    /// Physics rate (Hz): the plant's physics step is `1 / physics_rate`, split into RK4
    /// substeps where the joint damping is stiff ([`crate::plant`]).
    pub physics_rate: f64,
    /// Initial state `[q1, qd1, q2, qd2, …]` (rad, rad/s), one pair per joint.
    pub initial_state: Vec<f64>,
    /// The drives' effort before the first command.
    pub initial_effort: InitialEffort,
    /// The reference.
    pub reference: ReferenceSettings,
    /// The prediction model.
    pub prediction_model: PredictionModelSettings,
    /// What the plant has and the model does not (`sim.plant`, [`crate::realism`]).
    pub plant: PlantErrors,
    /// What the sensors do to the state they report (`sim.sensors`).
    pub sensors: SensorSettings,
    /// A task-space scenario's task (`sim.task`, [`crate::task`]); `None`: joint space.
    pub task: Option<crate::task_settings::TaskSettings>,
}
