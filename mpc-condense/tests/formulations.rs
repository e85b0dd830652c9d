//! Both formulations against an independent evaluation of the MPC cost and constraints by
//! forward simulation, for random models, weights, states, references and inputs.

#[path = "common/qp_cost.rs"]
mod qp_cost;
use mpc_condense::condensed::CondensedQp;
use mpc_condense::Formulation;
use mpc_traits::model::{LtiModel, ModelBase};
use mpc_traits::mpc::FormulationKind;
use mpc_traits::mpc::{MpcSpec, SlackPenalty, TerminalCost, Weights};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use qp_cost::qp_cost;

/// The cost of the `mpc` module docs, evaluated by simulating the model.
#[allow(clippy::too_many_arguments)]
fn direct_cost(
    model: &LtiModel,
    spec: &MpcSpec,
    pn: &DMatrix<f64>,
    x0: &[f64],
    r: &[f64],
    u_prev: &[f64],
    u: &[f64],
    eps: &[f64],
) -> f64 {
    let (nx, nu, n) = (model.nx(), model.nu(), spec.horizon);
    let w = &spec.weights;
    let mut x = DVector::from_column_slice(x0);
    let mut up = DVector::from_column_slice(u_prev);
    let mut j = 0.0;
    for k in 0..n {
        let uk = DVector::from_column_slice(&u[k * nu..(k + 1) * nu]);
        x = model.a() * &x + model.b() * &uk + model.c();
        let e = &x - DVector::from_column_slice(&r[k * nx..(k + 1) * nx]);
        for i in 0..nx {
            j += w.q[i] * e[i] * e[i];
        }
        if k + 1 == n {
            j += e.dot(&(pn * &e));
        }
        for i in 0..nu {
            let du = uk[i] - up[i];
            j += w.r[i] * uk[i] * uk[i] + w.s[i] * du * du;
        }
        up = uk;
    }
    j + eps
        .iter()
        .map(|e| spec.slack.rho1 * e + spec.slack.rho2 * e * e)
        .sum::<f64>()
}

fn simulate(model: &LtiModel, x0: &[f64], u: &[f64], n: usize) -> Vec<f64> {
    let nu = model.nu();
    let mut x = DVector::from_column_slice(x0);
    let mut out = Vec::new();
    for k in 0..n {
        x = model.a() * &x
            + model.b() * DVector::from_column_slice(&u[k * nu..(k + 1) * nu])
            + model.c();
        out.extend(x.iter());
    }
    out
}

#[derive(Debug, Clone)]
struct Case {
    model: LtiModel,
    spec: MpcSpec,
    x0: Vec<f64>,
    r: Vec<f64>,
    u_prev: Vec<f64>,
    /// Control period / dt: scales the first rate row.
    first_step_scale: f64,
    u: Vec<f64>,
    eps: Vec<f64>,
}

fn case() -> impl Strategy<Value = Case> {
    (
        1usize..4,
        1usize..3,
        1usize..6,
        any::<u64>(),
        prop_oneof![Just(1.0), 0.05..3.0f64],
    )
        .prop_map(|(nx, nu, n, seed, first_step_scale)| {
            let mut s = seed;
            let mut rnd = move || {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s % 20_000) as f64 / 10_000.0 - 1.0
            };
            let a = DMatrix::from_fn(nx, nx, |_, _| rnd() * 0.8);
            let b = DMatrix::from_fn(nx, nu, |_, _| rnd());
            let c = DVector::from_fn(nx, |_, _| rnd() * 0.1);
            let model = LtiModel::new(a, b, c).unwrap();
            let soft: Vec<usize> = (0..nx).filter(|i| i % 2 == 1).collect();
            let spec = MpcSpec {
                horizon: n,
                weights: Weights {
                    q: (0..nx).map(|_| rnd().abs() + 0.1).collect(),
                    r: (0..nu).map(|_| rnd().abs() + 0.1).collect(),
                    s: (0..nu).map(|_| rnd().abs()).collect(),
                },
                terminal: TerminalCost::ScaledQ(2.0),
                state_lower: vec![-1.0; nx],
                state_upper: vec![1.0; nx],
                soft_indices: soft,
                slack: SlackPenalty {
                    rho1: 3.0,
                    rho2: 2.0,
                },
                input_lower: vec![-1.0; nu],
                input_upper: vec![1.0; nu],
                delta_lower: vec![-0.5; nu],
                delta_upper: vec![0.5; nu],
                general: Default::default(),
            };
            let ns = spec.n_soft();
            Case {
                x0: (0..nx).map(|_| rnd()).collect(),
                r: (0..nx * n).map(|_| rnd()).collect(),
                u_prev: (0..nu).map(|_| rnd()).collect(),
                first_step_scale,
                u: (0..nu * n).map(|_| rnd()).collect(),
                eps: (0..ns * n).map(|_| rnd().abs()).collect(),
                model,
                spec,
            }
        })
}

