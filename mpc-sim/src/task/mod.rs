//! The task-space scenarios on any URDF arm — `cartesian`, `obstacle`, `table` and
//! `self_collision` — as scenarios with a `sim.task` section ([`TaskSettings`]), built in for
//! every arm (`self_collision` for the arms with a [`fold_target`])
//! ([`task_scenario_yaml`]) and run by the same loop as the joint-space ones
//! ([`Simulation`](crate::sim::Simulation), with the
//! [`Attachments`](crate::sim::Attachments) of [`task_attachments`]).
//!
//! * **`cartesian`:** the tool traces a circle (radius [`TaskSettings::radius`], 0.1 m, at
//!   [`TaskSettings::frequency`], 0.2 Hz) in the vertical plane through its start position
//!   that faces the arm's base, passing through the start at `t = 0`, the phase ramped up
//!   over [`TaskSettings::ramp`] s; the start orientation is held.
//! * **`obstacle`:** the same circle with a sphere (radius 0.05 m) centred on it three
//!   quarters of a revolution on (its lowest point, where the path runs across, square to
//!   the tool; [`ObstacleSettings::at`] says why there on the UR5 and the xArm7); collision
//!   rows (mpc-collision, the closest link–sphere pairs, soft with a penalty above their
//!   multipliers) keep every link capsule of the URDF's `<collision>` geometry `d_safe` =
//!   1 cm from it, so the tool slides over it and back onto the circle.
//! * **`table`:** a line of 0.2 m across the base-to-tool line, travelled in 4 s, whose height
//!   dips 0.1 m half-way, below a table plane 0.05 m under the start; one Cartesian
//!   half-space row on the tool position (mpc-task, soft with a penalty above its
//!   multiplier) keeps the tool above the plane.
//! * **`self_collision`:** a joint-space reference ([`JointFold`]: out from the start over
//!   2 s from 0.5 s, held 1 s, back over 2 s) to a far end where links would overlap (the
//!   xArm7's forearm in its base, [`fold_target`]), tracked by the arm's joint weights (no
//!   task outputs); self-collision rows (mpc-collision, the 10 closest pairs of links at least
//!   two moving joints apart within 0.15 m, those overlapping at the zero configuration left
//!   out, soft) keep every checked pair `d_safe` = 1 cm apart, so the arm follows the fold as
//!   far as that is safe.
//!
//! Each runs at 1 kHz (physics 4 kHz) for 10 s from the arm's [start pose](start_pose) at
//! rest (its mid-range for an arm without one), with `prediction_model: along_plan`. Apart
//! from `self_collision`, the controller tracks the tool's position and orientation error as
//! outputs (`mpc_task::TaskStageTerms`: `C_k` and the offset `e_k` rewritten at every
//! stage's planned state each cycle; their entries of the output-space reference are 0, so
//! nothing is written to the controller's reference), with no joint position weight and a
//! small velocity weight ([`task_parameters`]). Each cycle, before the update, the path (for
//! `self_collision`, the fold's joint reference) is written for the prediction grid's times
//! `t + T + k·dt`. The collision provider writes its own rows of the same general terms; the
//! two are one provider as a `mpc_traits::terms::StageTermsStack`.
//!
//! What a run did is measured afterwards from the recorded joint states, by forward
//! kinematics and the exact capsule–sphere and capsule–capsule distances, independently of
//! the controller's linearisations ([`TaskJudge`]).

mod geometry;
mod judge;
mod path;
mod setup;
#[cfg(feature = "report")]
mod topics;

pub use crate::task_settings::{
    task_parameters, ObstacleSettings, SelfCollisionSettings, TableSettings, TaskKind,
    TaskSettings, TASK_OUTPUTS,
};
pub use geometry::{arm_geometry, link_poses, package_dirs, self_scene, sphere_scene};
pub use judge::{TaskJudge, TaskMetrics, TaskRecord, ON_PATH};
pub use path::{
    default_tool, fold_target, start_pose, CirclePath, DipLine, JointFold, PathShape, ToolPath,
};
pub use setup::{task_attachments, TaskPlan};
#[cfg(feature = "report")]
pub use topics::TaskTopics;

use model_urdf::Chain;

/// The built-in scenario `kind` of an arm (YAML over the arm's defaults): the controller at
/// 1 kHz, physics at 4 kHz, 10 s from the arm's [`start_pose`] (its mid-range when it has
/// none) at rest, `prediction_model: along_plan` linearised there, and `sim.task` of
/// `kind` with its defaults.
pub fn task_scenario_yaml(kind: TaskKind, chain: &Chain) -> String {
    let q0 = start_pose(&chain.robot_name).unwrap_or_else(|| chain.mid_range());
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let x0: Vec<f64> = q0.iter().flat_map(|&q| [q, 0.0]).collect();
    format!(
        "# `{name}`: the task-space scenario `{name}` of mpc_sim::task on this arm (the tool's
# pose tracked as outputs along the plan), from its start pose at rest.
controller_manager:
  ros__parameters:
    update_rate: 1000
sim:
  duration: 10.0
  physics_rate: 4000
  initial_state: [{x0}]
  prediction_model: {{ kind: along_plan, linearize_at: [{q0}] }}
  task:
    kind: {name}
",
        name = kind.name(),
        x0 = list(&x0),
        q0 = list(&q0),
    )
}

/// The task scenarios as `(name, YAML)` ([`task_scenario_yaml`]) for an arm's built-ins, in
/// [`TaskKind::ALL`]'s order (`self_collision` only for an arm with a [`fold_target`]).
pub fn builtin_task_scenarios(chain: &Chain) -> Vec<(String, String)> {
    let has_fold = fold_target(&chain.robot_name).is_some();
    TaskKind::ALL
        .iter()
        .filter(|&&k| k != TaskKind::SelfCollision || has_fold)
        .map(|&k| (k.name().to_string(), task_scenario_yaml(k, chain)))
        .collect()
}
