//! `rrbot sim` (and `rrbot` with no arguments): run a scenario in closed loop, write its
//! folder (bag, scenario, report, plots) and print the metrics table — mpc-sim's `sim` on an
//! RRBot scenario.

use crate::cli_args::{CliError, ScenarioSelect, TOOL};
use clap::Args;
use mpc_sim::cli::args::SimOverrides;
use mpc_sim::cli::run::{print_outputs, simulate, RunArgs};
use mpc_sim::output::RunOutputs;

/// Arguments of `rrbot sim`.
#[derive(Debug, Clone, Args)]
pub struct SimArgs {
    #[command(flatten)]
    pub select: ScenarioSelect,
    #[command(flatten)]
    pub overrides: SimOverrides,
    #[command(flatten)]
    pub run: RunArgs,
}

/// The arguments of `rrbot` without a subcommand: the `tracking` demo, default folder.
pub fn demo_args() -> SimArgs {
    use clap::{Args as _, FromArgMatches};
    let cmd = SimArgs::augment_args(clap::Command::new("sim"));
    let m = cmd
        .try_get_matches_from(["sim"])
        .expect("the demo's arguments are the defaults");
    SimArgs::from_arg_matches(&m).expect("the demo's arguments are the defaults")
}

/// Runs one scenario and writes its folder.
pub fn simulate_args(args: &SimArgs) -> Result<RunOutputs, CliError> {
    let scenario = args.select.load(&args.overrides)?;
    simulate(scenario, &args.run, &TOOL)
}

/// `rrbot sim`: simulate, write, print.
pub fn run(args: &SimArgs) -> Result<(), CliError> {
    print_outputs(&simulate_args(args)?, "")
}
