//! `report`: metrics tables (and plots) from bags.

use crate::cli::args::{print_out, CliError};
use clap::Args;
use mpc_report::plot::{self, PlotOptions};
use mpc_report::{
    find_bags, markdown_table, text_table, QualityGate, Report, ReportOptions, RunData,
};
use std::path::{Path, PathBuf};

/// How the table is made and shown (`report`'s options besides the bags).
#[derive(Debug, Clone, Args)]
pub struct ReportOptionsArgs {
    /// Also draw, for every run, the 2×2 dashboard (positions vs reference, tracking error,
    /// solve time and iterations, control input with limits) and the solve-latency
    /// histogram, as PNG and SVG, into this folder.
    #[arg(long, value_name = "OUT")]
    pub plot: Option<PathBuf>,
    /// Quality gate: the largest failed-cycle rate (a fraction, 0.10 = 10%) a run may have
    /// to count in the clean aggregate.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.10)]
    pub max_failed_rate: f64,
    /// Print the table as Markdown instead of aligned text.
    #[arg(long)]
    pub markdown: bool,
}

/// The run's name in the table: the bag's name, or for the `bag` folder of a run folder
/// (`rrbot-out/tracking-…/bag`), the run folder's name.
fn run_name(bag: &Path) -> String {
    let name = |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned());
    match (name(bag), bag.parent().and_then(name)) {
        (Some(b), Some(parent)) if b == "bag" => parent,
        (Some(b), _) => b,
        _ => bag.display().to_string(),
    }
}

/// Prints the table of `bags` (bag folders, `.mcap` files or folders holding bags); draws
/// each run's plots into `--plot` when `plot_bags` (a bag does not say what its inputs'
/// limits are: none are drawn); then lists the bags. Refuses a `--max-failed-rate` the
/// quality gate refuses, bags that cannot be found or read, and plots that cannot be
/// written ([`CliError::Report`]).
pub fn report_bags(
    bags: &[PathBuf],
    args: &ReportOptionsArgs,
    plot_bags: bool,
) -> Result<(), CliError> {
    let options = ReportOptions {
        gate: QualityGate::new(args.max_failed_rate)?,
        ..ReportOptions::default()
    };
    let bags = find_bags(bags)?;
    let runs = bags
        .iter()
        .map(|b| RunData::load(b).map(|r| r.with_name(run_name(b))))
        .collect::<Result<Vec<_>, _>>()?;
    let report = Report::new(&runs, &options)?;
    if args.markdown {
        print_out(&markdown_table(&report))?;
    } else {
        print_out(&text_table(&report))?;
    }
    if let (Some(dir), true) = (&args.plot, plot_bags) {
        for run in &runs {
            for p in plot::write_plots(run, &PlotOptions::default(), dir)? {
                print_out(&format!("plot: {}", p.display()))?;
            }
        }
    }
    for b in &bags {
        print_out(&format!("bag: {}", b.display()))?;
    }
    Ok(())
}
