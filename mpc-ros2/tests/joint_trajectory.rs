//! `~/joint_trajectory` over DDS on loopback: a planner-like trajectory
//! (`trajectory_msgs/JointTrajectory`, stamp zero = now) published by a peer drives the
//! simulated robot to its last point, which is held; one naming an unknown joint is refused
//! and counted, the arm stays. Waits are on events with a generous bound (see loopback.rs).

mod common;

use common::{dds, eventually, start_node, Plant};
use mpc_msgs::{Duration as RosDuration, JointTrajectory, JointTrajectoryPoint};
use mpc_ros2::peer::{Peer, TrajectoryPublisher};
use mpc_ros2::{MpcNode, NodeStatus};
use std::time::Duration;

const EVENT: Duration = Duration::from_secs(30);

fn point(q: [f64; 2], v: [f64; 2], t_ms: u32) -> JointTrajectoryPoint {
    JointTrajectoryPoint {
        positions: q.to_vec(),
        velocities: v.to_vec(),
        time_from_start: RosDuration {
            sec: (t_ms / 1000) as i32,
            nanosec: (t_ms % 1000) * 1_000_000,
        },
        ..Default::default()
    }
}

/// Publishes `t` every 100 ms until the node has counted one more trajectory (accepted or
/// refused) than before; returns whether it was accepted.
fn send(node: &MpcNode, publisher: &TrajectoryPublisher, t: &JointTrajectory) -> bool {
    let before = node.stats();
    let n = before.trajectories_accepted + before.trajectories_rejected;
    let got = eventually(EVENT, || {
        publisher.publish(t.clone()).unwrap();
        std::thread::sleep(Duration::from_millis(100));
        let s = node.stats();
        (s.trajectories_accepted + s.trajectories_rejected > n).then_some(s)
    });
    let s = got.expect("the trajectory reached the node");
    s.trajectories_accepted > before.trajectories_accepted
}

#[test]
fn a_published_joint_trajectory_is_followed_and_a_bad_one_refused() {
    let domain = 187;
    let plant = Plant::start(domain, [0.0; 4]);
    let node = start_node(domain);
    let (s, ok) = node.wait_until(EVENT, |s| s.status == NodeStatus::Active);
    assert!(ok, "node never became active: {s:#?}");
    let mut peer = Peer::start("trajectory_peer", "/mpc_controller", &dds(domain)).unwrap();
    let publisher = peer.trajectory_publisher().unwrap();

    // joint order by name: joint2 first
    let trajectory = JointTrajectory {
        joint_names: vec!["joint2".into(), "joint1".into()],
        points: vec![
            point([-0.1, 0.15], [-0.2, 0.3], 500),
            point([-0.2, 0.3], [0.0, 0.0], 1000),
        ],
        ..Default::default()
    };
    assert!(send(&node, &publisher, &trajectory), "{:#?}", node.stats());
    let reached = eventually(EVENT, || {
        let x = plant.state();
        ((x[0] - 0.3).abs() < 0.01
            && (x[2] + 0.2).abs() < 0.01
            && x[1].abs() < 0.05
            && x[3].abs() < 0.05)
            .then_some(())
    });
    assert!(
        reached.is_some(),
        "the arm reached the last point: {:?}",
        plant.state()
    );

    let mut bad = trajectory.clone();
    bad.joint_names[0] = "elbow".into();
    bad.points[1].positions = vec![1.0, 1.0];
    assert!(
        !send(&node, &publisher, &bad),
        "an unknown joint is refused"
    );
    std::thread::sleep(Duration::from_millis(300));
    let x = plant.state();
    assert!(
        (x[0] - 0.3).abs() < 0.01 && (x[2] + 0.2).abs() < 0.01,
        "held: {x:?}"
    );
    let s = node.stats();
    assert_eq!(s.controller.fallbacks, 0, "{s:#?}");
    node.shutdown().expect("controller back");
}
