//! After setup, a real-time cycle — `update_linear_term` + `update_bounds` + `warm_start` +
//! `solve` + reading the solution — performs zero heap allocations on the Rust side.
//!
//! Counted with `allocation-counter` (the workspace's allocation counter: per thread, inside
//! `measure` only). `count_total` is the allocations (a realloc counts as one) and
//! `count_current` allocations minus frees, so "nothing allocated, nothing freed" is both zero.
//!
//! OSQP's C code calls `malloc` directly, which no Rust allocator sees. That side was checked
//! once with valgrind's total heap counts, which do not grow with the number of cycles when
//! `polish` is off and grow by a fixed amount per polished solve (see the crate docs):
//! `valgrind <test binary> <cycles> [polish|no-polish]` prints them; this test takes the cycle
//! count and the mode as arguments for that purpose.

use allocation_counter::measure;
use mpc_traits::conformance::{random_qp, SplitMix64};
use mpc_traits::qp::QpBounds;
use mpc_traits::solver::{DualWarmStart, QpSettings, QpSolver, SolverStatus};
use solver_osqp::OsqpSolver;

/// Runs `cycles` update + warm start + solve cycles; returns (allocations, net allocations
/// minus frees, solved count).
fn run(polish: bool, cycles: usize) -> (u64, i64, usize) {
    // An MPC-sized problem: 40 variables, 60 rows, random bounds (equalities included).
    let problem = random_qp(7, 40, 60);
    let settings = QpSettings {
        polish,
        eps_abs: 1e-6,
        eps_rel: 1e-6,
        ..Default::default()
    };
    let mut solver = OsqpSolver::setup(&problem, &settings).unwrap();
    assert_eq!(solver.allocates_in_solve(), polish);
    solver.solve();

    // Everything the cycle needs is allocated before counting starts.
    let mut rng = SplitMix64::new(1);
    let mut q = problem.q.clone();
    let (mut l, mut u) = (problem.l.clone(), problem.u.clone());
    let mut z = vec![0.0; problem.n()];
    let mut yb = vec![0.0; problem.n()];
    let mut yr = vec![0.0; problem.m()];
    let mut solved = 0;

    let stats = measure(|| {
        for _ in 0..cycles {
            for v in q.iter_mut() {
                *v += rng.uniform(-0.05, 0.05);
            }
            // Shift every finite row bound a little (same finiteness, intervals stay intervals).
            let shift = rng.uniform(-0.02, 0.02);
            for (lo, hi) in l.iter_mut().zip(u.iter_mut()) {
                *lo += shift;
                *hi += shift;
            }
            solver.update_linear_term(&q).unwrap();
            let bounds = QpBounds {
                lb: &problem.lb,
                ub: &problem.ub,
                l: &l,
                u: &u,
            };
            solver.update_bounds(bounds).unwrap();
            solver
                .warm_start(
                    &z,
                    Some(DualWarmStart {
                        bounds: &yb,
                        rows: &yr,
                    }),
                )
                .unwrap();
            let info = solver.solve();
            if info.status == SolverStatus::Solved {
                solved += 1;
            }
            z.copy_from_slice(solver.primal());
            yb.copy_from_slice(solver.dual_bounds());
            yr.copy_from_slice(solver.dual_rows());
        }
    });
    (stats.count_total, stats.count_current, solved)
}

fn main() {
    let cycles = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    // Optional second argument `polish` / `no-polish` runs one mode only (for valgrind).
    let modes: &[bool] = match std::env::args().nth(2).as_deref() {
        Some("polish") => &[true],
        Some("no-polish") => &[false],
        _ => &[false, true],
    };
    for &polish in modes {
        let (allocations, net, solved) = run(polish, cycles);
        println!(
            "osqp (polish = {polish}): {cycles} cycles, {solved} solved, {allocations} Rust heap allocations, {net} net"
        );
        assert_eq!(solved, cycles, "every cycle should solve");
        assert_eq!(
            (allocations, net),
            (0, 0),
            "a real-time cycle must neither allocate nor free"
        );
    }
    println!("osqp allocation test: ok");
}
