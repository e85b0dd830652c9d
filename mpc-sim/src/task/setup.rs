//! Building a task scenario's loop pieces from the scenario: the tool, its start pose and
//! path ([`TaskPlan`]), the providers (task outputs, table row, collision rows) and the hook
//! that writes the path every cycle.

use super::geometry::{arm_geometry, self_scene, sphere_scene};
use super::path::{default_tool, fold_target, CirclePath, DipLine, JointFold, PathShape, ToolPath};
use crate::attachments::{Attachments, CycleHook};
use crate::error::SimError;
use crate::scenario::Scenario;
use crate::task_settings::{row_settings, TaskKind, TaskSettings};
use model_urdf::{FrameId, RigidBodyModel};
use mpc_collision::{CollisionLinearizer, CollisionScene, CollisionStageTerms};
use mpc_controller::ReferenceWriter;
use mpc_task::{
    CartesianRows, FrameTask, HalfSpace, PoseReference, StateLayout, TaskPathWriter, TaskPlacement,
    TaskStageTerms, TaskTerm, KEEP_TOLERANCE,
};
use mpc_traits::terms::{StageTerms, StageTermsStack};
use nalgebra::{UnitQuaternion, Vector3};
use std::f64::consts::PI;

/// How much farther than the safety distance (m) every pair of a stage must have been, where
/// its collision rows were linearised, for the stage to keep them between the prediction
/// model's sweeps (`CollisionStageTerms::keeping_stages`, on the task outputs' schedule and
/// tolerance): rows near their bound are linearised every cycle (kept there, the active set
/// changes from cycle to cycle: docs/benchmarks.md, "Task space").
const KEEP_MARGIN: f64 = 0.005;

/// A task error, named by its `sim.task` field.
pub(crate) fn task_error(field: &str, message: impl std::fmt::Display) -> SimError {
    SimError::Task {
        field: field.to_string(),
        message: message.to_string(),
    }
}

/// What a task scenario is about, derived from the scenario alone (so that a run can be
/// measured again from its log): the tool frame, the start configuration, the path, and the
/// obstacle's scene or the table's height.
#[derive(Debug, Clone)]
pub struct TaskPlan {
    /// The task's settings.
    pub settings: TaskSettings,
    /// The arm.
    pub model: RigidBodyModel,
    /// The tool frame's link name.
    pub tool: String,
    /// The tool frame.
    pub frame: FrameId,
    /// The joint positions at the start (the scenario's initial state's).
    pub q0: Vec<f64>,
    /// The tool path.
    pub path: ToolPath,
    /// `obstacle`: the arm's capsules and the sphere; `self_collision`: the arm's capsules
    /// and its self-collision pairs.
    pub scene: Option<CollisionScene>,
    /// `self_collision`: the joint-space reference (the tool's reference pose is its forward
    /// kinematics; [`path`](Self::path) is not used).
    pub fold: Option<JointFold>,
    /// `obstacle`: the sphere's centre, m.
    pub sphere_centre: Option<Vector3<f64>>,
    /// `table`: the height of the table plane (world `z`), m.
    pub table_height: Option<f64>,
}

impl TaskPlan {
    /// The plan of `scenario`'s `sim.task`; `None` without one. Refuses, as
    /// [`SimError::Task`] naming the `sim.task` field: an unknown tool link
    /// (`sim.task.tool_link`), a start pose whose kinematics fail, an invalid `orientation`,
    /// an `obstacle` or `self_collision` on an arm not read from a file (the URDF's
    /// `<collision>` geometry is needed) or whose geometry cannot be read, an invalid sphere,
    /// and a `self_collision` target of the wrong length or missing (an arm without a
    /// [`fold_target`]). Allocates (setup time): the model's copy and, for the collision
    /// kinds, the URDF's geometry.
    pub fn of(scenario: &Scenario) -> Result<Option<Self>, SimError> {
        let Some(settings) = scenario.sim.task.clone() else {
            return Ok(None);
        };
        let model = scenario.robot.model.clone();
        let tool = settings
            .tool_link
            .clone()
            .unwrap_or_else(|| default_tool(&model));
        let frame = model
            .frame_id(&tool)
            .map_err(|e| task_error("tool_link", e))?;
        let q0: Vec<f64> = scenario
            .sim
            .initial_state
            .iter()
            .step_by(2)
            .copied()
            .collect();
        let mut kin = model.kinematics_workspace();
        model
            .forward_kinematics(&mut kin, &q0)
            .map_err(|e| task_error("kind (the start pose)", e))?;
        let start = model
            .frame_placement(&kin, frame)
            .map_err(|e| task_error("tool_link", e))?;
        let s = &settings;
        let circle = CirclePath::new(&start.position, s.radius, s.frequency, s.ramp);
        let shape = match s.kind {
            TaskKind::Table => PathShape::Line(DipLine::new(
                &start.position,
                s.table.length,
                s.table.dip,
                s.table.start_time,
                s.table.travel_time,
            )),
            _ => PathShape::Circle(circle),
        };
        let mut path = ToolPath::new(shape, &start.rotation);
        if let Some(wxyz) = s.orientation {
            path.orientation = PoseReference::named("position", "orientation", [0.0; 3], wxyz)
                .map_err(|e| task_error("orientation", e))?
                .orientation;
        }
        let mut plan = Self {
            path,
            scene: None,
            fold: None,
            sphere_centre: None,
            table_height: (s.kind == TaskKind::Table).then(|| start.position.z - s.table.below),
            settings: settings.clone(),
            model,
            tool,
            frame,
            q0,
        };
        if settings.kind == TaskKind::SelfCollision {
            plan.fold = Some(plan.joint_fold()?);
            let geometry = plan.geometry(scenario)?;
            let scene = self_scene(geometry, &plan.model).map_err(|e| task_error("kind", e))?;
            plan.scene = Some(scene);
        }
        if settings.kind == TaskKind::Obstacle {
            let centre = circle.at_angle(2.0 * PI * settings.obstacle.at);
            let geometry = plan.geometry(scenario)?;
            let scene = sphere_scene(geometry, &centre, settings.obstacle.radius)
                .map_err(|e| task_error("obstacle", e))?;
            plan.scene = Some(scene);
            plan.sphere_centre = Some(centre);
        }
        Ok(Some(plan))
    }

