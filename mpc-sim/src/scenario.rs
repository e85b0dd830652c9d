//! Scenarios: a controller configuration plus the settings of the simulation around it, in
//! one YAML file.
//!
//! A scenario file is a ros2_control parameter file with one extra section:
//!
//! ```yaml
//! controller_manager:
//!   ros__parameters:
//!     update_rate: 100          # Hz, how often update() runs (default 100)
//! mpc_controller:
//!   ros__parameters:            # the controller's parameters, as for ros2_control
//!     joints: [joint1, joint2]
//!     Q_diag: [100.0, 1.0, 100.0, 1.0]
//!     # ...
//! sim:                          # everything that is not a controller parameter
//!   duration: 65.0              # s of simulated time
//!   physics_rate: 1000          # Hz, RK4 step of the plant
//!   initial_state: [0, 0, 0, 0] # [q1, qd1, q2, qd2]
//!   initial_effort: zero        # or static_hold: the drives hold g(q(0)) until the first command
//!   reference: { amplitude: [0.05, 0.05], frequency: 0.5, offset: [0, 0],
//!                velocity: derivative, preview: true }
//!   prediction_model: { kind: fixed, linearize_at: [0.0, 0.0], affine: true }
//! ```
//!
//! `sim:` may also hold `plant` and `sensors` ([`crate::realism`]) and `task`
//! ([`crate::task`]). Every key of `sim` is optional: a key left out keeps the
//! [robot's](crate::robot::Robot) default ([`Robot::sim`](crate::robot::Robot::sim)), and so
//! does every controller parameter the `mpc_controller` section leaves out when the robot
//! has default parameters ([`Robot::parameters`](crate::robot::Robot::parameters), as every
//! arm read by [`crate::arm`] has; the RRBot preset has none, so its scenarios bring a whole
//! controller section). An unknown key is an error. Other `<node>: ros__parameters:` sections
//! (a `joint_state_broadcaster`, say) are ignored, as they configure nodes this simulation
//! does not run; any other top-level key is an error.
//!
//! A robot's built-in scenarios ([`Robot::builtins`](crate::robot::Robot::builtins)) are
//! loaded by name ([`Scenario::builtin`]); a user's file with [`Scenario::from_file`].

use crate::realism::{PlantErrors, SensorSettings};
use crate::robot::Robot;
use crate::settings::{InitialEffort, PredictionModel, ReferenceVelocity, SimSettings};
use mpc_config::config::{FormulationKind, MpcConfig, SolverKind};
use mpc_config::estimator::EstimatorKind;
use mpc_config::params::{ParamValue, Parameters};
use mpc_traits::ConfigError;
use serde::Deserialize;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use thiserror::Error;

/// The controller's name in scenario files (`mpc_controller: ros__parameters:`).
pub const CONTROLLER_NAME: &str = "mpc_controller";

/// Where a scenario came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    /// A built-in scenario.
    Builtin(String),
    /// A file given by the user.
    File(PathBuf),
    /// A robot's defaults alone (no file), named after the robot.
    Defaults(String),
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Origin::Builtin(n) => write!(f, "scenario `{n}`"),
            Origin::File(p) => write!(f, "{}", p.display()),
            Origin::Defaults(n) => write!(f, "the defaults of `{n}`"),
        }
    }
}

/// Why a scenario could not be loaded. Every variant names the scenario or file, and the
/// field where there is one.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// No built-in scenario of that name.
    #[error("unknown scenario `{name}`; the built-in scenarios are {}; or give a YAML file with --config", known.join(", "))]
    Unknown {
        /// The name asked for.
        name: String,
        /// The built-in names.
        known: Vec<String>,
    },
    /// The file could not be read.
    #[error("cannot read scenario file {}: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// Not valid YAML, or a section with the wrong shape.
    #[error("{origin}: {message}")]
    Yaml {
        /// Scenario or file.
        origin: Origin,
        /// What is wrong (serde_norway's message, with line and column where it has them).
        message: String,
    },
    /// A field with an invalid value.
    #[error("{origin}: `{field}`: {message}")]
    Field {
        /// Scenario or file.
        origin: Origin,
        /// The field, as a path in the file (`sim.reference.amplitude`).
        field: String,
        /// What is wrong and what is expected.
        message: String,
    },
}

