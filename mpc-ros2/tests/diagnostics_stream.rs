//! Every control cycle's diagnostics reach the publisher, in order, even when it reads late
//! (the ring between the real-time thread and the DDS thread); a full ring drops and counts.

mod common;

use mpc_diagnostics::{DiagnosticsLayout, TailField};
use mpc_ros2::rt::{ControlLoop, LoopSettings};
use mpc_ros2::StalePolicy;
use std::time::{Duration, Instant};

fn settings() -> LoopSettings {
    LoopSettings {
        period: Duration::from_millis(10),
        stale_timeout: Duration::from_secs(3600),
        policy: StalePolicy::StopPublishing,
    }
}

#[test]
fn a_late_reader_gets_every_cycle_in_order_and_a_full_ring_counts_its_drops() {
    let mut controller = common::controller();
    controller.on_configure().unwrap();
    let (mut control, mut states, _commands, monitor) =
        ControlLoop::new(controller, settings()).unwrap();
    // Room for 7 cycles: the ring wraps around after a few reads.
    let mut stream = control.diagnostics_stream(7);
    let layout = DiagnosticsLayout::new(4, 2);
    assert_eq!(
        stream.array_len(),
        DiagnosticsLayout::with_estimate(4, 2).len()
    );
    states.write(&[0.1, 0.0, -0.1, 0.0]);

    let mut seen = Vec::new();
    let mut record = |d: &[f64]| {
        assert_eq!(d.len(), layout.len());
        assert_eq!((d[0], d[1]), (4.0, 2.0), "a whole array, header first");
        seen.push(d[layout.tail(TailField::CycleIndex)]);
    };
    // Read 5 cycles at a time, 4 times over: 20 cycles through a 7-cycle ring.
    for _ in 0..4 {
        for _ in 0..5 {
            control.tick(Instant::now());
        }
        assert_eq!(stream.drain(&mut record), 5);
    }
    let first = seen[0];
    let expected: Vec<f64> = (0..20).map(|k| first + k as f64).collect();
    assert_eq!(seen, expected, "every cycle once, in order");
    assert_eq!(monitor.diagnostics_dropped(), 0);

    // A reader that does not read: the ring holds 7 of the longest arrays (each stored with
    // its length), so `fit` of these shorter ones; the next 3 are dropped and counted.
    let fit = 7 * (1 + stream.array_len()) / (1 + layout.len());
    for _ in 0..fit + 3 {
        control.tick(Instant::now());
    }
    assert_eq!(monitor.diagnostics_dropped(), 3);
    assert_eq!(stream.drain(|_| {}), fit);
}

/// With the Kalman filter the arrays carry the estimator's block: every cycle still reaches
/// the reader, whole.
#[test]
fn arrays_with_the_estimators_block_are_streamed_whole() {
    let mut controller = common::controller();
    controller
        .set_parameter(
            "estimator",
            mpc_config::params::ParamValue::String("kalman".into()),
        )
        .unwrap();
    controller.on_configure().unwrap();
    let (mut control, mut states, _commands, monitor) =
        ControlLoop::new(controller, settings()).unwrap();
    let mut stream = control.diagnostics_stream(3);
    let layout = DiagnosticsLayout::with_estimate(4, 2);
    states.write(&[0.1, 0.0, -0.1, 0.0]);
    let mut seen = Vec::new();
    for _ in 0..4 {
        for _ in 0..2 {
            control.tick(Instant::now());
        }
        stream.drain(|d| {
            assert_eq!(d.len(), layout.len());
            assert_eq!((d[0], d[1]), (4.0, 2.0), "a whole array, header first");
            seen.push(d[layout.tail(TailField::CycleIndex)]);
        });
    }
    assert_eq!(seen.len(), 8, "every cycle: {seen:?}");
    assert!(
        seen.windows(2).all(|w| w[1] == w[0] + 1.0),
        "in order: {seen:?}"
    );
    assert_eq!(monitor.diagnostics_dropped(), 0);
}
