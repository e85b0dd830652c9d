//! The defaults of any serial arm, from its URDF alone: what `mpc-sim sim --urdf FILE` runs
//! without a scenario file, and what a scenario file overrides key by key.
//!
//! **Reference.** The arm starts at rest at `q₀`, the middle of each joint's position range
//! (0 for a joint without limits, such as a continuous one), its drives holding it against
//! gravity (`initial_effort: static_hold`) until the controller's first command, and tracks
//!
//! ```text
//! q_ref,j(t) = q₀,j + A_j sin(2π · 0.25 Hz · t),   A_j = min(0.3 rad, distance from q₀,j to the
//!                                                         nearer limit − 0.05 rad), ≥ 0
//! ```
//!
//! on every joint — the amplitude is clipped so the sine stays 0.05 rad inside the limits
//! (a joint whose range is narrower than 0.1 rad, a gripper finger, stays at `q₀`) — with the
//! velocity reference its derivative and the N future samples sent as a preview, for
//! [`DURATION`] s at [`UPDATE_RATE`] Hz, physics at [`PHYSICS_RATE`] Hz.
//!
//! **Controller** ([`arm_parameters`]): horizon [`HORIZON`] at [`DT`] s; weights
//! `Q = diag(`[`POSITION_WEIGHT`]`, `[`VELOCITY_WEIGHT`]`)` per joint, `R_j =`
//! [`EFFORT_WEIGHT`]` / τ_max,j²`, `S_j =` [`EFFORT_RATE_WEIGHT`]` / τ_max,j²` (efforts
//! weighted relative to each joint's own limit, so a 28 N·m wrist and a 150 N·m shoulder are
//! treated alike), terminal weight [`TERMINAL_SCALE`]` · Q`; efforts bounded by the URDF
//! `<limit effort>`, effort rates by [`EFFORT_RATE_PER_LIMIT`]` · τ_max` per second;
//! positions hard-bounded by the URDF position limits, velocities soft-bounded by the URDF
//! velocity limits (joints without one: unbounded). Prediction model: `fixed`, linearised
//! once at `q₀` at rest (static hold `u₀ = g(q₀)`, exact ZOH, affine term kept).
//!
//! Why these numbers: they track the default reference on a UR5 with every cycle solved, at
//! 100 Hz and at 1 kHz, with the fixed model (the figures: docs/simulator.md,
//! docs/benchmarks.md); a larger position weight does not track better. `R` is small because
//! it weighs the *absolute* effort, and the static hold of a stretched arm is tens of N·m.
//! The velocity weight is low: the reference carries its velocity, and a larger weight
//! raises the UR5's error. The terminal weight is `10 Q`, not the DARE: the Kinova's light,
//! undamped wrist makes the DARE too ill-conditioned to converge, and on the UR5 the choice
//! does not change the error.
//!
//! ```
//! use mpc_sim::arm::arm_robot;
//! use model_urdf::RigidBodyModel;
//! # let urdf = include_str!("../../rrbot/description/rrbot.urdf");
//! let robot = arm_robot(RigidBodyModel::from_urdf_str(urdf).unwrap()).unwrap();
//! assert_eq!(robot.sim.duration, 20.0);
//! assert_eq!(robot.sim.reference.frequency, 0.25);
//! ```

use crate::robot::Robot;
use crate::scenario::CONTROLLER_NAME;
use crate::settings::{
    InitialEffort, PredictionModel, PredictionModelSettings, ReferenceSettings, ReferenceVelocity,
    SimSettings,
};
use model_urdf::{Chain, RigidBodyModel, UrdfError};
use mpc_config::params::{ParamValue, Parameters};
use mpc_traits::ConfigError;
use thiserror::Error;

/// Why an arm's defaults could not be made.
#[derive(Debug, Error)]
pub enum ArmError {
    /// The URDF lacks what the defaults need (an effort limit, named by joint).
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    /// A default parameter was refused (a bug: the table changed under these defaults).
    #[error("{CONTROLLER_NAME}.ros__parameters.{}: {}", .0.field, .0.message)]
    Parameter(ConfigError),
}

