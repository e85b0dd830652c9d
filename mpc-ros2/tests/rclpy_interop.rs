//! Real ROS 2 on the wire: the node binary in its own process, and rclpy on rmw_fastrtps_cpp
//! (Fast DDS, ROS 2 Jazzy's default middleware, from the PyPI `ros-jazzy-*` wheels) as the
//! ros2_control side and the operator's tools (`tests/rclpy_peer.py`).
//!
//! Without rclpy the tests print `SKIPPED` and pass, unless `CI` is set: then they fail
//! (`mpc_traits::conformance::reference_tool`). Install with [`PIP`].

mod common;

use common::process::{assert_checks, run_rclpy_peer, Proc, Scratch};
use mpc_traits::conformance::reference_tool;
use std::time::Duration;

/// What the tests need, pinned to the versions they were run against (as `.ci/run` installs).
const PIP: &str =
    "python3 -m pip install ros-jazzy-rclpy==7.1.6 ros-jazzy-rmw-fastrtps-cpp==8.4.3 \
    ros-jazzy-std-msgs==5.3.6 ros-jazzy-sensor-msgs==5.3.6 ros-jazzy-rcl-interfaces==2.0.3";

fn rclpy_available() -> bool {
    reference_tool::python_modules(
        &[
            "rclpy",
            "std_msgs.msg",
            "sensor_msgs.msg",
            "rcl_interfaces.srv",
            "lifecycle_msgs.srv",
        ],
        PIP,
    )
}

/// The names `ros2 param list` must show (the peer's `param_list` check), asked for by prefix.
const LISTED: &[&str] = &[
    "Q_diag",
    "R_diag",
    "S_diag",
    "prediction_horizon",
    "dt",
    "joints",
    "use_sim_time",
];

#[test]
fn rclpy_ros2_control_side_sees_the_node_closes_the_loop_and_drives_parameters() {
    let mut args = vec!["--list-prefixes"];
    args.extend_from_slice(LISTED);
    interop_scenario(181, &args);
}

// Ignored: blocked by a RustDDS defect (see the README, "Known limitation"). RustDDS 0.15
// writes a DATA_FRAG's inline QoS as an `Option` (one stray tag byte), so a service reply
// larger than one datagram is malformed; with the controller's 70 parameters the full
// `list_parameters` reply (about 1.3 KB, as `ros2 param list` asks for it) is fragmented, and
// under debug assertions RustDDS's event loop panics on it (`write_to_vec_fast`: left 1409,
// right 1408), taking the node's participant with it. It passed while the table had 66
// parameters (the reply fit one datagram). With the one-line fix in a local copy of RustDDS
// the full reply reaches rclpy. Un-ignore when a fixed RustDDS is released:
// `cargo test -p mpc-ros2 --test rclpy_interop -- --ignored`.
#[test]
#[ignore = "blocked by RustDDS 0.15: a fragmented service reply is malformed (see the comment)"]
fn rclpy_lists_every_parameter_as_ros2_param_list_does() {
    interop_scenario(189, &[]);
}

/// The peer's `interop` scenario against a node of its own on `domain`.
fn interop_scenario(domain: u16, extra: &[&str]) {
    if !rclpy_available() {
        return;
    }
    let scratch = Scratch::new("rclpy_interop");
    let mut node = Proc::node(&scratch, domain, &[]);
    node.wait_line("on ROS_DOMAIN_ID", Duration::from_secs(30))
        .unwrap_or_else(|| panic!("node did not start:\n{}", node.stderr()));
    let mut args = vec!["--scenario", "interop", "--timeout", "20"];
    args.extend_from_slice(extra);
    let (code, report, err) =
        run_rclpy_peer("rclpy_peer.py", domain, &args, Duration::from_secs(240));
    assert_checks(&report, code, &node, &err);
    // The malformed references were dropped *and logged* by the node, each with its reason.
    assert!(
        node.count_lines("~/reference: reference rejected") >= 2,
        "{}",
        node.stderr()
    );
    node.signal("INT");
    let (status, _) = node.finish(Duration::from_secs(20));
    assert!(status.is_some_and(|s| s.success()), "{}", node.stderr());
}

fn start_node(tag: &str, domain: u16) -> (Scratch, Proc) {
    let scratch = Scratch::new(tag);
    let node = Proc::node(&scratch, domain, &[]);
    node.wait_line("on ROS_DOMAIN_ID", Duration::from_secs(30))
        .unwrap_or_else(|| panic!("node did not start:\n{}", node.stderr()));
    (scratch, node)
}

#[test]
fn rclpy_sees_parameter_events_and_the_node_log_on_rosout() {
    if !rclpy_available() {
        return;
    }
    let domain = 182;
    let (_scratch, mut node) = start_node("rclpy_events", domain);
    let (code, report, err) = run_rclpy_peer(
        "rclpy_peer.py",
        domain,
        &["--scenario", "events", "--timeout", "20"],
        Duration::from_secs(240),
    );
    assert_checks(&report, code, &node, &err);
    node.signal("TERM");
    let (status, _) = node.finish(Duration::from_secs(20));
    assert!(status.is_some_and(|s| s.success()), "{}", node.stderr());
}

#[test]
fn rclpy_deactivates_reconfigures_reactivates_and_shuts_down_the_node() {
    if !rclpy_available() {
        return;
    }
    let domain = 183;
    let (_scratch, mut node) = start_node("rclpy_lifecycle", domain);
    let (code, report, err) = run_rclpy_peer(
        "rclpy_peer.py",
        domain,
        &["--scenario", "lifecycle", "--shutdown", "--timeout", "20"],
        Duration::from_secs(240),
    );
    assert_checks(&report, code, &node, &err);
    // `shutdown` finalizes the node and the binary exits by itself, cleanly.
    let (status, _) = node.finish(Duration::from_secs(20));
    assert!(status.is_some_and(|s| s.success()), "{}", node.stderr());
    assert!(
        node.wait_line("stopped (lifecycle shutdown)", Duration::ZERO)
            .is_some(),
        "{}",
        node.stderr()
    );
}
