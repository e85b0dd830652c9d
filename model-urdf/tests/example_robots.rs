//! Real arms from PyPI `example-robot-data` (read from the installed package, never copied):
//! they load, and their dynamics are self-consistent where an independent computation is
//! cheap — M symmetric positive definite, ½ q̇ᵀ M q̇ equal to the kinetic energy summed body
//! by body, g = ∇V by central differences of the potential energy, ID − bias = M q̈,
//! FD ∘ ID = identity, analytic Jacobians against central differences. Panda's mimic finger
//! is checked against the same hand with the fingers locked; Talos against its tree.

use model_urdf::example_robots::{self as erd, installed, load};
use model_urdf::{Chain, ChainOptions, DerivativeMethod, RigidBodyModel, UrdfError};
use nalgebra::DMatrix;

/// Deterministic configurations inside the limits (a small LCG: no test randomness).
fn configurations(model: &RigidBodyModel, count: usize) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count)
        .map(|_| {
            let mut q = Vec::new();
            let (mut qd, mut qdd) = (Vec::new(), Vec::new());
            for j in &model.chain().joints {
                let (lo, hi) = (
                    j.limits.lower.unwrap_or(-3.0),
                    j.limits.upper.unwrap_or(3.0),
                );
                q.push(lo + (hi - lo) * (0.1 + 0.8 * uniform()));
                let scale = if j.kind.is_rotational() { 1.5 } else { 0.05 };
                qd.push(scale * (2.0 * uniform() - 1.0));
                qdd.push(scale * 3.0 * (2.0 * uniform() - 1.0));
            }
            (q, qd, qdd)
        })
        .collect()
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(1e-12)
}

/// The consistency checks named in the module docs, at several configurations.
fn check_consistent(model: &RigidBodyModel) {
    let n = model.dof();
    let mut ws = model.workspace();
    let mut m = DMatrix::zeros(n, n);
    let (mut g, mut tau, mut bias, mut back) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for (q, qd, qdd) in configurations(model, 5) {
        model.mass_matrix(&mut ws, &q, &mut m).unwrap();
        let scale = m.abs().max();
        assert!(
            (&m - m.transpose()).abs().max() <= 1e-12 * scale,
            "M not symmetric"
        );
        let eig = m.clone().symmetric_eigenvalues();
        assert!(eig.min() > 0.0, "M not positive definite: {eig}");

        let v = nalgebra::DVector::from_column_slice(&qd);
        let ke_m = 0.5 * v.dot(&(&m * &v));
        let ke = model.kinetic_energy(&mut ws, &q, &qd).unwrap();
        assert!(rel(ke, ke_m, ke) < 1e-10, "KE {ke} vs ½q̇ᵀMq̇ {ke_m}");

        model.gravity_torques(&mut ws, &q, &mut g).unwrap();
        let gscale = g.iter().fold(1.0_f64, |a, x| a.max(x.abs()));
        for i in 0..n {
            let h = 1e-6;
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[i] += h;
            qm[i] -= h;
            let dv = (model.potential_energy(&mut ws, &qp).unwrap()
                - model.potential_energy(&mut ws, &qm).unwrap())
                / (2.0 * h);
            assert!(
                rel(g[i], dv, gscale) < 1e-7,
                "g[{i}] = {} vs ∂V/∂q = {dv}",
                g[i]
            );
        }

        model
            .inverse_dynamics(&mut ws, &q, &qd, &qdd, &mut tau)
            .unwrap();
        model.bias_torques(&mut ws, &q, &qd, &mut bias).unwrap();
        let mq = &m * nalgebra::DVector::from_column_slice(&qdd);
        let tscale = tau.iter().fold(1.0_f64, |a, x| a.max(x.abs()));
        for i in 0..n {
            assert!(
                rel(tau[i] - bias[i], mq[i], tscale) < 1e-10,
                "ID − h ≠ M q̈ at {i}"
            );
        }
        model
            .forward_dynamics(&mut ws, &q, &qd, &tau, &mut back)
            .unwrap();
        let err = back
            .iter()
            .zip(&qdd)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-7, "FD(ID(q̈)) − q̈ = {err}");

        let u = tau.clone();
        let an = model
            .linearize(&q, &qd, &u, DerivativeMethod::Analytic)
            .unwrap();
        let cd = model
            .linearize(&q, &qd, &u, DerivativeMethod::central_difference())
            .unwrap();
        let da = (&an.a - &cd.a).abs().max() / an.a.abs().max();
        let db = (&an.b - &cd.b).abs().max() / an.b.abs().max();
        assert!(
            da < 1e-5 && db < 1e-5,
            "analytic vs central differences: A {da:e}, B {db:e}"
        );
    }
}

#[test]
fn serial_arms_load_and_are_consistent() {
    for (urdf, dof, first) in [
        (erd::UR5, 6, "shoulder_pan_joint"),
        (erd::XARM7, 7, "joint1"),
        (erd::KINOVA, 6, "j2s6s200_joint_1"),
        (erd::Z1, 7, "joint1"),
    ] {
        let Some(model) = load(urdf, &ChainOptions::default()) else {
            return;
        };
        assert_eq!(model.dof(), dof, "{urdf}");
        assert_eq!(model.chain().joint_names()[0], first);
        assert!(model.chain().mimics.is_empty());
        assert_eq!(model.chain().effort_limits().unwrap().len(), dof);
        check_consistent(&model);
    }
}

