//! Forward kinematics against an independent rigid-body library, Pinocchio (PyPI `pin`), on
//! the example-robot-data arms: for every link frame, at several configurations and
//! velocities, the placement, the geometric Jacobian (`LOCAL_WORLD_ALIGNED` and `LOCAL`), the
//! velocity, the classical acceleration at `q̈ = 0` (`J̇ q̇`) and `∂(J q̇)/∂q` agree to
//! ~10⁻¹² (Panda's mimic finger and Talos's arm through a `tip_link`, whose other limbs are
//! folded in at 0, included).
//!
//! Without Pinocchio or the URDFs the test fails in CI and says SKIPPED elsewhere (the
//! workspace's one policy, `mpc_traits::conformance::reference_tool`).
//!
//! `∂(J q̇)/∂q` in world axes is composed from Pinocchio's `LOCAL` velocity derivative by the
//! product rule, `R ∂v_local/∂q + (J_ω eᵢ) × [ṗ; ω]`: its `LOCAL_WORLD_ALIGNED` one is not the
//! derivative of the world-axes velocity of the frame origin (it differs from central
//! differences of `getFrameVelocity(…, LOCAL_WORLD_ALIGNED)` by O(1), while `LOCAL` agrees).
//!
//! Pinocchio reads every moving joint as independent (`mimic=False`); the script sets each
//! one from ours (`q_b = k q[coord] + offset`, 0 for the joints our chain folds in) and sums
//! its Jacobian columns into ours by the chain rule (`k` times the column of each joint that
//! follows `coord`), so the comparison is in our `n` coordinates.

use model_urdf::example_robots::{self as erd};
use model_urdf::{ChainOptions, ReferenceFrame, RigidBodyModel, TreeJoint};
use mpc_traits::conformance::reference_tool;
use nalgebra::DMatrix;

const PIP: &str = "python3 -m pip install pin example-robot-data";

const SCRIPT: &str = r#"
import sys
import numpy as np
import pinocchio as pin
lines = sys.stdin.read().splitlines()
model = pin.buildModelFromUrdf(lines[0].split(' ', 1)[1])
data = model.createData()
n = int(lines[1].split()[1])
follow = {}  # pin joint name -> (coord, k, offset)
frames, cases = [], []
for line in lines[2:]:
    w = line.split()
    if w[0] == 'joint':
        follow[w[1]] = (int(w[2]), float(w[3]), float(w[4]))
    elif w[0] == 'frame':
        frames.append(w[1])
    elif w[0] == 'case':
        vals = [float(x) for x in w[1:]]
        cases.append((vals[:n], vals[n:]))
def reduce(m):  # (6, nv) over Pinocchio's joints -> (6, n) over ours
    out = np.zeros((m.shape[0], n))
    for j in range(1, model.njoints):
        name = model.names[j]
        if name in follow:
            c, k, _ = follow[name]
            out[:, c] += k * m[:, model.joints[j].idx_v]
    return out
LWA, LOCAL = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED, pin.ReferenceFrame.LOCAL
for q_ours, v_ours in cases:
    q = pin.neutral(model)
    v = np.zeros(model.nv)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        c, k, o = follow.get(model.names[j], (None, 0.0, 0.0))
        qb = k * q_ours[c] + o if c is not None else 0.0
        if jm.nq == 2:
            q[jm.idx_q:jm.idx_q + 2] = [np.cos(qb), np.sin(qb)]
        else:
            q[jm.idx_q] = qb
        v[jm.idx_v] = k * v_ours[c] if c is not None else 0.0
    a = np.zeros(model.nv)
    pin.forwardKinematics(model, data, q, v, a)
    pin.updateFramePlacements(model, data)
    pin.computeJointJacobians(model, data, q)
    pin.computeForwardKinematicsDerivatives(model, data, q, v, a)
    for name in frames:
        fid = model.getFrameId(name, pin.FrameType.BODY)
        assert fid < model.nframes, name
        M = data.oMf[fid]
        vals = [M.rotation.reshape(-1), M.translation]
        for rf in (LWA, LOCAL):
            vals.append(reduce(pin.getFrameJacobian(model, data, fid, rf)).reshape(-1))
        for rf in (LWA, LOCAL):
            vals.append(pin.getFrameVelocity(model, data, fid, rf).vector)
            vals.append(pin.getFrameClassicalAcceleration(model, data, fid, rf).vector)
        # d/dq of the world-axes velocity R v_local: R dv_local/dq + (J_w e_i) x [p'; w].
        dl, _ = pin.getFrameVelocityDerivatives(model, data, fid, LOCAL)
        jw = pin.getFrameJacobian(model, data, fid, LWA)[3:]
        vw = pin.getFrameVelocity(model, data, fid, LWA)
        R = M.rotation
        dv_dq = np.vstack([R @ dl[:3] + np.cross(jw.T, vw.linear).T,
                           R @ dl[3:] + np.cross(jw.T, vw.angular).T])
        vals.append(reduce(dv_dq).reshape(-1))
        print(name, ' '.join(repr(float(x)) for x in np.concatenate(vals)))
"#;