impl ScenarioError {
    fn field(origin: &Origin, field: impl Into<String>, message: impl Into<String>) -> Self {
        ScenarioError::Field {
            origin: origin.clone(),
            field: field.into(),
            message: message.into(),
        }
    }

    fn config(origin: &Origin, e: ConfigError) -> Self {
        Self::field(
            origin,
            format!("{CONTROLLER_NAME}.ros__parameters.{}", e.field),
            e.message,
        )
    }
}

/// The `sim:` section as written: every key optional, each one given replacing the robot's
/// default ([`SimOverlay::apply`]).
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SimOverlay {
    duration: Option<f64>,
    physics_rate: Option<f64>,
    initial_state: Option<Vec<f64>>,
    initial_effort: Option<InitialEffort>,
    reference: Option<ReferenceOverlay>,
    prediction_model: Option<PredictionOverlay>,
    plant: Option<PlantErrors>,
    sensors: Option<SensorSettings>,
    task: Option<crate::task_settings::TaskSettings>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ReferenceOverlay {
    amplitude: Option<Vec<f64>>,
    frequency: Option<f64>,
    offset: Option<Vec<f64>>,
    velocity: Option<ReferenceVelocity>,
    preview: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PredictionOverlay {
    kind: Option<PredictionModel>,
    linearize_at: Option<Vec<f64>>,
    affine: Option<bool>,
}

#[derive(Deserialize)]
struct SimOnly {
    #[serde(default)]
    sim: Option<SimOverlay>,
}

/// `*dst = v` for every `Some(v)`.
fn put<T>(dst: &mut T, v: Option<T>) {
    if let Some(v) = v {
        *dst = v;
    }
}

impl SimOverlay {
    /// The robot's defaults with every key given here replaced.
    fn apply(self, mut sim: SimSettings) -> SimSettings {
        put(&mut sim.duration, self.duration);
        put(&mut sim.physics_rate, self.physics_rate);
        put(&mut sim.initial_state, self.initial_state);
        put(&mut sim.initial_effort, self.initial_effort);
        put(&mut sim.plant, self.plant);
        put(&mut sim.sensors, self.sensors);
        if let Some(task) = self.task {
            sim.task = Some(task);
        }
        if let Some(r) = self.reference {
            let d = &mut sim.reference;
            put(&mut d.amplitude, r.amplitude);
            put(&mut d.frequency, r.frequency);
            put(&mut d.offset, r.offset);
            put(&mut d.velocity, r.velocity);
            put(&mut d.preview, r.preview);
        }
        if let Some(p) = self.prediction_model {
            let d = &mut sim.prediction_model;
            put(&mut d.kind, p.kind);
            put(&mut d.linearize_at, p.linearize_at);
            put(&mut d.affine, p.affine);
        }
        sim
    }
}

/// Command-line overrides of a scenario's values (`None` = as in the file), applied after
/// the file and checked with it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// `solver` parameter.
    pub solver: Option<SolverKind>,
    /// `formulation` parameter.
    pub formulation: Option<FormulationKind>,
    /// `sim.duration`.
    pub duration: Option<f64>,
    /// `controller_manager.update_rate`.
    pub rate: Option<f64>,
    /// `sim.reference.amplitude`, the same for every joint (the scenario's number of values,
    /// at least one).
    pub amplitude: Option<f64>,
    /// `sim.reference.frequency`.
    pub frequency: Option<f64>,
    /// `sim.initial_state`.
    pub initial_state: Option<Vec<f64>>,
    /// `sim.prediction_model.kind`.
    pub prediction_model: Option<PredictionModel>,
    /// `estimator` parameter.
    pub estimator: Option<EstimatorKind>,
}

/// A loaded, validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Short name (the built-in name, or the file stem).
    pub name: String,
    /// Where it came from.
    pub origin: Origin,
    /// The YAML text as read (copied next to the run's outputs).
    pub yaml: String,
    /// The controller parameters (defaults, file, overrides).
    pub parameters: Parameters,
    /// The validated controller configuration of those parameters.
    pub config: MpcConfig,
    /// Controller update rate (Hz).
    pub update_rate: f64,
    /// The simulation settings.
    pub sim: SimSettings,
    /// The robot it runs on (its model, naming and defaults).
    pub robot: Arc<Robot>,
}

