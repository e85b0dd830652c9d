//! The task outputs' and rows' linearisations against central differences of the outputs
//! themselves (`∂y/∂x`, both state layouts, orientation errors up to near π), the references
//! they pair with, and the errors of bad definitions and references.

use model_urdf::example_robots::{self as erd};
use model_urdf::{ReferenceFrame, RigidBodyModel};
use mpc_task::so3::{exp3, log3};
use mpc_task::*;
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};

const RRBOT: &str = include_str!("../../rrbot/description/rrbot.urdf");

fn all_terms() -> [(TaskTerm, [f64; 3]); 4] {
    [
        (TaskTerm::Position, [1.0, 2.0, 3.0]),
        (TaskTerm::Orientation, [4.0; 3]),
        (TaskTerm::LinearVelocity, [5.0; 3]),
        (TaskTerm::AngularVelocity, [6.0; 3]),
    ]
}

fn outputs(
    model: &RigidBodyModel,
    task: &FrameTask,
    layout: StateLayout,
    pose: &PoseReference,
    x: &[f64],
) -> (Vec<f64>, DMatrix<f64>) {
    let mut ws = TaskWorkspace::new(model, layout);
    let mut y = vec![0.0; task.ny()];
    let mut c = DMatrix::zeros(task.ny(), ws.nx());
    ws.set_state(model, x).unwrap();
    task.linearize(model, &mut ws, pose, &mut y, &mut c)
        .unwrap();
    (y, c)
}

/// Central differences of `y(x)` against `C`, and `y` against the kinematics directly.
fn check_task(model: &RigidBodyModel, frame: &str, pose: &PoseReference, x: &[f64]) {
    let task = FrameTask::new(model, frame, &all_terms()).unwrap();
    let h = 1e-6;
    for layout in [StateLayout::Stacked, StateLayout::Interleaved] {
        let (y, c) = outputs(model, &task, layout, pose, x);
        for j in 0..x.len() {
            let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
            xp[j] += h;
            xm[j] -= h;
            let (yp, _) = outputs(model, &task, layout, pose, &xp);
            let (ym, _) = outputs(model, &task, layout, pose, &xm);
            for i in 0..task.ny() {
                let fd = (yp[i] - ym[i]) / (2.0 * h);
                assert!(
                    (c[(i, j)] - fd).abs() < 1e-6 * fd.abs().max(1.0),
                    "{frame} {layout:?}: C[{i}, {j}] = {} vs {fd}",
                    c[(i, j)]
                );
            }
        }
        // The outputs themselves: position and velocity from the kinematics, the error as
        // the rotation vector of R_refᵀ R by nalgebra's own (quaternion) route.
        let n = model.dof();
        let (q, v): (Vec<f64>, Vec<f64>) = match layout {
            StateLayout::Stacked => (x[..n].to_vec(), x[n..].to_vec()),
            StateLayout::Interleaved => (
                x.iter().step_by(2).copied().collect(),
                x.iter().skip(1).step_by(2).copied().collect(),
            ),
        };
        let mut kin = model.kinematics_workspace();
        model
            .forward_kinematics_with_rates(&mut kin, &q, &v, None)
            .unwrap();
        let f = model.frame_id(frame).unwrap();
        let placement = model.frame_placement(&kin, f).unwrap();
        let vel = model
            .frame_velocity(&kin, f, ReferenceFrame::LocalWorldAligned)
            .unwrap();
        let err = UnitQuaternion::from_matrix(&(pose.rotation().transpose() * placement.rotation))
            .scaled_axis();
        let expected: Vec<f64> = [placement.position, err, vel.linear, vel.angular]
            .iter()
            .flat_map(|v| v.iter().copied())
            .collect();
        for (i, (a, b)) in y.iter().zip(&expected).enumerate() {
            assert!(
                (a - b).abs() < 1e-9,
                "{frame} {layout:?}: y[{i}] = {a} vs {b}"
            );
        }
    }
}

fn state(n: usize, seed: f64) -> Vec<f64> {
    (0..2 * n).map(|i| (seed + 0.37 * i as f64).sin()).collect()
}

/// A reference rotated by `angle` about `axis` from the frame's own orientation at `x`.
fn pose_off(
    model: &RigidBodyModel,
    frame: &str,
    x: &[f64],
    axis: Vector3<f64>,
    angle: f64,
) -> PoseReference {
    let n = model.dof();
    let mut kin = model.kinematics_workspace();
    model.forward_kinematics(&mut kin, &x[..n]).unwrap();
    let p = model
        .frame_placement(&kin, model.frame_id(frame).unwrap())
        .unwrap();
    let r_ref = p.rotation * exp3(&(axis.normalize() * angle));
    let q = UnitQuaternion::from_matrix(&r_ref);
    PoseReference::new([0.1, 0.2, 0.3], [q.w, q.i, q.j, q.k]).unwrap()
}

