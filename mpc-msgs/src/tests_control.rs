//! The control_msgs / FollowJointTrajectory messages: type hashes equal rosidl's; definitions,
//! hashes and bytes equal those of PyPI `rosbags` (an independent encoder); the codec and serde
//! CDR agree byte for byte; truncations are errors.

use super::*;
use crate::follow_joint_trajectory::action_hashes;

/// The RIHS01 hashes rosidl gives control_msgs 5.8.0 (ROS 2 Jazzy) and its dependencies:
/// `type_hashes` of the JSON that `rosidl_generator_type_description` 4.6.6 writes for
/// `msg/{JointTolerance,JointComponentTolerance,JointTrajectoryControllerState}.msg` and
/// `action/FollowJointTrajectory.action` (from control_msgs' sources, converted to IDL by
/// `rosidl_adapter`, against the Jazzy wheels' `share/*/msg/*.json`), as a colcon build of
/// control_msgs writes them into `share/control_msgs/`. Copied here so that the test runs
/// without ROS.
const ROSIDL_HASHES: &[(&str, &str)] = &[
    (
        "control_msgs/action/FollowJointTrajectory",
        "RIHS01_738ebcb7a2d7cfa42f9f1001cc99ce3a4383d1cfe508015d9be8485e4b1c66f6",
    ),
    (
        "control_msgs/action/FollowJointTrajectory_Feedback",
        "RIHS01_3fd0aaecf71725121ae1ff7f01098a5e0da581e672be18a6b2c286cb43d96b49",
    ),
    (
        "control_msgs/action/FollowJointTrajectory_FeedbackMessage",
        "RIHS01_80398fcb9674a79081a9906e2ccf0c804dd7cb15e22e362e606ee87186beab71",
    ),
    (
        "control_msgs/action/FollowJointTrajectory_GetResult_Request",
        "RIHS01_ecf7ea8463d3beec7084bca75216d0b01b87b6e1e4e09679bb26093041efcbe9",
    ),
    (
        "control_msgs/action/FollowJointTrajectory_GetResult_Response",
        "RIHS01_08eefbaa146ce02ba45898d5e99160afd6c4c54a30d159aee0f2ca6035b1580f",
    ),
    (
        "control_msgs/action/FollowJointTrajectory_Goal",
        "RIHS01_8a9060704b269608f5a340934cc26e66869dd14bdac29e2e7fd9ec8b9882d205",
    ),
    (
        "control_msgs/action/FollowJointTrajectory_Result",
        "RIHS01_8002e99ed2c14c6faa522f2a93c26d744c5982f254f9e98ff9c6f19789bdb220",
    ),
    (
        "control_msgs/action/FollowJointTrajectory_SendGoal_Request",
        "RIHS01_179c93691f1f6d1d115881ff88c3917b7cc6eac2ba4bf56766cc7c4389e19ef1",
    ),
    (
        "control_msgs/action/FollowJointTrajectory_SendGoal_Response",
        "RIHS01_e6a48ba740ae254500129a877f0b071be8663a115da1a539b74599cc97921fbf",
    ),
    (
        "control_msgs/msg/JointComponentTolerance",
        "RIHS01_739ea7566931944d33830fa10f1bf5e7a7fbdc3172bce7a7eaac642bd6e3ffa4",
    ),
    (
        "control_msgs/msg/JointTolerance",
        "RIHS01_c254f9cece0f3b733017b6990fd46d1326e25242d6b8844398c97d9a88e7d648",
    ),
    (
        "control_msgs/msg/JointTrajectoryControllerState",
        "RIHS01_51d8dd89cc624cbe9daaeeb4d80d6de9b86168ffdc3be41fefc0953e3c26e480",
    ),
    (
        "geometry_msgs/msg/Quaternion",
        "RIHS01_8a765f66778c8ff7c8ab94afcc590a2ed5325a1d9a076ffff38fbce36f458684",
    ),
    (
        "geometry_msgs/msg/Transform",
        "RIHS01_beb83fbe698636351461f6f35d1abb20010c43d55374d81bd041f1ba2581fddc",
    ),
    (
        "geometry_msgs/msg/Twist",
        "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a",
    ),
    (
        "geometry_msgs/msg/Vector3",
        "RIHS01_cc12fe83e4c02719f1ce8070bfd14aecd40f75a96696a67a2a1f37f7dbb0765d",
    ),
    (
        "trajectory_msgs/msg/MultiDOFJointTrajectory",
        "RIHS01_3a18fd095292a65cfde8833c72985a30af981f3ec44494655c6267262b443a4a",
    ),
    (
        "trajectory_msgs/msg/MultiDOFJointTrajectoryPoint",
        "RIHS01_6ada1085b5ee64eaa069b074968e69f0e27c8c5e6f5bb0586dd1c834ef0e32b8",
    ),
];

