//! The typed, validated controller configuration, built from [`Parameters`].
//!
//! ```
//! use mpc_config::config::MpcConfig;
//! let yaml = r#"
//! mpc_controller:
//!   ros__parameters:
//!     joints: [joint1]
//!     prediction_horizon: 10
//!     dt: 0.01
//!     A_data: [1.0, 0.01, 0.0, 1.0]
//!     B_data: [0.0, 0.01]
//!     Q_diag: [10.0, 1.0]
//!     R_diag: [0.1]
//!     input_lower: [-3.0]
//!     input_upper: [3.0]
//!     input_rate_lower: [-10.0]
//!     input_rate_upper: [10.0]
//! "#;
//! let cfg = MpcConfig::from_yaml_str(yaml, None).unwrap();
//! assert_eq!((cfg.nx(), cfg.nu()), (2, 1));
//! // Rates are per second in the file, per prediction step in the problem (the first step,
//! // one control period long, is scaled by `MpcInput::first_step_scale`):
//! assert!((cfg.spec.delta_upper[0] - 0.1).abs() < 1e-12);
//! ```

use crate::estimator::EstimatorConfig;
use crate::general::{general_from_parameters, parameter_of, DefaultPenalty};
use crate::params::{self, Parameters};
use crate::trajectory::TrajectoryConfig;
use mpc_traits::error::ConfigError;
use mpc_traits::model::LtiModel;
use mpc_traits::mpc::{MpcSpec, SlackPenalty, TerminalCost, Weights};
use mpc_traits::solver::QpSettings;
use std::time::Duration;

/// Which QP formulation to build (the vocabulary's, here under the configuration's path too).
pub use mpc_traits::mpc::FormulationKind;

/// The built-in solvers, by the names they are registered under in the controller's backend
/// registry (`mpc_controller::backends`): three QP backends, paired with a `formulation`, and
/// the structured Riccati solver, which builds from the model directly. Each is compiled in
/// with mpc-controller's cargo feature of its name (`riccati`, `activeset` and `clarabel` by
/// default, `osqp` not). The `solver` parameter is a name, not this enum, so that a user's
/// own backend can be selected the same way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverKind {
    /// The structured dual active set with Riccati solves (`solver-riccati`), cost linear in
    /// the horizon; not a QP backend (`formulation` does not apply).
    Riccati,
    /// The native dual active-set solver (`solver-activeset`).
    ActiveSet,
    /// Clarabel interior point (`solver-clarabel`).
    Clarabel,
    /// OSQP ADMM (`solver-osqp`, cargo feature `osqp`).
    Osqp,
}

impl SolverKind {
    /// Every built-in solver, in the registry's default order (the first compiled in is the
    /// default).
    pub const ALL: [SolverKind; 4] = [Self::Riccati, Self::ActiveSet, Self::Clarabel, Self::Osqp];

    /// Parses `riccati | activeset | clarabel | osqp` (`active_set` and `daqp` also name the
    /// active-set solver); anything else is an error naming `solver`.
    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        match s {
            "riccati" => Ok(Self::Riccati),
            "activeset" | "active_set" | "daqp" => Ok(Self::ActiveSet),
            "clarabel" => Ok(Self::Clarabel),
            "osqp" => Ok(Self::Osqp),
            other => Err(ConfigError::new(
                "solver",
                format!("unknown solver `{other}`; expected riccati | activeset | clarabel | osqp"),
            )),
        }
    }
    /// The config spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::Riccati => "riccati",
            Self::ActiveSet => "activeset",
            Self::Clarabel => "clarabel",
            Self::Osqp => "osqp",
        }
    }
    /// True for the QP backends (paired with a `formulation`), false for the structured
    /// solver.
    pub fn is_qp_backend(self) -> bool {
        self != Self::Riccati
    }
}

