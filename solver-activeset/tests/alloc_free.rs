//! Zero heap allocations and frees per cycle after setup, counted by `allocation_counter`.
//!
//! `allocation_counter` is this test binary's global allocator and counts per thread, inside
//! `measure(..)` only; the solver runs on the calling thread, so that thread's count is the
//! whole story. (The counter's own self-test is in `mpc-controller/tests/alloc_free.rs`.)
//! Every cycle's data is prepared before the counting window; inside it run exactly the calls
//! an MPC cycle makes (updates, working-set / dual warm start, solve, reading results), on
//! both the dense API and the `QpSolver` adapter, plus the rarer paths: cold start,
//! Hessian retune, constraint-matrix update, infeasible problem, iteration cap, time limit.
//!
//! "Nothing allocated, nothing freed" is `count_total == 0 && count_current == 0`:
//! `count_total` counts allocations in the window (a `realloc` is an allocation plus a
//! free, the trait's default the crate keeps) and `count_current` is allocations minus frees
//! there, so a free of memory allocated before the window makes it negative.

mod common;

use std::time::Duration;

use allocation_counter::{measure, AllocationInfo};
use common::mpc::{reference_at, CondensedMpc, NU, NX};
use mpc_traits::solver::{DualWarmStart, QpSettings, QpSolver};
use solver_activeset::{ActiveSetSolver, ActiveState, Settings, Solver, SolverStatus};

/// (allocations, frees) in a `measure` window.
fn allocs_frees(info: AllocationInfo) -> (u64, i64) {
    (
        info.count_total,
        info.count_total as i64 - info.count_current,
    )
}

struct Cycle {
    f: Vec<f64>,
    l: Vec<f64>,
    u: Vec<f64>,
}

/// A recorded closed loop (the data of each cycle), so the counted loop only replays it.
fn record(horizon: usize, cycles: usize) -> (CondensedMpc, Vec<Cycle>) {
    let mut mpc = CondensedMpc::new(horizon);
    let mut solver = Solver::new(mpc.qp.dense(), Settings::default()).unwrap();
    let (mut x, mut u_prev) = ([0.0; NX], [0.0; NU]);
    let mut out = Vec::new();
    for k in 0..cycles {
        mpc.refresh(&x, &u_prev, &reference_at(k * 5));
        out.push(Cycle {
            f: mpc.qp.f.clone(),
            l: mpc.qp.l.clone(),
            u: mpc.qp.u.clone(),
        });
        solver.update_linear_term(&mpc.qp.f).unwrap();
        solver.update_row_bounds(&mpc.qp.l, &mpc.qp.u).unwrap();
        solver.solve();
        let z = solver.solution();
        u_prev = [z[0], z[1]];
        x = mpc.step(&x, &u_prev);
    }
    (mpc, out)
}

#[test]
fn no_allocation_per_cycle_after_setup() {
    let (mpc, cycles) = record(20, 200);
    let (n, m) = (mpc.qp.n, mpc.qp.m);
    // Dual scratch shared by the loops, allocated here, outside every counting window.
    let (mut yb, mut yr) = (vec![0.0; n], vec![0.0; m]);
    let mut h2 = mpc.qp.h.clone();
    for v in h2.iter_mut() {
        *v *= 1.5;
    }
    let mut solver = dense_api_loop(&mpc, &cycles, &h2, &mut yb, &mut yr);
    no_gram_cache_loop(&mpc, &cycles, &h2, &mut yb, &mut yr);
    early_stops(&mut solver);
    infeasible(&mpc, &mut solver);
    qp_solver_adapter_loop(&mpc, &cycles, &mut yb, &mut yr);
}

/// Dense API: shifted working set (flags) and shifted duals, alternating, with cold starts,
/// a Hessian retune (`h2`) and a constraint-matrix update on the way. Returns the solver for
/// the rarer paths.
fn dense_api_loop(
    mpc: &CondensedMpc,
    cycles: &[Cycle],
    h2: &[f64],
    yb: &mut [f64],
    yr: &mut [f64],
) -> Solver {
    let (n, m) = (mpc.qp.n, mpc.qp.m);
    let mut solver = Solver::new(mpc.qp.dense(), Settings::default()).unwrap();
    let mut bw = vec![ActiveState::Inactive; n];
    let mut rw = vec![ActiveState::Inactive; m];
    let a2 = mpc.qp.a.clone();
    let (mut iters, mut solved) = (0, 0);
    let info = measure(|| {
        for (k, c) in cycles.iter().enumerate() {
            solver.update_linear_term(&c.f).unwrap();
            solver.update_row_bounds(&c.l, &c.u).unwrap();
            if k % 2 == 0 {
                mpc.shift_working_set(
                    solver.bound_working_set(),
                    solver.row_working_set(),
                    &mut bw,
                    &mut rw,
                );
                solver.set_working_set(&bw, &rw).unwrap();
            } else {
                mpc.shift_duals(solver.bound_duals(), solver.row_duals(), yb, yr);
                solver.set_working_set_from_duals(yb, yr, 0.0).unwrap();
            }
            if k % 50 == 49 {
                solver.cold_start();
            }
            if k == 100 {
                solver.update_hessian(h2).unwrap();
            }
            if k == 150 {
                solver.update_constraint_matrix(&a2).unwrap();
            }
            let info = solver.solve();
            iters += info.iterations;
            solved += info.status.is_solved() as usize;
            std::hint::black_box(solver.solution());
        }
    });
    assert_eq!(solved, cycles.len());
    assert!(iters > cycles.len(), "the loop did real work");
    assert_eq!(
        allocs_frees(info),
        (0, 0),
        "dense API: (allocations, frees) in {} cycles",
        cycles.len()
    );
    solver
}

