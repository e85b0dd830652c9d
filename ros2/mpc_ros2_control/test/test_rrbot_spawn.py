# Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
"""ros2_control_node (a real controller_manager, real time at 1 kHz wall clock) with the
simulated RRBot (mpc_ros2_control/RrbotSystem) as hardware; the MPC spawned from rclpy through
controller_manager's services as its spawner does (load_controller, configure_controller,
switch_controller), a setpoint sent on ~/reference and reached within 3 s, the state read back
from ~/diagnostics; then an rclpy ActionClient on the plugin's ~/follow_joint_trajectory (a goal
reached within its tolerance: SUCCESSFUL; an unknown joint: INVALID_JOINTS; a goal cancelled
half-way: CANCELED, the arm holding where it was); then deactivated by a switch. (The spawner
tool itself needs ros2cli, not built here.)

Run by ctest (CMakeLists.txt) with MPC_RRBOT_URDF and MPC_RRBOT_CONTROLLERS_YAML set. Exit 0
when every check holds; each failed check is printed.
"""

import os
import subprocess
import sys
import time

import rclpy
from action_msgs.msg import GoalStatus
from ament_index_python.packages import get_package_prefix
from builtin_interfaces.msg import Duration
from control_msgs.action import FollowJointTrajectory
from control_msgs.msg import JointTolerance
from controller_manager_msgs.srv import (
    ConfigureController,
    ListControllers,
    LoadController,
    SwitchController,
)
from rclpy.action import ActionClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, String
from trajectory_msgs.msg import JointTrajectoryPoint

FAILURES = []
CHECKS = [0]


def check(ok, what):
    CHECKS[0] += 1
    print(("ok: " if ok else "FAILED: ") + what, flush=True)
    if not ok:
        FAILURES.append(what)


def rrbot_simulated():
    with open(os.environ["MPC_RRBOT_URDF"], encoding="utf-8") as f:
        urdf = f.read()
    urdf = urdf.replace("rrbot/SimulatedRRBot", "mpc_ros2_control/RrbotSystem")
    initial = '<param name="initial_value">0.0</param>'
    urdf = urdf.replace(initial, '<param name="initial_value">0.02</param>', 1)
    return urdf.replace(initial, '<param name="initial_value">-0.01</param>', 1)


def spin_for(node, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)


def call(node, client, request, timeout=10.0):
    if not client.wait_for_service(timeout_sec=timeout):
        return None
    future = client.call_async(request)
    end = time.monotonic() + timeout
    while not future.done() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
    return future.result()


def wait_future(node, future, timeout=10.0):
    end = time.monotonic() + timeout
    while not future.done() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
    return future.result() if future.done() else None


def goal_of(joints, positions, seconds, tolerance=None):
    """A goal to `positions` (at rest) in `seconds`; with `tolerance`, that goal tolerance (rad)
    per joint and 1 s of goal time tolerance."""
    goal = FollowJointTrajectory.Goal()
    goal.trajectory.joint_names = joints
    goal.trajectory.points = [
        JointTrajectoryPoint(
            positions=positions,
            velocities=[0.0] * len(joints),
            time_from_start=Duration(sec=int(seconds), nanosec=int(seconds % 1 * 1e9)),
        )
    ]
    if tolerance is not None:
        goal.goal_tolerance = [JointTolerance(name=j, position=tolerance) for j in joints]
        goal.goal_time_tolerance = Duration(sec=1)
    return goal


def send_goal(node, action, goal):
    """The goal's handle once the server answered (None: no answer or rejected)."""
    handle = wait_future(node, action.send_goal_async(goal))
    return handle if handle is not None and handle.accepted else None


