//! Condensed MPC at 1 kHz sampling (dt = 1 ms): consecutive predicted positions are
//! nearly parallel rows, the hard case for the dependence test. The closed loop must
//! stay solved and agree with Clarabel.

mod common;

use common::mpc::{reference_at, CondensedMpc, Limits, NU, NX};
use common::{clarabel, RefStatus};
use solver_activeset::{Settings, Solver, SolverStatus};

#[test]
fn one_kilohertz_closed_loop_agrees_with_clarabel() {
    for horizon in [20, 50] {
        let limits = Limits {
            du_max: 0.05,
            ..Limits::default()
        };
        let mut mpc = CondensedMpc::with_dt(horizon, limits, 0.001);
        let mut s = Solver::new(mpc.qp.dense(), Settings::default()).unwrap();
        let (mut x, mut u) = ([0.0; NX], [0.0; NU]);
        let (mut yb, mut yr) = (vec![0.0; mpc.qp.n], vec![0.0; mpc.qp.m]);
        let mut max_iter = 0;
        for k in 0..400 {
            // A reference step every 100 cycles (0.1 s).
            mpc.refresh(&x, &u, &reference_at(k * 3 / 2));
            s.update_linear_term(&mpc.qp.f).unwrap();
            s.update_row_bounds(&mpc.qp.l, &mpc.qp.u).unwrap();
            if k > 0 {
                mpc.shift_duals(s.bound_duals(), s.row_duals(), &mut yb, &mut yr);
                s.set_working_set_from_duals(&yb, &yr, 0.0).unwrap();
            }
            let info = s.solve();
            assert_eq!(
                info.status,
                SolverStatus::Solved,
                "N={horizon} cycle {k}: {info:?}"
            );
            max_iter = max_iter.max(info.iterations);
            if k % 25 == 0 {
                let r = clarabel(&mpc.qp);
                assert_eq!(r.status, RefStatus::Solved);
                let dz =
                    r.z.iter()
                        .zip(s.solution())
                        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                let rel = (info.objective - r.objective).abs() / (1.0 + r.objective.abs());
                assert!(
                    dz < 1e-4 && rel < 1e-6,
                    "N={horizon} cycle {k}: |Δz| {dz:e}, Δobj {rel:e}"
                );
            }
            u = [s.solution()[0], s.solution()[1]];
            x = mpc.step(&x, &u);
        }
        println!("N={horizon}: max iterations {max_iter}");
    }
}
