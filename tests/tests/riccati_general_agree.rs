//! The structured Riccati solver against the condensed active set on the whole linear class
//! (`mpc_traits::terms`): the random problems of `riccati_agree` with an output cost (a
//! state- or output-space reference, with or without feedthrough, a terminal output), a full
//! rate weight, general rows (hard and soft, per stage) and a terminal set added, on grids
//! whose first interval is a tenth, half, once or twice `dt`; a four-cycle closed loop (hot
//! start). The same cost (1e-7 relative) and plan (`u` to 1e-6) every cycle, and "not optimal"
//! where the condensed solver finds the problem infeasible. Where the dense active set cannot
//! certify a cycle, Clarabel on the sparse form is the reference for it (to its accuracy:
//! cost 1e-6, `u` 1e-3, as `riccati_agree` derives). LTI models only: the condensed form
//! refuses a time-varying model with general terms (`solver-riccati/tests/general_terms.rs`
//! covers stage-varying models against a stacked QP).

use mpc_condense::PredictionGrid;
use mpc_condense::QpMpc;
use mpc_config::config::FormulationKind;
use mpc_tests::cases::{random_case, Case};
use mpc_tests::{backends, tight_settings, Rng};
use mpc_traits::mpc::{MpcInput, MpcSolver};
use mpc_traits::solver::SolverStatus;
use mpc_traits::terms::{
    GeneralRows, GeneralTerms, OutputCost, PerStage, ReferenceSpace, SoftRow, TerminalOutput,
    TerminalSet,
};
use nalgebra::DMatrix;
use proptest::prelude::*;
use solver_riccati::RiccatiMpc;
use std::sync::Arc;

fn mat(g: &mut Rng, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| g.range(-1.0, 1.0))
}

fn psd(g: &mut Rng, n: usize) -> DMatrix<f64> {
    let l = mat(g, n, n);
    let m = &l * l.transpose();
    (&m + m.transpose()) * 0.5
}

/// Adds random general terms to `c` (which of them: the bits of `pick`) and a reference of the
/// right dimension.
fn add_general(c: &mut Case, seed: u64, pick: u8) {
    let mut g = Rng::new(seed ^ 0x5DEE_CE66);
    let (nx, nu, n) = (c.x0.len(), c.u_prev.len(), c.spec.horizon);
    let ny = 1 + (g.uniform() * 2.99) as usize;
    let per = |g: &mut Rng, r, cc| PerStage::each((0..n).map(|_| mat(g, r, cc)).collect());
    let mut general = GeneralTerms::default();
    if pick & 1 != 0 {
        let outputs = pick & 2 != 0;
        let dim = 1 + (g.uniform() * (ny as f64 - 0.01)) as usize;
        general.output = Some(OutputCost {
            offset: None,
            c: per(&mut g, ny, nx),
            d: (pick & 4 != 0).then(|| per(&mut g, ny, nu)),
            w: PerStage::same(psd(&mut g, ny)),
            reference: if outputs {
                ReferenceSpace::Outputs { dim }
            } else {
                ReferenceSpace::States
            },
            terminal: (pick & 8 != 0).then(|| TerminalOutput {
                c: mat(&mut g, ny, nx),
                w: psd(&mut g, ny),
            }),
        });
    }
    if pick & 16 != 0 {
        general.rate_weight = Some(psd(&mut g, nu) * 0.3);
    }
    if pick & 32 != 0 {
        let nc = 2;
        general.rows = Some(GeneralRows {
            g: per(&mut g, nc, nx),
            h: (pick & 4 == 0).then(|| per(&mut g, nc, nu)),
            lower: PerStage::each(
                (0..n)
                    .map(|_| (0..nc).map(|_| -g.range(0.3, 1.5)).collect())
                    .collect(),
            ),
            upper: PerStage::each(
                (0..n)
                    .map(|_| (0..nc).map(|_| g.range(0.3, 1.5)).collect())
                    .collect(),
            ),
            soft: vec![SoftRow {
                row: 1,
                l1: g.range(0.0, 5.0),
                l2: g.range(0.5, 5.0),
            }],
        });
    }
    if pick & 64 != 0 {
        general.terminal_set = Some(TerminalSet {
            g: mat(&mut g, 2, nx),
            lower: vec![-g.range(0.2, 1.0), f64::NEG_INFINITY],
            upper: vec![g.range(0.2, 1.0), g.range(0.2, 1.0)],
            soft: if pick & 128 != 0 {
                vec![SoftRow {
                    row: 0,
                    l1: 1.0,
                    l2: 2.0,
                }]
            } else {
                vec![]
            },
        });
    }
    c.spec.general = general;
    c.spec.validate(nx, nu).unwrap();
    let nr = c.spec.reference_dim(nx);
    c.reference = (0..n * nr).map(|_| g.range(-1.0, 1.0)).collect();
}

