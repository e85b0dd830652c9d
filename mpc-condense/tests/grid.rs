//! The prediction grid (first interval = the control period `T`, then `dt`): the QP at
//! `T = dt` is bit-identical to the uniform grid's of the code before the grid; the effort
//! smoothing `S` costs a ramp the same at every rate; both formulations equal the cost on
//! the grid evaluated by forward simulation, with fixed and time-varying models.

#[path = "common/qp_dump.rs"]
mod qp_dump;

#[path = "common/qp_cost.rs"]
mod qp_cost;
use mpc_condense::condensed::CondensedQp;
use mpc_condense::grid::{resample_stage, PredictionGrid};
use mpc_condense::sparse::SparseQp;
use mpc_condense::Formulation;
use mpc_traits::model::{LtiModel, LtvModel, ModelBase};
use mpc_traits::mpc::FormulationKind;
use mpc_traits::mpc::{MpcSpec, SlackPenalty, TerminalCost, Weights};
use nalgebra::{DMatrix, DVector};
use qp_cost::qp_cost;

const DT: f64 = 0.01;

fn assert_same_dump(what: &str, got: &str) {
    let golden = include_str!("data/uniform_grid_qp.txt");
    for (g, n) in golden.lines().zip(got.lines()) {
        let name = g.split(' ').next().unwrap_or("");
        assert_eq!(
            g, n,
            "{what}: `{name}` differs from the code before the grid"
        );
    }
    assert_eq!(golden.lines().count(), got.lines().count(), "{what}");
}

#[test]
fn t_equal_dt_reproduces_the_qp_of_the_code_before_the_grid_bit_for_bit() {
    assert_same_dump("new", &qp_dump::dump_uniform_case());
    // The same through the grid constructors with T/dt = 1, as the controller builds it.
    let (model, spec) = (qp_dump::model(), qp_dump::spec());
    let (x0, r, u_prev) = qp_dump::cycle_data();
    let grid = PredictionGrid::with_first_interval(1.0).unwrap();
    let mut out = String::new();
    let mut c = CondensedQp::on_grid(&model, &spec, grid).unwrap();
    c.refresh(&x0, &r, &u_prev, 1.0);
    qp_dump::dump("condensed", c.problem(), c.constant(), &mut out);
    let mut s = SparseQp::on_grid(&model, &spec, grid).unwrap();
    s.refresh(&x0, &r, &u_prev, 1.0);
    qp_dump::dump("sparse", s.problem(), s.constant(), &mut out);
    assert_same_dump("on_grid(1.0)", &out);
}

/// Only effort smoothing: `s` per second, so `S = s/dt`; no constraint but the input box.
fn smoothing_only(s_per_second: f64, horizon: usize) -> MpcSpec {
    MpcSpec {
        horizon,
        weights: Weights {
            q: vec![0.0; 4],
            r: vec![0.0; 2],
            s: vec![s_per_second / DT; 2],
        },
        terminal: TerminalCost::None,
        state_lower: vec![f64::NEG_INFINITY; 4],
        state_upper: vec![f64::INFINITY; 4],
        soft_indices: vec![],
        slack: SlackPenalty {
            rho1: 0.0,
            rho2: 1.0,
        },
        input_lower: vec![-1e3; 2],
        input_upper: vec![1e3; 2],
        delta_lower: vec![f64::NEG_INFINITY; 2],
        delta_upper: vec![f64::INFINITY; 2],
        general: Default::default(),
    }
}

/// `z` for the plan `u_k` (states, if any, left at 0: they cost nothing here).
fn z_of(f: &Formulation, u: &[f64]) -> Vec<f64> {
    let mut z = vec![0.0; f.problem().n()];
    z[f.input_range()].copy_from_slice(u);
    z
}

