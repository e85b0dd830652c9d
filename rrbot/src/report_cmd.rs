//! `rrbot report`: metrics tables (and plots) from bags — mpc-sim's `report` — or from a
//! fresh `tracking` demo run.

use crate::cli_args::{print_out, CliError, TOOL};
use crate::sim_cmd::{demo_args, simulate_args};
use clap::Args;
use mpc_report::QualityGate;
use mpc_sim::cli::report::{report_bags, ReportOptionsArgs};
use mpc_sim::output::fresh_dir;
use std::path::{Path, PathBuf};

/// Arguments of `rrbot report`.
#[derive(Debug, Clone, Args)]
pub struct ReportArgs {
    /// Bags to report on: rosbag2 folders (metadata.yaml + .mcap), .mcap files, or folders
    /// holding bags (searched one level deep, e.g. a `rrbot bench` variant folder). Bags a
    /// real `ros2 bag record` made of /mpc_controller/diagnostics work too (sqlite3 `.db3`
    /// storage when rrbot is built with the `sqlite` feature). One table row
    /// per bag, then the cycle-weighted aggregate and the clean aggregate.
    #[arg(long, value_name = "DIR", num_args = 1.., required_unless_present = "demo", conflicts_with = "demo")]
    pub bags: Vec<PathBuf>,
    /// Report on a fresh run of the `tracking` demo instead of existing bags (its bag is
    /// written next to the plots, or under ./rrbot-out/report-demo-<timestamp>).
    #[arg(long)]
    pub demo: bool,
    #[command(flatten)]
    pub options: ReportOptionsArgs,
}

/// `rrbot report`.
pub fn run(args: &ReportArgs) -> Result<(), CliError> {
    QualityGate::new(args.options.max_failed_rate)?;
    if !args.demo {
        return report_bags(&args.bags, &args.options, true);
    }
    // The demo run draws its own plots (with the RRBot's joint names and effort limits)
    // into the --plot folder.
    let mut sim = demo_args();
    sim.run.no_plots = args.options.plot.is_none();
    sim.run.out = Some(match &args.options.plot {
        Some(p) => p.clone(),
        None => fresh_dir(Path::new(TOOL.out_root), "report-demo"),
    });
    let out = simulate_args(&sim)?;
    for p in &out.plots {
        print_out(&format!("plot: {}", p.display()))?;
    }
    report_bags(&[out.bag], &args.options, false)
}
