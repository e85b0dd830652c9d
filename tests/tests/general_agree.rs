//! Every MPC solver against the independent stacked reference (`mpc_tests::stacked`: the QP
//! over `[x, u, ε]` built with dense matrices from the docs' cost and rows, solved by Clarabel
//! called directly) on random problems with the general terms of `mpc_traits::terms`
//! (`mpc_tests::general_cases`): the same plan (`u`, `x` and the slacks, to 1e-6) and the same
//! objective (to 1e-6 of `1 + |J|`) where the reference solves — or, along a flat valley of the
//! cost, a plan that meets the rows and costs what the reference does to 1e-10 of `1 + |J|` by
//! the reference's own evaluation —, "infeasible" where hard rows cannot be met.
//!
//! Solvers: each QP backend of `mpc_tests::backends()` through `QpMpc` with both formulations
//! (condensed, sparse), and `solver_riccati::RiccatiMpc` — one property per solver, so a
//! failure names it. They run at 1e-10 (the interior point to a 1e-10 gap; the active sets end
//! on an exact working set either way): at the 1e-8 of `tight_settings` an interior point's
//! plan can be ~1e-5 off on a degenerate case (`backends_agree.rs` derives the √ bound), which
//! is the test's tolerance, not a solver error. OSQP (feature `osqp`), a first-order method,
//! is held to `backends_agree`'s 1e-4 (cost) and 1e-3 (plan).
//!
//! The slacks are compared too, to 1e-6, but to 2e-4 for Clarabel: a soft row that holds with
//! `l1 = 0` costs `l2·ε²` for a slack `ε` above its optimum 0, so a gap of 1e-10·(1 + |J|)
//! leaves `ε` free to `√(1e-10·(1 + |J|)/l2)`, 2e-4 at `|J| = 200`, `l2 = 0.5` (seen: 1.3e-5),
//! with the plan and the cost exact. The reference sets its own slacks to the exact ones its
//! plan needs (`Stacked::slacks_for`) for that reason.
//!
//! The reference is validated before the general terms are trusted: on box-only problems
//! (the general terms empty), which every formulation takes today, it must agree with all of
//! them to the same tolerances, on the uniform grid and on grids whose first interval is a
//! tenth, half or twice `dt`; and its assembled QP must equal the cost evaluated term by term
//! (`Stacked::cost`) at random plans, with the generator's trajectory feasible.
//!
//! Case counts are small for CI (2 cores, debug build); `PROPTEST_CASES` overrides them.

use mpc_condense::{PredictionGrid, QpMpc};
use mpc_config::config::FormulationKind;
use mpc_tests::cases::{random_case, Case};
use mpc_tests::general_cases::{
    as_general_terms, infeasible_case, random_general_case, Infeasibility,
};
use mpc_tests::stacked::{Solution, Stacked, Status};
use mpc_tests::{backends, tight_settings, Rng};
use mpc_traits::mpc::{MpcInput, MpcSolver};
use mpc_traits::solver::QpSettings;
use proptest::prelude::*;
use solver_riccati::RiccatiMpc;
use std::sync::Arc;

/// The solver under test.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Under {
    /// A QP backend by name through `QpMpc` with a formulation.
    Qp(&'static str, FormulationKind),
    /// The structured Riccati solver.
    Riccati,
}

impl Under {
    fn is_osqp(self) -> bool {
        matches!(self, Under::Qp("osqp", _))
    }
}

/// Tolerances of the properties (module docs): plan (absolute), slacks (absolute), cost
/// (relative to `1 + |J|`).
fn tolerances(under: Under) -> (f64, f64, f64) {
    match under {
        Under::Qp("osqp", _) => (1e-3, 1e-3, 1e-4),
        // An interior point stops on its gap: along a flat valley of the cost (the saved
        // case: costs equal to 1e-11 relative) its plan may lie a few 1e-6 from the vertex.
        Under::Qp("clarabel", _) => (5e-6, 2e-4, 1e-6),
        _ => (1e-6, 1e-6, 1e-6),
    }
}

