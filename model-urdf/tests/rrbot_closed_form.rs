//! RRBot dynamics against the textbook double-pendulum closed forms.

mod common;
use common::*;
use nalgebra::DMatrix;

const CONFIGS: [[f64; 2]; 6] = [
    [0.0, 0.0],
    [0.3, -0.7],
    [std::f64::consts::FRAC_PI_2, 0.0],
    [-1.2, 2.5],
    [3.0, -3.0],
    [2.1, 0.4],
];

#[test]
fn chain_has_the_two_joints_in_order() {
    let model = rrbot();
    assert_eq!(model.chain().joint_names(), ["joint1", "joint2"]);
    let j1 = model.chain().joint("joint1").unwrap();
    assert_eq!(j1.limits.effort, Some(3.0));
    assert_eq!(j1.limits.velocity, Some(5.0));
    // ±3.14159 as written in the URDF (just inside ±π).
    #[allow(clippy::approx_constant)]
    let limit = 3.14159;
    assert_eq!(j1.limits.lower, Some(-limit));
    assert_eq!(j1.dynamics.damping, DAMPING);
}

#[test]
fn mass_matrix_matches_closed_form() {
    let model = rrbot();
    let mut ws = model.workspace();
    let mut m = DMatrix::zeros(2, 2);
    for q in CONFIGS {
        model.mass_matrix(&mut ws, &q, &mut m).unwrap();
        let expected = closed_form_mass(q);
        for r in 0..2 {
            for c in 0..2 {
                assert!(
                    (m[(r, c)] - expected[r][c]).abs() < 1e-12,
                    "M[{r}{c}] at {q:?}: {} vs {}",
                    m[(r, c)],
                    expected[r][c]
                );
            }
        }
    }
}

#[test]
fn inverse_mass_matrix_inverts_the_closed_form() {
    let model = rrbot();
    let mut ws = model.workspace();
    let mut minv = DMatrix::zeros(2, 2);
    for q in CONFIGS {
        model.inverse_mass_matrix(&mut ws, &q, &mut minv).unwrap();
        let m = closed_form_mass(q);
        let m = DMatrix::from_row_slice(2, 2, &[m[0][0], m[0][1], m[1][0], m[1][1]]);
        let err = (&m * &minv - DMatrix::<f64>::identity(2, 2)).abs().max();
        assert!(err < 1e-12, "M·M⁻¹ − I at {q:?}: {err:e}");
        assert!((minv[(0, 1)] - minv[(1, 0)]).abs() < 1e-14, "not symmetric");
    }
}

#[test]
fn gravity_matches_closed_form() {
    let model = rrbot();
    let mut ws = model.workspace();
    let mut g = [0.0; 2];
    for q in CONFIGS {
        model.gravity_torques(&mut ws, &q, &mut g).unwrap();
        let expected = closed_form_gravity(q);
        for i in 0..2 {
            assert!(
                (g[i] - expected[i]).abs() < 1e-12,
                "g at {q:?}: {g:?} vs {expected:?}"
            );
        }
    }
}

#[test]
fn horizontal_arm_needs_17_7_newton_metres_on_joint_1() {
    let model = rrbot();
    let mut ws = model.workspace();
    let mut g = [0.0; 2];
    model
        .gravity_torques(&mut ws, &[std::f64::consts::FRAC_PI_2, 0.0], &mut g)
        .unwrap();
    // Tilted towards +x, gravity pulls the arm further along +q1: holding it takes a
    // negative effort of 9.81 (1·0.45 + 1·(0.9 + 0.45)) = 17.658 N m.
    assert!((g[0] + 9.81 * (0.45 + 1.35)).abs() < 1e-12, "{g:?}");
    assert!((g[0].abs() - 17.658).abs() < 1e-9);
    assert!((g[1] + 9.81 * 0.45).abs() < 1e-12);
    // Upright: nothing to hold.
    model.gravity_torques(&mut ws, &[0.0, 0.0], &mut g).unwrap();
    assert!(g[0].abs() < 1e-15 && g[1].abs() < 1e-15);
}

#[test]
fn coriolis_and_damping_match_closed_form() {
    let model = rrbot();
    let mut ws = model.workspace();
    let mut c = [0.0; 2];
    let mut tau = [0.0; 2];
    for (k, q) in CONFIGS.iter().enumerate() {
        let qd = [0.7 - 0.3 * k as f64, -1.1 + 0.5 * k as f64];
        model.coriolis_torques(&mut ws, q, &qd, &mut c).unwrap();
        let expected = closed_form_coriolis(*q, qd);
        for i in 0..2 {
            assert!(
                (c[i] - expected[i]).abs() < 1e-12,
                "C qd at {q:?}: {c:?} vs {expected:?}"
            );
        }
        // Full inverse dynamics: M qdd + C qd + g + D qd.
        let qdd = [0.4, -0.9];
        model
            .inverse_dynamics(&mut ws, q, &qd, &qdd, &mut tau)
            .unwrap();
        let m = closed_form_mass(*q);
        let g = closed_form_gravity(*q);
        for i in 0..2 {
            let e = m[i][0] * qdd[0] + m[i][1] * qdd[1] + expected[i] + g[i] + DAMPING * qd[i];
            assert!((tau[i] - e).abs() < 1e-12);
        }
    }
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    let model = rrbot();
    let mut ws = model.workspace();
    let (q, qd, qdd) = ([0.3, -1.0], [0.5, 2.0], [-1.5, 3.0]);
    let mut tau = [0.0; 2];
    model
        .inverse_dynamics(&mut ws, &q, &qd, &qdd, &mut tau)
        .unwrap();
    let mut back = [0.0; 2];
    model
        .forward_dynamics(&mut ws, &q, &qd, &tau, &mut back)
        .unwrap();
    for i in 0..2 {
        assert!((back[i] - qdd[i]).abs() < 1e-11);
    }
}
