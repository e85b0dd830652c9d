//! The state estimator's configuration: `estimator`, `disturbance` and the noise covariances.
//!
//! With `estimator: kalman` the controller does not hand the measured state to the MPC: a
//! steady-state Kalman filter on the prediction model, augmented with constant disturbances,
//! estimates the state (a filtered velocity among it) and the disturbance, and the MPC is
//! given the estimate (docs/formulation.md, "Offset-free MPC"). The covariances are diagonal,
//! per step of the control period:
//!
//! | parameter | length | meaning |
//! |---|---|---|
//! | `estimator_process_noise` | nx | `W`: variance of the model error per step, per state |
//! | `estimator_disturbance_noise` | n_d | `W_d`: variance of the disturbance's random walk per step |
//! | `estimator_measurement_noise` | nx | `V`: variance of each measured state (position: quantisation, velocity: differencing noise) |
//!
//! `n_d` is nu for `disturbance: input` (a constant effort on each input, e.g. a payload's
//! gravity torque, friction), the number of joints for `disturbance: output` (a constant
//! offset of each measured position, states 0, 2, 4, … of the interleaved `[q, q̇]` layout),
//! 0 for `none` (a plain Kalman filter: filtered state, no offset removal). An empty list
//! means the default for every entry. Each variance must be `> 0` (the covariances must be
//! positive definite) and between [`MIN_VARIANCE`] and [`MAX_VARIANCE`].

use crate::params::{expand_or_default, Parameters};
use mpc_traits::error::ConfigError;

/// The largest variance accepted for a noise parameter (the filter's Riccati equation is
/// solved in double precision: a ratio beyond ~1e12 between two variances leaves no digits).
pub const MAX_VARIANCE: f64 = 1e6;
/// The smallest variance accepted, with [`MAX_VARIANCE`] bounding the conditioning.
pub const MIN_VARIANCE: f64 = 1e-14;

/// Default per-step variance of the model error, per state.
pub const DEFAULT_PROCESS_NOISE: f64 = 1e-8;
/// Default per-step variance of the disturbance's random walk.
pub const DEFAULT_DISTURBANCE_NOISE: f64 = 1e-4;
/// Default variance of a measured state.
pub const DEFAULT_MEASUREMENT_NOISE: f64 = 1e-6;

/// Whether the controller estimates its state (`estimator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EstimatorKind {
    /// The measured state goes to the MPC as it is.
    #[default]
    None,
    /// The steady-state Kalman filter on the disturbance-augmented model.
    Kalman,
}

impl EstimatorKind {
    /// Parses `none | kalman`; anything else is an error naming `estimator`.
    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        match s {
            "none" => Ok(Self::None),
            "kalman" => Ok(Self::Kalman),
            other => Err(ConfigError::new(
                "estimator",
                format!("unknown estimator `{other}`; expected none | kalman"),
            )),
        }
    }

    /// The parameter value's spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Kalman => "kalman",
        }
    }
}

impl std::fmt::Display for EstimatorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Which constant disturbance the estimator's model carries (`disturbance`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DisturbanceModel {
    /// No disturbance state: the filter estimates the state only.
    None,
    /// One constant effort per input, acting like the input: `x⁺ = A x + B (u + d) + c`.
    #[default]
    Input,
    /// One constant offset per measured joint position: `y = x + C_d d`.
    Output,
}

impl DisturbanceModel {
    /// Parses `none | input | output`; anything else is an error naming `disturbance`.
    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        match s {
            "none" => Ok(Self::None),
            "input" => Ok(Self::Input),
            "output" => Ok(Self::Output),
            other => Err(ConfigError::new(
                "disturbance",
                format!("unknown disturbance model `{other}`; expected none | input | output"),
            )),
        }
    }

    /// The parameter value's spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Input => "input",
            Self::Output => "output",
        }
    }

    /// Number of disturbance states for a model of `nx` states and `nu` inputs: 0, `nu`, or
    /// `nx / 2` (one per joint of the interleaved state) for `output`.
    pub fn count(self, nx: usize, nu: usize) -> usize {
        match self {
            Self::None => 0,
            Self::Input => nu,
            Self::Output => nx / 2,
        }
    }
}

