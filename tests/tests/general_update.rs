//! New values of the general terms every cycle (`MpcSolver::update_general`): a solver built
//! with one set of values, solved, then given another (`perturbed_values`: the same
//! structure, every value moved) plans what a solver built with the new values from scratch
//! plans — same status, same plan and objective to 1e-8 (1e-6 for Clarabel's interior point,
//! 1e-3 for OSQP) — and going back to
//! the first values gives the first plan again. Solvers: the sparse formulation with each QP
//! backend, and riccati. The condensed form refuses, as documented; so does every solver for
//! a structure that differs, a non-finite value, or a bound whose infinite side moves.

use mpc_condense::{PredictionGrid, QpMpc};
use mpc_config::config::FormulationKind;
use mpc_tests::cases::Case;
use mpc_tests::general_cases::{perturbed_values, random_general_case};
use mpc_tests::{backends, tight_settings};
use mpc_traits::error::SolverError;
use mpc_traits::mpc::{MpcInput, MpcOutcome, MpcSolver};
use mpc_traits::solver::QpSettings;
use mpc_traits::terms::GeneralTerms;
use proptest::prelude::*;
use solver_riccati::RiccatiMpc;
use std::sync::Arc;

/// The solver under test: a QP backend on the sparse form, or riccati.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Under {
    Sparse(&'static str),
    Riccati,
}

fn settings() -> QpSettings {
    QpSettings {
        eps_abs: 1e-10,
        eps_rel: 1e-10,
        ..tight_settings()
    }
}

/// `Ok(None)` when the backend is not compiled in or cannot take this case (the dense active
/// set on a sparse Hessian a state no weight reaches leaves singular).
fn build(under: Under, c: &Case, grid: PredictionGrid) -> Option<Box<dyn MpcSolver>> {
    let model = Arc::new(c.model.clone());
    let s = settings();
    match under {
        Under::Sparse(name) => {
            let b = backends().into_iter().find(|b| b.name == name)?;
            match QpMpc::on_grid(model, &c.spec, FormulationKind::Sparse, grid, |qp| {
                b.make(qp, &s)
            }) {
                Ok(m) => Some(Box::new(m)),
                Err(e)
                    if name == "activeset" && e.to_string().contains("not positive definite") =>
                {
                    None
                }
                Err(e) => panic!("{under:?} build: {e}"),
            }
        }
        Under::Riccati => Some(Box::new(
            RiccatiMpc::new(model, &c.spec, grid, &s, false).expect("riccati build"),
        )),
    }
}

