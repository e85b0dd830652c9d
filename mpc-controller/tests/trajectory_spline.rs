//! The segment polynomials against independent references: the boundary-value problem
//! solved as a linear system (nalgebra's LU on the monomial basis), the ends' conditions, the
//! continuity across knots, and cases from joint_trajectory_controller's own tests
//! (`test_trajectory.cpp`: `interpolation_pos_vel`, `interpolation_pos_vel_accel`).

use mpc_controller::trajectory::spline::{interpolate, Knot, Sample};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// The coefficients of the polynomial of degree `2m − 1` matching the first `m` derivatives
/// (0..m) at both ends of `[0, t]`, solved from the monomial basis.
fn reference_coefficients(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    let m = a.len();
    let n = 2 * m;
    let mut mat = DMatrix::zeros(n, n);
    let mut rhs = DVector::zeros(n);
    // d-th derivative of s^i at s: i!/(i−d)! s^(i−d)
    let deriv = |i: usize, d: usize, s: f64| -> f64 {
        if i < d {
            return 0.0;
        }
        let f: f64 = ((i - d + 1)..=i).map(|k| k as f64).product();
        f * s.powi((i - d) as i32)
    };
    for d in 0..m {
        for i in 0..n {
            mat[(d, i)] = deriv(i, d, 0.0);
            mat[(m + d, i)] = deriv(i, d, t);
        }
        rhs[d] = a[d];
        rhs[m + d] = b[d];
    }
    mat.lu()
        .solve(&rhs)
        .expect("regular")
        .iter()
        .copied()
        .collect()
}

fn evaluate(c: &[f64], s: f64) -> Sample {
    let q = c
        .iter()
        .enumerate()
        .map(|(i, ci)| ci * s.powi(i as i32))
        .sum();
    let v = (1..c.len())
        .map(|i| i as f64 * c[i] * s.powi(i as i32 - 1))
        .sum();
    let a = (2..c.len())
        .map(|i| (i * (i - 1)) as f64 * c[i] * s.powi(i as i32 - 2))
        .sum();
    Sample { q, v, a }
}

fn close(x: f64, y: f64, tol: f64) -> bool {
    (x - y).abs() <= tol * (1.0 + x.abs().max(y.abs()))
}

fn knot(q: f64, v: Option<f64>, a: Option<f64>) -> Knot {
    Knot { q, v, a }
}

#[test]
fn joint_trajectory_controllers_cubic_case() {
    // x³ − 2x on [0, 2] (the segment from 1 s to 3 s)
    let (a, b) = (
        knot(0.0, Some(-2.0), None),
        knot(4.0, Some(10.0), Some(0.0)),
    );
    let s = interpolate(a, b, 2.0, 0.0);
    assert!(close(s.q, 0.0, 1e-12) && close(s.v, -2.0, 1e-12) && close(s.a, 0.0, 1e-12));
    let s = interpolate(a, b, 2.0, 2f64.sqrt());
    assert!(close(s.q, 0.0, 1e-12), "{s:?}");
    assert!(
        close(s.v, 4.0, 1e-12) && close(s.a, 6.0 * 2f64.sqrt(), 1e-12),
        "{s:?}"
    );
    let s = interpolate(a, b, 2.0, 2.0);
    assert!(close(s.q, 4.0, 1e-12) && close(s.v, 10.0, 1e-12) && close(s.a, 12.0, 1e-12));
}

#[test]
fn joint_trajectory_controllers_quintic_case() {
    // x(x−1)(x−2)(x−3)(x−4) on [0, 2]
    let (a, b) = (
        knot(0.0, Some(24.0), Some(-100.0)),
        knot(0.0, Some(4.0), Some(0.0)),
    );
    let s = interpolate(a, b, 2.0, 0.0);
    assert!(close(s.q, 0.0, 1e-12) && close(s.v, 24.0, 1e-12) && close(s.a, -100.0, 1e-12));
    let s = interpolate(a, b, 2.0, 1.0);
    assert!(
        close(s.q, 0.0, 1e-12) && close(s.v, -6.0, 1e-12) && close(s.a, 10.0, 1e-12),
        "{s:?}"
    );
    let s = interpolate(a, b, 2.0, 2.0);
    assert!(close(s.q, 0.0, 1e-12) && close(s.v, 4.0, 1e-12) && close(s.a, 0.0, 1e-12));
}

