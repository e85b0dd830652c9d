//! The node against a simulated robot over DDS on loopback: closed-loop tracking, a malformed
//! reference, live retuning and a refused parameter, stale joint states. Each test uses its own
//! ROS_DOMAIN_ID so they can run in parallel without cross-talk.
//!
//! Every wait is on an event — a counter reaching a value, the plant reaching a state — with a
//! generous bound ([`EVENT`]), never a fixed sleep followed by a count: a loaded 2-core machine
//! may run the loop slower, but not differently. The only fixed windows are where the claim is
//! that something does *not* happen (commands stop while stale).

mod common;

use common::{dds, eventually, start_node, Plant};
use mpc_config::params::ParamValue;
use mpc_ros2::peer::Peer;
use mpc_ros2::{MpcNode, NodeConfig, NodeStatus, ServiceMapping, StalePolicy};
use std::time::{Duration, Instant};

const DISCOVERY: Duration = Duration::from_secs(30);
/// Bound on waiting for anything that should happen within a second or two.
const EVENT: Duration = Duration::from_secs(30);

fn wait_active(node: &MpcNode) {
    let (s, ok) = node.wait_until(DISCOVERY, |s| s.status == NodeStatus::Active);
    assert!(ok, "node never became active: {s:#?}");
}

/// Publishes `values` every 100 ms until the node has accepted (or rejected) one more
/// reference than before.
fn send_reference(node: &MpcNode, peer: &mpc_ros2::peer::ReferencePublisher, values: &[f64]) {
    let before = node.stats();
    let n = before.references_accepted + before.references_rejected;
    let ok = eventually(DISCOVERY, || {
        peer.publish(values).unwrap();
        std::thread::sleep(Duration::from_millis(100));
        let s = node.stats();
        (s.references_accepted + s.references_rejected > n).then_some(())
    });
    assert!(ok.is_some(), "reference {values:?} never reached the node");
}

/// Largest |effort| applied by the plant over `d`.
fn max_effort_over(plant: &Plant, d: Duration) -> f64 {
    let end = Instant::now() + d;
    let mut m: f64 = 0.0;
    while Instant::now() < end {
        m = plant.effort().iter().fold(m, |m, u| m.max(u.abs()));
        std::thread::sleep(Duration::from_millis(2));
    }
    m
}

#[test]
fn closed_loop_tracks_a_setpoint_and_drops_a_malformed_reference() {
    let domain = 171;
    let plant = Plant::start(domain, [0.0; 4]);
    let node = start_node(domain);
    assert_eq!(node.domain_id(), domain);
    wait_active(&node);

    let mut peer = Peer::start("test_peer", "/mpc_controller", &dds(domain)).unwrap();
    let reference = peer.reference_publisher().unwrap();
    let diagnostics = peer.diagnostics_subscription().unwrap();
    let setpoint = [0.3, 0.0, -0.2, 0.0];
    send_reference(&node, &reference, &setpoint);
    assert_eq!(node.stats().references_accepted, 1);

    // Closed loop across two DDS participants (about 3 s on an idle machine): the plant
    // settles at the setpoint after at least 250 commands.
    let settled = eventually(EVENT, || {
        let x = plant.state();
        let s = node.stats();
        ((x[0] - 0.3).abs() < 0.01
            && (x[2] + 0.2).abs() < 0.01
            && x[1].abs() < 0.05
            && x[3].abs() < 0.05
            && s.commands_published >= 250
            && s.controller.optimal >= 250
            && plant.commands_seen() >= 250)
            .then_some(())
    });
    let (x, s) = (plant.state(), node.stats());
    assert!(
        settled.is_some(),
        "positions {x:?} should have reached the setpoint {setpoint:?} and settled: {s:#?}"
    );
    assert_eq!(s.controller.fallbacks, 0, "{s:#?}");
    assert_eq!(s.stale_events, 0, "{s:#?}");

    // Diagnostics as a ROS tool sees them: 34 values for nx = 4, nu = 2, reference in force.
    let d = diagnostics.wait(EVENT).expect("diagnostics arrive");
    assert_eq!(d.len(), 34);
    assert_eq!((d[0], d[1]), (4.0, 2.0));
    assert_eq!(&d[9..13], &setpoint, "reference block of the diagnostics");
    assert_eq!(d[4], 1.0, "solved flag");

    // A malformed reference (3 values for nx = 4) is dropped; the loop keeps running on the
    // last good one.
    let before = node.stats();
    send_reference(&node, &reference, &[1.0, 2.0, 3.0]);
    // And a non-finite one.
    send_reference(&node, &reference, &[0.0, 0.0, f64::NAN, 0.0]);
    let (after, ran_on) = node.wait_until(EVENT, |s| {
        s.ticks >= before.ticks + 40 && s.commands_published >= before.commands_published + 40
    });
    assert!(ran_on, "the loop kept running: {after:#?}");
    assert_eq!(after.references_rejected, 2, "{after:#?}");
    assert_eq!(after.references_accepted, before.references_accepted);
    assert_eq!(after.status, NodeStatus::Active);
    let d = diagnostics.wait(EVENT).unwrap();
    assert_eq!(
        &d[9..13],
        &setpoint,
        "the last good reference stays in force"
    );
    let x = plant.state();
    assert!(
        (x[0] - 0.3).abs() < 0.01 && (x[2] + 0.2).abs() < 0.01,
        "{x:?}"
    );

    let controller = node.shutdown().expect("controller back");
    assert_eq!(controller.state(), mpc_controller::LifecycleState::Inactive);
}

