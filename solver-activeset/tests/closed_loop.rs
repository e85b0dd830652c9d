//! A closed loop of the RRBot-sized condensed MPC, hot-started from shifted working-set
//! flags, compared with Clarabel every ten cycles.

mod common;
use common::mpc::{reference_at, CondensedMpc};
use common::{clarabel, RefStatus};
use solver_activeset::{Settings, Solver, SolverStatus};

#[test]
fn closed_loop_matches_clarabel() {
    let mut mpc = CondensedMpc::new(20);
    let mut solver = Solver::new(mpc.qp.dense(), Settings::default()).unwrap();
    let mut x = [0.0; 4];
    let mut u_prev = [0.0; 2];
    let mut bw = vec![Default::default(); mpc.qp.n];
    let mut rw = vec![Default::default(); mpc.qp.m];
    for cycle in 0..300 {
        mpc.refresh(&x, &u_prev, &reference_at(cycle));
        solver.update_linear_term(&mpc.qp.f).unwrap();
        solver.update_row_bounds(&mpc.qp.l, &mpc.qp.u).unwrap();
        let info = solver.solve();
        assert_eq!(info.status, SolverStatus::Solved, "cycle {cycle}: {info:?}");
        if cycle % 10 == 0 {
            let r = clarabel(&mpc.qp);
            assert_eq!(r.status, RefStatus::Solved);
            let z = solver.solution();
            let dz = z
                .iter()
                .zip(&r.z)
                .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
            println!(
                "cycle {cycle}: iters {} ws {} obj {} vs {} dz {dz:e}",
                info.iterations, info.working_set_size, info.objective, r.objective
            );
            assert!(dz < 1e-5);
            assert!(
                (info.objective - mpc.qp.objective(z)).abs() < 1e-8 * (1.0 + info.objective.abs())
            );
        }
        let z = solver.solution();
        u_prev = [z[0], z[1]];
        x = mpc.step(&x, &u_prev);
        mpc.shift_working_set(
            solver.bound_working_set(),
            solver.row_working_set(),
            &mut bw,
            &mut rw,
        );
        solver.set_working_set(&bw, &rw).unwrap();
    }
}
