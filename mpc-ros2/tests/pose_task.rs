//! A tool pose over DDS on loopback: a node started with a pose task (a planar two-link arm's
//! `tool_link`, its URDF model re-linearised along the plan) holds the tool where the first
//! joint state puts it, moves it to a `geometry_msgs/PoseStamped` published on
//! `~/pose_reference` and to the poses of a `nav_msgs/Path` on `~/path`; a pose in another
//! frame, a non-unit quaternion and a path of the wrong length are refused and counted, the
//! arm keeps the pose in force. The plant is the fixtures' pair of unit-inertia joints, not
//! the URDF's dynamics: a model error the feedback must absorb (with no gravity in the plane,
//! the rest effort is zero in both, so the pose is reached exactly).

mod common;

use common::{dds, eventually, Plant};
use mpc_controller::MpcController;
use mpc_msgs::{Header, Path, Point, Pose, PoseStamped, Quaternion};
use mpc_ros2::peer::{MessagePublisher, Peer};
use mpc_ros2::{MpcNode, NodeConfig, NodeError, NodeStats, NodeStatus};
use mpc_task::pose_task::frame_pose;
use mpc_task::{ControllerTask, PoseTaskSpec};
use std::time::Duration;

const EVENT: Duration = Duration::from_secs(30);
const N: usize = 20;

/// Two links of 0.5 m turning about z (the plane is horizontal: gravity does no work).
const URDF: &str = r#"<robot name="planar">
  <link name="base_link"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0.25 0 0"/><mass value="1"/>
      <inertia ixx="0.001" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0.25 0 0"/><mass value="1"/>
      <inertia ixx="0.001" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/><child link="tool_link"/><origin xyz="0.5 0 0"/>
  </joint>
  <link name="tool_link"/>
</robot>"#;

const YAML: &str = "joints: [joint1, joint2]\ndt: 0.01\nprediction_horizon: 20\n\
    Q_diag: [0.0, 1.0, 0.0, 1.0]\nR_diag: [0.001, 0.001]\ninput_lower: [-3.0, -3.0]\n\
    input_upper: [3.0, 3.0]\nsolver: riccati\nprediction_model: along_plan\n";

/// The controller with the URDF's model and the tool's position task (orientation unweighted:
/// two joints place a point in the plane).
fn controller_and_task() -> (MpcController, ControllerTask) {
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(YAML, None).unwrap();
    let source = model_urdf::UrdfModelSource {
        urdf: URDF.into(),
        // Not the plant's start: the pose held must be the first joint state's, not this.
        linearize_at: vec![0.1, 1.0],
    };
    mpc_robot::give_urdf_model(&mut c, &source).unwrap();
    let mut task = ControllerTask::new(PoseTaskSpec {
        frame: "tool_link".into(),
        position_weight: [1e4; 3],
        orientation_weight: [0.0; 3],
    });
    let robot = model_urdf::RigidBodyModel::from_urdf_str(URDF).unwrap();
    mpc_robot::give_task(&mut c, &mut task, robot, &source.linearize_at).unwrap();
    (c, task)
}

/// The tool's pose at the joint positions `q`, as a message in `frame`.
fn tool_pose(q: [f64; 2], frame: &str) -> PoseStamped {
    let robot = model_urdf::RigidBodyModel::from_urdf_str(URDF).unwrap();
    let mut kin = robot.kinematics_workspace();
    let tool = robot.frame_id("tool_link").unwrap();
    let p = frame_pose(&robot, &mut kin, tool, &q).unwrap();
    let q = p.orientation.quaternion();
    PoseStamped {
        header: Header {
            frame_id: frame.into(),
            ..Default::default()
        },
        pose: Pose {
            position: Point {
                x: p.position.x,
                y: p.position.y,
                z: p.position.z,
            },
            orientation: Quaternion {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            },
        },
    }
}

/// Publishes `m` every 100 ms until the node has counted one more pose message (accepted or
/// refused); returns whether it was accepted.
fn send<M: serde::Serialize + std::fmt::Debug + Clone>(
    node: &MpcNode,
    publisher: &MessagePublisher<M>,
    m: &M,
) -> bool {
    let before = node.stats();
    let counted = |s: &NodeStats| s.poses_accepted + s.poses_rejected;
    let got = eventually(EVENT, || {
        publisher.publish(m.clone()).unwrap();
        std::thread::sleep(Duration::from_millis(100));
        let s = node.stats();
        (counted(&s) > counted(&before)).then_some(s)
    });
    let s = got.expect("the pose message reached the node");
    s.poses_accepted > before.poses_accepted
}

/// Waits until the plant's joints are within 5 mrad of `q` and at rest.
fn reaches(plant: &Plant, q: [f64; 2]) -> bool {
    eventually(EVENT, || {
        let x = plant.state();
        ((x[0] - q[0]).abs() < 5e-3
            && (x[2] - q[1]).abs() < 5e-3
            && x[1].abs() < 0.02
            && x[3].abs() < 0.02)
            .then_some(())
    })
    .is_some()
}

