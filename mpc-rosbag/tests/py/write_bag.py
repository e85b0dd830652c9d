"""Writes a small bag with PyPI `rosbags`, standing in for a real `ros2 bag record` bag.

Usage: write_bag.py OUT_DIR STORAGE VERSION   (STORAGE: mcap | sqlite3, VERSION: 8 | 9)

Topics: /mpc_controller/diagnostics (Float64MultiArray, 10 messages, data [k, k/2, -k]) and
/joint_states (JointState, 10 messages, joints joint1/joint2), 10 ms apart from a wall-clock
start, as a recorder on a live system would stamp them. Exit code 3 means rosbags is missing.
"""
import sys
from pathlib import Path

try:
    import numpy as np
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
except ImportError as exc:
    print(f"MISSING: {exc}")
    sys.exit(3)

START = 1_700_000_000_000_000_000
STEP = 10_000_000


def main():
    out, storage, version = Path(sys.argv[1]), sys.argv[2], int(sys.argv[3])
    store = get_typestore(Stores.ROS2_JAZZY)
    F64 = store.types["std_msgs/msg/Float64MultiArray"]
    Layout = store.types["std_msgs/msg/MultiArrayLayout"]
    Dim = store.types["std_msgs/msg/MultiArrayDimension"]
    JS = store.types["sensor_msgs/msg/JointState"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    infinite = QosTime(9223372036, 854775807)
    qos = Qos(QosHistory.KEEP_LAST, 10, QosReliability.RELIABLE, QosDurability.VOLATILE,
              infinite, infinite, QosLiveliness.AUTOMATIC, infinite, False)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(out, version=version, storage_plugin=plugin) as w:
        diag = w.add_connection("/mpc_controller/diagnostics", F64.__msgtype__, typestore=store,
                                offered_qos_profiles=[qos])
        joints = w.add_connection("/joint_states", JS.__msgtype__, typestore=store,
                                  offered_qos_profiles=[qos])
        for k in range(10):
            t = START + k * STEP
            m = F64(layout=Layout(dim=[Dim(label="x", size=3, stride=3)], data_offset=0),
                    data=np.array([k, k / 2, -k], dtype=np.float64))
            w.write(diag, t, store.serialize_cdr(m, F64.__msgtype__))
            js = JS(header=Header(stamp=Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000),
                                  frame_id=""),
                    name=["joint1", "joint2"],
                    position=np.array([0.1 * k, -0.1 * k]),
                    velocity=np.array([1.0, -1.0]),
                    effort=np.array([], dtype=np.float64))
            w.write(joints, t, store.serialize_cdr(js, JS.__msgtype__))


main()