#[test]
fn rrbot_outputs_match_central_differences() {
    let model = RigidBodyModel::from_urdf_str(RRBOT).unwrap();
    for seed in [0.0, 1.3, 2.9] {
        let x = state(2, seed);
        for angle in [0.0, 0.5, 2.0, 3.1] {
            let pose = pose_off(&model, "tool_link", &x, Vector3::new(0.2, 1.0, -0.3), angle);
            check_task(&model, "tool_link", &pose, &x);
        }
    }
}

#[test]
fn arm_outputs_match_central_differences() {
    for (urdf, frame) in [
        (erd::UR5, "tool0"),
        (erd::XARM7, "link7"),
        (erd::PANDA, "panda_hand"),
    ] {
        let Some(path) = erd::installed(urdf) else {
            continue;
        };
        let model = RigidBodyModel::from_urdf_file(path).unwrap();
        let x = state(model.dof(), 0.7);
        for angle in [0.3, 3.0] {
            let pose = pose_off(&model, frame, &x, Vector3::new(1.0, -0.4, 0.5), angle);
            check_task(&model, frame, &pose, &x);
        }
    }
}

#[test]
fn cartesian_rows_are_the_linearised_half_spaces() {
    let model = RigidBodyModel::from_urdf_str(RRBOT).unwrap();
    let mut spaces = HalfSpace::boxed([-0.5, f64::NEG_INFINITY, 0.3], [0.5, f64::INFINITY, 2.5]);
    assert_eq!(spaces.len(), 4, "an infinite side gives no row");
    spaces.push(HalfSpace::above([0.0, 0.0, 1.0], [0.0, 0.6, 0.8]));
    let rows = CartesianRows::new(&model, "tool_link", &spaces).unwrap();
    let x = state(2, 0.4);
    let mut ws = TaskWorkspace::new(&model, StateLayout::Interleaved);
    ws.set_state(&model, &x).unwrap();
    let (mut g, mut h) = (DMatrix::zeros(rows.nc(), 4), vec![0.0; rows.nc()]);
    rows.linearize(&model, &mut ws, &mut g, &mut h).unwrap();
    // At x̄ the row value G x̄ − h is a·p(q̄) − b exactly; a step δ changes it by a·Δp to
    // first order.
    let position = |x: &[f64]| {
        let mut kin = model.kinematics_workspace();
        model.forward_kinematics(&mut kin, &[x[0], x[2]]).unwrap();
        model
            .frame_placement(&kin, model.frame_id("tool_link").unwrap())
            .unwrap()
            .position
    };
    let xv = DVector::from_column_slice(&x);
    let gx = &g * &xv;
    let p = position(&x);
    for (i, s) in spaces.iter().enumerate() {
        assert!(
            (gx[i] - h[i] - (s.normal.dot(&p) - s.offset)).abs() < 1e-12,
            "row {i}"
        );
        assert_eq!((g[(i, 1)], g[(i, 3)]), (0.0, 0.0), "no velocity columns");
    }
    let step = [1e-6, 0.3, -2e-6, -0.1];
    let xs: Vec<f64> = x.iter().zip(step).map(|(a, b)| a + b).collect();
    let ps = position(&xs);
    let gxs = &g * DVector::from_column_slice(&xs);
    for (i, s) in spaces.iter().enumerate() {
        let exact = s.normal.dot(&ps) - s.offset;
        assert!((gxs[i] - h[i] - exact).abs() < 1e-10, "row {i}");
    }
}

