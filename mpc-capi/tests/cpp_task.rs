//! The C++ test program `tests/cpp/task.cpp` (g++ `-std=c++17 -Wall -Wextra -Werror` against
//! the static library) drives task space through the C ABI on the RRBot: every refusal of
//! `mpc_set_task`, `mpc_task_write_pose` and `mpc_task_write_path` with its status and the
//! argument named, a path of equal poses equal to the pose, a second configure, and a closed
//! loop with no heap operation in any update. Its trace (the bits of every cycle's state and
//! command) must equal, bit for bit, the Rust controller's built here by hand with the same
//! task — mpc-task's provider over `task_general_terms`, the output-cost parameters written
//! out — on model-urdf's RK4 plant in the same four sub-steps.

use model_urdf::{
    rk4_step, urdf_time_varying_model, RigidBodyModel, Rk4Workspace, UrdfModelSource,
};
use mpc_config::params::ParamValue;
use mpc_controller::{LoanedInterfaces, MpcController};
use mpc_task::stage_terms::task_general_terms;
use mpc_task::{frame_pose, FrameTask, StateLayout, TaskPlacement, TaskStageTerms, TaskTerm};
use std::process::Command;
use std::time::Duration;

mod common;
use common::{build_program, gxx_available, scratch_dir, workspace};

const FRAME: &str = "tool_link";
const WEIGHTS: [f64; 2] = [1.0e4, 1.0e2];
const Q0: [f64; 2] = [0.3, -0.4];
const Q_TARGET: [f64; 2] = [0.5, -0.1];
const PERIOD: f64 = 0.001;
const STEPS: usize = 150;
const YAML: &str = "joints: [joint1, joint2]\ndt: 0.01\nprediction_horizon: 20\n\
    Q_diag: [0.0, 0.1, 0.0, 0.1]\nR_diag: [0.0001, 0.0001]\ninput_lower: [-40.0, -40.0]\n\
    input_upper: [40.0, 40.0]\nterminal_cost: scaled_q\nterminal_cost_scale: 10.0\n\
    solver: riccati\nprediction_model: along_plan\n";

fn csv(v: &[f64]) -> String {
    v.iter().map(f64::to_string).collect::<Vec<_>>().join(",")
}

/// The target pose `x, y, z, w, qx, qy, qz`: the tool's at `Q_TARGET`.
fn target(robot: &RigidBodyModel, task: &FrameTask) -> [f64; 7] {
    let mut kin = robot.kinematics_workspace();
    let p = frame_pose(robot, &mut kin, task.frame(), &Q_TARGET).unwrap();
    let q = p.orientation.coords;
    [
        p.position.x,
        p.position.y,
        p.position.z,
        q[3],
        q[0],
        q[1],
        q[2],
    ]
}