fn settings() -> QpSettings {
    QpSettings {
        eps_abs: 1e-10,
        eps_rel: 1e-10,
        ..tight_settings()
    }
}

/// `PROPTEST_CASES`, else `default`.
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Builds the solver for `c` on `grid`: `Ok(None)` when the backend is not compiled in.
fn build(
    under: Under,
    c: &Case,
    grid: PredictionGrid,
) -> Result<Option<Box<dyn MpcSolver>>, String> {
    let model = Arc::new(c.model.clone());
    let s = settings();
    match under {
        Under::Qp(name, kind) => {
            let Some(b) = backends().into_iter().find(|b| b.name == name) else {
                return Ok(None);
            };
            QpMpc::on_grid(model, &c.spec, kind, grid, |qp| b.make(qp, &s))
                .map(|m| Some(Box::new(m) as Box<dyn MpcSolver>))
                .map_err(|e| e.to_string())
        }
        Under::Riccati => RiccatiMpc::new(model, &c.spec, grid, &s, false)
            .map(|m| Some(Box::new(m) as Box<dyn MpcSolver>))
            .map_err(|e| e.to_string()),
    }
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// What the general terms of a case are, for failure messages.
fn describe(c: &Case) -> String {
    let g = &c.spec.general;
    let mut s = Vec::new();
    if let Some(o) = &g.output {
        s.push(format!(
            "output(ny {}, D {}, {:?}, terminal {}, per-stage C {})",
            o.ny(),
            o.d.is_some(),
            o.reference,
            o.terminal.is_some(),
            !o.c.is_shared()
        ));
    }
    if g.rate_weight.is_some() {
        s.push("rate weight".into());
    }
    if let Some(r) = &g.rows {
        s.push(format!(
            "rows(nc {}, H {}, soft {:?})",
            r.nc(),
            r.h.is_some(),
            r.soft.iter().map(|s| s.row).collect::<Vec<_>>()
        ));
    }
    if let Some(t) = &g.terminal_set {
        s.push(format!(
            "terminal set(nt {}, soft {:?})",
            t.g.nrows(),
            t.soft.iter().map(|s| s.row).collect::<Vec<_>>()
        ));
    }
    if s.is_empty() {
        "box only".into()
    } else {
        s.join(", ")
    }
}

/// Solves `c` with `under` and compares with the reference's solution.
fn agree(
    under: Under,
    c: &Case,
    grid: PredictionGrid,
    stacked: &Stacked,
    reference: &Solution,
) -> Result<(), TestCaseError> {
    let what = describe(c);
    let mut s = match build(under, c, grid) {
        Ok(Some(s)) => s,
        Ok(None) => return Ok(()),
        // The dense active set needs a positive definite Hessian: on the sparse form a state
        // that neither Q nor the outputs weigh leaves it singular, which setup refuses (the
        // documented precondition, docs/formulation.md).
        Err(e)
            if under == Under::Qp("activeset", FormulationKind::Sparse)
                && e.contains("not positive definite") =>
        {
            return Ok(())
        }
        Err(e) => {
            return Err(TestCaseError::fail(format!(
                "{under:?} build ({what}): {e}"
            )))
        }
    };
    let out = s
        .solve(&MpcInput {
            x0: &c.x0,
            reference: &c.reference,
            u_prev: &c.u_prev,
            first_step_scale: c.first_step_scale,
            input_reference: &[],
        })
        .map_err(|e| TestCaseError::fail(format!("{under:?} solve ({what}): {e}")))?;
    let status = out.info.status;
    match &reference.status {
        Status::Infeasible => {
            prop_assert!(
                status.is_infeasible() || (under.is_osqp() && !status.is_optimal()),
                "{under:?} ({what}): {status:?} where the reference is infeasible"
            );
            return Ok(());
        }
        Status::Failed(why) => return Err(TestCaseError::reject(format!("reference: {why}"))),
        Status::Solved => {}
    }
    prop_assert!(
        status.is_optimal() || (under.is_osqp() && status.is_early_stop()),
        "{under:?} ({what}): {status:?} where the reference solves (J = {})",
        reference.objective
    );
    let (u, x, e) = (s.inputs(), s.predicted_states(), s.slacks());
    prop_assert!(
        e.len() == reference.slacks.len(),
        "{under:?} ({what}): {} slacks, the reference has {}",
        e.len(),
        reference.slacks.len()
    );
    let (du, dx, de) = (
        max_diff(u, &reference.u),
        max_diff(x, &reference.x),
        max_diff(e, &reference.slacks),
    );
    let (tp, ts, tc) = tolerances(under);
    let dj = (out.cost - reference.objective).abs();
    let scale = 1.0 + reference.objective.abs();
    // Along a flat valley of the cost two plans far apart cost the same to rounding, and the
    // reference — an interior point too — may be the one off its vertex (seen: riccati's plan
    // 3e-5 from it and cheaper by 1.5e-12 relative, Clarabel's 1e-4 away and dearer by
    // 1.9e-12). A plan that meets the rows and costs, by the reference's own evaluation, what
    // the reference does to 1e-10 is as optimal as the reference can tell.
    let equally_optimal = (stacked.cost(u, x, e) - reference.objective).abs() <= 1e-10 * scale
        && stacked.violation(u, x, e) <= 1e-9
        && dj <= tc * scale;
    prop_assert!(
        (du <= tp && dx <= tp && de <= ts && dj <= tc * scale) || equally_optimal,
        "{under:?} ({what}): |Δu| {du:.2e}, |Δx| {dx:.2e}, |Δε| {de:.2e}; cost {} vs reference {} \
         (Δ {dj:.2e}); its plan costs {} by the reference's evaluation and violates the rows by {:.2e}; \
         its slacks {e:?}, the reference's {:?}",
        out.cost,
        reference.objective,
        stacked.cost(u, x, e),
        stacked.violation(u, x, e),
        reference.slacks
    );
    Ok(())
}

/// The reference of a case, or `None` (skip) when `P_N` cannot be computed for it.
fn reference_of(stacked: Result<Stacked, impl std::fmt::Debug>) -> Option<(Stacked, Solution)> {
    let stacked = stacked.ok()?;
    let sol = stacked.solve();
    Some((stacked, sol))
}

/// One random general case: every check of `under` on it.
fn general(
    under: Under,
    seed: u64,
    (nx, nu, n): (usize, usize, usize),
    terminal: u8,
    non_uniform: bool,
    box_terms: bool,
) -> Result<(), TestCaseError> {
    if box_terms {
        // Today's box terms written as general terms (`as_general_terms`).
        let first = if non_uniform { 0.5 } else { 1.0 };
        let (c, grid) = box_case(seed, (nx, nu, n), terminal, first);
        let Some(ce) = as_general_terms(&c, seed) else {
            return Ok(());
        };
        let Some((stacked, reference)) = stacked_of(&ce, grid) else {
            return Ok(());
        };
        prop_assume!(!matches!(reference.status, Status::Failed(_)));
        return agree(under, &ce, grid, &stacked, &reference);
    }
    let Some(gc) = random_general_case(seed, nx, nu, n, terminal, non_uniform) else {
        return Ok(()); // stage 0 cannot be resampled: no such grid for this model
    };
    let Some((stacked, reference)) = reference_of(gc.stacked()) else {
        return Ok(()); // `dare` refused the random system
    };
    prop_assert!(
        reference.status == Status::Solved,
        "reference on a feasible case ({}): {:?}",
        describe(&gc.case),
        reference.status
    );
    agree(under, &gc.case, gc.grid(), &stacked, &reference)
}

fn infeasible(
    under: Under,
    seed: u64,
    (nx, nu, n): (usize, usize, usize),
    non_uniform: bool,
    how: Infeasibility,
) -> Result<(), TestCaseError> {
    let Some(gc) = infeasible_case(seed, nx, nu, n, non_uniform, how) else {
        return Ok(());
    };
    let Some((stacked, reference)) = reference_of(gc.stacked()) else {
        return Ok(());
    };
    prop_assert!(
        reference.status == Status::Infeasible,
        "reference on an infeasible case ({how:?}): {:?}",
        reference.status
    );
    agree(under, &gc.case, gc.grid(), &stacked, &reference)
}

const ALL: [Under; 5] = [
    Under::Qp("activeset", FormulationKind::Condensed),
    Under::Qp("activeset", FormulationKind::Sparse),
    Under::Qp("clarabel", FormulationKind::Condensed),
    Under::Qp("clarabel", FormulationKind::Sparse),
    Under::Riccati,
];

#[cfg(feature = "osqp")]
const OSQP: [Under; 2] = [
    Under::Qp("osqp", FormulationKind::Condensed),
    Under::Qp("osqp", FormulationKind::Sparse),
];

/// Every compiled-in QP backend has its properties here.
#[test]
fn every_backend_is_covered() {
    for b in backends() {
        assert!(
            ["activeset", "clarabel", "osqp"].contains(&b.name),
            "backend {} has no property in general_agree.rs",
            b.name
        );
    }
}

fn sizes() -> impl Strategy<Value = (usize, usize, usize)> {
    (
        prop::sample::select(vec![2usize, 3, 4]),
        1usize..3,
        2usize..9,
    )
}

fn infeasibilities() -> impl Strategy<Value = Infeasibility> {
    prop::sample::select(vec![
        Infeasibility::UnreachableTerminalSet,
        Infeasibility::ContradictoryRows,
        Infeasibility::RowBeyondInputBound,
    ])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(48)))]

    /// The assembled QP is the cost term by term at random plans, the generator's trajectory
    /// meets every hard row, and the reference's solution meets them all.
    #[test]
    fn the_stacked_qp_is_the_cost_as_written(
        seed in any::<u64>(),
        size in sizes(),
        terminal in 0u8..3,
        non_uniform in prop::bool::weighted(0.3),
    ) {
        let (nx, nu, n) = size;
        let Some(gc) = random_general_case(seed, nx, nu, n, terminal, non_uniform) else {
            return Ok(());
        };
        let Ok(stacked) = gc.stacked() else { return Ok(()) };
        let ns = gc.case.spec.n_soft() * n + gc.case.spec.n_soft_terminal();
        let mut g = Rng::new(seed);
        let u: Vec<f64> = gc.u_feasible.iter().map(|v| v + 0.3 * g.uniform()).collect();
        let x: Vec<f64> = gc.x_feasible.iter().map(|v| v + 0.3 * g.uniform()).collect();
        let e: Vec<f64> = (0..ns).map(|_| g.range(0.0, 1.0)).collect();
        let (a, b) = (stacked.cost(&u, &x, &e), stacked.qp_objective(&u, &x, &e));
        prop_assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()), "cost {a} vs QP {b}");
        let big = vec![1e3; ns];
        let v = stacked.violation(&gc.u_feasible, &gc.x_feasible, &big);
        prop_assert!(v <= 1e-9, "the generator's trajectory violates a hard row by {v:.2e}");
        let sol = stacked.solve();
        prop_assert!(sol.status == Status::Solved, "{:?} ({})", sol.status, describe(&gc.case));
        let v = stacked.violation(&sol.u, &sol.x, &sol.slacks);
        prop_assert!(v <= 1e-8, "the reference's plan violates a row by {v:.2e}");
        prop_assert!(sol.objective.is_finite());
    }

    /// Box-only problems (no general terms), which every formulation takes today: the
    /// reference agrees with all of them, on the uniform grid and on non-uniform ones.
    #[test]
    fn the_stacked_reference_agrees_on_box_only_problems(
        seed in any::<u64>(),
        size in sizes(),
        terminal in 0u8..3,
        first in prop::sample::select(vec![1.0, 1.0, 0.1, 0.5, 2.0]),
    ) {
        let (c, grid) = box_case(seed, size, terminal, first);
        let Some((stacked, reference)) = stacked_of(&c, grid) else {
            return Ok(());
        };
        prop_assume!(!matches!(reference.status, Status::Failed(_)));
        for under in ALL {
            agree(under, &c, grid, &stacked, &reference)?;
        }
        #[cfg(feature = "osqp")]
        for under in OSQP {
            agree(under, &c, grid, &stacked, &reference)?;
        }
    }
}

