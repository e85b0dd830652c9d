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