/// The largest number of controller cycles one run may have (the run log is kept in memory).
pub const MAX_CYCLES: f64 = 20_000_000.0;

impl Scenario {
    /// One of `robot`'s built-in scenarios, by name; an unknown name is
    /// [`ScenarioError::Unknown`] (listing the known ones), the rest as
    /// [`from_yaml_str`](Self::from_yaml_str).
    pub fn builtin(
        robot: &Arc<Robot>,
        name: &str,
        overrides: &Overrides,
    ) -> Result<Self, ScenarioError> {
        let (n, text) = robot
            .builtins
            .iter()
            .find(|(n, _)| n == name)
            .ok_or_else(|| ScenarioError::Unknown {
                name: name.to_string(),
                known: robot.builtin_names(),
            })?;
        Self::from_yaml_str(robot, n, Origin::Builtin(n.clone()), text, overrides)
    }

    /// A scenario file for `robot`, named after its stem: an unreadable file is
    /// [`ScenarioError::Read`], the rest as [`from_yaml_str`](Self::from_yaml_str).
    pub fn from_file(
        robot: &Arc<Robot>,
        path: &Path,
        overrides: &Overrides,
    ) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|error| ScenarioError::Read {
            path: path.to_path_buf(),
            error,
        })?;
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("scenario")
            .to_string();
        Self::from_yaml_str(
            robot,
            &name,
            Origin::File(path.to_path_buf()),
            &text,
            overrides,
        )
    }

    /// `robot`'s defaults alone, as an empty scenario file would give them (a robot whose
    /// [`parameters`](Robot::parameters) are `None` refuses: it needs a controller section).
    pub fn defaults(
        robot: &Arc<Robot>,
        name: &str,
        overrides: &Overrides,
    ) -> Result<Self, ScenarioError> {
        Self::from_yaml_str(robot, name, Origin::Defaults(name.into()), "", overrides)
    }

    /// Parses and validates scenario YAML for `robot` (an empty text: its defaults), applies
    /// `sim.task`'s controller parameters ([`crate::task::task_parameters`]) and `overrides`,
    /// and validates the configuration ([`MpcConfig::from_parameters`]). Refuses YAML that
    /// does not parse or has the wrong shape ([`ScenarioError::Yaml`]), and as
    /// [`ScenarioError::Field`] naming the field: an unknown top-level key or
    /// `controller_manager` parameter, a missing controller section where the robot has no
    /// default parameters, no `joints`, a list of the wrong length for the robot, an invalid
    /// controller parameter (`mpc_controller.ros__parameters.<name>`), a duration or update
    /// rate that is not finite and positive, a physics rate outside (0, 1 MHz], rates that do
    /// not give whole nanoseconds per physics step and whole physics steps per cycle, fewer
    /// than one or more than [`MAX_CYCLES`] cycles, an initial state, reference or
    /// `linearize_at` of the wrong length or not finite, a reference leaving the position
    /// bounds, and bad `sim.plant`, `sim.sensors` or `sim.task` values. Allocates (setup
    /// time): the text is kept in [`yaml`](Self::yaml).
    pub fn from_yaml_str(
        robot: &Arc<Robot>,
        name: &str,
        origin: Origin,
        text: &str,
        overrides: &Overrides,
    ) -> Result<Self, ScenarioError> {
        let yaml_err = |message: String| ScenarioError::Yaml {
            origin: origin.clone(),
            message,
        };
        let top = top_level_mapping(&origin, text)?;
        let mut update_rate = top_level_update_rate(&origin, &top, robot)?;
        let mut parameters = controller_parameters(&origin, text, &top, robot)?;
        let overlay = if top.is_empty() {
            None
        } else {
            serde_norway::from_str::<SimOnly>(text)
                .map_err(|e| yaml_err(format!("in the `sim:` section: {e}")))?
                .sim
        };
        let mut sim = overlay.unwrap_or_default().apply(robot.sim.clone());

        if let Some(task) = &sim.task {
            task.validate()
                .map_err(|(field, message)| ScenarioError::field(&origin, field, message))?;
            crate::task_settings::task_parameters(&mut parameters, task, robot.model.chain())
                .map_err(|e| ScenarioError::config(&origin, e))?;
        }
        let handed = apply_overrides(
            &origin,
            overrides,
            &mut parameters,
            &mut sim,
            &mut update_rate,
        )?;
        let config = MpcConfig::from_parameters(&parameters).map_err(|e| {
            if handed && e.field == "initial_state" {
                // The value is the sim's: name the field the user wrote.
                ScenarioError::field(&origin, "sim.initial_state", e.message)
            } else {
                ScenarioError::config(&origin, e)
            }
        })?;
        validate(&origin, &config, update_rate, &sim, robot)?;
        Ok(Self {
            name: name.to_string(),
            origin,
            yaml: text.to_string(),
            parameters,
            config,
            update_rate,
            sim,
            robot: Arc::clone(robot),
        })
    }

    /// Controller cycles in the run: `duration · update_rate`, rounded.
    pub fn cycles(&self) -> u64 {
        (self.sim.duration * self.update_rate).round() as u64
    }

    /// Physics steps per controller cycle.
    pub fn physics_steps_per_cycle(&self) -> u64 {
        (self.sim.physics_rate / self.update_rate).round() as u64
    }

    /// Controller period (ns).
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.update_rate).round() as u64
    }

    /// Physics step (ns).
    pub fn physics_step_ns(&self) -> u64 {
        (1e9 / self.sim.physics_rate).round() as u64
    }
}

