//! Zero-order-hold discretisation: the matrix exponential, closed forms, and the RRBot's
//! discrete model against the nonlinear plant.

mod common;
use common::*;
use model_urdf::{interleave, rk4_step, zoh_discretize, DerivativeMethod, Rk4Workspace};
use nalgebra::{dmatrix, dvector, DMatrix, DVector};

#[test]
fn double_integrator_matches_closed_form() {
    // ẍ = u: A_d = [1 dt; 0 1], B_d = [dt²/2; dt], and a constant drift c = [0; a] gives
    // c_d = [a dt²/2; a dt].
    for dt in [1e-3, 0.01, 0.1, 1.0, 10.0] {
        let a = dmatrix![0.0, 1.0; 0.0, 0.0];
        let b = dmatrix![0.0; 1.0];
        let c = dvector![0.0, -9.81];
        let (ad, bd, cd) = zoh_discretize(&a, &b, &c, dt).unwrap();
        let tol = 1e-14 * (1.0 + dt * dt);
        assert!((ad - dmatrix![1.0, dt; 0.0, 1.0]).abs().max() < tol);
        assert!((bd - dmatrix![0.5 * dt * dt; dt]).abs().max() < tol);
        assert!(
            (cd - dvector![-9.81 * 0.5 * dt * dt, -9.81 * dt])
                .abs()
                .max()
                < 10.0 * tol
        );
    }
}

#[test]
fn matrix_exponential_is_accurate() {
    // nalgebra's exp() against closed forms and the defining series.
    // Rotation generator: exp([[0, w], [−w, 0]] t) = [[cos, sin], [−sin, cos]].
    for wt in [1e-6f64, 0.3, 2.0, 40.0] {
        let e = dmatrix![0.0, wt; -wt, 0.0].exp();
        let expected = dmatrix![wt.cos(), wt.sin(); -wt.sin(), wt.cos()];
        assert!((e - expected).abs().max() < 1e-13 * (1.0 + wt), "wt = {wt}");
    }
    // A stiff-ish, non-normal 5×5 matrix: compare with a 60-term Taylor series of exp(M/16)
    // squared four times (each term exact to rounding at that scale).
    let m = DMatrix::from_fn(5, 5, |i, j| {
        ((i * 7 + j * 3) % 11) as f64 / 5.0 - 1.0 + if i == j { -2.0 } else { 0.0 }
    });
    let small = &m / 16.0;
    let mut term = DMatrix::identity(5, 5);
    let mut series = DMatrix::identity(5, 5);
    for k in 1..60 {
        term = &term * &small / k as f64;
        series += &term;
    }
    for _ in 0..4 {
        series = &series * &series;
    }
    let e = m.exp();
    let rel = (&e - &series).abs().max() / series.abs().max();
    assert!(rel < 1e-13, "relative error {rel:e}");
    // exp(M) exp(−M) = I.
    let id = &e * (-&m).exp();
    assert!((id - DMatrix::identity(5, 5)).abs().max() < 1e-12);
}

#[test]
fn bad_sampling_times_and_shapes_are_errors() {
    let a = dmatrix![0.0, 1.0; 0.0, 0.0];
    let b = dmatrix![0.0; 1.0];
    let c = dvector![0.0, 0.0];
    for dt in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        assert!(zoh_discretize(&a, &b, &c, dt).is_err(), "dt = {dt}");
    }
    assert!(zoh_discretize(&a, &dmatrix![1.0; 2.0; 3.0], &c, 0.01).is_err());
    assert!(zoh_discretize(&a, &b, &dvector![0.0], 0.01).is_err());
    let mut bad = a.clone();
    bad[(0, 1)] = f64::NAN;
    assert!(zoh_discretize(&bad, &b, &c, 0.01).is_err());
}

/// The nonlinear plant over `dt`, with RK4 substeps fine enough to be exact here.
fn plant_step(x: &DVector<f64>, u: &[f64], dt: f64) -> DVector<f64> {
    let model = rrbot();
    let mut rk = Rk4Workspace::new(&model);
    let (mut q, mut qd) = model_urdf::deinterleave(x.as_slice());
    let sub = 200;
    for _ in 0..sub {
        rk4_step(&model, &mut rk, &mut q, &mut qd, u, dt / sub as f64).unwrap();
    }
    interleave(&q, &qd)
}

