//! `rrbot report`: metrics tables (and plots) from bags, or from a fresh `tracking` demo run.

use crate::cli_args::{print_out, CliError};
use crate::sim_cmd::{demo_args, simulate};
use clap::Args;
use mpc_report::plot::{self, PlotOptions};
use mpc_report::{
    find_bags, markdown_table, text_table, QualityGate, Report, ReportOptions, RunData,
};
use rrbot::output::fresh_dir;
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

/// The run's name in the table: the bag's name, or for the `bag` folder of an rrbot run
/// folder (`rrbot-out/tracking-…/bag`), the run folder's name.
fn run_name(bag: &Path) -> String {
    let name = |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned());
    match (name(bag), bag.parent().and_then(name)) {
        (Some(b), Some(parent)) if b == "bag" => parent,
        (Some(b), _) => b,
        _ => bag.display().to_string(),
    }
}

/// `rrbot report`.
pub fn run(args: &ReportArgs) -> Result<(), CliError> {
    let gate = QualityGate::new(args.max_failed_rate)?;
    let options = ReportOptions {
        gate,
        ..ReportOptions::default()
    };
    let bags = if args.demo {
        // The demo run draws its own plots (with the RRBot's joint names and effort limits)
        // into the --plot folder.
        let mut sim = demo_args();
        sim.no_plots = args.plot.is_none();
        sim.out = Some(match &args.plot {
            Some(p) => p.clone(),
            None => fresh_dir(Path::new("rrbot-out"), "report-demo"),
        });
        let out = simulate(&sim, Path::new("rrbot-out"))?;
        for p in &out.plots {
            print_out(&format!("plot: {}", p.display()))?;
        }
        vec![out.bag]
    } else {
        find_bags(&args.bags)?
    };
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
    match &args.plot {
        Some(dir) if !args.demo => {
            // A bag does not say what its inputs' limits are: none are drawn.
            for run in &runs {
                for p in plot::write_plots(run, &PlotOptions::default(), dir)? {
                    print_out(&format!("plot: {}", p.display()))?;
                }
            }
        }
        _ => {}
    }
    for b in &bags {
        print_out(&format!("bag: {}", b.display()))?;
    }
    Ok(())
}
