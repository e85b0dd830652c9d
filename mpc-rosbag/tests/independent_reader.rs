//! Cross-checks against independent implementations (PyPI `rosbags`, `mcap-ros2-support`):
//! a bag this crate writes is read back by them, and bags `rosbags` writes (standing in for a
//! real `ros2 bag record`) are read by this crate.
//!
//! Needs: `python3 -m pip install rosbags mcap-ros2-support`. Without them the tests fail in
//! CI and say SKIPPED elsewhere (the workspace's one policy,
//! `mpc_traits::conformance::reference_tool`).

use std::path::{Path, PathBuf};
use std::process::Command;

use mpc_rosbag::msgs::{
    Float64MultiArray, Header, JointState, MultiArrayDimension, MultiArrayLayout, Time,
};
use mpc_rosbag::{Bag, BagWriter, QosProfile, RosMessage};
use mpc_traits::conformance::reference_tool;
use serde_json::Value;

const PIP_HINT: &str = "python3 -m pip install rosbags mcap-ros2-support";

/// `true` = the independent readers are installed and the test runs; `false` = SKIPPED
/// (outside CI; in CI a missing reader fails the test).
fn readers_available() -> bool {
    reference_tool::python_modules(&["rosbags", "mcap_ros2"], PIP_HINT)
}

