//! Building a task scenario's loop pieces from the scenario: the tool, its start pose and
//! path ([`TaskPlan`]), the providers (task outputs, table row, collision rows) and the hook
//! that writes the path every cycle.

use super::geometry::{arm_geometry, sphere_scene};
use super::path::{default_tool, CirclePath, DipLine, PathShape, ToolPath};
use crate::attachments::{Attachments, CycleHook};
use crate::error::SimError;
use crate::scenario::Scenario;
use crate::task_settings::{row_settings, TaskKind, TaskSettings};
use model_urdf::{FrameId, RigidBodyModel};
use mpc_collision::{CollisionLinearizer, CollisionScene, CollisionStageTerms};
use mpc_controller::ReferenceWriter;
use mpc_task::{
    CartesianRows, FrameTask, HalfSpace, PoseReference, StateLayout, TaskPathWriter, TaskPlacement,
    TaskStageTerms, TaskTerm,
};
use mpc_traits::terms::{StageTerms, StageTermsStack};
use nalgebra::Vector3;
use std::f64::consts::PI;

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
    /// `obstacle`: the arm's capsules and the sphere.
    pub scene: Option<CollisionScene>,
    /// `obstacle`: the sphere's centre, m.
    pub sphere_centre: Option<Vector3<f64>>,
    /// `table`: the height of the table plane (world `z`), m.
    pub table_height: Option<f64>,
}

impl TaskPlan {
    /// The plan of `scenario`'s `sim.task`; `None` without one. Refuses an unknown tool link
    /// (naming `sim.task.tool_link` and the links there are), an `obstacle` on an arm not read
    /// from a file (the URDF's `<collision>` geometry is needed), geometry the URDF lacks, and
    /// a sphere that contains a link at the start.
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
            sphere_centre: None,
            table_height: (s.kind == TaskKind::Table).then(|| start.position.z - s.table.below),
            settings: settings.clone(),
            model,
            tool,
            frame,
            q0,
        };
        if settings.kind == TaskKind::Obstacle {
            let centre = circle.at_angle(2.0 * PI * settings.obstacle.at);
            let Some(urdf) = scenario.robot.description.as_ref() else {
                return Err(task_error(
                    "kind",
                    "`obstacle` needs the arm's <collision> geometry: load the arm from its URDF file (--urdf)",
                ));
            };
            let geometry = arm_geometry(urdf, &plan.model).map_err(|e| task_error("kind", e))?;
            let scene = sphere_scene(geometry, &centre, settings.obstacle.radius)
                .map_err(|e| task_error("obstacle", e))?;
            plan.scene = Some(scene);
            plan.sphere_centre = Some(centre);
        }
        Ok(Some(plan))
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

    /// The pose at `t`.
    pub fn pose(&self, t: f64) -> PoseReference {
        PoseReference {
            position: self.path.position(t),
            orientation: self.path.orientation,
        }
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

/// The attachments of `scenario`'s task — the task provider (with the table's row), the
/// collision provider (`obstacle`) in one [`StageTermsStack`], and the hook writing the path —
/// or none without `sim.task`. Refuses what [`TaskPlan::of`] refuses, and general terms the
/// providers cannot write (naming the field). Allocates (setup time).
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
