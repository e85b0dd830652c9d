//! Outputs, general rows and a terminal set, end to end: a chain of four masses (nx = 8,
//! nu = 4) whose **last mass's position alone** is tracked (an output-space reference of one
//! value), with the **spring elongations** `x_{i+1} − x_i` bounded by soft general rows and a
//! **terminal set** on every velocity; configure, activate, a closed loop, a live retune.
//!
//! ```text
//! cargo run --release -p mpc-controller --example mass_spring_outputs
//! ```
//!
//! Every solver compiled in runs the same loop (riccati, the condensed active set, Clarabel;
//! OSQP with `--features osqp`); the `solver` parameter picks one at configure.

use mpc_config::params::ParamValue;
use mpc_controller::{backends, LoanedInterfaces, MpcController, ReturnType};
use nalgebra::DVector;
use std::time::Duration;

#[path = "common/chain.rs"]
mod chain;
use chain::MassSpringChain;

/// The parameters: an output `y = x₄` (the last position, state 6) weighed by `W`; the
/// diagonal weights only damp (the reference is in output space, so they weigh x around 0);
/// three soft rows on the elongations; a hard terminal set `|v_i| ≤ 0.3`.
pub const CONFIG: &str = r#"
mpc_controller:
  ros__parameters:
    joints: [mass1, mass2, mass3, mass4]
    prediction_horizon: 25
    dt: 0.02
    Q_diag: [0.0, 0.1, 0.0, 0.1, 0.0, 0.1, 0.0, 0.1]
    R_diag: [0.0001, 0.0001, 0.0001, 0.0001]
    S_diag: [0.001, 0.001, 0.001, 0.001]
    input_lower: [-5.0, -5.0, -5.0, -5.0]
    input_upper: [5.0, 5.0, 5.0, 5.0]
    C_data: [0, 0, 0, 0, 0, 0, 1, 0]
    W_diag: [100.0]
    terminal_C_data: [0, 0, 0, 0, 0, 0, 1, 0]
    terminal_W_diag: [1000.0]
    G_data: [-1, 0, 1, 0, 0, 0, 0, 0,
              0, 0, -1, 0, 1, 0, 0, 0,
              0, 0, 0, 0, -1, 0, 1, 0]
    constraint_lower: [-0.15, -0.15, -0.15]
    constraint_upper: [0.15, 0.15, 0.15]
    constraint_soft_indices: [0, 1, 2]
    constraint_soft_l1: [1000.0, 1000.0, 1000.0]
    constraint_soft_l2: [100.0, 100.0, 100.0]
    terminal_G_data: [0, 1, 0, 0, 0, 0, 0, 0,
                      0, 0, 0, 1, 0, 0, 0, 0,
                      0, 0, 0, 0, 0, 1, 0, 0,
                      0, 0, 0, 0, 0, 0, 0, 1]
    terminal_lower: [-0.3, -0.3, -0.3, -0.3]
    terminal_upper: [0.3, 0.3, 0.3, 0.3]
"#;

/// The chain the example controls (the model and the plant).
pub fn chain_model() -> MassSpringChain {
    MassSpringChain::new(4, 1.0, 20.0, 0.5, 0.02)
}

/// What one closed loop reached.
#[derive(Debug)]
pub struct Outcome {
    /// `|x₄ − target|` at the end.
    pub final_error: f64,
    /// The largest spring elongation seen.
    pub max_elongation: f64,
    /// Optimal cycles / all cycles.
    pub optimal: (u64, u64),
}

/// Runs the loop with `solver`: 2 s to 0.4 m, then a live retune of the damping (Q_diag on the
/// velocities ×10) and 2 s back to 0.1 m. The plant is the model itself.
pub fn run(solver: &str) -> Result<Outcome, Box<dyn std::error::Error>> {
    let dt = 0.02;
    let plant = chain_model();
    let mut ctrl = MpcController::new();
    ctrl.on_init()?;
    ctrl.load_parameters_yaml(CONFIG, None)?;
    ctrl.set_parameter("solver", ParamValue::String(solver.into()))?;
    ctrl.set_model(Box::new(chain_model()))?;
    ctrl.on_configure()?;
    let mut x = DVector::<f64>::zeros(8);
    let mut command = vec![0.0; 4];
    ctrl.on_activate(x.as_slice(), Some(&command))?;
    let reference = ctrl.reference_writer();
    let mut max_elongation: f64 = 0.0;
    let mut target = 0.4;
    reference.write(&[target])?;
    for cycle in 0..200 {
        if cycle == 100 {
            let q = [0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0];
            ctrl.set_parameter("Q_diag", ParamValue::DoubleArray(q.to_vec()))?;
            target = 0.1;
            reference.write(&[target])?;
        }
        let state = x.clone();
        let io = LoanedInterfaces {
            state: state.as_slice(),
            command: &mut command,
        };
        let time = Duration::from_secs_f64(cycle as f64 * dt);
        if ctrl.update(time, Duration::from_secs_f64(dt), io) != ReturnType::Ok {
            return Err(format!("{solver}: update {cycle} failed").into());
        }
        x = &plant.a * &x + &plant.b * DVector::from_column_slice(&command);
        for i in 0..3 {
            max_elongation = max_elongation.max((x[2 * i + 2] - x[2 * i]).abs());
        }
    }
    let stats = ctrl.stats();
    ctrl.on_deactivate()?;
    ctrl.on_cleanup()?;
    Ok(Outcome {
        final_error: (x[6] - target).abs(),
        max_elongation,
        optimal: (stats.optimal, stats.cycles),
    })
}

#[allow(dead_code)] // `main` is unused where a test includes this file
fn main() -> Result<(), Box<dyn std::error::Error>> {
    for kind in backends::available() {
        let o = run(kind.name())?;
        println!(
            "{}: last mass {:.1e} m from its target, largest elongation {:.3} m (soft bound 0.15), {} of {} cycles optimal",
            kind.name(),
            o.final_error,
            o.max_elongation,
            o.optimal.0,
            o.optimal.1
        );
    }
    Ok(())
}
