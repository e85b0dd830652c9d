//! ROS 2–style parameters: typed values, the declared parameter table with defaults and
//! descriptions, and YAML loading (flat, or the ros2_control
//! `<controller_name>: ros__parameters: {…}` form).
//!
//! The table is the single source of truth for names, defaults, descriptions and which
//! parameters may change while the controller is active: the controller's `on_init`, the ROS 2
//! node's parameter services and the configuration reference in `docs/` all read it.

use mpc_traits::error::ConfigError;
use std::collections::BTreeMap;
use std::fmt;

/// A parameter value, with the types ROS 2 parameters have.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// `bool`.
    Bool(bool),
    /// `int64`.
    Integer(i64),
    /// `double`.
    Double(f64),
    /// `string`.
    String(String),
    /// `int64[]`.
    IntegerArray(Vec<i64>),
    /// `double[]`.
    DoubleArray(Vec<f64>),
    /// `string[]`.
    StringArray(Vec<String>),
}

/// The type of a declared parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamType {
    /// `bool`.
    Bool,
    /// `int64`.
    Integer,
    /// `double`.
    Double,
    /// `string`.
    String,
    /// `int64[]`.
    IntegerArray,
    /// `double[]`.
    DoubleArray,
    /// `string[]`.
    StringArray,
}

impl fmt::Display for ParamType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ParamType::Bool => "a bool",
            ParamType::Integer => "an integer",
            ParamType::Double => "a number",
            ParamType::String => "a string",
            ParamType::IntegerArray => "a list of integers",
            ParamType::DoubleArray => "a list of numbers",
            ParamType::StringArray => "a list of strings",
        })
    }
}

impl ParamValue {
    /// The value's type.
    pub fn param_type(&self) -> ParamType {
        match self {
            ParamValue::Bool(_) => ParamType::Bool,
            ParamValue::Integer(_) => ParamType::Integer,
            ParamValue::Double(_) => ParamType::Double,
            ParamValue::String(_) => ParamType::String,
            ParamValue::IntegerArray(_) => ParamType::IntegerArray,
            ParamValue::DoubleArray(_) => ParamType::DoubleArray,
            ParamValue::StringArray(_) => ParamType::StringArray,
        }
    }

    /// Converts to the declared type where that loses nothing (an integer where a number is
    /// expected, an integer list where a list of numbers is expected, an empty list of
    /// integers — what YAML's `[]` reads as — as any list type, an empty list of numbers as a
    /// list of integers); anything else is an error naming the parameter. `O(len)`.
    pub fn coerce(self, name: &str, ty: ParamType) -> Result<ParamValue, ConfigError> {
        use ParamValue as V;
        let got = self.param_type();
        let v = match (self, ty) {
            (v, t) if v.param_type() == t => v,
            (V::Integer(i), ParamType::Double) => V::Double(i as f64),
            (V::IntegerArray(v), ParamType::DoubleArray) => {
                V::DoubleArray(v.into_iter().map(|i| i as f64).collect())
            }
            (V::IntegerArray(v), ParamType::StringArray) if v.is_empty() => V::StringArray(vec![]),
            (V::DoubleArray(v), ParamType::IntegerArray) if v.is_empty() => V::IntegerArray(vec![]),
            (V::IntegerArray(v), t) if v.is_empty() && t == ParamType::DoubleArray => {
                V::DoubleArray(vec![])
            }
            _ => return Err(ConfigError::new(name, format!("expected {ty}, got {got}"))),
        };
        Ok(v)
    }
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Integer(i) => write!(f, "{i}"),
            ParamValue::Double(d) => write!(f, "{d}"),
            ParamValue::String(s) => write!(f, "\"{s}\""),
            ParamValue::IntegerArray(v) => write!(f, "{v:?}"),
            ParamValue::DoubleArray(v) => write!(f, "{v:?}"),
            ParamValue::StringArray(v) => write!(f, "{v:?}"),
        }
    }
}

