//! One MPC cycle outside the loop (`rrbot solve`, `mpc-sim solve`): the scenario's controller
//! configuration and prediction model (the `fixed` one, linearised at
//! `sim.prediction_model.linearize_at`), one state, one reference, one previous input — and
//! the whole solution.
//!
//! The solver is built exactly as the controller builds it at `on_configure`
//! ([`mpc_controller::DefaultSolverBuilder`]), and solved once from a cold start.

use crate::prediction::prediction_model;
use crate::scenario::Scenario;
use crate::sim::SimError;
use mpc_controller::{ControllerError, DefaultSolverBuilder, SolverBuilder};
use mpc_traits::mpc::MpcInput;
use mpc_traits::SolverError;
use serde::Serialize;
use std::sync::Arc;
use thiserror::Error;

/// Why the cycle could not be solved.
#[derive(Debug, Error)]
pub enum SolveError {
    /// The prediction model could not be built ([`SimError::Model`]).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The solver could not be built from the configuration.
    #[error("building the solver: {0}")]
    Build(ControllerError),
    /// The solver refused the input (wrong length, non-finite value) or failed to solve; or
    /// the configuration has no model ([`solve_config`]).
    #[error(transparent)]
    Input(#[from] SolverError),
}

// `From` by hand, not `#[from]`: the message already shows the inner error, so it must not
// also be its `source()` (the CLI prints the source chain, which would repeat it).
impl From<ControllerError> for SolveError {
    fn from(e: ControllerError) -> Self {
        Self::Build(e)
    }
}

/// The solution of one cycle, as printed by `solve`.
#[derive(Debug, Clone, Serialize)]
pub struct SolveReport {
    /// Scenario name.
    pub scenario: String,
    /// Backend.
    pub solver: String,
    /// QP formulation.
    pub formulation: String,
    /// Typed status (`Solved`, `MaxIterations`, `PrimalInfeasible`, ...).
    pub status: String,
    /// True when optimal.
    pub optimal: bool,
    /// The backend's own status code.
    pub native_status: i64,
    /// Iterations.
    pub iterations: u32,
    /// The MPC objective: the full cost with constants (`Σ (x−r)ᵀQ(x−r) + …`).
    pub objective: f64,
    /// The QP objective `½zᵀPz + qᵀz` the backend reports.
    pub qp_objective: f64,
    /// Primal residual.
    pub primal_residual: f64,
    /// Dual residual.
    pub dual_residual: f64,
    /// Solve time (µs).
    pub solve_time_us: f64,
    /// Data refresh time before the solve (µs).
    pub setup_time_us: f64,
    /// The input to apply now, `u₀` (N·m).
    pub u0: Vec<f64>,
    /// The planned inputs `u₀ … u_{N−1}`, one row per step.
    pub inputs: Vec<Vec<f64>>,
    /// The slacks of the soft state bounds, one row per step (`velocity_indices` order).
    pub slacks: Vec<Vec<f64>>,
    /// The predicted states `x₁ … x_N`, one row per step.
    pub predicted_states: Vec<Vec<f64>>,
    /// The cycle's state `x₀`, echoed.
    pub x0: Vec<f64>,
    /// The reference, echoed (nx or N·nx values).
    pub reference: Vec<f64>,
    /// `u₋₁`, echoed.
    pub u_prev: Vec<f64>,
}

fn rows(v: &[f64], width: usize) -> Vec<Vec<f64>> {
    if width == 0 {
        return Vec::new();
    }
    v.chunks(width).map(|c| c.to_vec()).collect()
}

/// The default reference of a scenario for `solve`: its sine at `t = 0`, as the
/// simulation sends it (setpoint or preview). Allocates.
pub fn default_reference(scenario: &Scenario) -> Vec<f64> {
    let mut r = crate::reference::SineReference::on_grid(
        scenario.sim.reference.clone(),
        std::time::Duration::from_nanos(scenario.period_ns()).as_secs_f64(),
        scenario.config.dt,
        scenario.config.spec.horizon,
    );
    r.message(0.0).to_vec()
}

/// Solves one cycle of `scenario`'s MPC at `x0` with `reference` and `u_prev` (applied one
/// control period ago: the first rate row allows `rate · period`), with the `fixed` model
/// whatever `sim.prediction_model.kind`, from a cold start. Refuses a model that cannot be
/// built ([`SolveError::Sim`]), a solver the configuration cannot build
/// ([`SolveError::Build`]) and inputs of the wrong length or not finite, or a failed solve
/// ([`SolveError::Input`]). Allocates (setup time): the model's matrix exponential, the
/// solver, the report.
pub fn solve_once(
    scenario: &Scenario,
    x0: &[f64],
    reference: &[f64],
    u_prev: &[f64],
) -> Result<SolveReport, SolveError> {
    let robot = &scenario.robot.model;
    let period = std::time::Duration::from_nanos(scenario.period_ns());
    // The prediction grid's first interval is the control period, as in the simulation.
    let mut on_grid = scenario.config.clone();
    on_grid.control_period = period.as_secs_f64();
    let config = &on_grid;
    let pm = prediction_model(robot, &scenario.sim.prediction_model, config.dt)
        .map_err(SimError::from)?;
    let mut solver = DefaultSolverBuilder.build(Arc::new(pm.model), config)?;
    let input = MpcInput {
        x0,
        reference,
        u_prev,
        // `u_prev` was applied one control period ago, as in the simulation.
        first_step_scale: config.first_step_scale(period),
        input_reference: &[],
    };
    input.validate(solver.dims())?;
    let outcome = solver.solve(&input)?;
    let dims = solver.dims();
    let info = outcome.info;
    Ok(SolveReport {
        scenario: scenario.name.clone(),
        solver: solver.backend().to_string(),
        formulation: config.formulation.name().to_string(),
        status: format!("{:?}", info.status),
        optimal: info.status.is_optimal(),
        native_status: info.native_status,
        iterations: info.iterations,
        objective: outcome.cost,
        qp_objective: info.objective,
        primal_residual: info.primal_residual,
        dual_residual: info.dual_residual,
        solve_time_us: info.solve_time.as_secs_f64() * 1e6,
        setup_time_us: outcome.refresh_time.as_secs_f64() * 1e6,
        u0: solver.inputs()[..dims.nu].to_vec(),
        inputs: rows(solver.inputs(), dims.nu),
        slacks: rows(solver.slacks(), dims.n_soft),
        predicted_states: rows(solver.predicted_states(), dims.nx),
        x0: x0.to_vec(),
        reference: reference.to_vec(),
        u_prev: u_prev.to_vec(),
    })
}

/// The whole plan of one cycle of a user's own discrete model, as `mpc-sim solve --config`
/// prints it: enough for any independent tool to check it.
#[derive(Debug, Clone, Serialize)]
pub struct PlanReport {
    /// The solver that solved it (its registered name).
    pub solver: String,
    /// Typed status (`Solved`, `MaxIterations`, `PrimalInfeasible`, ...).
    pub status: String,
    /// True when optimal.
    pub optimal: bool,
    /// Iterations.
    pub iterations: u32,
    /// The MPC objective: the full cost with constants (docs/formulation.md).
    pub objective: f64,
    /// The planned inputs `u₀ … u_{N−1}`, one row per step (N × nu).
    pub u: Vec<Vec<f64>>,
    /// The states `x₀ … x_N`, one row per step (N+1 × nx; `x₀` the measured state).
    pub x: Vec<Vec<f64>>,
    /// The per-step slacks, one row per step (N × n_soft: the soft state indices, then the
    /// soft general rows).
    pub slacks: Vec<Vec<f64>>,
    /// The slacks of the soft terminal rows.
    pub terminal_slacks: Vec<f64>,
    /// The cycle's state `x₀`, echoed.
    pub x0: Vec<f64>,
    /// The reference, echoed (one setpoint of `reference_dim` values, or N of them).
    pub reference: Vec<f64>,
    /// `u₋₁`, echoed.
    pub u_prev: Vec<f64>,
}

/// Solves one cycle of `config`'s problem with its own model (`A_data`/`B_data`/`c_data`)
/// from a cold start at `x0`, `reference`, `u_prev` (at the loop rate `1/dt`), with the
/// solver the configuration names, built as the controller builds it at configure. Refuses a
/// configuration without a model and inputs of the wrong length or not finite, or a failed
/// solve ([`SolveError::Input`]), and a solver it cannot build ([`SolveError::Build`]).
/// Allocates (setup time): the solver and the report.
pub fn solve_config(
    config: &mpc_config::config::MpcConfig,
    x0: &[f64],
    reference: &[f64],
    u_prev: &[f64],
) -> Result<PlanReport, SolveError> {
    let model = config.model.clone().ok_or_else(|| {
        SolveError::Input(SolverError::InvalidData(
            "the configuration has no model: give A_data and B_data (row-major)".into(),
        ))
    })?;
    let mut solver = DefaultSolverBuilder.build(Arc::new(model), config)?;
    let input = MpcInput {
        x0,
        reference,
        u_prev,
        first_step_scale: 1.0,
        input_reference: &[],
    };
    input.validate(solver.dims())?;
    let outcome = solver.solve(&input)?;
    let dims = solver.dims();
    let mut x = vec![x0.to_vec()];
    x.extend(rows(solver.predicted_states(), dims.nx));
    let slacks = solver.slacks();
    let per_step = dims.horizon * dims.n_soft;
    Ok(PlanReport {
        solver: solver.backend().to_string(),
        status: format!("{:?}", outcome.info.status),
        optimal: outcome.info.status.is_optimal(),
        iterations: outcome.info.iterations,
        objective: outcome.cost,
        u: rows(solver.inputs(), dims.nu),
        x,
        slacks: rows(&slacks[..per_step], dims.n_soft),
        terminal_slacks: slacks[per_step..].to_vec(),
        x0: x0.to_vec(),
        reference: reference.to_vec(),
        u_prev: u_prev.to_vec(),
    })
}
