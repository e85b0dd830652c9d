#!/usr/bin/env python3
"""Writes src/control_fixtures.txt: what PyPI `rosbags` (an encoder independent of this crate)
makes of the control_msgs types and FollowJointTrajectory messages: the concatenated definition,
the RIHS01 type hash and the CDR bytes of the sample values of src/tests_control.rs.

rosbags ships no control_msgs: the types are registered from control_msgs 5.8.0's .msg/.action
text (the ROS sources of ../shared/ros2-jazzy-src). Usage:
    python3 tests/py/control_fixtures.py CONTROL_MSGS_PKG_DIR > src/control_fixtures.txt
"""
import pathlib
import re
import sys

from rosbags.typesys import Stores, get_typestore, get_types_from_msg

ts = get_typestore(Stores.ROS2_JAZZY)
pkg = pathlib.Path(sys.argv[1])
types = {}
for n in ['JointTolerance', 'JointComponentTolerance', 'JointTrajectoryControllerState']:
    types.update(get_types_from_msg((pkg / 'msg' / f'{n}.msg').read_text(), f'control_msgs/msg/{n}'))
parts = (pkg / 'action/FollowJointTrajectory.action').read_text().split('\n---\n')
for n, text in zip(['Goal', 'Result', 'Feedback'], parts):
    # A relative name in an action means the package's msg/ (rosbags would look in action/).
    text = re.sub(r'^(Joint\w*Tolerance)', r'control_msgs/msg/\1', text, flags=re.M)
    types.update(get_types_from_msg(text, f'control_msgs/action/FollowJointTrajectory_{n}'))
ts.register(types)
T = ts.types
Time, Duration, Header = T['builtin_interfaces/msg/Time'], T['builtin_interfaces/msg/Duration'], T['std_msgs/msg/Header']
V3, Q = T['geometry_msgs/msg/Vector3'], T['geometry_msgs/msg/Quaternion']
Transform, Twist = T['geometry_msgs/msg/Transform'], T['geometry_msgs/msg/Twist']
Point, MPoint = T['trajectory_msgs/msg/JointTrajectoryPoint'], T['trajectory_msgs/msg/MultiDOFJointTrajectoryPoint']
import numpy as np


def arr(v):
    return np.array(v, dtype=np.float64)


def header(sec=0, nsec=0, frame=''):
    return Header(stamp=Time(sec=sec, nanosec=nsec), frame_id=frame)


def point(n, base):
    return Point(positions=arr([base + i for i in range(n)]), velocities=arr([base * 0.5] * n),
                 accelerations=arr([]), effort=arr([-base] * min(n, 1)),
                 time_from_start=Duration(sec=1, nanosec=7))


def mpoint(empty=False):
    if empty:
        return MPoint(transforms=[], velocities=[], accelerations=[], time_from_start=Duration(sec=0, nanosec=0))
    v = lambda x: V3(x=x, y=-x, z=2.0 * x)
    return MPoint(transforms=[Transform(translation=v(0.1), rotation=Q(x=0.0, y=0.0, z=0.0, w=1.0))],
                  velocities=[Twist(linear=v(1.0), angular=v(2.0))], accelerations=[],
                  time_from_start=Duration(sec=3, nanosec=9))


def tol(name, p):
    return T['control_msgs/msg/JointTolerance'](name=name, position=p, velocity=-1.0, acceleration=0.0)


Goal = T['control_msgs/action/FollowJointTrajectory_Goal']
goal = Goal(
    trajectory=T['trajectory_msgs/msg/JointTrajectory'](
        header=header(4, 2, 'base'), joint_names=['joint1', 'j2'], points=[point(2, 0.25), point(2, 1.5)]),
    multi_dof_trajectory=T['trajectory_msgs/msg/MultiDOFJointTrajectory'](
        header=header(), joint_names=['free'], points=[mpoint()]),
    path_tolerance=[tol('joint1', 0.1)],
    component_path_tolerance=[T['control_msgs/msg/JointComponentTolerance'](
        joint_name='free', component=5, position=0.5, velocity=0.0, acceleration=0.0)],
    goal_tolerance=[tol('joint1', 0.01), tol('j2', 0.02)],
    component_goal_tolerance=[],
    goal_time_tolerance=Duration(sec=0, nanosec=500_000_000))
state = T['control_msgs/msg/JointTrajectoryControllerState'](
    header=header(9, 1), joint_names=['a', 'bcd'], reference=point(2, 1.0), feedback=point(2, 2.0),
    error=point(2, -1.0), output=point(2, 3.0), multi_dof_joint_names=[],
    multi_dof_reference=mpoint(True), multi_dof_feedback=mpoint(), multi_dof_error=mpoint(True),
    multi_dof_output=mpoint(True), speed_scaling_factor=1.0)
feedback = T['control_msgs/action/FollowJointTrajectory_Feedback'](
    header=header(), joint_names=['joint1'], desired=point(1, 0.5), actual=point(1, 0.4),
    error=point(1, 0.1), multi_dof_joint_names=[], multi_dof_desired=mpoint(True),
    multi_dof_actual=mpoint(True), multi_dof_error=mpoint())
result = T['control_msgs/action/FollowJointTrajectory_Result'](
    error_code=-2, error_string="joint_names[0] `x` is not one of the controller's joints")

for name in ['geometry_msgs/msg/Vector3', 'geometry_msgs/msg/Quaternion', 'geometry_msgs/msg/Transform',
             'geometry_msgs/msg/Twist', 'trajectory_msgs/msg/MultiDOFJointTrajectoryPoint',
             'trajectory_msgs/msg/MultiDOFJointTrajectory', 'control_msgs/msg/JointTolerance',
             'control_msgs/msg/JointComponentTolerance', 'control_msgs/msg/JointTrajectoryControllerState',
             'control_msgs/action/FollowJointTrajectory_Goal', 'control_msgs/action/FollowJointTrajectory_Result',
             'control_msgs/action/FollowJointTrajectory_Feedback']:
    definition, _ = ts.generate_msgdef(name, ros_version=2)
    print(f'TYPE {name}\nHASH {ts.hash_rihs01(name)}\n{definition}\nEND')
for name, msg in [('goal', goal), ('state', state), ('feedback', feedback), ('result', result)]:
    print(f'BYTES {name} {bytes(ts.serialize_cdr(msg, msg.__msgtype__)).hex()}')
