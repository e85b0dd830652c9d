//! The allocation-free LTV linearizer against the allocating reference path
//! (`RigidBodyModel::linearize` + nalgebra's `exp()`), on the RRBot and on real arms from
//! PyPI `example-robot-data` (UR5, xArm7 and Z1: the last two stiffly damped, so their
//! exponentials are scaled and squared), at several states and at dt = 1 ms and 10 ms.

mod common;
use common::*;
use model_urdf::example_robots as erd;
use model_urdf::{
    zoh_discretize, ChainOptions, DerivativeMethod, ExpmScaling, RigidBodyModel, ZohDiscretizer,
};
use mpc_traits::model::{Linearizer, LtvModel, ModelBase};
use mpc_traits::ModelError;
use nalgebra::{DMatrix, DVector};

const DTS: [f64; 2] = [1e-3, 1e-2];
const TOLERANCE: f64 = 1e-10;

/// Deterministic operating points inside the limits: positions, velocities, and efforts near
/// the static hold (so that the drift is realistic, not dominated by a free fall).
fn operating_points(model: &RigidBodyModel, count: usize) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count)
        .map(|_| {
            let (mut q, mut qd) = (Vec::new(), Vec::new());
            for j in &model.chain().joints {
                let lo = j.limits.lower.unwrap_or(-3.0);
                let hi = j.limits.upper.unwrap_or(3.0);
                q.push(lo + (hi - lo) * (0.1 + 0.8 * uniform()));
                let scale = if j.kind.is_rotational() { 1.0 } else { 0.05 };
                qd.push(scale * (2.0 * uniform() - 1.0));
            }
            let mut u = model.static_hold(&q).unwrap().as_slice().to_vec();
            for (ui, j) in u.iter_mut().zip(&model.chain().joints) {
                let effort = j.limits.effort.unwrap_or(1.0);
                *ui += 0.05 * effort * (2.0 * uniform() - 1.0);
            }
            let x = model_urdf::interleave(&q, &qd).as_slice().to_vec();
            (x, u)
        })
        .collect()
}

/// `max |a − b| / max |b|`.
fn relative(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).abs().max() / b.abs().max().max(f64::MIN_POSITIVE)
}

/// The worst relative errors over `A`, `B`, `c` against the reference path, and the largest
/// number of squarings, over the operating points and both sampling times.
fn compare_with_expm(name: &str, model: &RigidBodyModel) -> (f64, u32) {
    let mut lin = model.linearizer();
    let (nx, nu) = (lin.nx(), lin.nu());
    let mut stages = LtvModel::zeros(nx, nu, 1).unwrap();
    let (mut worst, mut squarings) = (0.0f64, 0);
    for (x, u) in operating_points(model, 4) {
        let (q, qd) = model_urdf::deinterleave(&x);
        let reference = model
            .linearize(&q, &qd, &u, DerivativeMethod::Analytic)
            .unwrap();
        for dt in DTS {
            lin.linearize(&x, &u, dt, stages.stage_mut(0)).unwrap();
            // The continuous part is the reference's, bit for bit (the same code fills it).
            assert_eq!(lin.continuous_a(), &reference.a);
            assert_eq!(lin.continuous_b(), &reference.b);
            assert_eq!(lin.drift(), &reference.f0);
            let expected = reference.discretize(dt).unwrap();
            let got = stages.stage(0);
            let c_ref = DMatrix::from_column_slice(nx, 1, expected.c.as_slice());
            let c_got = DMatrix::from_column_slice(nx, 1, got.c.as_slice());
            let errors = [
                relative(got.a, &expected.a),
                relative(got.b, &expected.b),
                relative(&c_got, &c_ref),
            ];
            let err = errors.iter().copied().fold(0.0, f64::max);
            assert!(
                err < TOLERANCE,
                "{name} dt = {dt}: relative errors A, B, c = {errors:?}"
            );
            worst = worst.max(err);
            squarings = squarings.max(lin.last_scaling().unwrap().squarings);
        }
    }
    println!(
        "{name}: max relative error vs nalgebra expm {worst:.1e}, up to {squarings} squarings"
    );
    (worst, squarings)
}

fn real_arm(relative: &str) -> Option<RigidBodyModel> {
    erd::load(relative, &ChainOptions::default())
}

#[test]
fn matches_the_reference_path_on_the_rrbot() {
    compare_with_expm("rrbot", &rrbot());
}

#[test]
fn matches_the_reference_path_on_a_general_chain() {
    compare_with_expm("general_chain", &general_chain(0.3));
}