fn rows_satisfied(f: &Formulation, z: &[f64]) -> Vec<bool> {
    let p = f.problem();
    let mut az = vec![0.0; p.m()];
    p.a.mul_add(z, &mut az);
    az.iter()
        .enumerate()
        .map(|(i, v)| *v >= p.l[i] - 1e-9 && *v <= p.u[i] + 1e-9)
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Condensed and sparse QP objectives both equal the simulated cost at any (U, ε).
    #[test]
    fn both_formulations_evaluate_the_documented_cost(c in case()) {
        let (nx, nu, n) = (c.model.nx(), c.model.nu(), c.spec.horizon);
        let pn = DMatrix::from_diagonal(&DVector::from_column_slice(&c.spec.weights.q)) * 2.0;
        let want = direct_cost(&c.model, &c.spec, &pn, &c.x0, &c.r, &c.u_prev, &c.u, &c.eps);

        let mut cond = Formulation::new(FormulationKind::Condensed, &c.model, &c.spec).unwrap();
        cond.refresh(&c.x0, &c.r, &c.u_prev, c.first_step_scale);
        let zc: Vec<f64> = c.u.iter().chain(&c.eps).copied().collect();
        prop_assert!((qp_cost(&cond, &zc) - want).abs() <= 1e-8 * (1.0 + want.abs()));

        let mut sp = Formulation::new(FormulationKind::Sparse, &c.model, &c.spec).unwrap();
        sp.refresh(&c.x0, &c.r, &c.u_prev, c.first_step_scale);
        let x = simulate(&c.model, &c.x0, &c.u, n);
        let zs: Vec<f64> = c.u.iter().chain(&x).chain(&c.eps).copied().collect();
        prop_assert!((qp_cost(&sp, &zs) - want).abs() <= 1e-8 * (1.0 + want.abs()));

        // The sparse dynamics rows hold exactly at the simulated trajectory.
        let ok = rows_satisfied(&sp, &zs);
        prop_assert!(ok[..nx * n].iter().all(|b| *b));
        // The predicted states of the condensed form are the simulation.
        let mut xp = vec![0.0; nx * n];
        cond.predicted_states(&zc, &mut xp);
        for (a, b) in xp.iter().zip(&x) {
            prop_assert!((a - b).abs() < 1e-9);
        }
        let _ = nu;
    }

    /// A point satisfies the condensed rows iff it satisfies the sparse rows and bounds.
    #[test]
    fn both_formulations_encode_the_same_constraints(c in case()) {
        let n = c.spec.horizon;
        let mut cond = Formulation::new(FormulationKind::Condensed, &c.model, &c.spec).unwrap();
        cond.refresh(&c.x0, &c.r, &c.u_prev, c.first_step_scale);
        let mut sp = Formulation::new(FormulationKind::Sparse, &c.model, &c.spec).unwrap();
        sp.refresh(&c.x0, &c.r, &c.u_prev, c.first_step_scale);
        let zc: Vec<f64> = c.u.iter().chain(&c.eps).copied().collect();
        let x = simulate(&c.model, &c.x0, &c.u, n);
        let zs: Vec<f64> = c.u.iter().chain(&x).chain(&c.eps).copied().collect();
        let within = |f: &Formulation, z: &[f64]| {
            let p = f.problem();
            rows_satisfied(f, z).iter().all(|b| *b)
                && z.iter().enumerate().all(|(i, v)| *v >= p.lb[i] - 1e-9 && *v <= p.ub[i] + 1e-9)
        };
        prop_assert_eq!(within(&cond, &zc), within(&sp, &zs));
        // The rate rows of both hold iff the documented rate constraints hold, evaluated
        // directly: σ·Δ for u_0 − u_{−1}, Δ between prediction steps.
        let nu = c.model.nu();
        let direct = (0..n).all(|k| {
            (0..nu).all(|j| {
                let prev = if k == 0 { c.u_prev[j] } else { c.u[(k - 1) * nu + j] };
                let du = c.u[k * nu + j] - prev;
                let scale = if k == 0 { c.first_step_scale } else { 1.0 };
                du >= c.spec.delta_lower[j] * scale - 1e-9 && du <= c.spec.delta_upper[j] * scale + 1e-9
            })
        });
        for (f, z) in [(&cond, &zc), (&sp, &zs)] {
            let rows = f.row_layout().blocks();
            let rate = rows[rows.len() - 1];
            let ok = rows_satisfied(f, z);
            prop_assert_eq!(ok[rate.start..rate.end()].iter().all(|b| *b), direct, "{:?}", f.kind());
        }
    }
}