fn scratch(name: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    let dir =
        std::env::temp_dir().join(format!("mpc_rosbag_{name}_{}_{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/py")
        .join(name)
}

/// Runs a helper script; a missing Python package fails the test with the install command.
fn python(args: &[&std::ffi::OsStr]) -> String {
    let out = Command::new("python3")
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run python3 ({e}); install Python 3 and `{PIP_HINT}`"));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    if out.status.code() == Some(3) || stdout.starts_with("MISSING") {
        panic!(
            "independent reader not installed ({}): run `{PIP_HINT}`",
            stdout.trim()
        );
    }
    assert!(
        out.status.success(),
        "python helper failed: {}\n{}",
        stdout,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

fn diag_values(k: usize) -> Vec<f64> {
    // 32 values like the RRBot's diagnostics, distinct per cycle, including awkward floats.
    let mut v: Vec<f64> = (0..32)
        .map(|i| (i as f64) * 0.1 + k as f64 * 1e-3)
        .collect();
    v[0] = 4.0;
    v[1] = 2.0;
    v[5] = -std::f64::consts::PI * k as f64;
    v[6] = 1e-300;
    v
}

fn joint_state(k: usize, t_ns: u64) -> JointState {
    JointState {
        header: Header {
            stamp: Time::from_nanos(t_ns).unwrap(),
            frame_id: String::new(),
        },
        name: vec!["joint1".into(), "joint2".into()],
        position: vec![0.01 * k as f64, -0.02 * k as f64],
        velocity: vec![0.5, -0.5],
        effort: vec![1.25 * k as f64, 0.0],
    }
}

fn write_demo_bag(dir: &Path, cycles: usize) {
    let mut w = BagWriter::create(dir).unwrap();
    let qos = QosProfile::default_publisher();
    let diag = w
        .add_topic::<Float64MultiArray>("/mpc_controller/diagnostics", &qos)
        .unwrap();
    let reference = w
        .add_topic::<Float64MultiArray>("/mpc_controller/reference", &qos)
        .unwrap();
    let joints = w.add_topic::<JointState>("/joint_states", &qos).unwrap();
    let mut labelled = Float64MultiArray {
        layout: MultiArrayLayout {
            dim: vec![MultiArrayDimension {
                label: "state".into(),
                size: 4,
                stride: 4,
            }],
            data_offset: 0,
        },
        data: vec![0.0; 4],
    };
    for k in 0..cycles {
        let t = k as u64 * 10_000_000;
        w.write(diag, t, &Float64MultiArray::from_slice(&diag_values(k)))
            .unwrap();
        if k % 2 == 0 {
            labelled.data[0] = 0.05 * k as f64;
            w.write(reference, t, &labelled).unwrap();
        }
        w.write(joints, t, &joint_state(k, t)).unwrap();
    }
    let s = w.finish().unwrap();
    assert_eq!(s.message_count as usize, cycles * 2 + cycles.div_ceil(2));
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap().parse::<f64>().unwrap())
        .collect()
}

// Long because it writes one bag and checks it field by field in two independent readers' output.
#[test]
fn bag_written_here_is_read_by_rosbags_and_mcap_ros2() {
    if !readers_available() {
        return;
    }
    let root = scratch("to_python");
    let bag = root.join("run_01");
    let cycles = 25;
    write_demo_bag(&bag, cycles);
    let json: Value = serde_json::from_str(&python(&[
        script("read_bag.py").as_os_str(),
        bag.as_os_str(),
    ]))
    .unwrap();

    // Our definitions and hashes are exactly the typestore's.
    let check_type = |name: &str, def: &str, hash: &str| {
        assert_eq!(
            json["typestore"][name]["definition"], def,
            "definition of {name}"
        );
        assert_eq!(json["typestore"][name]["hash"], hash, "hash of {name}");
    };
    check_type(Time::TYPE_NAME, Time::DEFINITION, Time::TYPE_HASH);
    check_type(Header::TYPE_NAME, Header::DEFINITION, Header::TYPE_HASH);
    check_type(
        MultiArrayDimension::TYPE_NAME,
        MultiArrayDimension::DEFINITION,
        MultiArrayDimension::TYPE_HASH,
    );
    check_type(
        MultiArrayLayout::TYPE_NAME,
        MultiArrayLayout::DEFINITION,
        MultiArrayLayout::TYPE_HASH,
    );
    check_type(
        Float64MultiArray::TYPE_NAME,
        Float64MultiArray::DEFINITION,
        Float64MultiArray::TYPE_HASH,
    );
    check_type(
        JointState::TYPE_NAME,
        JointState::DEFINITION,
        JointState::TYPE_HASH,
    );

    assert_eq!(
        json["message_count"],
        (cycles * 2 + cycles.div_ceil(2)) as u64
    );
    assert_eq!(json["start_time"], 0);

    for reader in ["rosbags", "mcap_ros2"] {
        let topics = json[reader].as_object().unwrap();
        let mut names: Vec<&String> = topics.keys().collect();
        names.sort();
        assert_eq!(
            names,
            [
                "/joint_states",
                "/mpc_controller/diagnostics",
                "/mpc_controller/reference"
            ],
            "{reader} topics"
        );
        let diag = &json[reader]["/mpc_controller/diagnostics"];
        assert_eq!(diag["type"], "std_msgs/msg/Float64MultiArray", "{reader}");
        let msgs = diag["messages"].as_array().unwrap();
        assert_eq!(
            msgs.len(),
            cycles,
            "{reader}: diagnostics count (0 = QoS mismatch?)"
        );
        for (k, m) in msgs.iter().enumerate() {
            assert_eq!(floats(&m["data"]), diag_values(k), "{reader} diag {k}");
            assert_eq!(m["t"], k as u64 * 10_000_000);
        }
        let reference = json[reader]["/mpc_controller/reference"]["messages"]
            .as_array()
            .unwrap();
        assert_eq!(reference.len(), cycles.div_ceil(2), "{reader}");
        assert_eq!(reference[1]["dims"][0][0], "state");
        assert_eq!(floats(&reference[3]["data"])[0], 0.05 * 6.0);
        let js = &json[reader]["/joint_states"];
        assert_eq!(js["type"], "sensor_msgs/msg/JointState", "{reader}");
        let msgs = js["messages"].as_array().unwrap();
        assert_eq!(msgs.len(), cycles, "{reader}");
        for (k, m) in msgs.iter().enumerate() {
            let want = joint_state(k, k as u64 * 10_000_000);
            assert_eq!(m["name"], serde_json::json!(["joint1", "joint2"]));
            assert_eq!(floats(&m["position"]), want.position, "{reader} js {k}");
            assert_eq!(floats(&m["effort"]), want.effort);
            assert_eq!(
                m["stamp"],
                serde_json::json!([want.header.stamp.sec, want.header.stamp.nanosec])
            );
        }
    }
    for (topic, info) in json["rosbags"].as_object().unwrap() {
        let count = json["rosbags"][topic]["messages"].as_array().unwrap().len();
        assert_eq!(info["metadata_count"], count as u64, "{topic}");
        assert!(
            info["digest"].as_str().unwrap().starts_with("RIHS01_"),
            "{topic}"
        );
    }
    std::fs::remove_dir_all(root).ok();
}

fn check_rosbags_written(bag: &Path) {
    let bag = Bag::open(bag).unwrap_or_else(|e| panic!("{e}"));
    let names: Vec<&str> = bag.topics().iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ["/joint_states", "/mpc_controller/diagnostics"]);
    let diag = bag.topic("/mpc_controller/diagnostics").unwrap();
    assert_eq!(diag.type_name, Float64MultiArray::TYPE_NAME);
    assert_eq!(diag.message_count, 10);
    assert!(diag.offered_qos_profiles.contains("depth: 10"), "{diag:?}");
    let start = 1_700_000_000_000_000_000u64;
    let msgs = bag
        .read_all::<Float64MultiArray>("/mpc_controller/diagnostics")
        .unwrap();
    assert_eq!(msgs.len(), 10);
    for (k, m) in msgs.iter().enumerate() {
        let k = k as f64;
        assert_eq!(m.message.data, vec![k, k / 2.0, -k]);
        assert_eq!(m.message.layout.dim[0].label, "x");
        assert_eq!(m.log_time_ns, start + k as u64 * 10_000_000);
    }
    let js = bag.read_all::<JointState>("/joint_states").unwrap();
    assert_eq!(js.len(), 10);
    assert_eq!(js[3].message.name, ["joint1", "joint2"]);
    assert_eq!(js[3].message.position, vec![0.1 * 3.0, -0.1 * 3.0]);
    assert!(js[3].message.effort.is_empty());
    assert_eq!(
        js[3].message.header.stamp.as_nanos() as u64,
        js[3].log_time_ns
    );
    let err = bag
        .read_all::<JointState>("/mpc_controller/diagnostics")
        .unwrap_err();
    assert!(
        err.to_string().contains("not `sensor_msgs/msg/JointState`"),
        "{err}"
    );
}

