//! `mpc-sim`: the closed loop of any serial arm described by a URDF (see the crate docs).
//! This file only parses the command line, dispatches and turns errors into an exit code;
//! the subcommands live in `mpc_sim::cli`.

use clap::{Parser, Subcommand};
use mpc_sim::cli::{args::print_out, arm};
use mpc_sim::model_cmd;
use std::process::ExitCode;

/// Any serial arm under linear MPC, in closed loop with its nonlinear dynamics from the URDF.
#[derive(Debug, Parser)]
#[command(name = "mpc-sim", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the arm in closed loop: the nonlinear plant from the URDF (RK4, stiff damping
    /// substepped, efforts saturated at the URDF limit, joint stops at its position limits)
    /// behind a simulated ros2_control hardware component, the MPC controller updated at the
    /// controller rate. Without --config, the arm's defaults: from rest at mid-range, a
    /// 0.3 rad, 0.25 Hz sine on every joint for 20 s at 100 Hz. Writes a folder with the
    /// rosbag2 bag, the scenario, the metrics table and the plots, and prints the table.
    Sim(arm::SimArgs),
    /// Compare backends × formulations × prediction models × rates × scenario files in
    /// closed loop: runs alternate A B A B ..., each recorded to a bag; prints the aggregates
    /// (median/P99 update time, same-instant tracking RMS, ...) side by side.
    Bench(arm::BenchArgs),
    /// Metrics table (cycles, optimal rate, solve times, deadline misses, position RMS,
    /// holds; cycle-weighted and clean aggregates) from bags, optionally with plots.
    Report(arm::ReportArgs),
    /// Solve one MPC cycle of the arm's controller and print the solution as JSON.
    Solve(arm::SolveArgs),
    /// Print, as JSON, the arm's joints and mimic joints, effort limits, mass matrix M(q),
    /// gravity torques g(q), damping-rate bound, the continuous linearisation (A_c, B_c, f0)
    /// at (q, qd, u), its zero-order-hold discretisation (A_d, B_d, c_d) and the
    /// eigenvalues. Needs --urdf; the state is interleaved [q1, qd1, q2, qd2, ...].
    Model(model_cmd::ModelArgs),
    /// Follow planned joint trajectories (quintic waypoints derived from the arm's limits,
    /// replaced mid-way, cancelled near the end) handed to the controller as a planner hands
    /// them, at 1 kHz along the plan; with --compare, the PID baselines (joint_trajectory_
    /// controller's effort law, without and with the URDF's feed-forward) on the same plant.
    Trajectory(mpc_sim::cli::trajectory::TrajectoryArgs),
}

fn main() -> ExitCode {
    let done = |r: Result<(), mpc_sim::cli::args::CliError>| match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(&e),
    };
    match Cli::parse().command {
        Command::Sim(args) => done(arm::sim(&args)),
        Command::Bench(args) => done(arm::bench(&args)),
        Command::Report(args) => done(arm::report(&args)),
        Command::Solve(args) => done(arm::solve(&args)),
        Command::Model(args) => model(&args),
        Command::Trajectory(args) => done(mpc_sim::cli::trajectory::trajectory(&args)),
    }
}

/// `mpc-sim model`: the report as JSON.
fn model(args: &model_cmd::ModelArgs) -> ExitCode {
    if args.urdf.is_none() {
        eprintln!("mpc-sim: error: `model` needs --urdf FILE (the arm's description)");
        return ExitCode::from(2);
    }
    let report = match model_cmd::run(args, "") {
        Ok(report) => report,
        Err(e) => return fail(&e),
    };
    match serde_json::to_string_pretty(&report) {
        Ok(json) => match print_out(&json) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => fail(&e),
        },
        Err(e) => fail(&e),
    }
}

/// Prints the error (and its causes) to stderr and returns a failure exit code.
fn fail(e: &dyn std::error::Error) -> ExitCode {
    eprintln!("mpc-sim: error: {e}");
    let mut source = e.source();
    while let Some(s) = source {
        eprintln!("  caused by: {s}");
        source = s.source();
    }
    ExitCode::FAILURE
}