#[test]
fn a_constant_effort_ramp_pays_the_same_smoothing_cost_at_every_rate() {
    let (s, n) = (2.0, 8);
    let slope = [3.0, -1.5];
    let a2: f64 = slope.iter().map(|a| a * a).sum();
    let model = qp_dump::model();
    let spec = smoothing_only(s, n);
    for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
        for rate in [100.0, 200.0, 500.0, 1000.0] {
            let t = 1.0 / rate;
            let sigma = t / DT;
            let grid = PredictionGrid::with_first_interval(sigma).unwrap();
            let mut f = Formulation::on_grid(kind, &model, &spec, grid).unwrap();
            // u(t) = slope · t at the midpoints of the intervals each input is held over:
            // −T/2 for u₋₁, T/2 for u₀, then T + (k − ½)·dt.
            let time = |k: usize| {
                if k == 0 {
                    0.5 * t
                } else {
                    t + (k as f64 - 0.5) * DT
                }
            };
            let u_prev: Vec<f64> = slope.iter().map(|a| -a * 0.5 * t).collect();
            let plan: Vec<f64> = (0..n)
                .flat_map(|k| slope.iter().map(move |a| a * time(k)))
                .collect();
            f.refresh(&[0.0; 4], &[0.0; 4 * 8], &u_prev, sigma);
            // ∫ s |u̇|² dt from −T/2 to the last midpoint: exact for a ramp on any grid.
            let expected = s * a2 * (0.5 * t + time(n - 1));
            let cost = qp_cost(&f, &z_of(&f, &plan));
            assert!(
                (cost - expected).abs() < 1e-9 * expected,
                "{kind:?} at {rate} Hz: plan cost {cost}, ∫ s u̇² dt = {expected}"
            );
            // What a cycle pays for the move it applies (then held): s·|a|²·T, i.e. s·|a|²
            // per second of control at every rate. The uniform grid paid (T/dt)× that.
            let step: Vec<f64> = (0..n)
                .flat_map(|_| slope.iter().map(move |a| a * 0.5 * t))
                .collect();
            let per_cycle = qp_cost(&f, &z_of(&f, &step));
            let per_second = per_cycle * rate;
            assert!(
                (per_second - s * a2).abs() < 1e-9 * s * a2,
                "{kind:?} at {rate} Hz: {per_second} per second, expected {}",
                s * a2
            );
        }
    }
}

/// Stage matrices `(A_k, B_k, c_k)` on the grid, computed independently of the crate's
/// grid model: stage 0 resampled, the rest the model's.
fn grid_stage(
    model: &dyn ModelBase,
    k: usize,
    sigma: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DVector<f64>) {
    let st = model.stage(k);
    if k == 0 && sigma != 1.0 {
        resample_stage(st.a, st.b, st.c, sigma).unwrap()
    } else {
        (st.a.clone(), st.b.clone(), st.c.clone())
    }
}

/// The cost of docs/formulation.md on the grid, by forward simulation; returns it and the
/// simulated states.
fn direct_cost(
    model: &dyn ModelBase,
    spec: &MpcSpec,
    sigma: f64,
    x0: &[f64],
    r: &[f64],
    u_prev: &[f64],
    u: &[f64],
) -> (f64, Vec<f64>) {
    let (nx, nu, n) = (model.nx(), model.nu(), spec.horizon);
    let w = &spec.weights;
    let stage_w = |k: usize| if k == 0 { sigma } else { 1.0 };
    // dt over the time between the midpoints of the intervals of u_{k−1} and u_k.
    let move_w = |k: usize| match k {
        0 => 1.0 / sigma,
        1 => 2.0 / (1.0 + sigma),
        _ => 1.0,
    };
    let mut x = DVector::from_column_slice(x0);
    let mut up = DVector::from_column_slice(u_prev);
    let (mut j, mut states) = (0.0, Vec::new());
    for k in 0..n {
        let (a, b, c) = grid_stage(model, k, sigma);
        let uk = DVector::from_column_slice(&u[k * nu..(k + 1) * nu]);
        x = a * &x + b * &uk + c;
        states.extend(x.iter());
        let e = &x - DVector::from_column_slice(&r[k * nx..(k + 1) * nx]);
        for i in 0..nx {
            j += stage_w(k) * w.q[i] * e[i] * e[i];
        }
        for i in 0..nu {
            let du = uk[i] - up[i];
            j += stage_w(k) * w.r[i] * uk[i] * uk[i] + move_w(k) * w.s[i] * du * du;
        }
        up = uk;
    }
    (j, states)
}

fn ltv_model() -> LtvModel {
    // Stage 0 the case's model, later stages a slightly different linearisation.
    let (a, b, c) = qp_dump::plant(DT);
    let later = LtiModel::new(&a * 1.001, &b * 0.98, &c * 0.5).unwrap();
    LtvModel::new(vec![qp_dump::model(), later]).unwrap()
}