/// When a parameter may change.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reload {
    /// Changeable while active; takes effect on the next cycle (`ros2 param set`).
    Live,
    /// Needs deactivate → cleanup → configure.
    Reconfigure,
}

/// One declared parameter.
#[derive(Debug, Clone, Copy)]
pub struct ParamDescriptor {
    /// Name as written in YAML and seen by `ros2 param`.
    pub name: &'static str,
    /// Type.
    pub ty: ParamType,
    /// Default as YAML text; `None` = required.
    pub default: Option<&'static str>,
    /// When it may change.
    pub reload: Reload,
    /// What it means, units included.
    pub description: &'static str,
}

macro_rules! p {
    ($name:literal, $ty:ident, $default:expr, $reload:ident, $desc:literal) => {
        ParamDescriptor {
            name: $name,
            ty: ParamType::$ty,
            default: $default,
            reload: Reload::$reload,
            description: $desc,
        }
    };
}

/// Every parameter the controller declares, in documentation order.
pub const PARAMETERS: &[ParamDescriptor] = &[
    p!("joints", StringArray, Some("[]"), Reconfigure, "Joint names, in the model's order. Each joint claims <joint>/effort and reads <joint>/position, <joint>/velocity; the state is [q1, qd1, q2, qd2, ...]."),
    p!("prediction_horizon", Integer, Some("20"), Reconfigure, "Horizon N (steps)."),
    p!("dt", Double, Some("0.01"), Reconfigure, "Prediction step (s); also the expected control period."),
    p!("A_data", DoubleArray, Some("[]"), Reconfigure, "Discrete A (nx*nx, row-major). Empty when the model is supplied in code (e.g. from a URDF)."),
    p!("B_data", DoubleArray, Some("[]"), Reconfigure, "Discrete B (nx*nu, row-major)."),
    p!("c_data", DoubleArray, Some("[]"), Reconfigure, "Affine term c (nx), x+ = A x + B u + c. Empty = 0."),
    p!("Q_diag", DoubleArray, None, Live, "State weight diagonal; its length defines nx."),
    p!("R_diag", DoubleArray, None, Live, "Input weight diagonal; its length defines nu."),
    p!("S_diag", DoubleArray, Some("[]"), Live, "Input-rate weight diagonal (nu). Empty = zeros."),
    p!("state_lower", DoubleArray, Some("[]"), Reconfigure, "State lower bounds (nx; -.inf = none). Empty = none."),
    p!("state_upper", DoubleArray, Some("[]"), Reconfigure, "State upper bounds (nx; .inf = none). Empty = none."),
    p!("input_lower", DoubleArray, None, Reconfigure, "Input lower bounds (nu), e.g. N*m."),
    p!("input_upper", DoubleArray, None, Reconfigure, "Input upper bounds (nu)."),
    p!("input_rate_lower", DoubleArray, Some("[]"), Reconfigure, "Input rate lower bounds per SECOND (nu): the QP allows rate*dt between prediction steps and rate*period from the last applied command to the first one (period = the control period). Empty = none."),
    p!("input_rate_upper", DoubleArray, Some("[]"), Reconfigure, "Input rate upper bounds per second (nu). Empty = none."),
    p!("velocity_indices", IntegerArray, Some("[]"), Reconfigure, "State indices whose bounds are soft (one slack per index per step)."),
    p!("slack_rho_1", Double, Some("100.0"), Reconfigure, "Linear slack penalty rho_1."),
    p!("slack_rho_2", Double, Some("10.0"), Reconfigure, "Quadratic slack penalty rho_2."),
    p!("C_data", DoubleArray, Some("[]"), Reconfigure, "Output matrix C (ny*nx, row-major): an output cost (C x_{k+1} + D u_k - y_ref)' W (...) on every stage; its length defines ny. With outputs the reference is in output space (ny values, or N*ny for a preview; see output_reference). Empty = no outputs."),
    p!("D_data", DoubleArray, Some("[]"), Reconfigure, "Output feedthrough D (ny*nu, row-major). Empty = 0."),
    p!("W_data", DoubleArray, Some("[]"), Reconfigure, "Output weight W (ny*ny, row-major, symmetric positive semidefinite). Give W_data or W_diag."),
    p!("W_diag", DoubleArray, Some("[]"), Reconfigure, "Output weight diagonal (ny), instead of W_data."),
    p!("output_reference", String, Some("\"outputs\""), Reconfigure, "What the reference is when C_data is given: outputs (ny values per step; Q_diag, Q_data and the terminal weight then weigh x around 0) | states (nx values per step, y_ref = C r)."),
    p!("output_offset", DoubleArray, Some("[]"), Reconfigure, "Affine output offset e (ny values, output_reference: outputs): the outputs are C x_{k+1} + D u_k + e, the same every stage; a stage-terms provider in code rewrites it per stage (a nonlinear output linearised at a planned state: e = h(x_bar) - C x_bar). Empty = none."),
    p!("terminal_C_data", DoubleArray, Some("[]"), Reconfigure, "Terminal output matrix C_N (nyN*nx, row-major): (C_N x_N - y_ref)' W_N (...) beside terminal_cost. Empty = none."),
    p!("terminal_W_data", DoubleArray, Some("[]"), Reconfigure, "Terminal output weight W_N (nyN*nyN, row-major, symmetric PSD). Give it or terminal_W_diag."),
    p!("terminal_W_diag", DoubleArray, Some("[]"), Reconfigure, "Terminal output weight diagonal (nyN)."),
    p!("Q_data", DoubleArray, Some("[]"), Reconfigure, "Full state weight (nx*nx, row-major), added to Q_diag: (x-r)' Q (x-r). Empty = none."),
    p!("R_data", DoubleArray, Some("[]"), Reconfigure, "Full input weight (nu*nu, row-major), added to R_diag. Empty = none."),
    p!("N_data", DoubleArray, Some("[]"), Reconfigure, "State-input cross weight N (nx*nu, row-major): 2 (x_{k+1}-r)' N u_k; [[Q_data, N_data], [N_data', R_data]] must be positive semidefinite. Empty = 0."),
    p!("S_data", DoubleArray, Some("[]"), Reconfigure, "Full input-rate weight (nu*nu, row-major, symmetric PSD), added to S_diag. Empty = none."),
    p!("G_data", DoubleArray, Some("[]"), Reconfigure, "General constraint rows on the state, G (nc*nx, row-major): constraint_lower <= G x_{k+1} + H u_k <= constraint_upper on every stage; its length defines nc. Empty = none."),
    p!("H_data", DoubleArray, Some("[]"), Reconfigure, "General constraint rows on the input, H (nc*nu, row-major). Empty = 0."),
    p!("constraint_lower", DoubleArray, Some("[]"), Reconfigure, "Lower bounds of the general rows (nc; -.inf = none). Empty = none."),
    p!("constraint_upper", DoubleArray, Some("[]"), Reconfigure, "Upper bounds of the general rows (nc; .inf = none). Empty = none."),
    p!("constraint_soft_indices", IntegerArray, Some("[]"), Reconfigure, "General rows that are soft (one slack per row per step, shared by both sides); the others are hard (infeasible if they cannot be met)."),
    p!("constraint_soft_l1", DoubleArray, Some("[]"), Reconfigure, "Linear slack penalty of each soft general row (one per soft index). Empty = slack_rho_1."),
    p!("constraint_soft_l2", DoubleArray, Some("[]"), Reconfigure, "Quadratic slack penalty of each soft general row (> 0). Empty = slack_rho_2."),
    p!("terminal_G_data", DoubleArray, Some("[]"), Reconfigure, "Terminal set rows G_N (nt*nx, row-major): terminal_lower <= G_N x_N <= terminal_upper. Empty = none."),
    p!("terminal_lower", DoubleArray, Some("[]"), Reconfigure, "Lower bounds of the terminal set (nt). Empty = none."),
    p!("terminal_upper", DoubleArray, Some("[]"), Reconfigure, "Upper bounds of the terminal set (nt). Empty = none."),
    p!("terminal_soft_indices", IntegerArray, Some("[]"), Reconfigure, "Terminal rows that are soft (one slack each)."),
    p!("terminal_soft_l1", DoubleArray, Some("[]"), Reconfigure, "Linear slack penalty of each soft terminal row. Empty = slack_rho_1."),
    p!("terminal_soft_l2", DoubleArray, Some("[]"), Reconfigure, "Quadratic slack penalty of each soft terminal row (> 0). Empty = slack_rho_2."),
    p!("max_iterations", Integer, Some("4000"), Reconfigure, "Solver iteration cap."),
    p!("abs_tol", Double, Some("1e-5"), Reconfigure, "Solver absolute tolerance."),
    p!("rel_tol", Double, Some("1e-5"), Reconfigure, "Solver relative tolerance."),
    p!("time_limit", Double, Some("0.0"), Reconfigure, "Solver time budget per solve (s); 0 = none."),
    p!("polish", Bool, Some("false"), Reconfigure, "OSQP solution polishing (allocates in every solve: off for real time)."),
    p!("adaptive_rho", Bool, Some("true"), Reconfigure, "OSQP adaptive rho."),
    p!("solver", String, Some("\"\""), Reconfigure, "Solver, by its registered name: riccati (structured, cost linear in the horizon; `formulation` does not apply) or a QP backend paired with `formulation`: activeset | clarabel | osqp; each behind its cargo feature of mpc-controller, or one registered in code (mpc_controller::backends::BackendRegistry). Empty = the first available of riccati, activeset, clarabel, osqp (riccati: the fastest on box-constrained problems). An unknown name is refused at configure, listing the registered names."),
    p!("formulation", String, Some("\"condensed\""), Reconfigure, "QP formulation: condensed | sparse."),
    p!("prediction_model", String, Some("\"fixed\""), Reconfigure, "Prediction model: fixed (as configured, linearised once) | at_state (re-linearised about the measured state every cycle, one model for all stages) | along_plan (stage k linearised about the previous plan shifted to this cycle, prepared right after the command is written). at_state and along_plan need a linearizer (MpcController::set_linearizer; the C ABI's URDF model has one) and a formulation built for it; DARE terminal weights stay those of the configured model."),
    p!("relinearize", String, Some("\"per_step_batched\""), Reconfigure, "Which stages along_plan re-linearises after each cycle. When the plan ages less than half a step per cycle (round(T/dt) = 0, as at 1 kHz with dt = 10 ms): per_step_batched (stage 0 every cycle; the later stages in windows of ceil((N-1)/floor(dt/T)), handed to the solver together once all are refreshed, at most every dt) | per_step (the windows rotate and each is handed over at once) | every_cycle (every stage every cycle). Otherwise every stage. Ignored by fixed and at_state."),
    p!("terminal_cost", String, Some("\"none\""), Reconfigure, "Terminal weight P_N: none | scaled_q | dare."),
    p!("terminal_cost_scale", Double, Some("1.0"), Reconfigure, "Factor of Q when terminal_cost = scaled_q."),
    p!("reference_preview", Bool, Some("true"), Reconfigure, "Use a full N*nx reference trajectory when given; false = first setpoint for every step."),
    p!("input_reference", String, Some("\"none\""), Reconfigure, "What R_diag weighs the inputs around, (u - u_ref)' R (u - u_ref): none (u_ref = 0, R weighs the input itself) | model (u_ref = the input the prediction model needs to follow the state reference, by least squares on each stage's B: the effort that holds the arm against gravity plus the one that accelerates it along a trajectory; needs a state reference)."),
    p!("trajectory_max_points", Integer, Some("256"), Reconfigure, "Points a joint trajectory may have (MpcController::trajectory_handle; the DDS node's ~/joint_trajectory): the trajectory buffers are allocated for this many at configure, a longer trajectory is refused. 0 = trajectories refused."),
    p!("allow_partial_joints_goal", Bool, Some("false"), Reconfigure, "A trajectory may name a subset of the joints; the others hold their current reference (as joint_trajectory_controller's parameter of that name)."),
    p!("interpolation_method", String, Some("\"splines\""), Reconfigure, "How a trajectory is sampled between its points: splines (per segment linear with positions only, cubic with velocities, quintic with accelerations) | none (the next point's values, a step per point), as joint_trajectory_controller's parameter of that name."),
    p!("interpolate_from_desired_state", Bool, Some("false"), Reconfigure, "A new trajectory's segment before its first point starts from the reference in force (the desired state) instead of the measured state (as joint_trajectory_controller's parameter of that name)."),
    p!("approx_primal_tol", Double, Some("1e-3"), Reconfigure, "A max-iterations/inaccurate solve is used (flagged approximate) when its primal residual is below this."),
    p!("approx_dual_tol", Double, Some("1e-2"), Reconfigure, "... and its dual residual below this."),
    p!("max_consecutive_failures", Integer, Some("0"), Reconfigure, "After this many consecutive cycles without a usable solve, update() returns ERROR (the fallback command is still written), so that ros2_control's controller manager deactivates the controller and activates its fallback_controllers. 0 = never: follow the last plan, then hold."),
    p!("max_solver_memory_mb", Integer, Some("1024"), Reconfigure, "Configure refuses a configuration whose estimated memory (formulation and backend, from the horizon and sizes) exceeds this many MB (10^6 bytes), with an error naming the estimate, instead of running out of memory."),
    p!("initial_state", DoubleArray, Some("[]"), Reconfigure, "Expected initial state (nx), checked against the state bounds at configure. Empty = not checked."),
    p!("estimator", String, Some("\"none\""), Reconfigure, "State estimator: none (the measured state goes to the MPC) | kalman (a steady-state Kalman filter on the prediction model augmented with the constant disturbances of `disturbance`; the MPC gets the estimated state, a filtered velocity among it, and the estimated disturbance, so that constant disturbances and model errors leave no steady offset). The gain is computed at configure and on every change of a noise parameter."),
    p!("disturbance", String, Some("\"input\""), Reconfigure, "Disturbance model of the estimator: input (a constant effort on each input, x+ = A x + B (u + d) + c; the MPC plans the total effort u + d, the limits bound u) | output (a constant offset of each measured joint position, y = x + d; the MPC tracks the reference minus the offset; needs nx = 2 nu) | none (state only)."),
    p!("estimator_process_noise", DoubleArray, Some("[]"), Live, "Kalman filter: per-step variance of the model error, one per state (nx), each in [1e-14, 1e6]. Empty = 1e-8 each."),
    p!("estimator_disturbance_noise", DoubleArray, Some("[]"), Live, "Kalman filter: per-step variance of the disturbance's random walk (nu for input, joints for output), each in [1e-14, 1e6]; larger = a faster, noisier disturbance estimate. Empty = 1e-4 each."),
    p!("estimator_measurement_noise", DoubleArray, Some("[]"), Live, "Kalman filter: variance of each measured state (nx; positions: encoder quantisation, velocities: differencing noise), each in [1e-14, 1e6]. Empty = 1e-6 each."),
];

