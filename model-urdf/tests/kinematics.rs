//! Forward kinematics checked against central differences of itself (no reference tool
//! needed; tests/kinematics_pinocchio.rs holds it against Pinocchio): the Jacobian is the
//! derivative of the placement, `∂(J q̇)/∂q` that of the velocity, the classical acceleration
//! at `q̈ = 0` is `J̇ q̇`, and a wrong frame or call order is a typed error.

mod common;
use common::*;
use model_urdf::{DynamicsError, FrameId, ReferenceFrame, RigidBodyModel, UrdfError};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Two links: the RRBot's `tool_link` (its fifth frame) is out of its range.
const PENDULUM: &str = r#"<robot name="pendulum">
  <link name="base"/>
  <joint name="hinge" type="continuous">
    <parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0 0 0.5"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial>
  </link>
</robot>"#;

const LWA: ReferenceFrame = ReferenceFrame::LocalWorldAligned;

fn models() -> Vec<RigidBodyModel> {
    vec![rrbot(), general_chain(0.3)]
}

fn state(n: usize) -> (Vec<f64>, Vec<f64>) {
    let q = (0..n).map(|i| 0.4 - 0.3 * i as f64).collect();
    let qd = (0..n).map(|i| 0.7 + 0.2 * (i as f64).sin()).collect();
    (q, qd)
}

fn placed(model: &RigidBodyModel, f: FrameId, q: &[f64]) -> (Matrix3<f64>, Vector3<f64>) {
    let mut ws = model.kinematics_workspace();
    model.forward_kinematics(&mut ws, q).unwrap();
    let p = model.frame_placement(&ws, f).unwrap();
    (p.rotation, p.position)
}

fn velocity(model: &RigidBodyModel, f: FrameId, q: &[f64], qd: &[f64]) -> [f64; 6] {
    let mut ws = model.kinematics_workspace();
    model
        .forward_kinematics_with_rates(&mut ws, q, qd, None)
        .unwrap();
    let v = model.frame_velocity(&ws, f, LWA).unwrap();
    let (l, w) = (v.linear, v.angular);
    [l.x, l.y, l.z, w.x, w.y, w.z]
}

fn shifted(q: &[f64], j: usize, h: f64) -> Vec<f64> {
    let mut q = q.to_vec();
    q[j] += h;
    q
}

#[test]
fn the_jacobian_is_the_derivative_of_the_placement() {
    let h = 1e-6;
    for model in models() {
        let n = model.dof();
        let (q, _) = state(n);
        let mut ws = model.kinematics_workspace();
        model.forward_kinematics(&mut ws, &q).unwrap();
        let mut jac = DMatrix::zeros(6, n);
        for name in model.frame_names() {
            let f = model.frame_id(name).unwrap();
            model.frame_jacobian(&ws, f, LWA, &mut jac).unwrap();
            for j in 0..n {
                let (rp, pp) = placed(&model, f, &shifted(&q, j, h));
                let (rm, pm) = placed(&model, f, &shifted(&q, j, -h));
                let dp = (pp - pm) / (2.0 * h);
                // World-axes angular rate: log(R₊ R₋ᵀ) / 2h, the log of a small rotation by
                // its skew part (an acos-based angle would lose half the digits).
                let d = rp * rm.transpose();
                let w = Vector3::new(
                    d[(2, 1)] - d[(1, 2)],
                    d[(0, 2)] - d[(2, 0)],
                    d[(1, 0)] - d[(0, 1)],
                ) / (4.0 * h);
                for r in 0..3 {
                    assert!((jac[(r, j)] - dp[r]).abs() < 1e-8, "{name} v[{r}, {j}]");
                    assert!((jac[(r + 3, j)] - w[r]).abs() < 1e-8, "{name} ω[{r}, {j}]");
                }
            }
        }
    }
}