/// The document's top-level mapping; an empty (or all-comment) text is an empty mapping.
fn top_level_mapping(origin: &Origin, text: &str) -> Result<serde_norway::Mapping, ScenarioError> {
    use serde_norway::Value as Y;
    let yaml_err = |message: String| ScenarioError::Yaml {
        origin: origin.clone(),
        message,
    };
    let doc: Y =
        serde_norway::from_str(text).map_err(|e| yaml_err(format!("not valid YAML: {e}")))?;
    match doc {
        Y::Mapping(top) => Ok(top),
        Y::Null => Ok(serde_norway::Mapping::new()),
        _ => Err(yaml_err(
            "expected a mapping with `mpc_controller:`, `controller_manager:` and `sim:` sections"
                .into(),
        )),
    }
}

/// The controller parameters: mpc-config's defaults overridden by the file's section when
/// the robot has no defaults of its own; else the robot's, each key the file gives replaced.
fn controller_parameters(
    origin: &Origin,
    text: &str,
    top: &serde_norway::Mapping,
    robot: &Robot,
) -> Result<Parameters, ScenarioError> {
    let section = top
        .get(CONTROLLER_NAME)
        .and_then(|v| v.get("ros__parameters"));
    let Some(base) = &robot.parameters else {
        return Parameters::from_yaml_str(text, Some(CONTROLLER_NAME))
            .map_err(|e| ScenarioError::config(origin, e));
    };
    let Some(section) = section else {
        return Ok(base.clone());
    };
    let given = Parameters::from_yaml_str(text, Some(CONTROLLER_NAME))
        .map_err(|e| ScenarioError::config(origin, e))?;
    let mut parameters = base.clone();
    let keys = section.as_mapping().into_iter().flat_map(|m| m.keys());
    for name in keys.filter_map(|k| k.as_str()) {
        if let Some(v) = given.get(name) {
            check_robot_length(origin, name, v, base.get(name))?;
            parameters
                .set(name, v.clone())
                .map_err(|e| ScenarioError::config(origin, e))?;
        }
    }
    Ok(parameters)
}

/// A list that replaces one of the robot's non-empty default lists (a weight or a bound per
/// state or per joint) must have its length: the error names the list the file gives, not
/// the default one it no longer fits.
fn check_robot_length(
    origin: &Origin,
    name: &str,
    given: &ParamValue,
    default: Option<&ParamValue>,
) -> Result<(), ScenarioError> {
    let (Some(ParamValue::DoubleArray(d)), ParamValue::DoubleArray(g)) = (default, given) else {
        return Ok(());
    };
    if d.is_empty() || d.len() == g.len() {
        return Ok(());
    }
    Err(ScenarioError::field(
        origin,
        format!("{CONTROLLER_NAME}.ros__parameters.{name}"),
        format!(
            "expected {} values, as the robot's default (one per state or per joint), got {}",
            d.len(),
            g.len()
        ),
    ))
}