fn condensed(c: &Case, name: &str, kind: FormulationKind, grid: PredictionGrid) -> Option<QpMpc> {
    let settings = tight_settings();
    let backend = backends().into_iter().find(|b| b.name == name)?;
    QpMpc::on_grid(Arc::new(c.model.clone()), &c.spec, kind, grid, |qp| {
        backend.make(qp, &settings)
    })
    .ok()
}

fn agree(c: &Case, cycles: usize, grid: PredictionGrid) -> Result<(), TestCaseError> {
    let Some(mut reference) = condensed(c, "activeset", FormulationKind::Condensed, grid) else {
        return Ok(()); // DARE refused a random system
    };
    let mut second = condensed(c, "clarabel", FormulationKind::Sparse, grid);
    let mut structured = RiccatiMpc::new(
        Arc::new(c.model.clone()),
        &c.spec,
        grid,
        &tight_settings(),
        false,
    )
    .map_err(|e| TestCaseError::fail(format!("riccati setup: {e}")))?;
    let nu = c.u_prev.len();
    let (mut x, mut u_prev) = (c.x0.clone(), c.u_prev.clone());
    for cycle in 0..cycles {
        let input = MpcInput {
            x0: &x,
            reference: &c.reference,
            u_prev: &u_prev,
            first_step_scale: c.first_step_scale,
            input_reference: &[],
        };
        let b = structured.solve(&input).unwrap();
        let mut a = reference.solve(&input).unwrap();
        let mut by: &dyn MpcSolver = &reference;
        let mut tol_u = 1e-6;
        if !a.info.status.is_optimal() && a.info.status != SolverStatus::PrimalInfeasible {
            let Some(s) = second.as_mut() else {
                return Ok(());
            };
            a = s.solve(&input).unwrap();
            by = s;
            tol_u = 1e-3;
        }
        if a.info.status == SolverStatus::PrimalInfeasible {
            prop_assert!(
                !b.info.status.is_optimal(),
                "cycle {cycle}: condensed infeasible, riccati {:?}",
                b.info.status
            );
            return Ok(());
        }
        if !a.info.status.is_optimal() {
            return Ok(()); // neither reference certifies this cycle
        }
        prop_assert!(
            b.info.status.is_optimal(),
            "cycle {cycle}: riccati {:?} (condensed cost {})",
            b.info.status,
            a.cost
        );
        let tol = if tol_u > 1e-6 { 1e-6 } else { 1e-7 } * (1.0 + a.cost.abs());
        prop_assert!(
            (a.cost - b.cost).abs() <= tol,
            "cycle {cycle}: cost {} vs riccati {}",
            a.cost,
            b.cost
        );
        for (i, (ua, ub)) in by.inputs().iter().zip(structured.inputs()).enumerate() {
            prop_assert!(
                (ua - ub).abs() <= tol_u,
                "cycle {cycle}: u[{i}] {ua} vs riccati {ub}"
            );
        }
        for (i, (sa, sb)) in by.slacks().iter().zip(structured.slacks()).enumerate() {
            prop_assert!(
                (sa - sb).abs() <= tol_u.max(1e-6),
                "cycle {cycle}: slack[{i}] {sa} vs riccati {sb}"
            );
        }
        let u0 = by.inputs()[..nu].to_vec();
        let next = c.model.a() * nalgebra::DVector::from_column_slice(&x)
            + c.model.b() * nalgebra::DVector::from_column_slice(&u0);
        x = next.iter().copied().collect();
        u_prev = u0;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(384))]

    #[test]
    fn riccati_agrees_with_the_condensed_active_set_on_general_terms(
        seed in any::<u64>(),
        nx in prop::sample::select(vec![2usize, 3, 4]),
        nu in 1usize..3,
        n in 2usize..12,
        terminal in 0u8..3,
        pick in any::<u8>(),
        first in prop::sample::select(vec![0.1, 0.5, 1.0, 2.0]),
    ) {
        let mut c = random_case(seed, nx, nu, n, terminal);
        c.first_step_scale = first;
        add_general(&mut c, seed, pick);
        agree(&c, 4, PredictionGrid::with_first_interval(first).unwrap())?;
    }
}