/// The noise covariances (diagonals) of the Kalman filter. The parameters are live: a new
/// value recomputes the gain off the real-time thread.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseCovariances {
    /// `W`, nx: per-step variance of the model error.
    pub process: Vec<f64>,
    /// `W_d`, n_d: per-step variance of the disturbance's random walk.
    pub disturbance: Vec<f64>,
    /// `V`, nx: variance of each measured state.
    pub measurement: Vec<f64>,
}

impl NoiseCovariances {
    /// The parameter names, in the order of the fields.
    pub const PARAMETERS: [&'static str; 3] = [
        "estimator_process_noise",
        "estimator_disturbance_noise",
        "estimator_measurement_noise",
    ];

    /// Reads and checks the three diagonals (`n_d` disturbance states): a list neither empty
    /// nor of its length (`nx`, `n_d`, `nx`) or a variance out of range is refused, naming the
    /// parameter (and the entry). Allocates.
    pub fn from_parameters(p: &Parameters, nx: usize, n_d: usize) -> Result<Self, ConfigError> {
        let [pn, dn, mn] = Self::PARAMETERS;
        Ok(Self {
            process: variances(pn, p.doubles(pn)?, nx, DEFAULT_PROCESS_NOISE)?,
            disturbance: variances(dn, p.doubles(dn)?, n_d, DEFAULT_DISTURBANCE_NOISE)?,
            measurement: variances(mn, p.doubles(mn)?, nx, DEFAULT_MEASUREMENT_NOISE)?,
        })
    }

    /// A copy with parameter `name` (one of [`PARAMETERS`](Self::PARAMETERS)) set to `v`,
    /// checked as at configure (for a live retune); another `name` is refused naming it.
    /// Allocates (a copy).
    pub fn with(&self, name: &str, v: &[f64]) -> Result<Self, ConfigError> {
        let mut out = self.clone();
        let (slot, default) = match name {
            "estimator_process_noise" => (&mut out.process, DEFAULT_PROCESS_NOISE),
            "estimator_disturbance_noise" => (&mut out.disturbance, DEFAULT_DISTURBANCE_NOISE),
            "estimator_measurement_noise" => (&mut out.measurement, DEFAULT_MEASUREMENT_NOISE),
            _ => return Err(ConfigError::new(name, "is not a noise covariance")),
        };
        *slot = variances(name, v, slot.len(), default)?;
        Ok(out)
    }
}

/// `len` variances from `v` (empty = `default` for all), each finite, positive and in range.
fn variances(name: &str, v: &[f64], len: usize, default: f64) -> Result<Vec<f64>, ConfigError> {
    let v = expand_or_default(name, v, len, default, "variances")?;
    for (i, &x) in v.iter().enumerate() {
        let field = format!("{name}[{i}]");
        if x.is_nan() || x <= 0.0 {
            return Err(ConfigError::new(
                field,
                format!(
                    "the covariance must be positive definite: every variance must be > 0, got {x}"
                ),
            ));
        }
        if !(MIN_VARIANCE..=MAX_VARIANCE).contains(&x) {
            return Err(ConfigError::new(
                field,
                format!("out of range: a variance must be between {MIN_VARIANCE:e} and {MAX_VARIANCE:e}, got {x:e}"),
            ));
        }
    }
    Ok(v)
}

/// The estimator section of the configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorConfig {
    /// The disturbance model.
    pub disturbance: DisturbanceModel,
    /// The noise covariances.
    pub noise: NoiseCovariances,
}