/// Looks up a declared parameter (`None` for a name not declared). `O(P)` in the
/// [`PARAMETERS`], no allocation.
pub fn descriptor(name: &str) -> Option<&'static ParamDescriptor> {
    PARAMETERS.iter().find(|d| d.name == name)
}

/// A set of parameter values: declared defaults overridden by YAML or `set`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Parameters {
    values: BTreeMap<String, ParamValue>,
}

fn yaml_to_value(name: &str, y: &serde_norway::Value) -> Result<ParamValue, ConfigError> {
    use serde_norway::Value as Y;
    let scalar = |y: &Y| -> Option<ParamValue> {
        match y {
            Y::Bool(b) => Some(ParamValue::Bool(*b)),
            Y::Number(n) => n
                .as_i64()
                .map(ParamValue::Integer)
                .or_else(|| n.as_f64().map(ParamValue::Double)),
            Y::String(s) => Some(ParamValue::String(s.clone())),
            _ => None,
        }
    };
    match y {
        Y::Sequence(items) => {
            let vals: Vec<ParamValue> = items
                .iter()
                .enumerate()
                .map(|(i, it)| {
                    scalar(it).ok_or_else(|| {
                        ConfigError::new(format!("{name}[{i}]"), "expected a scalar list element")
                    })
                })
                .collect::<Result<_, _>>()?;
            if vals.iter().all(|v| matches!(v, ParamValue::Integer(_))) {
                Ok(ParamValue::IntegerArray(
                    vals.iter()
                        .map(|v| {
                            if let ParamValue::Integer(i) = v {
                                *i
                            } else {
                                0
                            }
                        })
                        .collect(),
                ))
            } else if vals
                .iter()
                .all(|v| matches!(v, ParamValue::Integer(_) | ParamValue::Double(_)))
            {
                Ok(ParamValue::DoubleArray(
                    vals.iter()
                        .map(|v| match v {
                            ParamValue::Integer(i) => *i as f64,
                            ParamValue::Double(d) => *d,
                            _ => 0.0,
                        })
                        .collect(),
                ))
            } else if vals.iter().all(|v| matches!(v, ParamValue::String(_))) {
                Ok(ParamValue::StringArray(
                    vals.into_iter()
                        .map(|v| {
                            if let ParamValue::String(s) = v {
                                s
                            } else {
                                String::new()
                            }
                        })
                        .collect(),
                ))
            } else {
                Err(ConfigError::new(
                    name,
                    "list elements must all be numbers or all be strings",
                ))
            }
        }
        other => scalar(other)
            .ok_or_else(|| ConfigError::new(name, "expected a scalar or a list of scalars")),
    }
}

