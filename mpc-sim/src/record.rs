//! What a run records, and the rosbag2 folder it becomes.
//!
//! During the run every controller cycle appends to a [`RunLog`] whose buffers are sized for
//! the whole run before the first cycle, so recording allocates nothing in the loop (and never
//! blocks on disk). After the run, [`RunLog::write_bag`] writes the rosbag2 folder with
//! mpc-rosbag, stamped with **sim time** (ns from 0):
//!
//! - `/mpc_controller/diagnostics` (`std_msgs/msg/Float64MultiArray`): the controller's
//!   diagnostics array (34 values for the RRBot without an estimator, layout in
//!   mpc-diagnostics);
//! - `/mpc_controller/reference` (`std_msgs/msg/Float64MultiArray`): the reference message
//!   sent (nx values, or N·nx with a `step` × `state` layout);
//! - `/joint_states` (`sensor_msgs/msg/JointState`): the plant's true position and velocity
//!   at the cycle start (what the controller read, unless `sim.sensors` alters it) and the
//!   effort the drive applied.
//!
//! A task-space run adds its own topics ([`ExtraTopics`]; the tool pose and its reference,
//! the distances: `mpc_sim::task::TaskTopics`, with feature `report`). With a
//! [hook](crate::sim::CycleHook) the reference topic carries the hook's message (empty for
//! the task scenarios that track the tool path).

use mpc_rosbag::msgs::{Float64MultiArray, JointState, MultiArrayDimension, Time};
use mpc_rosbag::{BagError, BagSummary, BagWriter, QosProfile, WriterOptions};
use std::collections::BTreeMap;
use std::path::Path;

/// Diagnostics topic.
pub const DIAGNOSTICS_TOPIC: &str = "/mpc_controller/diagnostics";
/// Reference topic.
pub const REFERENCE_TOPIC: &str = "/mpc_controller/reference";
/// Joint state topic.
pub const JOINT_STATES_TOPIC: &str = "/joint_states";

/// Every cycle of a run, in flat preallocated buffers: per cycle a time, a diagnostics array,
/// a reference message and the joints' positions, velocities and efforts, each of a length
/// fixed at construction.
#[derive(Debug, Clone)]
pub struct RunLog {
    joints: Vec<String>,
    diag_len: usize,
    ref_len: usize,
    /// States per step (for the reference layout).
    nx: usize,
    capacity: usize,
    times_ns: Vec<u64>,
    diagnostics: Vec<f64>,
    references: Vec<f64>,
    /// Per cycle: positions, velocities, efforts (each `joints.len()`).
    joint_states: Vec<f64>,
}

impl RunLog {
    /// Buffers for `cycles` cycles of `joints`, `diag_len` diagnostics and `ref_len`
    /// reference values (`nx` states per reference step, for the bag's layout). Allocates
    /// everything now: [`bytes_for`](Self::bytes_for) bytes.
    pub fn with_capacity(
        joints: Vec<String>,
        nx: usize,
        diag_len: usize,
        ref_len: usize,
        cycles: usize,
    ) -> Self {
        let n = joints.len();
        Self {
            diag_len,
            ref_len,
            nx,
            capacity: cycles,
            times_ns: Vec::with_capacity(cycles),
            diagnostics: Vec::with_capacity(cycles * diag_len),
            references: Vec::with_capacity(cycles * ref_len),
            joint_states: Vec::with_capacity(cycles * 3 * n),
            joints,
        }
    }

    /// Bytes the buffers of a run of `cycles` cycles take (8 per value and timestamp).
    pub fn bytes_for(joints: usize, diag_len: usize, ref_len: usize, cycles: usize) -> usize {
        cycles * (8 + 8 * (diag_len + ref_len + 3 * joints))
    }

    /// Cycles recorded.
    pub fn len(&self) -> usize {
        self.times_ns.len()
    }

    /// True before the first cycle.
    pub fn is_empty(&self) -> bool {
        self.times_ns.is_empty()
    }

    /// Appends one cycle; false (and nothing recorded) when the log is full or a slice has
    /// the wrong length. Never allocates.
    pub fn push(
        &mut self,
        time_ns: u64,
        diagnostics: &[f64],
        reference: &[f64],
        position: &[f64],
        velocity: &[f64],
        effort: &[f64],
    ) -> bool {
        let n = self.joints.len();
        if self.times_ns.len() == self.capacity
            || diagnostics.len() != self.diag_len
            || reference.len() != self.ref_len
            || position.len() != n
            || velocity.len() != n
            || effort.len() != n
        {
            return false;
        }
        self.times_ns.push(time_ns);
        self.diagnostics.extend_from_slice(diagnostics);
        self.references.extend_from_slice(reference);
        self.joint_states.extend_from_slice(position);
        self.joint_states.extend_from_slice(velocity);
        self.joint_states.extend_from_slice(effort);
        true
    }

    /// Timestamps (sim time, ns).
    pub fn times_ns(&self) -> &[u64] {
        &self.times_ns
    }

    /// The diagnostics array of cycle `k`; panics if `k ≥ len()`.
    pub fn diagnostics(&self, k: usize) -> &[f64] {
        &self.diagnostics[k * self.diag_len..(k + 1) * self.diag_len]
    }

