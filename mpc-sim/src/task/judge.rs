//! Measuring a task run from its recorded joint states, independently of the controller's
//! linearisations: the tool's pose by forward kinematics against the path at the same
//! instant, the exact distance of every link capsule to the sphere, the tool's height above
//! the table.

use super::geometry::link_poses;
use super::setup::TaskPlan;
use crate::error::SimError;
use crate::record::RunLog;
use crate::scenario::Scenario;
use mpc_collision::ClosestPairs;
use mpc_task::so3;

/// How close to `d_safe` (m) the sphere's nearest capsule counts as held off by it, for
/// [`TaskMetrics::recovery_time`].
pub const CONTACT_BAND: f64 = 0.005;

/// A tool pose error above this (m) is "off the path", for [`TaskMetrics::recovery_time`].
pub const ON_PATH: f64 = 1e-3;

/// The task quantities of every recorded cycle (sim time of the cycle start).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TaskRecord {
    /// The cycle times, ns.
    pub times_ns: Vec<u64>,
    /// The tool's position (world), m.
    pub tool_position: Vec<[f64; 3]>,
    /// The tool's orientation, quaternion `[w, x, y, z]`.
    pub tool_orientation: Vec<[f64; 4]>,
    /// The path's position at the same instant, m.
    pub reference_position: Vec<[f64; 3]>,
    /// The orientation held, `[w, x, y, z]`.
    pub reference_orientation: [f64; 4],
    /// `|p − p_ref|`, m.
    pub position_error: Vec<f64>,
    /// `|log(R_refᵀ R)|`, rad.
    pub orientation_error: Vec<f64>,
    /// `obstacle`: the smallest exact distance between a link capsule and the sphere, m
    /// (empty otherwise).
    pub obstacle_distance: Vec<f64>,
    /// `table`: the tool's height above the table plane, m (negative below; empty
    /// otherwise).
    pub table_clearance: Vec<f64>,
    /// The obstacles, each `[x, y, z, radius]` (a sphere's centre in the root frame and its
    /// radius, m; empty without).
    pub obstacles: Vec<[f64; 4]>,
}

/// What a task run achieved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskMetrics {
    /// RMS of the tool's position error, m.
    pub position_rms: f64,
    /// Largest position error, m.
    pub position_max: f64,
    /// RMS of the orientation error angle, rad.
    pub orientation_rms: f64,
    /// Largest distance of the tool from its start, m: how far the run took it.
    pub travel: f64,
    /// `obstacle`: the smallest link–sphere distance over the run, m.
    pub min_obstacle_distance: Option<f64>,
    /// `obstacle`: the longest time from the end of a contact (the nearest capsule within
    /// [`CONTACT_BAND`] of `d_safe`) until the tool is back within [`ON_PATH`] of the path,
    /// s (0 without contact; infinite when it never came back, or the run ended in contact).
    pub recovery_time: Option<f64>,
    /// `table`: the tool's lowest height above the table plane, m (negative: below).
    pub min_table_clearance: Option<f64>,
}

/// Measures the runs of one task scenario.
#[derive(Debug, Clone)]
pub struct TaskJudge {
    plan: TaskPlan,
}

impl TaskJudge {
    /// The judge of `scenario`'s task (`None` without `sim.task`); refuses what
    /// [`TaskPlan::of`] refuses.
    pub fn new(scenario: &Scenario) -> Result<Option<Self>, SimError> {
        Ok(TaskPlan::of(scenario)?.map(|plan| Self { plan }))
    }

    /// The plan measured against.
    pub fn plan(&self) -> &TaskPlan {
        &self.plan
    }

