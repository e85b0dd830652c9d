//! The structured Riccati solver (`solver-riccati`) against the condensed active set on random
//! MPC problems: the same cost and first input every cycle of a short closed loop (so the hot
//! start is exercised too), and "infeasible" where the condensed solver says so.
//!
//! A second property runs both on a stage-varying affine model (a new one every cycle, through
//! `update_model`) on a prediction grid whose first interval is a tenth, half or twice `dt`.
//!
//! Clarabel (interior point) checks the first cycle of every case as a third, independent
//! solver (cost to 1e-6; `u₀` to 1e-3: a cost error δ ≈ 1e-8·(1 + |J|) bounds the input
//! error by √(δ / 0.1) ≈ 3e-4, as `backends_agree.rs` derives, and a degenerate case reached
//! 2.9e-4).
//!
//! On the uniform grid the active sets agree too, read from the solutions: every input, rate
//! and hard state row that one solver holds at its bound (within 1e-7) is not clearly slack
//! (more than 1e-4 from it) in the other's. A degenerate variant makes the first rate row a
//! duplicate of the input bound (`Δ = u_max`, `u₋₁ = 0`), so both are active together.
//!
//! Tolerances: both are active-set methods that end on an exact working set, so they agree
//! to rounding; the cost is compared to 1e-7 relative and `u₀` to 1e-6 absolute.

use mpc_condense::PredictionGrid;
use mpc_condense::QpMpc;
use mpc_config::config::FormulationKind;
use mpc_tests::cases::{random_case, Case};
use mpc_tests::Rng;
use mpc_tests::{backends, tight_settings};
use mpc_traits::model::LtvModel;
use mpc_traits::mpc::{MpcInput, MpcSolver};
use mpc_traits::solver::SolverStatus;
use proptest::prelude::*;
use solver_riccati::RiccatiMpc;
use std::sync::Arc;

/// The condensed QP of `c` with the backend `name`.
fn condensed(c: &Case, name: &str, grid: PredictionGrid, time_varying: bool) -> Option<QpMpc> {
    let settings = tight_settings();
    let backend = backends().into_iter().find(|b| b.name == name)?;
    let make = |qp: &_| backend.make(qp, &settings);
    let model = Arc::new(c.model.clone());
    let kind = FormulationKind::Condensed;
    if time_varying {
        QpMpc::time_varying(model, &c.spec, kind, grid, make).ok()
    } else {
        QpMpc::on_grid(model, &c.spec, kind, grid, make).ok()
    }
}

/// The case's model with every stage perturbed (±10 % on `A`, `B`) and an affine term.
fn perturbed(c: &Case, g: &mut Rng, out: &mut LtvModel) {
    for k in 0..c.spec.horizon {
        let st = out.stage_mut(k);
        st.a.copy_from(c.model.a());
        st.b.copy_from(c.model.b());
        st.a.iter_mut()
            .for_each(|v| *v *= 1.0 + 0.1 * g.range(-1.0, 1.0));
        st.b.iter_mut()
            .for_each(|v| *v *= 1.0 + 0.1 * g.range(-1.0, 1.0));
        st.c.iter_mut().for_each(|v| *v = 0.05 * g.range(-1.0, 1.0));
    }
}

/// Where a row's value is: at a bound, clearly inside, or too close to call.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Activity {
    At(i8),
    Slack,
    Near,
}

fn classify(v: f64, lo: f64, hi: f64) -> Activity {
    let d = (v - lo).abs().min((hi - v).abs());
    if (v - hi).abs() <= 1e-7 {
        Activity::At(1)
    } else if (v - lo).abs() <= 1e-7 {
        Activity::At(-1)
    } else if d > 1e-4 {
        Activity::Slack
    } else {
        Activity::Near
    }
}

