//! The `cartesian` task-space loop on any URDF arm: the tool traces a circle while its
//! orientation is held, controlled through task-space outputs linearised along the plan.
//!
//! The circle (radius [`CartesianSettings::radius`], [`CartesianSettings::frequency`]) lies in
//! the vertical plane through the tool's start position that faces the arm's base (spanned by
//! the horizontal direction across the base-to-tool line and the world's `z`), and passes
//! through the start position at `t = 0`; the phase ramps up over
//! [`CartesianSettings::ramp`] seconds (`φ̇` from 0 to `2πf` along a half cosine) so that the
//! path starts at rest. The orientation to hold is the start orientation.
//!
//! The controller tracks the frame's position and orientation error as outputs
//! (`mpc_task::TaskStageTerms`: `C_k` and the offset `e_k` rewritten at every stage's planned
//! state each cycle; its entries of the controller's output-space reference are 0), with
//! `prediction_model: along_plan` and a small velocity weight; the loop around it is the
//! simulator's (the URDF plant integrated by RK4, the simulated ros2_control hardware, the
//! controller manager). Each cycle the path is written for the prediction grid's times
//! `t + T + k·dt`. The accuracy is measured at the cycle start, by forward kinematics of the
//! plant's joint positions against the path at the same instant.

use crate::arm::arm_parameters;
use crate::hardware::SimulatedSystem;
use crate::manager::ControllerManager;
use crate::plant::Plant;
use crate::sim::SimError;
use model_urdf::{KinematicsWorkspace, RigidBodyModel};
use mpc_config::params::ParamValue;
use mpc_controller::{CommandSource, ControllerError, MpcController};
use mpc_task::stage_terms::task_general_terms;
use mpc_task::{
    so3, FrameTask, PoseReference, StateLayout, TaskPathWriter, TaskPlacement, TaskStageTerms,
    TaskTerm,
};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use std::f64::consts::PI;
use std::time::{Duration, Instant};

/// The settings of a `cartesian` run.
#[derive(Debug, Clone, PartialEq)]
pub struct CartesianSettings {
    /// The tool frame (a URDF link); `None`: [`default_tool`].
    pub tool_link: Option<String>,
    /// Joint positions to start from (at rest); `None`: [`start_pose`] of the arm.
    pub start: Option<Vec<f64>>,
    /// Circle radius, m.
    pub radius: f64,
    /// Revolutions per second.
    pub frequency: f64,
    /// Seconds over which the phase rate ramps up from 0.
    pub ramp: f64,
    /// Simulated seconds.
    pub duration: f64,
    /// Controller rate, Hz.
    pub update_rate: f64,
    /// Plant RK4 rate, Hz.
    pub physics_rate: f64,
    /// Weight of each position output, 1/m².
    pub position_weight: f64,
    /// Weight of each orientation-error output, 1/rad².
    pub orientation_weight: f64,
    /// Weight of each joint velocity (the diagonal state weight's velocity entries).
    pub velocity_weight: f64,
}

impl Default for CartesianSettings {
    fn default() -> Self {
        Self {
            tool_link: None,
            start: None,
            radius: 0.1,
            frequency: 0.2,
            ramp: 1.0,
            duration: 10.0,
            update_rate: 1000.0,
            physics_rate: 4000.0,
            position_weight: 1.0e6,
            orientation_weight: 1.0e4,
            velocity_weight: 0.1,
        }
    }
}

/// A well-conditioned start pose (at rest) for the arms whose mid-range is stretched out or
/// singular, by the URDF's robot name: the UR5 (`ur5`: `[0, −1.2, 1.5, −1.87, −1.57, 0]`,
/// shoulder lifted, elbow bent, the tool pointing down about 0.62 m in front of the base and
/// 0.29 m up) and the xArm7 (`UF_ROBOT`: `[0, −0.3, 0, 1.0, 0, 1.3, 0]`, shoulder and elbow
/// bent, the wrist pitched so that the tool points down 0.39 m in front and 0.45 m up). Both
/// keep away from the wrist, elbow and shoulder singularities: the smallest singular value of
/// the tool's 6 × n Jacobian is about 0.2 at the start (0.22 and 0.20; the largest about 1.9).
/// `None` for other arms (their mid-range is used).
pub fn start_pose(robot_name: &str) -> Option<Vec<f64>> {
    match robot_name {
        "ur5" => Some(vec![0.0, -1.2, 1.5, -1.87, -1.57, 0.0]),
        "UF_ROBOT" => Some(vec![0.0, -0.3, 0.0, 1.0, 0.0, 1.3, 0.0]),
        _ => None,
    }
}

