"""Reads a bag with the independent PyPI readers and prints what they see as JSON.

Usage: read_bag.py BAG_DIR

Uses `rosbags` (metadata.yaml + MCAP, its own CDR decoder) and `mcap-ros2-support` (the MCAP
file alone, decoding with the schema stored in the file). Exit code 3 means a package is missing.
"""
import json
import sys
from pathlib import Path

try:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    from mcap_ros2.reader import read_ros2_messages
except ImportError as exc:  # the Rust test turns this into an install hint
    print(f"MISSING: {exc}")
    sys.exit(3)

TYPES = [
    "builtin_interfaces/msg/Time",
    "std_msgs/msg/Header",
    "std_msgs/msg/MultiArrayDimension",
    "std_msgs/msg/MultiArrayLayout",
    "std_msgs/msg/Float64MultiArray",
    "sensor_msgs/msg/JointState",
]


def floats(values):
    # repr() round-trips exactly; JSON numbers would be re-parsed approximately on the Rust side.
    return [repr(float(x)) for x in values]


def as_json(msgtype, m):
    if msgtype == "std_msgs/msg/Float64MultiArray":
        return {
            "dims": [[d.label, d.size, d.stride] for d in m.layout.dim],
            "data_offset": m.layout.data_offset,
            "data": floats(m.data),
        }
    if msgtype == "sensor_msgs/msg/JointState":
        return {
            "stamp": [m.header.stamp.sec, m.header.stamp.nanosec],
            "frame_id": m.header.frame_id,
            "name": list(m.name),
            "position": floats(m.position),
            "velocity": floats(m.velocity),
            "effort": floats(m.effort),
        }
    return {}


def main():
    bag = Path(sys.argv[1])
    store = get_typestore(Stores.ROS2_JAZZY)
    out = {
        "typestore": {
            t: {"definition": store.generate_msgdef(t, ros_version=2)[0], "hash": store.hash_rihs01(t)}
            for t in TYPES
        },
        "rosbags": {},
        "mcap_ros2": {},
    }
    with Reader(bag) as reader:
        out["duration"] = reader.duration
        out["start_time"] = reader.start_time
        out["message_count"] = reader.message_count
        for c in reader.connections:
            out["rosbags"][c.topic] = {
                "type": c.msgtype,
                "metadata_count": c.msgcount,
                "digest": c.digest,
                "messages": [],
            }
        for c, t, raw in reader.messages():
            m = store.deserialize_cdr(raw, c.msgtype)
            entry = as_json(c.msgtype, m)
            entry["t"] = t
            out["rosbags"][c.topic]["messages"].append(entry)
    for path in sorted(bag.glob("*.mcap")):
        for msg in read_ros2_messages(str(path)):
            topic = out["mcap_ros2"].setdefault(
                msg.channel.topic, {"type": msg.schema.name, "messages": []}
            )
            entry = as_json(msg.schema.name, msg.ros_msg)
            entry["t"] = msg.log_time_ns
            topic["messages"].append(entry)
    json.dump(out, sys.stdout)


main()
