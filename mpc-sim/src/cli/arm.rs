//! The arguments of the `mpc-sim` binary's closed-loop subcommands: which arm (`--urdf`,
//! `--tip-link`, `--lock`), which scenario file over its defaults (`--config`), and the
//! subcommands built from them and the shared pieces.

use crate::arm;
use crate::bench::ScenarioSource;
use crate::cli::args::{BackendSelect, CliError, SimOverrides, Tool};
use crate::cli::bench::BenchMatrix;
use crate::cli::report::ReportOptionsArgs;
use crate::cli::run::RunArgs;
use crate::cli::solve::SolveInputs;
use crate::robot::Robot;
use crate::scenario::{Overrides, Scenario};
use clap::Args;
use model_urdf::ChainOptions;
use std::path::PathBuf;
use std::sync::Arc;

/// `mpc-sim`'s name in messages and its output root.
pub const TOOL: Tool = Tool {
    name: "mpc-sim",
    out_root: "mpc-sim-out",
};

/// Parses `JOINT=POSITION` (both halves trimmed); the error says which half is wrong (no
/// `=`, or a position that is not a finite number).
pub fn parse_lock(s: &str) -> Result<(String, f64), String> {
    let (joint, pos) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected JOINT=POSITION, e.g. panda_finger_joint1=0.02"))?;
    let pos = pos
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|p| p.is_finite())
        .ok_or_else(|| format!("`{s}`: the position `{pos}` is not a finite number"))?;
    Ok((joint.trim().to_string(), pos))
}

/// Which arm: its URDF and the chain options.
#[derive(Debug, Clone, Args)]
pub struct ArmSource {
    /// URDF file of the arm: a serial chain of revolute/continuous/prismatic joints (mimic
    /// joints allowed), or a tree with --tip-link. Every joint needs an effort limit.
    #[arg(long, value_name = "FILE")]
    pub urdf: PathBuf,
    /// Control the chain from the root link to this link; every other branch of the tree is
    /// folded in as a fixed body (e.g. `arm_left_7_link` of a humanoid).
    #[arg(long, value_name = "LINK")]
    pub tip_link: Option<String>,
    /// Hold a joint at a position (rad or m) and fold it in as a fixed body, JOINT=POSITION;
    /// repeat for several (e.g. a mimic gripper finger).
    #[arg(long = "lock", value_name = "JOINT=POSITION", value_parser = parse_lock)]
    pub lock: Vec<(String, f64)>,
}

impl ArmSource {
    /// The arm's preset: its model and the defaults of [`crate::arm`]. Refuses what
    /// [`arm::load`] refuses ([`CliError::Arm`]). Allocates (setup time).
    pub fn robot(&self) -> Result<Arc<Robot>, CliError> {
        let options = ChainOptions {
            tip_link: self.tip_link.clone(),
            locked: self.lock.clone(),
        };
        Ok(arm::load(&self.urdf, &options)?.shared())
    }
}

/// Which arm and which scenario over its defaults, with which backend and formulation.
#[derive(Debug, Clone, Args)]
pub struct ArmScenario {
    /// The arm.
    #[command(flatten)]
    pub arm: ArmSource,
    /// A scenario YAML whose keys override the arm's defaults (a ros2_control parameter file:
    /// `mpc_controller: ros__parameters: {...}`, `controller_manager: ros__parameters:
    /// {update_rate: ...}`, and a `sim:` section with duration, physics_rate,
    /// initial_state, reference, prediction_model, plant, sensors, task). Without it: the
    /// defaults alone.
    #[arg(long, short = 'c', value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// A built-in scenario over the arm's defaults instead of a file: `robust` (the plant
    /// 20 % heavier with a 2 kg payload, friction, a step torque and velocity noise; the
    /// offset-free MPC); the task-space scenarios at 1 kHz from the arm's start pose, the
    /// tool pose tracked along the plan: `cartesian` (the tool traces a circle of 0.1 m at
    /// 0.2 Hz, orientation held), `obstacle` (the circle with a sphere of 0.05 m on it, kept
    /// 1 cm from every link by collision rows), `table` (a line dipping 5 cm below a table
    /// plane, the tool kept above it by a Cartesian row) and, on the xArm7, `self_collision`
    /// (a joint-space fold into the base, stopped 1 cm short by self-collision rows).
    #[arg(long, value_name = "NAME", conflicts_with = "config")]
    pub scenario: Option<String>,
    /// Backend and formulation.
    #[command(flatten)]
    pub backend: BackendSelect,
}

impl ArmScenario {
    /// Loads the arm and its scenario with `overrides` (the backend's taken from here): the
    /// file, else the built-in scenario, else the arm's defaults named after the robot.
    /// Refuses what [`ArmSource::robot`] and the scenario loader refuse
    /// ([`CliError::Scenario`]).
    pub fn load(&self, overrides: &SimOverrides) -> Result<Scenario, CliError> {
        let robot = self.arm.robot()?;
        let o: Overrides = overrides.with_backend(&self.backend);
        Ok(match (&self.config, &self.scenario) {
            (Some(path), _) => Scenario::from_file(&robot, path, &o)?,
            (None, Some(name)) => Scenario::builtin(&robot, name, &o)?,
            (None, None) => Scenario::defaults(&robot, &robot.name, &o)?,
        })
    }
}

/// Arguments of `mpc-sim sim`.
#[derive(Debug, Clone, Args)]
pub struct SimArgs {
    /// The arm and its scenario.
    #[command(flatten)]
    pub scenario: ArmScenario,
    /// Overrides of the scenario's values.
    #[command(flatten)]
    pub overrides: SimOverrides,
    /// Pacing and output folder.
    #[command(flatten)]
    pub run: RunArgs,
}

