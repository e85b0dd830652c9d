//! `sim` (and `rrbot` with no arguments): run a scenario in closed loop, write its folder
//! (bag, scenario, report, plots) and print the metrics table.

use crate::cli::args::{print_out, CliError, Tool};
use crate::output::{fresh_dir, run_label, write_run, RunOutputs};
use crate::scenario::Scenario;
use crate::sim::{Progress, RunSummary, Simulation};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// How a run is paced and where its folder goes.
#[derive(Debug, Clone, Default, Args)]
pub struct RunArgs {
    /// Output folder for the run (bag/, scenario.yaml, report.md, dashboard and latency
    /// plots). Default: `<scenario>-<UTC timestamp>` under ./rrbot-out (rrbot) or
    /// ./mpc-sim-out (mpc-sim). Must not already hold a bag.
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Pace every controller cycle to the wall clock (sleep until the next period, on an
    /// absolute schedule), so the run takes its simulated duration and a late cycle is a real
    /// deadline miss. Without it the simulation runs as fast as it can. For a real-time
    /// scheduling class, as ros2_control's controller_manager uses, add `--rt-priority 50`.
    #[arg(long)]
    pub realtime: bool,
    /// With --realtime: run the loop under SCHED_FIFO at this priority (1..=99; ros2_control's
    /// controller manager uses 50). Needs root, CAP_SYS_NICE or an rtprio limit; without them
    /// the program says so and runs at normal priority.
    #[arg(long, value_name = "PRIORITY", requires = "realtime")]
    pub rt_priority: Option<u8>,
    /// Do not draw the dashboard and latency plots.
    #[arg(long)]
    pub no_plots: bool,
}

/// Runs `sim` with a progress bar on stderr (hidden when stderr is not a terminal), on a loop
/// thread of its own under SCHED_FIFO when `rt_priority` is given ([`on_loop_thread`],
/// refusing what it refuses). A failed run is [`CliError::Sim`].
pub fn run_with_progress(
    sim: &mut Simulation,
    realtime: bool,
    rt_priority: Option<u8>,
    tool: &Tool,
) -> Result<RunSummary, CliError> {
    let (total, name) = (sim.total_cycles(), sim.scenario().name.clone());
    let summary = with_progress(total, &name, |progress| {
        on_loop_thread(rt_priority, tool.name, || sim.run(realtime, Some(progress)))
    })??;
    Ok(summary)
}

/// Runs `work` while a progress bar on stderr (hidden when stderr is not a terminal) shows
/// the cycles it reports through its [`Progress`], out of `total`; returns what `work`
/// returns. The bar is drawn from a thread of its own, every 100 ms.
pub fn with_progress<T>(total: u64, prefix: &str, work: impl FnOnce(&Arc<Progress>) -> T) -> T {
    let bar = if std::io::stderr().is_terminal() {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{bar:40}] {pos}/{len} cycles  {elapsed_precise} (eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar
    } else {
        ProgressBar::hidden()
    };
    bar.set_prefix(prefix.to_string());
    let progress = Arc::new(Progress::default());
    let stop = AtomicBool::new(false);
    // The bar is drawn from its own thread, off the control loop: the loop only stores a
    // counter.
    std::thread::scope(|scope| {
        scope.spawn(|| {
            while !stop.load(Ordering::Relaxed) {
                bar.set_position(progress.cycles_done());
                std::thread::sleep(Duration::from_millis(100));
            }
            bar.set_position(progress.cycles_done());
            bar.finish_and_clear();
        });
        let result = work(&progress);
        stop.store(true, Ordering::Relaxed);
        result
    })
}

fn print_header(scenario: &Scenario, sim: &Simulation, realtime: bool, tool: &Tool) {
    eprintln!(
        "{}: running {} ({}): {} s at {} Hz, physics {} Hz{}",
        tool.name,
        run_label(scenario, realtime),
        scenario.origin,
        scenario.sim.duration,
        scenario.update_rate,
        scenario.sim.physics_rate,
        if realtime {
            ", paced to the wall clock"
        } else {
            ""
        }
    );
    for w in sim.warnings() {
        eprintln!("{}: {w}", tool.name);
    }
}

/// Runs `work` on a thread of its own (`<who>-loop`) which, when `rt_priority` is given,
/// first puts itself under SCHED_FIFO at that priority. Only the loop runs at real-time
/// priority: the progress bar and the writing of the bag and plots afterwards keep the normal
/// policy (a thread created by a SCHED_FIFO thread would inherit it). A refusal by the system
/// is reported on stderr and the loop runs at normal priority; a priority outside 1..=99 is
/// [`CliError::Argument`] (`--rt-priority`) and a thread that cannot be started
/// [`CliError::Process`]. A panic of `work` is passed on.
pub fn on_loop_thread<T: Send>(
    rt_priority: Option<u8>,
    who: &str,
    work: impl FnOnce() -> T + Send,
) -> Result<T, CliError> {
    use mpc_controller::realtime::{set_current_thread_fifo, RealtimeError};
    if let Some(p) = rt_priority.filter(|p| !(1..=99).contains(p)) {
        return Err(CliError::Argument {
            field: "--rt-priority",
            message: RealtimeError::Priority(p).to_string(),
        });
    }
    std::thread::scope(|scope| {
        let handle = std::thread::Builder::new()
            .name(format!("{who}-loop"))
            .spawn_scoped(scope, || {
                match rt_priority.map(set_current_thread_fifo) {
                    Some(Ok(())) => eprintln!(
                        "{who}: the loop runs under SCHED_FIFO priority {}",
                        rt_priority.unwrap_or(0)
                    ),
                    Some(Err(e)) => eprintln!("{who}: {e}"),
                    None => {}
                }
                work()
            })
            .map_err(|error| CliError::Process {
                what: "starting the loop thread".into(),
                error,
            })?;
        // A panic in the loop is the loop's: pass it on unchanged.
        Ok(handle
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
    })
}

/// Runs one scenario and writes its folder (`args.out`, else a fresh one under the tool's
/// output root) with [`write_run`]. Refuses what [`Simulation::new`] refuses, a failed run
/// ([`CliError::Sim`]) and what [`write_run`] refuses ([`CliError::Output`]: a folder that
/// already holds a bag, an I/O error). Cost: one simulation of the scenario's `sim.duration`
/// at its update rate (in real time with `--realtime`), then the bag written and read back.
pub fn simulate(scenario: Scenario, args: &RunArgs, tool: &Tool) -> Result<RunOutputs, CliError> {
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| fresh_dir(std::path::Path::new(tool.out_root), &scenario.name));
    let mut sim = Simulation::new(scenario.clone())?;
    print_header(&scenario, &sim, args.realtime, tool);
    let summary = run_with_progress(&mut sim, args.realtime, args.rt_priority, tool)?;
    eprintln!(
        "{}: writing the bag{} to {}",
        tool.name,
        if args.no_plots {
            ""
        } else {
            ", report and plots"
        },
        dir.display()
    );
    Ok(write_run(&sim, &summary, &dir, !args.no_plots)?)
}

/// `sim`: [`simulate`], then [`print_outputs`].
pub fn run(scenario: Scenario, args: &RunArgs, tool: &Tool) -> Result<(), CliError> {
    let out = simulate(scenario, args, tool)?;
    print_outputs(&out, "")
}

/// Prints a run's metrics table, its counters (and `extra` lines) and where its files are,
/// to stdout ([`print_out`]).
pub fn print_outputs(out: &RunOutputs, extra: &str) -> Result<(), CliError> {
    print_out(&mpc_report::text_table(&out.report))?;
    print_out(&out.summary_md)?;
    if !extra.is_empty() {
        print_out(extra)?;
    }
    print_out(&format!("Outputs in {}", out.dir.display()))?;
    print_out(&format!("  bag:    {}", out.bag.display()))?;
    print_out(&format!("  report: {}", out.report_md.display()))?;
    for p in &out.plots {
        print_out(&format!("  plot:   {}", p.display()))?;
    }
    Ok(())
}
