//! Command-line pieces shared by the `sim`, `solve`, `report` and `bench` subcommands of
//! `mpc-sim` and `rrbot`: backend and formulation, overriding a scenario's values, number
//! lists, printing, and the error type every subcommand returns.

use crate::scenario::{Overrides, ScenarioError};
use crate::settings::PredictionModel;
use clap::Args;
use mpc_config::config::{FormulationKind, SolverKind};
use mpc_config::estimator::EstimatorKind;

/// Which binary is running: its name in messages and its default output folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tool {
    /// The program name (`rrbot`, `mpc-sim`): messages start with it.
    pub name: &'static str,
    /// The folder runs are written under by default (`rrbot-out`).
    pub out_root: &'static str,
}

/// A comma-separated list of numbers (`0.1,0,-0.2,0`).
#[derive(Debug, Clone, PartialEq)]
pub struct Floats(pub Vec<f64>);

/// Parses `a,b,c` into numbers; the error names the first item that is not a finite number.
pub fn parse_floats(s: &str) -> Result<Floats, String> {
    s.split(',')
        .enumerate()
        .map(|(i, t)| {
            let t = t.trim();
            t.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("item {} (`{t}`) is not a finite number; expected comma-separated numbers such as 0.1,0,-0.2,0", i + 1))
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Floats)
}

/// Parses a backend name.
pub fn parse_solver(s: &str) -> Result<SolverKind, String> {
    SolverKind::parse(s).map_err(|e| e.message)
}

/// Parses a formulation name.
pub fn parse_formulation(s: &str) -> Result<FormulationKind, String> {
    FormulationKind::parse(s).map_err(|e| e.message)
}

/// Parses a prediction model name (`fixed`, `at_state`, `along_plan`).
pub fn parse_prediction_model(s: &str) -> Result<PredictionModel, String> {
    PredictionModel::parse(s).map_err(|e| e.message)
}

/// Parses `none | kalman` (the `estimator` parameter's values).
pub fn parse_estimator(s: &str) -> Result<EstimatorKind, String> {
    EstimatorKind::parse(s).map_err(|e| e.message)
}

/// Which QP backend and formulation, overriding the scenario's.
#[derive(Debug, Clone, Default, Args)]
pub struct BackendSelect {
    /// Solver, overriding the file's `solver` parameter: riccati (structured dual active set
    /// with Riccati solves, the default; `--formulation` does not apply to it), or a QP
    /// backend: activeset (native dual active set on the formulation's QP), clarabel
    /// (interior point) or osqp (ADMM, only when built with the `osqp` feature).
    #[arg(long, value_name = "BACKEND", value_parser = parse_solver)]
    pub solver: Option<SolverKind>,
    /// QP formulation, overriding the file's `formulation` parameter: condensed (states
    /// eliminated, cached Hessian) or sparse (states kept, dynamics as equalities).
    #[arg(long, value_name = "KIND", value_parser = parse_formulation)]
    pub formulation: Option<FormulationKind>,
}

/// Values of the simulation that can be overridden.
#[derive(Debug, Clone, Default, Args)]
pub struct SimOverrides {
    /// Simulated time in seconds, overriding `sim.duration` (the scenario's; 20 s for an
    /// arm's defaults).
    #[arg(long, value_name = "SECONDS")]
    pub duration: Option<f64>,
    /// Controller update rate in Hz, overriding `controller_manager.update_rate` (100 Hz for
    /// an arm's defaults and rrbot's scenarios). Must divide the physics rate
    /// (`sim.physics_rate`, 1000 Hz there: 100, 200, 500 or 1000 Hz work). The prediction step
    /// `dt` stays as configured.
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Amplitude of the sine reference in rad, on every joint (`sim.reference.amplitude`).
    #[arg(long, value_name = "RAD")]
    pub amplitude: Option<f64>,
    /// Frequency of the sine reference in Hz (`sim.reference.frequency`).
    #[arg(long, value_name = "HZ")]
    pub frequency: Option<f64>,
    /// Initial state q1,qd1,q2,qd2,... in rad and rad/s (`sim.initial_state`).
    #[arg(long, value_name = "Q1,QD1,Q2,QD2", allow_hyphen_values = true, value_parser = parse_floats)]
    pub initial_state: Option<Floats>,
    /// The controller's prediction model (`sim.prediction_model.kind`): fixed (linearised
    /// once at the start), at_state (re-linearised from the URDF at the measured state every
    /// cycle) or along_plan (along the last plan, after the command is written; the
    /// controller's `relinearize` says which stages).
    #[arg(long, value_name = "KIND", value_parser = parse_prediction_model)]
    pub prediction_model: Option<PredictionModel>,
    /// The controller's `estimator` (none, kalman), overriding the scenario's.
    #[arg(long, value_name = "KIND", value_parser = parse_estimator)]
    pub estimator: Option<EstimatorKind>,
}

