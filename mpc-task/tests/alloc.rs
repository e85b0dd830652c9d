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

/// The stage-terms provider's cycle (path read, every stage's outputs, offset and rows).
fn count_provider(model: &RigidBodyModel, frame: &str) -> allocation_counter::AllocationInfo {
    use mpc_traits::terms::{StagePoint, StageTerms};
    let n = 20;
    let task = FrameTask::new(
        model,
        frame,
        &[
            (TaskTerm::Position, [1.0; 3]),
            (TaskTerm::Orientation, [1.0; 3]),
        ],
    )
    .unwrap();
    let nx = 2 * model.dof();
    let mut terms = stage_terms::task_general_terms(&task, nx, 1, n);
    let pose = PoseReference::new([0.3, 0.1, 0.5], [1.0, 0.0, 0.0, 0.0]).unwrap();
    let at = TaskPlacement {
        output_start: 0,
        row_start: 0,
    };
    let (p, mut writer) = TaskStageTerms::new(
        model.clone(),
        StateLayout::Interleaved,
        task,
        at,
        n,
        pose,
        &terms,
    )
    .unwrap();
    let rows = CartesianRows::new(
        model,
        frame,
        &[HalfSpace::above([0.0, 0.0, 0.1], [0.0, 0.0, 1.0])],
    )
    .unwrap();
    let mut p = p.with_rows(rows, &terms).unwrap();
    let plan: Vec<f64> = (0..n * nx).map(|i| 0.01 * (i % 7) as f64).collect();
    let x0 = vec![0.1; nx];
    let u = vec![0.0; model.dof()];
    measure(|| {
        for cycle in 0..20 {
            for k in 0..n {
                writer
                    .set_pose(k, [0.3, 0.1 * k as f64, 0.5], [1.0, 0.0, 0.0, 0.0])
                    .unwrap();
            }
            writer.publish();
            let states = if cycle % 2 == 0 { &plan[..] } else { &[][..] };
            let at = StagePoint {
                x0: &x0,
                u_prev: &u,
                plan_states: states,
                plan_inputs: &[],
                age: cycle % 3,
                keep_later_stages: false,
            };
            p.update(&at, &mut terms).unwrap();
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
        let check = format!("task_calls_allocate_nothing_after_setup::{name}");
        report.check(&check, stats.count_total, stats.count_current, &stats);
        let stats = count_provider(model, frame);
        let check =
            format!("task_calls_allocate_nothing_after_setup::{name}::stage_terms_provider");
        report.check(&check, stats.count_total, stats.count_current, &stats);
    }
    report.finish();
}