/// Arguments of `mpc-sim bench`.
#[derive(Debug, Clone, Args)]
pub struct BenchArgs {
    /// The arm.
    #[command(flatten)]
    pub arm: ArmSource,
    /// Scenario YAML files to compare, comma-separated, each over the arm's defaults.
    /// Default: the defaults alone.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub configs: Vec<PathBuf>,
    /// Built-in scenarios to compare (after the files), comma-separated: `robust`,
    /// `cartesian`, `obstacle`, `table`, `self_collision` (xArm7).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub scenarios: Vec<String>,
    /// What is varied, and for how long.
    #[command(flatten)]
    pub matrix: BenchMatrix,
}

/// Arguments of `mpc-sim report`.
#[derive(Debug, Clone, Args)]
pub struct ReportArgs {
    /// Bags to report on: rosbag2 folders (metadata.yaml + .mcap), .mcap files, or folders
    /// holding bags (searched one level deep, e.g. a `bench` variant folder). One table row
    /// per bag, then the cycle-weighted aggregate and the clean aggregate.
    #[arg(long, value_name = "DIR", num_args = 1.., required = true)]
    pub bags: Vec<PathBuf>,
    /// Plots, gate, format.
    #[command(flatten)]
    pub options: ReportOptionsArgs,
}

/// Arguments of `mpc-sim solve`: an arm and its scenario, or — without `--urdf` — a
/// parameter file whose model is its own discrete `A_data`/`B_data`.
#[derive(Debug, Clone, Args)]
pub struct SolveArgs {
    /// URDF file of the arm (as for `sim`). Without it, `--config` is a ros2_control
    /// parameter file (`mpc_controller: ros__parameters: {...}`, or flat) with the model in
    /// `A_data`/`B_data`/`c_data`, and the whole plan is printed: u (N × nu), x (N+1 × nx),
    /// slacks, status, objective.
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    /// Control the chain from the root link to this link (with `--urdf`).
    #[arg(long, value_name = "LINK", requires = "urdf")]
    pub tip_link: Option<String>,
    /// Hold a joint at a position, JOINT=POSITION (with `--urdf`); repeat for several.
    #[arg(long = "lock", value_name = "JOINT=POSITION", value_parser = parse_lock, requires = "urdf")]
    pub lock: Vec<(String, f64)>,
    /// With `--urdf`: a scenario YAML over the arm's defaults (as for `sim`). Without: the
    /// parameter file with the model.
    #[arg(
        long,
        short = 'c',
        value_name = "FILE",
        required_unless_present = "urdf"
    )]
    pub config: Option<PathBuf>,
    /// A built-in scenario over the arm's defaults instead of a file (with `--urdf`).
    #[arg(
        long,
        value_name = "NAME",
        conflicts_with = "config",
        requires = "urdf"
    )]
    pub scenario: Option<String>,
    /// Backend and formulation.
    #[command(flatten)]
    pub backend: BackendSelect,
    /// The cycle's inputs.
    #[command(flatten)]
    pub inputs: SolveInputs,
}

impl SolveArgs {
    /// The arm and scenario, when `--urdf` is given.
    fn arm_scenario(&self) -> Option<ArmScenario> {
        Some(ArmScenario {
            arm: ArmSource {
                urdf: self.urdf.clone()?,
                tip_link: self.tip_link.clone(),
                lock: self.lock.clone(),
            },
            config: self.config.clone(),
            scenario: self.scenario.clone(),
            backend: self.backend.clone(),
        })
    }
}

/// `mpc-sim sim`: loads the arm and its scenario, runs it and writes its folder
/// ([`crate::cli::run::run`]), refusing what they refuse.
pub fn sim(args: &SimArgs) -> Result<(), CliError> {
    let scenario = args.scenario.load(&args.overrides)?;
    crate::cli::run::run(scenario, &args.run, &TOOL)
}

/// `mpc-sim bench`: the files, then the built-in scenarios (the arm's defaults when neither
/// is given), run as [`crate::cli::bench::run`] runs them.
pub fn bench(args: &BenchArgs) -> Result<(), CliError> {
    let robot = args.arm.robot()?;
    let scenarios: Vec<ScenarioSource> = if args.configs.is_empty() && args.scenarios.is_empty() {
        vec![ScenarioSource::Defaults(robot.name.clone())]
    } else {
        let files = args.configs.iter().cloned().map(ScenarioSource::File);
        let builtins = args.scenarios.iter().cloned().map(ScenarioSource::Builtin);
        files.chain(builtins).collect()
    };
    crate::cli::bench::run(robot, &scenarios, &args.matrix, &TOOL)
}

/// `mpc-sim report`: [`crate::cli::report::report_bags`], plots included.
pub fn report(args: &ReportArgs) -> Result<(), CliError> {
    crate::cli::report::report_bags(&args.bags, &args.options, true)
}

/// `mpc-sim solve`: one cycle of the arm's scenario with `--urdf`
/// ([`crate::cli::solve::run`]), else of the parameter file's own model
/// ([`crate::cli::solve::run_config`]). Panics if `args` has neither `urdf` nor `config`
/// (clap refuses that command line).
pub fn solve(args: &SolveArgs) -> Result<(), CliError> {
    match (args.arm_scenario(), &args.config) {
        (Some(arm), _) => {
            let scenario = arm.load(&SimOverrides::default())?;
            crate::cli::solve::run(&scenario, &args.inputs)
        }
        (None, Some(path)) => crate::cli::solve::run_config(path, &args.backend, &args.inputs),
        (None, None) => unreachable!("clap requires --config without --urdf"),
    }
}