/// The tool frame when none is given: the UR5's `tool0`, the xArm7's (`UF_ROBOT`) `link_eef`, else the
/// last moving joint's child link.
pub fn default_tool(model: &RigidBodyModel) -> String {
    let chain = model.chain();
    match chain.robot_name.as_str() {
        "ur5" => "tool0".into(),
        "UF_ROBOT" => "link_eef".into(),
        _ => chain
            .joints
            .last()
            .map(|j| j.child_link.clone())
            .unwrap_or_default(),
    }
}

/// The path: the tool's position and orientation at time `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CirclePath {
    centre: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    radius: f64,
    omega: f64,
    ramp: f64,
    /// The orientation held.
    pub orientation: UnitQuaternion<f64>,
}

impl CirclePath {
    /// The circle of the [module docs](self) through `start` (position, rotation).
    pub fn new(start: &Vector3<f64>, rotation: &Matrix3<f64>, s: &CartesianSettings) -> Self {
        let radial = Vector3::new(start.x, start.y, 0.0);
        let radial = if radial.norm() > 1e-6 {
            radial.normalize()
        } else {
            Vector3::x()
        };
        let e2 = Vector3::z();
        let e1 = e2.cross(&radial);
        Self {
            centre: start - s.radius * e1,
            e1,
            e2,
            radius: s.radius,
            omega: 2.0 * PI * s.frequency,
            ramp: s.ramp,
            orientation: UnitQuaternion::from_matrix(rotation),
        }
    }

    /// The phase at `t`: `ω s(t)`, `ṡ` rising from 0 to 1 over the ramp.
    fn phase(&self, t: f64) -> f64 {
        let tr = self.ramp;
        let s = if tr <= 0.0 {
            t
        } else if t < tr {
            0.5 * t - tr / (2.0 * PI) * (PI * t / tr).sin()
        } else {
            0.5 * tr + (t - tr)
        };
        self.omega * s.max(0.0)
    }

    /// The position at `t`.
    pub fn position(&self, t: f64) -> Vector3<f64> {
        let p = self.phase(t);
        self.centre + self.radius * (p.cos() * self.e1 + p.sin() * self.e2)
    }
}

/// What a run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct CartesianSummary {
    /// Controller cycles.
    pub cycles: u64,
    /// RMS of the tool's position error (same instant), m.
    pub position_rms: f64,
    /// Largest position error, m.
    pub position_max: f64,
    /// Largest distance of the tool from its start position (the plant's), m: how far the
    /// run took it along the circle.
    pub travel: f64,
    /// RMS of the orientation error angle `|log(R_refᵀ R)|`, rad.
    pub orientation_rms: f64,
    /// Cycles whose command was an optimal solution.
    pub optimal: u64,
    /// Cycles whose command was approximate.
    pub approximate: u64,
    /// Cycles that held (fallback) or failed.
    pub holds: u64,
    /// `update()`'s compute time per cycle (the controller's own measure,
    /// `CycleReport::compute_time`), s, in cycle order.
    pub update_times: Vec<f64>,
}

impl CartesianSummary {
    /// The fraction of cycles solved (optimal or approximate).
    pub fn solved_fraction(&self) -> f64 {
        (self.optimal + self.approximate) as f64 / self.cycles.max(1) as f64
    }

    /// The `p`-quantile (0..=1) of the update times, s.
    pub fn update_quantile(&self, p: f64) -> f64 {
        let mut t = self.update_times.clone();
        t.sort_by(f64::total_cmp);
        t.get(((t.len().max(1) - 1) as f64 * p).round() as usize)
            .copied()
            .unwrap_or(0.0)
    }
}

fn controller_err(call: &'static str) -> impl FnOnce(ControllerError) -> SimError {
    move |error| SimError::Controller { call, error }
}

