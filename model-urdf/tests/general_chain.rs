//! Consistency of the dynamics of a general 3-D chain (tilted axes, a prismatic joint, rotated
//! inertials, a fixed link folded in): each quantity against an independent route to it.

mod common;
use common::*;
use model_urdf::RigidBodyModel;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// `M e_j = ID(q, 0, e_j) − ID(q, 0, 0)`: CRBA agrees with RNEA column by column; `M` is
/// symmetric positive definite; `½ q̇ᵀ M q̇` is the kinetic energy summed over bodies.
fn check_mass_matrix(model: &RigidBodyModel, q: &[f64], qd: &[f64]) {
    let n = model.dof();
    let mut ws = model.workspace();
    let mut m = DMatrix::zeros(n, n);
    model.mass_matrix(&mut ws, q, &mut m).unwrap();
    let zero = vec![0.0; n];
    let mut base = vec![0.0; n];
    model
        .inverse_dynamics(&mut ws, q, &zero, &zero, &mut base)
        .unwrap();
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        let mut tau = vec![0.0; n];
        model
            .inverse_dynamics(&mut ws, q, &zero, &e, &mut tau)
            .unwrap();
        for i in 0..n {
            assert!((tau[i] - base[i] - m[(i, j)]).abs() < 1e-12);
        }
    }
    assert!((&m - m.transpose()).abs().max() < 1e-14);
    assert!(m.clone().cholesky().is_some());
    let qdv = DVector::from_column_slice(qd);
    let ke = 0.5 * (qdv.transpose() * &m * &qdv)[(0, 0)];
    assert!((model.kinetic_energy(&mut ws, q, qd).unwrap() - ke).abs() < 1e-12);
}

/// `g(q) = ∂V/∂q`, with `V` computed from forward kinematics of the centres of mass.
fn check_gravity_is_potential_gradient(model: &RigidBodyModel, q: &[f64]) {
    let n = model.dof();
    let mut ws = model.workspace();
    let mut g = vec![0.0; n];
    model.gravity_torques(&mut ws, q, &mut g).unwrap();
    let h = 1e-6;
    for j in 0..n {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[j] += h;
        qm[j] -= h;
        let dv = (model.potential_energy(&mut ws, &qp).unwrap()
            - model.potential_energy(&mut ws, &qm).unwrap())
            / (2.0 * h);
        assert!(
            (g[j] - dv).abs() < 1e-7,
            "g[{j}] = {} vs dV/dq = {dv}",
            g[j]
        );
    }
}

#[test]
fn general_chain_has_three_joints_and_folds_the_sensor() {
    let model = general_chain(0.0);
    assert_eq!(model.chain().joint_names(), ["j1", "j2", "j3"]);
    let l2 = &model.chain().joints[1].body;
    // l2 (0.9 + 0.5·0.05 kg) plus the fixed sensor link (0.4 kg).
    assert!((l2.mass - (0.925 + 0.4)).abs() < 1e-12);
}

#[test]
fn folding_a_fixed_link_equals_merging_it_by_hand() {
    // A link with a point-like fixed child at 0.3 m equals one link whose inertial is the
    // combination, written out with the parallel-axis theorem.
    let with_fixed = r#"<robot name="a">
      <link name="base"/>
      <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
        <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <link name="arm"><inertial><origin xyz="0 0 0.1"/><mass value="2"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
      <joint name="f" type="fixed"><parent link="arm"/><child link="tip"/>
        <origin xyz="0 0 0.4" rpy="0 1.5707963267948966 0"/></joint>
      <link name="tip"><inertial><origin xyz="0 0 0"/><mass value="1"/>
        <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/></inertial></link>
    </robot>"#;
    // Combined: m = 3, COM z = (2·0.1 + 1·0.4)/3 = 0.2. About y: 0.01 + 2·0.1² + 0.003
    // + 1·0.2² = 0.073; the tip's x and z axes swap under the 90° pitch (about x:
    // 0.01 + 0.02 + 0.004 + 0.04 = 0.074; about z: 0.01 + 0.002).
    let merged = r#"<robot name="b">
      <link name="base"/>
      <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
        <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <link name="arm"><inertial><origin xyz="0 0 0.2"/><mass value="3"/>
        <inertia ixx="0.074" ixy="0" ixz="0" iyy="0.073" iyz="0" izz="0.012"/></inertial></link>
    </robot>"#;
    let a = RigidBodyModel::from_urdf_str(with_fixed).unwrap();
    let b = RigidBodyModel::from_urdf_str(merged).unwrap();
    let (ba, bb) = (&a.chain().joints[0].body, &b.chain().joints[0].body);
    assert!((ba.mass - bb.mass).abs() < 1e-12);
    assert!((ba.com - bb.com).norm() < 1e-12);
    assert!((ba.inertia_com - bb.inertia_com).abs().max() < 1e-12);
}

