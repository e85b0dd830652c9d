//! # mpc-msgs
//!
//! The ROS 2 messages the framework speaks, as one set of plain Rust structs serving both the
//! bags (`mpc-rosbag`) and DDS (`mpc-ros2`): `std_msgs/Float64MultiArray` (references,
//! commands, diagnostics), `sensor_msgs/JointState`, `trajectory_msgs/JointTrajectory`,
//! `geometry_msgs/PoseStamped` (a tool pose and its reference), `nav_msgs/Path` (a tool path,
//! each pose stamped),
//! `control_msgs/JointTrajectoryControllerState`, the messages of the
//! `control_msgs/action/FollowJointTrajectory` action ([`follow_joint_trajectory`]), and what
//! they contain (`geometry_msgs` transforms and twists of multi-DOF points).
//!
//! Each type has two encodings that produce the same bytes:
//!
//! - a hand-written CDR codec ([`RosMessage::encode`] / [`RosMessage::decode_into`], module
//!   [`cdr`]): what bags are written and read with. It reuses the caller's buffers, checks
//!   every length against the bytes left before allocating, and names the field a truncated
//!   payload broke in;
//! - `serde` derives, with which ros2-client (RustDDS) puts the same types on the wire. With the
//!   feature `ros2-client` the types published or served (`Float64MultiArray`, `JointState`,
//!   `JointTrajectory`, `PoseStamped`, `Path`, `JointTrajectoryControllerState` and the action's
//!   goal, result and feedback) implement `ros2_client::Message`, and all but the latter three
//!   give their `MessageTypeName` (`type_name()`; the goal gives the action's,
//!   `action_type_name()`) — implemented here because the orphan rule allows it only in the
//!   crate of the type or of the trait.
//!
//! That both encodings agree byte for byte is a test of this crate (against the
//! `cdr-encoding` serializer RustDDS uses) and of `mpc-ros2` (against RustDDS's own adapter);
//! that the bytes, definitions and type hashes are what ROS 2 Jazzy tools read and write is
//! checked against PyPI `rosbags` (`mpc-rosbag`'s `independent_reader` test; for the
//! control_msgs types, fixtures `rosbags` wrote, `tests/py/control_fixtures.py`).
//!
//! Each type knows its ROS name, its concatenated `.msg` definition (what rosbag2 stores as the
//! MCAP schema, dependencies appended after a line of 80 `=` and a `MSG: pkg/Type` header) and
//! its RIHS01 type hash.
//!
//! ```
//! use mpc_msgs::{Float64MultiArray, RosMessage};
//! let mut payload = Vec::new();
//! Float64MultiArray::from_slice(&[1.0, -2.0]).encode(&mut payload).unwrap();
//! assert_eq!(&payload[..4], &mpc_msgs::cdr::ENCAPSULATION_HEADER);
//! assert_eq!(Float64MultiArray::decode(&payload).unwrap().data, [1.0, -2.0]);
//! ```
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod builtin_interfaces;
pub mod cdr;
mod control_msgs;
pub mod follow_joint_trajectory;
mod geometry_msgs;
mod multi_dof_trajectory;
mod nav_msgs;
#[cfg(feature = "ros2-client")]
mod ros2;
mod sensor_msgs;
mod std_msgs;
mod trajectory_msgs;

pub use builtin_interfaces::Time;
pub use control_msgs::{JointComponentTolerance, JointTolerance, JointTrajectoryControllerState};
pub use follow_joint_trajectory::{
    FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal, FollowJointTrajectoryResult,
};
pub use geometry_msgs::{Point, Pose, PoseStamped, Quaternion, Transform, Twist, Vector3};
pub use multi_dof_trajectory::{MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint};
pub use nav_msgs::Path;
pub use sensor_msgs::JointState;
pub use std_msgs::{Float64MultiArray, Header, MultiArrayDimension, MultiArrayLayout};
pub use trajectory_msgs::{Duration, JointTrajectory, JointTrajectoryPoint};

use crate::cdr::{CdrError, CdrReader, CdrWriter};

/// The separator line rosbag2 puts between a definition and each dependency.
macro_rules! separator {
    () => {
        "================================================================================\n"
    };
}
pub(crate) use separator;

/// A ROS 2 message type with its CDR wire format.
pub trait RosMessage: Sized + Default {
    /// Full ROS type name, e.g. `std_msgs/msg/Float64MultiArray`.
    const TYPE_NAME: &'static str;
    /// Concatenated `.msg` definition (MCAP schema encoding `ros2msg`).
    const DEFINITION: &'static str;
    /// RIHS01 type hash, e.g. `RIHS01_1025dd…`.
    const TYPE_HASH: &'static str;

    /// Writes the fields (no encapsulation header) in declaration order.
    ///
    /// # Errors
    ///
    /// [`CdrError::TooLong`] naming the field whose sequence or string has more elements than
    /// a `u32` length prefix holds.
    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError>;

    /// Reads the fields into `self`, reusing its allocations.
    ///
    /// # Errors
    ///
    /// [`CdrError::Truncated`] or [`CdrError::BadString`] naming the field and its body offset;
    /// `self` is then partly overwritten.
    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError>;

    /// Encodes into `buf` (cleared first): header `00 01 00 00` then the body. O(encoded
    /// size); allocates only when `buf` must grow.
    ///
    /// # Errors
    ///
    /// As [`write_fields`](Self::write_fields).
    fn encode(&self, buf: &mut Vec<u8>) -> Result<(), CdrError> {
        let mut w = CdrWriter::new(buf);
        self.write_fields(&mut w)
    }

    /// Decodes a whole payload (header included) into a new message: allocates its vectors
    /// and strings. Errors as [`decode_into`](Self::decode_into).
    fn decode(payload: &[u8]) -> Result<Self, CdrError> {
        let mut m = Self::default();
        m.decode_into(payload)?;
        Ok(m)
    }

    /// Decodes a whole payload into `self`, reusing its vectors and strings (it allocates only
    /// where a sequence or string outgrows what `self` held). O(payload length).
    ///
    /// # Errors
    ///
    /// [`CdrError::MissingHeader`] or [`CdrError::UnsupportedEncapsulation`] for the header,
    /// then as [`read_fields`](Self::read_fields), and [`CdrError::TrailingBytes`] when more
    /// than 7 bytes follow the last field. Never panics on any input.
    fn decode_into(&mut self, payload: &[u8]) -> Result<(), CdrError> {
        let mut r = CdrReader::new(payload)?;
        self.read_fields(&mut r)?;
        r.finish()
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_control;

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
