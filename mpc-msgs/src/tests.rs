use super::*;
use proptest::prelude::*;

/// Bytes `rosbags` 0.11 produces for
/// `JointState(header=Header(stamp=Time(1, 2), frame_id='abcde'), name=[], position=[],
/// velocity=[1.5], effort=[])`: pins the empty-sequence alignment rule.
const ROSBAGS_JOINT_STATE: &str = "00 01 00 00 01 00 00 00 02 00 00 00 06 00 00 00 61 62 63 64 65 00 00 00 00 00 00 00 00 00 00 00 01 00 00 00 00 00 00 00 00 00 f8 3f 00 00 00 00";

fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).unwrap())
        .collect()
}

#[test]
fn joint_state_matches_rosbags_bytes() {
    let m = JointState {
        header: Header {
            stamp: Time { sec: 1, nanosec: 2 },
            frame_id: "abcde".into(),
        },
        velocity: vec![1.5],
        ..Default::default()
    };
    let mut buf = Vec::new();
    m.encode(&mut buf).unwrap();
    assert_eq!(buf, hex(ROSBAGS_JOINT_STATE));
    assert_eq!(JointState::decode(&buf).unwrap(), m);
}

/// Bytes `rosbags` 0.11 produces for a `JointTrajectory` of two joints `a`, `bc` (stamp
/// 7 s 5 ns, frame `w`) and two points: positions [1, −2], velocities [0.5, 0] at 1.25 s;
/// positions [3, 4] at 2 s.
const ROSBAGS_JOINT_TRAJECTORY: [u8; 152] = [
    0, 1, 0, 0, 7, 0, 0, 0, 5, 0, 0, 0, 2, 0, 0, 0, 119, 0, 0, 0, 2, 0, 0, 0, 2, 0, 0, 0, 97, 0, 0,
    0, 3, 0, 0, 0, 98, 99, 0, 0, 2, 0, 0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 240, 63, 0,
    0, 0, 0, 0, 0, 0, 192, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 224, 63, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 128, 178, 230, 14, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 8, 64, 0, 0, 0, 0, 0, 0, 16, 64, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 0, 0, 0, 0,
    0,
];

#[test]
fn joint_trajectory_matches_rosbags_bytes() {
    let m = JointTrajectory {
        header: Header {
            stamp: Time { sec: 7, nanosec: 5 },
            frame_id: "w".into(),
        },
        joint_names: vec!["a".into(), "bc".into()],
        points: vec![
            JointTrajectoryPoint {
                positions: vec![1.0, -2.0],
                velocities: vec![0.5, 0.0],
                time_from_start: Duration {
                    sec: 1,
                    nanosec: 250_000_000,
                },
                ..Default::default()
            },
            JointTrajectoryPoint {
                positions: vec![3.0, 4.0],
                time_from_start: Duration { sec: 2, nanosec: 0 },
                ..Default::default()
            },
        ],
    };
    let mut buf = Vec::new();
    m.encode(&mut buf).unwrap();
    assert_eq!(buf, ROSBAGS_JOINT_TRAJECTORY);
    assert_eq!(JointTrajectory::decode(&buf).unwrap(), m);
    // the serde path (DDS through ros2-client) writes the same bytes
    assert_eq!(&buf[4..], &serde_cdr_body(&m)[..]);
    for cut in 0..buf.len() {
        assert!(
            JointTrajectory::decode(&buf[..cut]).is_err(),
            "truncated at {cut}"
        );
    }
}

#[test]
fn float64_multi_array_layout() {
    let m = Float64MultiArray::from_slice(&[1.0, -2.0]);
    let mut buf = Vec::new();
    m.encode(&mut buf).unwrap();
    // header, dim count 0, data_offset 0, data count 2, (already 8-aligned at 12? no: 12 % 8 = 4)
    // → 4 bytes padding, then two f64.
    assert_eq!(buf.len(), 4 + 4 + 4 + 4 + 4 + 16);
    assert_eq!(&buf[12..16], &2u32.to_le_bytes());
    assert_eq!(Float64MultiArray::decode(&buf).unwrap(), m);
}