/// Checks the scenario's top-level sections and reads the controller manager's update rate
/// (the robot's default when not given). Errors come in document order, then a missing
/// controller section where the robot has no default parameters.
fn top_level_update_rate(
    origin: &Origin,
    top: &serde_norway::Mapping,
    robot: &Robot,
) -> Result<f64, ScenarioError> {
    use serde_norway::Value as Y;
    let mut has_controller = false;
    let mut update_rate = robot.update_rate;
    for (k, v) in top {
        let key = k.as_str().unwrap_or("");
        let ros = match v {
            Y::Mapping(m) => m.get("ros__parameters"),
            _ => None,
        };
        match (key, ros) {
            ("sim", _) => {}
            (CONTROLLER_NAME, Some(_)) => has_controller = true,
            ("controller_manager", Some(p)) => {
                update_rate = controller_manager_rate(origin, p, robot.update_rate)?
            }
            (_, Some(_)) => {} // another node's parameters: not ours to run
            _ => {
                return Err(ScenarioError::field(
                    origin,
                    match k.as_str() {
                        Some(name) => name.to_string(),
                        None => format!("{k:?}"),
                    },
                    "unknown top-level key; expected `mpc_controller: ros__parameters:`, `controller_manager: ros__parameters:` or `sim:`",
                ))
            }
        }
    }
    if !has_controller && robot.parameters.is_none() {
        return Err(ScenarioError::field(
            origin,
            CONTROLLER_NAME,
            "missing section `mpc_controller: ros__parameters: {...}` with the controller's parameters",
        ));
    }
    Ok(update_rate)
}

/// Applies the command-line overrides to the parsed parameters and sim settings, and hands the
/// controller the sim's initial state when its own is left empty (returns whether it did).
fn apply_overrides(
    origin: &Origin,
    overrides: &Overrides,
    parameters: &mut Parameters,
    sim: &mut SimSettings,
    update_rate: &mut f64,
) -> Result<bool, ScenarioError> {
    let set = |p: &mut Parameters, name: &str, v: ParamValue| {
        p.set(name, v).map_err(|e| ScenarioError::config(origin, e))
    };
    if let Some(s) = overrides.solver {
        set(parameters, "solver", ParamValue::String(s.name().into()))?;
    }
    if let Some(f) = overrides.formulation {
        set(
            parameters,
            "formulation",
            ParamValue::String(f.name().into()),
        )?;
    }
    if let Some(e) = overrides.estimator {
        set(parameters, "estimator", ParamValue::String(e.name().into()))?;
    }
    if let Some(d) = overrides.duration {
        sim.duration = d;
    }
    if let Some(r) = overrides.rate {
        *update_rate = r;
    }
    if let Some(a) = overrides.amplitude {
        sim.reference.amplitude = vec![a; sim.reference.amplitude.len().max(1)];
    }
    if let Some(f) = overrides.frequency {
        sim.reference.frequency = f;
    }
    if let Some(x0) = &overrides.initial_state {
        sim.initial_state = x0.clone();
    }
    if let Some(kind) = overrides.prediction_model {
        sim.prediction_model.kind = kind;
    }
    // The controller checks its own initial state at configure: hand it the sim's.
    let empty =
        |v: Option<&ParamValue>| matches!(v, Some(ParamValue::DoubleArray(v)) if v.is_empty());
    if !empty(parameters.get("initial_state")) {
        return Ok(false);
    }
    set(
        parameters,
        "initial_state",
        ParamValue::DoubleArray(sim.initial_state.clone()),
    )?;
    Ok(true)
}

fn controller_manager_rate(
    origin: &Origin,
    p: &serde_norway::Value,
    default: f64,
) -> Result<f64, ScenarioError> {
    use serde_norway::Value as Y;
    let field = "controller_manager.ros__parameters.update_rate";
    let Y::Mapping(m) = p else {
        return Err(ScenarioError::field(
            origin,
            "controller_manager.ros__parameters",
            "expected a mapping of parameters",
        ));
    };
    let mut rate = default;
    for (k, v) in m {
        match (k.as_str(), v) {
            (Some("update_rate"), Y::Number(n)) => {
                rate = n.as_f64().unwrap_or(f64::NAN);
            }
            (Some("update_rate"), other) => {
                return Err(ScenarioError::field(
                    origin,
                    field,
                    format!("expected a number of Hz, got {other:?}"),
                ))
            }
            // ros2_control lists controllers here as `<name>: {type: ...}`.
            (Some(_), Y::Mapping(_)) => {}
            (key, _) => {
                return Err(ScenarioError::field(
                    origin,
                    format!("controller_manager.ros__parameters.{}", key.unwrap_or("?")),
                    "unknown parameter; only `update_rate` (Hz) is read here",
                ))
            }
        }
    }
    Ok(rate)
}