/// A box-only case on the uniform grid (`first = 1`) or on a grid of first interval `first`.
fn box_case(
    seed: u64,
    (nx, nu, n): (usize, usize, usize),
    terminal: u8,
    first: f64,
) -> (Case, PredictionGrid) {
    let mut c = random_case(seed, nx, nu, n, terminal);
    if first == 1.0 {
        (c, PredictionGrid::uniform())
    } else {
        c.first_step_scale = first;
        (c, PredictionGrid::with_first_interval(first).unwrap())
    }
}

fn stacked_of(c: &Case, grid: PredictionGrid) -> Option<(Stacked, Solution)> {
    reference_of(Stacked::lti(
        &c.model,
        &c.spec,
        grid,
        &c.x0,
        &c.u_prev,
        &c.reference,
        c.first_step_scale,
    ))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(48)))]

    /// The reference's general-term path against today's formulations: a box-only problem
    /// written with general terms that state the same problem (`as_general_terms`: outputs
    /// with a full `W` and feedthrough, terminal output, rate weight, rows, terminal set,
    /// soft rows) has the reference solution of the box-only one, and every solver's on it.
    #[test]
    fn the_stacked_reference_takes_box_terms_written_as_general_terms(
        seed in any::<u64>(),
        size in sizes(),
        terminal in 0u8..3,
        first in prop::sample::select(vec![1.0, 1.0, 0.1, 0.5, 2.0]),
    ) {
        let (c, grid) = box_case(seed, size, terminal, first);
        let Some(ce) = as_general_terms(&c, seed) else { return Ok(()) };
        let (Some((_, plain)), Some((stacked, reference))) = (stacked_of(&c, grid), stacked_of(&ce, grid)) else {
            return Ok(());
        };
        prop_assume!(!matches!(reference.status, Status::Failed(_)) && !matches!(plain.status, Status::Failed(_)));
        prop_assert_eq!(&plain.status, &reference.status, "{}", describe(&ce));
        if reference.status == Status::Solved {
            let (du, dx, de) = (max_diff(&plain.u, &reference.u), max_diff(&plain.x, &reference.x), max_diff(&plain.slacks, &reference.slacks));
            let dj = (plain.objective - reference.objective).abs();
            prop_assert!(du <= 1e-6 && dx <= 1e-6 && de <= 1e-6 && dj <= 1e-6 * (1.0 + plain.objective.abs()),
                "{}: |Δu| {du:.2e} |Δx| {dx:.2e} |Δε| {de:.2e}, J {} vs {}", describe(&ce), plain.objective, reference.objective);
        }
        for under in ALL {
            agree(under, &c, grid, &stacked, &reference)?;
        }
    }
}

