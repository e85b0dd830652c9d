//! The closed loop allocates nothing per cycle once built: the reference write, the
//! controller manager's read → update → write, the recording and the physics steps.

use rrbot::scenario::{Overrides, Scenario};
use rrbot::sim::Simulation;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_per_run(name: &str, rate: f64, warmup: usize, counted: usize) -> u64 {
    let o = Overrides {
        duration: Some((warmup + counted) as f64 / rate),
        rate: Some(rate),
        ..Default::default()
    };
    let mut sim = Simulation::new(Scenario::builtin(name, &o).unwrap()).unwrap();
    for _ in 0..warmup {
        sim.step().unwrap();
    }
    ALLOCATIONS.store(0, Ordering::SeqCst);
    COUNTING.store(true, Ordering::SeqCst);
    for _ in 0..counted {
        sim.step().unwrap();
    }
    COUNTING.store(false, Ordering::SeqCst);
    assert!(sim.finished());
    ALLOCATIONS.load(Ordering::SeqCst)
}

#[test]
fn closed_loop_cycles_do_not_allocate() {
    // One test function, so no other test thread allocates while counting.
    assert_eq!(
        allocations_per_run("tracking", 100.0, 10, 1000),
        0,
        "tracking at 100 Hz"
    );
    assert_eq!(
        allocations_per_run("tracking", 1000.0, 10, 1000),
        0,
        "tracking at 1 kHz"
    );
    // The original's settings: the arm falls, solves fail, cycles are held.
    assert_eq!(
        allocations_per_run("seed", 100.0, 10, 1500),
        0,
        "seed, falling"
    );
}
