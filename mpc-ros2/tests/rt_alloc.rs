//! The node's real-time tick allocates nothing: 1,000 `ControlLoop::tick` calls while another
//! thread writes joint states, references (good and bad) and retunes, as the DDS thread does.
//!
//! The counting allocator is this test binary's own `#[global_allocator]`; it counts only
//! while a thread-local flag is set, and the flag is set only around `tick()` on the control
//! thread. `unsafe` is the unavoidable `unsafe impl GlobalAlloc` forwarding to `System`; the
//! library itself is `#![forbid(unsafe_code)]`.

mod common;

use mpc_ros2::rt::{ControlLoop, LoopSettings, NodeStatus};
use mpc_ros2::StalePolicy;
use mpc_traits::params::ParamValue;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static EVENTS: Cell<u64> = const { Cell::new(0) };
}

struct Counting;

fn note() {
    // `try_with`: the allocator may run during thread teardown.
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            let _ = EVENTS.try_with(|e| e.set(e.get() + 1));
        }
    });
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note();
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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

    let mut events = 0;
    let mut published = 0;
    for _ in 0..1000 {
        EVENTS.with(|e| e.set(0));
        COUNTING.with(|c| c.set(true));
        control.tick(Instant::now());
        COUNTING.with(|c| c.set(false));
        events += EVENTS.with(|e| e.get());
        if commands.read_new().is_some_and(|c| c.publish) {
            published += 1;
        }
        std::thread::sleep(Duration::from_micros(300));
    }
    stop.store(true, Ordering::Relaxed);
    other.join().unwrap();

    assert_eq!(events, 0, "heap allocations or frees inside tick()");
    assert_eq!(published, 1000);
    let stats = monitor.controller_stats();
    assert!(stats.cycles >= 1000, "{stats:?}");
    assert!(
        stats.retunes_applied >= 1,
        "retunes arrived during the run: {stats:?}"
    );
    assert!(stats.references_received >= 1, "{stats:?}");
}