#[test]
fn the_velocity_derivative_and_jdot_qdot_match_central_differences() {
    let h = 1e-6;
    for model in models() {
        let n = model.dof();
        let (q, qd) = state(n);
        let mut ws = model.kinematics_workspace();
        model
            .forward_kinematics_with_rates(&mut ws, &q, &qd, None)
            .unwrap();
        let mut dv = DMatrix::zeros(6, n);
        let (mut jp, mut jm) = (DMatrix::zeros(6, n), DMatrix::zeros(6, n));
        let along = |s: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + s * b).collect() };
        for name in model.frame_names() {
            let f = model.frame_id(name).unwrap();
            model.frame_velocity_derivative(&ws, f, &mut dv).unwrap();
            for j in 0..n {
                let vp = velocity(&model, f, &shifted(&q, j, h), &qd);
                let vm = velocity(&model, f, &shifted(&q, j, -h), &qd);
                for r in 0..6 {
                    let fd = (vp[r] - vm[r]) / (2.0 * h);
                    assert!((dv[(r, j)] - fd).abs() < 1e-7, "{name} [{r}, {j}]");
                }
            }
            // J̇ q̇ = d/dt (J(q(t))) q̇ along q(t) = q + t q̇.
            let mut wp = model.kinematics_workspace();
            model.forward_kinematics(&mut wp, &along(h)).unwrap();
            model.frame_jacobian(&wp, f, LWA, &mut jp).unwrap();
            model.forward_kinematics(&mut wp, &along(-h)).unwrap();
            model.frame_jacobian(&wp, f, LWA, &mut jm).unwrap();
            let jdot_qd = (&jp - &jm) / (2.0 * h) * DMatrix::from_column_slice(n, 1, &qd);
            let a = model.frame_classical_acceleration(&ws, f, LWA).unwrap();
            for r in 0..3 {
                assert!((a.linear[r] - jdot_qd[r]).abs() < 1e-7, "{name} a[{r}]");
                assert!(
                    (a.angular[r] - jdot_qd[r + 3]).abs() < 1e-7,
                    "{name} α[{r}]"
                );
            }
        }
    }
}

#[test]
fn an_unknown_frame_names_the_nearest_links() {
    let model = rrbot();
    let e = model.frame_id("tool").unwrap_err();
    let UrdfError::UnknownFrame { frame, nearby, .. } = &e else {
        panic!("{e:?}");
    };
    assert_eq!(frame, "tool");
    assert_eq!(nearby[0], "tool_link");
    assert!(e.to_string().contains("`tool` is not a link"), "{e}");
}

#[test]
fn queries_need_the_forward_kinematics_they_read() {
    let model = rrbot();
    let f = model.frame_id("tool_link").unwrap();
    let mut ws = model.kinematics_workspace();
    let not_computed = |e: DynamicsError| matches!(e, DynamicsError::NotComputed { .. });
    assert!(not_computed(model.frame_placement(&ws, f).unwrap_err()));
    model.forward_kinematics(&mut ws, &[0.1, 0.2]).unwrap();
    assert!(model.frame_placement(&ws, f).is_ok());
    assert!(not_computed(model.frame_velocity(&ws, f, LWA).unwrap_err()));
    // A refused call leaves nothing behind to be read as if it were current.
    assert!(model.forward_kinematics(&mut ws, &[0.1, f64::NAN]).is_err());
    assert!(not_computed(model.frame_placement(&ws, f).unwrap_err()));
    // Wrong shapes and another model's frame.
    model.forward_kinematics(&mut ws, &[0.1, 0.2]).unwrap();
    let mut jac = DMatrix::zeros(3, 2);
    let e = model.frame_jacobian(&ws, f, LWA, &mut jac).unwrap_err();
    assert!(matches!(e, DynamicsError::Dimension { .. }), "{e:?}");
    let pendulum = RigidBodyModel::from_urdf_str(PENDULUM).unwrap();
    let mut small = pendulum.kinematics_workspace();
    pendulum.forward_kinematics(&mut small, &[0.3]).unwrap();
    let e = pendulum.frame_placement(&small, f).unwrap_err();
    assert!(matches!(e, DynamicsError::InvalidFrame { .. }), "{e:?}");
}
