//! The ROS 2 messages the node speaks, as serde structs for ros2-client.
//!
//! ros2-client serialises a message with serde into CDR (XCDR1, little-endian), field by field
//! in declaration order, so each struct here mirrors its `.msg` file exactly:
//!
//! ```text
//! std_msgs/MultiArrayDimension   string label, uint32 size, uint32 stride
//! std_msgs/MultiArrayLayout      MultiArrayDimension[] dim, uint32 data_offset
//! std_msgs/Float64MultiArray     MultiArrayLayout layout, float64[] data
//! builtin_interfaces/Time        int32 sec, uint32 nanosec
//! std_msgs/Header                builtin_interfaces/Time stamp, string frame_id
//! sensor_msgs/JointState         Header header, string[] name, float64[] position,
//!                                float64[] velocity, float64[] effort
//! ```
//!
//! The same types exist in `mpc-rosbag` with a hand-written CDR codec (for bags); those are not
//! serde types, so these mirrors exist for the DDS side. A test checks that both produce the same
//! bytes, and [`From`] conversions go both ways where `mpc-rosbag` is available to the caller.

use ros2_client::{Message, MessageTypeName};
use serde::{Deserialize, Serialize};

/// `std_msgs/msg/MultiArrayDimension`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    /// Label of the dimension.
    pub label: String,
    /// Size of the dimension.
    pub size: u32,
    /// Stride of the dimension.
    pub stride: u32,
}

/// `std_msgs/msg/MultiArrayLayout`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    /// Dimensions, outermost first.
    pub dim: Vec<MultiArrayDimension>,
    /// Padding elements at the front of `data`.
    pub data_offset: u32,
}

/// `std_msgs/msg/Float64MultiArray`: the reference, diagnostics and effort command topics.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64MultiArray {
    /// Layout (empty for a flat vector, which is all this node sends or expects).
    pub layout: MultiArrayLayout,
    /// The values.
    pub data: Vec<f64>,
}

impl Float64MultiArray {
    /// A flat array (empty layout).
    pub fn from_slice(data: &[f64]) -> Self {
        Self {
            layout: MultiArrayLayout::default(),
            data: data.to_vec(),
        }
    }

    /// The ROS type name, `std_msgs/msg/Float64MultiArray`.
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("std_msgs", "Float64MultiArray")
    }
}

impl Message for Float64MultiArray {}

/// `builtin_interfaces/msg/Time`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

impl Time {
    /// From a duration since the epoch of the clock used (saturating at `i32::MAX` s).
    pub fn from_duration(d: std::time::Duration) -> Self {
        Self {
            sec: i32::try_from(d.as_secs()).unwrap_or(i32::MAX),
            nanosec: d.subsec_nanos(),
        }
    }

    /// Wall-clock time now (ROS's default clock).
    pub fn now() -> Self {
        Self::from_duration(
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap_or_default(),
        )
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    /// Acquisition time.
    pub stamp: Time,
    /// Coordinate frame.
    pub frame_id: String,
}

/// `sensor_msgs/msg/JointState`: what `joint_state_broadcaster` publishes on `/joint_states`.
/// Joints may come in any order and a message may carry joints the controller does not use;
/// see [`JointStateMap`](crate::joint_state::JointStateMap).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    /// Stamp and frame.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions (rad or m), empty or one per name.
    pub position: Vec<f64>,
    /// Velocities (rad/s or m/s), empty or one per name.
    pub velocity: Vec<f64>,
    /// Efforts (N·m or N), empty or one per name.
    pub effort: Vec<f64>,
}

impl JointState {
    /// The ROS type name, `sensor_msgs/msg/JointState`.
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("sensor_msgs", "JointState")
    }
}

impl Message for JointState {}

#[cfg(test)]
mod tests {
    use super::*;
    use mpc_rosbag::msgs as bag;
    use mpc_rosbag::RosMessage;

