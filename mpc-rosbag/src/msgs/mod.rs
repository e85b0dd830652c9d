//! ROS 2 message types as plain Rust structs, with hand-written CDR encode/decode.
//!
//! Independent of bags: a DDS node can publish and subscribe these directly (see
//! [`RosMessage::encode`] / [`RosMessage::decode`]). Each type knows its ROS name, its
//! concatenated `.msg` definition (what rosbag2 stores as the MCAP schema, dependencies
//! appended after a line of 80 `=` and a `MSG: pkg/Type` header) and its RIHS01 type hash.
//!
//! The definitions and hashes are byte-identical to what PyPI `rosbags` generates for
//! ROS 2 Jazzy (checked by the `independent_reader` integration test).

mod builtin_interfaces;
mod sensor_msgs;
mod std_msgs;

pub use builtin_interfaces::Time;
pub use sensor_msgs::JointState;
pub use std_msgs::{Float64MultiArray, Header, MultiArrayDimension, MultiArrayLayout};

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
    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError>;

    /// Reads the fields into `self`, reusing its allocations.
    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError>;

    /// Encodes into `buf` (cleared first): header `00 01 00 00` then the body.
    fn encode(&self, buf: &mut Vec<u8>) -> Result<(), CdrError> {
        let mut w = CdrWriter::new(buf);
        self.write_fields(&mut w)
    }

    /// Decodes a whole payload (header included).
    fn decode(payload: &[u8]) -> Result<Self, CdrError> {
        let mut m = Self::default();
        m.decode_into(payload)?;
        Ok(m)
    }

    /// Decodes a whole payload into `self`, reusing its vectors and strings.
    fn decode_into(&mut self, payload: &[u8]) -> Result<(), CdrError> {
        let mut r = CdrReader::new(payload)?;
        self.read_fields(&mut r)?;
        r.finish()
    }
}

#[cfg(test)]
mod tests;