/// One property per solver on general problems and one on infeasible hard rows.
macro_rules! solver_properties {
    ($($general:ident, $infeasible:ident: $under:expr;)*) => {
        proptest! {
            #![proptest_config(ProptestConfig::with_cases(cases(32)))]
            $(
                #[test]
                fn $general(
                    seed in any::<u64>(),
                    size in sizes(),
                    terminal in 0u8..3,
                    non_uniform in prop::bool::weighted(0.25),
                    box_terms in prop::bool::weighted(0.25),
                ) {
                    general($under, seed, size, terminal, non_uniform, box_terms)?;
                }

                #[test]
                fn $infeasible(
                    seed in any::<u64>(),
                    size in sizes(),
                    non_uniform in prop::bool::weighted(0.25),
                    how in infeasibilities(),
                ) {
                    infeasible($under, seed, size, non_uniform, how)?;
                }
            )*
        }
    };
}

solver_properties! {
    activeset_condensed_agrees_on_general_problems,
    activeset_condensed_reports_infeasible_hard_rows: ALL[0];
    activeset_sparse_agrees_on_general_problems,
    activeset_sparse_reports_infeasible_hard_rows: ALL[1];
    clarabel_condensed_agrees_on_general_problems,
    clarabel_condensed_reports_infeasible_hard_rows: ALL[2];
    clarabel_sparse_agrees_on_general_problems,
    clarabel_sparse_reports_infeasible_hard_rows: ALL[3];
    riccati_agrees_on_general_problems,
    riccati_reports_infeasible_hard_rows: ALL[4];
}

