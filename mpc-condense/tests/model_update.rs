//! A formulation built for a changing model ([`Formulation::time_varying`]) and given a new
//! stage-varying model by `update_model` holds the same QP as a fresh build for that model:
//! Hessian, linear term, constraint matrix, bounds and constant, for both formulations, on the
//! uniform grid and on a grid whose first interval is a tenth of a step.

use mpc_condense::grid::{GridModel, PredictionGrid};
use mpc_condense::Formulation;
use mpc_traits::conformance::SplitMix64;
use mpc_traits::model::{LtiModel, LtvModel};
use mpc_traits::mpc::FormulationKind;
use mpc_traits::mpc::{MpcSpec, SlackPenalty, TerminalCost, Weights};
use mpc_traits::qp::{CscMatrix, QpProblem};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

fn random_matrix(rng: &mut SplitMix64, r: usize, c: usize, scale: f64) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| rng.uniform(-scale, scale))
}

/// A stage-varying model near the identity (stable enough over a short horizon).
fn random_ltv(rng: &mut SplitMix64, nx: usize, nu: usize, n: usize) -> LtvModel {
    let stages = (0..n)
        .map(|_| {
            let a = DMatrix::identity(nx, nx) + random_matrix(rng, nx, nx, 0.3);
            let b = random_matrix(rng, nx, nu, 1.0);
            let c = DVector::from_fn(nx, |_, _| rng.uniform(-0.1, 0.1));
            LtiModel::new(a, b, c).unwrap()
        })
        .collect();
    LtvModel::new(stages).unwrap()
}

fn random_spec(rng: &mut SplitMix64, nx: usize, nu: usize, n: usize) -> MpcSpec {
    let soft = if nx > 1 { vec![nx - 1] } else { vec![] };
    MpcSpec {
        horizon: n,
        weights: Weights {
            q: (0..nx).map(|_| rng.uniform(0.1, 10.0)).collect(),
            r: (0..nu).map(|_| rng.uniform(0.01, 1.0)).collect(),
            s: (0..nu).map(|_| rng.uniform(0.0, 1.0)).collect(),
        },
        terminal: if rng.below(2) == 0 {
            TerminalCost::None
        } else {
            TerminalCost::ScaledQ(rng.uniform(0.5, 5.0))
        },
        state_lower: (0..nx).map(|_| rng.uniform(-3.0, -1.0)).collect(),
        state_upper: (0..nx).map(|_| rng.uniform(1.0, 3.0)).collect(),
        soft_indices: soft,
        slack: SlackPenalty {
            rho1: 10.0,
            rho2: 5.0,
        },
        input_lower: vec![-2.0; nu],
        input_upper: vec![2.0; nu],
        delta_lower: vec![-0.5; nu],
        delta_upper: vec![0.5; nu],
        general: Default::default(),
    }
}

fn dense(m: &CscMatrix) -> DMatrix<f64> {
    DMatrix::from_column_slice(m.nrows, m.ncols, &m.to_dense_col_major())
}

fn assert_close(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    let scale = want.iter().fold(1.0_f64, |a, v| a.max(v.abs()));
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let ok = (g - w).abs() <= 1e-10 * scale || (g.is_infinite() && g == w);
        assert!(ok, "{what}[{i}]: got {g}, a fresh build has {w}");
    }
}

fn assert_same_qp(got: &QpProblem, want: &QpProblem) {
    assert_close("P", dense(&got.p).as_slice(), dense(&want.p).as_slice());
    assert_close("A", dense(&got.a).as_slice(), dense(&want.a).as_slice());
    assert_close("q", &got.q, &want.q);
    assert_close("l", &got.l, &want.l);
    assert_close("u", &got.u, &want.u);
    assert_close("lb", &got.lb, &want.lb);
    assert_close("ub", &got.ub, &want.ub);
}