def trajectory_checks(node, state):
    """SUCCESSFUL, INVALID_JOINTS and CANCELED (with the hold) through ~/follow_joint_trajectory."""
    action = ActionClient(node, FollowJointTrajectory, "/mpc_controller/follow_joint_trajectory")
    check(action.wait_for_server(timeout_sec=10.0), "~/follow_joint_trajectory is served")
    joints = ["joint1", "joint2"]

    handle = send_goal(node, action, goal_of(joints, [0.03, -0.02], 1.0, tolerance=0.01))
    check(handle is not None, "a goal to (0.03, -0.02) is accepted")
    result = wait_future(node, handle.get_result_async()) if handle else None
    check(result is not None and result.status == GoalStatus.STATUS_SUCCEEDED
          and result.result.error_code == FollowJointTrajectory.Result.SUCCESSFUL,
          f"it succeeds within its goal tolerance: {result and result.result}")
    check(len(state) == 4 and abs(state[0] - 0.03) < 0.01 and abs(state[2] + 0.02) < 0.01,
          f"the arm is there: {state}")

    handle = send_goal(node, action, goal_of(["joint1", "elbow"], [0.05, 0.0], 1.0))
    result = wait_future(node, handle.get_result_async()) if handle else None
    check(result is not None and result.status == GoalStatus.STATUS_ABORTED
          and result.result.error_code == FollowJointTrajectory.Result.INVALID_JOINTS
          and "elbow" in result.result.error_string,
          f"a goal naming an unknown joint ends INVALID_JOINTS: {result and result.result}")

    start = list(state)
    handle = send_goal(node, action, goal_of(joints, [0.08, -0.08], 3.0))
    check(handle is not None, "a goal to (0.08, -0.08) in 3 s is accepted")
    if handle is None:
        return
    spin_for(node, 1.0)
    cancelled = wait_future(node, handle.cancel_goal_async())
    check(cancelled is not None and len(cancelled.goals_canceling) == 1, "the cancel is accepted")
    result = wait_future(node, handle.get_result_async())
    check(result is not None and result.status == GoalStatus.STATUS_CANCELED,
          f"the goal ends CANCELED: {result and result.status}")
    held = list(state)
    check(abs(held[0] - start[0]) > 1e-3, f"the goal had moved the arm: {start} -> {held}")
    spin_for(node, 1.0)
    check(abs(state[0] - held[0]) < 5e-3 and abs(state[2] - held[2]) < 5e-3
          and abs(state[1]) < 0.01 and abs(state[3]) < 0.01,
          f"the arm holds where it was at the cancel, at rest: {held} -> {state}")


def controller_state(node, lister, name):
    response = call(node, lister, ListControllers.Request())
    for c in response.controller if response else []:
        if c.name == name:
            return c.state
    return None


def main():
    yaml = os.environ["MPC_RRBOT_CONTROLLERS_YAML"]
    cm_lib = os.path.join(get_package_prefix("controller_manager"), "lib", "controller_manager")
    rclpy.init()
    node = rclpy.create_node("rrbot_spawn_test")
    latched = QoSProfile(
        depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE
    )
    description = node.create_publisher(String, "/robot_description", latched)
    description.publish(String(data=rrbot_simulated()))
    state = []
    node.create_subscription(
        Float64MultiArray,
        "/mpc_controller/diagnostics",
        lambda msg: state.__setitem__(slice(None), list(msg.data[5:9])),
        10,
    )
    reference = node.create_publisher(
        Float64MultiArray,
        "/mpc_controller/reference",
        QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE),
    )
    lister = node.create_client(ListControllers, "/controller_manager/list_controllers")
    switcher = node.create_client(SwitchController, "/controller_manager/switch_controller")

    cm = subprocess.Popen(
        [os.path.join(cm_lib, "ros2_control_node"), "--ros-args", "--params-file", yaml]
    )
    try:
        loader = node.create_client(LoadController, "/controller_manager/load_controller")
        configurer = node.create_client(
            ConfigureController, "/controller_manager/configure_controller"
        )
        loaded = call(node, loader, LoadController.Request(name="mpc_controller"), timeout=30.0)
        check(loaded is not None and loaded.ok, "load_controller: mpc_controller (type from the file)")
        configured = call(node, configurer, ConfigureController.Request(name="mpc_controller"))
        check(configured is not None and configured.ok, "configure_controller")
        request = SwitchController.Request()
        request.activate_controllers = ["mpc_controller"]
        request.strictness = SwitchController.Request.STRICT
        switched = call(node, switcher, request)
        check(switched is not None and switched.ok, "switch_controller activates it")
        check(controller_state(node, lister, "mpc_controller") == "active", "mpc_controller is active")

        # (The hardware runs from the start: under zero effort the arm falls from upright until
        # the MPC is active, which then catches it.)
        spin_for(node, 0.5)
        check(len(state) == 4, "diagnostics arrive on /mpc_controller/diagnostics")

        reference.publish(Float64MultiArray(data=[0.05, 0.0, -0.05, 0.0]))
        spin_for(node, 3.0)
        if len(state) == 4:
            check(abs(state[0] - 0.05) < 0.01 and abs(state[2] + 0.05) < 0.01
                  and abs(state[1]) < 0.02 and abs(state[3]) < 0.02,
                  f"tracks the setpoint (0.05, -0.05) from ~/reference, at rest: {state}")
        trajectory_checks(node, state)

        request = SwitchController.Request()
        request.deactivate_controllers = ["mpc_controller"]
        request.strictness = SwitchController.Request.STRICT
        response = call(node, switcher, request)
        check(response is not None and response.ok, "deactivated by a switch from rclpy")
        check(controller_state(node, lister, "mpc_controller") == "inactive", "mpc_controller is inactive")
    finally:
        cm.terminate()
        try:
            cm.wait(timeout=10)
        except subprocess.TimeoutExpired:
            cm.kill()
        node.destroy_node()
        rclpy.shutdown()
    print(f"{CHECKS[0] - len(FAILURES)} passed, {len(FAILURES)} failed")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