fn finite_list(
    origin: &Origin,
    field: &str,
    v: &[f64],
    len: usize,
    shape: &str,
) -> Result<(), ScenarioError> {
    if v.len() != len {
        return Err(ScenarioError::field(
            origin,
            field,
            format!("expected {len} values ({shape}), got {}", v.len()),
        ));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(ScenarioError::field(
            origin,
            format!("{field}[{i}]"),
            format!("must be a finite number, got {}", v[i]),
        ));
    }
    Ok(())
}

fn validate(
    origin: &Origin,
    config: &MpcConfig,
    update_rate: f64,
    sim: &SimSettings,
    robot: &Robot,
) -> Result<(), ScenarioError> {
    let joints = config.joints.len();
    if joints == 0 {
        return Err(ScenarioError::config(
            origin,
            ConfigError::new(
                "joints",
                format!(
                    "must name the robot's joints ({}), so the controller can claim their interfaces",
                    robot.joint_names().join(", ")
                ),
            ),
        ));
    }
    validate_timing(origin, update_rate, sim)?;
    finite_list(
        origin,
        "sim.initial_state",
        &sim.initial_state,
        config.nx(),
        "[q1, qd1, q2, qd2, ...]: one position and one velocity per joint",
    )?;
    validate_reference(origin, config, sim)?;
    finite_list(
        origin,
        "sim.prediction_model.linearize_at",
        &sim.prediction_model.linearize_at,
        joints,
        "one joint position in rad per joint",
    )?;
    sim.plant
        .validate(joints)
        .and_then(|()| sim.sensors.validate())
        .map_err(|(field, message)| ScenarioError::field(origin, field, message))?;
    Ok(())
}

/// Checks the run's duration, the controller and physics rates, and that they fit together:
/// whole nanoseconds per physics step, whole physics steps per controller cycle.
fn validate_timing(
    origin: &Origin,
    update_rate: f64,
    sim: &SimSettings,
) -> Result<(), ScenarioError> {
    let f = |field: &str, message: String| ScenarioError::field(origin, field, message);
    if !(sim.duration.is_finite() && sim.duration > 0.0) {
        return Err(f(
            "sim.duration",
            format!(
                "must be a finite number of seconds > 0, got {}",
                sim.duration
            ),
        ));
    }
    let rate_field = "controller_manager.ros__parameters.update_rate";
    if !(update_rate.is_finite() && update_rate > 0.0) {
        return Err(f(
            rate_field,
            format!("must be a finite rate in Hz > 0, got {update_rate}"),
        ));
    }
    let physics = sim.physics_rate;
    if !(physics.is_finite() && physics > 0.0 && physics <= 1e6) {
        return Err(f(
            "sim.physics_rate",
            format!("must be a rate in Hz in (0, 1e6], got {physics}"),
        ));
    }
    let whole_ns = |rate: f64| {
        let ns = 1e9 / rate;
        (ns - ns.round()).abs() < 1e-6 * ns.max(1.0)
    };
    if !whole_ns(physics) {
        return Err(f(
            "sim.physics_rate",
            format!("{physics} Hz does not give a whole number of nanoseconds per step (use e.g. 1000, 2000, 500)"),
        ));
    }
    let ratio = physics / update_rate;
    if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-9 {
        return Err(f(
            rate_field,
            format!(
                "the controller rate ({update_rate} Hz) must divide the physics rate ({physics} Hz) a whole number of times, so that the plant takes whole RK4 steps between controller updates (e.g. 100, 200, 500 or 1000 Hz at 1000 Hz physics)"
            ),
        ));
    }
    let cycles = sim.duration * update_rate;
    if cycles > MAX_CYCLES {
        return Err(f(
            "sim.duration",
            format!("{} s at {update_rate} Hz is {cycles:.0} controller cycles; at most {MAX_CYCLES:.0} are recorded in one run", sim.duration),
        ));
    }
    if cycles < 1.0 {
        return Err(f(
            "sim.duration",
            format!(
                "{} s at {update_rate} Hz is less than one controller cycle",
                sim.duration
            ),
        ));
    }
    Ok(())
}

