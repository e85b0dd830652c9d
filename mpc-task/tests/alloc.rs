//! After setup, the per-cycle task calls allocate nothing (their error paths included):
//! `set_state`, `set_positions`, `FrameTask::linearize` / `reference`, `CartesianRows::linearize`, on the RRBot
//! and on UR5 and Panda from example-robot-data when installed.

use allocation_counter::measure;
use model_urdf::example_robots as erd;
use model_urdf::{ChainOptions, RigidBodyModel};
use mpc_task::*;
use mpc_traits::conformance::allocation_report::AllocationReport;
use nalgebra::DMatrix;

fn count(model: &RigidBodyModel, frame: &str) -> allocation_counter::AllocationInfo {
    let all = [
        (TaskTerm::Position, [1.0; 3]),
        (TaskTerm::Orientation, [1.0; 3]),
        (TaskTerm::LinearVelocity, [1.0; 3]),
        (TaskTerm::AngularVelocity, [1.0; 3]),
    ];
    let task = FrameTask::new(model, frame, &all).unwrap();
    let mut rows = HalfSpace::boxed([-1.0, -1.0, 0.0], [1.0, 1.0, 2.0]);
    rows.push(HalfSpace::above([0.0, 0.0, 0.1], [0.0, 0.3, 1.0]));
    let rows = CartesianRows::new(model, frame, &rows).unwrap();
    let mut ws = TaskWorkspace::new(model, StateLayout::Interleaved);
    let nx = ws.nx();
    let (mut y, mut c, mut r) = (vec![0.0; 12], DMatrix::zeros(12, nx), vec![0.0; 12]);
    let (mut g, mut h) = (DMatrix::zeros(rows.nc(), nx), vec![0.0; rows.nc()]);
    let mut wrong = DMatrix::zeros(11, nx);
    let pose = PoseReference::new([0.3, 0.1, 0.5], [0.0, 1.0, 0.0, 0.0]).unwrap();
    let twist = TwistReference::new([0.1, 0.0, 0.0], [0.0, 0.0, 0.2]).unwrap();
    let x: Vec<f64> = (0..nx).map(|i| 0.3 - 0.1 * i as f64).collect();
    let mut bad = x.clone();
    bad[1] = f64::NAN;
    measure(|| {
        for _ in 0..100 {
            assert!(ws.set_state(model, &bad).is_err());
            assert!(task
                .linearize(model, &mut ws, &pose, &mut y, &mut c)
                .is_err());
            ws.set_state(model, &x).unwrap();
            task.linearize(model, &mut ws, &pose, &mut y, &mut c)
                .unwrap();
            task.reference(&pose, &twist, &mut r).unwrap();
            rows.linearize(model, &mut ws, &mut g, &mut h).unwrap();
            ws.set_positions(model, &x).unwrap();
            rows.linearize(model, &mut ws, &mut g, &mut h).unwrap();
            assert!(task
                .linearize(model, &mut ws, &pose, &mut y, &mut c)
                .is_err());
            assert!(task
                .linearize(model, &mut ws, &pose, &mut y, &mut wrong)
                .is_err());
        }
    })
}

fn main() {
    let rrbot = include_str!("../../rrbot/description/rrbot.urdf");
    let mut models = vec![(
        "rrbot".to_string(),
        RigidBodyModel::from_urdf_str(rrbot).unwrap(),
        "tool_link",
    )];
    for (urdf, frame) in [(erd::UR5, "tool0"), (erd::PANDA, "panda_hand")] {
        if let Some(model) = erd::load(urdf, &ChainOptions::default()) {
            models.push((urdf.to_string(), model, frame));
        }
    }
    let mut report = AllocationReport::new();
    for (name, model, frame) in &models {
        let stats = count(model, frame);
        let name = format!("task_calls_allocate_nothing_after_setup::{name}");
        report.check(&name, stats.count_total, stats.count_current, &stats);
    }
    report.finish();
}