/// What the diagonal input weight `R` weighs the inputs around (`input_reference`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum InputReference {
    /// Zero: `R` weighs the input itself (an effort that holds the arm against gravity costs,
    /// so the plan settles short of the reference by `R`'s weight).
    #[default]
    None,
    /// The input the prediction model needs to follow the state reference, computed every
    /// cycle from the model's stages and the reference (the effort that holds the arm, plus
    /// the one that accelerates it along a trajectory): `R` then damps the plan around that
    /// feed-forward instead of pulling it off the reference. Needs a state reference.
    Model,
}

impl InputReference {
    /// Parses `none | model`; anything else is an error naming `input_reference`.
    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        match s {
            "none" => Ok(Self::None),
            "model" => Ok(Self::Model),
            other => Err(ConfigError::new(
                "input_reference",
                format!("unknown input reference `{other}`; expected none or model"),
            )),
        }
    }
    /// The config spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Model => "model",
        }
    }
}

/// Which prediction model the MPC uses each cycle (`prediction_model`). Deserialises from
/// its config spelling (`fixed`, `at_state`, `along_plan`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PredictionModel {
    /// The model as configured (`A_data`/`B_data` or `set_model`), linearised once.
    #[default]
    Fixed,
    /// Re-linearised about the measured state (and the last command) every cycle, the same
    /// model for every stage.
    AtState,
    /// Stage `k` linearised about the previous cycle's plan, shifted to this cycle (a
    /// real-time-iteration scheme): `A_k`, `B_k`, `c_k` per stage, prepared after the command
    /// is written.
    AlongPlan,
}

impl PredictionModel {
    /// Parses `fixed | at_state | along_plan`; anything else is an error naming
    /// `prediction_model`.
    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        match s {
            "fixed" => Ok(Self::Fixed),
            "at_state" => Ok(Self::AtState),
            "along_plan" => Ok(Self::AlongPlan),
            other => Err(ConfigError::new(
                "prediction_model",
                format!(
                    "unknown prediction model `{other}`; expected fixed, at_state or along_plan"
                ),
            )),
        }
    }
    /// The config spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::AtState => "at_state",
            Self::AlongPlan => "along_plan",
        }
    }
    /// True unless [`Fixed`](Self::Fixed): the model changes every cycle.
    pub fn is_time_varying(self) -> bool {
        self != Self::Fixed
    }
}

impl std::fmt::Display for PredictionModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Which stages of an `along_plan` prediction model are re-linearised after each cycle
/// (`relinearize`). Deserialises from its config spelling (`per_step`, `per_step_batched`,
/// `every_cycle`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Relinearize {
    /// Rate-consistent: when the plan ages less than half a step per cycle
    /// (`round(T/dt) = 0`, e.g. 1 kHz with `dt = 10 ms`), stage 0 every cycle and a rotating
    /// window of the later stages, sized so that each is re-linearised at least once per
    /// `dt` of elapsed time; otherwise (`T ≥ dt/2`) every stage every cycle.
    PerStep,
    /// As `PerStep`, but the later stages are re-linearised into a staging copy, in
    /// consecutive windows from stage 1 up, and handed to the solver together once all of
    /// them are refreshed (every `⌊dt/T⌋` cycles); stage 0 is handed over every cycle. A
    /// solver that refactors only what changed (riccati) then redoes stage 0 alone in the
    /// other cycles. A later stage's linearisation point is then up to about `2 dt` old
    /// instead of `dt`. The default.
    #[default]
    PerStepBatched,
    /// Every stage every cycle, whatever the rate.
    EveryCycle,
}

impl Relinearize {
    /// Parses `per_step | per_step_batched | every_cycle`; anything else is an error naming
    /// `relinearize`.
    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        match s {
            "per_step" => Ok(Self::PerStep),
            "per_step_batched" => Ok(Self::PerStepBatched),
            "every_cycle" => Ok(Self::EveryCycle),
            other => Err(ConfigError::new(
                "relinearize",
                format!("unknown relinearize mode `{other}`; expected per_step, per_step_batched or every_cycle"),
            )),
        }
    }
    /// The config spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::PerStep => "per_step",
            Self::PerStepBatched => "per_step_batched",
            Self::EveryCycle => "every_cycle",
        }
    }
}

