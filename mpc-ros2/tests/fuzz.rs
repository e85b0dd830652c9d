//! Malformed traffic: a raw DDS writer (RustDDS with a pass-through serializer, so any bytes
//! go out as a CDR payload) sends random and truncated payloads to every topic the node reads
//! — `~/reference`, `/joint_states` and the request topics of its parameter and lifecycle
//! services — for a bounded time, while valid traffic flows: joint states from a plant, a
//! stream of distinct references, parameter sets. The node must keep running and its cycle,
//! count (and log) the garbage, and lose none of the valid traffic.

mod common;

use common::{dds, start_node, Plant};
use mpc_config::params::ParamValue;
use mpc_ros2::msgs::{Float64MultiArray, Header, JointState, Time};
use mpc_ros2::peer::Peer;
use mpc_ros2::{NodeStatus, ServiceMapping};
use mpc_traits::conformance::SplitMix64 as Rng;
use rustdds::no_key::SerializerAdapter;
use rustdds::policy::{History, Reliability};
use rustdds::{
    CDRSerializerAdapter, DomainParticipantBuilder, QosPolicyBuilder, RepresentationIdentifier,
    TopicKind,
};
use std::net::Ipv4Addr;
use std::time::{Duration, Instant};

/// Bytes written as they are (after the `00 01 00 00` CDR_LE header RustDDS adds).
struct Raw(Vec<u8>);
struct RawAdapter;

impl SerializerAdapter<Raw> for RawAdapter {
    type Error = std::io::Error;
    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }
    fn to_bytes(value: &Raw) -> Result<bytes::Bytes, Self::Error> {
        Ok(bytes::Bytes::from(value.0.clone()))
    }
}

fn cdr<T: serde::Serialize>(m: &T) -> Vec<u8> {
    <CDRSerializerAdapter<T> as SerializerAdapter<T>>::to_bytes(m)
        .unwrap()
        .to_vec()
}

/// A payload that must not decode as a valid message of the topic: random bytes, a valid
/// encoding cut short, or a valid prefix claiming a huge sequence.
fn garbage(rng: &mut Rng, valid: &[u8]) -> Vec<u8> {
    match rng.below(3) {
        0 => (0..rng.below(64)).map(|_| rng.next_u64() as u8).collect(),
        1 => valid[..rng.below(valid.len())].to_vec(),
        _ => {
            let mut b = valid.to_vec();
            let at = rng.below(b.len().saturating_sub(4).max(1)) & !3;
            b[at..at + 4].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
            b
        }
    }
}