/// The same loop without the Gram cache (the large-problem path).
fn no_gram_cache_loop(
    mpc: &CondensedMpc,
    cycles: &[Cycle],
    h2: &[f64],
    yb: &mut [f64],
    yr: &mut [f64],
) {
    let mut plain = Solver::new(
        mpc.qp.dense(),
        Settings {
            gram_cache_bytes: 0,
            ..Settings::default()
        },
    )
    .unwrap();
    let mut solved = 0;
    let info = measure(|| {
        for c in cycles {
            plain.update_linear_term(&c.f).unwrap();
            plain.update_row_bounds(&c.l, &c.u).unwrap();
            mpc.shift_duals(plain.bound_duals(), plain.row_duals(), yb, yr);
            plain.set_working_set_from_duals(yb, yr, 0.0).unwrap();
            solved += plain.solve().status.is_solved() as usize;
        }
        plain.update_hessian(h2).unwrap();
    });
    assert_eq!(solved, cycles.len());
    assert_eq!(allocs_frees(info), (0, 0), "no-cache path");
}

/// Early stops: iteration cap and time limit (settings swapped outside the window).
fn early_stops(solver: &mut Solver) {
    let mut status = SolverStatus::Solved;
    solver.cold_start();
    solver
        .update_settings(Settings {
            max_iter: 3,
            ..Settings::default()
        })
        .unwrap();
    let info = measure(|| status = solver.solve().status);
    assert_eq!(status, SolverStatus::MaxIterations);
    assert_eq!(allocs_frees(info), (0, 0), "iteration cap");
    solver.cold_start();
    solver
        .update_settings(Settings {
            time_limit: Some(Duration::from_nanos(1)),
            ..Settings::default()
        })
        .unwrap();
    let info = measure(|| status = solver.solve().status);
    assert_eq!(status, SolverStatus::TimeLimit);
    assert_eq!(allocs_frees(info), (0, 0), "time limit");
}

/// Infeasible: a hard position bound the first step cannot reach.
fn infeasible(mpc: &CondensedMpc, solver: &mut Solver) {
    let mut status = SolverStatus::Solved;
    let mut bad = mpc.clone();
    bad.refresh(
        &[bad.limits.q_max + 0.3, 0.0, 0.0, 0.0],
        &[0.0; NU],
        &[0.0; NX],
    );
    solver.update_settings(Settings::default()).unwrap();
    let info = measure(|| {
        solver.update_linear_term(&bad.qp.f).unwrap();
        solver.update_row_bounds(&bad.qp.l, &bad.qp.u).unwrap();
        status = solver.solve().status;
    });
    assert_eq!(status, SolverStatus::PrimalInfeasible);
    assert_eq!(allocs_frees(info), (0, 0), "infeasible");
}

/// The QpSolver adapter, the way the MPC layer drives it: shifted duals every cycle.
fn qp_solver_adapter_loop(mpc: &CondensedMpc, cycles: &[Cycle], yb: &mut [f64], yr: &mut [f64]) {
    let n = mpc.qp.n;
    let problem = mpc.qp.to_problem();
    let mut backend = ActiveSetSolver::setup(&problem, &QpSettings::default()).unwrap();
    let z_guess = vec![0.0; n];
    let p_values: Vec<f64> = problem.p.nzval.iter().map(|v| 2.0 * v).collect();
    let mut lb = mpc.qp.lb.clone();
    let ub = mpc.qp.ub.clone();
    let (mut solved, mut dual_res) = (0, 0.0f64);
    let info = measure(|| {
        for (k, c) in cycles.iter().enumerate() {
            backend.update_linear_term(&c.f).unwrap();
            lb[0] = -3.0 + 1e-3 * (k % 3) as f64;
            backend
                .update_bounds(mpc_traits::qp::QpBounds {
                    lb: &lb,
                    ub: &ub,
                    l: &c.l,
                    u: &c.u,
                })
                .unwrap();
            if k > 0 {
                mpc.shift_duals(backend.dual_bounds(), backend.dual_rows(), yb, yr);
                backend
                    .warm_start(
                        &z_guess,
                        Some(DualWarmStart {
                            bounds: yb,
                            rows: yr,
                        }),
                    )
                    .unwrap();
            }
            if k == 120 {
                backend.update_hessian(&p_values).unwrap();
            }
            let info = backend.solve();
            solved += info.status.is_optimal() as usize;
            dual_res = dual_res.max(info.dual_residual);
            std::hint::black_box(backend.primal());
        }
    });
    assert_eq!(solved, cycles.len());
    assert!(dual_res < 1e-8, "stationarity residual {dual_res:e}");
    assert_eq!(allocs_frees(info), (0, 0), "QpSolver adapter");
    assert!(!backend.allocates_in_solve());
}
