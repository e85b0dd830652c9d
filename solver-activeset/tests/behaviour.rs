//! Behaviour around the edges: early stops keep a usable best iterate, failures lead to a
//! cold start, bad updates are errors that leave the solver as it was, flags naming an
//! infinite side are ignored, equalities stay in the working set.

mod common;

use std::time::Duration;

use common::mpc::{reference_at, CondensedMpc, NU, NX};
use solver_activeset::{
    ActiveState, DenseQp, Settings, Solver, SolverError, SolverStatus, StartKind,
};

const INF: f64 = f64::INFINITY;

fn mpc_solver() -> (CondensedMpc, Solver) {
    let mut mpc = CondensedMpc::new(20);
    mpc.refresh(&[0.2, -0.1, 0.5, 0.0], &[0.0; NU], &reference_at(0));
    let s = Solver::new(mpc.qp.dense(), Settings::default()).unwrap();
    (mpc, s)
}

#[test]
fn iteration_cap_keeps_a_dual_feasible_best_iterate_and_restarts_cold() {
    let (mpc, mut s) = mpc_solver();
    s.update_settings(Settings {
        max_iter: 5,
        ..Settings::default()
    })
    .unwrap();
    let info = s.solve();
    assert_eq!(info.status, SolverStatus::MaxIterations);
    assert_eq!(info.iterations, 5);
    // The iterate is finite, its residual is reported, its multipliers have the right signs.
    assert!(s.solution().iter().all(|v| v.is_finite()));
    assert!((info.primal_residual - mpc.qp.violation(s.solution())).abs() < 1e-9);
    assert!(info.primal_residual > 0.0);
    for (st, y) in s.row_working_set().iter().zip(s.row_duals()) {
        match st {
            ActiveState::Upper => assert!(*y >= 0.0),
            ActiveState::Lower => assert!(*y <= 0.0),
            ActiveState::Inactive => assert_eq!(*y, 0.0),
        }
    }
    // After a failure the next solve is cold, and with the default cap it solves.
    s.update_settings(Settings::default()).unwrap();
    let info = s.solve();
    assert_eq!(info.start, StartKind::Cold);
    assert_eq!(info.status, SolverStatus::Solved);
    // ... and the one after is hot.
    assert_eq!(s.solve().start, StartKind::Hot);
}

#[test]
fn time_limit_stops_with_the_best_iterate() {
    let (_, mut s) = mpc_solver();
    s.update_settings(Settings {
        time_limit: Some(Duration::from_nanos(1)),
        ..Settings::default()
    })
    .unwrap();
    let info = s.solve();
    assert_eq!(info.status, SolverStatus::TimeLimit);
    assert!(s.solution().iter().all(|v| v.is_finite()));
    assert!(info.objective.is_finite());
}

#[test]
fn infeasible_then_feasible_again() {
    let (mut mpc, mut s) = mpc_solver();
    mpc.refresh(
        &[mpc.limits.q_max + 0.2, 0.0, 0.0, 0.0],
        &[0.0; NU],
        &[0.0; NX],
    );
    s.update_linear_term(&mpc.qp.f).unwrap();
    s.update_row_bounds(&mpc.qp.l, &mpc.qp.u).unwrap();
    assert_eq!(s.solve().status, SolverStatus::PrimalInfeasible);
    mpc.refresh(&[0.0; NX], &[0.0; NU], &reference_at(0));
    s.update_linear_term(&mpc.qp.f).unwrap();
    s.update_row_bounds(&mpc.qp.l, &mpc.qp.u).unwrap();
    let info = s.solve();
    assert_eq!(
        (info.status, info.start),
        (SolverStatus::Solved, StartKind::Cold)
    );
}