// Long because it is one scenario on one live node: retune, see it act, then a refused reconfigure.
#[test]
fn a_live_retune_takes_effect_and_a_reconfigure_parameter_is_refused() {
    let domain = 172;
    let plant = Plant::start(domain, [0.0; 4]);
    let node = start_node(domain);
    wait_active(&node);
    let mut peer = Peer::start("tuner", "/mpc_controller", &dds(domain)).unwrap();
    let reference = peer.reference_publisher().unwrap();
    let params = peer.parameter_client(ServiceMapping::FastDds).unwrap();
    let t = EVENT;

    // Declared parameters are readable with their values.
    let got = params
        .get(&["prediction_horizon", "R_diag", "no_such"], t)
        .unwrap();
    assert_eq!(got[0], Some(ParamValue::Integer(20)));
    assert_eq!(got[1], Some(ParamValue::DoubleArray(vec![0.1, 0.1])));
    assert_eq!(got[2], None);

    // With R = 0.1 a 0.2 rad step saturates the ±3 N·m effort.
    send_reference(&node, &reference, &[0.2, 0.0, 0.2, 0.0]);
    let aggressive = max_effort_over(&plant, Duration::from_millis(800));
    assert!(aggressive > 2.9, "max effort with R = 0.1: {aggressive}");
    // Let the step settle before retuning, so the step back starts from rest.
    let settled = eventually(EVENT, || {
        let x = plant.state();
        x.iter()
            .zip([0.2, 0.0, 0.2, 0.0])
            .all(|(x, r)| (x - r).abs() < 0.01)
            .then_some(())
    });
    assert!(
        settled.is_some(),
        "the 0.2 rad step settles: {:?}",
        plant.state()
    );

    // Retune R live (integers, as `ros2 param set ... "[1000, 1000]"` sends them).
    let r = params
        .set("R_diag", &ParamValue::IntegerArray(vec![1000, 1000]), t)
        .unwrap();
    assert_eq!(r, Ok(()));
    let (s, ok) = node.wait_until(EVENT, |s| s.controller.retunes_applied == 1);
    assert!(ok, "retune applied at the next cycle: {s:#?}");
    assert_eq!(
        params.get(&["R_diag"], t).unwrap()[0],
        Some(ParamValue::DoubleArray(vec![1000.0, 1000.0]))
    );
    // The same step back now asks for much less effort.
    send_reference(&node, &reference, &[0.0, 0.0, 0.0, 0.0]);
    let gentle = max_effort_over(&plant, Duration::from_millis(800));
    assert!(
        gentle < 0.5 * aggressive,
        "max effort with R = 1000: {gentle} (R = 0.1: {aggressive})"
    );

    // Refused: needs reconfigure; and an invalid weight. Nothing changes.
    let r = params
        .set("prediction_horizon", &ParamValue::Integer(5), t)
        .unwrap();
    let reason = r.expect_err("horizon change while active must be refused");
    assert!(reason.contains("reconfigure"), "{reason}");
    let r = params
        .set(
            "Q_diag",
            &ParamValue::DoubleArray(vec![-1.0, 1.0, 1.0, 1.0]),
            t,
        )
        .unwrap();
    let reason = r.expect_err("negative weight must be refused");
    assert!(reason.contains("Q_diag"), "{reason}");
    let r = params
        .set("Q_diag", &ParamValue::DoubleArray(vec![1.0, 1.0]), t)
        .unwrap();
    assert!(r.is_err());
    assert_eq!(
        params.get(&["prediction_horizon"], t).unwrap()[0],
        Some(ParamValue::Integer(20))
    );
    let s = node.stats();
    assert_eq!(
        (s.parameter_sets_accepted, s.parameter_sets_refused),
        (1, 3),
        "{s:#?}"
    );
    assert_eq!(s.controller.retunes_applied, 1);
    assert_eq!(s.status, NodeStatus::Active);
}