#[test]
fn references_are_the_outputs_targets() {
    let model = RigidBodyModel::from_urdf_str(RRBOT).unwrap();
    let task = FrameTask::new(&model, "tool_link", &all_terms()).unwrap();
    assert_eq!(
        task.weights(),
        &[1.0, 2.0, 3.0, 4.0, 4.0, 4.0, 5.0, 5.0, 5.0, 6.0, 6.0, 6.0]
    );
    let pose = PoseReference::new([0.1, 0.2, 0.3], [0.0, 0.0, 0.0, 1.0]).unwrap();
    let twist = TwistReference::new([1.0, 2.0, 3.0], [4.0, 5.0, 6.0]).unwrap();
    let mut r = vec![9.0; 12];
    task.reference(&pose, &twist, &mut r).unwrap();
    assert_eq!(
        r,
        [0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    );
}

#[test]
fn bad_definitions_and_references_name_their_field() {
    let model = RigidBodyModel::from_urdf_str(RRBOT).unwrap();
    let e = FrameTask::new(&model, "tool", &all_terms()).unwrap_err();
    let text = e.to_string();
    assert!(
        text.starts_with("`frame`:") && text.contains("tool_link"),
        "{text}"
    );
    let e = FrameTask::new(&model, "tool_link", &[]).unwrap_err();
    assert!(e.to_string().contains("`terms` is empty"), "{e}");
    let e = FrameTask::new(
        &model,
        "tool_link",
        &[(TaskTerm::Position, [1.0, -1.0, 0.0])],
    )
    .unwrap_err();
    assert!(e.to_string().contains("`weights[1]` = -1"), "{e}");
    let e = PoseReference::new([0.0; 3], [0.9, 0.0, 0.0, 0.0]).unwrap_err();
    assert!(matches!(e, TaskError::NonUnitQuaternion { ref field, .. } if field == "orientation"));
    let e = PoseReference::named(
        "reference[3].position",
        "reference[3].orientation",
        [0.0; 3],
        [2.0, 0.0, 0.0, 0.0],
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("`reference[3].orientation` must be a unit quaternion"),
        "{e}"
    );
    let e = PoseReference::new([0.0, f64::NAN, 0.0], [1.0, 0.0, 0.0, 0.0]).unwrap_err();
    assert!(e.to_string().contains("`position[1]`"), "{e}");
    let e = TwistReference::new([0.0; 3], [0.0, 0.0, f64::INFINITY]).unwrap_err();
    assert!(e.to_string().contains("`angular[2]`"), "{e}");
    let e = CartesianRows::new(
        &model,
        "tool_link",
        &[HalfSpace {
            normal: Vector3::zeros(),
            offset: 1.0,
        }],
    )
    .unwrap_err();
    assert!(e.to_string().contains("`rows[0].normal`"), "{e}");
    // A state refused leaves nothing to linearise at.
    let task = FrameTask::new(&model, "tool_link", &all_terms()).unwrap();
    let mut ws = TaskWorkspace::new(&model, StateLayout::Stacked);
    let (mut y, mut c) = (vec![0.0; 12], DMatrix::zeros(12, 4));
    let pose = PoseReference::new([0.0; 3], [1.0, 0.0, 0.0, 0.0]).unwrap();
    ws.set_state(&model, &[0.0; 4]).unwrap();
    assert!(ws.set_state(&model, &[0.0; 3]).is_err());
    let e = task
        .linearize(&model, &mut ws, &pose, &mut y, &mut c)
        .unwrap_err();
    assert!(matches!(e, TaskError::Kinematics(_)), "{e:?}");
}

#[test]
fn log3_agrees_with_the_quaternion_route_near_pi() {
    let pi = std::f64::consts::PI;
    for axis in [Vector3::new(0.3, -0.8, 0.5), Vector3::new(0.0, 1.0, 0.0)] {
        for angle in [pi - 1e-3, pi - 1e-8, pi] {
            let r = exp3(&(axis.normalize() * angle));
            let w = log3(&r);
            assert!((exp3(&w) - r).norm() < 1e-13, "{angle}");
            assert!((w.norm() - angle).abs() < 1e-12, "{angle}");
        }
    }
}

#[test]
fn positions_only_state_serves_pose_terms_and_rows_and_refuses_velocity_terms() {
    let model = RigidBodyModel::from_urdf_str(RRBOT).unwrap();
    let pose_terms = [
        (TaskTerm::Position, [1.0; 3]),
        (TaskTerm::Orientation, [1.0; 3]),
    ];
    let task = FrameTask::new(&model, "tool_link", &pose_terms).unwrap();
    let pose = PoseReference::new([0.0; 3], [0.0, 0.6, 0.8, 0.0]).unwrap();
    let x = state(2, 0.9);
    let (mut full, mut cheap) = (
        TaskWorkspace::new(&model, StateLayout::Stacked),
        TaskWorkspace::new(&model, StateLayout::Stacked),
    );
    full.set_state(&model, &x).unwrap();
    cheap.set_positions(&model, &x).unwrap();
    let (mut y1, mut c1) = (vec![0.0; 6], DMatrix::zeros(6, 4));
    let (mut y2, mut c2) = (vec![0.0; 6], DMatrix::zeros(6, 4));
    task.linearize(&model, &mut full, &pose, &mut y1, &mut c1)
        .unwrap();
    task.linearize(&model, &mut cheap, &pose, &mut y2, &mut c2)
        .unwrap();
    assert_eq!((y1, c1), (y2, c2));
    let twist = FrameTask::new(&model, "tool_link", &all_terms()).unwrap();
    let (mut y, mut c) = (vec![0.0; 12], DMatrix::zeros(12, 4));
    let e = twist
        .linearize(&model, &mut cheap, &pose, &mut y, &mut c)
        .unwrap_err();
    assert!(matches!(e, TaskError::Kinematics(_)), "{e:?}");
}