    /// The task quantities of every cycle of `log`. Allocates (after the run).
    pub fn record(&self, log: &RunLog) -> TaskRecord {
        let p = &self.plan;
        let model = &p.model;
        let mut kin = model.kinematics_workspace();
        let mut scene = p.scene.clone();
        let mut poses = Vec::new();
        let mut one = ClosestPairs::with_capacity(1);
        let q_ref = p.path.orientation;
        let r_ref = q_ref.to_rotation_matrix().into_inner();
        let obstacles = p
            .sphere_centre
            .iter()
            .map(|c| [c.x, c.y, c.z, p.settings.obstacle.radius])
            .collect();
        let mut out = TaskRecord {
            reference_orientation: [q_ref.w, q_ref.i, q_ref.j, q_ref.k],
            obstacles,
            ..TaskRecord::default()
        };
        for (k, &t_ns) in log.times_ns().iter().enumerate() {
            let (q, _, _) = log.joint_state(k);
            let t = t_ns as f64 * 1e-9;
            let reference = p.path.position(t);
            let placement = model
                .forward_kinematics(&mut kin, q)
                .ok()
                .and_then(|()| model.frame_placement(&kin, p.frame).ok());
            let Some(tool) = placement else {
                continue;
            };
            let quat = nalgebra::UnitQuaternion::from_matrix(&tool.rotation);
            out.times_ns.push(t_ns);
            out.tool_position.push(tool.position.into());
            out.tool_orientation.push([quat.w, quat.i, quat.j, quat.k]);
            out.reference_position.push(reference.into());
            out.position_error.push((tool.position - reference).norm());
            let e = so3::log3(&(r_ref.transpose() * tool.rotation));
            out.orientation_error.push(e.norm());
            if let Some(height) = p.table_height {
                out.table_clearance.push(tool.position.z - height);
            }
            if let Some(scene) = scene.as_mut() {
                link_poses(model, &mut kin, scene, q, &mut poses);
                let d = scene
                    .closest_pairs(&poses, 0.0, f64::MAX, &mut one)
                    .ok()
                    .and_then(|()| one.as_slice().first().map(|c| c.contact.distance));
                out.obstacle_distance.push(d.unwrap_or(f64::NAN));
            }
        }
        out
    }
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

impl TaskRecord {
    /// The run's [`TaskMetrics`]; `safety` is the obstacle's `d_safe`, m.
    pub fn metrics(&self, safety: f64) -> TaskMetrics {
        let start = self.tool_position.first().copied().unwrap_or_default();
        let travel = self
            .tool_position
            .iter()
            .map(|p| {
                let d: f64 = (0..3).map(|i| (p[i] - start[i]).powi(2)).sum();
                d.sqrt()
            })
            .fold(0.0, f64::max);
        let min =
            |v: &[f64]| (!v.is_empty()).then(|| v.iter().copied().fold(f64::INFINITY, f64::min));
        TaskMetrics {
            position_rms: rms(&self.position_error),
            position_max: self.position_error.iter().copied().fold(0.0, f64::max),
            orientation_rms: rms(&self.orientation_error),
            travel,
            min_obstacle_distance: min(&self.obstacle_distance),
            recovery_time: (!self.obstacle_distance.is_empty()).then(|| self.recovery(safety)),
            min_table_clearance: min(&self.table_clearance),
        }
    }

    /// See [`TaskMetrics::recovery_time`].
    fn recovery(&self, safety: f64) -> f64 {
        let contact = |k: usize| self.obstacle_distance[k] < safety + CONTACT_BAND;
        let n = self.obstacle_distance.len();
        let mut worst = 0.0f64;
        for k in 1..n {
            if !contact(k - 1) || contact(k) {
                continue;
            }
            let back = (k..n).find(|&j| self.position_error[j] <= ON_PATH || contact(j));
            let time = match back {
                Some(j) if !contact(j) => (self.times_ns[j] - self.times_ns[k]) as f64 * 1e-9,
                Some(_) => 0.0, // in contact again before it was back: that one counts
                None => f64::INFINITY,
            };
            worst = worst.max(time);
        }
        // Still held off when the run ended: it did not come back within the run.
        if n > 0 && contact(n - 1) {
            return f64::INFINITY;
        }
        worst
    }
}
