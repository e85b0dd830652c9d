//! The node's real-time tick allocates nothing: 1,000 `ControlLoop::tick` calls while another
//! thread writes joint states, references (good and bad) and retunes, as the DDS thread does.
//!
//! `allocation_counter` is this test binary's global allocator. It counts per thread, inside
//! `measure(..)` only, and only `tick()` on the control thread is measured, so the other
//! thread's allocations are not counted. (The counter's own self-test is in
//! `mpc-controller/tests/alloc_free.rs`.) "Nothing allocated, nothing freed" is
//! `count_total == 0 && count_current == 0`: `count_total` counts the allocations in the
//! window (a `realloc` is an allocation plus a free) and `count_current` is allocations minus
//! frees there, so a free of older memory (say, a dropped message) makes it negative.

mod common;

use allocation_counter::{measure, AllocationInfo};
use mpc_config::params::ParamValue;
use mpc_ros2::rt::{ControlLoop, LoopSettings, NodeStatus};
use mpc_ros2::StalePolicy;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[test]
fn a_thousand_ticks_allocate_nothing() {
    let mut controller = common::controller();
    controller.on_configure().unwrap();
    let params = controller.parameter_handle();
    let references = controller.reference_writer();
    let settings = LoopSettings {
        period: Duration::from_millis(10),
        stale_timeout: Duration::from_secs(3600),
        policy: StalePolicy::StopPublishing,
    };
    let (mut control, mut states, mut commands, monitor) =
        ControlLoop::new(controller, settings).unwrap();
    // The node's diagnostics ring is written inside tick() too.
    let mut diagnostics = control.diagnostics_stream(64);

    states.write(&[0.0, 0.0, 0.0, 0.0]);
    control.tick(Instant::now()); // activation: a lifecycle transition, not counted
    assert_eq!(monitor.status(), NodeStatus::Active);
    // A few warm-up cycles outside the count (first solves size the warm-start paths).
    for _ in 0..5 {
        control.tick(Instant::now());
    }

    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let other = std::thread::spawn(move || {
        let mut k = 0u64;
        while !s.load(Ordering::Relaxed) {
            let t = k as f64 * 0.01;
            states.write(&[0.1 * t.sin(), 0.1 * t.cos(), -0.1 * t.sin(), 0.0]);
            if k % 7 == 0 {
                let _ = references.write(&[0.2, 0.0, -0.2, 0.0]);
                let _ = references.write(&[1.0, 2.0]); // rejected
            }
            if k % 50 == 0 {
                let q = 100.0 + (k % 100) as f64;
                let _ = params.set("Q_diag", ParamValue::DoubleArray(vec![q, 1.0, q, 1.0]));
                let _ = params.set("R_diag", ParamValue::DoubleArray(vec![-1.0, 1.0]));
                // refused
            }
            k += 1;
            std::thread::sleep(Duration::from_micros(200));
        }
    });

    diagnostics.drain(|_| {});
    let mut in_tick = AllocationInfo::default();
    let (mut published, mut streamed) = (0, 0);
    for _ in 0..1000 {
        in_tick += measure(|| control.tick(Instant::now()));
        if commands.read_new().is_some_and(|c| c.publish) {
            published += 1;
        }
        streamed += diagnostics.drain(|_| {});
        std::thread::sleep(Duration::from_micros(300));
    }
    stop.store(true, Ordering::Relaxed);
    other.join().unwrap();

    assert_eq!(
        (in_tick.count_total, in_tick.count_current),
        (0, 0),
        "heap allocations or frees inside tick(): {in_tick:?}"
    );
    assert_eq!(published, 1000);
    assert_eq!(streamed, 1000, "every cycle's diagnostics through the ring");
    assert_eq!(monitor.diagnostics_dropped(), 0);
    let stats = monitor.controller_stats();
    assert!(stats.cycles >= 1000, "{stats:?}");
    assert!(
        stats.retunes_applied >= 1,
        "retunes arrived during the run: {stats:?}"
    );
    assert!(stats.references_received >= 1, "{stats:?}");
}
