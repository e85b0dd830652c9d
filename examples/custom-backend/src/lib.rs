//! # custom-backend (example, not published)
//!
//! How a user plugs code of their own into [`MpcController`] through its two seams:
//!
//! - **a QP backend**: [`Counting`] wraps any [`QpBackend`](mpc_traits::solver::QpBackend)
//!   (here the active-set solver) and counts the calls the controller makes. Its factory is
//!   registered by name in a [`BackendRegistry`] next to the built-in backends, the registry
//!   is handed to the controller as its solver builder, and the YAML selects the backend with
//!   `solver: counting` like a built-in one;
//! - **a prediction model**: [`Cart`] implements [`ModelBase`](mpc_traits::model::ModelBase)
//!   (a cart with viscous friction, discretised exactly) and is given to the controller with
//!   `set_model`.
//!
//! [`run`] drives the controller through its lifecycle — init, parameters, configure,
//! activate, updates against the simulated cart, deactivate, cleanup, a second configure,
//! shutdown — and reports what the counting backend saw. `cargo run -p custom-backend` prints
//! it; the crate's tests check it.
//!
//! ```
//! let run = custom_backend::run().unwrap();
//! assert_eq!(run.backend, "counting");
//! assert!((run.final_state[0] - custom_backend::TARGET).abs() < 1e-2);
//! ```
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod cart;
mod counting;

pub use cart::Cart;
pub use counting::{CallCounts, Counting};

use mpc_controller::backends::BackendRegistry;
use mpc_controller::{CommandSource, LoanedInterfaces, MpcController};
use solver_activeset::ActiveSetSolver;
use std::error::Error;
use std::sync::Arc;
use std::time::Duration;

/// The controller's parameters: ros2_control form, the backend chosen by name.
pub const PARAMETERS: &str = r#"
mpc_controller:
  ros__parameters:
    joints: [cart]
    solver: counting
    dt: 0.05
    prediction_horizon: 30
    Q_diag: [10.0, 1.0]
    R_diag: [0.01]
    S_diag: [0.1]
    input_lower: [-5.0]
    input_upper: [5.0]
    input_rate_lower: [-50.0]
    input_rate_upper: [50.0]
    terminal_cost: dare
"#;

/// The position the cart is sent to (m).
pub const TARGET: f64 = 1.0;
/// Control period = prediction step (s).
pub const DT: f64 = 0.05;
/// Cycles of the first activation (10 s).
pub const CYCLES: u64 = 200;
/// Cycles after the reconfigure.
pub const CYCLES_AFTER_RECONFIGURE: u64 = 10;

/// What [`run`] observed.
#[derive(Debug, Clone)]
pub struct Run {
    /// The backend the controller ran, as it names itself.
    pub backend: String,
    /// The cart's state `[p, v]` at the end of the first activation.
    pub final_state: [f64; 2],
    /// Cycles whose command was an optimal solve's `u₀`.
    pub optimal_cycles: u64,
    /// Backend setups (one per configure).
    pub setups: u64,
    /// Solves run by the backend.
    pub solves: u64,
    /// Warm starts the controller gave the backend.
    pub warm_starts: u64,
    /// Iterations over all solves.
    pub iterations: u64,
}

/// The registry: the built-in backends, and `counting` (a counting wrapper around the
/// active-set solver) counting into `counts`.
pub fn registry(counts: &Arc<CallCounts>) -> Result<BackendRegistry, Box<dyn Error>> {
    let mut backends = BackendRegistry::builtin();
    backends.register_factory(
        "counting",
        Counting::<ActiveSetSolver>::factory(counts.clone()),
    )?;
    Ok(backends)
}

/// A controller with the cart model, the registry as solver builder and [`PARAMETERS`]
/// loaded: unconfigured, ready for `on_configure`.
pub fn controller(cart: &Cart, backends: BackendRegistry) -> Result<MpcController, Box<dyn Error>> {
    let mut c = MpcController::new();
    c.on_init()?;
    c.load_parameters_yaml(PARAMETERS, None)?;
    c.set_model(Box::new(cart.clone()))?;
    c.set_solver_builder(Box::new(backends))?;
    Ok(c)
}

/// Runs `cycles` updates from state `x` against the simulated cart; returns the final state
/// and the number of cycles with an optimal command.
fn drive(
    c: &mut MpcController,
    cart: &Cart,
    mut x: [f64; 2],
    cycles: u64,
) -> Result<([f64; 2], u64), Box<dyn Error>> {
    let period = Duration::from_secs_f64(DT);
    let mut u = [0.0];
    let mut optimal = 0;
    for k in 0..cycles {
        let io = LoanedInterfaces {
            state: &x,
            command: &mut u,
        };
        let report = c.try_update(period * k as u32, period, io)?;
        optimal += u64::from(report.source == CommandSource::Optimal);
        x = cart.step(x, u[0]);
    }
    Ok((x, optimal))
}

/// The whole lifecycle with the user's backend and model (see the crate docs).
pub fn run() -> Result<Run, Box<dyn Error>> {
    let counts = Arc::new(CallCounts::default());
    let cart = Cart::new(2.0, 0.5, DT)?;
    let mut c = controller(&cart, registry(&counts)?)?;
    c.on_configure()?;
    let backend = c.solver().map_or("", |s| s.backend()).to_string();

    let reference = c.reference_writer();
    let x0 = [0.0, 0.0];
    c.on_activate(&x0, None)?;
    reference.write(&[TARGET, 0.0])?;
    let (final_state, optimal_cycles) = drive(&mut c, &cart, x0, CYCLES)?;
    c.on_deactivate()?;

    // A reconfigure builds (sets up) the backend again.
    c.on_cleanup()?;
    c.on_configure()?;
    c.on_activate(&final_state, None)?;
    drive(&mut c, &cart, final_state, CYCLES_AFTER_RECONFIGURE)?;
    c.on_shutdown()?;

    Ok(Run {
        backend,
        final_state,
        optimal_cycles,
        setups: counts.setups(),
        solves: counts.solves(),
        warm_starts: counts.warm_starts(),
        iterations: counts.iterations(),
    })
}
