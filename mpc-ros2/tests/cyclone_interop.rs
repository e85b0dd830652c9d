//! Interoperability with an independent DDS implementation: Eclipse Cyclone DDS through its
//! Python binding (PyPI `cyclonedds`, which bundles the C library) receives the node's
//! diagnostics, sends a reference and calls set_parameters (see `tests/cyclone_peer.py`).
//!
//! Without python `cyclonedds` the tests are skipped with a message, unless the environment
//! variable `CI` is set (to anything but `false`/`0`): in CI they must run. Install with
//! `python3 -m pip install cyclonedds`.

mod common;

use common::{dds, start_node, Plant};
use mpc_ros2::{MpcNode, NodeConfig, NodeStatus, ServiceMapping};
use mpc_traits::conformance::reference_tool;
use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const PIP: &str = "python3 -m pip install cyclonedds";

/// `true` when python cyclonedds can be used; `false` = skip (outside CI only), by the
/// workspace's one reference-tool policy.
fn cyclonedds_available() -> bool {
    reference_tool::python_modules(&["cyclonedds.domain"], PIP)
}

/// A loopback-only Cyclone DDS configuration (unicast discovery to 127.0.0.1: `lo` has no
/// multicast here).
fn cyclone_config(dir: &std::path::Path) -> std::path::PathBuf {
    let path = dir.join("cyclonedds.xml");
    std::fs::write(
        &path,
        r#"<?xml version="1.0" encoding="UTF-8"?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="lo" multicast="false"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
"#,
    )
    .unwrap();
    path
}

/// Runs the Python peer with a hard time limit; returns (exit code, stdout, stderr).
fn run_peer(domain: u16, mapping: &str) -> (Option<i32>, String, String) {
    let dir =
        std::env::temp_dir().join(format!("mpc_ros2_cyclone_{}_{domain}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let config = cyclone_config(&dir);
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cyclone_peer.py");
    let mut child = Command::new("python3")
        .arg(script)
        .args(["--domain", &domain.to_string(), "--mapping", mapping])
        .args(["--reference", "0.1,0,-0.1,0", "--timeout", "20"])
        .env("CYCLONEDDS_URI", format!("file://{}", config.display()))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 runs");
    let deadline = Instant::now() + Duration::from_secs(120);
    let code = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status.code();
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let (mut out, mut err) = (String::new(), String::new());
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (code, out, err)
}

fn interop(domain: u16, mapping: ServiceMapping, arg: &str) {
    if !cyclonedds_available() {
        return;
    }
    let plant = Plant::start(domain, [0.0; 4]);
    let node = if mapping == ServiceMapping::FastDds {
        start_node(domain)
    } else {
        let cfg = NodeConfig {
            dds: dds(domain),
            service_mapping: mapping,
            ..Default::default()
        };
        MpcNode::start(common::controller(), cfg).unwrap()
    };
    // Every wait is on an event with a generous bound (a loaded machine is slower, not wrong).
    let (s, ok) = node.wait_until(Duration::from_secs(30), |s| s.status == NodeStatus::Active);
    assert!(ok, "{s:#?}");

    let (code, out, err) = run_peer(domain, arg);
    let report: serde_json::Value = serde_json::from_str(out.trim()).unwrap_or_else(|e| {
        panic!("peer output is not JSON ({e}); exit {code:?}\nstdout: {out}\nstderr: {err}")
    });
    println!("cyclone peer ({arg}): {report}");
    assert_eq!(code, Some(0), "peer failed: {report}\nstderr: {err}");
    assert_eq!(report["diagnostics_len"], 34);
    assert_eq!(report["set_q_diag"][0]["successful"], true);
    assert_eq!(report["set_horizon"][0]["successful"], false);

    // The node saw it all from its side too (the reference may still be in flight when the
    // peer exits).
    let (s, ok) = node.wait_until(Duration::from_secs(30), |s| {
        s.references_accepted >= 1
            && s.parameter_sets_accepted >= 1
            && s.parameter_sets_refused >= 1
    });
    assert!(ok, "{s:#?}");
    let (s, ok) = node.wait_until(Duration::from_secs(30), |s| {
        s.controller.retunes_applied >= 1
    });
    assert!(ok, "the Q_diag set by Cyclone took effect: {s:#?}");
    assert_eq!(
        node.parameter_handle().get("Q_diag"),
        Some(mpc_config::params::ParamValue::DoubleArray(vec![
            50.0, 1.0, 50.0, 1.0
        ]))
    );
    drop(plant);
}

#[test]
fn cyclone_dds_peer_reads_diagnostics_sends_a_reference_and_sets_parameters() {
    interop(175, ServiceMapping::FastDds, "fastdds");
}

#[test]
fn cyclone_service_mapping_serves_rmw_cyclonedds_style_requests() {
    interop(176, ServiceMapping::Cyclone, "cyclone");
}
