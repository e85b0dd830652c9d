//! The `rrbot` command line's own piece: choosing one of the RRBot's scenarios (the shared
//! pieces — overrides, backend, printing, errors — are mpc-sim's `cli::args`).

use clap::Args;
use mpc_sim::cli::args::{BackendSelect, SimOverrides, Tool};
use mpc_sim::scenario::{Scenario, ScenarioError};
use std::path::PathBuf;

pub use mpc_sim::cli::args::{print_out, CliError};

/// `rrbot`'s name in messages and its output root.
pub const TOOL: Tool = Tool {
    name: "rrbot",
    out_root: "rrbot-out",
};

/// Which scenario, with which backend and formulation.
#[derive(Debug, Clone, Args)]
pub struct ScenarioSelect {
    /// Built-in scenario to run: `seed` (N=20, dt=0.01, no terminal cost: the
    /// upright arm is expected to fall), `hard-baseline` (seed with hard velocity
    /// bounds), `tracking` (the recommended setup: DARE terminal cost, affine model,
    /// reference preview) or `robust` (tracking on a heavier plant with friction, a step
    /// torque and velocity noise, with the offset-free MPC).
    #[arg(long, short = 's', value_name = "NAME", default_value = "tracking")]
    pub scenario: String,
    /// A scenario YAML file to run instead of a built-in one: a ros2_control parameter file
    /// (`mpc_controller: ros__parameters: {...}`, optionally `controller_manager:
    /// ros__parameters: {update_rate: ...}`) with an optional `sim:` section (duration,
    /// physics_rate, initial_state, reference, prediction_model, plant, sensors). See
    /// rrbot/config/*.yaml.
    #[arg(long, short = 'c', value_name = "FILE")]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub backend: BackendSelect,
}

impl ScenarioSelect {
    /// Loads the scenario (the file if given, else the built-in one) with these and `sim`'s
    /// overrides, refusing what the scenario loader refuses.
    pub fn load(&self, sim: &SimOverrides) -> Result<Scenario, ScenarioError> {
        let o = sim.with_backend(&self.backend);
        match &self.config {
            Some(path) => rrbot::scenario::from_file(path, &o),
            None => rrbot::scenario::builtin(&self.scenario, &o),
        }
    }
}