#[test]
fn matches_the_reference_path_on_real_arms() {
    for (urdf, min_squarings) in [(erd::UR5, 0), (erd::XARM7, 3), (erd::Z1, 1)] {
        let Some(model) = real_arm(urdf) else {
            return;
        };
        let (_, squarings) = compare_with_expm(urdf, &model);
        // The stiff arms exercise the scaling and squaring, not only the unscaled Padé.
        assert!(squarings >= min_squarings, "{urdf}: {squarings} squarings");
    }
}

/// Integrates the linearisation's own ODE `ẋ = f₀ + A_c (x − x₀) + B_c (u − u₀)` from `x₀`
/// over `dt` with `u₀` held, by RK4 at `steps` steps: an independent one-step prediction.
fn linear_rk4(a: &DMatrix<f64>, f0: &DVector<f64>, x0: &DVector<f64>, dt: f64) -> DVector<f64> {
    let steps = 4000;
    let h = dt / steps as f64;
    let rate = |x: &DVector<f64>| f0 + a * (x - x0);
    let mut x = x0.clone();
    for _ in 0..steps {
        let k1 = rate(&x);
        let k2 = rate(&(&x + &k1 * (h / 2.0)));
        let k3 = rate(&(&x + &k2 * (h / 2.0)));
        let k4 = rate(&(&x + &k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    x
}

fn check_one_step_prediction(name: &str, model: &RigidBodyModel) {
    let mut lin = model.linearizer();
    let mut stages = LtvModel::zeros(lin.nx(), lin.nu(), 1).unwrap();
    let mut worst = 0.0f64;
    for (x, u) in operating_points(model, 3) {
        for dt in DTS {
            lin.linearize(&x, &u, dt, stages.stage_mut(0)).unwrap();
            let s = stages.stage(0);
            let (xv, uv) = (DVector::from_row_slice(&x), DVector::from_row_slice(&u));
            let predicted = s.a * &xv + s.b * &uv + s.c;
            let integrated = linear_rk4(lin.continuous_a(), lin.drift(), &xv, dt);
            let step = (&integrated - &xv).abs().max();
            let err = (&predicted - &integrated).abs().max() / step;
            assert!(
                err < 1e-9,
                "{name} dt = {dt}: A x + B u + c is off the linear flow by {err:e} of the step"
            );
            worst = worst.max(err);
        }
    }
    println!("{name}: A x + B u + c vs RK4 of the linear flow, {worst:.1e} of the step");
}

#[test]
fn one_step_prediction_from_the_point_is_the_linear_flow() {
    check_one_step_prediction("rrbot", &rrbot());
    for urdf in [erd::UR5, erd::XARM7, erd::Z1] {
        let Some(model) = real_arm(urdf) else {
            return;
        };
        check_one_step_prediction(urdf, &model);
    }
}

/// The discretizer alone against `zoh_discretize` on identical input, across every degree
/// and into deep scaling (a stiff lag up to ‖A dt‖ = 10⁶).
#[test]
fn discretizer_matches_nalgebra_expm_at_every_degree() {
    let (nx, nu) = (3, 2);
    let base = DMatrix::from_row_slice(nx, nx, &[-1.0, 0.4, 0.1, -0.3, -2.0, 0.5, 0.2, -0.1, -3.0]);
    let b = DMatrix::from_row_slice(nx, nu, &[1.0, 0.0, 0.5, 2.0, 0.0, -1.0]);
    let c = DVector::from_row_slice(&[0.3, -9.81, 40.0]);
    let mut zoh = ZohDiscretizer::new(nx, nu);
    let mut stages = LtvModel::zeros(nx, nu, 1).unwrap();
    let mut degrees = Vec::new();
    for scale in [1e-4, 3e-3, 0.05, 0.2, 0.5, 1.5, 10.0, 100.0, 1e4, 1e6] {
        let a = &base * scale;
        let dt = 1.0;
        let scaling = zoh.discretize(&a, &b, &c, dt, stages.stage_mut(0)).unwrap();
        degrees.push(scaling.degree);
        let (ad, bd, cd) = zoh_discretize(&a, &b, &c, dt).unwrap();
        let s = stages.stage(0);
        let cd = DMatrix::from_column_slice(nx, 1, cd.as_slice());
        let got_c = DMatrix::from_column_slice(nx, 1, s.c.as_slice());
        let errors = [
            relative(s.a, &ad),
            relative(s.b, &bd),
            relative(&got_c, &cd),
        ];
        assert!(
            errors.iter().all(|e| *e < 1e-12),
            "‖A‖ scale {scale}: {scaling:?}, errors {errors:?}"
        );
    }
    for degree in [3, 5, 7, 9, 13] {
        assert!(
            degrees.contains(&degree),
            "degree {degree} untested: {degrees:?}"
        );
    }
}

#[test]
fn scaling_ignores_a_large_drift_column() {
    // A scalar lag with a huge constant input: the squarings follow ‖A dt‖ only, and the
    // result is still the closed form  c_d = (1 − e^{−λ dt}) c / λ.
    let (lambda, dt, drift) = (14_600.0, 0.01, 1e7);
    let mut zoh = ZohDiscretizer::new(1, 1);
    let mut stages = LtvModel::zeros(1, 1, 1).unwrap();
    let a = DMatrix::from_element(1, 1, -lambda);
    let scaling = zoh
        .discretize(
            &a,
            &DMatrix::from_element(1, 1, 1.0),
            &DVector::from_element(1, drift),
            dt,
            stages.stage_mut(0),
        )
        .unwrap();
    assert_eq!(scaling, ExpmScaling::for_norm(lambda * dt).unwrap());
    let exact = (1.0 - (-lambda * dt).exp()) * drift / lambda;
    let s = stages.stage(0);
    assert!(
        ((s.c[0] - exact) / exact).abs() < 1e-14,
        "{} vs {exact}",
        s.c[0]
    );
    assert!(s.a[(0, 0)].abs() < 1e-60);
}

#[test]
fn bad_input_is_a_typed_error_naming_the_argument() {
    let model = rrbot();
    let mut lin = model.linearizer();
    let mut stages = LtvModel::zeros(4, 2, 1).unwrap();
    let (x, u) = ([0.1, 0.0, 0.2, 0.0], [0.0, 0.0]);
    let mut call =
        |x: &[f64], u: &[f64], dt: f64| lin.linearize(x, u, dt, stages.stage_mut(0)).unwrap_err();
    assert!(matches!(
        call(&x[..3], &u, 0.01),
        ModelError::Shape {
            name: "x",
            rows: 3,
            ..
        }
    ));
    assert!(matches!(
        call(&x, &[0.0; 3], 0.01),
        ModelError::Shape {
            name: "u",
            rows: 3,
            ..
        }
    ));
    let mut bad = x;
    bad[2] = f64::NAN;
    assert_eq!(
        call(&bad, &u, 0.01),
        ModelError::NonFinite {
            name: "x",
            row: 2,
            col: 0
        }
    );
    assert_eq!(
        call(&x, &[0.0, f64::INFINITY], 0.01),
        ModelError::NonFinite {
            name: "u",
            row: 1,
            col: 0
        }
    );
    for dt in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        let e = call(&x, &u, dt);
        assert!(
            matches!(e, ModelError::Linearization { what } if what.contains("`dt`")),
            "dt = {dt}: {e}"
        );
    }
    // Storage of the wrong shape is named too.
    let mut wrong = LtvModel::zeros(3, 2, 1).unwrap();
    let e = lin.linearize(&x, &u, 0.01, wrong.stage_mut(0)).unwrap_err();
    assert!(matches!(e, ModelError::Shape { name: "out.a", .. }), "{e}");
    // And the linearizer still works afterwards.
    lin.linearize(&x, &u, 0.01, stages.stage_mut(0)).unwrap();
}

#[test]
fn discretizer_rejects_non_finite_and_absurd_input() {
    let mut zoh = ZohDiscretizer::new(2, 1);
    let mut stages = LtvModel::zeros(2, 1, 1).unwrap();
    let (b, c) = (DMatrix::from_element(2, 1, 1.0), DVector::zeros(2));
    let mut a = DMatrix::identity(2, 2);
    a[(1, 0)] = f64::NAN;
    let e = zoh
        .discretize(&a, &b, &c, 0.01, stages.stage_mut(0))
        .unwrap_err();
    assert_eq!(
        ModelError::from(e),
        ModelError::NonFinite {
            name: "A",
            row: 1,
            col: 0
        }
    );
    let huge = DMatrix::identity(2, 2) * 1e30;
    let e = zoh
        .discretize(&huge, &b, &c, 0.01, stages.stage_mut(0))
        .unwrap_err();
    assert!(e.to_string().contains("out of range"), "{e}");
    // e^{1000} overflows: refused, not returned as infinities.
    let big = DMatrix::identity(2, 2) * 1e5;
    let e = zoh
        .discretize(&big, &b, &c, 0.01, stages.stage_mut(0))
        .unwrap_err();
    assert!(e.to_string().contains("not finite"), "{e}");
}