#[test]
fn encode_reuses_the_buffer() {
    let m = Float64MultiArray::from_slice(&[0.0; 32]);
    let mut buf = Vec::new();
    m.encode(&mut buf).unwrap();
    let cap = buf.capacity();
    let ptr = buf.as_ptr();
    for _ in 0..10 {
        m.encode(&mut buf).unwrap();
    }
    assert_eq!((buf.capacity(), buf.as_ptr()), (cap, ptr));
}

#[test]
fn truncated_payload_names_the_field() {
    let m = JointState {
        name: vec!["joint1".into()],
        position: vec![0.1],
        ..Default::default()
    };
    let mut buf = Vec::new();
    m.encode(&mut buf).unwrap();
    let err = JointState::decode(&buf[..buf.len() - 3]).unwrap_err();
    assert!(
        err.to_string().contains("effort") || err.to_string().contains("position"),
        "{err}"
    );
}

/// Bytes `rosbags` 0.11 produces for `PoseStamped(header=Header(stamp=Time(3, 4),
/// frame_id='base'), pose=Pose(position=Point(1, −2, 0.5), orientation=Quaternion(0, 0, 0.6,
/// 0.8)))`: the header's string, the padding to 8 before the doubles, x y z w order.
const ROSBAGS_POSE_STAMPED: [u8; 84] = [
    0, 1, 0, 0, 3, 0, 0, 0, 4, 0, 0, 0, 5, 0, 0, 0, 98, 97, 115, 101, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 240, 63, 0, 0, 0, 0, 0, 0, 0, 192, 0, 0, 0, 0, 0, 0, 224, 63, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0, 0, 0, 0, 51, 51, 51, 51, 51, 51, 227, 63, 154, 153, 153, 153, 153, 153, 233,
    63,
];

#[test]
fn pose_stamped_matches_rosbags_bytes_and_serde() {
    let m = PoseStamped {
        header: Header {
            stamp: Time { sec: 3, nanosec: 4 },
            frame_id: "base".into(),
        },
        pose: Pose::from_arrays([1.0, -2.0, 0.5], [0.8, 0.0, 0.0, 0.6]),
    };
    let mut buf = Vec::new();
    m.encode(&mut buf).unwrap();
    assert_eq!(buf, ROSBAGS_POSE_STAMPED);
    assert_eq!(PoseStamped::decode(&buf).unwrap(), m);
    assert_eq!(&buf[4..], &serde_cdr_body(&m)[..]);
    assert_eq!(Quaternion::default().w, 1.0);
    let e = PoseStamped::decode(&buf[..60]).unwrap_err().to_string();
    assert!(e.contains("pose.orientation"), "{e}");
}

/// Bytes `rosbags` 0.11 produces for `Path(header=Header(stamp=Time(7, 8), frame_id='world'),
/// poses=[PoseStamped(Header(Time(1, 5), 'world'), Pose(Point(0.5, −1, 0.25),
/// Quaternion(0, 0, 0.6, 0.8))), PoseStamped(Header(Time(2, 5), ''), Pose(Point(1.5, −1,
/// 0.25), Quaternion(0, 0, 0, 1)))])`.
const ROSBAGS_PATH: [u8; 180] = [
    0, 1, 0, 0, 7, 0, 0, 0, 8, 0, 0, 0, 6, 0, 0, 0, 119, 111, 114, 108, 100, 0, 0, 0, 2, 0, 0, 0,
    1, 0, 0, 0, 5, 0, 0, 0, 6, 0, 0, 0, 119, 111, 114, 108, 100, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 224, 63, 0, 0, 0, 0, 0, 0, 240, 191, 0, 0, 0, 0, 0, 0, 208, 63, 0, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0, 0, 0, 51, 51, 51, 51, 51, 51, 227, 63, 154, 153, 153, 153, 153, 153, 233, 63,
    2, 0, 0, 0, 5, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 248, 63, 0, 0, 0, 0, 0, 0,
    240, 191, 0, 0, 0, 0, 0, 0, 208, 63, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 240, 63,
];