fn stale_case(domain: u16, policy: StalePolicy) {
    let plant = Plant::start(domain, [0.1, 0.0, -0.1, 0.0]);
    let cfg = NodeConfig {
        dds: dds(domain),
        stale_timeout: Duration::from_millis(100),
        stale_policy: policy,
        ..Default::default()
    };
    let node = MpcNode::start(common::controller(), cfg).unwrap();
    wait_active(&node);
    let (s, ok) = node.wait_until(EVENT, |s| s.commands_published >= 20);
    assert!(ok, "commanding before the joint states stop: {s:#?}");

    plant
        .publishing
        .store(false, std::sync::atomic::Ordering::Relaxed);
    let (s, ok) = node.wait_until(EVENT, |s| s.status == NodeStatus::Stale);
    assert!(ok, "{s:#?}");
    assert_eq!(s.stale_events, 1);
    let published = s.commands_published;
    let seen = plant.commands_seen();
    let s = match policy {
        StalePolicy::StopPublishing => {
            // A claim that nothing happens needs a window: 400 ms is 40 periods.
            std::thread::sleep(Duration::from_millis(400));
            let s = node.stats();
            assert!(
                s.commands_published <= published + 1,
                "stopped commanding: {s:#?}"
            );
            assert!(plant.commands_seen() <= seen + 1);
            s
        }
        StalePolicy::PublishZero => {
            let (s, ok) = node.wait_until(EVENT, |s| s.commands_published >= published + 20);
            assert!(ok, "{s:#?}");
            let zero = eventually(EVENT, || (plant.effort() == [0.0, 0.0]).then_some(()));
            assert!(
                zero.is_some(),
                "zero effort while stale: {:?}",
                plant.effort()
            );
            s
        }
    };
    let cycles = s.controller.cycles;

    plant
        .publishing
        .store(true, std::sync::atomic::Ordering::Relaxed);
    let (s, ok) = node.wait_until(EVENT, |s| s.status == NodeStatus::Active);
    assert!(ok, "{s:#?}");
    let resumed = |s: &mpc_ros2::NodeStats| {
        policy != StalePolicy::StopPublishing || s.controller.cycles > cycles
    };
    let (s, ok) = node.wait_until(EVENT, |s| {
        s.commands_published >= published + 20 && resumed(s)
    });
    assert!(ok, "commanding again: {s:#?}");
    let expected_activations = match policy {
        StalePolicy::StopPublishing => 1,
        StalePolicy::PublishZero => 2,
    };
    assert_eq!(s.activations, expected_activations, "{s:#?}");
    if policy == StalePolicy::StopPublishing {
        assert!(s.controller.cycles > cycles, "controller resumed");
    }
}

#[test]
fn stale_joint_states_stop_commanding() {
    stale_case(173, StalePolicy::StopPublishing);
}

#[test]
fn stale_joint_states_with_the_zero_policy_publish_zero_effort() {
    stale_case(174, StalePolicy::PublishZero);
}
