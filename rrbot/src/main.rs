//! `rrbot`: the RRBot demo's command-line tool.
//!
//! Each subcommand's logic lives in its own module (`sim_cmd.rs`, `report_cmd.rs`,
//! `bench_cmd.rs`, `solve_cmd.rs`, `live_cmd.rs` with the `dds` feature; `rrbot model` is
//! `mpc_sim::model_cmd` on the embedded URDF); this file only parses the command line,
//! dispatches, prints and turns errors into an exit code. Without a subcommand, `rrbot` runs
//! the `tracking` demo (as `rrbot sim`).

mod bench_cmd;
mod cli_args;
#[cfg(test)]
mod cli_fuzz;
#[cfg(feature = "dds")]
mod live_cmd;
mod report_cmd;
mod sim_cmd;
mod solve_cmd;

use clap::{Parser, Subcommand};
use mpc_sim::model_cmd;
use std::process::ExitCode;

/// The RRBot demo: a two-link arm under linear MPC, with its dynamics from the URDF.
///
/// Without a subcommand, runs the `tracking` demo (65 s of simulated time at 100 Hz) and
/// writes its bag, report and plots to ./rrbot-out/tracking-<timestamp>.
#[derive(Debug, Parser)]
#[command(
    name = "rrbot",
    version,
    about,
    long_about = None,
    after_help = "Without a command, rrbot runs the `tracking` demo (as `rrbot sim`: 65 s of simulated \
                  time at 100 Hz) and writes its bag, report and plots to \
                  ./rrbot-out/tracking-<UTC timestamp>, printing the table and the folder."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print, as JSON, the robot's mass matrix M(q), gravity torques g(q), the continuous
    /// linearisation (A_c, B_c, f0) at (q, qd, u), its zero-order-hold discretisation
    /// (A_d, B_d, c_d) and the eigenvalues of A_c and A_d. The state is interleaved
    /// [q1, qd1, q2, qd2, ...]; matrices are lists of rows.
    Model(model_cmd::ModelArgs),
    /// Run a scenario in closed loop: the nonlinear RRBot (RK4 at 1 kHz, damping, gravity,
    /// efforts saturated at the URDF limit, joint stops at its position limits) behind a
    /// simulated ros2_control hardware component, the MPC controller updated at the
    /// controller rate. Writes a folder with the rosbag2 bag (/mpc_controller/diagnostics,
    /// /mpc_controller/reference, /joint_states, sim time), the scenario, the metrics table
    /// and the dashboard/latency plots, and prints the table.
    Sim(sim_cmd::SimArgs),
    /// Metrics table (cycles, optimal rate, mean/P95 solve time, mean cycle time,
    /// deadline-miss rate, position RMS error, holds; cycle-weighted and clean aggregates)
    /// from bags, optionally with plots.
    Report(report_cmd::ReportArgs),
    /// Compare backends × formulations × scenarios (× prediction models, estimators, rates)
    /// in closed loop: runs alternate A B A B ..., each recorded to a bag; prints the
    /// aggregates side by side with differences and ratios to the first variant.
    Bench(bench_cmd::BenchArgs),
    /// Solve one MPC cycle of a scenario's controller and print the solution as JSON
    /// (u0, the planned inputs, slacks, predicted states, objective, status, iterations).
    Solve(solve_cmd::SolveArgs),
    /// Run a scenario's closed loop across processes over DDS (the ROS 2 wire protocol): the
    /// simulated RRBot publishes /joint_states and applies /effort_controller/commands, the
    /// controller runs as a ROS 2 node (/mpc_controller: ~/reference, ~/diagnostics,
    /// parameter services) in a child process. Paced to the wall clock; writes the same
    /// folder as `rrbot sim`, recorded from what arrived over DDS. Built with the `dds`
    /// feature.
    #[cfg(feature = "dds")]
    Live(live_cmd::LiveArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let done = |r: Result<(), cli_args::CliError>| match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(&e),
    };
    match cli.command {
        None => done(sim_cmd::run(&sim_cmd::demo_args())),
        Some(Command::Sim(args)) => done(sim_cmd::run(&args)),
        Some(Command::Report(args)) => done(report_cmd::run(&args)),
        Some(Command::Bench(args)) => done(bench_cmd::run(&args)),
        Some(Command::Solve(args)) => done(solve_cmd::run(&args)),
        #[cfg(feature = "dds")]
        Some(Command::Live(args)) => done(live_cmd::run(&args)),
        Some(Command::Model(args)) => match model_cmd::run(&args, rrbot::RRBOT_URDF) {
            Ok(report) => match serde_json::to_string_pretty(&report) {
                Ok(json) => done(cli_args::print_out(&json)),
                Err(e) => fail(&e),
            },
            Err(e) => fail(&e),
        },
    }
}

/// Prints the error (and its causes) to stderr and returns a failure exit code.
fn fail(e: &dyn std::error::Error) -> ExitCode {
    eprintln!("rrbot: error: {e}");
    let mut source = e.source();
    while let Some(s) = source {
        eprintln!("  caused by: {s}");
        source = s.source();
    }
    ExitCode::FAILURE
}
