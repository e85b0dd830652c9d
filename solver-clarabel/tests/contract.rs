//! The backend contract of `mpc_traits::conformance`, plus Clarabel-specific behaviour.

use mpc_traits::conformance;
use mpc_traits::solver::{QpSettings, QpSolver, SolverStatus};
use mpc_traits::SolverError;
use solver_clarabel::ClarabelSolver;
use std::time::Duration;

/// Tight tolerances: Clarabel reaches them in a few extra iterations and the fixtures are
/// compared to hand-derived values.
fn tight() -> QpSettings {
    QpSettings {
        eps_abs: 1e-9,
        eps_rel: 1e-9,
        ..Default::default()
    }
}

mpc_traits::qp_solver_contract_tests!(ClarabelSolver, settings = tight(), tol = 1e-6);

#[test]
fn infeasible_iterate_is_nan_not_a_certificate() {
    let p = conformance::row_infeasible_1d();
    let mut s = ClarabelSolver::setup(&p, &QpSettings::default()).unwrap();
    let info = s.solve();
    assert_eq!(info.status, SolverStatus::PrimalInfeasible);
    assert!(s.primal()[0].is_nan() && s.dual_rows()[0].is_nan());
    assert!(info.objective.is_nan());
}

#[test]
fn unconstrained_problem_has_no_cones() {
    // All bounds infinite: Clarabel gets an empty A_c.
    let p = conformance::unconstrained_2d();
    let mut s = ClarabelSolver::setup(&p, &tight()).unwrap();
    assert_eq!(s.solve().status, SolverStatus::Solved);
    assert!((s.primal()[0] - 1.0).abs() < 1e-8 && (s.primal()[1] + 2.0).abs() < 1e-8);
}

#[test]
fn interval_may_narrow_to_an_equality_but_not_reopen_one() {
    let mut f = conformance::fixtures().remove(0);
    let mut s = ClarabelSolver::setup(&f.problem, &tight()).unwrap();
    f.problem.lb[2] = 0.25;
    f.problem.ub[2] = 0.25;
    s.update_bounds(f.problem.bounds()).unwrap();
    assert_eq!(s.solve().status, SolverStatus::Solved);
    assert!((s.primal()[2] - 0.25).abs() < 1e-6);

    let mut s = ClarabelSolver::setup(&f.problem, &tight()).unwrap();
    f.problem.ub[2] = 0.5;
    let e = s.update_bounds(f.problem.bounds()).unwrap_err().to_string();
    assert!(
        e.contains("variable bound 2") && e.contains("equalit"),
        "{e}"
    );
}

#[test]
fn iteration_cap_keeps_the_last_iterate() {
    let f = conformance::fixtures().remove(3);
    let s = QpSettings {
        max_iter: 2,
        ..tight()
    };
    let mut solver = ClarabelSolver::setup(&f.problem, &s).unwrap();
    let info = solver.solve();
    assert_eq!(info.status, SolverStatus::MaxIterations);
    assert_eq!(info.native_status, 7);
    assert!(info.iterations <= 2);
    assert!(solver.primal().iter().all(|v| v.is_finite()));
    assert!(info.primal_residual.is_finite());
}

#[test]
fn time_limit_is_reported() {
    let f = conformance::fixtures().remove(3);
    let s = QpSettings {
        time_limit: Some(Duration::from_nanos(1)),
        ..tight()
    };
    let mut solver = ClarabelSolver::setup(&f.problem, &s).unwrap();
    let info = solver.solve();
    assert_eq!(info.status, SolverStatus::TimeLimit, "{info:?}");
}

#[test]
fn settings_and_problem_are_validated() {
    let f = conformance::fixtures().remove(1);
    let bad = QpSettings {
        eps_rel: -1.0,
        ..Default::default()
    };
    assert!(matches!(
        ClarabelSolver::setup(&f.problem, &bad),
        Err(SolverError::InvalidSetting {
            field: "eps_rel",
            ..
        })
    ));
    let mut p = f.problem.clone();
    p.l[0] = 4.0; // l > u
    assert!(matches!(
        ClarabelSolver::setup(&p, &QpSettings::default()),
        Err(SolverError::InvalidData(_))
    ));
}

#[test]
fn warm_start_is_checked_and_ignored() {
    let f = conformance::fixtures().remove(3);
    let mut s = ClarabelSolver::setup(&f.problem, &tight()).unwrap();
    let cold = s.solve();
    s.warm_start(&f.solution, None).unwrap();
    let warm = s.solve();
    assert_eq!(cold.iterations, warm.iterations);
    assert!(s.warm_start(&[f64::NAN, 0.0], None).is_err());
    assert_eq!(s.backend(), "clarabel");
    assert_eq!(s.dimensions(), (2, 3));
}
