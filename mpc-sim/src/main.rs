//! `mpc-sim`: tools for any serial arm described by a URDF (see the crate docs).

use clap::{Parser, Subcommand};
use mpc_sim::model_cmd;
use std::process::ExitCode;

#[derive(Debug, Parser)]
#[command(name = "mpc-sim", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print, as JSON, the arm's joints and mimic joints, effort limits, mass matrix M(q),
    /// gravity torques g(q), damping-rate bound, the continuous linearisation (A_c, B_c, f0)
    /// at (q, qd, u), its zero-order-hold discretisation (A_d, B_d, c_d) and the
    /// eigenvalues. Needs --urdf; the state is interleaved [q1, qd1, q2, qd2, ...].
    Model(model_cmd::ModelArgs),
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Model(args) => {
            if args.urdf.is_none() {
                eprintln!("mpc-sim: error: `model` needs --urdf FILE (the arm's description)");
                return ExitCode::from(2);
            }
            let report = match model_cmd::run(&args, "") {
                Ok(report) => report,
                Err(e) => return fail(&e),
            };
            match serde_json::to_string_pretty(&report) {
                Ok(json) => {
                    println!("{json}");
                    ExitCode::SUCCESS
                }
                Err(e) => fail(&e),
            }
        }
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