fn rosidl(name: &str) -> &'static str {
    ROSIDL_HASHES
        .iter()
        .find(|(n, _)| *n == name)
        .unwrap_or_else(|| panic!("{name} not in the table"))
        .1
}

fn check<T: RosMessage>() {
    assert_eq!(T::TYPE_HASH, rosidl(T::TYPE_NAME), "{}", T::TYPE_NAME);
}

#[test]
fn type_hashes_equal_rosidls() {
    check::<Vector3>();
    check::<Quaternion>();
    check::<Transform>();
    check::<Twist>();
    check::<MultiDOFJointTrajectoryPoint>();
    check::<MultiDOFJointTrajectory>();
    check::<JointTolerance>();
    check::<JointComponentTolerance>();
    check::<JointTrajectoryControllerState>();
    check::<FollowJointTrajectoryGoal>();
    check::<FollowJointTrajectoryResult>();
    check::<FollowJointTrajectoryFeedback>();
    let a = "control_msgs/action/FollowJointTrajectory";
    assert_eq!(action_hashes::ACTION, rosidl(a));
    for (suffix, hash) in [
        ("_SendGoal_Request", action_hashes::SEND_GOAL_REQUEST),
        ("_SendGoal_Response", action_hashes::SEND_GOAL_RESPONSE),
        ("_GetResult_Request", action_hashes::GET_RESULT_REQUEST),
        ("_GetResult_Response", action_hashes::GET_RESULT_RESPONSE),
        ("_FeedbackMessage", action_hashes::FEEDBACK_MESSAGE),
    ] {
        assert_eq!(hash, rosidl(&format!("{a}{suffix}")), "{suffix}");
    }
}

fn point(n: usize, base: f64) -> JointTrajectoryPoint {
    JointTrajectoryPoint {
        positions: (0..n).map(|i| base + i as f64).collect(),
        velocities: vec![base * 0.5; n],
        accelerations: vec![],
        effort: vec![-base; n.min(1)],
        time_from_start: Duration { sec: 1, nanosec: 7 },
    }
}

fn multi_dof_point() -> MultiDOFJointTrajectoryPoint {
    let v = |x: f64| Vector3 {
        x,
        y: -x,
        z: 2.0 * x,
    };
    MultiDOFJointTrajectoryPoint {
        transforms: vec![Transform {
            translation: v(0.1),
            rotation: Quaternion::default(),
        }],
        velocities: vec![Twist {
            linear: v(1.0),
            angular: v(2.0),
        }],
        accelerations: vec![],
        time_from_start: Duration { sec: 3, nanosec: 9 },
    }
}

fn goal() -> FollowJointTrajectoryGoal {
    let tol = |name: &str, p: f64| JointTolerance {
        name: name.into(),
        position: p,
        velocity: -1.0,
        acceleration: 0.0,
    };
    FollowJointTrajectoryGoal {
        trajectory: JointTrajectory {
            header: Header {
                stamp: Time { sec: 4, nanosec: 2 },
                frame_id: "base".into(),
            },
            joint_names: vec!["joint1".into(), "j2".into()],
            points: vec![point(2, 0.25), point(2, 1.5)],
        },
        multi_dof_trajectory: MultiDOFJointTrajectory {
            header: Header::default(),
            joint_names: vec!["free".into()],
            points: vec![multi_dof_point()],
        },
        path_tolerance: vec![tol("joint1", 0.1)],
        component_path_tolerance: vec![JointComponentTolerance {
            joint_name: "free".into(),
            component: JointComponentTolerance::ROTATION,
            position: 0.5,
            velocity: 0.0,
            acceleration: 0.0,
        }],
        goal_tolerance: vec![tol("joint1", 0.01), tol("j2", 0.02)],
        component_goal_tolerance: vec![],
        goal_time_tolerance: Duration {
            sec: 0,
            nanosec: 500_000_000,
        },
    }
}