impl EstimatorConfig {
    /// `None` for `estimator: none`; else the checked section for `nx` states, `nu` inputs.
    /// Refuses an unknown `estimator` or `disturbance`, `disturbance: output` unless
    /// `nx = 2·nu`, and what [`NoiseCovariances::from_parameters`] refuses.
    pub fn from_parameters(
        p: &Parameters,
        nx: usize,
        nu: usize,
    ) -> Result<Option<Self>, ConfigError> {
        if EstimatorKind::parse(p.string("estimator")?)? == EstimatorKind::None {
            return Ok(None);
        }
        let disturbance = DisturbanceModel::parse(p.string("disturbance")?)?;
        if disturbance == DisturbanceModel::Output && nx != 2 * nu {
            return Err(ConfigError::new(
                "disturbance",
                format!("`output` puts an offset on each joint position (states 0, 2, 4, … of [q1, qd1, q2, qd2, …]) and needs nx = 2·nu; the model has nx = {nx}, nu = {nu}"),
            ));
        }
        let noise = NoiseCovariances::from_parameters(p, nx, disturbance.count(nx, nu))?;
        Ok(Some(Self { disturbance, noise }))
    }

    /// Number of disturbance states.
    pub fn disturbances(&self) -> usize {
        self.noise.disturbance.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(extra: &str) -> Parameters {
        Parameters::from_yaml_str(
            &format!("Q_diag: [1, 1]\nR_diag: [1]\ninput_lower: [-1]\ninput_upper: [1]\n{extra}"),
            None,
        )
        .unwrap()
    }

    fn err(extra: &str) -> ConfigError {
        EstimatorConfig::from_parameters(&params(extra), 2, 1).unwrap_err()
    }

    #[test]
    fn off_by_default_and_defaults_fill_empty_lists() {
        assert_eq!(
            EstimatorConfig::from_parameters(&params(""), 2, 1),
            Ok(None)
        );
        let e = EstimatorConfig::from_parameters(&params("estimator: kalman\n"), 2, 1)
            .unwrap()
            .unwrap();
        assert_eq!(e.disturbance, DisturbanceModel::Input);
        assert_eq!(e.noise.process, [DEFAULT_PROCESS_NOISE; 2]);
        assert_eq!(e.noise.disturbance, [DEFAULT_DISTURBANCE_NOISE]);
        assert_eq!(e.noise.measurement, [DEFAULT_MEASUREMENT_NOISE; 2]);
    }

    #[test]
    fn bad_values_name_the_field() {
        assert_eq!(err("estimator: luenberger\n").field, "estimator");
        assert_eq!(
            err("estimator: kalman\ndisturbance: state\n").field,
            "disturbance"
        );
        let e = err("estimator: kalman\nestimator_measurement_noise: [1e-6, 0.0]\n");
        assert_eq!(e.field, "estimator_measurement_noise[1]");
        assert!(e.message.contains("positive definite"), "{e}");
        let e = err("estimator: kalman\nestimator_process_noise: [1e-6, -1.0]\n");
        assert!(e.message.contains("positive definite"), "{e}");
        let e = err("estimator: kalman\nestimator_disturbance_noise: [1e9]\n");
        assert_eq!(e.field, "estimator_disturbance_noise[0]");
        assert!(e.message.contains("out of range"), "{e}");
        let e = err("estimator: kalman\nestimator_process_noise: [1e-6]\n");
        assert_eq!(e.field, "estimator_process_noise");
        let e = err("estimator: kalman\nestimator_process_noise: [.nan, 1.0]\n");
        assert_eq!(e.field, "estimator_process_noise[0]");
    }

    #[test]
    fn output_disturbance_needs_the_joint_layout() {
        let p = params("estimator: kalman\ndisturbance: output\n");
        let e = EstimatorConfig::from_parameters(&p, 3, 1).unwrap_err();
        assert_eq!(e.field, "disturbance");
        let ok = EstimatorConfig::from_parameters(&p, 2, 1).unwrap().unwrap();
        assert_eq!(ok.disturbances(), 1);
    }

    #[test]
    fn a_retune_is_checked_like_configure() {
        let e = EstimatorConfig::from_parameters(&params("estimator: kalman\n"), 2, 1)
            .unwrap()
            .unwrap();
        let n = e.noise.with("estimator_disturbance_noise", &[0.5]).unwrap();
        assert_eq!(n.disturbance, [0.5]);
        assert!(e.noise.with("estimator_disturbance_noise", &[0.0]).is_err());
        assert!(e.noise.with("Q_diag", &[1.0]).is_err());
    }
}