#[test]
fn xarm7_last_joint_is_stiffly_damped() {
    // The integrator's stiff case (the time-varying models' case): damping 2 N m s/rad on ~1e-4 kg m².
    let Some(model) = load(erd::XARM7, &ChainOptions::default()) else {
        return;
    };
    let mut ws = model.workspace();
    let n = model.dof();
    let mut minv = DMatrix::zeros(n, n);
    let q = model.chain().mid_range();
    model.inverse_mass_matrix(&mut ws, &q, &mut minv).unwrap();
    let rate = model.joint_damping(n - 1) * minv[(n - 1, n - 1)];
    assert!(
        (5_000.0..50_000.0).contains(&rate),
        "damping rate {rate} 1/s"
    );
}

#[test]
fn panda_loads_with_its_mimic_finger() {
    let Some(model) = load(erd::PANDA, &ChainOptions::default()) else {
        return;
    };
    let chain = model.chain();
    assert_eq!(model.dof(), 8, "7 arm joints and finger 1");
    assert_eq!(chain.joint_names()[7], "panda_finger_joint1");
    assert_eq!(chain.mimics.len(), 1);
    assert_eq!(chain.mimics[0].joint.name, "panda_finger_joint2");
    assert_eq!(chain.mimics[0].leader, 7);
    assert_eq!(model.body_count(), 9);
    check_consistent(&model);
    // The fingers translate: their joint-space inertia is their mass, m_left + m_right
    // (k = 1, so k² = 1), whatever the arm does.
    let mut ws = model.workspace();
    let mut m = DMatrix::zeros(8, 8);
    let q = [0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.7, 0.02];
    model.mass_matrix(&mut ws, &q, &mut m).unwrap();
    assert!(
        (m[(7, 7)] - 0.03).abs() < 1e-12,
        "finger inertia {}",
        m[(7, 7)]
    );
    // The damping of both fingers acts on the leader.
    assert!((model.joint_damping(7) - 0.6).abs() < 1e-12);
}

#[test]
fn panda_mimic_matches_the_hand_locked_in_the_same_configuration() {
    // At a given finger opening the arm's gravity torques and inertia are those of the
    // hand with both fingers rigid at that opening: an independent construction of the same
    // mass distribution (fixed joints folded at parse time).
    let opening = 0.031;
    let Some(mimic) = load(erd::PANDA, &ChainOptions::default()) else {
        return;
    };
    let locked = ChainOptions::default()
        .with_locked("panda_finger_joint1", opening)
        .with_locked("panda_finger_joint2", opening);
    let locked = load(erd::PANDA, &locked).unwrap();
    assert_eq!(locked.dof(), 7);
    let arm = [0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.7];
    let mut q = arm.to_vec();
    q.push(opening);
    let (mut g8, mut g7) = (vec![0.0; 8], vec![0.0; 7]);
    mimic
        .gravity_torques(&mut mimic.workspace(), &q, &mut g8)
        .unwrap();
    locked
        .gravity_torques(&mut locked.workspace(), &arm, &mut g7)
        .unwrap();
    let (mut m8, mut m7) = (DMatrix::zeros(8, 8), DMatrix::zeros(7, 7));
    mimic
        .mass_matrix(&mut mimic.workspace(), &q, &mut m8)
        .unwrap();
    locked
        .mass_matrix(&mut locked.workspace(), &arm, &mut m7)
        .unwrap();
    for i in 0..7 {
        assert!(
            (g8[i] - g7[i]).abs() < 1e-12,
            "g[{i}]: {} vs {}",
            g8[i],
            g7[i]
        );
        for j in 0..7 {
            assert!((m8[(i, j)] - m7[(i, j)]).abs() < 1e-12, "M[{i},{j}]");
        }
    }
    // The two fingers move in opposite directions along y of the hand: their momenta cancel,
    // so in the plane they slide in, gravity does no net work: g on the finger is the
    // difference of two equal weights' projections, zero.
    assert!(g8[7].abs() < 1e-9, "finger gravity {}", g8[7]);
}

#[test]
fn talos_left_arm_through_tip_link() {
    let options = ChainOptions::default().with_tip_link("arm_left_7_link");
    let Some(model) = load(erd::TALOS_REDUCED, &options) else {
        return;
    };
    let names = model.chain().joint_names();
    assert_eq!(names.len(), 9, "{names:?}");
    assert_eq!(
        &names[..3],
        ["torso_1_joint", "torso_2_joint", "arm_left_1_joint"]
    );
    assert_eq!(names[8], "arm_left_7_joint");
    check_consistent(&model);
    // Without a tip link the humanoid is a tree: a typed error that says what to do.
    let path = installed(erd::TALOS_REDUCED).unwrap();
    let e = Chain::from_urdf_file(&path).unwrap_err();
    assert!(matches!(e, UrdfError::Branch { .. }), "{e}");
    assert!(e.to_string().contains("tip_link"), "{e}");
}

#[test]
fn talos_gripper_mimics_nest_and_reverse() {
    // The full Talos' left gripper: one motor joint and six mimics (k = ±1, one hanging from
    // another), on the chain to the gripper's motor link.
    let options = ChainOptions::default().with_tip_link("gripper_left_motor_double_link");
    let Some(model) = load(erd::TALOS_FULL, &options) else {
        return;
    };
    assert_eq!(model.dof(), 10);
    assert_eq!(model.chain().joint_names()[9], "gripper_left_joint");
    assert_eq!(model.chain().mimics.len(), 6);
    assert!(model.chain().mimics.iter().all(|m| m.leader == 9));
    check_consistent(&model);
}

#[test]
fn unknown_tip_link_is_named() {
    let Some(path) = installed(erd::UR5) else {
        return;
    };
    let e = Chain::from_urdf_file_with(&path, &ChainOptions::default().with_tip_link("hand"))
        .unwrap_err();
    assert_eq!(
        e,
        UrdfError::UnknownTipLink {
            link: "hand".into(),
            robot: "ur5".into()
        }
    );
}