impl std::fmt::Display for Relinearize {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// When a non-optimal solve is still used ("approximate").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproximateAcceptance {
    /// Maximum primal residual.
    pub primal_tol: f64,
    /// Maximum dual residual.
    pub dual_tol: f64,
}

/// The full controller configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcConfig {
    /// Joint names, in model order.
    pub joints: Vec<String>,
    /// Prediction step (s).
    pub dt: f64,
    /// The period `T` the control loop runs at (s): the first interval of the prediction grid
    /// (docs/formulation.md). Not a parameter: `dt` as read from the parameters; the
    /// controller sets it from its expected period before it builds the solver.
    pub control_period: f64,
    /// The MPC problem (weights, bounds, horizon, terminal cost).
    pub spec: MpcSpec,
    /// The model from `A_data`/`B_data`/`c_data`, if given in the file.
    pub model: Option<LtiModel>,
    /// Backend settings.
    pub qp: QpSettings,
    /// Backend, by name (`solver`): looked up in the controller's backend registry at
    /// configure, which refuses a name it does not know and lists the ones it does. `None`
    /// (the parameter left empty) = the registry's default, the first compiled-in solver of
    /// riccati, activeset, clarabel, osqp.
    pub solver: Option<String>,
    /// Formulation.
    pub formulation: FormulationKind,
    /// Prediction model: fixed, or re-linearised every cycle (needs a linearizer in code).
    pub prediction_model: PredictionModel,
    /// Which stages of `along_plan` are re-linearised after each cycle (ignored by the other
    /// prediction models).
    pub relinearize: Relinearize,
    /// Use full reference trajectories.
    pub reference_preview: bool,
    /// What `R` weighs the inputs around.
    pub input_reference: InputReference,
    /// Joint trajectories: capacity, partial goals, interpolation.
    pub trajectory: TrajectoryConfig,
    /// Thresholds for using a non-optimal solve.
    pub approximate: ApproximateAcceptance,
    /// Expected initial state, checked against the state bounds.
    pub initial_state: Option<Vec<f64>>,
    /// After this many consecutive cycles without a usable solve, `update()` reports an error
    /// (still writing the fallback command); `None` (parameter 0) = never.
    pub max_consecutive_failures: Option<u32>,
    /// Configure refuses a configuration whose estimated memory exceeds this (MB = 10⁶ bytes).
    pub max_solver_memory_mb: u64,
    /// The state and disturbance estimator (`estimator: kalman`); `None` = the measured
    /// state goes to the MPC as it is.
    pub estimator: Option<EstimatorConfig>,
}

/// An error of the problem description ([`MpcSpec::validate`], the formulations' build, a
/// retune's weights), which names the spec's own fields (`weights.q[1]`, `delta_lower`,
/// `general.rows.g`), renamed to the parameter it comes from (`Q_diag[1]`,
/// `input_rate_lower`, `G_data`), the index kept (a general term's field is kept in the
/// message, for its stage); an error naming a parameter already, or a field no parameter
/// sets, stays as it is. For the controller, the node and the C ABI, which speak parameters.
pub fn parameter_error(e: ConfigError) -> ConfigError {
    let Some(name) = parameter_of(&e.field) else {
        return e;
    };
    if e.field.starts_with("general.") {
        return ConfigError::new(name, format!("{} ({})", e.message, e.field));
    }
    let index = &e.field[e.field.find('[').unwrap_or(e.field.len())..];
    ConfigError::new(format!("{name}{index}"), e.message)
}

