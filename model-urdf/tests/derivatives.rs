//! Analytic derivatives (tangent RNEA) against central finite differences.

mod common;
use common::*;
use model_urdf::{DerivativeMethod, RigidBodyModel};
use nalgebra::DMatrix;
use proptest::prelude::*;

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.abs().max()
}

/// ∂τ/∂q and ∂τ/∂q̇ of the inverse dynamics against central differences of it.
fn check_id_derivatives(model: &RigidBodyModel, q: &[f64], qd: &[f64], qdd: &[f64]) {
    let n = model.dof();
    let mut ws = model.workspace();
    let mut dq = DMatrix::zeros(n, n);
    let mut dqd = DMatrix::zeros(n, n);
    model
        .inverse_dynamics_derivatives(&mut ws, q, qd, qdd, &mut dq, &mut dqd)
        .unwrap();
    let h = 1e-6;
    let mut tp = vec![0.0; n];
    let mut tm = vec![0.0; n];
    for j in 0..n {
        for (which, analytic) in [(0, &dq), (1, &dqd)] {
            let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
            let (mut vp, mut vm) = (qd.to_vec(), qd.to_vec());
            if which == 0 {
                qp[j] += h;
                qm[j] -= h;
            } else {
                vp[j] += h;
                vm[j] -= h;
            }
            model
                .inverse_dynamics(&mut ws, &qp, &vp, qdd, &mut tp)
                .unwrap();
            model
                .inverse_dynamics(&mut ws, &qm, &vm, qdd, &mut tm)
                .unwrap();
            for i in 0..n {
                let fd = (tp[i] - tm[i]) / (2.0 * h);
                let scale = 1.0 + fd.abs();
                assert!(
                    (analytic[(i, j)] - fd).abs() < 1e-6 * scale,
                    "d tau_{i}/d {}_{j}: analytic {} vs fd {fd}",
                    ["q", "qd"][which],
                    analytic[(i, j)]
                );
            }
        }
    }
}

#[test]
fn rrbot_inverse_dynamics_derivatives_match_finite_differences() {
    let model = rrbot();
    for (q, qd, qdd) in [
        ([0.0, 0.0], [0.0, 0.0], [0.0, 0.0]),
        ([0.3, -0.7], [1.0, -2.0], [0.5, 0.3]),
        ([2.5, 1.2], [-3.0, 4.0], [-2.0, 1.0]),
    ] {
        check_id_derivatives(&model, &q, &qd, &qdd);
    }
}

#[test]
fn rrbot_gravity_jacobian_matches_closed_form() {
    // ∂g/∂q from the closed form g(q) of the double pendulum, at rest.
    let model = rrbot();
    let mut ws = model.workspace();
    let mut dq = DMatrix::zeros(2, 2);
    let mut dqd = DMatrix::zeros(2, 2);
    let q = [0.4, -1.1];
    model
        .inverse_dynamics_derivatives(&mut ws, &q, &[0.0, 0.0], &[0.0, 0.0], &mut dq, &mut dqd)
        .unwrap();
    let (c1, c12) = (q[0].cos(), (q[0] + q[1]).cos());
    let a = (M1 * LC1 + M2 * L1) * G;
    let b = M2 * LC2 * G;
    let expected = [[-a * c1 - b * c12, -b * c12], [-b * c12, -b * c12]];
    for i in 0..2 {
        for j in 0..2 {
            assert!((dq[(i, j)] - expected[i][j]).abs() < 1e-12);
        }
    }
    // At rest only the damping remains in ∂τ/∂q̇.
    assert!(
        (&dqd - DMatrix::from_diagonal_element(2, 2, DAMPING))
            .abs()
            .max()
            < 1e-12
    );
}