    /// The arm's link capsules from the URDF file the scenario's arm was read from.
    fn geometry(&self, scenario: &Scenario) -> Result<mpc_collision::RobotGeometry, SimError> {
        let Some(urdf) = scenario.robot.description.as_ref() else {
            return Err(task_error(
                "kind",
                format!(
                    "`{}` needs the arm's <collision> geometry: load the arm from its URDF file (--urdf)",
                    self.settings.kind.name()
                ),
            ));
        };
        arm_geometry(urdf, &self.model).map_err(|e| task_error("kind", e))
    }

    /// The `self_collision` fold from the start to the target (given or the arm's).
    fn joint_fold(&self) -> Result<JointFold, SimError> {
        let c = &self.settings.self_collision;
        let field = "self_collision.target";
        let name = &self.model.chain().robot_name;
        let to = c
            .target
            .clone()
            .or_else(|| fold_target(name))
            .ok_or_else(|| {
                task_error(
                    field,
                    format!(
                        "arm `{name}` has no built-in fold: give the far end's joint positions"
                    ),
                )
            })?;
        if to.len() != self.q0.len() {
            return Err(task_error(
                field,
                format!(
                    "expected {} joint positions (rad), got {}",
                    self.q0.len(),
                    to.len()
                ),
            ));
        }
        Ok(JointFold {
            from: self.q0.clone(),
            to,
            start_time: c.start_time,
            travel: c.travel_time,
            hold: c.hold_time,
        })
    }

    /// The frame task: position and orientation error (the weights are the controller's
    /// `W_diag`; the task's own are not read by the provider).
    fn frame_task(&self) -> Result<FrameTask, SimError> {
        let terms = [
            (TaskTerm::Position, [self.settings.position_weight; 3]),
            (TaskTerm::Orientation, [self.settings.orientation_weight; 3]),
        ];
        FrameTask::new(&self.model, &self.tool, &terms).map_err(|e| task_error("tool_link", e))
    }

    /// `d_safe` of the collision rows (`obstacle`, `self_collision`), m; `None` for the
    /// other kinds.
    pub fn collision_safety(&self) -> Option<f64> {
        self.scene
            .as_ref()
            .map(|_| row_settings(&self.settings).safety)
    }

    /// The path's pose at `t` (`self_collision`: see [`reference_pose`](Self::reference_pose)).
    pub fn pose(&self, t: f64) -> PoseReference {
        PoseReference {
            position: self.path.position(t),
            orientation: self.path.orientation,
        }
    }

    /// The tool's reference pose at `t`: the path's, or (`self_collision`) the tool's pose at
    /// the fold's joint positions (`q`, `kin`: scratch of the model's size); `None` when the
    /// kinematics fail. No allocation.
    pub fn reference_pose(
        &self,
        t: f64,
        q: &mut [f64],
        kin: &mut model_urdf::KinematicsWorkspace,
    ) -> Option<PoseReference> {
        let Some(fold) = &self.fold else {
            return Some(self.pose(t));
        };
        fold.position(t, q);
        self.model.forward_kinematics(kin, q).ok()?;
        let p = self.model.frame_placement(kin, self.frame).ok()?;
        Some(PoseReference {
            position: p.position,
            orientation: UnitQuaternion::from_matrix(&p.rotation),
        })
    }
}

/// Writes the path for the prediction grid's times before each update.
struct PathHook {
    writer: TaskPathWriter,
    plan: ToolPath,
    horizon: usize,
    dt: f64,
}

impl CycleHook for PathHook {
    fn reference_len(&self) -> usize {
        0
    }

    fn before_update(&mut self, t: f64, period: f64, _: &ReferenceWriter) -> Result<(), SimError> {
        let path = self.writer.path_mut();
        for (k, pose) in path.poses.iter_mut().enumerate().take(self.horizon) {
            let tk = t + period + k as f64 * self.dt;
            *pose = PoseReference {
                position: self.plan.position(tk),
                orientation: self.plan.orientation,
            };
        }
        self.writer.publish();
        Ok(())
    }

