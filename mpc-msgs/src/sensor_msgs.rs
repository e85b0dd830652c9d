//! `sensor_msgs/msg/JointState`.

use super::{separator, Header, RosMessage};
use crate::cdr::{CdrError, CdrReader, CdrWriter};
use serde::{Deserialize, Serialize};

/// `sensor_msgs/msg/JointState`: named joints with position, velocity and effort.
///
/// As in ROS, `position`, `velocity` and `effort` are either empty or as long as `name`;
/// this type does not enforce it (a subscriber should match joints by name).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    /// Stamp and frame.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions, rad or m.
    pub position: Vec<f64>,
    /// Velocities, rad/s or m/s.
    pub velocity: Vec<f64>,
    /// Efforts, N·m or N.
    pub effort: Vec<f64>,
}

impl RosMessage for JointState {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/JointState";
    const DEFINITION: &'static str = concat!(
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        separator!(),
        "MSG: std_msgs/Header\n",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
        separator!(),
        "MSG: builtin_interfaces/Time\n",
        "int32 sec\nuint32 nanosec\n"
    );
    const TYPE_HASH: &'static str =
        "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.header.write(w)?;
        w.string_sequence("name", &self.name)?;
        w.f64_sequence("position", &self.position)?;
        w.f64_sequence("velocity", &self.velocity)?;
        w.f64_sequence("effort", &self.effort)
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.header.read_into(r)?;
        r.string_sequence_into("name", &mut self.name)?;
        r.f64_sequence_into("position", &mut self.position)?;
        r.f64_sequence_into("velocity", &mut self.velocity)?;
        r.f64_sequence_into("effort", &mut self.effort)
    }
}