fn rrbot_like() -> (LtiModel, MpcSpec) {
    let dt = 0.01;
    let a = DMatrix::from_row_slice(
        4,
        4,
        &[
            1.0, dt, 0.0, 0.0, 0.3, 0.99, -0.1, 0.0, 0.0, 0.0, 1.0, dt, -0.2, 0.0, 0.4, 0.98,
        ],
    );
    let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 0.05, -0.08, 0.0, 0.0, -0.08, 0.2]);
    let model = LtiModel::linear(a, b).unwrap();
    let spec = MpcSpec {
        horizon: 20,
        weights: Weights {
            q: vec![100.0, 1.0, 100.0, 1.0],
            r: vec![0.1, 0.1],
            s: vec![1.0, 1.0],
        },
        terminal: TerminalCost::Dare,
        state_lower: vec![-3.1, -5.0, -3.1, -5.0],
        state_upper: vec![3.1, 5.0, 3.1, 5.0],
        soft_indices: vec![1, 3],
        slack: SlackPenalty {
            rho1: 100.0,
            rho2: 10.0,
        },
        input_lower: vec![-3.0; 2],
        input_upper: vec![3.0; 2],
        delta_lower: vec![-0.1; 2],
        delta_upper: vec![0.1; 2],
        general: Default::default(),
    };
    (model, spec)
}

#[test]
fn rrbot_sized_condensed_qp_has_the_expected_shape() {
    let (model, spec) = rrbot_like();
    let f = CondensedQp::new(&model, &spec).unwrap();
    let p = f.problem();
    // 40 inputs + 40 slacks; 40 hard position rows, 80 soft velocity rows, 40 rate rows.
    assert_eq!((p.n(), p.m()), (80, 160));
}