#[cfg(feature = "osqp")]
solver_properties! {
    osqp_condensed_agrees_on_general_problems,
    osqp_condensed_reports_infeasible_hard_rows: OSQP[0];
    osqp_sparse_agrees_on_general_problems,
    osqp_sparse_reports_infeasible_hard_rows: OSQP[1];
}

/// Not a property: a tally of how each solver fares on `GENERAL_SURVEY_CASES` (default 300)
/// general and infeasible cases, every failure's first message line per kind, for whoever
/// fixes them (`cargo test -p mpc-tests --test general_agree -- --ignored --nocapture`).
#[test]
#[ignore]
fn survey() {
    let count: u64 = std::env::var("GENERAL_SURVEY_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    #[cfg(not(feature = "osqp"))]
    let all: Vec<Under> = ALL.to_vec();
    #[cfg(feature = "osqp")]
    let all: Vec<Under> = ALL.iter().chain(&OSQP).copied().collect();
    for under in all {
        let mut tally: std::collections::BTreeMap<String, (usize, String)> = Default::default();
        for i in 0..count {
            let mut g = Rng::new(i + 1);
            let seed = (g.range(0.0, 1.0) * 1e18) as u64;
            let size = (
                2 + (i % 3) as usize,
                1 + (i % 2) as usize,
                2 + (i % 7) as usize,
            );
            let kinds = [
                Infeasibility::UnreachableTerminalSet,
                Infeasibility::ContradictoryRows,
                Infeasibility::RowBeyondInputBound,
            ];
            let runs = [
                (
                    "general",
                    general(under, seed, size, (i % 3) as u8, i % 4 == 1, false),
                ),
                (
                    "box terms as general",
                    general(under, seed, size, (i % 3) as u8, i % 4 == 1, true),
                ),
                (
                    "infeasible",
                    infeasible(under, seed, size, i % 4 == 1, kinds[(i % 3) as usize]),
                ),
            ];
            for (what, r) in runs {
                let key = match &r {
                    Ok(()) => "ok".to_string(),
                    Err(TestCaseError::Reject(_)) => "skipped (reference not solved)".to_string(),
                    Err(TestCaseError::Fail(m)) => {
                        let m = m.to_string();
                        let kind = if m.contains(" build ") {
                            "build refused"
                        } else if m.contains("where the reference solves") {
                            "not solved where the reference solves"
                        } else if m.contains("where the reference is infeasible") {
                            "not infeasible where the reference is"
                        } else if m.contains("|Δu|") {
                            "plan or cost differ"
                        } else {
                            "other"
                        };
                        let e = tally
                            .entry(format!("{what}: {kind}"))
                            .or_insert((0, String::new()));
                        if e.1.is_empty() {
                            e.1 = format!("seed {seed}, size {size:?}: {m}");
                        }
                        e.0 += 1;
                        continue;
                    }
                };
                tally
                    .entry(format!("{what}: {key}"))
                    .or_insert((0, String::new()))
                    .0 += 1;
            }
        }
        println!("== {under:?}");
        for (k, (n, example)) in tally {
            println!("  {n:4}  {k}");
            if !example.is_empty() {
                println!(
                    "        e.g. {}",
                    example.chars().take(700).collect::<String>()
                );
            }
        }
    }
}

/// Kept from the survey: nearly dependent rows of an unreachable terminal set drove riccati's
/// multipliers to ~1e17, after which it cycled between zero-length steps until its iteration
/// cap (`MaxIterations`) where the reference is infeasible.
#[test]
fn riccati_reports_the_unreachable_terminal_set_the_survey_found() {
    infeasible(
        Under::Riccati,
        91036795626965200,
        (2, 2, 3),
        false,
        Infeasibility::UnreachableTerminalSet,
    )
    .unwrap();
}