    /// The reference message of cycle `k`; panics if `k ≥ len()` (and `ref_len > 0`).
    pub fn reference(&self, k: usize) -> &[f64] {
        &self.references[k * self.ref_len..(k + 1) * self.ref_len]
    }

    /// `(position, velocity, effort)` of cycle `k`; panics if `k ≥ len()` (with joints).
    pub fn joint_state(&self, k: usize) -> (&[f64], &[f64], &[f64]) {
        let n = self.joints.len();
        let s = &self.joint_states[k * 3 * n..(k + 1) * 3 * n];
        (&s[..n], &s[n..2 * n], &s[2 * n..])
    }

    /// True when every recorded number is finite. `O(recorded values)`.
    pub fn all_finite(&self) -> bool {
        self.diagnostics
            .iter()
            .chain(&self.references)
            .chain(&self.joint_states)
            .all(|v| v.is_finite())
    }

    /// Writes the bag folder `dir` (which must not exist). `custom_data` goes to
    /// `metadata.yaml` (scenario name, solver, ...). Returns the bag's summary; refuses what
    /// mpc-rosbag's writer refuses ([`BagError`]: an existing folder, an I/O error). Writes
    /// three messages per recorded cycle, reusing one buffer per topic.
    pub fn write_bag(
        &self,
        dir: &Path,
        custom_data: BTreeMap<String, String>,
    ) -> Result<BagSummary, BagError> {
        self.write_bag_with(dir, custom_data, None)
    }

    /// [`write_bag`](Self::write_bag) with a run's own topics (a task's tool pose), written
    /// cycle by cycle after the log's three; an error of `extra` stops the bag there.
    pub fn write_bag_with(
        &self,
        dir: &Path,
        custom_data: BTreeMap<String, String>,
        mut extra: Option<&mut dyn ExtraTopics>,
    ) -> Result<BagSummary, BagError> {
        let options = WriterOptions {
            custom_data,
            ..WriterOptions::default()
        };
        let mut w = BagWriter::create_with(dir, options)?;
        let qos = QosProfile::default_publisher();
        let diag_topic = w.add_topic::<Float64MultiArray>(DIAGNOSTICS_TOPIC, &qos)?;
        let ref_topic = w.add_topic::<Float64MultiArray>(REFERENCE_TOPIC, &qos)?;
        let js_topic = w.add_topic::<JointState>(JOINT_STATES_TOPIC, &qos)?;
        if let Some(x) = extra.as_mut() {
            x.add_topics(&mut w)?;
        }

        let mut diag = Float64MultiArray::default();
        let mut reference = Float64MultiArray::default();
        let steps = self.ref_len / self.nx.max(1);
        reference.layout.dim = if steps > 1 {
            vec![
                dim("step", steps as u32, self.ref_len as u32),
                dim("state", self.nx as u32, self.nx as u32),
            ]
        } else {
            vec![dim("state", self.ref_len as u32, self.ref_len as u32)]
        };
        let mut js = JointState {
            name: self.joints.clone(),
            ..Default::default()
        };
        for (k, &t) in self.times_ns.iter().enumerate() {
            diag.data.clear();
            diag.data.extend_from_slice(self.diagnostics(k));
            w.write(diag_topic, t, &diag)?;
            reference.data.clear();
            reference.data.extend_from_slice(self.reference(k));
            w.write(ref_topic, t, &reference)?;
            let (p, v, e) = self.joint_state(k);
            js.header.stamp = Time::from_nanos(t).unwrap_or_default();
            js.position.clear();
            js.position.extend_from_slice(p);
            js.velocity.clear();
            js.velocity.extend_from_slice(v);
            js.effort.clear();
            js.effort.extend_from_slice(e);
            w.write(js_topic, t, &js)?;
            if let Some(x) = extra.as_mut() {
                x.write_cycle(k, t, &mut w)?;
            }
        }
        w.finish()
    }
}

/// Topics a run adds to its bag beyond the log's (a task's tool pose and distances,
/// `mpc_sim::task::TaskTopics`), written cycle by cycle with them so that the bag is in
/// time order.
pub trait ExtraTopics {
    /// Adds the topics to the writer (before the first message).
    fn add_topics(&mut self, w: &mut BagWriter) -> Result<(), BagError>;
    /// Writes cycle `k`'s messages, stamped `t_ns` (sim time).
    fn write_cycle(&mut self, k: usize, t_ns: u64, w: &mut BagWriter) -> Result<(), BagError>;
}

/// A `dim` entry of a multi-array layout. Allocates the label.
pub fn dim(label: &str, size: u32, stride: u32) -> MultiArrayDimension {
    MultiArrayDimension {
        label: label.to_string(),
        size,
        stride,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_log_refuses_more() {
        let mut log = RunLog::with_capacity(vec!["a".into()], 2, 3, 2, 1);
        assert!(log.push(0, &[1.0; 3], &[0.0; 2], &[0.1], &[0.2], &[0.3]));
        assert!(!log.push(1, &[1.0; 3], &[0.0; 2], &[0.1], &[0.2], &[0.3]));
        assert_eq!(log.len(), 1);
        assert_eq!(log.joint_state(0), (&[0.1][..], &[0.2][..], &[0.3][..]));
    }
}