fn check_case(seed: u64, kind: FormulationKind, sigma: f64) {
    let mut rng = SplitMix64::new(seed);
    let (nx, nu, n) = (1 + rng.below(4), 1 + rng.below(2), 2 + rng.below(5));
    let spec = random_spec(&mut rng, nx, nu, n);
    let (first, second) = (
        random_ltv(&mut rng, nx, nu, n),
        random_ltv(&mut rng, nx, nu, n),
    );
    let grid = PredictionGrid::with_first_interval(sigma).unwrap();
    let mut updated = Formulation::time_varying(kind, &first, &spec, grid).unwrap();
    assert!(updated.supports_model_update());
    // The caller hands over stages on the grid: stage 0 over the first interval.
    let staged = GridModel::new(&second, grid).unwrap();
    updated.update_model(&staged).unwrap();
    let mut fresh = Formulation::on_grid(kind, &second, &spec, grid).unwrap();
    let x0: Vec<f64> = (0..nx).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let r: Vec<f64> = (0..nx * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let u_prev: Vec<f64> = (0..nu).map(|_| rng.uniform(-1.0, 1.0)).collect();
    updated.refresh(&x0, &r, &u_prev, sigma);
    fresh.refresh(&x0, &r, &u_prev, sigma);
    assert_same_qp(updated.problem(), fresh.problem());
    assert_close("constant", &[updated.constant()], &[fresh.constant()]);
    let z: Vec<f64> = (0..fresh.problem().n())
        .map(|_| rng.uniform(-1.0, 1.0))
        .collect();
    let (mut xa, mut xb) = (vec![0.0; nx * n], vec![0.0; nx * n]);
    updated.predicted_states(&z, &mut xa);
    fresh.predicted_states(&z, &mut xb);
    assert_close("predicted states", &xa, &xb);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn an_updated_condensed_qp_equals_a_fresh_build(seed in any::<u64>(), tenth in any::<bool>()) {
        check_case(seed, FormulationKind::Condensed, if tenth { 0.1 } else { 1.0 });
    }

    #[test]
    fn an_updated_sparse_qp_equals_a_fresh_build(seed in any::<u64>(), tenth in any::<bool>()) {
        check_case(seed, FormulationKind::Sparse, if tenth { 0.1 } else { 1.0 });
    }
}

/// A stiff stage (a damping rate of 14 600 s⁻¹, as the xArm7's last joint: its `dt`
/// transition has an eigenvalue of e⁻¹⁴⁶) cannot be resampled to a tenth of a step, but a
/// time-varying build does not need it to: the caller's first update brings stage 0.
#[test]
fn a_stiff_model_builds_time_varying_on_a_non_uniform_grid() {
    let (rate, dt) = (14_600.0, 0.01f64);
    let a = nalgebra::dmatrix![1.0, (1.0 - (-rate * dt).exp()) / rate; 0.0, (-rate * dt).exp()];
    let b = nalgebra::dmatrix![0.0; (1.0 - (-rate * dt).exp()) / rate];
    let model = LtiModel::linear(a, b).unwrap();
    let mut rng = SplitMix64::new(3);
    let spec = random_spec(&mut rng, 2, 1, 5);
    let grid = PredictionGrid::with_first_interval(0.1).unwrap();
    for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
        assert!(Formulation::on_grid(kind, &model, &spec, grid).is_err());
        assert!(Formulation::time_varying(kind, &model, &spec, grid).is_ok());
    }
}

#[test]
fn a_formulation_built_for_a_fixed_model_refuses_an_update() {
    let mut rng = SplitMix64::new(7);
    let model = random_ltv(&mut rng, 2, 1, 3);
    let spec = random_spec(&mut rng, 2, 1, 3);
    for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
        let mut f = Formulation::on_grid(kind, &model, &spec, PredictionGrid::uniform()).unwrap();
        assert!(!f.supports_model_update());
        let e = f.update_model(&model).unwrap_err().to_string();
        assert!(e.contains("time_varying"), "{e}");
        let mut tv =
            Formulation::time_varying(kind, &model, &spec, PredictionGrid::uniform()).unwrap();
        let wrong = random_ltv(&mut rng, 3, 1, 3);
        let e = tv.update_model(&wrong).unwrap_err().to_string();
        assert!(e.contains("expected length 2, got 3"), "{e}");
    }
}

#[test]
fn a_time_varying_build_starts_as_the_fixed_build() {
    let mut rng = SplitMix64::new(11);
    let model = random_ltv(&mut rng, 3, 2, 4);
    let spec = random_spec(&mut rng, 3, 2, 4);
    for kind in [FormulationKind::Condensed, FormulationKind::Sparse] {
        // On the uniform grid (on a non-uniform one stage 0 waits for the first update).
        let grid = PredictionGrid::uniform();
        let tv = Formulation::time_varying(kind, &model, &spec, grid).unwrap();
        let fixed = Formulation::on_grid(kind, &model, &spec, grid).unwrap();
        assert_same_qp(tv.problem(), fixed.problem());
        assert!(tv.problem().a.nnz() >= fixed.problem().a.nnz());
    }
}
