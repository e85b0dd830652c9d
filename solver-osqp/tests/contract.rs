//! The backend contract of `mpc_traits::conformance`, plus OSQP-specific behaviour.

use mpc_traits::conformance;
use mpc_traits::solver::{DualWarmStart, QpSettings, QpSolver, SolverStatus};
use mpc_traits::SolverError;
use solver_osqp::OsqpSolver;
use std::time::Duration;

/// Tight tolerances with polishing: the polished point is exact up to the linear solve, so the
/// fixtures' hand-derived values are matched to 1e-6.
fn tight() -> QpSettings {
    QpSettings {
        eps_abs: 1e-8,
        eps_rel: 1e-8,
        polish: true,
        ..Default::default()
    }
}

mpc_traits::qp_solver_contract_tests!(OsqpSolver, settings = tight(), tol = 1e-6);

#[test]
fn known_solutions_without_polish() {
    let s = QpSettings {
        polish: false,
        ..tight()
    };
    conformance::check_known_solutions(&setup, &s, 1e-5);
}

#[test]
fn free_rows_and_bounds_are_not_stacked() {
    let f = conformance::fixtures().remove(2);
    // 3 rows (one free) + 2 variables each with one finite side.
    let s = OsqpSolver::setup(&f.problem, &tight()).unwrap();
    assert_eq!(s.stacked_rows(), 4);
    assert_eq!(s.dimensions(), (2, 3));
    assert_eq!(s.backend(), "osqp");
}

#[test]
fn infeasible_iterate_is_nan_and_the_next_solve_starts_cold() {
    let p = conformance::row_infeasible_1d();
    let mut s = OsqpSolver::setup(&p, &QpSettings::default()).unwrap();
    let info = s.solve();
    assert_eq!(info.status, SolverStatus::PrimalInfeasible, "{info:?}");
    assert!(s.primal()[0].is_nan() && s.dual_rows()[0].is_nan() && info.objective.is_nan());
    // Relax the row: the next solve starts from zero, not from the diverged iterate.
    s.update_bounds(mpc_traits::qp::QpBounds {
        lb: &[0.0],
        ub: &[f64::INFINITY],
        l: &[-f64::INFINITY],
        u: &[1.0],
    })
    .unwrap();
    let info = s.solve();
    assert_eq!(info.status, SolverStatus::Solved, "{info:?}");
    assert!(s.primal()[0].abs() < 1e-4);
}

#[test]
fn iteration_cap_keeps_the_best_iterate() {
    let f = conformance::fixtures().remove(3);
    let s = QpSettings {
        max_iter: 3,
        adaptive_rho: false,
        ..tight()
    };
    let mut solver = OsqpSolver::setup(&f.problem, &s).unwrap();
    let info = solver.solve();
    assert_eq!(info.status, SolverStatus::MaxIterations, "{info:?}");
    assert_eq!(info.native_status, -2);
    assert_eq!(info.iterations, 3);
    assert!(solver.primal().iter().all(|v| v.is_finite()));
    assert!(info.primal_residual.is_finite() && info.objective.is_finite());
}

#[test]
fn time_limit_is_reported() {
    let f = conformance::fixtures().remove(3);
    let s = QpSettings {
        time_limit: Some(Duration::from_nanos(1)),
        eps_abs: 1e-12,
        eps_rel: 1e-12,
        ..Default::default()
    };
    let mut solver = OsqpSolver::setup(&f.problem, &s).unwrap();
    let info = solver.solve();
    assert_eq!(info.status, SolverStatus::TimeLimit, "{info:?}");
    assert_eq!(info.native_status, -6);
}

#[test]
fn warm_start_from_the_solution_converges_at_once() {
    let f = conformance::fixtures().remove(3);
    let s = QpSettings {
        polish: false,
        ..tight()
    };
    let mut solver = OsqpSolver::setup(&f.problem, &s).unwrap();
    let cold = solver.solve();
    solver
        .warm_start(
            &f.solution,
            Some(DualWarmStart {
                bounds: &f.dual_bounds,
                rows: &f.dual_rows,
            }),
        )
        .unwrap();
    let warm = solver.solve();
    assert_eq!(warm.status, SolverStatus::Solved);
    assert!(
        warm.iterations < cold.iterations,
        "warm {} vs cold {}",
        warm.iterations,
        cold.iterations
    );
    // Primal only: duals start at zero, still converges.
    solver.warm_start(&f.solution, None).unwrap();
    assert_eq!(solver.solve().status, SolverStatus::Solved);
    // Cold start: from zero again (ρ keeps its adapted value, so the count differs slightly
    // from the first solve), clearly slower than the warm start.
    solver.cold_start();
    let again = solver.solve();
    assert_eq!(again.status, SolverStatus::Solved);
    assert!(again.iterations > warm.iterations);
}

#[test]
fn equality_may_open_into_an_interval() {
    // OSQP needs no fixed equality pattern: a row may switch between l = u and l < u.
    let mut f = conformance::fixtures().remove(1);
    let mut s = OsqpSolver::setup(&f.problem, &tight()).unwrap();
    f.problem.l[0] = 0.0; // z0 + z1 ∈ [0, 3]: unconstrained optimum 0 is inside
    s.update_bounds(f.problem.bounds()).unwrap();
    assert_eq!(s.solve().status, SolverStatus::Solved);
    assert!(s.primal().iter().all(|v| v.abs() < 1e-6));
}

#[test]
fn settings_and_problem_are_validated() {
    let f = conformance::fixtures().remove(1);
    let bad = QpSettings {
        rho: 0.0,
        ..Default::default()
    };
    assert!(matches!(
        OsqpSolver::setup(&f.problem, &bad),
        Err(SolverError::InvalidSetting { field: "rho", .. })
    ));
    // A non-convex Hessian is a setup error, not a panic.
    let mut p = f.problem.clone();
    p.p.nzval = vec![1.0, -2.0];
    assert!(matches!(
        OsqpSolver::setup(&p, &QpSettings::default()),
        Err(SolverError::Setup {
            backend: "osqp",
            ..
        })
    ));
}

#[test]
fn unconstrained_problem_has_no_stacked_rows() {
    let p = conformance::unconstrained_2d();
    let mut s = OsqpSolver::setup(&p, &tight()).unwrap();
    assert_eq!(s.stacked_rows(), 0);
    assert_eq!(s.solve().status, SolverStatus::Solved);
    assert!((s.primal()[0] - 1.0).abs() < 1e-6 && (s.primal()[1] + 2.0).abs() < 1e-6);
}
