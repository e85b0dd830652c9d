//! `mpc-sim trajectory`: the planned-trajectory scenario ([`crate::trajectory`]) on an arm,
//! at 1 kHz along the plan unless told otherwise; its folder (bag, scenario, report, plots)
//! and, with `--compare`, the PID baselines on the same plant in the same run.

use crate::cli::args::{parse_floats, parse_prediction_model, CliError, Floats, SimOverrides};
use crate::cli::arm::{ArmScenario, TOOL};
use crate::output::{fresh_dir, write_log};
use crate::settings::PredictionModel;
use crate::trajectory::baseline::BANDWIDTH_HZ;
use crate::trajectory::metrics::TrackingMetrics;
use crate::trajectory::{compare, describe, TrajectoryRun, TrajectorySettings};
use clap::Args;
use mpc_report::percentile;
use std::path::PathBuf;

/// Arguments of `mpc-sim trajectory`.
#[derive(Debug, Clone, Args)]
pub struct TrajectoryArgs {
    /// The arm and its scenario (the controller's parameters; the sine reference is not used).
    #[command(flatten)]
    pub scenario: ArmScenario,
    /// Controller update rate in Hz (must divide the physics rate).
    #[arg(long, value_name = "HZ", default_value_t = 1000.0)]
    pub rate: f64,
    /// The controller's prediction model: fixed, at_state or along_plan.
    #[arg(long, value_name = "KIND", value_parser = parse_prediction_model, default_value = "along_plan")]
    pub prediction_model: PredictionModel,
    /// Start state q1,qd1,q2,qd2,... (at rest; default: the scenario's, mid-range for the
    /// arm's defaults).
    #[arg(long, value_name = "Q1,QD1,...", allow_hyphen_values = true, value_parser = parse_floats)]
    pub initial_state: Option<Floats>,
    /// Waypoints of each trajectory.
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub waypoints: usize,
    /// The fraction of the arm's default amplitude (0.3 rad, clipped inside the limits) the
    /// waypoints span, in (0, 1]: less for an arm whose drives cannot hold it that far from
    /// its start (the RRBot upright: 0.25).
    #[arg(long, value_name = "F", default_value_t = 1.0)]
    pub amplitude_scale: f64,
    /// The shortest segment between waypoints (s); longer segments ask less acceleration.
    #[arg(long, value_name = "S", default_value_t = 0.5)]
    pub min_segment: f64,
    /// Let the replacement run to its end (its outcome decided by the goal tolerance)
    /// instead of cancelling it at 80 % of its duration.
    #[arg(long)]
    pub no_cancel: bool,
    /// Also run the PID baselines (joint_trajectory_controller's effort law without and
    /// with the URDF's gravity or inverse-dynamics feed-forward) and print the comparison.
    #[arg(long)]
    pub compare: bool,
    /// The baselines' closed-loop bandwidth (Hz) for their gains.
    #[arg(long, value_name = "HZ", default_value_t = BANDWIDTH_HZ)]
    pub bandwidth: f64,
    /// Output folder (default: `trajectory-<UTC timestamp>` under ./mpc-sim-out).
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Do not draw the dashboard and latency plots.
    #[arg(long)]
    pub no_plots: bool,
}

/// The comparison as a Markdown table, one row per controller.
pub fn comparison_table(all: &[TrackingMetrics]) -> String {
    let mut out = String::from(
        "| controller | position RMS (mrad) | peak error (mrad) | final error (mrad) | effort RMS (N·m) | effort-limit cuts | velocity-limit violations | position-limit violations | update median (µs) | update p99 (µs) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for m in all {
        out += &format!(
            "| {} | {:.4} | {:.3} | {:.4} | {:.2} | {} | {} | {} | {:.1} | {:.1} |\n",
            m.controller,
            m.position_rms * 1e3,
            m.peak_error * 1e3,
            m.final_error * 1e3,
            m.effort_rms,
            m.effort_limit_cuts,
            m.velocity_violations,
            m.position_violations,
            percentile(&m.update_times, 0.5) * 1e6,
            percentile(&m.update_times, 0.99) * 1e6,
        );
    }
    out
}

/// `mpc-sim trajectory`: plans and runs the scenario (with `--compare`, the baselines
/// too), writes its folder and `trajectory.md`, prints the table. Refuses a `--bandwidth`
/// that is not finite and positive ([`CliError::Argument`]), what the scenario loader
/// refuses, a run that fails ([`CliError::Other`], a
/// [`TrajectoryRunError`](crate::trajectory::TrajectoryRunError)) and outputs that cannot be
/// written. Cost: one simulation of the planned run, four with `--compare`.
pub fn trajectory(args: &TrajectoryArgs) -> Result<(), CliError> {
    if !(args.bandwidth.is_finite() && args.bandwidth > 0.0) {
        return Err(CliError::Argument {
            field: "--bandwidth",
            message: format!("must be a frequency in Hz > 0, got {}", args.bandwidth),
        });
    }
    let overrides = SimOverrides {
        rate: Some(args.rate),
        prediction_model: Some(args.prediction_model),
        initial_state: args.initial_state.clone(),
        ..Default::default()
    };
    let mut scenario = args.scenario.load(&overrides)?;
    scenario.name = "trajectory".into();
    let settings = TrajectorySettings {
        waypoints: args.waypoints,
        amplitude_scale: args.amplitude_scale,
        min_segment: args.min_segment,
        cancel_fraction: (!args.no_cancel).then_some(0.8),
        ..Default::default()
    };
    let fail = |e| CliError::Other(Box::new(e));
    eprintln!(
        "{}: trajectory scenario on {} at {} Hz, prediction model {}",
        TOOL.name, scenario.robot.name, args.rate, args.prediction_model
    );
    let (run, all) = if args.compare {
        compare(scenario, &settings, args.bandwidth).map_err(fail)?
    } else {
        let mut run = TrajectoryRun::new(scenario, &settings).map_err(fail)?;
        run.run().map_err(fail)?;
        let m = run.metrics();
        (run, vec![m])
    };
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| fresh_dir(std::path::Path::new(TOOL.out_root), "trajectory"));
    let summary = run.summary();
    let out = write_log(run.scenario(), run.log(), &summary, &dir, !args.no_plots)?;
    let planned = run.planned();
    let mut extra = format!(
        "Trajectories: first {}; replacement {} (sent at {:.2} s); cancel {}; outcomes (first, replacement) {:?}\n\n{}",
        describe(&planned.first),
        describe(&planned.replacement),
        planned.send_replacement_at.as_secs_f64(),
        planned
            .cancel_at
            .map_or("none".to_string(), |c| format!("at {:.2} s", c.as_secs_f64())),
        run.outcomes(),
        comparison_table(&all),
    );
    let table_path = dir.join("trajectory.md");
    std::fs::write(&table_path, &extra).map_err(|error| CliError::Process {
        what: format!("writing {}", table_path.display()),
        error,
    })?;
    extra += &format!("\n  table:  {}", table_path.display());
    crate::cli::run::print_outputs(&out, &extra)?;
    Ok(())
}