#[test]
fn cached_hessian_equals_a_fresh_build_after_a_retune() {
    let (model, spec) = rrbot_like();
    for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
        let mut f = Formulation::new(kind, &model, &spec).unwrap();
        let w = Weights {
            q: vec![5.0, 2.0, 50.0, 0.5],
            r: vec![1.0, 0.01],
            s: vec![0.0, 3.0],
        };
        let mut data = vec![0.0; f.weight_data_len()];
        f.prepare_weights(&model, &w, &mut data).unwrap();
        f.apply_weights(&w, &data);
        let fresh = Formulation::new(
            kind,
            &model,
            &MpcSpec {
                weights: w.clone(),
                ..spec.clone()
            },
        )
        .unwrap();
        assert_eq!(
            f.problem().p.rowval,
            fresh.problem().p.rowval,
            "pattern unchanged"
        );
        for (a, b) in f.problem().p.nzval.iter().zip(&fresh.problem().p.nzval) {
            assert!(
                (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
                "{kind:?}: {a} vs {b}"
            );
        }
        // And the linear term follows the new weights too.
        let (x0, r, up) = ([0.1, 0.2, -0.1, 0.0], vec![0.05; 80], [0.5, -0.5]);
        f.refresh(&x0, &r, &up, 1.0);
        let mut fresh = fresh;
        fresh.refresh(&x0, &r, &up, 1.0);
        for (a, b) in f.problem().q.iter().zip(&fresh.problem().q) {
            assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()));
        }
        assert!((f.constant() - fresh.constant()).abs() < 1e-9 * (1.0 + fresh.constant()));
    }
}

#[test]
fn rate_rows_use_the_last_applied_input() {
    let (model, spec) = rrbot_like();
    for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
        let mut f = Formulation::new(kind, &model, &spec).unwrap();
        f.refresh(&[0.0; 4], &[0.0; 80], &[1.5, -2.0], 1.0);
        let rows = f.row_layout().blocks();
        let rate = rows[rows.len() - 1];
        let p = f.problem();
        // Step 0: u_0 ∈ u_{-1} + [−0.1, 0.1]; later steps: Δu ∈ [−0.1, 0.1].
        assert!((p.l[rate.start] - 1.4).abs() < 1e-12 && (p.u[rate.start] - 1.6).abs() < 1e-12);
        assert!(
            (p.l[rate.start + 1] + 2.1).abs() < 1e-12 && (p.u[rate.start + 1] + 1.9).abs() < 1e-12
        );
        assert!(
            (p.l[rate.start + 2] + 0.1).abs() < 1e-12 && (p.u[rate.start + 2] - 0.1).abs() < 1e-12
        );
    }
}

/// The first rate row spans one control period: at 1 kHz with dt = 0.01 (scale 0.1) it allows
/// a tenth of a prediction step's change, at 50 Hz (scale 2) twice; the rows between
/// prediction steps, the matrix and the cost are unchanged.
#[test]
fn first_rate_row_is_scaled_by_the_control_period() {
    let (model, spec) = rrbot_like();
    for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
        let mut at_dt = Formulation::new(kind, &model, &spec).unwrap();
        at_dt.refresh(&[0.1; 4], &[0.2; 80], &[1.5, -2.0], 1.0);
        for (scale, half_width) in [(0.1, 0.01), (2.0, 0.2)] {
            let mut f = at_dt.clone();
            f.refresh(&[0.1; 4], &[0.2; 80], &[1.5, -2.0], scale);
            let rows = f.row_layout().blocks();
            let rate = rows[rows.len() - 1];
            let (p, p1) = (f.problem(), at_dt.problem());
            for (r, up) in [(rate.start, 1.5), (rate.start + 1, -2.0)] {
                assert!(
                    (p.l[r] - (up - half_width)).abs() < 1e-12
                        && (p.u[r] - (up + half_width)).abs() < 1e-12,
                    "{kind:?} scale {scale}: [{}, {}]",
                    p.l[r],
                    p.u[r]
                );
            }
            assert_eq!(p.l[rate.start + 2..], p1.l[rate.start + 2..], "k ≥ 1 rows");
            assert_eq!(p.u[rate.start + 2..], p1.u[rate.start + 2..]);
            assert_eq!(p.l[..rate.start], p1.l[..rate.start], "other rows");
            assert_eq!(p.u[..rate.start], p1.u[..rate.start]);
            assert_eq!(p.a.nzval, p1.a.nzval);
            assert_eq!(p.p.nzval, p1.p.nzval);
            assert_eq!(p.q, p1.q);
        }
    }
}