fn state() -> JointTrajectoryControllerState {
    JointTrajectoryControllerState {
        header: Header {
            stamp: Time { sec: 9, nanosec: 1 },
            frame_id: String::new(),
        },
        joint_names: vec!["a".into(), "bcd".into()],
        reference: point(2, 1.0),
        feedback: point(2, 2.0),
        error: point(2, -1.0),
        output: point(2, 3.0),
        multi_dof_joint_names: vec![],
        multi_dof_reference: MultiDOFJointTrajectoryPoint::default(),
        multi_dof_feedback: multi_dof_point(),
        multi_dof_error: MultiDOFJointTrajectoryPoint::default(),
        multi_dof_output: MultiDOFJointTrajectoryPoint::default(),
        speed_scaling_factor: 1.0,
    }
}

fn feedback() -> FollowJointTrajectoryFeedback {
    FollowJointTrajectoryFeedback {
        header: Header::default(),
        joint_names: vec!["joint1".into()],
        desired: point(1, 0.5),
        actual: point(1, 0.4),
        error: point(1, 0.1),
        multi_dof_joint_names: vec![],
        multi_dof_desired: MultiDOFJointTrajectoryPoint::default(),
        multi_dof_actual: MultiDOFJointTrajectoryPoint::default(),
        multi_dof_error: multi_dof_point(),
    }
}

/// The codec's bytes equal serde CDR's (what ros2-client sends), decode back to the value,
/// and every truncation is an error.
fn agrees<T>(m: &T)
where
    T: RosMessage + serde::Serialize + serde::de::DeserializeOwned + PartialEq + std::fmt::Debug,
{
    let mut buf = Vec::new();
    m.encode(&mut buf).unwrap();
    assert_eq!(
        &buf[4..],
        &super::tests::serde_cdr_body(m)[..],
        "{}",
        T::TYPE_NAME
    );
    assert_eq!(&T::decode(&buf).unwrap(), m);
    let (back, _) = cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(&buf[4..]).unwrap();
    assert_eq!(&back, m);
    // A dirty value decodes to the same (allocations reused, not appended to).
    let mut dirty = T::decode(&buf).unwrap();
    dirty.decode_into(&buf).unwrap();
    assert_eq!(&dirty, m);
    for cut in 4..buf.len() {
        // The last field may be followed by padding the reader tolerates: cut bytes of the
        // body, which always ends on a field here.
        assert!(
            T::decode(&buf[..cut]).is_err(),
            "{} cut at {cut}",
            T::TYPE_NAME
        );
    }
}

#[test]
fn the_codec_and_serde_cdr_agree_on_the_control_messages() {
    agrees(&goal());
    agrees(&FollowJointTrajectoryGoal::default());
    agrees(&state());
    agrees(&feedback());
    agrees(&FollowJointTrajectoryResult {
        error_code: FollowJointTrajectoryResult::INVALID_JOINTS,
        error_string: "joint_names[0] `x` is not one of the controller's joints".into(),
    });
    agrees(&JointComponentTolerance::default());
    agrees(&multi_dof_point());
}

#[test]
fn definitions_list_each_dependency_once() {
    for (name, def) in [
        (
            FollowJointTrajectoryGoal::TYPE_NAME,
            FollowJointTrajectoryGoal::DEFINITION,
        ),
        (
            JointTrajectoryControllerState::TYPE_NAME,
            JointTrajectoryControllerState::DEFINITION,
        ),
        (
            FollowJointTrajectoryFeedback::TYPE_NAME,
            FollowJointTrajectoryFeedback::DEFINITION,
        ),
        (
            MultiDOFJointTrajectory::TYPE_NAME,
            MultiDOFJointTrajectory::DEFINITION,
        ),
    ] {
        let mut seen = std::collections::BTreeSet::new();
        for line in def.lines().filter(|l| l.starts_with("MSG: ")) {
            assert!(seen.insert(line), "{name}: {line} twice");
        }
        for dep in ["MSG: std_msgs/Header", "MSG: builtin_interfaces/Time"] {
            assert!(seen.contains(dep), "{name} lacks {dep}");
        }
        assert!(
            seen.contains("MSG: trajectory_msgs/MultiDOFJointTrajectoryPoint"),
            "{name}"
        );
        assert!(seen.contains("MSG: geometry_msgs/Vector3"), "{name}");
    }
    assert_eq!(Quaternion::default().w, 1.0, "ROS's identity");
}

/// What PyPI `rosbags` 0.11 (an encoder independent of this crate) makes of these types and of
/// the sample values above: definitions, RIHS01 hashes, CDR bytes. Regenerate with
/// `tests/py/control_fixtures.py` (its docstring says how).
const ROSBAGS: &str = include_str!("control_fixtures.txt");

