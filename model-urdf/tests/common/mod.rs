//! Shared helpers for the integration tests.
#![allow(dead_code)]

use model_urdf::RigidBodyModel;

/// The RRBot description shipped in the rrbot crate.
pub const RRBOT_URDF: &str = include_str!("../../../rrbot/description/rrbot.urdf");

/// The RRBot model (standard gravity).
pub fn rrbot() -> RigidBodyModel {
    RigidBodyModel::from_urdf_str(RRBOT_URDF).expect("the shipped RRBot URDF parses")
}

/// RRBot parameters as written in the URDF.
pub const M1: f64 = 1.0;
pub const M2: f64 = 1.0;
/// Centre-of-mass distances from each joint.
pub const LC1: f64 = 0.45;
pub const LC2: f64 = 0.45;
/// Joint 1 to joint 2.
pub const L1: f64 = 0.9;
/// Link inertia about its centre of mass, about the joint axis (y).
pub const I1: f64 = 0.084167;
pub const I2: f64 = 0.084167;
pub const G: f64 = 9.81;
pub const DAMPING: f64 = 0.7;

/// Textbook double-pendulum mass matrix, angles from upright, relative joint 2 angle.
pub fn closed_form_mass(q: [f64; 2]) -> [[f64; 2]; 2] {
    let c2 = q[1].cos();
    let m22 = I2 + M2 * LC2 * LC2;
    let m12 = m22 + M2 * L1 * LC2 * c2;
    let m11 = I1 + M1 * LC1 * LC1 + I2 + M2 * (L1 * L1 + LC2 * LC2 + 2.0 * L1 * LC2 * c2);
    [[m11, m12], [m12, m22]]
}

/// Gravity torques `∂V/∂q`, `V = m1 g lc1 cos q1 + m2 g (l1 cos q1 + lc2 cos(q1 + q2))`.
pub fn closed_form_gravity(q: [f64; 2]) -> [f64; 2] {
    let s1 = q[0].sin();
    let s12 = (q[0] + q[1]).sin();
    [
        -(M1 * LC1 + M2 * L1) * G * s1 - M2 * LC2 * G * s12,
        -M2 * LC2 * G * s12,
    ]
}

/// Coriolis/centrifugal torques `C(q, q̇) q̇`.
pub fn closed_form_coriolis(q: [f64; 2], qd: [f64; 2]) -> [f64; 2] {
    let h = M2 * L1 * LC2 * q[1].sin();
    [
        -h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
        h * qd[0] * qd[0],
    ]
}

/// A URDF for a general chain: revolute, prismatic and continuous joints with tilted origins
/// and axes, rotated inertials and a fixed link carrying mass (folded into its parent).
/// `p` perturbs every number so that property tests can draw many such robots.
pub fn general_chain_urdf(p: &[f64; 8], damping: f64) -> String {
    format!(
        r#"<robot name="general">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0.1 {p0} 0.3" rpy="0.2 {p1} 0.1"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-2" upper="2" effort="10" velocity="3"/>
    <dynamics damping="{damping}"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0.05 0.1 {p2}" rpy="0.3 -0.2 0.5"/><mass value="1.3"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.025"/></inertial>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.0 0.2 {p3}" rpy="-0.4 0.1 {p4}"/>
    <axis xyz="1 0 0.2"/>
    <limit lower="-0.5" upper="0.5" effort="50" velocity="1"/>
    <dynamics damping="{damping}"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0.1 -0.05 0.2" rpy="0 0.4 0"/><mass value="{m2}"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.008"/></inertial>
  </link>
  <joint name="l2_sensor" type="fixed">
    <parent link="l2"/><child link="sensor"/>
    <origin xyz="0.2 0.1 -0.1" rpy="0.5 0.5 -0.3"/>
  </joint>
  <link name="sensor">
    <inertial><origin xyz="0.02 0 0.01" rpy="0.1 0.2 0.3"/><mass value="0.4"/>
      <inertia ixx="0.001" ixy="0.0001" ixz="0" iyy="0.002" iyz="0" izz="0.0015"/></inertial>
  </link>
  <joint name="j3" type="continuous">
    <parent link="sensor"/><child link="l3"/>
    <origin xyz="{p5} 0.0 0.25" rpy="0.0 {p6} 0.3"/>
    <axis xyz="0.3 -0.4 {p7}"/>
    <dynamics damping="{damping}"/>
  </joint>
  <link name="l3">
    <inertial><origin xyz="0.0 0.15 0.1" rpy="0.2 0 -0.1"/><mass value="0.8"/>
      <inertia ixx="0.015" ixy="-0.001" ixz="0.0005" iyy="0.006" iyz="0.001" izz="0.012"/></inertial>
  </link>
</robot>"#,
        p0 = p[0],
        p1 = p[1],
        p2 = p[2],
        p3 = p[3],
        p4 = p[4],
        p5 = p[5],
        p6 = p[6],
        p7 = 0.5 + p[7],
        m2 = 0.9 + 0.5 * p[0].abs(),
    )
}

/// The general chain with default perturbations.
pub fn general_chain(damping: f64) -> RigidBodyModel {
    RigidBodyModel::from_urdf_str(&general_chain_urdf(
        &[0.05, -0.3, 0.2, 0.4, 0.7, -0.1, 0.6, 0.1],
        damping,
    ))
    .expect("general chain parses")
}

/// The RRBot with its damping removed (for energy conservation).
pub fn rrbot_undamped() -> RigidBodyModel {
    let mut chain = model_urdf::Chain::from_urdf_str(RRBOT_URDF).unwrap();
    for j in &mut chain.joints {
        j.dynamics.damping = 0.0;
    }
    RigidBodyModel::new(chain)
}

/// Max absolute difference.
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
