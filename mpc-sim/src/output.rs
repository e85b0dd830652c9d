//! A run's output folder: the bag, the scenario it ran, the metrics table and the plots.
//!
//! ```text
//! rrbot-out/tracking-20260101-120000/
//! ├── bag/                      rosbag2 folder (metadata.yaml + bag_0.mcap)
//! ├── scenario.yaml             the scenario file as run, under a header with the effective
//! │                             duration, rate, solver and formulation (from a robot's
//! │                             defaults: the scenario in effect, crate::effective)
//! ├── report.md                 mpc-report's metrics table + the simulation's own counters
//! ├── tracking_dashboard.png    2×2 dashboard (positions vs reference, error, solve time,
//! ├── tracking_dashboard.svg    input)
//! ├── tracking_latency.png      solve-latency histogram (mean and P95)
//! ├── tracking_latency.svg
//! └── tracking_task.{png,svg}   task scenarios only: task-space error, obstacle distance,
//!                               table height
//! ```
//!
//! The table and the plots are computed by mpc-report **from the bag**, exactly as
//! `rrbot report --bags …` (or `mpc-sim report`) would, so what the folder shows is what the
//! bag holds.

use crate::record::RunLog;
use crate::scenario::Scenario;
use crate::sim::{RunSummary, SimError, Simulation};
use mpc_config::config::SolverKind;
use mpc_report::plot::{self, PlotOptions};
use mpc_report::{markdown_table, Report, ReportError, ReportOptions, RunData, TaskData};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};
use thiserror::Error;

