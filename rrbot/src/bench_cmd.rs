//! `rrbot bench`: alternating A/B closed-loop runs of the RRBot's scenarios — mpc-sim's
//! `bench` with scenarios chosen by name or file.

use crate::cli_args::{CliError, TOOL};
use clap::Args;
use mpc_sim::bench::ScenarioSource;
use mpc_sim::cli::bench::BenchMatrix;

/// Arguments of `rrbot bench`.
#[derive(Debug, Clone, Args)]
pub struct BenchArgs {
    /// Scenarios to compare, comma-separated: built-in names (seed, hard-baseline, tracking,
    /// robust) or YAML files (a name with `/` or ending in .yaml/.yml).
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        default_value = "tracking"
    )]
    pub scenarios: Vec<String>,
    #[command(flatten)]
    pub matrix: BenchMatrix,
}

/// `rrbot bench`.
pub fn run(args: &BenchArgs) -> Result<(), CliError> {
    let scenarios: Vec<ScenarioSource> = args
        .scenarios
        .iter()
        .map(|s| ScenarioSource::parse(s))
        .collect();
    mpc_sim::cli::bench::run(rrbot::preset::robot(), &scenarios, &args.matrix, &TOOL)
}
