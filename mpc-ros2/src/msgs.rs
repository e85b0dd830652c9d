//! The ROS 2 messages the node speaks: the shared types of `mpc-msgs` (the same ones the bags
//! hold), with its feature `ros2-client` so that ros2-client publishes and subscribes them.
//!
//! ros2-client serialises a message with serde into CDR (XCDR1, little-endian), field by field
//! in declaration order, so each struct mirrors its `.msg` file exactly:
//!
//! ```text
//! std_msgs/MultiArrayDimension   string label, uint32 size, uint32 stride
//! std_msgs/MultiArrayLayout      MultiArrayDimension[] dim, uint32 data_offset
//! std_msgs/Float64MultiArray     MultiArrayLayout layout, float64[] data
//! builtin_interfaces/Time        int32 sec, uint32 nanosec
//! std_msgs/Header                builtin_interfaces/Time stamp, string frame_id
//! sensor_msgs/JointState         Header header, string[] name, float64[] position,
//!                                float64[] velocity, float64[] effort
//! geometry_msgs/PoseStamped      Header header, Pose pose (Point position, Quaternion orientation)
//! nav_msgs/Path                  Header header, PoseStamped[] poses
//! trajectory_msgs/JointTrajectory
//!                                Header header, string[] joint_names,
//!                                JointTrajectoryPoint[] points (float64[] positions,
//!                                velocities, accelerations, effort,
//!                                builtin_interfaces/Duration time_from_start)
//! ```
//!
//! The crate's tests check that what RustDDS puts on the wire is byte for byte what the bags'
//! hand-written codec writes and reads.

pub use mpc_msgs::{
    Float64MultiArray, Header, JointState, JointTrajectory, MultiArrayDimension, MultiArrayLayout,
    Path, Point, Pose, PoseStamped, Quaternion, Time,
};

#[cfg(test)]
mod tests {
    use super::*;
    use mpc_msgs::RosMessage;
    use serde::Serialize;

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
        let m = Float64MultiArray {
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
        assert_eq!(wire_bytes(&m), bag_bytes(&m));
        let flat = Float64MultiArray::from_slice(&[0.5; 32]);
        assert_eq!(wire_bytes(&flat), bag_bytes(&flat));
        // And decodable by the bag decoder.
        let back = Float64MultiArray::decode(&wire_bytes(&flat)).unwrap();
        assert_eq!(back.data, flat.data);
    }

    #[test]
    fn joint_state_bytes_match_the_bag_encoder() {
        let m = JointState {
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
        assert_eq!(wire_bytes(&m), bag_bytes(&m));
        let decoded: JointState = wire_decode(&bag_bytes(&m));
        assert_eq!(decoded, m);
    }

    #[test]
    fn joint_trajectory_bytes_match_the_bag_encoder() {
        let m = JointTrajectory {
            header: Header {
                stamp: Time { sec: 3, nanosec: 4 },
                frame_id: String::new(),
            },
            joint_names: vec!["joint2".into(), "joint1".into()],
            points: vec![mpc_msgs::JointTrajectoryPoint {
                positions: vec![0.1, 0.2],
                velocities: vec![0.0, 0.0],
                accelerations: vec![],
                effort: vec![],
                time_from_start: mpc_msgs::Duration { sec: 1, nanosec: 5 },
            }],
        };
        assert_eq!(wire_bytes(&m), bag_bytes(&m));
        let decoded: JointTrajectory = wire_decode(&bag_bytes(&m));
        assert_eq!(decoded, m);
        assert_eq!(
            JointTrajectory::type_name().dds_msg_type(),
            "trajectory_msgs::msg::dds_::JointTrajectory_"
        );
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