/// Why the outputs could not be written.
#[derive(Debug, Error)]
pub enum OutputError {
    /// The output folder already holds a bag.
    #[error("{} already exists; choose another --out folder or remove it", path.display())]
    Exists {
        /// The path.
        path: PathBuf,
    },
    /// A file could not be written.
    #[error("cannot write {}: {error}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The simulation failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Reading the bag back or plotting failed.
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// What was written.
#[derive(Debug, Clone)]
pub struct RunOutputs {
    /// The run folder.
    pub dir: PathBuf,
    /// The bag folder.
    pub bag: PathBuf,
    /// The Markdown report.
    pub report_md: PathBuf,
    /// The plots (PNG and SVG), empty when plots were not asked for.
    pub plots: Vec<PathBuf>,
    /// The metrics computed from the bag.
    pub report: Report,
    /// The simulation's counters.
    pub summary: RunSummary,
    /// Those counters as the Markdown list in `report.md` ([`summary_markdown`]).
    pub summary_md: String,
}

/// `YYYYmmdd-HHMMSS` in UTC, for folder names (a clock before 1970 gives the epoch's).
pub fn timestamp() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + (m <= 2) as i64;
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

/// A fresh folder path under `root` named `<name>-<timestamp>` (with a numeric suffix `-2`,
/// `-3`, … if taken); the folder is not created.
pub fn fresh_dir(root: &Path, name: &str) -> PathBuf {
    let base = root.join(format!("{name}-{}", timestamp()));
    let mut dir = base.clone();
    let mut k = 2;
    while dir.exists() {
        dir = PathBuf::from(format!("{}-{k}", base.display()));
        k += 1;
    }
    dir
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |error| OutputError::Io {
        path: path.to_path_buf(),
        error,
    }
}

/// Plot labels for a run of `scenario`: its joints, their efforts and effort limits (the
/// controller's input bounds), titled `title`.
pub fn plot_options(scenario: &Scenario, title: String) -> PlotOptions {
    let joints = &scenario.config.joints;
    PlotOptions {
        position_names: joints.clone(),
        input_names: joints.iter().map(|j| format!("{j} effort")).collect(),
        input_limits: scenario
            .config
            .spec
            .input_lower
            .iter()
            .zip(&scenario.config.spec.input_upper)
            .map(|(l, u)| (*l, *u))
            .collect(),
        title: Some(title),
        ..PlotOptions::default()
    }
}

/// One line naming the run: scenario, solver (with the formulation for a QP backend; the
/// structured riccati has none), rate, realtime.
pub fn run_label(scenario: &Scenario, realtime: bool) -> String {
    let config = &scenario.config;
    let solver = mpc_controller::backends::backend_name(config);
    let structured = SolverKind::parse(solver).is_ok_and(|k| !k.is_qp_backend());
    let solver = if structured {
        solver.to_string()
    } else {
        format!("{solver} / {}", config.formulation.name())
    };
    format!(
        "{} — {solver}, {} Hz{}",
        scenario.name,
        scenario.update_rate,
        if realtime { ", realtime" } else { "" }
    )
}

/// `metadata.yaml` custom data describing the run, keyed `<prefix>.scenario`, … with the
/// robot's [`metadata_prefix`](crate::robot::Robot::metadata_prefix).
pub fn custom_data(scenario: &Scenario, realtime: bool) -> BTreeMap<String, String> {
    let c = &scenario.config;
    let prefix = &scenario.robot.metadata_prefix;
    [
        ("scenario", scenario.name.clone()),
        (
            "solver",
            mpc_controller::backends::backend_name(c).to_string(),
        ),
        ("formulation", c.formulation.name().to_string()),
        ("update_rate_hz", scenario.update_rate.to_string()),
        ("physics_rate_hz", scenario.sim.physics_rate.to_string()),
        ("duration_s", scenario.sim.duration.to_string()),
        ("realtime", realtime.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (format!("{prefix}.{k}"), v))
    .collect()
}

/// Writes the bag of a finished simulation into `dir/bag`, then the scenario, the report and
/// (if `plots`) the plots, all read back from the bag: [`write_log`] of its log.
pub fn write_run(
    sim: &Simulation,
    summary: &RunSummary,
    dir: &Path,
    plots: bool,
) -> Result<RunOutputs, OutputError> {
    write_log(sim.scenario(), sim.log(), summary, dir, plots)
}

/// Writes the bag of `log` (a run of `scenario`, simulated or live) into `dir/bag`, then the
/// scenario, the report and (if `plots`) the plots, all read back from the bag; a task
/// scenario's bag also gets its task topics ([`crate::task::TaskTopics`]). Refuses a
/// `dir/bag` that exists ([`OutputError::Exists`]), a file that cannot be written
/// ([`OutputError::Io`], naming it), a task plan or bag that fails ([`OutputError::Sim`])
/// and a bag that cannot be read back or plotted ([`OutputError::Report`]). Cost: the bag
/// written and read back, `O(cycles)`, plus the plots.
pub fn write_log(
    scenario: &Scenario,
    log: &RunLog,
    summary: &RunSummary,
    dir: &Path,
    plots: bool,
) -> Result<RunOutputs, OutputError> {
    let bag = dir.join("bag");
    if bag.exists() {
        return Err(OutputError::Exists { path: bag });
    }
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let judge = crate::task::TaskJudge::new(scenario)?;
    let record = judge.as_ref().map(|j| j.record(log));
    let root = &scenario.robot.model.chain().root_link;
    let mut topics = record
        .as_ref()
        .map(|r| crate::task::TaskTopics::new(r, root));
    let extra = topics
        .as_mut()
        .map(|t| t as &mut dyn crate::record::ExtraTopics);
    log.write_bag_with(&bag, custom_data(scenario, summary.realtime), extra)
        .map_err(SimError::from)?;

    let yaml_path = dir.join("scenario.yaml");
    let header = format!(
        "# Run: {}\n# Origin: {}\n# Effective: duration {} s, update rate {} Hz, solver {}, formulation {}\n",
        run_label(scenario, summary.realtime),
        scenario.origin,
        scenario.sim.duration,
        scenario.update_rate,
        mpc_controller::backends::backend_name(&scenario.config),
        scenario.config.formulation.name(),
    );
    let body = if scenario.yaml.trim().is_empty() {
        format!(
            "# No scenario file: {}, in effect as follows.\n{}",
            scenario.origin,
            crate::effective::effective_yaml(scenario)
        )
    } else {
        scenario.yaml.clone()
    };
    std::fs::write(&yaml_path, format!("{header}{body}")).map_err(io(&yaml_path))?;

    let run = RunData::load(&bag)?.with_name(scenario.name.clone());
    let report = Report::new(std::slice::from_ref(&run), &ReportOptions::default())?;
    let report_md = dir.join("report.md");
    let mut summary_md = summary_markdown(summary, scenario.robot.position_note.as_ref());
    let task = TaskData::load(&bag)?;
    if let Some(t) = &task {
        summary_md.push('\n');
        summary_md.push_str(&t.markdown());
    }
    let text = format!(
        "# {}\n\n{}\n{}",
        run_label(scenario, summary.realtime),
        markdown_table(&report),
        summary_md
    );
    std::fs::write(&report_md, text).map_err(io(&report_md))?;
    let plots = if plots {
        let label = run_label(scenario, summary.realtime);
        let mut files = plot::write_plots(&run, &plot_options(scenario, label.clone()), dir)?;
        if let Some(t) = &task {
            let safety = judge.as_ref().and_then(|j| j.plan().collision_safety());
            files.extend(plot::write_task_plots(
                t,
                &label,
                safety,
                dir,
                &scenario.name,
            )?);
        }
        files
    } else {
        Vec::new()
    };
    Ok(RunOutputs {
        dir: dir.to_path_buf(),
        bag,
        report_md,
        plots,
        report,
        summary: *summary,
        summary_md,
    })
}

/// The simulation's own counters as a Markdown list; `note` is the robot's remark for a
/// largest |q| above its threshold ([`Robot::position_note`](crate::robot::Robot::position_note)).
pub fn summary_markdown(s: &RunSummary, note: Option<&(f64, String)>) -> String {
    let note = match note {
        Some((limit, text)) if s.max_abs_position > *limit => format!(" ({text})"),
        _ => String::new(),
    };
    let mut out = format!(
        "Simulation: {} cycles, {:.2} s simulated in {:.2} s wall clock ({:.1}× real time{}).\n\n\
         - optimal / approximate / held cycles: {} / {} / {}\n\
         - controller deadline misses (compute time > period): {}\n\
         - position RMS error, reference and position at the same instant: {:.5} rad\n\
         - largest |q| reached: {:.3} rad{}\n\
         - joint stops hit (URDF position limits): {}\n\
         - efforts cut at the drive limit: {}\n\
         - largest effort rate applied: {:.1} N·m/s\n\
         - update() errors: {}, hardware errors: {}\n\
         - every recorded value finite: {}\n",
        s.cycles,
        s.sim_time,
        s.wall_time.as_secs_f64(),
        s.sim_time / s.wall_time.as_secs_f64().max(1e-9),
        if s.realtime { ", paced" } else { "" },
        s.optimal,
        s.approximate,
        s.holds,
        s.deadline_misses,
        s.aligned_position_rms,
        s.max_abs_position,
        note,
        s.stop_hits,
        s.saturations,
        s.max_effort_rate,
        s.update_errors,
        s.hardware_errors,
        if s.all_finite { "yes" } else { "NO" },
    );
    if s.realtime {
        out.push_str(&format!(
            "- wall-clock loop overruns (a cycle ending after the next one was due): {}\n\
             - largest wake-up latency: {:.0} µs\n",
            s.loop_overruns,
            s.max_wake_latency.as_secs_f64() * 1e6
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamp_has_the_folder_format() {
        let t = timestamp();
        assert_eq!(t.len(), 15, "{t}");
        assert_eq!(&t[8..9], "-");
        assert!(t[..8].chars().all(|c| c.is_ascii_digit()));
        assert!(t.starts_with("20"), "{t}");
    }
}
