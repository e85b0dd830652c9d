//! How much Clarabel allocates per cycle after setup (reported, not required to be zero:
//! `allocates_in_solve()` says so), and that the updates themselves allocate nothing.
//!
//! Counted with `allocation-counter` (the workspace's allocation counter: per thread, inside
//! `measure` only; a realloc counts as one allocation).

use allocation_counter::measure;
use mpc_traits::conformance::{self, random_qp};
use mpc_traits::solver::{QpSettings, QpSolver, SolverStatus};
use solver_clarabel::ClarabelSolver;

fn main() {
    let f = conformance::fixtures().remove(3);
    let mut s = ClarabelSolver::setup(&f.problem, &QpSettings::default()).unwrap();
    assert!(s.allocates_in_solve());
    s.solve();
    let mut q = f.problem.q.clone();
    let mut update_allocs = 0;
    for k in 0..5 {
        q[0] = 1.0 + 0.1 * k as f64;
        let upd = measure(|| {
            s.update_linear_term(&q).unwrap();
            s.update_bounds(f.problem.bounds()).unwrap();
            s.update_hessian(&f.problem.p.nzval).unwrap();
            s.warm_start(&f.solution, None).unwrap();
        });
        update_allocs += upd.count_total;

        let mut info = None;
        let st = measure(|| info = Some(s.solve()));
        let info = info.expect("solve ran");
        assert_eq!(info.status, SolverStatus::Solved);
        println!(
            "clarabel: solve {k} (n = 2, 3 rows, {} iterations): {} allocations, {} bytes",
            info.iterations, st.count_total, st.bytes_total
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
    let mut info = None;
    let st = measure(|| info = Some(s.solve()));
    let info = info.expect("solve ran");
    println!(
        "clarabel: solve (n = 40, 60 rows, {} iterations, {:?}): {} allocations, {} bytes",
        info.iterations, info.status, st.count_total, st.bytes_total
    );
    println!("clarabel allocation report: ok");
}