impl Parameters {
    /// All declared parameters that have a default, at their default (the controller's
    /// `on_init`). Allocates, `O(P log P)`.
    pub fn with_defaults() -> Self {
        let mut values = BTreeMap::new();
        for d in PARAMETERS {
            if let Some(text) = d.default {
                let y: serde_norway::Value =
                    serde_norway::from_str(text).expect("defaults in PARAMETERS are valid YAML");
                let v = yaml_to_value(d.name, &y)
                    .and_then(|v| v.coerce(d.name, d.ty))
                    .expect("defaults in PARAMETERS have the declared type");
                values.insert(d.name.to_string(), v);
            }
        }
        Self { values }
    }

    /// Defaults overridden by a YAML document: either a flat map of parameters, or the
    /// ros2_control form `<controller_name>: { ros__parameters: { … } }` (a single controller
    /// entry, or the one named `controller_name`). Unknown keys are errors (a typo must not be
    /// silently ignored), as are values that do not convert to the declared type
    /// ([`ParamValue::coerce`]), text that is not a YAML mapping (field `<yaml>`), several
    /// `ros__parameters` sections without a `controller_name` and a `controller_name` without
    /// its section. Allocates.
    pub fn from_yaml_str(text: &str, controller_name: Option<&str>) -> Result<Self, ConfigError> {
        use serde_norway::Value as Y;
        let doc: Y = serde_norway::from_str(text)
            .map_err(|e| ConfigError::new("<yaml>", format!("not valid YAML: {e}")))?;
        let Y::Mapping(top) = doc else {
            return Err(ConfigError::new(
                "<yaml>",
                "expected a mapping of parameters at the top level",
            ));
        };
        // Find the ros2_control form: entries whose value has `ros__parameters`.
        let nested: Vec<(String, &Y)> = top
            .iter()
            .filter_map(|(k, v)| {
                let Y::Mapping(m) = v else { return None };
                m.get("ros__parameters")
                    .map(|p| (k.as_str().unwrap_or("").to_string(), p))
            })
            .collect();
        let params: &serde_norway::Mapping = if nested.is_empty() {
            &top
        } else {
            let chosen = match controller_name {
                Some(name) => nested.iter().find(|(k, _)| k == name).ok_or_else(|| {
                    ConfigError::new(
                        name,
                        format!(
                            "no `{name}: ros__parameters:` section; found {:?}",
                            nested.iter().map(|(k, _)| k).collect::<Vec<_>>()
                        ),
                    )
                })?,
                None if nested.len() == 1 => &nested[0],
                None => {
                    return Err(ConfigError::new(
                        "<yaml>",
                        format!(
                            "several controllers with ros__parameters ({:?}): name the one to use",
                            nested.iter().map(|(k, _)| k).collect::<Vec<_>>()
                        ),
                    ))
                }
            };
            match chosen.1 {
                Y::Mapping(m) => m,
                _ => {
                    return Err(ConfigError::new(
                        format!("{}.ros__parameters", chosen.0),
                        "expected a mapping of parameters",
                    ))
                }
            }
        };
        let mut out = Self::with_defaults();
        for (k, v) in params {
            let Some(name) = k.as_str() else {
                return Err(ConfigError::new(
                    format!("{k:?}"),
                    "parameter names must be strings",
                ));
            };
            let value = yaml_to_value(name, v)?;
            out.set(name, value)?;
        }
        Ok(out)
    }