/// A list parameter with a default: [`params::expand_or_default`] of its value.
fn expand_or_default(
    p: &Parameters,
    name: &str,
    len: usize,
    default: f64,
) -> Result<Vec<f64>, ConfigError> {
    params::expand_or_default(name, p.doubles(name)?, len, default, "values")
}

fn positive(p: &Parameters, name: &str) -> Result<f64, ConfigError> {
    let v = p.double(name)?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ConfigError::new(
            name,
            format!("must be a finite number > 0, got {v}"),
        ))
    }
}

/// The `solver` parameter: empty = the default backend; otherwise a name (checked here for its
/// spelling only: which names exist is the registry's business, at configure).
fn solver_name(name: &str) -> Result<Option<String>, ConfigError> {
    if name.is_empty() {
        Ok(None)
    } else if mpc_traits::solver::is_backend_name(name) {
        Ok(Some(name.to_string()))
    } else {
        Err(ConfigError::new(
            "solver",
            format!(
                "`{name}` is not a backend name (ASCII letters, digits, `_`, `-`, `.`); leave it empty for the default backend"
            ),
        ))
    }
}

impl MpcConfig {
    /// Parses YAML (flat or ros2_control form) and validates: refuses what
    /// [`Parameters::from_yaml_str`] and [`from_parameters`](Self::from_parameters) refuse.
    pub fn from_yaml_str(text: &str, controller_name: Option<&str>) -> Result<Self, ConfigError> {
        Self::from_parameters(&Parameters::from_yaml_str(text, controller_name)?)
    }

    /// Reads a YAML file and validates: refuses what [`Parameters::from_yaml_file`] and
    /// [`from_parameters`](Self::from_parameters) refuse.
    pub fn from_yaml_file(
        path: &std::path::Path,
        controller_name: Option<&str>,
    ) -> Result<Self, ConfigError> {
        Self::from_parameters(&Parameters::from_yaml_file(path, controller_name)?)
    }

    /// Builds and validates the typed configuration. Every inconsistency is an error naming
    /// the parameter: lengths, intervals, weights, model sizes, indices, unknown choices, and
    /// an initial state outside hard bounds. Allocates (setup time).
    pub fn from_parameters(p: &Parameters) -> Result<Self, ConfigError> {
        // The parts are read in the order the parameters were always checked, so that the
        // first error reported for a file with several problems stays the same.
        let (spec, dt) = Self::spec_from_parameters(p)?;
        let (nx, nu) = (spec.weights.q.len(), spec.weights.r.len());
        let model = Self::model_from_parameters(p, nx, nu)?;
        let qp = Self::qp_settings_from_parameters(p)?;
        Self::assemble(p, spec, dt, model, qp)
    }

