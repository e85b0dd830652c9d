//! # mpc-robot
//!
//! The MPC controller on a URDF robot. A front end (the C ABI, the Python package, the ROS 2
//! node, a user's own program) that has a URDF and a controller with its parameters set calls
//! [`give_urdf_model`] — the URDF's prediction model at the controller's `dt`, and for
//! `prediction_model: at_state | along_plan` the URDF's allocation-free linearizer — and, for
//! a tool pose to track, [`give_task`] — the pose task's output-cost parameters and its
//! stage-terms provider. Both run before `on_configure`, allocate (setup time) and leave the
//! controller unconfigured; the rule is the same whichever front end calls them. At
//! activation, [`activate_with_task`] holds the task frame's pose at the activation state
//! before the controller's `on_activate` plans its first cycle.
//!
//! ```
//! use mpc_controller::MpcController;
//! use mpc_task::{ControllerTask, PoseTaskSpec};
//! # let urdf = include_str!("../../rrbot/description/rrbot.urdf");
//! let source = model_urdf::UrdfModelSource { urdf: urdf.to_string(), linearize_at: vec![0.3, -0.4] };
//! let mut c = MpcController::new();
//! c.on_init().unwrap();
//! c.load_parameters_yaml("joints: [joint1, joint2]\ndt: 0.01\nprediction_horizon: 20\n\
//!     Q_diag: [0.0, 0.1, 0.0, 0.1]\nR_diag: [0.0001, 0.0001]\n\
//!     input_lower: [-40.0, -40.0]\ninput_upper: [40.0, 40.0]\n\
//!     solver: riccati\nprediction_model: along_plan\n", None).unwrap();
//! mpc_robot::give_urdf_model(&mut c, &source).unwrap();
//!
//! // The tool's pose, held where it is at activation until a pose or path is published.
//! let mut task = ControllerTask::new(PoseTaskSpec {
//!     frame: "tool_link".into(),
//!     position_weight: [1e6; 3],
//!     orientation_weight: [0.0; 3], // a planar arm: its position alone
//! });
//! let robot = model_urdf::RigidBodyModel::from_urdf_str(urdf).unwrap();
//! mpc_robot::give_task(&mut c, &mut task, robot, &source.linearize_at).unwrap();
//! c.on_configure().unwrap();
//! assert!(task.live().is_some());
//!
//! // Activation holds the tool where it is at this state, then plans the first cycle.
//! let x = [0.3, 0.0, -0.4, 0.0];
//! mpc_robot::activate_with_task(&mut c, Some(&mut task), &x, None).unwrap();
//! assert_eq!(c.state(), mpc_controller::LifecycleState::Active);
//! // Inactive again: a state of the wrong length is refused naming it, before the
//! // controller sees it.
//! c.on_deactivate().unwrap();
//! let e = mpc_robot::activate_with_task(&mut c, Some(&mut task), &x[..2], None).unwrap_err();
//! assert!(e.to_string().contains("x0"), "{e}");
//! ```
//!
//! ## Dependencies
//!
//! * `mpc-controller` — the controller the model, linearizer and task are given to;
//! * `model-urdf` — the URDF's prediction model and linearizer;
//! * `mpc-task` — the pose task ([`ControllerTask`]): its parameters and provider;
//! * `thiserror` — the typed error ([`SetupError`]).
#![warn(missing_docs)]

use model_urdf::{
    urdf_prediction_model, urdf_time_varying_model, RigidBodyModel, UrdfModelError, UrdfModelSource,
};
use mpc_controller::{ControllerError, LifecycleState, MpcController};
use mpc_task::{ControllerTask, TaskError};