/// The RIHS01 hash of `nav_msgs/msg/Path` in the `type_hashes` of
/// `share/nav_msgs/msg/Path.json` of the Jazzy wheel `ros-nav-msgs` 5.3.6 (rosidl's), copied
/// here so that the test runs without ROS.
const ROSIDL_PATH_HASH: &str =
    "RIHS01_1957a5bb3cee5da65c4e52e52b65a93df227efce4c20f8458b36e73066ca334b";

#[test]
fn path_matches_rosbags_bytes_serde_and_rosidls_hash() {
    let stamped = |sec, x, wxyz, frame: &str| PoseStamped {
        header: Header {
            stamp: Time { sec, nanosec: 5 },
            frame_id: frame.into(),
        },
        pose: Pose::from_arrays([x, -1.0, 0.25], wxyz),
    };
    let m = Path {
        header: Header {
            stamp: Time { sec: 7, nanosec: 8 },
            frame_id: "world".into(),
        },
        poses: vec![
            stamped(1, 0.5, [0.8, 0.0, 0.0, 0.6], "world"),
            stamped(2, 1.5, [1.0, 0.0, 0.0, 0.0], ""),
        ],
    };
    let mut buf = Vec::new();
    m.encode(&mut buf).unwrap();
    assert_eq!(buf, ROSBAGS_PATH);
    assert_eq!(Path::decode(&buf).unwrap(), m);
    assert_eq!(&buf[4..], &serde_cdr_body(&m)[..]);
    assert_eq!(Path::TYPE_HASH, ROSIDL_PATH_HASH);
    let e = Path::decode(&buf[..150]).unwrap_err().to_string();
    assert!(e.contains("pose"), "{e}");
    let sep = format!("{}\n", "=".repeat(80));
    assert_eq!(Path::DEFINITION.matches(&sep).count(), 6);
}

#[test]
fn definitions_use_the_standard_separator() {
    let sep = format!("{}\n", "=".repeat(80));
    assert_eq!(Float64MultiArray::DEFINITION.matches(&sep).count(), 2);
    assert!(Float64MultiArray::DEFINITION.contains("MSG: std_msgs/MultiArrayDimension\n"));
    assert_eq!(JointState::DEFINITION.matches(&sep).count(), 2);
    assert!(JointState::DEFINITION.contains("MSG: builtin_interfaces/Time\n"));
    assert!(Header::DEFINITION.starts_with("builtin_interfaces/Time stamp\n"));
    assert_eq!(PoseStamped::DEFINITION.matches(&sep).count(), 5);
    assert!(PoseStamped::DEFINITION.ends_with(
        "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
    ));
}

#[test]
fn time_from_nanos() {
    let t = Time::from_nanos(65_010_000_000).unwrap();
    assert_eq!((t.sec, t.nanosec), (65, 10_000_000));
    assert_eq!(t.as_nanos(), 65_010_000_000);
    assert!(Time::from_nanos(u64::MAX).is_none());
}

fn arb_string() -> impl Strategy<Value = String> {
    "[a-zA-Z0-9_/ é]{0,12}"
}

fn arb_f64s() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-1e6f64..1e6, 0..8)
}

prop_compose! {
    fn arb_multi_array()(
        dims in prop::collection::vec((arb_string(), any::<u32>(), any::<u32>()), 0..3),
        data_offset in any::<u32>(),
        data in arb_f64s(),
    ) -> Float64MultiArray {
        Float64MultiArray {
            layout: MultiArrayLayout {
                dim: dims
                    .into_iter()
                    .map(|(label, size, stride)| MultiArrayDimension { label, size, stride })
                    .collect(),
                data_offset,
            },
            data,
        }
    }
}