/// The definition `rosbags` gives `type_name`.
fn rosbags_definition(type_name: &str) -> (&'static str, String) {
    let start = format!("TYPE {type_name}\n");
    let block = ROSBAGS
        .split_once(start.as_str())
        .unwrap_or_else(|| panic!("{type_name} not in the fixture"))
        .1;
    let (hash, rest) = block.split_once('\n').unwrap();
    let definition = rest.split_once("\nEND\n").unwrap().0;
    (hash.trim_start_matches("HASH "), definition.to_owned())
}

fn rosbags_bytes(name: &str) -> Vec<u8> {
    let line = ROSBAGS
        .lines()
        .find_map(|l| l.strip_prefix(&format!("BYTES {name} ")))
        .unwrap_or_else(|| panic!("no bytes for {name}"));
    (0..line.len() / 2)
        .map(|i| u8::from_str_radix(&line[2 * i..2 * i + 2], 16).unwrap())
        .collect()
}

const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
];

/// A definition as a map from each `MSG:` block (the top one under "") to its fields, in the
/// form `rosbags` prints them: constants first, whitespace collapsed, default values dropped,
/// a relative type name qualified with the block's package.
fn normalised(top_package: &str, def: &str) -> std::collections::BTreeMap<String, Vec<String>> {
    let mut blocks = std::collections::BTreeMap::new();
    let (mut block, mut package) = (String::new(), top_package.to_owned());
    for line in def.lines().map(str::trim) {
        if line.is_empty() || line.starts_with("====") {
            continue;
        }
        if let Some(name) = line.strip_prefix("MSG: ") {
            block = name.to_owned();
            package = name.split('/').next().unwrap().to_owned();
            continue;
        }
        let mut words = line.split_whitespace();
        let (ty, rest) = (words.next().unwrap(), words.collect::<Vec<_>>().join(" "));
        let base = ty.split('[').next().unwrap();
        let ty = if PRIMITIVES.contains(&base) || base.contains('/') {
            ty.to_owned()
        } else {
            format!("{package}/{ty}")
        };
        let field = match rest.split_once('=') {
            Some((name, value)) => format!("{ty} {}={}", name.trim(), value.trim()),
            None => format!("{ty} {}", rest.split(' ').next().unwrap()),
        };
        blocks
            .entry(block.clone())
            .or_insert_with(Vec::new)
            .push(field);
    }
    for fields in blocks.values_mut() {
        fields.sort_by_key(|f| !f.contains('=')); // stable: constants first, in order
    }
    blocks
}

fn like_rosbags<T: RosMessage>() {
    let (hash, definition) = rosbags_definition(T::TYPE_NAME);
    assert_eq!(T::TYPE_HASH, hash, "{}", T::TYPE_NAME);
    let package = T::TYPE_NAME.split('/').next().unwrap();
    assert_eq!(
        normalised(package, T::DEFINITION),
        normalised(package, &definition),
        "{}",
        T::TYPE_NAME
    );
}

#[test]
fn definitions_and_hashes_equal_rosbags() {
    like_rosbags::<Vector3>();
    like_rosbags::<Quaternion>();
    like_rosbags::<Transform>();
    like_rosbags::<Twist>();
    like_rosbags::<MultiDOFJointTrajectoryPoint>();
    like_rosbags::<MultiDOFJointTrajectory>();
    like_rosbags::<JointTolerance>();
    like_rosbags::<JointComponentTolerance>();
    like_rosbags::<JointTrajectoryControllerState>();
    like_rosbags::<FollowJointTrajectoryGoal>();
    like_rosbags::<FollowJointTrajectoryResult>();
    like_rosbags::<FollowJointTrajectoryFeedback>();
}

fn bytes_like_rosbags<T: RosMessage + PartialEq + std::fmt::Debug>(name: &str, m: &T) {
    let expected = rosbags_bytes(name);
    let mut buf = Vec::new();
    m.encode(&mut buf).unwrap();
    assert_eq!(buf, expected, "{name}");
    assert_eq!(&T::decode(&expected).unwrap(), m, "{name}");
}

#[test]
fn bytes_equal_rosbags() {
    bytes_like_rosbags("goal", &goal());
    bytes_like_rosbags("state", &state());
    bytes_like_rosbags("feedback", &feedback());
    bytes_like_rosbags(
        "result",
        &FollowJointTrajectoryResult {
            error_code: FollowJointTrajectoryResult::INVALID_JOINTS,
            error_string: "joint_names[0] `x` is not one of the controller's joints".into(),
        },
    );
}
