//! Bring your own model: a chain of four masses joined by springs (nx = 8, nu = 4), controlled
//! through the full ros2_control-shaped lifecycle, once with every QP backend compiled in.
//!
//! ```text
//! cargo run --release -p mpc-controller --example mass_spring_chain                   # activeset + clarabel
//! cargo run --release -p mpc-controller --example mass_spring_chain --features osqp   # + osqp
//! cargo run --release -p mpc-controller --example mass_spring_chain --no-default-features --features clarabel
//! ```
//!
//! The backends are cargo features of `mpc-controller`; the `solver` parameter picks one at
//! configure time. Nothing else in the user's code changes.

use mpc_config::params::ParamValue;
use mpc_controller::{backends, LoanedInterfaces, MpcController, ReturnType};
use nalgebra::DVector;

#[path = "common/chain.rs"]
mod chain;
use chain::MassSpringChain;
use std::time::{Duration, Instant};

const CONFIG: &str = r#"
mpc_controller:
  ros__parameters:
    joints: [mass1, mass2, mass3, mass4]
    prediction_horizon: 25
    dt: 0.02
    Q_diag: [50.0, 1.0, 50.0, 1.0, 50.0, 1.0, 50.0, 1.0]
    R_diag: [0.0001, 0.0001, 0.0001, 0.0001]
    S_diag: [0.001, 0.001, 0.001, 0.001]
    state_lower: [-1.0, -2.0, -1.0, -2.0, -1.0, -2.0, -1.0, -2.0]
    state_upper: [1.0, 2.0, 1.0, 2.0, 1.0, 2.0, 1.0, 2.0]
    velocity_indices: [1, 3, 5, 7]
    input_lower: [-5.0, -5.0, -5.0, -5.0]
    input_upper: [5.0, 5.0, 5.0, 5.0]
    input_rate_lower: [-100.0, -100.0, -100.0, -100.0]
    input_rate_upper: [100.0, 100.0, 100.0, 100.0]
    terminal_cost: dare
"#;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dt = 0.02;
    for kind in backends::available() {
        let model = MassSpringChain::new(4, 1.0, 20.0, 0.5, dt);
        // The plant: the same linear chain, simulated one control period per cycle.
        let plant = MassSpringChain::new(4, 1.0, 20.0, 0.5, dt);

        let mut ctrl = MpcController::new();
        ctrl.on_init()?;
        ctrl.load_parameters_yaml(CONFIG, None)?;
        ctrl.set_parameter("solver", ParamValue::String(kind.name().into()))?;
        ctrl.set_model(Box::new(model))?;
        ctrl.on_configure()?;
        println!(
            "{}: claims {:?} and reads {:?}",
            kind.name(),
            ctrl.command_interface_configuration().names,
            ctrl.state_interface_configuration().names
        );

        let mut x = DVector::from_column_slice(&[0.3, 0.0, -0.2, 0.0, 0.1, 0.0, -0.3, 0.0]);
        let mut command = vec![0.0; 4];
        ctrl.on_activate(x.as_slice(), Some(&command))?;
        // Move every mass to +0.25 m.
        let setpoint = [0.25, 0.0, 0.25, 0.0, 0.25, 0.0, 0.25, 0.0];
        ctrl.reference_writer().write(&setpoint)?;

        let t0 = Instant::now();
        for cycle in 0..150 {
            let state = x.clone();
            let io = LoanedInterfaces {
                state: state.as_slice(),
                command: &mut command,
            };
            let time = Duration::from_secs_f64(cycle as f64 * dt);
            if ctrl.update(time, Duration::from_secs_f64(dt), io) != ReturnType::Ok {
                return Err(format!("{}: update failed", kind.name()).into());
            }
            let u = DVector::from_column_slice(&command);
            x = &plant.a * &x + &plant.b * u;
        }
        let elapsed = t0.elapsed();
        let err = (0..4).map(|i| (x[2 * i] - 0.25).abs()).fold(0.0, f64::max);
        let stats = ctrl.stats();
        println!(
            "  3 s of control: max position error {err:.2e} m, {} optimal of {} cycles, {:.1} µs per cycle",
            stats.optimal,
            stats.cycles,
            elapsed.as_secs_f64() * 1e6 / stats.cycles as f64
        );
        ctrl.on_deactivate()?;
        ctrl.on_cleanup()?;
    }
    Ok(())
}
