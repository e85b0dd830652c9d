//! How much Clarabel allocates per cycle after setup (reported, not required to be zero:
//! `allocates_in_solve()` says so), and that the updates themselves allocate nothing.
//!
//! A counting global allocator (`stats_alloc`, safe API) wraps the system one. This test binary
//! has no libtest harness (`harness = false`), so no other thread allocates while it counts.

use mpc_traits::conformance::{self, random_qp};
use mpc_traits::solver::{QpSettings, QpSolver, SolverStatus};
use solver_clarabel::ClarabelSolver;
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn main() {
    let f = conformance::fixtures().remove(3);
    let mut s = ClarabelSolver::setup(&f.problem, &QpSettings::default()).unwrap();
    assert!(s.allocates_in_solve());
    s.solve();
    let mut q = f.problem.q.clone();
    let mut update_allocs = 0;
    for k in 0..5 {
        q[0] = 1.0 + 0.1 * k as f64;
        let region = Region::new(GLOBAL);
        s.update_linear_term(&q).unwrap();
        s.update_bounds(f.problem.bounds()).unwrap();
        s.update_hessian(&f.problem.p.nzval).unwrap();
        s.warm_start(&f.solution, None).unwrap();
        let upd = region.change();
        update_allocs += upd.allocations + upd.reallocations;

        let region = Region::new(GLOBAL);
        let info = s.solve();
        let st = region.change();
        assert_eq!(info.status, SolverStatus::Solved);
        println!(
            "clarabel: solve {k} (n = 2, 3 rows, {} iterations): {} allocations, {} reallocations, {} bytes",
            info.iterations, st.allocations, st.reallocations, st.bytes_allocated
        );
    }
    println!(
        "clarabel: allocations in 5 update rounds (q, bounds, P, warm start): {update_allocs}"
    );
    // Updates write preallocated buffers; only Clarabel's solve() allocates.
    assert_eq!(update_allocs, 0);

    // An MPC-sized problem: does the count grow with size?
    let p = random_qp(7, 40, 60);
    let mut s = ClarabelSolver::setup(&p, &QpSettings::default()).unwrap();
    s.solve();
    let region = Region::new(GLOBAL);
    let info = s.solve();
    let st = region.change();
    println!(
        "clarabel: solve (n = 40, 60 rows, {} iterations, {:?}): {} allocations, {} reallocations, {} bytes",
        info.iterations, info.status, st.allocations, st.reallocations, st.bytes_allocated
    );
    println!("clarabel allocation report: ok");
}