    /// Reads a YAML file (see [`from_yaml_str`](Self::from_yaml_str)); an unreadable file is
    /// refused with the field `<file>`, and every error's message names the path.
    pub fn from_yaml_file(
        path: &std::path::Path,
        controller_name: Option<&str>,
    ) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            ConfigError::new("<file>", format!("cannot read {}: {e}", path.display()))
        })?;
        Self::from_yaml_str(&text, controller_name).map_err(|e| ConfigError {
            field: e.field,
            message: format!("{} (in {})", e.message, path.display()),
        })
    }

    /// Sets a declared parameter, converting losslessly to its declared type; refuses an
    /// undeclared name or a value that does not convert ([`ParamValue::coerce`]), naming the
    /// parameter. `O(P)`.
    pub fn set(&mut self, name: &str, value: ParamValue) -> Result<(), ConfigError> {
        let d = descriptor(name).ok_or_else(|| {
            ConfigError::new(name, "unknown parameter (see the configuration reference)")
        })?;
        let v = value.coerce(name, d.ty)?;
        self.values.insert(name.to_string(), v);
        Ok(())
    }

    /// The value of a parameter, if set. `O(log P)`, no allocation.
    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.values.get(name)
    }

    /// Iterates over `(name, value)` in name order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &ParamValue)> {
        self.values.iter().map(|(k, v)| (k.as_str(), v))
    }

    fn require(&self, name: &str) -> Result<&ParamValue, ConfigError> {
        self.values
            .get(name)
            .ok_or_else(|| ConfigError::new(name, "is required and was not given"))
    }

    /// A `double` parameter; an error names it when it is unset or of another type.
    pub fn double(&self, name: &str) -> Result<f64, ConfigError> {
        match self.require(name)? {
            ParamValue::Double(d) => Ok(*d),
            v => Err(ConfigError::new(
                name,
                format!("expected a number, got {v}"),
            )),
        }
    }
    /// An `int64` parameter; an error names it when it is unset or of another type.
    pub fn integer(&self, name: &str) -> Result<i64, ConfigError> {
        match self.require(name)? {
            ParamValue::Integer(i) => Ok(*i),
            v => Err(ConfigError::new(
                name,
                format!("expected an integer, got {v}"),
            )),
        }
    }
    /// A `bool` parameter; an error names it when it is unset or of another type.
    pub fn boolean(&self, name: &str) -> Result<bool, ConfigError> {
        match self.require(name)? {
            ParamValue::Bool(b) => Ok(*b),
            v => Err(ConfigError::new(name, format!("expected a bool, got {v}"))),
        }
    }
    /// A `string` parameter; an error names it when it is unset or of another type.
    pub fn string(&self, name: &str) -> Result<&str, ConfigError> {
        match self.require(name)? {
            ParamValue::String(s) => Ok(s),
            v => Err(ConfigError::new(
                name,
                format!("expected a string, got {v}"),
            )),
        }
    }
    /// A `double[]` parameter; an error names it when it is unset or of another type.
    pub fn doubles(&self, name: &str) -> Result<&[f64], ConfigError> {
        match self.require(name)? {
            ParamValue::DoubleArray(v) => Ok(v),
            v => Err(ConfigError::new(
                name,
                format!("expected a list of numbers, got {v}"),
            )),
        }
    }
    /// An `int64[]` parameter; an error names it when it is unset or of another type.
    pub fn integers(&self, name: &str) -> Result<&[i64], ConfigError> {
        match self.require(name)? {
            ParamValue::IntegerArray(v) => Ok(v),
            v => Err(ConfigError::new(
                name,
                format!("expected a list of integers, got {v}"),
            )),
        }
    }
    /// A `string[]` parameter; an error names it when it is unset or of another type.
    pub fn strings(&self, name: &str) -> Result<&[String], ConfigError> {
        match self.require(name)? {
            ParamValue::StringArray(v) => Ok(v),
            v => Err(ConfigError::new(
                name,
                format!("expected a list of strings, got {v}"),
            )),
        }
    }
}