/// One-step prediction error of the ZOH model built at (q0, qd0, u0), from x0 under u.
fn one_step_error(q0: [f64; 2], qd0: [f64; 2], u0: [f64; 2], u: [f64; 2], dt: f64) -> f64 {
    let model = rrbot();
    let lin = model
        .linearize(&q0, &qd0, &u0, DerivativeMethod::Analytic)
        .unwrap();
    let d = lin.discretize(dt).unwrap();
    let x0 = interleave(&q0, &qd0);
    let predicted = d.predict(&x0, &DVector::from_column_slice(&u));
    (predicted - plant_step(&x0, &u, dt)).norm()
}

#[test]
fn discrete_model_is_exact_for_the_linearised_dynamics() {
    // Integrating the *linear* continuous model finely must reproduce A_d x + B_d u + c_d,
    // from a point away from the operating point (absolute coordinates, affine term).
    let model = rrbot();
    let lin = model
        .linearize(
            &[0.4, -0.3],
            &[0.5, -0.2],
            &[1.0, -0.5],
            DerivativeMethod::Analytic,
        )
        .unwrap();
    let dt = 0.02;
    let d = lin.discretize(dt).unwrap();
    let x = dvector![0.1, 0.3, 0.2, -0.4];
    let u = dvector![0.7, 0.1];
    let f = |x: &DVector<f64>| lin.eval(x, &u);
    let mut y = x.clone();
    let h = dt / 1000.0;
    for _ in 0..1000 {
        let k1 = f(&y);
        let k2 = f(&(&y + &k1 * (h / 2.0)));
        let k3 = f(&(&y + &k2 * (h / 2.0)));
        let k4 = f(&(&y + &k3 * h));
        y += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    assert!((d.predict(&x, &u) - y).norm() < 1e-13);
}

#[test]
fn one_step_prediction_error_is_second_order_in_the_step() {
    // Linearised at the state it starts from, with an input away from the linearisation's:
    // the discrete model misses only the bilinear term (∂B/∂q) δq (u − u0), δq = O(dt), so
    // the one-step error is O(dt²): it quarters when dt halves.
    let q0 = [0.3, -0.4];
    let qd0 = [0.8, -0.5];
    let model = rrbot();
    let g = model.static_hold(&q0).unwrap();
    let u0 = [g[0], g[1]];
    let u = [u0[0] + 2.0, u0[1] - 1.5];
    let dts = [0.01, 0.005, 0.0025, 0.00125];
    let errors: Vec<f64> = dts
        .iter()
        .map(|&dt| one_step_error(q0, qd0, u0, u, dt))
        .collect();
    let ratios: Vec<f64> = errors.windows(2).map(|w| w[0] / w[1]).collect();
    // The dt³ terms still show at 10 ms (4.24); the ratio tends to 4 from above.
    for &ratio in &ratios {
        assert!(
            (3.8..4.3).contains(&ratio),
            "errors {errors:?}, ratios {ratios:?}"
        );
    }
    assert!(ratios[2] < ratios[0]);
    // 2 N m away from the linearisation input, at 10 ms: under a milliradian.
    assert!(errors[0] < 1e-3, "{errors:?}");
}

#[test]
fn one_step_prediction_at_the_operating_input_is_third_order() {
    // With u = u0 the model is exact through the dt² term (f, A f), off by O(dt³) only.
    let q0 = [0.3, -0.4];
    let qd0 = [0.8, -0.5];
    let u0 = [0.5, -0.2];
    let dts = [0.02, 0.01, 0.005];
    let errors: Vec<f64> = dts
        .iter()
        .map(|&dt| one_step_error(q0, qd0, u0, u0, dt))
        .collect();
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (7.0..9.0).contains(&ratio),
            "errors {errors:?}, ratio {ratio}"
        );
    }
}