#[test]
fn a_published_pose_and_path_move_the_tool_and_bad_ones_are_refused() {
    let domain = 191;
    let start = [0.3, 0.6];
    let plant = Plant::start(domain, [start[0], 0.0, start[1], 0.0]);
    let (c, task) = controller_and_task();
    let cfg = NodeConfig {
        dds: dds(domain),
        ..Default::default()
    };
    let node = MpcNode::start_with_task(c, task, cfg).expect("node starts");
    let (s, ok) = node.wait_until(EVENT, |s| s.status == NodeStatus::Active);
    assert!(ok, "node never became active: {s:#?}");

    // Held at the first joint state's pose: the arm stays where it started.
    std::thread::sleep(Duration::from_millis(500));
    let x = plant.state();
    assert!(
        (x[0] - start[0]).abs() < 1e-3 && (x[2] - start[1]).abs() < 1e-3,
        "the start pose is held: {x:?}"
    );

    let mut peer = Peer::start("pose_peer", "/mpc_controller", &dds(domain)).unwrap();
    let poses = peer.pose_publisher().unwrap();
    let paths = peer.path_publisher().unwrap();

    let target = [0.5, 0.3];
    assert!(send(&node, &poses, &tool_pose(target, "base_link")));
    assert!(
        reaches(&plant, target),
        "the tool reached the pose: {:?}",
        plant.state()
    );

    // Refused, counted; the pose in force stays.
    let rejected = node.stats().poses_rejected;
    assert!(!send(&node, &poses, &tool_pose([0.0, 1.0], "world")));
    let mut not_unit = tool_pose([0.0, 1.0], "");
    not_unit.pose.orientation.w = 2.0;
    assert!(!send(&node, &poses, &not_unit));
    let short = Path {
        poses: vec![tool_pose([0.0, 1.0], ""); 3],
        ..Default::default()
    };
    assert!(!send(&node, &paths, &short));
    assert_eq!(node.stats().poses_rejected, rejected + 3);
    assert!(
        reaches(&plant, target),
        "the refusals left the pose: {:?}",
        plant.state()
    );

    // A path of N poses (the horizon's): the tool goes to its poses.
    let next = [0.1, 0.9];
    let path = Path {
        header: Header {
            frame_id: "base_link".into(),
            ..Default::default()
        },
        poses: vec![tool_pose(next, "base_link"); N],
    };
    assert!(send(&node, &paths, &path));
    assert!(
        reaches(&plant, next),
        "the tool reached the path's pose: {:?}",
        plant.state()
    );
    let s = node.stats();
    assert_eq!(s.update_errors, 0, "{s:#?}");
    node.shutdown();
}

#[test]
fn a_task_not_built_is_refused_naming_it() {
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(YAML, None).unwrap();
    let source = model_urdf::UrdfModelSource {
        urdf: URDF.into(),
        linearize_at: vec![],
    };
    mpc_robot::give_urdf_model(&mut c, &source).unwrap();
    let task = ControllerTask::new(PoseTaskSpec {
        frame: "tool_link".into(),
        position_weight: [1.0; 3],
        orientation_weight: [1.0; 3],
    });
    let cfg = NodeConfig {
        dds: dds(192),
        ..Default::default()
    };
    match MpcNode::start_with_task(c, task, cfg) {
        Err(NodeError::Config { field, reason }) => {
            assert_eq!(field, "task");
            assert!(reason.contains("give_task"), "{reason}");
        }
        other => panic!("expected a refusal naming `task`, got {other:?}"),
    }
}

/// The binary's `--urdf` and `--task-frame`: an unknown link is refused before any DDS,
/// naming the flag and the link; `--task-frame` alone is refused by the command line.
#[test]
fn the_binary_refuses_an_unknown_task_frame_naming_it() {
    let dir = std::env::temp_dir().join(format!("mpc_ros2_pose_task_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (urdf, params) = (dir.join("planar.urdf"), dir.join("params.yaml"));
    std::fs::write(&urdf, URDF).unwrap();
    std::fs::write(&params, YAML).unwrap();
    // The binary run with `extra` must fail, its stderr naming every one of `names`.
    let refused = |extra: &[&str], names: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_mpc_controller_node"))
            .arg("--params")
            .arg(&params)
            .args(extra)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{extra:?} was not refused");
        assert!(names.iter().all(|n| err.contains(n)), "{extra:?}: {err}");
    };
    let urdf = urdf.to_str().unwrap();
    let task = ["--urdf", urdf, "--task-frame", "tool_link"];
    refused(
        &["--urdf", urdf, "--task-frame", "tool_lnk"],
        &["--task-frame", "tool_lnk"],
    );
    refused(&["--task-frame", "tool_link"], &["--urdf"]);
    refused(
        &[&task[..], &["--position-weight", "1,-2,3"]].concat(),
        &["position_weight[1]"],
    );
    refused(
        &[&task[..], &["--orientation-weight", "1,2"]].concat(),
        &["--orientation-weight: expected 3"],
    );
    std::fs::remove_dir_all(&dir).ok();
}
