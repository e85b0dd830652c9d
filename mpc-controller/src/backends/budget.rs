//! The memory budget of configure: a registry estimates what the configured formulation and
//! the backend it resolved ([`mpc_condense::footprint`]), or the structured solver
//! (`solver_riccati::footprint`), will allocate and refuses, with a [`ConfigError`] naming
//! the parameters and the estimate, a configuration over `max_solver_memory_mb` — before
//! allocating anything, so that a `prediction_horizon` of 10 000 is an error at configure
//! instead of an aborted process or an OOM kill.
//!
//! The solver is passed by its registered name (what
//! [`BackendRegistry::resolve`](super::BackendRegistry::resolve) returns), so the estimate is
//! the one of the registry that builds, its default included.
//!
//! ```
//! use mpc_config::config::MpcConfig;
//! use mpc_controller::backends::budget;
//! let base = "Q_diag: [1, 1, 1, 1]\nR_diag: [1, 1]\ninput_lower: [-1, -1]\ninput_upper: [1, 1]\n";
//! let ok = MpcConfig::from_yaml_str(base, None).unwrap();
//! assert!(budget::check(&ok, "activeset", 4, 2).is_ok());
//! let big = MpcConfig::from_yaml_str(&format!("{base}prediction_horizon: 10000\n"), None).unwrap();
//! let err = budget::check(&big, "activeset", 4, 2).unwrap_err();
//! assert_eq!(err.field, "prediction_horizon");
//! assert!(err.message.contains("max_solver_memory_mb"));
//! ```

use super::catalog::backend_class;
#[cfg(feature = "riccati")]
use super::catalog::builtin_kind;
use mpc_condense::footprint::{estimate, Estimate, Footprint};
use mpc_config::config::{FormulationKind, MpcConfig};
use mpc_traits::error::ConfigError;

/// What a configuration is estimated to need at configure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConfigEstimate {
    /// A QP formulation and its backend.
    Qp(Estimate),
    /// The structured solver (`solver: riccati`, `solver_riccati::footprint`); `formulation`
    /// does not apply to it.
    Structured(Footprint),
}

impl ConfigEstimate {
    /// Everything together ([`Footprint::peak_bytes`] of it is the estimate of configure's
    /// peak).
    pub fn total(&self) -> Footprint {
        match self {
            Self::Qp(e) => e.total(),
            Self::Structured(f) => *f,
        }
    }
}

/// The estimate for `config` solved by the solver registered as `solver` (the structured
/// riccati, or a QP backend with the configured formulation), with a model of `nx` states and
/// `nu` inputs. Arithmetic on the sizes only: nothing is allocated.
pub fn estimate_config(config: &MpcConfig, solver: &str, nx: usize, nu: usize) -> ConfigEstimate {
    #[cfg(feature = "riccati")]
    if builtin_kind(solver) == Some(mpc_config::config::SolverKind::Riccati) {
        return ConfigEstimate::Structured(solver_riccati::footprint::footprint(
            nx,
            nu,
            &config.spec,
            config.prediction_model.is_time_varying(),
        ));
    }
    ConfigEstimate::Qp(estimate(
        config.formulation,
        backend_class(solver),
        nx,
        nu,
        &config.spec,
    ))
}

fn human_bytes(b: f64) -> String {
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.1} MB", b / 1e6)
    }
}

/// `Ok(estimate)` when `config` solved by `solver` ([`estimate_config`]) fits in
/// `max_solver_memory_mb`; otherwise an error on `prediction_horizon` (the size that drives
/// the estimate) naming the solver (and for a QP backend the formulation), the estimate and
/// the limit. Arithmetic on the sizes, as [`estimate_config`]; allocates only the error's
/// message.
pub fn check(
    config: &MpcConfig,
    solver: &str,
    nx: usize,
    nu: usize,
) -> Result<ConfigEstimate, ConfigError> {
    let estimated = estimate_config(config, solver, nx, nu);
    let limit = config.max_solver_memory_mb as f64 * 1e6;
    let total = estimated.total();
    if total.peak_bytes() <= limit {
        return Ok(estimated);
    }
    let e = match estimated {
        ConfigEstimate::Qp(e) => e,
        ConfigEstimate::Structured(_) => {
            return Err(ConfigError::new(
                "prediction_horizon",
                format!(
                    "prediction_horizon = {} with solver `{}` (nx = {nx}, nu = {nu}) needs an estimated {} at configure (mostly the working-set factor, quadratic in the horizon; setup ≈ {:.1e} flop, ≈ {:.1e} flop per cycle and iteration), over the limit max_solver_memory_mb = {} ({}): shorten prediction_horizon or raise max_solver_memory_mb",
                    config.spec.horizon,
                    solver,
                    human_bytes(total.peak_bytes()),
                    total.setup_flops,
                    total.cycle_flops,
                    config.max_solver_memory_mb,
                    human_bytes(limit),
                ),
            ))
        }
    };
    let other = match config.formulation {
        FormulationKind::Condensed => FormulationKind::Sparse,
        FormulationKind::Sparse => FormulationKind::Condensed,
    };
    let alt = estimate(other, backend_class(solver), nx, nu, &config.spec);
    Err(ConfigError::new(
        "prediction_horizon",
        format!(
            "prediction_horizon = {} with formulation `{}` and solver `{}` (nx = {nx}, nu = {nu}: a QP of {} variables and {} rows) needs an estimated {} at configure (setup ≈ {:.1e} flop, ≈ {:.1e} flop per cycle and iteration), over the limit max_solver_memory_mb = {} ({}; formulation `{}` would need {}): shorten prediction_horizon or raise max_solver_memory_mb",
            config.spec.horizon,
            config.formulation.name(),
            solver,
            e.shape.n,
            e.shape.m,
            human_bytes(total.peak_bytes()),
            total.setup_flops,
            total.cycle_flops,
            config.max_solver_memory_mb,
            human_bytes(limit),
            other.name(),
            human_bytes(alt.total().peak_bytes()),
        ),
    ))
}