/// The input, rate and hard state rows of a solution (uniform grid), in a fixed order.
fn activity(c: &Case, s: &dyn MpcSolver, u_prev: &[f64]) -> Vec<Activity> {
    let sp = &c.spec;
    let (nu, nx) = (sp.input_lower.len(), sp.state_lower.len());
    let (u, x) = (s.inputs(), s.predicted_states());
    let mut out = Vec::new();
    for k in 0..sp.horizon {
        for j in 0..nu {
            out.push(classify(
                u[k * nu + j],
                sp.input_lower[j],
                sp.input_upper[j],
            ));
            let prev = if k == 0 {
                u_prev[j]
            } else {
                u[(k - 1) * nu + j]
            };
            let (lo, hi) = sp.rate_interval(j, k, c.first_step_scale);
            out.push(classify(u[k * nu + j] - prev, lo, hi));
        }
        for i in (0..nx).filter(|i| !sp.soft_indices.contains(i)) {
            out.push(classify(
                x[k * nx + i],
                sp.state_lower[i],
                sp.state_upper[i],
            ));
        }
    }
    out
}

/// Runs `cycles` cycles on both, applying the reference solver's `u₀` to the model. With
/// `varying = Some(seed)` both get a new stage-varying model before every solve.
fn agree(
    c: &Case,
    cycles: usize,
    grid: PredictionGrid,
    varying: Option<u64>,
) -> Result<(), TestCaseError> {
    let Some(mut reference) = condensed(c, "activeset", grid, varying.is_some()) else {
        return Ok(()); // DARE refused a random system: nothing to compare.
    };
    // The dense active set can stall on a degenerate stage-varying case (seen: iteration cap)
    // or fail to certify an ill-conditioned one (seen: numerical error where Clarabel found
    // it infeasible); then Clarabel, to its own tolerance, is the reference for that cycle.
    let mut second = condensed(c, "clarabel", grid, varying.is_some());
    let mut structured = RiccatiMpc::new(
        Arc::new(c.model.clone()),
        &c.spec,
        grid,
        &tight_settings(),
        varying.is_some(),
    )
    .map_err(|e| TestCaseError::fail(format!("riccati setup: {e}")))?;
    let (nx, nu) = (c.model.a().nrows(), c.model.b().ncols());
    let mut ltv = LtvModel::zeros(nx, nu, c.spec.horizon).unwrap();
    let mut g = Rng::new(varying.unwrap_or(0));
    let (mut x, mut u_prev) = (c.x0.clone(), c.u_prev.clone());
    for cycle in 0..cycles {
        if varying.is_some() {
            perturbed(c, &mut g, &mut ltv);
            reference.update_model(&ltv).unwrap();
            structured.update_model(&ltv).unwrap();
            if let Some(s) = second.as_mut() {
                s.update_model(&ltv).unwrap();
            }
        }
        let input = MpcInput {
            x0: &x,
            reference: &c.reference,
            u_prev: &u_prev,
            first_step_scale: c.first_step_scale,
            input_reference: &[],
        };
        let b = structured.solve(&input).unwrap();
        // Clarabel, an interior point sharing no code with either, on every first cycle.
        if cycle == 0 && b.info.status.is_optimal() {
            if let Some(s) = second.as_mut() {
                let cl = s.solve(&input).unwrap();
                if cl.info.status.is_optimal() {
                    prop_assert!(
                        (cl.cost - b.cost).abs() <= 1e-6 * (1.0 + cl.cost.abs()),
                        "clarabel cost {} vs riccati {}",
                        cl.cost,
                        b.cost
                    );
                    for j in 0..nu {
                        let (uc, ub) = (s.inputs()[j], structured.inputs()[j]);
                        prop_assert!((uc - ub).abs() <= 1e-3, "clarabel u0[{j}] {uc} vs {ub}");
                    }
                }
            }
        }
        let mut a = reference.solve(&input).unwrap();
        let mut by: &dyn MpcSolver = &reference;
        let mut tol_u = 1e-6;
        if !a.info.status.is_optimal() && a.info.status != SolverStatus::PrimalInfeasible {
            if let Some(s) = second.as_mut() {
                a = s.solve(&input).unwrap();
                by = s;
                tol_u = 1e-3; // the interior point's accuracy (see the module docs)
            }
        }
        if a.info.status == SolverStatus::PrimalInfeasible {
            prop_assert!(
                !b.info.status.is_optimal(),
                "cycle {cycle}: condensed infeasible, riccati {:?}",
                b.info.status
            );
            return Ok(());
        }
        prop_assert!(a.info.status.is_optimal(), "condensed {:?}", a.info.status);
        prop_assert!(
            b.info.status.is_optimal(),
            "cycle {cycle}: riccati {:?} (condensed cost {})",
            b.info.status,
            a.cost
        );
        let tol = if tol_u > 1e-6 { 1e-6 } else { 1e-7 } * (1.0 + a.cost.abs());
        prop_assert!(
            (a.cost - b.cost).abs() <= tol,
            "cycle {cycle}: cost {} vs {}",
            a.cost,
            b.cost
        );
        for j in 0..nu {
            let (ua, ub) = (by.inputs()[j], structured.inputs()[j]);
            prop_assert!(
                (ua - ub).abs() <= tol_u,
                "cycle {cycle}: u0[{j}] {ua} vs {ub}"
            );
        }
        if varying.is_none() && tol_u == 1e-6 {
            let (pa, pb) = (activity(c, by, &u_prev), activity(c, &structured, &u_prev));
            for (r, (ra, rb)) in pa.iter().zip(&pb).enumerate() {
                let clash = matches!((ra, rb), (Activity::At(_), Activity::Slack))
                    || matches!((ra, rb), (Activity::Slack, Activity::At(_)));
                prop_assert!(!clash, "cycle {cycle}: row {r} is {ra:?} / {rb:?}");
            }
        }
        let u0 = by.inputs()[..nu].to_vec();
        let ax = c.model.a() * nalgebra::DVector::from_column_slice(&x)
            + c.model.b() * nalgebra::DVector::from_column_slice(&u0);
        x = ax.iter().copied().collect();
        u_prev = u0;
    }
    Ok(())
}