/// The controller's parameters: the arm's defaults with the task outputs' structure (six
/// outputs of zeros and an offset, rewritten by the provider), no position weight in the
/// diagonal state weight, and a small velocity weight.
fn task_parameters(
    model: &RigidBodyModel,
    task: &FrameTask,
    s: &CartesianSettings,
) -> Result<mpc_config::params::Parameters, SimError> {
    let chain = model.chain();
    let mut p = arm_parameters(chain).map_err(|e| {
        SimError::Plant(crate::plant::PlantError::BadValue {
            what: "robot parameters",
            message: e.to_string(),
        })
    })?;
    let (n, ny) = (chain.dof(), task.ny());
    let d = |v: Vec<f64>| ParamValue::DoubleArray(v);
    let q: Vec<f64> = (0..n).flat_map(|_| [0.0, s.velocity_weight]).collect();
    let values = [
        ("Q_diag", d(q)),
        ("C_data", d(vec![0.0; ny * 2 * n])),
        ("W_diag", d(task.weights().to_vec())),
        ("output_offset", d(vec![0.0; ny])),
        ("output_reference", ParamValue::String("outputs".into())),
        ("prediction_model", ParamValue::String("along_plan".into())),
    ];
    for (name, value) in values {
        p.set(name, value).map_err(|error| SimError::Controller {
            call: "set_parameter",
            error: ControllerError::Config(error),
        })?;
    }
    Ok(p)
}

/// The loop's pieces, built.
struct Loop {
    manager: ControllerManager,
    writer: TaskPathWriter,
    path: CirclePath,
    model: RigidBodyModel,
    frame: model_urdf::FrameId,
    horizon: usize,
    dt: f64,
}

/// Builds the controller (with the task provider), the plant at `q0` at rest holding
/// gravity, and the manager, activated.
fn build(model: &RigidBodyModel, s: &CartesianSettings) -> Result<Loop, SimError> {
    let chain = model.chain();
    let tool = s.tool_link.clone().unwrap_or_else(|| default_tool(model));
    let q0 = s
        .start
        .clone()
        .or_else(|| start_pose(&chain.robot_name))
        .unwrap_or_else(|| chain.mid_range());
    let bad = |what: &'static str, message: String| {
        SimError::Plant(crate::plant::PlantError::BadValue { what, message })
    };
    let terms = [
        (TaskTerm::Position, [s.position_weight; 3]),
        (TaskTerm::Orientation, [s.orientation_weight; 3]),
    ];
    let task = FrameTask::new(model, &tool, &terms).map_err(|e| bad("tool_link", e.to_string()))?;
    let params = task_parameters(model, &task, s)?;
    let horizon = crate::arm::HORIZON as usize;
    let dt = crate::arm::DT;
    let frame = task.frame();
    // The start pose and the path through it.
    let mut kin = model.kinematics_workspace();
    model
        .forward_kinematics(&mut kin, &q0)
        .map_err(|e| bad("start", e.to_string()))?;
    let start = model
        .frame_placement(&kin, frame)
        .map_err(|e| bad("start", e.to_string()))?;
    let path = CirclePath::new(&start.position, &start.rotation, s);
    let q = path.orientation.quaternion();
    let initial = PoseReference::new(start.position.into(), [q.w, q.i, q.j, q.k])
        .map_err(|e| bad("start", e.to_string()))?;
    let nx = 2 * chain.dof();
    let general = task_general_terms(&task, nx, 0, horizon);
    let at = TaskPlacement {
        output_start: 0,
        row_start: 0,
    };
    let (provider, writer) = TaskStageTerms::new(
        model.clone(),
        StateLayout::Interleaved,
        task,
        at,
        horizon,
        initial,
        &general,
    )
    .map_err(|e| bad("task", e.to_string()))?;

    let mut controller = MpcController::new();
    controller.on_init().map_err(controller_err("on_init"))?;
    controller
        .set_parameters(params)
        .map_err(controller_err("set_parameters"))?;
    let settings = crate::settings::PredictionModelSettings {
        kind: crate::settings::PredictionModel::AlongPlan,
        linearize_at: q0.clone(),
        affine: true,
    };
    let prediction = crate::prediction::prediction_model(model, &settings, dt)?;
    controller
        .set_model(Box::new(prediction.model))
        .map_err(controller_err("set_model"))?;
    controller
        .set_linearizer(Box::new(model.linearizer()))
        .map_err(controller_err("set_linearizer"))?;
    controller
        .set_stage_terms(Box::new(provider))
        .map_err(controller_err("set_stage_terms"))?;
    let period = Duration::from_secs_f64(1.0 / s.update_rate);
    controller
        .set_expected_period(period)
        .map_err(controller_err("set_expected_period"))?;
    controller
        .on_configure()
        .map_err(controller_err("on_configure"))?;

    let at_rest = vec![0.0; q0.len()];
    let plant = Plant::new(model.clone(), 1.0 / s.physics_rate, &q0, &at_rest)?;
    let mut hw = SimulatedSystem::new(plant);
    let hold = model
        .static_hold(&q0)
        .map_err(|e| bad("start", e.to_string()))?;
    hw.command_values_mut().copy_from_slice(hold.as_slice());
    let _ = hw.write(Duration::ZERO, Duration::ZERO);
    let mut manager = ControllerManager::new(hw, controller)?;
    manager.activate().map_err(controller_err("on_activate"))?;
    Ok(Loop {
        manager,
        writer,
        path,
        model: model.clone(),
        frame,
        horizon,
        dt,
    })
}