#[test]
fn general_chain_mass_matrix_and_gravity_are_consistent() {
    let model = general_chain(0.2);
    for (q, qd) in [
        ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        ([0.4, -0.2, 1.3], [0.5, -0.3, 1.2]),
        ([-1.5, 0.35, -2.8], [-1.0, 0.2, 3.0]),
    ] {
        check_mass_matrix(&model, &q, &qd);
        check_gravity_is_potential_gradient(&model, &q);
    }
}

#[test]
fn gravity_can_point_anywhere() {
    // Turning gravity around flips g(q); no gravity, no torque.
    let down = general_chain(0.0);
    let up = general_chain(0.0).with_gravity([0.0, 0.0, 9.81]).unwrap();
    let none = general_chain(0.0).with_gravity([0.0, 0.0, 0.0]).unwrap();
    let q = [0.3, 0.1, -0.7];
    let (mut gd, mut gu, mut g0) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    down.gravity_torques(&mut down.workspace(), &q, &mut gd)
        .unwrap();
    up.gravity_torques(&mut up.workspace(), &q, &mut gu)
        .unwrap();
    none.gravity_torques(&mut none.workspace(), &q, &mut g0)
        .unwrap();
    for i in 0..3 {
        assert!((gd[i] + gu[i]).abs() < 1e-12);
        assert!(g0[i].abs() < 1e-15);
        assert!(gd[i].abs() > 1e-3);
    }
    assert!(down.with_gravity([f64::NAN, 0.0, 0.0]).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn random_chains_are_consistent(
        p in prop::array::uniform8(-0.8f64..0.8),
        q in prop::array::uniform3(-3.0f64..3.0),
        qd in prop::array::uniform3(-2.0f64..2.0),
    ) {
        let q = [q[0], 0.4 * q[1] / 3.0, q[2]];
        let model = RigidBodyModel::from_urdf_str(&general_chain_urdf(&p, 0.1)).unwrap();
        check_mass_matrix(&model, &q, &qd);
        check_gravity_is_potential_gradient(&model, &q);
    }
}

#[test]
fn inertial_rpy_rotates_the_inertia_tensor() {
    // diag(a, b, c) in an inertial frame pitched by 90° is diag(c, b, a) in the link frame;
    // an off-diagonal ixz appears for a 45° pitch.
    let urdf = |rpy: &str, ixx: f64, izz: f64| {
        format!(
            r#"<robot name="r"><link name="base"/>
            <joint name="j" type="continuous"><parent link="base"/><child link="l"/>
              <axis xyz="1 0 0"/></joint>
            <link name="l"><inertial><origin xyz="0 0 0.2" rpy="{rpy}"/><mass value="1"/>
              <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="{izz}"/></inertial></link>
            </robot>"#
        )
    };
    let body = |text: String| RigidBodyModel::from_urdf_str(&text).unwrap().chain().joints[0].body;
    let pitched = body(urdf("0 1.5707963267948966 0", 0.1, 0.3));
    let plain = body(urdf("0 0 0", 0.3, 0.1));
    assert!((pitched.inertia_com - plain.inertia_com).abs().max() < 1e-12);
    let half = body(urdf("0 0.7853981633974483 0", 0.1, 0.3));
    let i = half.inertia_com;
    assert!((i[(0, 0)] - 0.2).abs() < 1e-12 && (i[(2, 2)] - 0.2).abs() < 1e-12);
    assert!((i[(0, 2)].abs() - 0.1).abs() < 1e-12);
    // It is what the dynamics use: about the x axis the rotated ixx counts.
    let model = RigidBodyModel::from_urdf_str(&urdf("0 1.5707963267948966 0", 0.1, 0.3)).unwrap();
    let mut m = DMatrix::zeros(1, 1);
    model
        .mass_matrix(&mut model.workspace(), &[0.0], &mut m)
        .unwrap();
    assert!((m[(0, 0)] - (0.3 + 0.2 * 0.2)).abs() < 1e-12);
}