/// Prediction horizon N (steps).
pub const HORIZON: i64 = 20;
/// Prediction step (s).
pub const DT: f64 = 0.01;
/// `Q` on each joint position (1/rad²).
pub const POSITION_WEIGHT: f64 = 1.0e5;
/// `Q` on each joint velocity (s²/rad²).
pub const VELOCITY_WEIGHT: f64 = 10.0;
/// `R_j · τ_max,j²`: the effort weight relative to the joint's effort limit.
pub const EFFORT_WEIGHT: f64 = 1.0;
/// `S_j · τ_max,j²`: the effort-change weight relative to the joint's effort limit.
pub const EFFORT_RATE_WEIGHT: f64 = 10.0;
/// The effort-rate limit, in effort limits per second (100: from 0 to the limit in 10 ms,
/// one prediction step). A tenth of it binds in the start-up transient and through the
/// sine's turns, at a large cost in the UR5's tracking error (docs/simulator.md).
pub const EFFORT_RATE_PER_LIMIT: f64 = 100.0;
/// The terminal weight `P_N = TERMINAL_SCALE · Q` (`terminal_cost: scaled_q`).
pub const TERMINAL_SCALE: f64 = 10.0;
/// Sine amplitude before clipping (rad).
pub const AMPLITUDE: f64 = 0.3;
/// Sine frequency (Hz).
pub const FREQUENCY: f64 = 0.25;
/// How far inside the position limits the sine stays (rad).
pub const LIMIT_MARGIN: f64 = 0.05;
/// Simulated time (s).
pub const DURATION: f64 = 20.0;
/// Controller update rate (Hz).
pub const UPDATE_RATE: f64 = 100.0;
/// Physics rate (Hz).
pub const PHYSICS_RATE: f64 = 1000.0;

/// The preset of an arm: its model, the defaults above, the built-in scenarios `robust`
/// ([`crate::robust`]) and `cartesian`, `obstacle`, `table`, `self_collision` (arms with a
/// fold, [`crate::task::fold_target`]) ([`crate::task`]), bag keys `mpc_sim.*`, named after
/// the URDF's `<robot name>`; [`Robot::description`] is `None` (see [`load`]). Fails naming
/// the first joint without an effort limit ([`ArmError::Urdf`]: the drive and the
/// controller's input bounds need one).
pub fn arm_robot(model: RigidBodyModel) -> Result<Robot, ArmError> {
    let parameters = arm_parameters(model.chain())?;
    let sim = arm_sim_settings(model.chain());
    let robust = crate::robust::arm_robust_scenario(model.chain().dof());
    let builtins = [(crate::robust::NAME.into(), robust)]
        .into_iter()
        .chain(crate::task::builtin_task_scenarios(model.chain()))
        .collect();
    Ok(Robot {
        name: model.chain().robot_name.clone(),
        model,
        parameters: Some(parameters),
        update_rate: UPDATE_RATE,
        sim,
        builtins,
        description: None,
        metadata_prefix: "mpc_sim".into(),
        position_note: None,
    })
}

/// `q₀`: the middle of each joint's range (0 without limits), one per joint.
pub fn start_positions(chain: &Chain) -> Vec<f64> {
    chain.mid_range()
}

/// The sine amplitude of each joint: [`AMPLITUDE`], clipped so that `q₀ ± A` stays
/// [`LIMIT_MARGIN`] inside the limits (never negative).
pub fn amplitudes(chain: &Chain) -> Vec<f64> {
    amplitudes_around(chain, &start_positions(chain))
}

/// [`amplitudes`] around the positions `q` instead of the start positions: per joint
/// [`AMPLITUDE`], clipped so that `q ± A` stays [`LIMIT_MARGIN`] inside the limits (never
/// negative; a `q` outside the limits gives 0). Joints past the end of `q` are left out.
pub fn amplitudes_around(chain: &Chain, q: &[f64]) -> Vec<f64> {
    chain
        .joints
        .iter()
        .zip(q)
        .map(|(j, &q)| {
            let room_up = j.limits.upper.map_or(f64::INFINITY, |u| u - q);
            let room_down = j.limits.lower.map_or(f64::INFINITY, |l| q - l);
            (room_up.min(room_down) - LIMIT_MARGIN).clamp(0.0, AMPLITUDE)
        })
        .collect()
}

/// The `sim:` defaults of the arm (module docs): [`DURATION`], [`PHYSICS_RATE`], at rest at
/// [`start_positions`] held by `static_hold`, the clipped sine previewed, the `fixed` model.
pub fn arm_sim_settings(chain: &Chain) -> SimSettings {
    let q0 = start_positions(chain);
    SimSettings {
        duration: DURATION,
        physics_rate: PHYSICS_RATE,
        initial_state: q0.iter().flat_map(|&q| [q, 0.0]).collect(),
        initial_effort: InitialEffort::StaticHold,
        reference: ReferenceSettings {
            amplitude: amplitudes(chain),
            frequency: FREQUENCY,
            offset: q0.clone(),
            velocity: ReferenceVelocity::Derivative,
            preview: true,
        },
        prediction_model: PredictionModelSettings {
            kind: PredictionModel::Fixed,
            linearize_at: q0,
            affine: true,
        },
        plant: Default::default(),
        sensors: Default::default(),
        task: None,
    }
}

