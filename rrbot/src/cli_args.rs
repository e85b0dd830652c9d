//! Command-line pieces shared by `rrbot sim`, `solve`, `report --demo` and `bench`: choosing
//! a scenario, overriding its values, number lists, and the error type every subcommand
//! returns.

use clap::Args;
use mpc_config::config::{FormulationKind, SolverKind};
use rrbot::scenario::{Overrides, Scenario, ScenarioError};
use std::path::PathBuf;

/// A comma-separated list of numbers (`0.1,0,-0.2,0`).
#[derive(Debug, Clone, PartialEq)]
pub struct Floats(pub Vec<f64>);

/// Parses `a,b,c` into numbers; the error names the item that is not one.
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

/// Which scenario, with which backend and formulation.
#[derive(Debug, Clone, Args)]
pub struct ScenarioSelect {
    /// Built-in scenario to run: `seed` (the original's values: N=20, dt=0.01, no terminal
    /// cost; the upright arm is expected to fall), `hard-baseline` (seed with hard velocity
    /// bounds) or `tracking` (the recommended setup: DARE terminal cost, affine model,
    /// reference preview).
    #[arg(long, short = 's', value_name = "NAME", default_value = "tracking")]
    pub scenario: String,
    /// A scenario YAML file to run instead of a built-in one: a ros2_control parameter file
    /// (`mpc_controller: ros__parameters: {...}`, optionally `controller_manager:
    /// ros__parameters: {update_rate: ...}`) with an optional `sim:` section (duration,
    /// physics_rate, initial_state, reference, prediction_model). See rrbot/config/*.yaml.
    #[arg(long, short = 'c', value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// QP backend, overriding the file's `solver` parameter: activeset (native dual active
    /// set, the default), clarabel (interior point) or osqp (ADMM, only when built with the
    /// `osqp` feature).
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
    /// Simulated time in seconds, overriding `sim.duration` (65 s in the built-in scenarios).
    #[arg(long, value_name = "SECONDS")]
    pub duration: Option<f64>,
    /// Controller update rate in Hz, overriding `controller_manager.update_rate` (100 Hz in
    /// the built-in scenarios). Must divide the physics rate (1000 Hz): 100, 200, 500 or
    /// 1000 Hz work. The prediction step `dt` stays as configured.
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Amplitude of the sine reference in rad, on every joint (`sim.reference.amplitude`).
    #[arg(long, value_name = "RAD")]
    pub amplitude: Option<f64>,
    /// Frequency of the sine reference in Hz (`sim.reference.frequency`).
    #[arg(long, value_name = "HZ")]
    pub frequency: Option<f64>,
    /// Initial state q1,qd1,q2,qd2 in rad and rad/s (`sim.initial_state`).
    #[arg(long, value_name = "Q1,QD1,Q2,QD2", allow_hyphen_values = true, value_parser = parse_floats)]
    pub initial_state: Option<Floats>,
}

impl ScenarioSelect {
    /// Loads the scenario with these and `sim`'s overrides.
    pub fn load(&self, sim: &SimOverrides) -> Result<Scenario, ScenarioError> {
        let o = Overrides {
            solver: self.solver,
            formulation: self.formulation,
            duration: sim.duration,
            rate: sim.rate,
            amplitude: sim.amplitude,
            frequency: sim.frequency,
            initial_state: sim.initial_state.as_ref().map(|f| f.0.clone()),
        };
        match &self.config {
            Some(path) => Scenario::from_file(path, &o),
            None => Scenario::builtin(&self.scenario, &o),
        }
    }
}

/// Writes `text` and a newline to stdout. A closed pipe (`rrbot solve | head`) ends the
/// output quietly instead of panicking as `println!` would.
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
    /// Building or running the simulation.
    #[error(transparent)]
    Sim(#[from] rrbot::sim::SimError),
    /// Writing a run's outputs.
    #[error(transparent)]
    Output(#[from] rrbot::output::OutputError),
    /// Reading bags or plotting.
    #[error(transparent)]
    Report(#[from] mpc_report::ReportError),
    /// The benchmark.
    #[error(transparent)]
    Bench(#[from] rrbot::bench::BenchError),
    /// One solve.
    #[error(transparent)]
    Solve(#[from] rrbot::solve::SolveError),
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
    /// A live run over DDS.
    #[cfg(feature = "dds")]
    #[error(transparent)]
    Live(#[from] rrbot::live::LiveError),
    /// Writing to stdout failed (other than a closed pipe).
    #[error("writing to stdout: {0}")]
    Stdout(std::io::Error),
    /// JSON output.
    #[error("writing JSON: {0}")]
    Json(serde_json::Error),
}

// `From` by hand, not `#[from]`: the message already shows the inner error, so it must not
// also be its `source()` (the CLI prints the source chain, which would repeat it).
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