fn rosbags_bag(storage: &str, version: &str) -> PathBuf {
    let root = scratch(&format!("from_python_{storage}_{version}"));
    let bag = root.join("recorded");
    python(&[
        script("write_bag.py").as_os_str(),
        bag.as_os_str(),
        storage.as_ref(),
        version.as_ref(),
    ]);
    bag
}

#[test]
fn mcap_bag_written_by_rosbags_v9_is_read_here() {
    if !readers_available() {
        return;
    }
    let bag = rosbags_bag("mcap", "9");
    check_rosbags_written(&bag);
    let opened = Bag::open(&bag).unwrap();
    assert_eq!(opened.metadata().unwrap().version, 9);
    // A bare .mcap file opens too (no metadata.yaml).
    let file = std::fs::read_dir(&bag)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "mcap"))
        .unwrap();
    check_rosbags_written(&file);
    std::fs::remove_dir_all(bag.parent().unwrap()).ok();
}

#[test]
fn mcap_bag_written_by_rosbags_v8_is_read_here() {
    if !readers_available() {
        return;
    }
    // Version 8 stores offered_qos_profiles as a YAML string with integer enums.
    let bag = rosbags_bag("mcap", "8");
    let text = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
    assert!(text.contains("version: 8"), "{text}");
    check_rosbags_written(&bag);
    std::fs::remove_dir_all(bag.parent().unwrap()).ok();
}

#[cfg(feature = "sqlite")]
#[test]
fn sqlite_bag_written_by_rosbags_is_read_here() {
    if !readers_available() {
        return;
    }
    for version in ["8", "9"] {
        let bag = rosbags_bag("sqlite3", version);
        check_rosbags_written(&bag);
        assert_eq!(
            Bag::open(&bag)
                .unwrap()
                .metadata()
                .unwrap()
                .storage_identifier,
            "sqlite3"
        );
        std::fs::remove_dir_all(bag.parent().unwrap()).ok();
    }
}

#[cfg(not(feature = "sqlite"))]
#[test]
fn sqlite_bag_without_the_feature_is_a_clear_error() {
    if !readers_available() {
        return;
    }
    let bag = rosbags_bag("sqlite3", "9");
    let err = Bag::open(&bag).unwrap_err().to_string();
    assert!(
        err.contains("`sqlite` feature") && err.contains(".db3"),
        "{err}"
    );
    std::fs::remove_dir_all(bag.parent().unwrap()).ok();
}
