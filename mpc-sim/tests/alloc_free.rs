//! A UR5's closed loop allocates and frees nothing per cycle once built (reference write,
//! read → update → write, recording, the stiff-damping-aware physics), at 100 Hz and 1 kHz.
//! `allocation_counter` is this test binary's global allocator and counts per thread, inside
//! `measure(..)` only.

mod common;

use allocation_counter::measure;
use model_urdf::example_robots as erd;
use mpc_sim::sim::Simulation;

#[test]
fn ur5_cycles_do_not_allocate() {
    let Some(robot) = common::robot(erd::UR5, None) else {
        return;
    };
    for rate in [100.0, 1000.0] {
        let (warmup, counted) = (10, 300);
        let duration = (warmup + counted) as f64 / rate;
        let mut sim = Simulation::new(common::defaults(&robot, duration, rate)).unwrap();
        for _ in 0..warmup {
            sim.step().unwrap();
        }
        let info = measure(|| {
            for _ in 0..counted {
                sim.step().unwrap();
            }
        });
        assert!(sim.finished());
        assert_eq!(
            (info.count_total, info.count_current),
            (0, 0),
            "{rate} Hz: (allocations, allocations − frees) = {info:?}"
        );
    }
}
