//! A closed loop of the controller on a URDF arm, with the prediction model built as the Rust
//! simulator builds it (`mpc_sim::prediction::prediction_model` at q = 0, and the URDF's
//! linearizer for `prediction_model: at_state | along_plan`), printed cycle by cycle in Rust's
//! shortest round-trip form — the reference trace `python/tests/test_urdf_prediction.py`
//! replays to check that `rust_mpc.Controller.set_urdf` plans as the Rust controller does.
//!
//! ```text
//! cargo run --release -p mpc-python --example urdf_trace -- CONFIG.yaml ROBOT.urdf STEPS PERIOD X0 REFERENCE
//! ```
//!
//! `CONFIG.yaml`: the controller's parameters without a model (the URDF gives it); `PERIOD`:
//! the control period in seconds (the expected period; the time of cycle `k` is `k·PERIOD`);
//! `X0`, `REFERENCE`: comma-separated values (the start state, at rest or not, and a
//! setpoint written before the first cycle). The plant is the URDF itself, integrated by
//! model-urdf's RK4 in four steps per period under the held command. Each output line is
//! one cycle: the state read, `|`, the command written, `|`, the whole planned input
//! sequence `u_0 … u_{N-1}` (row-major).

use mpc_config::config::PredictionModel;
use mpc_config::params::ParamValue;
use mpc_controller::{LoanedInterfaces, MpcController};
use mpc_sim::settings::PredictionModelSettings;
use std::time::Duration;

mod common;
use common::{line, values};

/// The controller of `config`, given the URDF's model as the simulator does.
fn controller(config: &str, robot: &model_urdf::RigidBodyModel, period: f64) -> MpcController {
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_file(std::path::Path::new(config), None)
        .unwrap();
    let dt = match c.get_parameter("dt") {
        Some(ParamValue::Double(dt)) => dt,
        other => panic!("dt: {other:?}"),
    };
    let kind = match c.get_parameter("prediction_model") {
        Some(ParamValue::String(k)) => PredictionModel::parse(&k).unwrap(),
        _ => PredictionModel::Fixed,
    };
    let settings = PredictionModelSettings {
        kind: mpc_sim::settings::PredictionModel::Fixed,
        linearize_at: vec![0.0; robot.dof()],
        affine: true,
    };
    let prediction = mpc_sim::prediction::prediction_model(robot, &settings, dt).unwrap();
    c.set_model(Box::new(prediction.model)).unwrap();
    if kind.is_time_varying() {
        c.set_linearizer(Box::new(robot.linearizer())).unwrap();
    }
    c.set_expected_period(Duration::from_secs_f64(period))
        .unwrap();
    c.on_configure().unwrap();
    c
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, config, urdf, steps, period, x0, reference] = &args[..] else {
        eprintln!("usage: urdf_trace CONFIG.yaml ROBOT.urdf STEPS PERIOD X0 REFERENCE");
        std::process::exit(2);
    };
    let robot = model_urdf::RigidBodyModel::from_urdf_str(
        &std::fs::read_to_string(urdf).expect("the URDF file"),
    )
    .expect("a URDF arm");
    let (steps, period): (usize, f64) = (steps.parse().unwrap(), period.parse().unwrap());
    let mut c = controller(config, &robot, period);
    let n = robot.dof();
    let mut x = values(x0);
    c.on_activate(&x, None).unwrap();
    c.reference_writer().write(&values(reference)).unwrap();
    let mut u = vec![0.0; n];
    let mut rk4 = model_urdf::Rk4Workspace::new(&robot);
    let (mut q, mut qd): (Vec<f64>, Vec<f64>) = (
        x.iter().step_by(2).copied().collect(),
        x.iter().skip(1).step_by(2).copied().collect(),
    );
    for k in 0..steps {
        let io = LoanedInterfaces {
            state: &x,
            command: &mut u,
        };
        // The time as Python computes it (`period * k`, then seconds to a Duration).
        let time = Duration::from_secs_f64(period * k as f64);
        c.try_update(time, Duration::from_secs_f64(period), io)
            .unwrap();
        let plan = c.solver().expect("configured").inputs();
        println!("{} | {} | {}", line(&x), line(&u), line(plan));
        for _ in 0..4 {
            model_urdf::rk4_step(&robot, &mut rk4, &mut q, &mut qd, &u, period / 4.0).unwrap();
        }
        for i in 0..n {
            (x[2 * i], x[2 * i + 1]) = (q[i], qd[i]);
        }
    }
}
