#!/usr/bin/env python3
"""An rclpy ActionClient for control_msgs/action/FollowJointTrajectory against the mpc-ros2 node,
with the two-joint plant of rclpy_peer.py as the ros2_control side (rclpy on rmw_fastrtps_cpp;
control_msgs' Python bindings from the ROS 2 Jazzy build of .ci/build-ros2-jazzy.sh).

Checks: a goal executes with feedback and ends SUCCEEDED / SUCCESSFUL with the arm at its last
point; an unknown joint ends with INVALID_JOINTS and an error_string naming it; a newer goal
preempts the one in force (ABORTED, INVALID_GOAL); a cancel ends the goal CANCELED and the arm
holds still short of the target; a path tolerance too tight to keep ends the goal ABORTED with
PATH_TOLERANCE_VIOLATED naming the joint; a goal tolerance not met within goal_time_tolerance
ends it ABORTED with GOAL_TOLERANCE_VIOLATED naming the joint; a multi-DOF trajectory and a
component tolerance end with INVALID_JOINTS and an error_string naming the field;
~/controller_state carries the joints.

Prints one JSON object on stdout and exits 0 when every check passed, 1 otherwise, 2 on a setup
error. Every wait is bounded (--timeout per step).
"""

import argparse
import json
import os
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
try:
    import rclpy
    from rclpy.action import ActionClient
    from rclpy.executors import SingleThreadedExecutor
    from action_msgs.msg import GoalStatus
    from builtin_interfaces.msg import Duration
    from control_msgs.action import FollowJointTrajectory
    from control_msgs.msg import JointComponentTolerance, JointTolerance, JointTrajectoryControllerState
    from trajectory_msgs.msg import JointTrajectoryPoint
    from rclpy_peer import Plant
except ImportError as e:  # the Rust test checks for the modules before running this
    print(json.dumps({"error": f"rclpy or control_msgs is missing: {e}"}))
    sys.exit(2)

JOINTS = ["joint1", "joint2"]


def point(q, t, v=None):
    p = JointTrajectoryPoint()
    p.positions = list(q)
    p.velocities = list(v) if v is not None else [0.0] * len(q)
    p.time_from_start = Duration(sec=int(t), nanosec=int((t % 1) * 1e9))
    return p


def goal(points, joints=JOINTS, tolerance=None):
    g = FollowJointTrajectory.Goal()
    g.trajectory.joint_names = list(joints)
    g.trajectory.points = points
    if tolerance is not None:
        g.goal_tolerance = [JointTolerance(name=j, position=tolerance) for j in joints]
        g.goal_time_tolerance = Duration(sec=1, nanosec=0)
    return g


