//! `rrbot solve`: one MPC cycle of an RRBot scenario's controller, printed as JSON —
//! mpc-sim's `solve`.

use crate::cli_args::{CliError, ScenarioSelect};
use clap::Args;
use mpc_sim::cli::args::SimOverrides;
use mpc_sim::cli::solve::SolveInputs;

/// Arguments of `rrbot solve`.
#[derive(Debug, Clone, Args)]
pub struct SolveArgs {
    #[command(flatten)]
    pub select: ScenarioSelect,
    #[command(flatten)]
    pub inputs: SolveInputs,
}

/// `rrbot solve`.
pub fn run(args: &SolveArgs) -> Result<(), CliError> {
    let scenario = args.select.load(&SimOverrides::default())?;
    mpc_sim::cli::solve::run(&scenario, &args.inputs)
}
