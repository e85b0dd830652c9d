//! A simulation's bag read by an independent implementation: the `rosbags` Python package
//! (the reader ROS 2 users rely on without a ROS install). Without Python or `rosbags` the
//! test fails in CI and says SKIPPED elsewhere (the workspace's one policy,
//! `mpc_traits::conformance::reference_tool`); install with `python3 -m pip install rosbags`.

use mpc_sim::output::custom_data;
use mpc_sim::scenario::Overrides;
use mpc_sim::sim::Simulation;
use mpc_traits::conformance::reference_tool;
use rrbot::scenario;
use std::process::Command;

const PIP: &str = "python3 -m pip install rosbags";

const CHECK: &str = r#"
import math, sys
from pathlib import Path
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
ts = get_typestore(Stores.ROS2_JAZZY)
counts, bad = {}, 0
with Reader(Path(sys.argv[1])) as r:
    types = {c.topic: c.msgtype for c in r.connections}
    for conn, t, raw in r.messages():
        m = ts.deserialize_cdr(raw, conn.msgtype)
        k = counts.get(conn.topic, 0)
        counts[conn.topic] = k + 1
        if conn.topic == '/joint_states':
            assert list(m.name) == ['joint1', 'joint2'], m.name
            assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == t
            vals = list(m.position) + list(m.velocity) + list(m.effort)
        else:
            vals = list(m.data)
        if conn.topic == '/mpc_controller/diagnostics':
            assert len(vals) == 34 and vals[0] == 4 and vals[1] == 2 and vals[27] == k, vals
        assert t == k * 10_000_000, (conn.topic, k, t)
        bad += sum(1 for v in vals if not math.isfinite(v))
print(sorted(types.items()), sorted(counts.items()), bad)
assert types == {'/mpc_controller/diagnostics': 'std_msgs/msg/Float64MultiArray',
                 '/mpc_controller/reference': 'std_msgs/msg/Float64MultiArray',
                 '/joint_states': 'sensor_msgs/msg/JointState'}, types
assert all(v == 100 for v in counts.values()), counts
assert bad == 0
"#;

#[test]
fn rosbags_reads_the_simulation_bag() {
    if !reference_tool::python_modules(&["rosbags"], PIP) {
        return;
    }
    let o = Overrides {
        duration: Some(1.0),
        ..Default::default()
    };
    let mut sim = Simulation::new(scenario::builtin("tracking", &o).unwrap()).unwrap();
    sim.run(false, None).unwrap();
    let bag = std::env::temp_dir().join(format!("rrbot-rosbags-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&bag);
    sim.log()
        .write_bag(&bag, custom_data(sim.scenario(), false))
        .unwrap();
    let out = Command::new("python3")
        .args(["-c", CHECK, bag.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "rosbags refused the bag:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&bag).ok();
}
