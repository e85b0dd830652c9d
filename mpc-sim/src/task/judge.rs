//! Measuring a task run from its recorded joint states, independently of the controller's
//! linearisations: the tool's pose by forward kinematics against the path at the same
//! instant, the exact distance of every link capsule to the sphere or of every checked link
//! pair (`self_collision`), the tool's height above the table.

use super::geometry::link_poses;
use super::setup::TaskPlan;
use crate::error::SimError;
use crate::record::RunLog;
use crate::scenario::Scenario;
use mpc_collision::ClosestPairs;
use mpc_task::so3;

/// A tool position error above this (m) is "off the path", for
/// [`TaskMetrics::recovery_time`].
pub const ON_PATH: f64 = 1e-3;

/// The task quantities of every recorded cycle (sim time of the cycle start) whose forward
/// kinematics succeeded (a cycle whose pose cannot be computed is left out).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TaskRecord {
    /// The cycle times, ns.
    pub times_ns: Vec<u64>,
    /// The tool's position (world), m.
    pub tool_position: Vec<[f64; 3]>,
    /// The tool's orientation, quaternion `[w, x, y, z]`.
    pub tool_orientation: Vec<[f64; 4]>,
    /// The path's position at the same instant, m (`self_collision`: the tool's at the joint
    /// reference).
    pub reference_position: Vec<[f64; 3]>,
    /// The reference orientation at the same instant, `[w, x, y, z]` (the one held, but for
    /// `self_collision`).
    pub reference_orientation: Vec<[f64; 4]>,
    /// `|p − p_ref|`, m.
    pub position_error: Vec<f64>,
    /// `|log(R_refᵀ R)|`, rad.
    pub orientation_error: Vec<f64>,
    /// `obstacle`: the smallest exact distance between a link capsule and the sphere, m
    /// (empty otherwise).
    pub obstacle_distance: Vec<f64>,
    /// `self_collision`: the smallest exact distance between two link capsules of a checked
    /// pair, m (empty otherwise).
    pub self_distance: Vec<f64>,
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
    /// `obstacle`: the longest time from the path leaving the sphere (the reference position
    /// passing out of it, [`TaskRecord::sphere_passes`]) until the tool is back within
    /// [`ON_PATH`] of the path, s — whichever link held the tool off. 0 when the path never
    /// left the sphere; infinite when the tool was not back before the path entered the
    /// sphere again or the run ended.
    pub recovery_time: Option<f64>,
    /// `table`: the tool's lowest height above the table plane, m (negative: below).
    pub min_table_clearance: Option<f64>,
    /// `self_collision`: the smallest distance between two link capsules of a checked pair
    /// over the run, m.
    pub min_self_distance: Option<f64>,
}

/// Measures the runs of one task scenario.
#[derive(Debug, Clone)]
pub struct TaskJudge {
    plan: TaskPlan,
}

impl TaskJudge {
    /// The judge of `scenario`'s task (`None` without `sim.task`); refuses what
    /// [`TaskPlan::of`] refuses. Allocates (setup time).
    pub fn new(scenario: &Scenario) -> Result<Option<Self>, SimError> {
        Ok(TaskPlan::of(scenario)?.map(|plan| Self { plan }))
    }

    /// The plan measured against.
    pub fn plan(&self) -> &TaskPlan {
        &self.plan
    }

    /// The task quantities of every cycle of `log`. Allocates (after the run); per cycle the
    /// forward kinematics and, with a scene, one closest-pair query (a failed query records
    /// NaN).
    pub fn record(&self, log: &RunLog) -> TaskRecord {
        let p = &self.plan;
        let model = &p.model;
        let mut kin = model.kinematics_workspace();
        let mut scene = p.scene.clone();
        let mut poses = Vec::new();
        let mut one = ClosestPairs::with_capacity(1);
        let mut q_fold = p.q0.clone();
        let mut kin_ref = model.kinematics_workspace();
        let obstacles = p
            .sphere_centre
            .iter()
            .map(|c| [c.x, c.y, c.z, p.settings.obstacle.radius])
            .collect();
        let mut out = TaskRecord {
            obstacles,
            ..TaskRecord::default()
        };
        for (k, &t_ns) in log.times_ns().iter().enumerate() {
            let (q, _, _) = log.joint_state(k);
            let t = t_ns as f64 * 1e-9;
            let Some(reference) = p.reference_pose(t, &mut q_fold, &mut kin_ref) else {
                continue;
            };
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
            let q_ref = reference.orientation;
            out.reference_position.push(reference.position.into());
            out.reference_orientation
                .push([q_ref.w, q_ref.i, q_ref.j, q_ref.k]);
            out.position_error
                .push((tool.position - reference.position).norm());
            let r_ref = q_ref.to_rotation_matrix().into_inner();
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
                let d = d.unwrap_or(f64::NAN);
                match p.fold {
                    Some(_) => out.self_distance.push(d),
                    None => out.obstacle_distance.push(d),
                }
            }
        }
        out
    }
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