/// The degenerate variant (module docs): the first rate row duplicates the input bound
/// (`Δ = u_max`, `u₋₁ = 0`, a full first step), so both are active together.
fn make_degenerate(c: &mut Case) {
    c.spec.delta_lower = c.spec.input_lower.clone();
    c.spec.delta_upper = c.spec.input_upper.clone();
    c.u_prev.iter_mut().for_each(|u| *u = 0.0);
    c.first_step_scale = 1.0;
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn riccati_agrees_with_the_condensed_active_set(
        seed in any::<u64>(),
        nx in prop::sample::select(vec![2usize, 3, 4]),
        nu in 1usize..3,
        n in 2usize..14,
        terminal in 0u8..3,
        degenerate in any::<bool>(),
    ) {
        let mut c = random_case(seed, nx, nu, n, terminal);
        if degenerate {
            make_degenerate(&mut c);
        }
        agree(&c, 8, PredictionGrid::uniform(), None)?;
    }

    #[test]
    fn riccati_agrees_on_stage_varying_models_and_a_non_uniform_grid(
        seed in any::<u64>(),
        nx in prop::sample::select(vec![2usize, 3, 4]),
        nu in 1usize..3,
        n in 2usize..12,
        terminal in 0u8..2,
        first in prop::sample::select(vec![0.1, 0.5, 1.0, 2.0]),
    ) {
        let mut c = random_case(seed, nx, nu, n, terminal);
        c.first_step_scale = first;
        let grid = PredictionGrid::with_first_interval(first).unwrap();
        agree(&c, 6, grid, Some(seed))?;
    }
}

/// Two ill-conditioned cases CI's random seeds found, kept by their inputs (proptest's
/// regression file keys on its own RNG state). In both the multipliers grow to ~1e17
/// through nearly dependent state rows of an unstable system: one solver used to report
/// `Solved` with an iterate 0.8 (riccati) or 5e-3 (condensed) over a hard bound, where
/// Clarabel finds the problem infeasible. Neither may claim an optimum now.
#[test]
fn ill_conditioned_infeasible_cases_are_not_reported_solved() {
    let mut c = random_case(6_893_497_877_283_546_889, 3, 1, 9, 0);
    make_degenerate(&mut c);
    agree(&c, 8, PredictionGrid::uniform(), None).unwrap();
    let c = random_case(9_437_037_284_235_374_343, 2, 2, 6, 2);
    agree(&c, 8, PredictionGrid::uniform(), None).unwrap();
}