    fn reference(&self) -> &[f64] {
        &[]
    }
}

/// Writes the `self_collision` fold's joint reference for the prediction grid's times (or the
/// one setpoint without `reference_preview`) before each update.
struct FoldHook {
    fold: JointFold,
    message: Vec<f64>,
    nx: usize,
    dt: f64,
}

impl CycleHook for FoldHook {
    fn reference_len(&self) -> usize {
        self.message.len()
    }

    fn before_update(&mut self, t: f64, period: f64, w: &ReferenceWriter) -> Result<(), SimError> {
        let preview = self.message.len() > self.nx;
        for (k, x) in self.message.chunks_exact_mut(self.nx).enumerate() {
            let tk = if preview {
                t + period + k as f64 * self.dt
            } else {
                t
            };
            self.fold.state(tk, x);
        }
        w.write(&self.message)?;
        Ok(())
    }

    fn reference(&self) -> &[f64] {
        &self.message
    }
}

/// The attachments of `scenario`'s task — the task provider (with the table's row), the
/// collision provider (`obstacle`) in one [`StageTermsStack`], and the hook writing the path;
/// for `self_collision`, the collision provider alone and a hook writing the fold's joint
/// reference — or none without `sim.task`. Refuses, as [`SimError::Task`] naming the field,
/// what [`TaskPlan::of`] refuses, general terms the providers cannot write, and a sphere
/// overlapping a link at the start (mpc-collision's start check). Allocates (setup time).
pub fn task_attachments(scenario: &Scenario) -> Result<Attachments, SimError> {
    let Some(plan) = TaskPlan::of(scenario)? else {
        return Ok(Attachments::default());
    };
    let config = &scenario.config;
    let horizon = config.spec.horizon;
    let general = config.spec.general.per_stage(horizon);
    let at = TaskPlacement {
        output_start: 0,
        row_start: 0,
    };
    if let Some(fold) = plan.fold.clone() {
        return fold_attachments(scenario, plan, fold);
    }
    let (mut provider, writer) = TaskStageTerms::new(
        plan.model.clone(),
        StateLayout::Interleaved,
        plan.frame_task()?,
        at,
        horizon,
        plan.pose(0.0),
        &general,
    )
    .map_err(|e| task_error("kind (the controller's outputs)", e))?;
    if let Some(height) = plan.table_height {
        let table = HalfSpace::above([0.0, 0.0, height], [0.0, 0.0, 1.0]);
        let rows = CartesianRows::new(&plan.model, &plan.tool, &[table])
            .map_err(|e| task_error("tool_link", e))?;
        provider = provider
            .with_rows(rows, &general)
            .map_err(|e| task_error("table (the controller's rows)", e))?;
    }
    let mut stack = StageTermsStack::new().with(Box::new(provider));
    if let Some(scene) = plan.scene.clone() {
        let settings = row_settings(&plan.settings);
        let linearizer = CollisionLinearizer::new(plan.model.clone(), scene, settings, &plan.q0)
            .map_err(|e| task_error("obstacle", e))?;
        let period = 1.0 / scenario.update_rate;
        let collision = CollisionStageTerms::new(linearizer, period, config.dt)
            .and_then(|c| c.keeping_stages(horizon, KEEP_TOLERANCE, KEEP_MARGIN))
            .map_err(|e| task_error("obstacle", e))?;
        stack.push(Box::new(collision));
    }
    let hook = PathHook {
        writer,
        plan: plan.path,
        horizon,
        dt: config.dt,
    };
    let stage_terms: Box<dyn StageTerms> = Box::new(stack);
    Ok(Attachments {
        stage_terms: Some(stage_terms),
        hook: Some(Box::new(hook)),
    })
}

/// `self_collision`: the collision provider alone (the objective is the arm's joint
/// tracking) and the hook writing the fold.
fn fold_attachments(
    scenario: &Scenario,
    plan: TaskPlan,
    fold: JointFold,
) -> Result<Attachments, SimError> {
    let config = &scenario.config;
    let scene = plan
        .scene
        .clone()
        .ok_or_else(|| task_error("kind", "no scene"))?;
    let settings = row_settings(&plan.settings);
    let linearizer = CollisionLinearizer::new(plan.model.clone(), scene, settings, &plan.q0)
        .map_err(|e| task_error("self_collision", e))?;
    let period = 1.0 / scenario.update_rate;
    let collision = CollisionStageTerms::new(linearizer, period, config.dt)
        .and_then(|c| c.keeping_stages(config.spec.horizon, KEEP_TOLERANCE, KEEP_MARGIN))
        .map_err(|e| task_error("self_collision", e))?;
    let nx = config.nx();
    let len = if config.reference_preview {
        nx * config.spec.horizon
    } else {
        nx
    };
    let hook = FoldHook {
        fold,
        message: vec![0.0; len],
        nx,
        dt: config.dt,
    };
    let stage_terms: Box<dyn StageTerms> = Box::new(collision);
    Ok(Attachments {
        stage_terms: Some(stage_terms),
        hook: Some(Box::new(hook)),
    })
}
