//! The closed loop allocates and frees nothing per cycle once built: the reference write, the
//! controller manager's read → update → write, the recording and the physics steps.
//!
//! `allocation_counter` is this test binary's global allocator and counts per thread, inside
//! `measure(..)` only; `Simulation::step` does all of that on the calling thread. (The
//! counter's own self-test is in `mpc-controller/tests/alloc_free.rs`.) "Nothing allocated,
//! nothing freed" is `count_total == 0 && count_current == 0`: `count_total` counts the
//! allocations in the window (a `realloc` is an allocation plus a free) and `count_current`
//! is allocations minus frees there, so a free of older memory makes it negative.

use allocation_counter::{measure, AllocationInfo};
use mpc_sim::scenario::Overrides;
use mpc_sim::sim::Simulation;
use rrbot::scenario;

/// What `counted` steps allocate on this thread, after `warmup` steps.
fn allocations_per_run(name: &str, rate: f64, warmup: usize, counted: usize) -> AllocationInfo {
    let o = Overrides {
        duration: Some((warmup + counted) as f64 / rate),
        rate: Some(rate),
        ..Default::default()
    };
    let mut sim = Simulation::new(scenario::builtin(name, &o).unwrap()).unwrap();
    for _ in 0..warmup {
        sim.step().unwrap();
    }
    let info = measure(|| {
        for _ in 0..counted {
            sim.step().unwrap();
        }
    });
    assert!(sim.finished());
    info
}

#[test]
fn closed_loop_cycles_do_not_allocate() {
    for (name, rate, counted, what) in [
        ("tracking", 100.0, 1000, "tracking at 100 Hz"),
        ("tracking", 1000.0, 1000, "tracking at 1 kHz"),
        // The original's settings: the arm falls, solves fail, cycles are held.
        ("seed", 100.0, 1500, "seed, falling"),
    ] {
        let info = allocations_per_run(name, rate, 10, counted);
        assert_eq!(
            (info.count_total, info.count_current),
            (0, 0),
            "{what}: (allocations, allocations − frees) = {info:?}"
        );
    }
}
