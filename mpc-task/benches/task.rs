//! The per-stage cost of the task-space terms on UR5 (n = 6) and xArm7 (n = 7) from PyPI
//! `example-robot-data` (skipped with a note when not installed): forward kinematics
//! (positions; with velocities), one frame's Jacobian and velocity derivative, a pose task's
//! linearisation (position + orientation; with the two velocity terms too) and six box rows —
//! beside the RNEA (inverse dynamics) of the same arm, for the ratio in one run.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use model_urdf::example_robots::{self as erd, find};
use model_urdf::{ReferenceFrame, RigidBodyModel};
use mpc_task::*;
use nalgebra::DMatrix;
use std::time::Duration;

fn bench_arm(c: &mut Criterion, name: &str, model: &RigidBodyModel, frame: &str) {
    let n = model.dof();
    let (q, v) = (vec![0.3; n], vec![-0.2; n]);
    let x: Vec<f64> = q.iter().chain(&v).copied().collect();
    let id = model.frame_id(frame).unwrap();
    let mut kin = model.kinematics_workspace();
    let mut dyn_ws = model.workspace();
    let mut tau = vec![0.0; n];
    let mut jac = DMatrix::zeros(6, n);
    let mut group = c.benchmark_group(name);
    group.bench_function("inverse_dynamics (ratio)", |b| {
        b.iter(|| model.inverse_dynamics(&mut dyn_ws, black_box(&q), &v, &v, &mut tau))
    });
    group.bench_function("forward_kinematics", |b| {
        b.iter(|| model.forward_kinematics(&mut kin, black_box(&q)))
    });
    group.bench_function("forward_kinematics_with_rates", |b| {
        b.iter(|| model.forward_kinematics_with_rates(&mut kin, black_box(&q), &v, None))
    });
    model
        .forward_kinematics_with_rates(&mut kin, &q, &v, None)
        .unwrap();
    let lwa = ReferenceFrame::LocalWorldAligned;
    group.bench_function("frame_jacobian", |b| {
        b.iter(|| model.frame_jacobian(&kin, black_box(id), lwa, &mut jac))
    });
    group.bench_function("frame_velocity_derivative", |b| {
        b.iter(|| model.frame_velocity_derivative(&kin, black_box(id), &mut jac))
    });
    let pose = PoseReference::new([0.3, 0.1, 0.5], [0.0, 1.0, 0.0, 0.0]).unwrap();
    let mut ws = TaskWorkspace::new(model, StateLayout::Stacked);
    let pose_terms = [
        (TaskTerm::Position, [1.0; 3]),
        (TaskTerm::Orientation, [1.0; 3]),
    ];
    let twist_terms = [
        (TaskTerm::LinearVelocity, [1.0; 3]),
        (TaskTerm::AngularVelocity, [1.0; 3]),
    ];
    let all: Vec<_> = pose_terms.iter().chain(&twist_terms).copied().collect();
    for (label, terms) in [
        ("pose_task", &pose_terms[..]),
        ("pose_twist_task", &all[..]),
    ] {
        let task = FrameTask::new(model, frame, terms).unwrap();
        let (mut y, mut cm) = (vec![0.0; task.ny()], DMatrix::zeros(task.ny(), 2 * n));
        group.bench_function(format!("{label} (set_state + linearize)"), |b| {
            b.iter(|| {
                ws.set_state(model, black_box(&x)).unwrap();
                task.linearize(model, &mut ws, &pose, &mut y, &mut cm)
            })
        });
    }
    let task = FrameTask::new(model, frame, &pose_terms).unwrap();
    let (mut y, mut cm) = (vec![0.0; 6], DMatrix::zeros(6, 2 * n));
    group.bench_function("pose_task (set_positions + linearize)", |b| {
        b.iter(|| {
            ws.set_positions(model, black_box(&x)).unwrap();
            task.linearize(model, &mut ws, &pose, &mut y, &mut cm)
        })
    });
    let rows = CartesianRows::new(model, frame, &HalfSpace::boxed([-1.0; 3], [1.0; 3])).unwrap();
    let (mut g, mut h) = (DMatrix::zeros(6, 2 * n), vec![0.0; 6]);
    group.bench_function("box_rows (set_positions + linearize)", |b| {
        b.iter(|| {
            ws.set_positions(model, black_box(&x)).unwrap();
            rows.linearize(model, &mut ws, &mut g, &mut h)
        })
    });
    group.finish();
}

fn arms(c: &mut Criterion) {
    for (urdf, frame, name) in [(erd::UR5, "tool0", "ur5"), (erd::XARM7, "link7", "xarm7")] {
        let Some(path) = find(urdf) else {
            eprintln!(
                "note: example-robot-data's `{urdf}` is not installed ({}); skipped",
                erd::INSTALL
            );
            continue;
        };
        let model = RigidBodyModel::from_urdf_file(path).unwrap();
        bench_arm(c, name, &model, frame);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500));
    targets = arms
}
criterion_main!(benches);