    /// The MPC problem (weights, horizon, bounds, slacks, terminal cost; validated) and the
    /// prediction step.
    fn spec_from_parameters(p: &Parameters) -> Result<(MpcSpec, f64), ConfigError> {
        let q = p.doubles("Q_diag")?.to_vec();
        let r = p.doubles("R_diag")?.to_vec();
        let (nx, nu) = (q.len(), r.len());
        if nx == 0 {
            return Err(ConfigError::new(
                "Q_diag",
                "must have one weight per state (nx ≥ 1)",
            ));
        }
        if nu == 0 {
            return Err(ConfigError::new(
                "R_diag",
                "must have one weight per input (nu ≥ 1)",
            ));
        }
        let horizon = p.integer("prediction_horizon")?;
        if !(1..=10_000).contains(&horizon) {
            return Err(ConfigError::new(
                "prediction_horizon",
                format!("must be between 1 and 10000, got {horizon}"),
            ));
        }
        let dt = positive(p, "dt")?;
        let s = expand_or_default(p, "S_diag", nu, 0.0)?;
        let inf = f64::INFINITY;
        let state_lower = expand_or_default(p, "state_lower", nx, -inf)?;
        let state_upper = expand_or_default(p, "state_upper", nx, inf)?;
        let input_lower = p.doubles("input_lower")?.to_vec();
        let input_upper = p.doubles("input_upper")?.to_vec();
        let rate_lower = expand_or_default(p, "input_rate_lower", nu, -inf)?;
        let rate_upper = expand_or_default(p, "input_rate_upper", nu, inf)?;
        let soft_indices = p
            .integers("velocity_indices")?
            .iter()
            .enumerate()
            .map(|(k, &i)| {
                usize::try_from(i).map_err(|_| {
                    ConfigError::new(
                        format!("velocity_indices[{k}]"),
                        format!("must be ≥ 0, got {i}"),
                    )
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let terminal = match p.string("terminal_cost")? {
            "none" => TerminalCost::None,
            "scaled_q" => TerminalCost::ScaledQ(p.double("terminal_cost_scale")?),
            "dare" => TerminalCost::Dare,
            other => {
                return Err(ConfigError::new(
                    "terminal_cost",
                    format!("unknown terminal cost `{other}`; expected none | scaled_q | dare"),
                ))
            }
        };
        let spec = MpcSpec {
            horizon: horizon as usize,
            weights: Weights { q, r, s },
            terminal,
            state_lower,
            state_upper,
            soft_indices,
            slack: SlackPenalty {
                rho1: p.double("slack_rho_1")?,
                rho2: p.double("slack_rho_2")?,
            },
            input_lower,
            input_upper,
            delta_lower: rate_lower.iter().map(|r| r * dt).collect(),
            delta_upper: rate_upper.iter().map(|r| r * dt).collect(),
            general: Default::default(),
        };
        spec.validate(nx, nu).map_err(parameter_error)?;
        let penalty = DefaultPenalty {
            l1: spec.slack.rho1,
            l2: spec.slack.rho2,
        };
        let spec = MpcSpec {
            general: general_from_parameters(p, nx, nu, penalty)?,
            ..spec
        };
        spec.validate(nx, nu).map_err(parameter_error)?;
        Ok((spec, dt))
    }

    /// The model from `A_data` / `B_data` / `c_data` (row-major), if the file gives one.
    fn model_from_parameters(
        p: &Parameters,
        nx: usize,
        nu: usize,
    ) -> Result<Option<LtiModel>, ConfigError> {
        let a = p.doubles("A_data")?;
        let b = p.doubles("B_data")?;
        let c = p.doubles("c_data")?;
        let model = match (a.is_empty(), b.is_empty()) {
            (true, true) if c.is_empty() => None,
            (true, true) => {
                return Err(ConfigError::new(
                    "c_data",
                    "given without A_data and B_data",
                ))
            }
            (false, true) => {
                return Err(ConfigError::new(
                    "B_data",
                    "A_data is given but B_data is not",
                ))
            }
            (true, false) => {
                return Err(ConfigError::new(
                    "A_data",
                    "B_data is given but A_data is not",
                ))
            }
            (false, false) => {
                if a.len() != nx * nx {
                    return Err(ConfigError::new(
                        "A_data",
                        format!(
                            "expected nx*nx = {} values (nx = {nx} from Q_diag), got {}",
                            nx * nx,
                            a.len()
                        ),
                    ));
                }
                if b.len() != nx * nu {
                    return Err(ConfigError::new(
                        "B_data",
                        format!(
                            "expected nx*nu = {} values (nx = {nx} from Q_diag, nu = {nu} from R_diag), got {}",
                            nx * nu,
                            b.len()
                        ),
                    ));
                }
                if !c.is_empty() && c.len() != nx {
                    return Err(ConfigError::new(
                        "c_data",
                        format!("expected nx = {nx} values, got {}", c.len()),
                    ));
                }
                let c = (!c.is_empty()).then_some(c);
                Some(
                    LtiModel::from_row_major(nx, nu, a, b, c)
                        .map_err(|e| ConfigError::new("A_data", e.to_string()))?,
                )
            }
        };
        Ok(model)
    }

    /// The backend settings: iteration and time limits, tolerances, polishing.
    fn qp_settings_from_parameters(p: &Parameters) -> Result<QpSettings, ConfigError> {
        let max_iter = p.integer("max_iterations")?;
        if !(1..=u32::MAX as i64).contains(&max_iter) {
            return Err(ConfigError::new(
                "max_iterations",
                format!("must be ≥ 1, got {max_iter}"),
            ));
        }
        let time_limit = p.double("time_limit")?;
        if !(time_limit.is_finite() && time_limit >= 0.0) {
            return Err(ConfigError::new(
                "time_limit",
                format!("must be ≥ 0 s, got {time_limit}"),
            ));
        }
        let qp = QpSettings {
            max_iter: max_iter as u32,
            eps_abs: p.double("abs_tol")?,
            eps_rel: p.double("rel_tol")?,
            time_limit: (time_limit > 0.0).then(|| Duration::from_secs_f64(time_limit)),
            polish: p.boolean("polish")?,
            adaptive_rho: p.boolean("adaptive_rho")?,
            ..QpSettings::default()
        };
        qp.validate().map_err(|e| {
            let field = match &e {
                mpc_traits::error::SolverError::InvalidSetting {
                    field: "eps_abs", ..
                } => "abs_tol",
                mpc_traits::error::SolverError::InvalidSetting {
                    field: "eps_rel", ..
                } => "rel_tol",
                _ => "solver",
            };
            ConfigError::new(field, e.to_string())
        })?;
        Ok(qp)
    }

    /// The configuration from its checked parts and the remaining parameters (joints, initial
    /// state, solver, formulation, loop settings).
    fn assemble(
        p: &Parameters,
        spec: MpcSpec,
        dt: f64,
        model: Option<LtiModel>,
        qp: QpSettings,
    ) -> Result<Self, ConfigError> {
        let nx = spec.weights.q.len();
        let spec_nu = spec.weights.r.len();
        let joints = p.strings("joints")?.to_vec();
        if let Some(i) = joints.iter().position(|j| j.trim().is_empty()) {
            return Err(ConfigError::new(
                format!("joints[{i}]"),
                "joint names cannot be empty",
            ));
        }
        let initial = p.doubles("initial_state")?;
        let initial_state = if initial.is_empty() {
            None
        } else if initial.len() != nx {
            return Err(ConfigError::new(
                "initial_state",
                format!("expected nx = {nx} values, got {}", initial.len()),
            ));
        } else {
            Some(initial.to_vec())
        };
        let max_failures = p.integer("max_consecutive_failures")?;
        if !(0..=u32::MAX as i64).contains(&max_failures) {
            return Err(ConfigError::new(
                "max_consecutive_failures",
                format!("must be ≥ 0 (0 = never give up), got {max_failures}"),
            ));
        }
        let max_memory = p.integer("max_solver_memory_mb")?;
        if max_memory < 1 {
            return Err(ConfigError::new(
                "max_solver_memory_mb",
                format!("must be ≥ 1 (MB), got {max_memory}"),
            ));
        }
        let cfg = Self {
            joints,
            dt,
            control_period: dt,
            spec,
            model,
            qp,
            solver: solver_name(p.string("solver")?)?,
            formulation: FormulationKind::parse(p.string("formulation")?)?,
            prediction_model: PredictionModel::parse(p.string("prediction_model")?)?,
            relinearize: Relinearize::parse(p.string("relinearize")?)?,
            reference_preview: p.boolean("reference_preview")?,
            input_reference: InputReference::parse(p.string("input_reference")?)?,
            trajectory: TrajectoryConfig::from_parameters(p)?,
            approximate: ApproximateAcceptance {
                primal_tol: positive(p, "approx_primal_tol")?,
                dual_tol: positive(p, "approx_dual_tol")?,
            },
            initial_state,
            max_consecutive_failures: (max_failures > 0).then_some(max_failures as u32),
            max_solver_memory_mb: max_memory as u64,
            estimator: EstimatorConfig::from_parameters(p, nx, spec_nu)?,
        };
        if let Some(x0) = &cfg.initial_state {
            cfg.check_initial_state(x0)?;
        }
        if cfg.input_reference == InputReference::Model && !cfg.spec.state_tracks_reference() {
            return Err(ConfigError::new(
                "input_reference",
                "`model` computes the input that follows a state reference; with an output-space reference (output_reference: outputs) give it none",
            ));
        }
        let output_disturbance = cfg.estimator.as_ref().map(|e| e.disturbance)
            == Some(crate::estimator::DisturbanceModel::Output);
        if output_disturbance && !cfg.spec.state_tracks_reference() {
            return Err(ConfigError::new(
                "disturbance",
                "an output disturbance shifts a state reference; with an output-space \
                 reference (C_data) use `disturbance: input`",
            ));
        }
        Ok(cfg)
    }

    /// States.
    pub fn nx(&self) -> usize {
        self.spec.weights.q.len()
    }
    /// Inputs.
    pub fn nu(&self) -> usize {
        self.spec.weights.r.len()
    }

    /// [`MpcInput::first_step_scale`](mpc_traits::mpc::MpcInput::first_step_scale) for a loop
    /// running every `period`: `period / dt`, so that the first rate row allows
    /// `rate · period` (the rows between prediction steps keep `rate · dt`).
    ///
    /// ```
    /// # use mpc_config::config::MpcConfig;
    /// # use std::time::Duration;
    /// # let yaml = "dt: 0.01\nQ_diag: [1]\nR_diag: [1]\ninput_lower: [-1]\ninput_upper: [1]\n";
    /// # let cfg = MpcConfig::from_yaml_str(yaml, None).unwrap();
    /// assert!((cfg.first_step_scale(Duration::from_millis(1)) - 0.1).abs() < 1e-12);
    /// assert!((cfg.first_step_scale(Duration::from_millis(10)) - 1.0).abs() < 1e-12);
    /// ```
    pub fn first_step_scale(&self, period: Duration) -> f64 {
        period.as_secs_f64() / self.dt
    }

    /// The first interval of the prediction grid in prediction steps: `control_period / dt`,
    /// snapped to exactly 1 within 1e-6 (a period rounded to whole nanoseconds, such as
    /// `dt = 1/30 s`, stays the uniform grid).
    pub fn first_interval_steps(&self) -> f64 {
        let s = self.control_period / self.dt;
        if (s - 1.0).abs() < 1e-6 {
            1.0
        } else {
            s
        }
    }

    /// Checks that a state satisfies the **hard** state bounds. A start outside them makes
    /// the first QP infeasible (±2.5 rad bounds and a start near ±3.14): better refused at
    /// configure time. Soft bounds may be violated. Refuses a wrong length (`initial_state`),
    /// a non-finite entry (`initial_state[i]`) and an entry outside its hard bounds
    /// (`state_lower[i]`). `O(nx s)` for `s` soft indices; only the error allocates.
    pub fn check_initial_state(&self, x0: &[f64]) -> Result<(), ConfigError> {
        if x0.len() != self.nx() {
            return Err(ConfigError::new(
                "initial_state",
                format!("expected nx = {} values, got {}", self.nx(), x0.len()),
            ));
        }
        for (i, &x) in x0.iter().enumerate() {
            if !x.is_finite() {
                return Err(ConfigError::new(
                    format!("initial_state[{i}]"),
                    "is not finite",
                ));
            }
            if self.spec.soft_indices.contains(&i) {
                continue;
            }
            let (lo, hi) = (self.spec.state_lower[i], self.spec.state_upper[i]);
            if x < lo || x > hi {
                return Err(ConfigError::new(
                    format!("state_lower[{i}]"),
                    format!(
                        "the initial state x[{i}] = {x} is outside the hard bounds [{lo}, {hi}]: the first QP would be infeasible"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks that a model matches the configured sizes: an error names `Q_diag` (whose
    /// length is `nx`) or `R_diag` (`nu`). Only the error allocates.
    pub fn check_model_size(&self, nx: usize, nu: usize) -> Result<(), ConfigError> {
        if nx != self.nx() {
            return Err(ConfigError::new(
                "Q_diag",
                format!(
                    "has {} weights but the model has nx = {nx} states",
                    self.nx()
                ),
            ));
        }
        if nu != self.nu() {
            return Err(ConfigError::new(
                "R_diag",
                format!(
                    "has {} weights but the model has nu = {nu} inputs",
                    self.nu()
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "Q_diag: [1, 1]\nR_diag: [1]\ninput_lower: [-1]\ninput_upper: [1]\n";

    fn err(extra: &str) -> ConfigError {
        MpcConfig::from_yaml_str(&format!("{BASE}{extra}"), None).unwrap_err()
    }

    #[test]
    fn minimal_config_uses_defaults() {
        let c = MpcConfig::from_yaml_str(BASE, None).unwrap();
        assert_eq!(c.spec.horizon, 20);
        assert_eq!(c.spec.slack.rho1, 100.0);
        assert_eq!(c.spec.slack.rho2, 10.0);
        assert_eq!(c.qp.max_iter, 4000);
        assert!(c.model.is_none());
        assert_eq!(c.solver, None, "the registry picks the default backend");
    }

    #[test]
    fn inconsistencies_name_the_field() {
        assert_eq!(err("A_data: [1, 0, 0]\nB_data: [0, 1]\n").field, "A_data");
        assert_eq!(
            err("A_data: [1, 0, 0, 1]\nB_data: [0, 1, 2]\n").field,
            "B_data"
        );
        assert_eq!(
            err("state_lower: [0, 2]\nstate_upper: [1, 1]\n").field,
            "state_lower[1]"
        );
        assert_eq!(err("S_diag: [-1]\n").field, "S_diag[0]");
        assert_eq!(
            err("velocity_indices: [5]\nstate_lower: [-1, -1]\nstate_upper: [1, 1]\n").field,
            "velocity_indices[0]"
        );
        assert_eq!(err("solver: qp oases\n").field, "solver");
        assert_eq!(err("dt: -0.1\n").field, "dt");
        assert_eq!(
            err("state_lower: [-1, -1]\nstate_upper: [1, 1]\ninitial_state: [3.14, 0]\n").field,
            "state_lower[0]"
        );
        assert_eq!(err("state_lower: [.nan, -1]\n").field, "state_lower[0]");
        assert_eq!(err("relinearize: sometimes\n").field, "relinearize");
    }

    #[test]
    fn relinearize_defaults_to_per_step_batched_and_parses_the_others() {
        let c = MpcConfig::from_yaml_str(BASE, None).unwrap();
        assert_eq!(c.relinearize, Relinearize::PerStepBatched);
        let c = MpcConfig::from_yaml_str(&format!("{BASE}relinearize: per_step\n"), None).unwrap();
        assert_eq!(c.relinearize, Relinearize::PerStep);
        let c =
            MpcConfig::from_yaml_str(&format!("{BASE}relinearize: every_cycle\n"), None).unwrap();
        assert_eq!(c.relinearize, Relinearize::EveryCycle);
        assert_eq!(c.relinearize.to_string(), "every_cycle");
    }

    #[test]
    fn soft_states_may_start_outside_their_bounds() {
        let c = MpcConfig::from_yaml_str(
            &format!("{BASE}state_lower: [-1, -1]\nstate_upper: [1, 1]\nvelocity_indices: [1]\ninitial_state: [0, 5]\n"),
            None,
        );
        assert!(c.is_ok());
    }
}
