//! `bench`: alternating A/B closed-loop runs of backends × formulations × prediction models ×
//! estimators × rates × scenarios, compared side by side.

use crate::bench::{
    comparison_table, default_out, run_bench, variants, BenchOptions, Dimensions, ScenarioSource,
};
use crate::cli::args::{
    parse_estimator, parse_formulation, parse_prediction_model, parse_solver, print_out, CliError,
    Tool,
};
use crate::robot::Robot;
use crate::scenario::Overrides;
use crate::settings::PredictionModel;
use clap::Args;
use mpc_config::config::{FormulationKind, SolverKind};
use mpc_config::estimator::EstimatorKind;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What `bench` varies and how long each run is (every option but the scenarios).
#[derive(Debug, Clone, Args)]
pub struct BenchMatrix {
    /// Solvers to compare, comma-separated (riccati, activeset, clarabel, osqp). Default:
    /// every solver this binary was built with.
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = parse_solver)]
    pub solvers: Vec<SolverKind>,
    /// Keep each scenario's own `solver` parameter instead of varying backends, e.g. to
    /// compare scenario files that set `solver: riccati` (the structured solver, not a QP
    /// backend). Variants are labelled `<scenario>/scenario/<formulation>`.
    #[arg(long, conflicts_with = "solvers")]
    pub scenario_solver: bool,
    /// Formulations to compare, comma-separated (condensed, sparse).
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = parse_formulation, default_value = "condensed")]
    pub formulations: Vec<FormulationKind>,
    /// Prediction models to compare, comma-separated (fixed, at_state, along_plan). Default:
    /// each scenario's own (`sim.prediction_model.kind`).
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = parse_prediction_model)]
    pub prediction_models: Vec<PredictionModel>,
    /// Estimators to compare, comma-separated (none, kalman), e.g. `--estimators none,kalman`
    /// for the offset-free MPC against the plain one. Default: each scenario's own.
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = parse_estimator)]
    pub estimators: Vec<EstimatorKind>,
    /// Runs of each variant. They alternate, A B A B ..., so a drift of the machine affects
    /// every variant alike.
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub runs: usize,
    /// Simulated seconds per run, overriding the scenarios' `sim.duration`.
    #[arg(long, value_name = "SECONDS")]
    pub duration: Option<f64>,
    /// Controller update rate in Hz for every run (default: each scenario's).
    #[arg(long, value_name = "HZ", conflicts_with = "rates")]
    pub rate: Option<f64>,
    /// A rate sweep: one variant per controller update rate (Hz), comma-separated, e.g.
    /// `--rates 100,200,500,1000` (each must divide the physics rate).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub rates: Vec<f64>,
    /// Pace every run to the wall clock (each takes its simulated duration).
    #[arg(long)]
    pub realtime: bool,
    /// Benchmark folder (bags in `DIR/<variant>/run_NN`, the variant's label with `-` for
    /// `/`, e.g. `tracking-activeset-condensed`). Default: `bench-<UTC timestamp>` under
    /// ./rrbot-out (rrbot) or ./mpc-sim-out (mpc-sim).
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// `bench` on `robot`'s `scenarios`: runs every variant ([`run_bench`], progress on stderr),
/// prints the comparison table and the folder. Refuses what [`run_bench`] refuses
/// ([`CliError::Bench`]). Cost: variants × `--runs` simulations, each bag written and read
/// back.
pub fn run(
    robot: Arc<Robot>,
    scenarios: &[ScenarioSource],
    args: &BenchMatrix,
    tool: &Tool,
) -> Result<(), CliError> {
    let solvers = if args.scenario_solver {
        Vec::new()
    } else if args.solvers.is_empty() {
        mpc_controller::backends::available()
    } else {
        args.solvers.clone()
    };
    let opts = BenchOptions {
        robot,
        variants: variants(
            scenarios,
            &Dimensions {
                solvers: &solvers,
                formulations: &args.formulations,
                prediction_models: &args.prediction_models,
                estimators: &args.estimators,
                rates: &args.rates,
            },
        ),
        runs: args.runs,
        overrides: Overrides {
            duration: args.duration,
            rate: args.rate,
            ..Overrides::default()
        },
        realtime: args.realtime,
        out: args
            .out
            .clone()
            .unwrap_or_else(|| default_out(Path::new(tool.out_root))),
    };
    let n = opts.variants.len() * opts.runs;
    let mut done = 0;
    let result = run_bench(&opts, |vi, run, v, finished| match finished {
        None => eprint!(
            "{} bench: [{}/{n}] {} = {}, run {run} ... ",
            tool.name,
            done + 1,
            (b'A' + (vi % 26) as u8) as char,
            v.label()
        ),
        Some(r) => {
            done += 1;
            eprintln!(
                "{} cycles, {} held, {:.2} s wall",
                r.summary.cycles,
                r.summary.holds,
                r.summary.wall_time.as_secs_f64()
            );
        }
    })?;
    print_out(&comparison_table(&result))?;
    print_out(&format!("Bench folder: {}", result.out.display()))?;
    Ok(())
}
