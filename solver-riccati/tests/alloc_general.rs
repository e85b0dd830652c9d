//! `solve` and `update_model` allocate nothing with every general term present (output cost
//! with feedthrough and a terminal output, full rate weight, soft and hard general rows, a
//! soft terminal set), on a time-varying solver in closed loop with a new model every cycle.
//! `allocation_counter` is this test binary's global allocator (it counts inside `measure`).

use allocation_counter::measure;
use mpc_condense::grid::PredictionGrid;
use mpc_traits::model::{LtiModel, LtvModel};
use mpc_traits::mpc::{MpcInput, MpcSolver, MpcSpec, SlackPenalty, TerminalCost, Weights};
use mpc_traits::solver::QpSettings;
use mpc_traits::terms::{
    GeneralRows, GeneralTerms, OutputCost, PerStage, ReferenceSpace, SoftRow, TerminalOutput,
    TerminalSet,
};
use nalgebra::{dmatrix, DMatrix, DVector};
use solver_riccati::RiccatiMpc;
use std::sync::Arc;

const N: usize = 15;

fn spec() -> MpcSpec {
    let c = dmatrix![1.0, 0.0, -1.0, 0.0; 0.0, 1.0, 0.0, 0.5];
    MpcSpec {
        horizon: N,
        weights: Weights {
            q: vec![0.1; 4],
            r: vec![0.1; 2],
            s: vec![0.05; 2],
        },
        terminal: TerminalCost::ScaledQ(2.0),
        state_lower: vec![-3.0; 4],
        state_upper: vec![3.0; 4],
        soft_indices: vec![1],
        slack: SlackPenalty {
            rho1: 10.0,
            rho2: 1.0,
        },
        input_lower: vec![-1.0; 2],
        input_upper: vec![1.0; 2],
        delta_lower: vec![-0.3; 2],
        delta_upper: vec![0.3; 2],
        general: GeneralTerms {
            output: Some(OutputCost {
                offset: None,
                c: PerStage::same(c.clone()),
                d: Some(PerStage::same(dmatrix![0.1, 0.0; 0.0, 0.1])),
                w: PerStage::same(dmatrix![4.0, 1.0; 1.0, 2.0]),
                reference: ReferenceSpace::Outputs { dim: 1 },
                terminal: Some(TerminalOutput {
                    c,
                    w: DMatrix::identity(2, 2) * 3.0,
                }),
            }),
            rate_weight: Some(dmatrix![0.2, 0.1; 0.1, 0.2]),
            rows: Some(GeneralRows {
                g: PerStage::same(dmatrix![1.0, -1.0, 0.0, 0.0; 0.0, 0.0, 1.0, 1.0]),
                h: Some(PerStage::same(dmatrix![0.0, 0.5; 0.2, 0.0])),
                lower: PerStage::same(vec![-0.2, -1.0]),
                upper: PerStage::same(vec![0.2, 1.0]),
                soft: vec![SoftRow {
                    row: 0,
                    l1: 1.0,
                    l2: 5.0,
                }],
            }),
            terminal_set: Some(TerminalSet {
                g: dmatrix![1.0, 0.0, 0.0, 0.0; 0.0, 0.0, 1.0, 0.0],
                lower: vec![0.3, -0.1],
                upper: vec![0.5, 0.1],
                soft: vec![SoftRow {
                    row: 1,
                    l1: 2.0,
                    l2: 2.0,
                }],
            }),
        },
    }
}

fn stage(t: f64) -> LtiModel {
    let dt = 0.1;
    let a = DMatrix::from_row_slice(
        4,
        4,
        &[
            1.0,
            dt,
            0.0,
            0.0, //
            -0.1 * dt * (1.0 + 0.1 * t.sin()),
            1.0,
            0.05 * dt,
            0.0, //
            0.0,
            0.0,
            1.0,
            dt, //
            0.05 * dt,
            0.0,
            -0.1 * dt,
            1.0,
        ],
    );
    let b = dmatrix![0.0, 0.0; dt, 0.0; 0.0, 0.0; 0.0, dt];
    LtiModel::new(a, b, DVector::from_element(4, 0.001 * t.cos())).unwrap()
}

#[test]
fn solve_and_update_model_allocate_nothing_with_general_terms() {
    // The counter counts (it is the global allocator here).
    assert_eq!(
        measure(|| drop(std::hint::black_box(vec![1u8; 8]))).count_total,
        1
    );
    let settings = QpSettings {
        eps_abs: 1e-9,
        ..QpSettings::default()
    };
    let mut s = RiccatiMpc::new(
        Arc::new(stage(0.0)),
        &spec(),
        PredictionGrid::with_first_interval(0.5).unwrap(),
        &settings,
        true,
    )
    .unwrap();
    let mut ltv = LtvModel::new((0..N).map(|k| stage(k as f64)).collect()).unwrap();
    let (mut x, mut u) = (vec![0.5, 0.0, -0.2, 0.1], vec![0.0, 0.0]);
    let reference: Vec<f64> = (0..N).map(|k| 0.4 + 0.01 * k as f64).collect();
    let mut total = 0;
    let mut solved = 0;
    for cycle in 0..40 {
        for k in 0..N {
            let next = stage((cycle + k) as f64 * 0.3);
            let st = ltv.stage_mut(k);
            st.a.copy_from(next.a());
            st.b.copy_from(next.b());
        }
        let info = measure(|| {
            s.update_model(&ltv).unwrap();
            let out = s
                .solve(&MpcInput {
                    x0: &x,
                    reference: &reference,
                    u_prev: &u,
                    first_step_scale: 0.5,
                    input_reference: &[],
                })
                .unwrap();
            if out.info.status.is_optimal() {
                solved += 1;
            }
        });
        if cycle > 0 {
            total += info.count_total;
        }
        let (a, b) = (
            ltv.stage_mut(0).a.clone_owned(),
            ltv.stage_mut(0).b.clone_owned(),
        );
        let xv =
            a * DVector::from_column_slice(&x) + b * DVector::from_column_slice(&s.inputs()[..2]);
        x = xv.iter().copied().collect();
        u.copy_from_slice(&s.inputs()[..2]);
    }
    assert_eq!(total, 0, "allocations in 39 cycles");
    assert!(solved >= 35, "{solved} of 40 cycles solved");
}