#[test]
fn the_degree_follows_the_derivatives_both_ends_give() {
    // velocities at one end only: linear
    let s = interpolate(knot(1.0, Some(5.0), None), knot(3.0, None, None), 2.0, 0.5);
    assert_eq!(
        s,
        Sample {
            q: 1.5,
            v: 1.0,
            a: 0.0
        }
    );
    // accelerations at one end only: cubic (x³ − 2x again)
    let s = interpolate(
        knot(0.0, Some(-2.0), Some(7.0)),
        knot(4.0, Some(10.0), None),
        2.0,
        2f64.sqrt(),
    );
    assert!(close(s.q, 0.0, 1e-12) && close(s.v, 4.0, 1e-12));
    // outside the segment: clamped, linear
    let (a, b) = (knot(0.0, Some(-2.0), None), knot(4.0, Some(10.0), None));
    assert_eq!(
        interpolate(a, b, 2.0, 3.0),
        Sample {
            q: 4.0,
            v: 2.0,
            a: 0.0
        }
    );
    assert_eq!(
        interpolate(a, b, 2.0, -1.0),
        Sample {
            q: 0.0,
            v: 2.0,
            a: 0.0
        }
    );
    // a segment of no duration is its start
    assert_eq!(interpolate(a, b, 0.0, 0.0).q, 0.0);
}

proptest! {
    /// Cubic and quintic against the linear system's solution inside the segment, and the
    /// given derivatives at both ends.
    #[test]
    fn splines_solve_their_boundary_value_problem(
        q0 in -3.0..3.0f64, q1 in -3.0..3.0f64,
        v0 in -5.0..5.0f64, v1 in -5.0..5.0f64,
        a0 in -20.0..20.0f64, a1 in -20.0..20.0f64,
        t in 0.01..5.0f64, frac in 0.0..=1.0f64,
    ) {
        let s = frac * t;
        let cubic = interpolate(knot(q0, Some(v0), None), knot(q1, Some(v1), None), t, s);
        let c = reference_coefficients(&[q0, v0], &[q1, v1], t);
        let r = evaluate(&c, s);
        prop_assert!(close(cubic.q, r.q, 1e-8) && close(cubic.v, r.v, 1e-8) && close(cubic.a, r.a, 1e-7),
            "cubic {cubic:?} reference {r:?}");
        let quintic = interpolate(knot(q0, Some(v0), Some(a0)), knot(q1, Some(v1), Some(a1)), t, s);
        let c = reference_coefficients(&[q0, v0, a0], &[q1, v1, a1], t);
        let r = evaluate(&c, s);
        prop_assert!(close(quintic.q, r.q, 1e-7) && close(quintic.v, r.v, 1e-7) && close(quintic.a, r.a, 1e-6),
            "quintic {quintic:?} reference {r:?}");
        for (end, k) in [(0.0, (q0, v0, a0)), (t, (q1, v1, a1))] {
            let e = interpolate(knot(q0, Some(v0), Some(a0)), knot(q1, Some(v1), Some(a1)), t, end);
            prop_assert!(close(e.q, k.0, 1e-9) && close(e.v, k.1, 1e-8) && close(e.a, k.2, 1e-7),
                "end {end}: {e:?} vs {k:?}");
            let e = interpolate(knot(q0, Some(v0), None), knot(q1, Some(v1), None), t, end);
            prop_assert!(close(e.q, k.0, 1e-9) && close(e.v, k.1, 1e-8));
        }
        let lin = interpolate(knot(q0, None, None), knot(q1, None, None), t, s);
        prop_assert!(close(lin.q, q0 + (q1 - q0) * frac, 1e-12) && close(lin.v, (q1 - q0) / t, 1e-12));
    }
}