#[test]
fn linearisations_agree_between_methods() {
    for model in [rrbot(), general_chain(0.3)] {
        let n = model.dof();
        let q: Vec<f64> = (0..n).map(|i| 0.3 - 0.25 * i as f64).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.8 - 0.6 * i as f64).collect();
        let u: Vec<f64> = (0..n).map(|i| 0.5 + 0.2 * i as f64).collect();
        let an = model
            .linearize(&q, &qd, &u, DerivativeMethod::Analytic)
            .unwrap();
        let fd = model
            .linearize(&q, &qd, &u, DerivativeMethod::central_difference())
            .unwrap();
        let da = max_abs(&(&an.a - &fd.a)) / max_abs(&an.a);
        let db = max_abs(&(&an.b - &fd.b)) / max_abs(&an.b);
        assert!(
            da < 1e-8 && db < 1e-8,
            "relative differences A {da:e}, B {db:e}"
        );
        assert_eq!(an.f0, fd.f0);
    }
}

#[test]
fn upright_rrbot_linearisation_has_the_expected_structure() {
    let model = rrbot();
    let lin = model
        .linearize_static_hold(&[0.0, 0.0], DerivativeMethod::Analytic)
        .unwrap();
    // Equilibrium: no drift, no hold effort, no affine term.
    assert!(lin.f0.norm() < 1e-15);
    assert!(lin.u0.norm() < 1e-15);
    assert!(lin.affine_term().norm() < 1e-15);
    // Interleaved: row 2i is q̇ᵢ.
    for i in 0..2 {
        for j in 0..4 {
            assert_eq!(lin.a[(2 * i, j)], if j == 2 * i + 1 { 1.0 } else { 0.0 });
        }
        assert_eq!(lin.b.row(2 * i).norm(), 0.0);
    }
    // A(q̈ rows) = −M⁻¹ [∂g/∂q | D], B = M⁻¹, checked with the closed forms.
    let m = closed_form_mass([0.0, 0.0]);
    let mm = nalgebra::Matrix2::new(m[0][0], m[0][1], m[1][0], m[1][1]);
    let minv = mm.try_inverse().unwrap();
    let a = (M1 * LC1 + M2 * L1) * G;
    let b = M2 * LC2 * G;
    let dg = nalgebra::Matrix2::new(-a - b, -b, -b, -b);
    let aq = -minv * dg;
    let av = -minv * DAMPING;
    for i in 0..2 {
        for j in 0..2 {
            assert!((lin.a[(2 * i + 1, 2 * j)] - aq[(i, j)]).abs() < 1e-12);
            assert!((lin.a[(2 * i + 1, 2 * j + 1)] - av[(i, j)]).abs() < 1e-12);
            assert!((lin.b[(2 * i + 1, j)] - minv[(i, j)]).abs() < 1e-12);
        }
    }
    // The inverted pendulum is unstable: A has an eigenvalue with positive real part.
    let eig = lin.a.complex_eigenvalues();
    assert!(eig.iter().any(|e| e.re > 1.0), "{eig:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    #[test]
    fn general_chain_derivatives_match_finite_differences(
        p in prop::array::uniform8(-0.8f64..0.8),
        q in prop::array::uniform3(-3.0f64..3.0),
        qd in prop::array::uniform3(-2.0f64..2.0),
        qdd in prop::array::uniform3(-3.0f64..3.0),
    ) {
        let q = [q[0], 0.1 * q[1], q[2]];
        let model = RigidBodyModel::from_urdf_str(&general_chain_urdf(&p, 0.2)).unwrap();
        check_id_derivatives(&model, &q, &qd, &qdd);
    }

    #[test]
    fn smoothed_coulomb_friction_derivatives_match(
        qd in prop::array::uniform2(-0.3f64..0.3),
    ) {
        let mut chain = model_urdf::Chain::from_urdf_str(RRBOT_URDF).unwrap();
        for j in &mut chain.joints {
            j.dynamics.friction = 0.4;
        }
        let model = RigidBodyModel::new(chain)
            .with_coulomb_friction(model_urdf::CoulombFriction::Smooth { velocity_scale: 0.1 })
            .unwrap();
        check_id_derivatives(&model, &[0.2, -0.4], &qd, &[0.1, 0.1]);
    }
}