/// Checks the reference trajectory: one finite, non-negative amplitude and one offset per
/// joint, a finite frequency, and a sweep that stays inside the position bounds.
fn validate_reference(
    origin: &Origin,
    config: &MpcConfig,
    sim: &SimSettings,
) -> Result<(), ScenarioError> {
    let f = |field: &str, message: String| ScenarioError::field(origin, field, message);
    let joints = config.joints.len();
    let r = &sim.reference;
    finite_list(
        origin,
        "sim.reference.amplitude",
        &r.amplitude,
        joints,
        "one amplitude in rad per joint",
    )?;
    finite_list(
        origin,
        "sim.reference.offset",
        &r.offset,
        joints,
        "one offset in rad per joint",
    )?;
    if let Some(i) = r.amplitude.iter().position(|a| *a < 0.0) {
        return Err(f(
            &format!("sim.reference.amplitude[{i}]"),
            format!("must be ≥ 0 rad, got {}", r.amplitude[i]),
        ));
    }
    if !(r.frequency.is_finite() && r.frequency >= 0.0) {
        return Err(f(
            "sim.reference.frequency",
            format!("must be a finite frequency in Hz ≥ 0, got {}", r.frequency),
        ));
    }
    // The reference must stay where the controller is allowed to go.
    for j in 0..joints {
        let (lo, hi) = (
            config.spec.state_lower[2 * j],
            config.spec.state_upper[2 * j],
        );
        let (a, o) = (r.amplitude[j], r.offset[j]);
        if o - a < lo || o + a > hi {
            return Err(f(
                &format!("sim.reference.amplitude[{j}]"),
                format!("the reference offset ± amplitude = [{}, {}] rad leaves the position bounds [{lo}, {hi}] (state_lower/state_upper[{}])", o - a, o + a, 2 * j),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_urdf::RigidBodyModel;

    fn arm() -> Arc<Robot> {
        let model = RigidBodyModel::from_urdf_str(crate::RRBOT_URDF_FOR_TESTS).unwrap();
        crate::arm::arm_robot(model).unwrap().shared()
    }

    fn load(robot: &Arc<Robot>, text: &str) -> Result<Scenario, ScenarioError> {
        let origin = Origin::File("t.yaml".into());
        Scenario::from_yaml_str(robot, "t", origin, text, &Overrides::default())
    }

    #[test]
    fn a_file_overrides_the_robot_defaults_key_by_key() {
        let robot = arm();
        let d = Scenario::defaults(&robot, "rrbot", &Overrides::default()).unwrap();
        assert_eq!(d.origin.to_string(), "the defaults of `rrbot`");
        assert_eq!((d.sim.duration, d.update_rate), (20.0, 100.0));
        let text = "mpc_controller:\n  ros__parameters:\n    prediction_horizon: 10\n\
                    sim:\n  duration: 2.5\n  reference:\n    frequency: 0.1\n";
        let s = load(&robot, text).unwrap();
        assert_eq!(s.config.spec.horizon, 10);
        assert_eq!(s.config.spec.weights.q, d.config.spec.weights.q);
        assert_eq!(s.sim.duration, 2.5);
        assert_eq!(s.sim.reference.frequency, 0.1);
        assert_eq!(s.sim.reference.amplitude, d.sim.reference.amplitude);
        assert_eq!(s.sim.prediction_model, d.sim.prediction_model);
    }

    #[test]
    fn lists_that_no_longer_fit_the_robot_are_named() {
        let robot = arm();
        let e = load(
            &robot,
            "mpc_controller:\n  ros__parameters:\n    R_diag: [1.0]\n",
        );
        let e = e.unwrap_err().to_string();
        assert!(
            e.contains("`mpc_controller.ros__parameters.R_diag`: expected 2"),
            "{e}"
        );
        let e = load(&robot, "sim:\n  initial_state: [0.0]\n").unwrap_err();
        assert!(e.to_string().contains("`sim.initial_state`"), "{e}");
        let e = load(&robot, "sim:\n  prediction_model:\n    kind: along_plan\n").unwrap();
        assert_eq!(e.sim.prediction_model.kind, PredictionModel::AlongPlan);
    }
}