/// The list `v` given for the parameter `name` as `len` entries: an empty list means `default`
/// for every entry, a list of `len` is taken as it is, any other length is refused naming
/// `name`, the length expected and `default` (`entries` says what they are: "values",
/// "variances"). The one place this rule is written for the list parameters with a default
/// (weights, bounds, noise covariances); what an entry may be is the caller's check. Costs one
/// allocation of `len`.
pub(crate) fn expand_or_default(
    name: &str,
    v: &[f64],
    len: usize,
    default: f64,
    entries: &str,
) -> Result<Vec<f64>, ConfigError> {
    if v.is_empty() {
        Ok(vec![default; len])
    } else if v.len() == len {
        Ok(v.to_vec())
    } else {
        Err(ConfigError::new(
            name,
            format!(
                "expected {len} {entries} (or none, for the default {default:?}), got {}",
                v.len()
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_list_with_a_default_is_empty_or_of_its_length() {
        assert_eq!(
            expand_or_default("S_diag", &[], 2, 0.0, "values"),
            Ok(vec![0.0; 2])
        );
        assert_eq!(
            expand_or_default("S_diag", &[1.0, 2.0], 2, 0.0, "values"),
            Ok(vec![1.0, 2.0])
        );
        let e = expand_or_default("noise", &[1.0], 2, 1e-6, "variances").unwrap_err();
        assert_eq!(e.field, "noise");
        assert_eq!(
            e.message,
            "expected 2 variances (or none, for the default 1e-6), got 1"
        );
    }

    #[test]
    fn defaults_parse() {
        let p = Parameters::with_defaults();
        assert_eq!(p.double("slack_rho_1").unwrap(), 100.0);
        assert_eq!(p.integer("max_iterations").unwrap(), 4000);
        assert!(p.get("Q_diag").is_none());
    }

    #[test]
    fn nested_and_flat_forms_agree() {
        let flat = "Q_diag: [1, 2]\nR_diag: [0.5]\n";
        let nested = "mpc_controller:\n  ros__parameters:\n    Q_diag: [1, 2]\n    R_diag: [0.5]\n";
        let a = Parameters::from_yaml_str(flat, None).unwrap();
        let b = Parameters::from_yaml_str(nested, None).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.doubles("Q_diag").unwrap(), &[1.0, 2.0]);
    }

    #[test]
    fn unknown_and_mistyped_parameters_are_named() {
        let e = Parameters::from_yaml_str("Q_diagg: [1]\n", None).unwrap_err();
        assert_eq!(e.field, "Q_diagg");
        let e = Parameters::from_yaml_str("dt: [1, 2]\n", None).unwrap_err();
        assert_eq!(e.field, "dt");
        assert!(e.message.contains("expected a number"));
    }
}
