//! A task-space run's own topics, when its bag has them: the tool pose against its reference
//! (`geometry_msgs/PoseStamped`), the distance to an obstacle, the smallest distance between
//! two of the arm's links and the height above a table
//! (`std_msgs/Float64MultiArray`, one value per message) — read into time series of the
//! task-space path, its error and the distances, for
//! [`plot::task_plot`](crate::plot::task_plot). The obstacles' topic ([`OBSTACLES_TOPIC`]) is
//! for viewers; the report does not read it.

use std::path::Path;

use mpc_rosbag::msgs::{Float64MultiArray, PoseStamped, Quaternion};
use mpc_rosbag::Bag;

use crate::error::ReportError;

/// The tool's pose (what mpc-sim's task scenarios record).
pub const TOOL_POSE_TOPIC: &str = "/task/tool_pose";
/// The path's pose at the same instant.
pub const TOOL_REFERENCE_TOPIC: &str = "/task/tool_pose_reference";
/// The smallest distance between the arm and an obstacle, m.
pub const OBSTACLE_DISTANCE_TOPIC: &str = "/task/obstacle_distance";
/// The smallest distance between two of the arm's link capsules (a checked self-collision
/// pair), m.
pub const SELF_DISTANCE_TOPIC: &str = "/task/self_distance";
/// The tool's height above a table plane, m.
pub const TABLE_CLEARANCE_TOPIC: &str = "/task/table_clearance";
/// The obstacles (spheres, `[x, y, z, radius]` each, m), once at the start.
pub const OBSTACLES_TOPIC: &str = "/task/obstacles";

/// The task-space series of one run, each on its own message times (s from the bag's first
/// tool pose).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TaskData {
    /// Times of the pose series, s.
    pub times_s: Vec<f64>,
    /// The tool's position, m (root frame), at the tool poses that have a reference with the
    /// same stamp.
    pub tool_position: Vec<[f64; 3]>,
    /// The reference's position at the same instants, m.
    pub reference_position: Vec<[f64; 3]>,
    /// `|p − p_ref|`, m, at the tool poses that have a reference with the same stamp.
    pub position_error: Vec<f64>,
    /// The rotation angle between the tool's orientation and its reference's, rad.
    pub orientation_error: Vec<f64>,
    /// `(t, distance)` to the obstacle, s and m (empty without the topic).
    pub obstacle_distance: Vec<(f64, f64)>,
    /// `(t, height)` above the table, s and m (empty without the topic).
    pub table_clearance: Vec<(f64, f64)>,
    /// `(t, distance)` of the closest self-collision pair, s and m (empty without the topic).
    pub self_distance: Vec<(f64, f64)>,
}

/// The angle of `a⁻¹ b` for unit quaternions, rad, in `[0, π]`.
fn angle_between(a: &Quaternion, b: &Quaternion) -> f64 {
    let dot = a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z;
    2.0 * dot.abs().min(1.0).acos()
}

impl TaskData {
    /// The task series of the bag at `path`, `None` when it has no tool pose topic. The tool
    /// poses are paired with the reference of the same log time (poses without one are
    /// left out); a distance message contributes its first value. Each topic is read whole
    /// into memory, one pass over the bag per topic: O(messages of the bag × topics read).
    ///
    /// # Errors
    ///
    /// [`ReportError::Bag`] when the bag cannot be opened, or a message of these topics does
    /// not decode or has another type (naming the topic).
    pub fn load(path: impl AsRef<Path>) -> Result<Option<Self>, ReportError> {
        let bag = Bag::open(path.as_ref())?;
        if bag.topic(TOOL_POSE_TOPIC).is_none() {
            return Ok(None);
        }
        let tool = bag.read_all::<PoseStamped>(TOOL_POSE_TOPIC)?;
        let reference = if bag.topic(TOOL_REFERENCE_TOPIC).is_some() {
            bag.read_all::<PoseStamped>(TOOL_REFERENCE_TOPIC)?
        } else {
            Vec::new()
        };
        let t0 = tool.first().map_or(0, |m| m.log_time_ns);
        let secs = |t: u64| t.saturating_sub(t0) as f64 * 1e-9;
        let mut out = Self::default();
        let mut r = reference.iter().peekable();
        for m in &tool {
            while r.peek().is_some_and(|x| x.log_time_ns < m.log_time_ns) {
                r.next();
            }
            let Some(x) = r.peek().filter(|x| x.log_time_ns == m.log_time_ns) else {
                continue;
            };
            let (p, q) = (&m.message.pose, &x.message.pose);
            let d = [
                p.position.x - q.position.x,
                p.position.y - q.position.y,
                p.position.z - q.position.z,
            ];
            out.times_s.push(secs(m.log_time_ns));
            out.tool_position
                .push([p.position.x, p.position.y, p.position.z]);
            out.reference_position
                .push([q.position.x, q.position.y, q.position.z]);
            out.position_error
                .push(d.iter().map(|v| v * v).sum::<f64>().sqrt());
            out.orientation_error
                .push(angle_between(&p.orientation, &q.orientation));
        }
        for (topic, series) in [
            (OBSTACLE_DISTANCE_TOPIC, &mut out.obstacle_distance),
            (TABLE_CLEARANCE_TOPIC, &mut out.table_clearance),
            (SELF_DISTANCE_TOPIC, &mut out.self_distance),
        ] {
            if bag.topic(topic).is_none() {
                continue;
            }
            for m in bag.read_all::<Float64MultiArray>(topic)? {
                if let Some(&v) = m.message.data.first() {
                    series.push((secs(m.log_time_ns), v));
                }
            }
        }
        Ok(Some(out))
    }

    /// RMS of the position error, m (0 without paired poses).
    pub fn position_rms(&self) -> f64 {
        rms(&self.position_error)
    }

    /// RMS of the orientation error, rad (0 without paired poses).
    pub fn orientation_rms(&self) -> f64 {
        rms(&self.orientation_error)
    }

    /// The smallest obstacle distance, m (`None` when the series is empty).
    pub fn min_obstacle_distance(&self) -> Option<f64> {
        min(&self.obstacle_distance)
    }

    /// The smallest self-collision pair distance, m (`None` when the series is empty).
    pub fn min_self_distance(&self) -> Option<f64> {
        min(&self.self_distance)
    }

    /// The lowest height above the table, m (`None` when the series is empty).
    pub fn min_table_clearance(&self) -> Option<f64> {
        min(&self.table_clearance)
    }

    /// The task rows of a report, as a Markdown list.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "Task space (tool pose against its reference, same instant):\n\n\
             - position error RMS: {:.4} mm (max {:.4} mm)\n\
             - orientation error RMS: {:.6} rad\n",
            self.position_rms() * 1e3,
            self.position_error.iter().copied().fold(0.0, f64::max) * 1e3,
            self.orientation_rms()
        );
        if let Some(d) = self.min_obstacle_distance() {
            s.push_str(&format!(
                "- smallest distance to the obstacle: {:.2} mm\n",
                d * 1e3
            ));
        }
        if let Some(d) = self.min_self_distance() {
            s.push_str(&format!(
                "- smallest distance between two links (self-collision pairs): {:.2} mm\n",
                d * 1e3
            ));
        }
        if let Some(h) = self.min_table_clearance() {
            s.push_str(&format!(
                "- lowest height above the table: {:.3} mm\n",
                h * 1e3
            ));
        }
        s
    }
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

fn min(v: &[(f64, f64)]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().map(|p| p.1).fold(f64::INFINITY, f64::min))
}
