//! A task-space closed loop on a URDF arm built as the Rust simulator's `cartesian` loop builds
//! its controller (`mpc_sim::cartesian`: the output-cost parameters of the task, the prediction
//! model of `mpc_sim::prediction` at the start pose with the URDF's linearizer, mpc-task's
//! `TaskStageTerms` over `task_general_terms`), tracking one pose, printed cycle by cycle in
//! Rust's shortest round-trip form — the reference trace `python/tests/test_task.py` replays
//! to check that `rust_mpc.Controller.set_task` commands what the Rust controller commands.
//!
//! ```text
//! cargo run --release -p mpc-python --example task_trace -- CONFIG.yaml ROBOT.urdf FRAME WEIGHTS STEPS PERIOD Q0 POSE
//! ```
//!
//! `CONFIG.yaml`: the controller's parameters without a model or an output cost; `FRAME`:
//! the link tracked; `WEIGHTS`: `position,orientation` (one weight for the three axes each);
//! `PERIOD`: the control period, s; `Q0`: the start joint positions (at rest, also the
//! linearisation point); `POSE`: `x,y,z,w,qx,qy,qz`, the pose every stage tracks from the
//! first cycle (published after activation, which holds the start pose). The plant is the URDF, model-urdf's RK4 in four steps per period under the
//! held command. Each output line is one cycle: the state read, `|`, the command written.

use mpc_config::params::ParamValue;
use mpc_controller::{LoanedInterfaces, MpcController};
use mpc_sim::settings::{PredictionModel, PredictionModelSettings};
use mpc_task::stage_terms::task_general_terms;
use mpc_task::{FrameTask, PoseReference, StateLayout, TaskPlacement, TaskStageTerms, TaskTerm};
use nalgebra::{Rotation3, UnitQuaternion};
use std::time::Duration;

mod common;
use common::{line, values};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, config, urdf, frame, weights, steps, period, q0, pose] = &args[..] else {
        eprintln!("usage: task_trace CONFIG.yaml ROBOT.urdf FRAME WEIGHTS STEPS PERIOD Q0 POSE");
        std::process::exit(2);
    };
    let robot = model_urdf::RigidBodyModel::from_urdf_str(
        &std::fs::read_to_string(urdf).expect("the URDF file"),
    )
    .expect("a URDF arm");
    let (steps, period): (usize, f64) = (steps.parse().unwrap(), period.parse().unwrap());
    let (w, q0, pose) = (values(weights), values(q0), values(pose));
    let task = FrameTask::new(
        &robot,
        frame,
        &[
            (TaskTerm::Position, [w[0]; 3]),
            (TaskTerm::Orientation, [w[1]; 3]),
        ],
    )
    .unwrap();
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_file(std::path::Path::new(config), None)
        .unwrap();
    let (ny, nx) = (task.ny(), 2 * robot.dof());
    let d = ParamValue::DoubleArray;
    for (name, value) in [
        ("C_data", d(vec![0.0; ny * nx])),
        ("W_diag", d(task.weights().to_vec())),
        ("output_offset", d(vec![0.0; ny])),
        ("output_reference", ParamValue::String("outputs".into())),
    ] {
        c.set_parameter(name, value).unwrap();
    }
    let (dt, horizon) = match (c.get_parameter("dt"), c.get_parameter("prediction_horizon")) {
        (Some(ParamValue::Double(dt)), Some(ParamValue::Integer(n))) => (dt, n as usize),
        other => panic!("dt, prediction_horizon: {other:?}"),
    };
    let settings = PredictionModelSettings {
        kind: PredictionModel::AlongPlan,
        linearize_at: q0.clone(),
        affine: true,
    };
    let prediction = mpc_sim::prediction::prediction_model(&robot, &settings, dt).unwrap();
    c.set_model(Box::new(prediction.model)).unwrap();
    c.set_linearizer(Box::new(robot.linearizer())).unwrap();
    // The start pose held until activation (the pose at `Q0`, as `Controller.activate` holds
    // the pose of its x0): `along_plan` solves its first plan in `on_activate`.
    let mut kin = robot.kinematics_workspace();
    robot.forward_kinematics(&mut kin, &q0).unwrap();
    let start = robot.frame_placement(&kin, task.frame()).unwrap();
    let start = PoseReference {
        position: start.position,
        orientation: UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            start.rotation,
        )),
    };
    let target = PoseReference::new(
        [pose[0], pose[1], pose[2]],
        [pose[3], pose[4], pose[5], pose[6]],
    )
    .unwrap();
    let general = task_general_terms(&task, nx, 0, horizon);
    let at = TaskPlacement {
        output_start: 0,
        row_start: 0,
    };
    let (provider, mut writer) = TaskStageTerms::new(
        robot.clone(),
        StateLayout::Interleaved,
        task,
        at,
        horizon,
        start,
        &general,
    )
    .unwrap();
    c.set_stage_terms(Box::new(provider)).unwrap();
    c.set_expected_period(Duration::from_secs_f64(period))
        .unwrap();
    c.on_configure().unwrap();
    let n = robot.dof();
    let mut x: Vec<f64> = q0.iter().flat_map(|q| [*q, 0.0]).collect();
    let hold = robot.static_hold(&q0).unwrap();
    c.on_activate(&x, Some(hold.as_slice())).unwrap();
    writer.path_mut().poses.fill(target);
    writer.publish();
    let (mut q, mut qd) = (q0.clone(), vec![0.0; n]);
    let mut u = vec![0.0; n];
    let mut rk4 = model_urdf::Rk4Workspace::new(&robot);
    for k in 0..steps {
        let io = LoanedInterfaces {
            state: &x,
            command: &mut u,
        };
        let time = Duration::from_secs_f64(period * k as f64);
        c.try_update(time, Duration::from_secs_f64(period), io)
            .unwrap();
        println!("{} | {}", line(&x), line(&u));
        for _ in 0..4 {
            model_urdf::rk4_step(&robot, &mut rk4, &mut q, &mut qd, &u, period / 4.0).unwrap();
        }
        for i in 0..n {
            (x[2 * i], x[2 * i + 1]) = (q[i], qd[i]);
        }
    }
}