class Peer:
    def __init__(self, args):
        self.args = args
        self.node = rclpy.create_node("follow_joint_trajectory_client")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.report = {"checks": {}, "measured": {}}
        self.states = []
        self.feedback = []
        self.client = ActionClient(self.node, FollowJointTrajectory, f"{args.node}/follow_joint_trajectory")
        self.node.create_subscription(JointTrajectoryControllerState, f"{args.node}/controller_state",
                                      self.states.append, 10)
        self.plant = Plant(self.node, [0.0, 0.0, 0.0, 0.0])
        self.spinning = True
        self.spin_thread = threading.Thread(target=self.spin, daemon=True)
        self.spin_thread.start()
        self.plant.thread.start()

    def spin(self):
        while self.spinning:
            self.executor.spin_once(timeout_sec=0.05)

    def check(self, name, ok, detail=None):
        self.report["checks"][name] = bool(ok)
        if detail is not None:
            self.report["measured"][name] = detail

    def wait(self, pred, timeout=None):
        end = time.monotonic() + (timeout or self.args.timeout)
        while time.monotonic() < end:
            if pred():
                return True
            time.sleep(0.02)
        return pred()

    def future(self, f, timeout=None):
        return f.result() if self.wait(f.done, timeout) else None

    def send(self, g):
        """Sends a goal; returns (handle or None, result future or None)."""
        handle = self.future(self.client.send_goal_async(g, feedback_callback=self.feedback.append))
        if handle is None or not handle.accepted:
            return handle, None
        return handle, handle.get_result_async()

    def run(self):
        self.check("server_found", self.client.wait_for_server(timeout_sec=self.args.timeout))
        self.check("node_controls", self.wait(lambda: self.plant.commands > 10))
        self.succeeds()
        self.invalid_joints()
        self.preempts()
        self.cancels()
        self.path_tolerance()
        self.goal_tolerance()
        self.multi_dof_refused()
        states = list(self.states)
        self.check("controller_state", len(states) > 10 and list(states[-1].joint_names) == JOINTS,
                   {"messages": len(states)})

    def succeeds(self):
        target = [0.3, -0.2]
        handle, result = self.send(goal([point([0.15, -0.1], 0.75, [0.2, -0.13]), point(target, 1.5)],
                                        tolerance=0.05))
        self.check("goal_accepted", handle is not None and handle.accepted)
        r = self.future(result, self.args.timeout) if result else None
        x = self.plant.state()
        self.check("goal_succeeded", r is not None and r.status == GoalStatus.STATUS_SUCCEEDED
                   and r.result.error_code == FollowJointTrajectory.Result.SUCCESSFUL,
                   {"status": r and r.status, "error_string": r and r.result.error_string})
        self.check("arm_at_target", abs(x[0] - target[0]) < 0.05 and abs(x[2] - target[1]) < 0.05,
                   {"q": [x[0], x[2]]})
        fb = list(self.feedback)
        self.check("feedback", len(fb) >= 5 and list(fb[-1].feedback.joint_names) == JOINTS
                   and len(fb[-1].feedback.actual.positions) == 2, {"messages": len(fb)})

    def invalid_joints(self):
        handle, result = self.send(goal([point([0.1, 0.1], 1.0)], joints=["joint1", "elbow"]))
        r = self.future(result) if result else None
        self.check("unknown_joint_invalid_joints", r is not None
                   and r.status == GoalStatus.STATUS_ABORTED
                   and r.result.error_code == FollowJointTrajectory.Result.INVALID_JOINTS
                   and "elbow" in r.result.error_string,
                   {"status": r and r.status, "error_string": r and r.result.error_string})

    def preempts(self):
        _, first = self.send(goal([point([0.0, 0.0], 3.0)]))
        time.sleep(0.3)
        _, second = self.send(goal([point([0.0, 0.0], 0.5)]))
        r = self.future(first) if first else None
        self.check("preempted_invalid_goal", r is not None and r.status == GoalStatus.STATUS_ABORTED
                   and r.result.error_code == FollowJointTrajectory.Result.INVALID_GOAL,
                   {"status": r and r.status, "error_string": r and r.result.error_string})
        r2 = self.future(second) if second else None
        self.check("preempting_goal_succeeded", r2 is not None and r2.status == GoalStatus.STATUS_SUCCEEDED,
                   {"status": r2 and r2.status, "error_string": r2 and r2.result.error_string})

    def cancels(self):
        handle, result = self.send(goal([point([1.0, 0.0], 4.0)]))
        time.sleep(1.0)
        reply = self.future(handle.cancel_goal_async()) if result else None
        self.check("cancel_accepted", reply is not None and reply.return_code == 0
                   and len(reply.goals_canceling) == 1)
        r = self.future(result) if result else None
        self.check("canceled", r is not None and r.status == GoalStatus.STATUS_CANCELED,
                   {"status": r and r.status})
        time.sleep(1.0)
        q1 = self.plant.state()[0]
        time.sleep(1.0)
        x = self.plant.state()
        self.check("holds_after_cancel", abs(x[0] - q1) < 0.01 and abs(x[1]) < 0.05 and x[0] < 0.9,
                   {"q_then": q1, "q_now": x[0], "qd_now": x[1]})

    def path_tolerance(self):
        x = self.plant.state()
        g = goal([point([x[0] + 0.4, x[2]], 1.0)])
        g.path_tolerance = [JointTolerance(name="joint1", position=1e-5)]
        _, result = self.send(g)
        r = self.future(result) if result else None
        self.check("path_tolerance_violated", r is not None and r.status == GoalStatus.STATUS_ABORTED
                   and r.result.error_code == FollowJointTrajectory.Result.PATH_TOLERANCE_VIOLATED
                   and "joint1" in r.result.error_string,
                   {"status": r and r.status, "error_string": r and r.result.error_string})

    def goal_tolerance(self):
        x = self.plant.state()
        g = goal([point([x[0] - 0.3, x[2]], 0.4)])
        g.goal_tolerance = [JointTolerance(name="joint1", position=1e-7)]
        g.goal_time_tolerance = Duration(sec=0, nanosec=50_000_000)
        _, result = self.send(g)
        r = self.future(result) if result else None
        self.check("goal_tolerance_violated", r is not None and r.status == GoalStatus.STATUS_ABORTED
                   and r.result.error_code == FollowJointTrajectory.Result.GOAL_TOLERANCE_VIOLATED
                   and "joint1" in r.result.error_string,
                   {"status": r and r.status, "error_string": r and r.result.error_string})

    def multi_dof_refused(self):
        x = self.plant.state()
        for field in ("multi_dof_trajectory", "component_goal_tolerance"):
            g = goal([point([x[0], x[2]], 0.5)])
            if field == "multi_dof_trajectory":
                g.multi_dof_trajectory.joint_names = ["base"]
            else:
                g.component_goal_tolerance = [JointComponentTolerance(joint_name="base")]
            _, result = self.send(g)
            r = self.future(result) if result else None
            self.check(f"{field}_invalid_joints", r is not None
                       and r.status == GoalStatus.STATUS_ABORTED
                       and r.result.error_code == FollowJointTrajectory.Result.INVALID_JOINTS
                       and field in r.result.error_string,
                       {"status": r and r.status, "error_string": r and r.result.error_string})

    def close(self):
        self.plant.stop = True
        self.spinning = False
        self.spin_thread.join(timeout=2)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--node", default="/mpc_controller", help="fully qualified node name")
    ap.add_argument("--timeout", type=float, default=20.0, help="seconds for each step")
    args = ap.parse_args()
    rclpy.init()
    peer = Peer(args)
    try:
        peer.run()
    except Exception as e:  # report, do not hang
        peer.report["error"] = repr(e)
    finally:
        peer.close()
    print(json.dumps(peer.report))
    ok = "error" not in peer.report and all(peer.report["checks"].values())
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