#[test]
fn random_and_truncated_payloads_are_dropped_and_valid_traffic_is_not_lost() {
    let domain = 185;
    let plant = Plant::start(domain, [0.0; 4]);
    let node = start_node(domain);
    let (s, ok) = node.wait_until(Duration::from_secs(30), |s| s.status == NodeStatus::Active);
    assert!(ok, "{s:#?}");
    let mut peer = Peer::start("fuzz_peer", "/mpc_controller", &dds(domain)).unwrap();
    let refs = peer.reference_publisher().unwrap();
    let params = peer.parameter_client(ServiceMapping::FastDds).unwrap();
    // The parameter services answer before the fuzzing starts (discovery is done).
    let q = ParamValue::DoubleArray(vec![100.0, 1.0, 100.0, 1.0]);
    assert!(matches!(
        params.set("Q_diag", &q, Duration::from_secs(20)),
        Ok(Ok(()))
    ));

    let dp = DomainParticipantBuilder::new(domain)
        .with_only_networks([Ipv4Addr::LOCALHOST])
        .build()
        .unwrap();
    let qos = QosPolicyBuilder::new()
        .reliability(Reliability::Reliable {
            max_blocking_time: rustdds::Duration::from_millis(10),
        })
        .history(History::KeepLast { depth: 10 })
        .build();
    let publisher = dp.create_publisher(&qos).unwrap();
    // Bases to cut and corrupt, chosen so that a corruption that still decodes is refused: a
    // reference of the wrong length (3 values; a corrupted valid one can be a valid one, e.g. a
    // 0.0 whose low word became a denormal).
    let reference = Float64MultiArray::from_slice(&[0.1, 0.0, -0.1]);
    let joint_state = JointState {
        header: Header {
            stamp: Time { sec: 1, nanosec: 2 },
            frame_id: String::new(),
        },
        // Joints the node does not control: a corruption that decodes is still refused.
        name: vec!["jointA".into(), "jointB".into()],
        position: vec![0.0; 2],
        velocity: vec![0.0; 2],
        effort: vec![],
    };
    // Requests: an unknown parameter, a transition id that does not exist (otherwise the
    // fuzzing would be valid traffic, e.g. a `deactivate` whose label got scrambled: a
    // transition is taken by its id).
    let set_request = ros2_client::rcl_interfaces::SetParametersRequest {
        parameter: vec![ros2_client::parameters::raw::Parameter {
            name: "no_such_parameter".into(),
            value: mpc_ros2::parameters::to_wire(&q),
        }],
    };
    let change_state = mpc_ros2::lifecycle::ChangeStateRequest {
        transition: mpc_ros2::lifecycle::Transition {
            id: 200,
            label: "nope".into(),
        },
    };
    let targets: Vec<(&str, &str, Vec<u8>)> = vec![
        (
            "rt/mpc_controller/reference",
            "std_msgs::msg::dds_::Float64MultiArray_",
            cdr(&reference),
        ),
        (
            "rt/joint_states",
            "sensor_msgs::msg::dds_::JointState_",
            cdr(&joint_state),
        ),
        (
            "rq/mpc_controller/set_parametersRequest",
            "rcl_interfaces::srv::dds_::SetParameters_Request_",
            cdr(&set_request),
        ),
        (
            "rq/mpc_controller/set_parameters_atomicallyRequest",
            "rcl_interfaces::srv::dds_::SetParametersAtomically_Request_",
            cdr(&set_request),
        ),
        (
            "rq/mpc_controller/get_parametersRequest",
            "rcl_interfaces::srv::dds_::GetParameters_Request_",
            cdr(&vec!["Q_diag".to_string()]),
        ),
        (
            "rq/mpc_controller/change_stateRequest",
            "lifecycle_msgs::srv::dds_::ChangeState_Request_",
            cdr(&change_state),
        ),
    ];
    let writers: Vec<_> = targets
        .iter()
        .map(|(name, ty, _)| {
            let topic = dp
                .create_topic(name.to_string(), ty.to_string(), &qos, TopicKind::NoKey)
                .unwrap();
            publisher
                .create_datawriter_no_key::<Raw, RawAdapter>(&topic, None)
                .unwrap()
        })
        .collect();
    // Let the raw writers match the node's readers.
    std::thread::sleep(Duration::from_secs(2));

    let before = node.stats();
    let mut rng = Rng::new(15);
    let (start, fuzz_for) = (Instant::now(), Duration::from_secs(4));
    let (mut garbage_sent, mut valid_refs, mut sets_ok) = (0u64, 0u64, 0u64);
    let mut next_valid = start;
    let mut last_ref = vec![];
    while start.elapsed() < fuzz_for {
        let i = rng.below(writers.len());
        let payload = garbage(&mut rng, &targets[i].2);
        if writers[i].write(Raw(payload), None).is_ok() {
            garbage_sent += 1;
        }
        if Instant::now() >= next_valid {
            // A distinct valid setpoint every 100 ms, and a parameter set every 0.5 s.
            let k = valid_refs as f64;
            last_ref = vec![0.001 * k, 0.0, -0.001 * k, 0.0];
            refs.publish(&last_ref).unwrap();
            valid_refs += 1;
            if valid_refs % 5 == 0 {
                let r = params.set(
                    "R_diag",
                    &ParamValue::DoubleArray(vec![0.1, 0.1]),
                    Duration::from_secs(5),
                );
                assert!(
                    matches!(r, Ok(Ok(()))),
                    "a valid set during the fuzzing was not answered: {r:?}"
                );
                sets_ok += 1;
            }
            next_valid += Duration::from_millis(100);
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    let elapsed = start.elapsed();
    // Every valid reference arrives (none lost among the garbage on the same topic).
    let (after, ok) = node.wait_until(Duration::from_secs(10), |s| {
        s.references_accepted - before.references_accepted >= valid_refs
    });
    println!(
        "fuzz: {garbage_sent} garbage payloads in {elapsed:?}; valid: {valid_refs} references, \
         {sets_ok} parameter sets; node: {} ticks, {} overruns, references rejected {}, joint \
         states rejected {}, stale events {}",
        after.ticks - before.ticks,
        after.overruns - before.overruns,
        after.references_rejected - before.references_rejected,
        after.joint_states_rejected - before.joint_states_rejected,
        after.stale_events - before.stale_events,
    );
    assert!(ok, "valid references lost: {valid_refs} sent\n{after:#?}");
    assert_eq!(
        after.references_accepted - before.references_accepted,
        valid_refs,
        "only the valid references were accepted"
    );
    assert_eq!(after.status, NodeStatus::Active, "{after:#?}");
    assert_eq!(
        after.stale_events, before.stale_events,
        "joint states went stale"
    );
    assert!(
        after.references_rejected > before.references_rejected,
        "garbage counted"
    );
    assert!(
        after.joint_states_rejected > before.joint_states_rejected,
        "garbage counted"
    );
    assert_eq!(
        after.parameter_sets_accepted - before.parameter_sets_accepted,
        sets_ok
    );
    // The cycle held: ticks at the rate (100 Hz) within 10 %, next to no overrun. An overrun is
    // a late tick, which the scheduler of a loaded 2-core CI machine causes whatever the node
    // does: the flood must not starve the control thread, so at most 2 % of the ticks may be
    // late rather than a fixed count.
    let expected = elapsed.as_secs_f64() / node.period().as_secs_f64();
    let ticks = (after.ticks - before.ticks) as f64;
    assert!(
        ticks > 0.9 * expected,
        "{ticks} ticks, {expected:.0} expected"
    );
    let late = (after.overruns - before.overruns) as f64;
    assert!(
        late <= (0.02 * ticks).max(2.0),
        "{late} late ticks of {ticks}\n{after:#?}"
    );
    // The newest valid reference is the one in force, and the node still answers.
    let diag = peer.diagnostics_subscription().unwrap();
    let layout = mpc_diagnostics::DiagnosticsLayout::new(4, 2);
    let d = diag
        .wait(Duration::from_secs(10))
        .expect("diagnostics still flow");
    assert_eq!(&d[layout.reference()], &last_ref[..]);
    assert!(matches!(
        params.set("Q_diag", &q, Duration::from_secs(10)),
        Ok(Ok(()))
    ));
    drop(plant);
}
