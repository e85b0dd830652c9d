//! `~/follow_joint_trajectory` from real ROS 2: an rclpy `ActionClient` for
//! `control_msgs/action/FollowJointTrajectory` (on rmw_fastrtps_cpp) against the node binary
//! in its own process, with rclpy's two-joint plant as the ros2_control side
//! (`tests/rclpy_action_peer.py`): a goal with feedback ending `SUCCESSFUL`, an unknown joint
//! ending `INVALID_JOINTS`, preemption, a cancel ending `CANCELED` with the arm holding, a
//! path tolerance ending `PATH_TOLERANCE_VIOLATED`, a goal tolerance missed past
//! `goal_time_tolerance` ending `GOAL_TOLERANCE_VIOLATED`, a multi-DOF trajectory and a
//! component tolerance ending `INVALID_JOINTS` with the field named, and `~/controller_state`.
//!
//! control_msgs has no PyPI wheel: its Python bindings come from the ROS 2 Jazzy build of
//! `.ci/build-ros2-jazzy.sh` (which prints the `env.sh` to source). The test sources the file
//! `MPC_ROS2_ENV` names before starting Python, or uses the environment as it is (an `env.sh`
//! already sourced). Without rclpy and control_msgs it prints `SKIPPED` and passes, unless
//! `CI` is set: then it fails (`mpc_traits::conformance::reference_tool`).

mod common;

use common::process::{assert_checks, run_peer, Proc, Scratch};
use mpc_traits::conformance::reference_tool;
use std::process::{Command, Stdio};
use std::time::Duration;

const INSTALL: &str = "export MPC_ROS2_ENV=\"$(bash .ci/build-ros2-jazzy.sh)\" (ROS 2 Jazzy with control_msgs, built once per machine)";

/// `python3` with the ROS 2 environment of `MPC_ROS2_ENV` (if set) sourced first.
fn python() -> Command {
    match std::env::var("MPC_ROS2_ENV") {
        Ok(env_sh) if !env_sh.is_empty() => {
            let mut cmd = Command::new("bash");
            cmd.args([
                "-c",
                "set +u; source \"$0\" >/dev/null || exit 3; exec python3 \"$@\"",
                &env_sh,
            ]);
            cmd
        }
        _ => Command::new("python3"),
    }
}

fn available() -> bool {
    let ok = python()
        .args([
            "-c",
            "import rclpy, control_msgs.action, trajectory_msgs.msg",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    reference_tool::require(
        ok,
        "rclpy with control_msgs' Python bindings is not importable (FollowJointTrajectory from rclpy not tested)",
        INSTALL,
    )
}

#[test]
fn rclpy_action_client_follows_a_trajectory_is_refused_preempts_and_cancels() {
    if !available() {
        return;
    }
    let domain = 184;
    let scratch = Scratch::new("rclpy_action");
    let mut node = Proc::node(&scratch, domain, &[]);
    node.wait_line("on ROS_DOMAIN_ID", Duration::from_secs(30))
        .unwrap_or_else(|| panic!("node did not start:\n{}", node.stderr()));
    let mut cmd = python();
    cmd.arg(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/rclpy_action_peer.py"
    ))
    .args(["--timeout", "20"]);
    let (code, report, err) = run_peer(cmd, domain, Duration::from_secs(240));
    assert_checks(&report, code, &node, &err);
    assert!(
        node.count_lines("is not one of the controller's joints") >= 1,
        "the refusal is logged with its reason:\n{}",
        node.stderr()
    );
    node.signal("INT");
    let (status, _) = node.finish(Duration::from_secs(20));
    assert!(status.is_some_and(|s| s.success()), "{}", node.stderr());
}
