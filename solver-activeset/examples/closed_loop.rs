//! Closed-loop RRBot-sized MPC with the active-set solver, hot-started from the
//! shifted previous working set. Prints iterations and working-set sizes.
//!
//! `cargo run --release -p solver-activeset --example closed_loop -- [N] [cycles] [cold]`

#[path = "../tests/common/mod.rs"]
mod common;

use common::mpc::{reference_at, CondensedMpc};
use solver_activeset::{ActiveState, Settings, Solver};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let horizon: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20);
    let cycles: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(600);
    let cold = args.get(3).is_some_and(|s| s == "cold");
    let duals = args.get(3).is_some_and(|s| s == "duals");
    let mut mpc = CondensedMpc::new(horizon);
    let mut solver = Solver::new(mpc.qp.dense(), Settings::default()).expect("valid problem");
    let (mut x, mut u_prev) = ([0.0; 4], [0.0; 2]);
    let mut bw = vec![ActiveState::Inactive; mpc.qp.n];
    let mut rw = vec![ActiveState::Inactive; mpc.qp.m];
    let (mut iters, mut max_iters, mut ws) = (0, 0, 0);
    for cycle in 0..cycles {
        mpc.refresh(&x, &u_prev, &reference_at(cycle));
        solver.update_linear_term(&mpc.qp.f).unwrap();
        solver.update_row_bounds(&mpc.qp.l, &mpc.qp.u).unwrap();
        if cold {
            solver.cold_start();
        } else if cycle > 0 && duals {
            let (mut yb, mut yr) = (vec![0.0; mpc.qp.n], vec![0.0; mpc.qp.m]);
            mpc.shift_duals(solver.bound_duals(), solver.row_duals(), &mut yb, &mut yr);
            solver.set_working_set_from_duals(&yb, &yr, 0.0).unwrap();
        } else if cycle > 0 {
            mpc.shift_working_set(
                solver.bound_working_set(),
                solver.row_working_set(),
                &mut bw,
                &mut rw,
            );
            solver.set_working_set(&bw, &rw).unwrap();
        }
        let info = solver.solve();
        assert!(info.status.is_solved(), "cycle {cycle}: {info:?}");
        iters += info.iterations;
        if std::env::var_os("VERBOSE").is_some() && info.iterations > 10 {
            println!(
                "cycle {cycle}: {} iterations (+{} -{}), |W| {}",
                info.iterations, info.additions, info.removals, info.working_set_size
            );
        }
        max_iters = max_iters.max(info.iterations);
        ws += info.working_set_size;
        let z = solver.solution();
        u_prev = [z[0], z[1]];
        x = mpc.step(&x, &u_prev);
    }
    println!(
        "N={horizon} n={} m={} cycles={cycles} mean iterations {:.2} max {max_iters} mean |W| {:.1}",
        mpc.qp.n,
        mpc.qp.m,
        iters as f64 / cycles as f64,
        ws as f64 / cycles as f64
    );
}