    use rustdds::no_key::{DeserializerAdapter, SerializerAdapter};
    use rustdds::{CDRDeserializerAdapter, CDRSerializerAdapter, RepresentationIdentifier};

    /// The payload as ros2-client puts it on the wire: RustDDS's CDR adapter (the one its
    /// publishers use) after the encapsulation header it writes (`00 01 00 00`, CDR_LE).
    fn wire_bytes<T: Serialize>(m: &T) -> Vec<u8> {
        assert_eq!(
            <CDRSerializerAdapter<T> as SerializerAdapter<T>>::output_encoding(),
            RepresentationIdentifier::CDR_LE
        );
        let mut out = vec![0x00, 0x01, 0x00, 0x00];
        out.extend_from_slice(
            &<CDRSerializerAdapter<T> as SerializerAdapter<T>>::to_bytes(m).unwrap(),
        );
        out
    }

    fn wire_decode<T: serde::de::DeserializeOwned>(payload: &[u8]) -> T {
        <CDRDeserializerAdapter<T> as DeserializerAdapter<T>>::from_bytes(
            &payload[4..],
            RepresentationIdentifier::CDR_LE,
        )
        .unwrap()
    }

    fn bag_bytes<T: RosMessage>(m: &T) -> Vec<u8> {
        let mut b = Vec::new();
        m.encode(&mut b).unwrap();
        b
    }

    #[test]
    fn float64_multiarray_bytes_match_the_bag_encoder() {
        let ours = Float64MultiArray {
            layout: MultiArrayLayout {
                dim: vec![MultiArrayDimension {
                    label: "state".into(),
                    size: 4,
                    stride: 4,
                }],
                data_offset: 0,
            },
            data: vec![1.0, -2.5, 3.25, f64::MAX],
        };
        let theirs = bag::Float64MultiArray {
            layout: bag::MultiArrayLayout {
                dim: vec![bag::MultiArrayDimension {
                    label: "state".into(),
                    size: 4,
                    stride: 4,
                }],
                data_offset: 0,
            },
            data: ours.data.clone(),
        };
        assert_eq!(wire_bytes(&ours), bag_bytes(&theirs));
        let flat = Float64MultiArray::from_slice(&[0.5; 32]);
        assert_eq!(
            wire_bytes(&flat),
            bag_bytes(&bag::Float64MultiArray::from_slice(&[0.5; 32]))
        );
        // And decodable by the bag decoder.
        let back = bag::Float64MultiArray::decode(&wire_bytes(&flat)).unwrap();
        assert_eq!(back.data, flat.data);
    }

    #[test]
    fn joint_state_bytes_match_the_bag_encoder() {
        let ours = JointState {
            header: Header {
                stamp: Time {
                    sec: 12,
                    nanosec: 345,
                },
                frame_id: "base".into(),
            },
            name: vec!["joint2".into(), "joint1".into()],
            position: vec![0.1, 0.2],
            velocity: vec![-0.3, 0.4],
            effort: vec![],
        };
        let theirs = bag::JointState {
            header: bag::Header {
                stamp: bag::Time {
                    sec: 12,
                    nanosec: 345,
                },
                frame_id: "base".into(),
            },
            name: ours.name.clone(),
            position: ours.position.clone(),
            velocity: ours.velocity.clone(),
            effort: vec![],
        };
        assert_eq!(wire_bytes(&ours), bag_bytes(&theirs));
        let decoded: JointState = wire_decode(&bag_bytes(&theirs));
        assert_eq!(decoded, ours);
    }

    #[test]
    fn type_names_are_the_dds_ones() {
        assert_eq!(
            Float64MultiArray::type_name().dds_msg_type(),
            "std_msgs::msg::dds_::Float64MultiArray_"
        );
        assert_eq!(
            JointState::type_name().dds_msg_type(),
            "sensor_msgs::msg::dds_::JointState_"
        );
    }
}
