//! `solve`: one MPC cycle of a scenario's controller, printed as JSON.

use crate::cli::args::{parse_floats, print_out, BackendSelect, CliError, Floats};
use crate::scenario::Scenario;
use crate::solve::{default_reference, solve_config, solve_once};
use clap::Args;
use mpc_config::config::MpcConfig;
use serde::Serialize;
use std::path::Path;

/// The inputs of the cycle (`solve`'s options besides the scenario).
#[derive(Debug, Clone, Args)]
pub struct SolveInputs {
    /// Measured state x0 = q1,qd1,q2,qd2,... (rad, rad/s). Default: the scenario's initial
    /// state.
    #[arg(long, value_name = "Q1,QD1,Q2,QD2", allow_hyphen_values = true, value_parser = parse_floats)]
    pub x0: Option<Floats>,
    /// Reference: nx values (one setpoint for every step) or N·nx values (a trajectory
    /// r1..rN, step-major). Default: the scenario's sine at t = 0, as the simulation sends
    /// it.
    #[arg(long, value_name = "R1,R2,...", allow_hyphen_values = true, value_parser = parse_floats)]
    pub reference: Option<Floats>,
    /// Previous applied input u_-1 = tau1,tau2,... (N m), the start of the effort-rate
    /// constraint. Default: zero.
    #[arg(long, value_name = "U1,U2", allow_hyphen_values = true, value_parser = parse_floats)]
    pub u_prev: Option<Floats>,
    /// Print the JSON on one line.
    #[arg(long)]
    pub compact: bool,
}

/// `solve`: one cycle of `scenario` with `inputs` (defaults filled in), as JSON on stdout.
/// Refuses what [`solve_once`] refuses ([`CliError::Solve`]).
pub fn run(scenario: &Scenario, inputs: &SolveInputs) -> Result<(), CliError> {
    let given = |f: &Option<Floats>| f.as_ref().map(|f| f.0.clone());
    let x0 = given(&inputs.x0).unwrap_or_else(|| scenario.sim.initial_state.clone());
    let reference = given(&inputs.reference).unwrap_or_else(|| default_reference(scenario));
    let u_prev = given(&inputs.u_prev).unwrap_or_else(|| vec![0.0; scenario.config.nu()]);
    print_json(
        &solve_once(scenario, &x0, &reference, &u_prev)?,
        inputs.compact,
    )
}

/// `solve --config FILE` without an arm: one cycle of the file's own model, the whole plan
/// as JSON. Defaults: `x0` the file's `initial_state` (else 0), the reference 0 (one
/// setpoint of the reference's dimension), `u₋₁` 0. Refuses a file that is not a valid
/// configuration ([`CliError::Config`]) and what [`solve_config`] refuses
/// ([`CliError::Solve`]).
pub fn run_config(
    path: &Path,
    backend: &BackendSelect,
    inputs: &SolveInputs,
) -> Result<(), CliError> {
    let mut config = MpcConfig::from_yaml_file(path, None)?;
    if let Some(s) = backend.solver {
        config.solver = Some(s.name().to_string());
    }
    if let Some(f) = backend.formulation {
        config.formulation = f;
    }
    let (nx, nu) = (config.nx(), config.nu());
    let given = |f: &Option<Floats>| f.as_ref().map(|f| f.0.clone());
    let x0 = given(&inputs.x0)
        .or_else(|| config.initial_state.clone())
        .unwrap_or_else(|| vec![0.0; nx]);
    let reference =
        given(&inputs.reference).unwrap_or_else(|| vec![0.0; config.spec.reference_dim(nx)]);
    let u_prev = given(&inputs.u_prev).unwrap_or_else(|| vec![0.0; nu]);
    print_json(
        &solve_config(&config, &x0, &reference, &u_prev)?,
        inputs.compact,
    )
}

fn print_json(report: &impl Serialize, compact: bool) -> Result<(), CliError> {
    let json = if compact {
        serde_json::to_string(report)?
    } else {
        serde_json::to_string_pretty(report)?
    };
    print_out(&json)?;
    Ok(())
}