/// Deterministic configurations inside the limits and velocities up to 1.5 rad/s (an LCG).
fn cases(model: &RigidBodyModel, count: usize) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count)
        .map(|_| {
            let (mut q, mut v) = (Vec::new(), Vec::new());
            for j in &model.chain().joints {
                let lo = j.limits.lower.unwrap_or(-3.0);
                let hi = j.limits.upper.unwrap_or(3.0);
                q.push(lo + (hi - lo) * uniform());
                let scale = if j.kind.is_rotational() { 1.5 } else { 0.05 };
                v.push(scale * (2.0 * uniform() - 1.0));
            }
            (q, v)
        })
        .collect()
}

/// The script's input: the URDF, how each of our joints drives a URDF joint, frames, cases.
fn script_input(path: &str, model: &RigidBodyModel, cases: &[(Vec<f64>, Vec<f64>)]) -> String {
    let chain = model.chain();
    let mut s = format!("urdf {path}\nn {}\n", model.dof());
    for node in chain.tree_nodes() {
        let (name, coord, k, offset) = match node.joint {
            TreeJoint::Independent(i) => (&chain.joints[i].name, i, 1.0, 0.0),
            TreeJoint::Mimic(m) => {
                let mimic = &chain.mimics[m];
                let j = &mimic.joint.name;
                (j, mimic.leader, mimic.multiplier, mimic.offset)
            }
        };
        s += &format!("joint {name} {coord} {k:e} {offset:e}\n");
    }
    for name in model.frame_names() {
        s += &format!("frame {name}\n");
    }
    for (q, v) in cases {
        let vals: Vec<String> = q.iter().chain(v).map(|x| format!("{x:e}")).collect();
        s += &format!("case {}\n", vals.join(" "));
    }
    s
}

/// Our numbers for one frame, in the script's order.
fn ours(model: &RigidBodyModel, ws: &model_urdf::KinematicsWorkspace, name: &str) -> Vec<f64> {
    let n = model.dof();
    let frame = model.frame_id(name).unwrap();
    let pose = model.frame_placement(ws, frame).unwrap();
    // Row-major, as numpy's reshape.
    let mut vals: Vec<f64> = pose.rotation.transpose().iter().copied().collect();
    vals.extend(pose.position.iter());
    let mut jac = DMatrix::zeros(6, n);
    for rf in [ReferenceFrame::LocalWorldAligned, ReferenceFrame::Local] {
        model.frame_jacobian(ws, frame, rf, &mut jac).unwrap();
        vals.extend(jac.transpose().iter());
    }
    for rf in [ReferenceFrame::LocalWorldAligned, ReferenceFrame::Local] {
        let v = model.frame_velocity(ws, frame, rf).unwrap();
        let a = model.frame_classical_acceleration(ws, frame, rf).unwrap();
        for m in [v, a] {
            vals.extend(m.linear.iter().chain(m.angular.iter()));
        }
    }
    model
        .frame_velocity_derivative(ws, frame, &mut jac)
        .unwrap();
    vals.extend(jac.transpose().iter());
    vals
}

/// Compares every frame at every case; returns the largest difference found.
fn compare(relative: &str, options: &ChainOptions) -> Option<f64> {
    let model = erd::load(relative, options)?;
    let path = erd::find(relative).expect("installed, as it loaded");
    let cases = cases(&model, 4);
    let text = reference_tool::python_output(
        SCRIPT,
        &script_input(path.to_str().unwrap(), &model, &cases),
    );
    let mut lines = text.lines();
    let mut ws = model.kinematics_workspace();
    let mut worst: f64 = 0.0;
    for (q, v) in &cases {
        model
            .forward_kinematics_with_rates(&mut ws, q, v, None)
            .unwrap();
        for name in model.frame_names() {
            let line = lines.next().expect("a line per frame and case");
            let (pin_name, numbers) = line.split_once(' ').unwrap();
            assert_eq!(pin_name, name);
            let theirs: Vec<f64> = numbers.split(' ').map(|x| x.parse().unwrap()).collect();
            let mine = ours(&model, &ws, name);
            assert_eq!(mine.len(), theirs.len(), "{relative} `{name}`: layout");
            for (k, (a, b)) in mine.iter().zip(&theirs).enumerate() {
                let err = (a - b).abs() / b.abs().max(1.0);
                assert!(
                    err < 1e-12,
                    "{relative} `{name}` at q = {q:?}, v = {v:?}: entry {k} is {a}, Pinocchio {b}"
                );
                worst = worst.max(err);
            }
        }
    }
    eprintln!("{relative}: largest difference from Pinocchio {worst:.1e}");
    Some(worst)
}

fn pinocchio_available() -> bool {
    reference_tool::python_modules(&["pinocchio", "numpy"], PIP)
}

#[test]
fn serial_arms_match_pinocchio() {
    if !pinocchio_available() {
        return;
    }
    for arm in [erd::UR5, erd::XARM7, erd::KINOVA, erd::Z1] {
        compare(arm, &ChainOptions::default());
    }
}

#[test]
fn panda_with_its_mimic_finger_matches_pinocchio() {
    if !pinocchio_available() {
        return;
    }
    compare(erd::PANDA, &ChainOptions::default());
}

#[test]
fn talos_arm_through_a_tip_link_matches_pinocchio() {
    if !pinocchio_available() {
        return;
    }
    let options = ChainOptions::default().with_tip_link("arm_left_7_link");
    compare(erd::TALOS_REDUCED, &options);
}