impl Loop {
    /// The path for the prediction grid's times `t + T + k·dt`, published.
    fn write_path(&mut self, t: f64, period: f64) {
        let path = self.writer.path_mut();
        for k in 0..self.horizon {
            let tk = t + period + k as f64 * self.dt;
            path.poses[k] = PoseReference {
                position: self.path.position(tk),
                orientation: self.path.orientation,
            };
        }
        self.writer.publish();
    }

    /// The distance of the plant's tool from the path's start (after `errors`, which ran
    /// the forward kinematics at the plant's joints).
    fn travel(&self, kin: &mut KinematicsWorkspace) -> f64 {
        match self.model.frame_placement(kin, self.frame) {
            Ok(p) => (p.position - self.path.position(0.0)).norm(),
            Err(_) => 0.0,
        }
    }

    /// Position and orientation error of the plant's tool against the path at `t`.
    fn errors(&self, kin: &mut KinematicsWorkspace, t: f64) -> (f64, f64) {
        let q = self.manager.hardware().plant().position();
        if self.model.forward_kinematics(kin, q).is_err() {
            return (f64::INFINITY, f64::INFINITY);
        }
        let Ok(p) = self.model.frame_placement(kin, self.frame) else {
            return (f64::INFINITY, f64::INFINITY);
        };
        let rref = self.path.orientation.to_rotation_matrix().into_inner();
        let e = so3::log3(&(rref.transpose() * p.rotation));
        ((p.position - self.path.position(t)).norm(), e.norm())
    }
}

/// Runs the `cartesian` loop of the [module docs](self) on `model` and measures it.
/// Refuses an unknown tool link or a start pose of the wrong length (naming them), and
/// whatever the controller refuses at configure. Allocates its records up front; the loop
/// itself allocates nothing.
pub fn run_cartesian(
    model: &RigidBodyModel,
    s: &CartesianSettings,
) -> Result<CartesianSummary, SimError> {
    let mut l = build(model, s)?;
    let period = 1.0 / s.update_rate;
    let period_d = Duration::from_secs_f64(period);
    let cycles = (s.duration * s.update_rate).round() as u64;
    let steps = (s.physics_rate / s.update_rate).round().max(1.0) as u64;
    let mut kin = model.kinematics_workspace();
    let mut summary = CartesianSummary {
        cycles,
        position_rms: 0.0,
        position_max: 0.0,
        travel: 0.0,
        orientation_rms: 0.0,
        optimal: 0,
        approximate: 0,
        holds: 0,
        update_times: Vec::with_capacity(cycles as usize),
    };
    let (mut sp, mut so) = (0.0, 0.0);
    for c in 0..cycles {
        let t = c as f64 * period;
        let (ep, eo) = l.errors(&mut kin, t);
        summary.travel = summary.travel.max(l.travel(&mut kin));
        sp += ep * ep;
        so += eo * eo;
        summary.position_max = summary.position_max.max(ep);
        l.write_path(t, period);
        let t0 = Instant::now();
        let mc = l.manager.update(Duration::from_secs_f64(t), period_d);
        let wall = t0.elapsed();
        let report = l.manager.controller().last_cycle();
        let compute = report.map_or(wall, |r| r.compute_time);
        summary.update_times.push(compute.as_secs_f64());
        match mc.controller.map(|r| r.source) {
            Ok(CommandSource::Optimal) => summary.optimal += 1,
            Ok(CommandSource::Approximate) => summary.approximate += 1,
            _ => summary.holds += 1,
        }
        for _ in 0..steps {
            l.manager.hardware_mut().advance()?;
        }
    }
    let n = cycles.max(1) as f64;
    summary.position_rms = (sp / n).sqrt();
    summary.orientation_rms = (so / n).sqrt();
    Ok(summary)
}