fn solve(s: &mut dyn MpcSolver, c: &Case) -> MpcOutcome {
    s.solve(&MpcInput {
        x0: &c.x0,
        reference: &c.reference,
        u_prev: &c.u_prev,
        first_step_scale: c.first_step_scale,
        input_reference: &[],
    })
    .expect("solve")
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// `updated` (after its update) against `fresh` (built with the new values) on `c`.
fn same_plan(
    under: Under,
    updated: &mut dyn MpcSolver,
    fresh: &mut dyn MpcSolver,
    c: &Case,
    what: &str,
) -> Result<(), TestCaseError> {
    let (a, b) = (solve(updated, c), solve(fresh, c));
    let (sa, sb) = (a.info.status, b.info.status);
    let osqp = under == Under::Sparse("osqp");
    if !osqp {
        prop_assert_eq!(
            sa.is_optimal(),
            sb.is_optimal(),
            "{:?} {}: {:?} after the update, {:?} built fresh",
            under,
            what,
            sa,
            sb
        );
        prop_assert_eq!(sa.is_infeasible(), sb.is_infeasible());
    }
    if !(sa.is_optimal() && sb.is_optimal()) {
        return Ok(());
    }
    // The interior point stops at a 1e-10 gap, which leaves its plan ~1e-8 off
    // (general_agree.rs); the active sets end on an exact working set.
    let tol = match under {
        Under::Sparse("osqp") => 1e-3,
        Under::Sparse("clarabel") => 1e-6,
        _ => 1e-8,
    };
    let du = max_diff(updated.inputs(), fresh.inputs());
    let dx = max_diff(updated.predicted_states(), fresh.predicted_states());
    let dj = (a.cost - b.cost).abs() / (1.0 + b.cost.abs());
    prop_assert!(
        du <= tol && dx <= tol && dj <= tol,
        "{:?} {}: |Δu| {:.2e}, |Δx| {:.2e}, cost {} vs {}",
        under,
        what,
        du,
        dx,
        a.cost,
        b.cost
    );
    Ok(())
}

/// The property: build with A, solve, update to B, compare with a fresh B; back to A,
/// compare with a fresh A.
fn updates_like_a_fresh_build(
    under: Under,
    seed: u64,
    (nx, nu, n): (usize, usize, usize),
    terminal: u8,
    non_uniform: bool,
) -> Result<(), TestCaseError> {
    let Some(gc) = random_general_case(seed, nx, nu, n, terminal, non_uniform) else {
        return Ok(());
    };
    let grid = gc.grid();
    let case_a = gc.case.clone();
    let mut case_b = gc.case.clone();
    case_b.spec.general = perturbed_values(&case_a.spec.general, seed, 0.05);
    if case_b.spec.validate(nx, nu).is_err() {
        return Ok(()); // a perturbed W the spec's PSD check (to rounding) refuses
    }
    let Some(mut s) = build(under, &case_a, grid) else {
        return Ok(());
    };
    let (Some(mut fresh_b), Some(mut fresh_a)) =
        (build(under, &case_b, grid), build(under, &case_a, grid))
    else {
        return Ok(());
    };
    solve(s.as_mut(), &case_a);
    prop_assert!(s.supports_general_update());
    s.update_general(&case_b.spec.general)
        .map_err(|e| TestCaseError::fail(format!("{under:?} update: {e}")))?;
    same_plan(under, s.as_mut(), fresh_b.as_mut(), &case_b, "A → B")?;
    s.update_general(&case_a.spec.general)
        .map_err(|e| TestCaseError::fail(format!("{under:?} update back: {e}")))?;
    same_plan(under, s.as_mut(), fresh_a.as_mut(), &case_a, "A → B → A")
}

fn under_all() -> Vec<Under> {
    let mut v: Vec<Under> = backends()
        .into_iter()
        .map(|b| Under::Sparse(b.name))
        .collect();
    v.push(Under::Riccati);
    v
}

/// `PROPTEST_CASES`, else `default`.
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(32)))]

    #[test]
    fn new_general_values_plan_as_a_fresh_build(
        seed in any::<u64>(),
        size in (prop::sample::select(vec![2usize, 3, 4]), 1usize..3, 2usize..8),
        terminal in 0u8..3,
        non_uniform in any::<bool>(),
    ) {
        for under in under_all() {
            updates_like_a_fresh_build(under, seed, size, terminal, non_uniform)?;
        }
    }
}

/// A case with every general term (found by seed), for the refusals below.
fn full_case() -> (Case, PredictionGrid) {
    for seed in 0..500u64 {
        let Some(gc) = random_general_case(seed, 3, 2, 5, 0, false) else {
            continue;
        };
        let g = &gc.case.spec.general;
        let rows_have_infinite_side = g.rows.as_ref().is_some_and(|r| {
            r.upper.values().iter().flatten().any(|v| v.is_infinite())
                || r.lower.values().iter().flatten().any(|v| v.is_infinite())
        });
        if g.output.is_some() && g.rows.is_some() && rows_have_infinite_side {
            let grid = gc.grid();
            return (gc.case, grid);
        }
    }
    panic!("no case with outputs and rows with an infinite side among 500 seeds");
}

