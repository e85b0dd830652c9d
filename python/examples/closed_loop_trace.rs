//! A closed loop of the controller on its own prediction model, printed cycle by cycle with
//! every number in Rust's shortest round-trip form — the reference trace the Python package's
//! tests (`python/tests/test_bit_for_bit.py`) replay to check that `rust_mpc.Controller` gives
//! the same commands, bit for bit.
//!
//! ```text
//! cargo run --release -p mpc-python --example closed_loop_trace -- CONFIG.yaml STEPS X0 REFERENCE
//! ```
//!
//! It lives in the Python package's crate, though it uses no Python, so that it is built with
//! the wheel's dependency set (the same crates, features and profile as the controller inside
//! `rust_mpc`): after `pip install ./python` it costs one small compile.
//!
//! `CONFIG.yaml`: the controller's parameters with the model in `A_data`/`B_data`/`c_data`;
//! `X0`, `REFERENCE`: comma-separated values (the reference: a setpoint or an N-step
//! preview, written before the first cycle), or `REFERENCE` = `trajectory:FILE`, a joint
//! trajectory of the `joints` in order handed over before the first cycle (FILE: one point a
//! line, `time_from_start` in seconds then one position per joint, space-separated). At cycle `STEPS / 2` the loop retunes `Q_diag`
//! to twice its value (live). The plant is the model, `x⁺ = A x + B u + c`, evaluated here.
//! Each output line is one cycle: the state read, `|`, the command written.

use mpc_config::params::ParamValue;
use mpc_controller::{JointTrajectory, LoanedInterfaces, MpcController, TrajectoryPoint};
use mpc_traits::model::ModelBase;
use std::time::Duration;

mod common;
use common::{line, values};

/// The trajectory of `FILE` (see the crate docs) over `joints`.
fn trajectory(path: &str, joints: Vec<String>) -> JointTrajectory {
    let text = std::fs::read_to_string(path).expect("the trajectory file");
    let points = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            TrajectoryPoint {
                positions: v[1..].to_vec(),
                time_from_start: Duration::from_secs_f64(v[0]),
                ..Default::default()
            }
        })
        .collect();
    JointTrajectory {
        joint_names: joints,
        points,
        start_time: Duration::ZERO,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, config, steps, x0, reference] = &args[..] else {
        eprintln!("usage: closed_loop_trace CONFIG.yaml STEPS X0 REFERENCE");
        std::process::exit(2);
    };
    let steps: usize = steps.parse().expect("STEPS is a number");
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_file(std::path::Path::new(config), None)
        .unwrap();
    c.on_configure().unwrap();
    let model = c
        .config()
        .unwrap()
        .model
        .clone()
        .expect("A_data/B_data in the file");
    let (nx, nu) = (model.nx(), model.nu());
    let mut x = values(x0);
    c.on_activate(&x, None).unwrap();
    match reference.strip_prefix("trajectory:") {
        Some(path) => {
            let joints = match c.get_parameter("joints") {
                Some(ParamValue::StringArray(j)) => j,
                other => panic!("joints: {other:?}"),
            };
            c.set_trajectory(&trajectory(path, joints)).unwrap();
        }
        None => c.reference_writer().write(&values(reference)).unwrap(),
    }
    let q = match c.get_parameter("Q_diag") {
        Some(ParamValue::DoubleArray(q)) => q,
        other => panic!("Q_diag: {other:?}"),
    };
    let mut u = vec![0.0; nu];
    let dt_s = c.config().unwrap().dt;
    let dt = Duration::from_secs_f64(dt_s);
    for k in 0..steps {
        if k == steps / 2 {
            let doubled = q.iter().map(|v| 2.0 * v).collect();
            c.set_parameter("Q_diag", ParamValue::DoubleArray(doubled))
                .unwrap();
        }
        let io = LoanedInterfaces {
            state: &x,
            command: &mut u,
        };
        // The time as Python computes it (`0.01 * k`, then seconds to a Duration), so that a
        // trajectory is sampled at the same instants on both sides.
        let time = Duration::from_secs_f64(dt_s * k as f64);
        c.try_update(time, dt, io).unwrap();
        println!("{} | {}", line(&x), line(&u));
        let stage = model.stage(0);
        let (a, b, cc) = (stage.a, stage.b, stage.c);
        x = (0..nx)
            .map(|i| {
                let ax: f64 = (0..nx).map(|j| a[(i, j)] * x[j]).sum();
                let bu: f64 = (0..nu).map(|j| b[(i, j)] * u[j]).sum();
                ax + bu + cc[i]
            })
            .collect();
    }
}