impl TaskRecord {
    /// The run's [`TaskMetrics`] (zeros for an empty record). `O(entries)`; the recovery
    /// time allocates its list of passes.
    pub fn metrics(&self) -> TaskMetrics {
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
            recovery_time: (!self.obstacle_distance.is_empty()).then(|| self.recovery()),
            min_table_clearance: min(&self.table_clearance),
            min_self_distance: min(&self.self_distance),
        }
    }

    /// Whether the path's position at record entry `k` is inside an obstacle sphere
    /// (`false` without obstacles); panics if there is no entry `k`.
    pub fn path_inside(&self, k: usize) -> bool {
        let r = self.reference_position[k];
        self.obstacles.iter().any(|o| {
            let d2: f64 = (0..3).map(|i| (r[i] - o[i]).powi(2)).sum();
            d2.sqrt() <= o[3]
        })
    }

    /// The path's passages through the obstacle spheres as record entries `(entry, exit)`:
    /// the first entry inside and the first outside again (a passage the run ended in has
    /// no exit and is left out). Allocates.
    pub fn sphere_passes(&self) -> Vec<(usize, usize)> {
        let n = self.reference_position.len();
        let mut passes = Vec::new();
        let mut entry = None;
        for k in 0..n {
            match (entry, self.path_inside(k)) {
                (None, true) => entry = Some(k),
                (Some(e), false) => {
                    passes.push((e, k));
                    entry = None;
                }
                _ => {}
            }
        }
        passes
    }

    /// See [`TaskMetrics::recovery_time`].
    fn recovery(&self) -> f64 {
        let passes = self.sphere_passes();
        let n = self.position_error.len();
        let mut worst = 0.0f64;
        for (i, &(_, exit)) in passes.iter().enumerate() {
            let until = passes.get(i + 1).map_or(n, |p| p.0);
            let back = (exit..until).find(|&j| self.position_error[j] <= ON_PATH);
            let time = back.map_or(f64::INFINITY, |j| {
                (self.times_ns[j] - self.times_ns[exit]) as f64 * 1e-9
            });
            worst = worst.max(time);
        }
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path along `x` through a sphere of radius 0.05 at the origin, 1 m/s, 1 ms apart
    /// (inside from 0.15 s to 0.25 s), the tool `error(t)` off it.
    fn record(error: impl Fn(f64) -> f64) -> TaskRecord {
        let n = 600;
        let t = |k: usize| k as f64 * 1e-3;
        TaskRecord {
            times_ns: (0..n).map(|k| k as u64 * 1_000_000).collect(),
            reference_position: (0..n).map(|k| [t(k) - 0.2, 0.0, 0.0]).collect(),
            position_error: (0..n).map(|k| error(t(k))).collect(),
            obstacle_distance: vec![0.02; n],
            obstacles: vec![[0.0, 0.0, 0.0, 0.05]],
            ..TaskRecord::default()
        }
    }

    #[test]
    fn recovery_counts_from_the_path_leaving_the_sphere() {
        let r = record(|t| if (0.1..0.4).contains(&t) { 0.05 } else { 0.0 });
        let passes = r.sphere_passes();
        assert_eq!(passes.len(), 1);
        let (entry, exit) = passes[0];
        assert!((entry as f64 * 1e-3 - 0.15).abs() < 2e-3, "{entry}");
        assert!((exit as f64 * 1e-3 - 0.25).abs() < 2e-3, "{exit}");
        let back = r.metrics().recovery_time.unwrap();
        assert!((back - 0.15).abs() < 2e-3, "{back}");
    }

    #[test]
    fn a_tool_never_back_or_a_path_that_never_left_is_judged_as_documented() {
        let never = record(|t| if t > 0.1 { 0.05 } else { 0.0 });
        assert_eq!(never.metrics().recovery_time, Some(f64::INFINITY));
        let mut inside = record(|_| 0.0);
        inside.obstacles = vec![[0.0, 0.0, 0.0, 1.0]];
        assert!(inside.sphere_passes().is_empty());
        assert_eq!(inside.metrics().recovery_time, Some(0.0));
        let mut none = record(|_| 0.0);
        none.obstacle_distance.clear();
        assert_eq!(none.metrics().recovery_time, None);
    }
}