#[test]
fn a_non_positive_definite_hessian_is_refused_and_the_old_one_kept() {
    let (mpc, mut s) = mpc_solver();
    let before = s.solve();
    let z_before = s.solution().to_vec();
    let mut bad = mpc.qp.h.clone();
    let n = mpc.qp.n;
    bad[(n - 1) * n + (n - 1)] = -1.0;
    let err = s.update_hessian(&bad).unwrap_err();
    assert!(
        matches!(err, SolverError::NotPositiveDefinite { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("not positive definite"), "{err}");
    s.cold_start();
    let after = s.solve();
    assert_eq!(after.status, SolverStatus::Solved);
    assert!((after.objective - before.objective).abs() < 1e-9);
    let dz = z_before
        .iter()
        .zip(s.solution())
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(dz < 1e-9);
}

#[test]
fn bad_inputs_are_errors_naming_the_field() {
    let (mpc, mut s) = mpc_solver();
    let e = s.update_linear_term(&[0.0; 3]).unwrap_err().to_string();
    assert!(e.contains("`f` has length 3, expected 80"), "{e}");
    let e = s
        .set_working_set(&[ActiveState::Inactive; 2], &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("`bounds` has length 2, expected 80"), "{e}");
    let mut yb = vec![0.0; mpc.qp.n];
    yb[4] = f64::NAN;
    let e = s
        .set_working_set_from_duals(&yb, &vec![0.0; mpc.qp.m], 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`bound_duals[4]` is NaN"), "{e}");
    let e = s
        .update_settings(Settings {
            dual_tol: f64::NAN,
            ..Settings::default()
        })
        .unwrap_err()
        .to_string();
    assert!(e.contains("`dual_tol`"), "{e}");
    // Nothing above changed the solver.
    assert_eq!(s.solve().status, SolverStatus::Solved);
}

#[test]
fn flags_on_infinite_sides_are_ignored_and_equalities_always_held() {
    // min ½‖z‖² − 2 z0 − 2 z1,  z0 + z1 = 1 (equality row),  z0 ≤ 10 (no lower side).
    let qp = DenseQp::new(
        vec![1.0, 0.0, 0.0, 1.0],
        vec![-2.0, -2.0],
        vec![1.0, 1.0],
        vec![1.0],
        vec![1.0],
        vec![-INF, -INF],
        vec![10.0, INF],
    )
    .unwrap();
    let mut s = Solver::new(qp, Settings::default()).unwrap();
    // A lower flag on z0 (infinite lower side), an upper flag on z1 (infinite), and the
    // equality flagged inactive: all three flags are wrong.
    s.set_working_set(
        &[ActiveState::Lower, ActiveState::Upper],
        &[ActiveState::Inactive],
    )
    .unwrap();
    let info = s.solve();
    assert_eq!(info.status, SolverStatus::Solved);
    assert!((s.solution()[0] - 0.5).abs() < 1e-12 && (s.solution()[1] - 0.5).abs() < 1e-12);
    // z + y·1 − 2 = 0 → y = 1.5 > 0: the equality reported as upper.
    assert!((s.row_duals()[0] - 1.5).abs() < 1e-12);
    assert_eq!(s.row_working_set(), &[ActiveState::Upper]);
    assert_eq!(s.bound_working_set(), &[ActiveState::Inactive; 2]);
}

#[test]
fn hot_start_from_own_working_set_after_data_change() {
    // Closed loop without any new guess: the solver keeps its own working set.
    let mut mpc = CondensedMpc::new(10);
    let mut s = Solver::new(mpc.qp.dense(), Settings::default()).unwrap();
    let (mut x, mut u) = ([0.0; NX], [0.0; NU]);
    for k in 0..60 {
        mpc.refresh(&x, &u, &reference_at(k));
        s.update_linear_term(&mpc.qp.f).unwrap();
        s.update_row_bounds(&mpc.qp.l, &mpc.qp.u).unwrap();
        let info = s.solve();
        assert_eq!(info.status, SolverStatus::Solved);
        assert_eq!(
            info.start,
            if k == 0 {
                StartKind::Cold
            } else {
                StartKind::Hot
            }
        );
        let r = common::clarabel(&mpc.qp);
        let dz =
            r.z.iter()
                .zip(s.solution())
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(dz < 1e-5, "cycle {k}: |Δz| {dz:e}");
        u = [s.solution()[0], s.solution()[1]];
        x = mpc.step(&x, &u);
    }
}