/// The Rust controller's trace: every cycle's state and command.
fn rust_trace(urdf: &str, robot: &RigidBodyModel, pose: &[f64; 7]) -> Vec<(Vec<f64>, Vec<f64>)> {
    let task = FrameTask::new(
        robot,
        FRAME,
        &[
            (TaskTerm::Position, [WEIGHTS[0]; 3]),
            (TaskTerm::Orientation, [WEIGHTS[1]; 3]),
        ],
    )
    .unwrap();
    let (ny, nx, horizon) = (task.ny(), 2 * robot.dof(), 20);
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(YAML, None).unwrap();
    let d = ParamValue::DoubleArray;
    for (name, value) in [
        ("C_data", d(vec![0.0; ny * nx])),
        ("W_diag", d(task.weights().to_vec())),
        ("output_offset", d(vec![0.0; ny])),
        ("output_reference", ParamValue::String("outputs".into())),
    ] {
        c.set_parameter(name, value).unwrap();
    }
    let source = UrdfModelSource {
        urdf: urdf.to_string(),
        linearize_at: Q0.to_vec(),
    };
    let joints = ["joint1".to_string(), "joint2".to_string()];
    let (model, linearizer) = urdf_time_varying_model(&source, &joints, 0.01).unwrap();
    c.set_model(Box::new(model)).unwrap();
    c.set_linearizer(Box::new(linearizer)).unwrap();
    let mut kin = robot.kinematics_workspace();
    let start = frame_pose(robot, &mut kin, task.frame(), &Q0).unwrap();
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
    c.set_expected_period(Duration::from_secs_f64(PERIOD))
        .unwrap();
    c.on_configure().unwrap();
    let mut x = vec![Q0[0], 0.0, Q0[1], 0.0];
    c.on_activate(&x, None).unwrap();
    let target = mpc_task::PoseReference::new(
        [pose[0], pose[1], pose[2]],
        [pose[3], pose[4], pose[5], pose[6]],
    )
    .unwrap();
    writer.path_mut().poses.fill(target);
    writer.publish();
    let (mut q, mut qd, mut u) = (Q0.to_vec(), vec![0.0; 2], vec![0.0; 2]);
    let mut rk4 = Rk4Workspace::new(robot);
    let mut trace = Vec::new();
    for k in 0..STEPS {
        let io = LoanedInterfaces {
            state: &x,
            command: &mut u,
        };
        let time = Duration::try_from_secs_f64(k as f64 * PERIOD).unwrap();
        c.try_update(time, Duration::try_from_secs_f64(PERIOD).unwrap(), io)
            .unwrap();
        trace.push((x.clone(), u.clone()));
        for _ in 0..4 {
            rk4_step(robot, &mut rk4, &mut q, &mut qd, &u, PERIOD / 4.0).unwrap();
        }
        for i in 0..2 {
            (x[2 * i], x[2 * i + 1]) = (q[i], qd[i]);
        }
    }
    trace
}

/// The doubles of a line's hexadecimal bit patterns.
fn bits(part: &str) -> Vec<f64> {
    part.split_whitespace()
        .map(|b| f64::from_bits(u64::from_str_radix(b, 16).expect("16 hex digits")))
        .collect()
}

#[test]
fn cpp_program_tracks_a_task_through_the_c_abi_as_the_rust_controller() {
    if !gxx_available() {
        return;
    }
    let urdf_path = workspace().join("rrbot/description/rrbot.urdf");
    let urdf = std::fs::read_to_string(&urdf_path).unwrap();
    let robot = RigidBodyModel::from_urdf_str(&urdf).unwrap();
    let task = FrameTask::new(&robot, FRAME, &[(TaskTerm::Position, [1.0; 3])]).unwrap();
    let pose = target(&robot, &task);
    let dir = scratch_dir("task");
    let config = dir.join("controller.yaml");
    std::fs::write(&config, YAML).unwrap();
    let exe = build_program("task", &dir);
    let out = Command::new(&exe)
        .arg(&urdf_path)
        .arg(&config)
        .arg(FRAME)
        .arg(csv(&WEIGHTS))
        .arg(csv(&Q0))
        .arg(csv(&pose))
        .arg(STEPS.to_string())
        .arg(PERIOD.to_string())
        .output()
        .expect("run the C++ program");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let summary: Vec<&str> = stdout.lines().filter(|l| !l.starts_with('T')).collect();
    println!("{}", summary.join("\n"));
    assert!(
        out.status.success(),
        "C++ program failed:\n{}\n{stderr}",
        summary.join("\n")
    );
    let cpp: Vec<(Vec<f64>, Vec<f64>)> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix('T'))
        .map(|l| {
            let (x, u) = l.split_once('|').expect("x | u");
            (bits(x), bits(u))
        })
        .collect();
    let rust = rust_trace(&urdf, &robot, &pose);
    assert_eq!(cpp.len(), STEPS);
    for (k, (c, r)) in cpp.iter().zip(&rust).enumerate() {
        let same = |a: &[f64], b: &[f64]| {
            a.iter()
                .map(|v| v.to_bits())
                .eq(b.iter().map(|v| v.to_bits()))
        };
        assert!(
            same(&c.0, &r.0) && same(&c.1, &r.1),
            "cycle {k}: C ABI x {:?} u {:?} != Rust x {:?} u {:?}",
            c.0,
            c.1,
            r.0,
            r.1
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