#[test]
fn both_formulations_are_the_cost_on_the_grid_for_fixed_and_time_varying_models() {
    let mut spec = qp_dump::spec();
    spec.terminal = TerminalCost::None;
    spec.soft_indices.clear();
    let (x0, r, u_prev) = qp_dump::cycle_data();
    let n = spec.horizon;
    let u: Vec<f64> = (0..2 * n).map(|i| 0.3 * (1.7 * i as f64).cos()).collect();
    let lti = qp_dump::model();
    let ltv = ltv_model();
    let models: [(&str, &dyn ModelBase); 2] = [("LTI", &lti), ("LTV", &ltv)];
    for (name, model) in models {
        for sigma in [0.1, 0.5, 1.0, 2.0] {
            let grid = PredictionGrid::with_first_interval(sigma).unwrap();
            let (expected, states) = direct_cost(model, &spec, sigma, &x0, &r, &u_prev, &u);
            let mut c =
                Formulation::on_grid(FormulationKind::Condensed, model, &spec, grid).unwrap();
            c.refresh(&x0, &r, &u_prev, sigma);
            let mut s = Formulation::on_grid(FormulationKind::Sparse, model, &spec, grid).unwrap();
            s.refresh(&x0, &r, &u_prev, sigma);
            let zc = z_of(&c, &u);
            let mut zs = z_of(&s, &u);
            let SparseOrNot::Sparse(xr) = state_range(&s) else {
                unreachable!()
            };
            zs[xr].copy_from_slice(&states);
            let tol = 1e-8 * expected.abs().max(1.0);
            for (form, f, z) in [("condensed", &c, &zc), ("sparse", &s, &zs)] {
                let got = qp_cost(f, z);
                assert!(
                    (got - expected).abs() < tol,
                    "{name} σ = {sigma} {form}: QP {got}, simulated {expected}"
                );
            }
            // The condensed prediction is the simulation on the grid.
            let mut predicted = vec![0.0; states.len()];
            c.predicted_states(&zc, &mut predicted);
            for (p, q) in predicted.iter().zip(&states) {
                assert!((p - q).abs() < 1e-9, "{name} σ = {sigma}: {p} vs {q}");
            }
            // The sparse dynamics rows hold with equality at the simulated states.
            let p = s.problem();
            let mut ax = vec![0.0; p.m()];
            p.a.mul_add(&zs, &mut ax);
            for (i, (a, l)) in ax.iter().zip(&p.l).take(4 * n).enumerate() {
                assert!((a - l).abs() < 1e-9, "{name} σ = {sigma}: row {i}");
            }
        }
    }
}

enum SparseOrNot {
    Sparse(std::ops::Range<usize>),
    Condensed,
}

fn state_range(f: &Formulation) -> SparseOrNot {
    match f {
        Formulation::Sparse(s) => SparseOrNot::Sparse(s.state_range()),
        Formulation::Condensed(_) => SparseOrNot::Condensed,
    }
}

#[test]
fn the_rate_rows_bound_each_move_by_rate_times_the_time_it_spans() {
    let spec = qp_dump::spec(); // Δ = 0.5 on input 0 (rate 50 per second at dt = 0.01)
    let model = qp_dump::model();
    let (x0, r, u_prev) = qp_dump::cycle_data();
    let grid = PredictionGrid::with_first_interval(0.1).unwrap();
    for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
        let mut f = Formulation::on_grid(kind, &model, &spec, grid).unwrap();
        f.refresh(&x0, &r, &u_prev, 0.1);
        let rate_block = *f.row_layout().blocks().last().unwrap();
        assert_eq!(rate_block.per_step, 1);
        let p = f.problem();
        let row = |k: usize| (p.l[rate_block.start + k], p.u[rate_block.start + k]);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        // Δu₀ spans T since u₋₁, Δu₁ (T + dt)/2 midpoint to midpoint, Δu₂ one dt.
        let (l0, u0) = row(0);
        assert!(
            close(l0, u_prev[0] - 0.05) && close(u0, u_prev[0] + 0.05),
            "{kind:?}"
        );
        let (l1, u1) = row(1);
        assert!(close(l1, -0.275) && close(u1, 0.275), "{kind:?}");
        assert_eq!(row(2), (-0.5, 0.5), "{kind:?}");
    }
}

#[test]
fn the_terminal_weight_is_the_dt_tail_whatever_the_period() {
    let (model, spec) = (qp_dump::model(), qp_dump::spec());
    let data = |sigma: f64| {
        let f = Formulation::on_grid(
            FormulationKind::Sparse,
            &model,
            &spec,
            PredictionGrid::with_first_interval(sigma).unwrap(),
        )
        .unwrap();
        let mut d = vec![0.0; f.weight_data_len()];
        f.prepare_weights(&model, &spec.weights, &mut d).unwrap();
        let nnz = f.problem().p.nnz();
        d[nnz..].to_vec()
    };
    assert_eq!(data(1.0), data(0.1));
}
