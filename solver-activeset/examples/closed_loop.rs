//! Closed-loop RRBot-sized MPC with the active-set solver, hot-started every cycle from
//! the previous solution shifted one stage along the horizon. Prints iteration counts.
//!
//! ```text
//! cargo run --release -p solver-activeset --example closed_loop -- [N] [cycles] [mode]
//! ```
//! `mode`: `duals` (default; shifted multipliers), `flags` (shifted working-set flags),
//! `cold`, or `adapter` (the `QpSolver` trait, driven as the MPC layer drives it).

#[path = "../tests/common/mod.rs"]
mod common;

use common::mpc::{reference_at, CondensedMpc};
use mpc_traits::qp::QpBounds;
use mpc_traits::solver::{DualWarmStart, QpSettings, QpSolver};
use solver_activeset::{ActiveSetSolver, ActiveState, Settings, Solver};

// Long because it is the example: the whole closed loop, both solver paths, top to bottom.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let horizon: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20);
    let cycles: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(600);
    let mode = args.get(3).map_or("duals", |s| s.as_str());
    let verbose = std::env::var_os("VERBOSE").is_some();
    let mut mpc = CondensedMpc::new(horizon);
    let (n, m) = (mpc.qp.n, mpc.qp.m);
    let mut solver = Solver::new(mpc.qp.dense(), Settings::default()).expect("valid problem");
    let mut backend = ActiveSetSolver::setup(&mpc.qp.to_problem(), &QpSettings::default())
        .expect("valid problem");
    let (mut x, mut u_prev) = ([0.0; 4], [0.0; 2]);
    let mut bw = vec![ActiveState::Inactive; n];
    let mut rw = vec![ActiveState::Inactive; m];
    let (mut yb, mut yr, mut zw) = (vec![0.0; n], vec![0.0; m], vec![0.0; n]);
    let (mut iters, mut max_iters) = (0, 0);
    let mut times = Vec::with_capacity(cycles);
    for cycle in 0..cycles {
        mpc.refresh(&x, &u_prev, &reference_at(cycle));
        let t0 = std::time::Instant::now();
        let (it, z0) = if mode == "adapter" {
            let b = &mut backend;
            b.update_linear_term(&mpc.qp.f).unwrap();
            let q = &mpc.qp;
            b.update_bounds(QpBounds {
                lb: &q.lb,
                ub: &q.ub,
                l: &q.l,
                u: &q.u,
            })
            .unwrap();
            if cycle > 0 {
                mpc.shift_primal(b.primal(), &mut zw);
                mpc.shift_duals(b.dual_bounds(), b.dual_rows(), &mut yb, &mut yr);
                b.warm_start(
                    &zw,
                    Some(DualWarmStart {
                        bounds: &yb,
                        rows: &yr,
                    }),
                )
                .unwrap();
            }
            let info = b.solve();
            assert!(info.status.is_optimal(), "cycle {cycle}: {info:?}");
            (info.iterations as usize, [b.primal()[0], b.primal()[1]])
        } else {
            let s = &mut solver;
            s.update_linear_term(&mpc.qp.f).unwrap();
            s.update_row_bounds(&mpc.qp.l, &mpc.qp.u).unwrap();
            match mode {
                "cold" => s.cold_start(),
                "flags" if cycle > 0 => {
                    mpc.shift_working_set(
                        s.bound_working_set(),
                        s.row_working_set(),
                        &mut bw,
                        &mut rw,
                    );
                    s.set_working_set(&bw, &rw).unwrap();
                }
                _ if cycle > 0 => {
                    mpc.shift_duals(s.bound_duals(), s.row_duals(), &mut yb, &mut yr);
                    s.set_working_set_from_duals(&yb, &yr, 0.0).unwrap();
                }
                _ => {}
            }
            let info = s.solve();
            assert!(info.status.is_solved(), "cycle {cycle}: {info:?}");
            if verbose && info.iterations > 10 {
                println!(
                    "cycle {cycle}: {} iterations (+{} -{}), |W| {}",
                    info.iterations, info.additions, info.removals, info.working_set_size
                );
            }
            (info.iterations, [s.solution()[0], s.solution()[1]])
        };
        times.push(t0.elapsed());
        iters += it;
        max_iters = max_iters.max(it);
        u_prev = z0;
        x = mpc.step(&x, &u_prev);
    }
    times.sort();
    let pct = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize].as_secs_f64() * 1e6;
    println!(
        "N={horizon} n={n} m={m} cycles={cycles} mode={mode}: mean iterations {:.2}, max {max_iters}; \
         solver-side cycle median {:.1} µs, p99 {:.1} µs (wall)",
        iters as f64 / cycles as f64,
        pct(0.5),
        pct(0.99)
    );
}