prop_compose! {
    fn arb_joint_state()(
        sec in any::<i32>(), nanosec in 0u32..1_000_000_000, frame_id in arb_string(),
        name in prop::collection::vec(arb_string(), 0..4),
        position in arb_f64s(), velocity in arb_f64s(), effort in arb_f64s(),
    ) -> JointState {
        JointState {
            header: Header { stamp: Time { sec, nanosec }, frame_id },
            name, position, velocity, effort,
        }
    }
}

proptest! {
    #[test]
    fn multi_array_round_trips(m in arb_multi_array()) {
        let mut buf = Vec::new();
        m.encode(&mut buf).unwrap();
        prop_assert_eq!(Float64MultiArray::decode(&buf).unwrap(), m.clone());
        // decode_into over a dirty value gives the same result
        let mut dirty = Float64MultiArray::from_slice(&[9.0; 5]);
        dirty.layout.dim.push(MultiArrayDimension { label: "x".into(), size: 1, stride: 1 });
        dirty.decode_into(&buf).unwrap();
        prop_assert_eq!(dirty, m);
    }

    #[test]
    fn joint_state_round_trips(m in arb_joint_state()) {
        let mut buf = Vec::new();
        m.encode(&mut buf).unwrap();
        prop_assert_eq!(JointState::decode(&buf).unwrap(), m);
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let _ = Float64MultiArray::decode(&bytes);
        let _ = JointState::decode(&bytes);
        let _ = MultiArrayLayout::decode(&bytes);
        let _ = Header::decode(&bytes);
        let _ = Time::decode(&bytes);
    }

    #[test]
    fn random_body_after_valid_header_never_panics(body in prop::collection::vec(any::<u8>(), 0..200)) {
        let mut bytes = vec![0, 1, 0, 0];
        bytes.extend(body);
        let _ = Float64MultiArray::decode(&bytes);
        let _ = JointState::decode(&bytes);
    }

    #[test]
    fn every_truncation_of_a_valid_message_is_an_error(m in arb_joint_state(), cut in 0usize..1000) {
        let mut buf = Vec::new();
        m.encode(&mut buf).unwrap();
        // The encoder writes no trailing padding, so losing any byte loses part of a field.
        let keep = cut % buf.len();
        prop_assert!(JointState::decode(&buf[..keep]).is_err());
    }
}

/// The body (after the encapsulation header) as the serde CDR serializer RustDDS uses writes it.
pub(super) fn serde_cdr_body<T: serde::Serialize>(m: &T) -> Vec<u8> {
    cdr_encoding::to_vec::<T, byteorder::LittleEndian>(m).unwrap()
}

proptest! {
    /// One set of types, two encoders: the hand-written codec (bags) and serde (DDS through
    /// ros2-client) produce the same bytes, and each decodes what the other wrote.
    #[test]
    fn the_codec_and_serde_cdr_agree_on_multi_arrays(m in arb_multi_array()) {
        let mut buf = Vec::new();
        m.encode(&mut buf).unwrap();
        prop_assert_eq!(&buf[4..], &serde_cdr_body(&m)[..]);
        let (back, _) =
            cdr_encoding::from_bytes::<Float64MultiArray, byteorder::LittleEndian>(&buf[4..]).unwrap();
        prop_assert_eq!(back, m);
    }

    #[test]
    fn the_codec_and_serde_cdr_agree_on_joint_states(m in arb_joint_state()) {
        let mut buf = Vec::new();
        m.encode(&mut buf).unwrap();
        prop_assert_eq!(&buf[4..], &serde_cdr_body(&m)[..]);
        let mut wire = cdr::ENCAPSULATION_HEADER.to_vec();
        wire.extend(serde_cdr_body(&m));
        prop_assert_eq!(JointState::decode(&wire).unwrap(), m);
    }
}
