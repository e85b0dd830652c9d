//! A task run's bag topics, from its [`TaskRecord`]: the tool pose and the path's pose at
//! the same instant as `geometry_msgs/PoseStamped` (in the URDF's root frame, so RViz and
//! Foxglove draw them over the robot model), and the distance to the obstacle, the smallest
//! self-collision pair distance and the height above the table as one-value
//! `std_msgs/Float64MultiArray`s, and the obstacles once, at the
//! first cycle, as a `std_msgs/Float64MultiArray` of `[x, y, z, radius]` per sphere (layout
//! `obstacle` × `center_xyz_radius`). The topic names are mpc-report's (`mpc_report::task`),
//! which plots them.

use super::judge::TaskRecord;
use crate::record::{dim, ExtraTopics};
use mpc_report::task::{
    OBSTACLES_TOPIC, OBSTACLE_DISTANCE_TOPIC, SELF_DISTANCE_TOPIC, TABLE_CLEARANCE_TOPIC,
    TOOL_POSE_TOPIC, TOOL_REFERENCE_TOPIC,
};
use mpc_rosbag::msgs::{Float64MultiArray, Pose, PoseStamped, Time};
use mpc_rosbag::{BagError, BagWriter, QosProfile, Topic};

/// The [`ExtraTopics`] of a task run.
pub struct TaskTopics<'a> {
    record: &'a TaskRecord,
    frame_id: String,
    next: usize,
    topics: Option<[Topic<PoseStamped>; 2]>,
    obstacle: Option<Topic<Float64MultiArray>>,
    table: Option<Topic<Float64MultiArray>>,
    self_distance: Option<Topic<Float64MultiArray>>,
    obstacles: Option<Topic<Float64MultiArray>>,
}

impl<'a> TaskTopics<'a> {
    /// The topics of `record`, poses in `frame_id` (the URDF's root link).
    pub fn new(record: &'a TaskRecord, frame_id: &str) -> Self {
        Self {
            record,
            frame_id: frame_id.to_string(),
            next: 0,
            topics: None,
            obstacle: None,
            table: None,
            self_distance: None,
            obstacles: None,
        }
    }

    fn pose(&self, t_ns: u64, pose: Pose) -> PoseStamped {
        let mut m = PoseStamped {
            pose,
            ..Default::default()
        };
        m.header.stamp = Time::from_nanos(t_ns).unwrap_or_default();
        m.header.frame_id.clone_from(&self.frame_id);
        m
    }
}

/// The obstacles as one message: `[x, y, z, radius]` per sphere.
fn spheres(obstacles: &[[f64; 4]]) -> Float64MultiArray {
    let flat: Vec<f64> = obstacles.iter().flatten().copied().collect();
    let mut m = Float64MultiArray::from_slice(&flat);
    let n = obstacles.len() as u32;
    m.layout.dim = vec![dim("obstacle", n, 4 * n), dim("center_xyz_radius", 4, 1)];
    m
}

fn scalar(v: f64) -> Float64MultiArray {
    let mut m = Float64MultiArray::from_slice(&[v]);
    m.layout.dim = vec![dim("value", 1, 1)];
    m
}

impl ExtraTopics for TaskTopics<'_> {
    fn add_topics(&mut self, w: &mut BagWriter) -> Result<(), BagError> {
        let qos = QosProfile::default_publisher();
        self.topics = Some([
            w.add_topic::<PoseStamped>(TOOL_POSE_TOPIC, &qos)?,
            w.add_topic::<PoseStamped>(TOOL_REFERENCE_TOPIC, &qos)?,
        ]);
        if !self.record.obstacle_distance.is_empty() {
            self.obstacle = Some(w.add_topic(OBSTACLE_DISTANCE_TOPIC, &qos)?);
        }
        if !self.record.table_clearance.is_empty() {
            self.table = Some(w.add_topic(TABLE_CLEARANCE_TOPIC, &qos)?);
        }
        if !self.record.self_distance.is_empty() {
            self.self_distance = Some(w.add_topic(SELF_DISTANCE_TOPIC, &qos)?);
        }
        if !self.record.obstacles.is_empty() {
            self.obstacles = Some(w.add_topic(OBSTACLES_TOPIC, &qos)?);
        }
        Ok(())
    }

    /// Writes the record's entries stamped `t_ns` (the record skips a cycle whose pose could
    /// not be computed, so it is matched by time, not by `k`).
    fn write_cycle(&mut self, _k: usize, t_ns: u64, w: &mut BagWriter) -> Result<(), BagError> {
        let r = self.record;
        let Some([tool, reference]) = self.topics else {
            return Ok(());
        };
        if let Some(topic) = self.obstacles.take() {
            w.write(topic, t_ns, &spheres(&r.obstacles))?;
        }
        while self.next < r.times_ns.len() && r.times_ns[self.next] <= t_ns {
            let i = self.next;
            self.next += 1;
            if r.times_ns[i] != t_ns {
                continue;
            }
            let p = Pose::from_arrays(r.tool_position[i], r.tool_orientation[i]);
            w.write(tool, t_ns, &self.pose(t_ns, p))?;
            let q = Pose::from_arrays(r.reference_position[i], r.reference_orientation[i]);
            w.write(reference, t_ns, &self.pose(t_ns, q))?;
            if let (Some(topic), Some(&d)) = (self.obstacle, r.obstacle_distance.get(i)) {
                w.write(topic, t_ns, &scalar(d))?;
            }
            if let (Some(topic), Some(&h)) = (self.table, r.table_clearance.get(i)) {
                w.write(topic, t_ns, &scalar(h))?;
            }
            if let (Some(topic), Some(&d)) = (self.self_distance, r.self_distance.get(i)) {
                w.write(topic, t_ns, &scalar(d))?;
            }
        }
        Ok(())
    }
}