/// Why a URDF model or a task could not be given to the controller.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// The controller's `dt` parameter is not set (the model is discretised at it).
    #[error("dt: not set")]
    DtNotSet,
    /// The URDF model could not be built: the field is `robot_description`, `joints`,
    /// `linearize_at` or `dt`.
    #[error("{0}")]
    Urdf(#[from] UrdfModelError),
    /// The controller refused the model, the linearizer, a parameter or the provider.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// The task refused: a parameter it owns set by the user, no `prediction_horizon`, an
    /// unknown frame, a bad weight or a bad `linearize_at`.
    #[error(transparent)]
    Task(#[from] TaskError),
}

/// Gives the unconfigured controller `c` the prediction model of `source` at its `dt`
/// parameter, for the joints of its `joints` parameter in that order: the fixed linearisation
/// at `source.linearize_at`, and for `prediction_model: at_state | along_plan` also the URDF's
/// linearizer (re-linearising every cycle; the fixed model is then the first cycle's and the
/// one a `dare` terminal weight is computed for), both from one parse. An unknown
/// `prediction_model` is left to `on_configure`, which refuses it naming the parameter.
/// Refuses an unset `dt` ([`SetupError::DtNotSet`]), what the URDF model refuses
/// ([`SetupError::Urdf`], naming its field) and what the controller refuses (a configured
/// controller). Allocates; costs the URDF's parse and one linearisation with its matrix
/// exponential, `O(n³)` in the joints.
pub fn give_urdf_model(c: &mut MpcController, source: &UrdfModelSource) -> Result<(), SetupError> {
    let request = c.model_request();
    let dt = request.dt.ok_or(SetupError::DtNotSet)?;
    let joints = &request.joints;
    if request.time_varying {
        let (model, linearizer) = urdf_time_varying_model(source, joints, dt)?;
        c.set_model(Box::new(model))?;
        c.set_linearizer(Box::new(linearizer))?;
    } else {
        let model = urdf_prediction_model(source, joints, dt)?;
        c.set_model(Box::new(model))?;
    }
    Ok(())
}

/// Gives the unconfigured controller `c` the pose task `task` on `model` (the robot of the
/// URDF [`give_urdf_model`] was given): writes the output-cost parameters the task owns
/// ([`ControllerTask::parameters`]), builds its provider for the controller's
/// `prediction_horizon`, holding the frame's pose at the joint positions `linearize_at`
/// (empty: all zero) until a pose is published, and hands it over (`set_stage_terms`); the
/// task's writer is then [`ControllerTask::live`]. Refuses ([`SetupError::Task`], naming the
/// parameter or field) an output-cost parameter the user set (`C_data`, `D_data`, `W_data`,
/// `W_diag`, `output_offset`, `output_reference: states`), a `prediction_horizon` that is not
/// a positive integer, an unknown frame, a negative or non-finite weight, a non-empty
/// `linearize_at` of the wrong length or not finite; ([`SetupError::Controller`]) what the
/// controller refuses (a configured controller). Allocates; costs one forward kinematics and
/// the `N` stages' output terms.
pub fn give_task(
    c: &mut MpcController,
    task: &mut ControllerTask,
    model: RigidBodyModel,
    linearize_at: &[f64],
) -> Result<(), SetupError> {
    let wanted = task.parameters(&model, |name| c.get_parameter(name))?;
    for (name, value) in wanted.values {
        c.set_parameter(name, value)?;
    }
    let provider = task.build(model, wanted.horizon, linearize_at)?;
    c.set_stage_terms(Box::new(provider))?;
    Ok(())
}

/// Activates `c` at the state `x` (with the last command `u`, if given), the pose task's frame
/// held first at its pose in `x` at every stage: `along_plan` solves its first plan inside
/// `on_activate`, and that plan must track where the tool is. The pose is held only from
/// `Inactive`, so an activation the controller refuses for its lifecycle state leaves the pose
/// an active controller tracks alone; `task` `None` or not built (before configure) holds
/// nothing. Refuses ([`SetupError::Task`], naming `x0` or `q`) a state of the wrong length or
/// with a non-finite position, before `on_activate` runs, and ([`SetupError::Controller`]) what
/// `on_activate` refuses. Allocates (setup time); costs one forward kinematics and `on_activate`.
pub fn activate_with_task(
    c: &mut MpcController,
    task: Option<&mut ControllerTask>,
    x: &[f64],
    u: Option<&[f64]>,
) -> Result<(), SetupError> {
    let inactive = c.state() == LifecycleState::Inactive;
    if let Some(live) = task.and_then(ControllerTask::live).filter(|_| inactive) {
        live.hold_pose_of(x)?;
    }
    c.on_activate(x, u)?;
    Ok(())
}