/// Per joint, the interleaved `[q, q̇]` pair of `position` and `velocity`.
fn per_state(
    chain: &Chain,
    position: impl Fn(usize) -> f64,
    velocity: impl Fn(usize) -> f64,
) -> Vec<f64> {
    (0..chain.dof())
        .flat_map(|i| [position(i), velocity(i)])
        .collect()
}

/// The controller parameters of the arm (mpc-config's defaults for everything not listed in
/// the [module docs](self)). Fails naming the first joint without an effort limit
/// ([`ArmError::Urdf`]).
pub fn arm_parameters(chain: &Chain) -> Result<Parameters, ArmError> {
    let tau = chain.effort_limits()?;
    let j = &chain.joints;
    let inf = f64::INFINITY;
    let doubles = |v: Vec<f64>| ParamValue::DoubleArray(v);
    let soft: Vec<i64> = (0..chain.dof())
        .filter(|&i| j[i].limits.velocity.is_some())
        .map(|i| 2 * i as i64 + 1)
        .collect();
    let values = [
        (
            "joints",
            ParamValue::StringArray(j.iter().map(|j| j.name.clone()).collect()),
        ),
        ("prediction_horizon", ParamValue::Integer(HORIZON)),
        ("dt", ParamValue::Double(DT)),
        (
            "Q_diag",
            doubles(per_state(chain, |_| POSITION_WEIGHT, |_| VELOCITY_WEIGHT)),
        ),
        (
            "R_diag",
            doubles(tau.iter().map(|t| EFFORT_WEIGHT / (t * t)).collect()),
        ),
        (
            "S_diag",
            doubles(tau.iter().map(|t| EFFORT_RATE_WEIGHT / (t * t)).collect()),
        ),
        (
            "state_lower",
            doubles(per_state(
                chain,
                |i| j[i].limits.lower.unwrap_or(-inf),
                |i| j[i].limits.velocity.map_or(-inf, |v| -v),
            )),
        ),
        (
            "state_upper",
            doubles(per_state(
                chain,
                |i| j[i].limits.upper.unwrap_or(inf),
                |i| j[i].limits.velocity.unwrap_or(inf),
            )),
        ),
        ("velocity_indices", ParamValue::IntegerArray(soft)),
        ("input_lower", doubles(tau.iter().map(|t| -t).collect())),
        ("input_upper", doubles(tau.clone())),
        (
            "input_rate_lower",
            doubles(tau.iter().map(|t| -EFFORT_RATE_PER_LIMIT * t).collect()),
        ),
        (
            "input_rate_upper",
            doubles(tau.iter().map(|t| EFFORT_RATE_PER_LIMIT * t).collect()),
        ),
        ("terminal_cost", ParamValue::String("scaled_q".into())),
        ("terminal_cost_scale", ParamValue::Double(TERMINAL_SCALE)),
        ("reference_preview", ParamValue::Bool(true)),
    ];
    let mut p = Parameters::with_defaults();
    for (name, value) in values {
        p.set(name, value).map_err(ArmError::Parameter)?;
    }
    Ok(p)
}

/// Reads the arm's URDF file with `options` (tip link, locked joints) and makes its preset
/// ([`arm_robot`]), its [`Robot::description`] the file. Refuses what
/// `Chain::from_urdf_file_with` refuses (an unreadable file, no serial chain, an unknown tip
/// link or locked joint: [`ArmError::Urdf`], naming it) and what [`arm_robot`] refuses.
pub fn load(path: &std::path::Path, options: &model_urdf::ChainOptions) -> Result<Robot, ArmError> {
    let chain = Chain::from_urdf_file_with(path, options)?;
    let mut robot = arm_robot(RigidBodyModel::new(chain))?;
    robot.description = Some(path.to_path_buf());
    Ok(robot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sine_is_clipped_inside_the_limits() {
        let urdf = crate::RRBOT_URDF_FOR_TESTS;
        let mut chain = Chain::from_urdf_str(urdf).unwrap();
        assert_eq!(amplitudes(&chain), [AMPLITUDE, AMPLITUDE]);
        chain.joints[0].limits.lower = Some(0.0);
        chain.joints[0].limits.upper = Some(0.4);
        chain.joints[1].limits.lower = Some(-0.04);
        chain.joints[1].limits.upper = Some(0.04);
        assert_eq!(start_positions(&chain), [0.2, 0.0]);
        let a = amplitudes(&chain);
        assert!((a[0] - 0.15).abs() < 1e-12 && a[1] == 0.0, "{a:?}");
        chain.joints[0].limits.effort = None;
        let e = arm_parameters(&chain).unwrap_err().to_string();
        assert!(e.contains("joint1"), "{e}");
    }
}
