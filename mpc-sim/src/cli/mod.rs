//! The command-line subcommands `sim`, `bench`, `report`, `solve` and `trajectory`, shared
//! by the `mpc-sim` binary (any arm from `--urdf`) and, but for `trajectory`, the `rrbot` demo
//! (its built-in scenarios): each binary chooses the robot and the scenario, these run them.
//!
//! - [`args`]: backend, formulation and overrides, number lists, printing, [`CliError`];
//! - [`arm`]: `mpc-sim`'s own arguments (`--urdf`, `--tip-link`, `--lock`, `--config`) and
//!   its subcommands;
//! - [`run`]: `sim` — one run with a progress bar, optionally paced and under SCHED_FIFO,
//!   its folder written and its table printed;
//! - [`bench`](mod@bench): `bench` — variants side by side;
//! - [`report`]: `report` — the table (and plots) of bags;
//! - [`solve`]: `solve` — one cycle as JSON;
//! - [`trajectory`](mod@trajectory): `trajectory` — the planned-trajectory scenario and its
//!   PID baselines.
//!
//! [`CliError`]: args::CliError

pub mod args;
pub mod arm;
pub mod bench;
pub mod report;
pub mod run;
pub mod solve;
pub mod trajectory;