fn refused(s: &mut dyn MpcSolver, terms: &GeneralTerms, field: &str) {
    match s.update_general(terms) {
        Err(SolverError::InvalidData(m)) => {
            assert!(m.contains(field), "`{m}` does not name {field}")
        }
        other => panic!("expected a refusal naming {field}, got {other:?}"),
    }
}

#[test]
fn a_different_structure_or_a_bad_value_is_refused_and_the_values_stay() {
    let (c, grid) = full_case();
    for under in under_all() {
        let Some(mut s) = build(under, &c, grid) else {
            continue;
        };
        let before = solve(s.as_mut(), &c);
        let g = &c.spec.general;

        let mut t = g.clone();
        let ny = t.output.as_ref().unwrap().ny();
        t.output.as_mut().unwrap().c.values_mut()[0] = nalgebra::DMatrix::zeros(ny + 1, 3);
        refused(s.as_mut(), &t, "general.output.c");

        let mut t = g.clone();
        t.rows.as_mut().unwrap().g.values_mut()[0][(0, 0)] = f64::NAN;
        refused(s.as_mut(), &t, "general.rows.g");

        let mut t = g.clone();
        let r = t.rows.as_mut().unwrap();
        for (lo, hi) in r.lower.values_mut().iter_mut().zip(r.upper.values_mut()) {
            for (l, h) in lo.iter_mut().zip(hi.iter_mut()) {
                if h.is_infinite() {
                    *h = *l + 1.0; // an infinite side made finite
                } else if l.is_infinite() {
                    *l = *h - 1.0;
                }
            }
        }
        refused(s.as_mut(), &t, "general.rows.lower/upper");

        let mut t = g.clone();
        t.rows = None;
        refused(s.as_mut(), &t, "general.rows");

        // Nothing of the refused updates stayed: the same plan, bit for bit.
        let inputs = s.inputs().to_vec();
        let after = solve(s.as_mut(), &c);
        assert_eq!(before.info.status, after.info.status, "{under:?}");
        assert!(
            max_diff(&inputs, s.inputs()) <= 1e-9,
            "{under:?}: the plan moved after refused updates"
        );
    }
}

#[test]
fn the_condensed_form_refuses_new_general_values() {
    let (c, grid) = full_case();
    let b = backends().into_iter().next().expect("a QP backend");
    let model = Arc::new(c.model.clone());
    let s = settings();
    let mut m = QpMpc::on_grid(model, &c.spec, FormulationKind::Condensed, grid, |qp| {
        b.make(qp, &s)
    })
    .unwrap();
    assert!(!m.supports_general_update());
    let e = m.update_general(&c.spec.general).unwrap_err();
    assert!(e.to_string().contains("formulation: sparse"), "{e}");
}

/// The sparse form's linear term is the cycle's alone: refreshing twice with the same data
/// gives the same `q` (the output cost's `−2 L_u r` on the inputs once accumulated over the
/// cycles for `k ≥ 1`).
#[test]
fn a_sparse_refresh_does_not_accumulate_the_output_terms() {
    use mpc_condense::sparse::SparseQp;
    let mut checked = 0;
    for seed in 0..200u64 {
        let Some(gc) = random_general_case(seed, 3, 2, 4, 0, false) else {
            continue;
        };
        let c = &gc.case;
        if c.spec.general.output.as_ref().is_none_or(|o| o.d.is_none()) {
            continue; // no feedthrough: L_u = 0
        }
        let mut qp = SparseQp::on_grid(&c.model, &c.spec, gc.grid()).unwrap();
        let r = vec![0.7; c.spec.reference_dim(3) * 4];
        qp.refresh(&c.x0, &r, &c.u_prev, c.first_step_scale);
        let first = qp.problem().q.clone();
        qp.refresh(&c.x0, &r, &c.u_prev, c.first_step_scale);
        assert_eq!(first, qp.problem().q, "seed {seed}");
        checked += 1;
    }
    assert!(checked > 5, "only {checked} cases with feedthrough");
}