impl SimOverrides {
    /// These overrides with the backend and formulation of `backend`.
    pub fn with_backend(&self, backend: &BackendSelect) -> Overrides {
        Overrides {
            solver: backend.solver,
            formulation: backend.formulation,
            duration: self.duration,
            rate: self.rate,
            amplitude: self.amplitude,
            frequency: self.frequency,
            initial_state: self.initial_state.as_ref().map(|f| f.0.clone()),
            prediction_model: self.prediction_model,
            estimator: self.estimator,
        }
    }
}

/// Writes `text` and a newline to stdout. A closed pipe (`mpc-sim solve | head`) ends the
/// output quietly instead of panicking as `println!` would; another write error is
/// [`CliError::Stdout`].
pub fn print_out(text: &str) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Stdout(e)),
        _ => Ok(()),
    }
}

/// Everything a subcommand can fail with.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Loading the scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Reading the arm's URDF into its defaults.
    #[error(transparent)]
    Arm(#[from] crate::arm::ArmError),
    /// Building or running the simulation.
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    /// Writing a run's outputs.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// Reading bags or plotting.
    #[error(transparent)]
    Report(#[from] mpc_report::ReportError),
    /// The benchmark.
    #[error(transparent)]
    Bench(#[from] crate::bench::BenchError),
    /// One solve.
    #[error(transparent)]
    Solve(#[from] crate::solve::SolveError),
    /// A parameter file (`solve --config` without an arm) is not a valid configuration.
    #[error("the parameter file: {0}")]
    Config(mpc_traits::ConfigError),
    /// A command-line value is out of range.
    #[error("{field}: {message}")]
    Argument {
        /// The option.
        field: &'static str,
        /// What is wrong and what is expected.
        message: String,
    },
    /// A child process or thread could not be started.
    #[error("{what}: {error}")]
    Process {
        /// What was being done.
        what: String,
        /// The OS error.
        error: std::io::Error,
    },
    /// An error of a subcommand defined by the binary itself (`rrbot live`).
    #[error(transparent)]
    Other(Box<dyn std::error::Error + Send + Sync>),
    /// Writing to stdout failed (other than a closed pipe).
    #[error("writing to stdout: {0}")]
    Stdout(std::io::Error),
    /// JSON output.
    #[error("writing JSON: {0}")]
    Json(serde_json::Error),
}

// `From` by hand, not `#[from]`: the message already shows the inner error, so it must not
// also be its `source()` (the CLI prints the source chain, which would repeat it).
impl From<mpc_traits::ConfigError> for CliError {
    fn from(e: mpc_traits::ConfigError) -> Self {
        Self::Config(e)
    }
}

impl From<serde_json::Error> for CliError {
    fn from(e: serde_json::Error) -> Self {
        Self::Json(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_parse_and_name_the_bad_item() {
        assert_eq!(parse_floats("0.1, -2,3").unwrap().0, [0.1, -2.0, 3.0]);
        let e = parse_floats("1,x,2").unwrap_err();
        assert!(e.contains("item 2 (`x`)"), "{e}");
        assert!(parse_floats("1,nan").is_err());
    }
}
