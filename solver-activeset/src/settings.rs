//! Solver settings, validated before use.

use std::time::Duration;
use thiserror::Error;

/// Invalid settings; each variant names the field and what it must be.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SettingsError {
    /// A tolerance is not a finite positive number.
    #[error("`{field}` is {value}, expected a finite number > 0")]
    Tolerance {
        /// Field name.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// `max_iter` is zero.
    #[error("`max_iter` is 0, expected at least 1")]
    ZeroIterations,
    /// `time_limit` is zero.
    #[error("`time_limit` is zero, expected a positive duration or None")]
    ZeroTimeLimit,
}

/// Settings of the dual active-set method.
///
/// Defaults suit MPC problems scaled to order one (radians, metres, newton-metres).
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Cap on iterations (one iteration = one working-set subproblem solve). Default 1000.
    pub max_iter: usize,
    /// Wall-clock budget per solve, checked once per iteration; `None` = no limit. Default
    /// `None`.
    pub time_limit: Option<Duration>,
    /// Accepted absolute constraint violation, in the units of `A z` and `z`. Default 1e-8.
    pub primal_tol: f64,
    /// Accepted wrong-signed multiplier magnitude before a constraint is dropped. Default 1e-12.
    pub dual_tol: f64,
    /// Relative pivot below which an entering constraint counts as linearly dependent
    /// on the working set (`d ≤ tol · ‖m_j‖²`, i.e. the squared sine of its angle with
    /// their span). Default 1e-11.
    pub singular_tol: f64,
    /// A constraint that depends linearly on the working set and is violated although
    /// no multiplier can make room for it proves infeasibility only if its violation
    /// exceeds `infeasibility_tol · (1 + |bound|)`; below that it is rounding noise on a
    /// redundant row (e.g. a repeated equality) and is set aside. Default 1e-6.
    pub infeasibility_tol: f64,
    /// Start the next solve cold after any solve that did not end [`crate::SolverStatus::Solved`].
    /// Default true.
    pub cold_start_after_failure: bool,
    /// Memory budget for caching the Gram matrix of all `n + m` constraints
    /// (`(n + m)²` doubles), read by [`crate::Solver::new`] only (a later
    /// [`update_settings`](crate::Solver::update_settings) does not change whether the cache
    /// exists). With the cache an entering constraint's Gram entries are loads and a primal
    /// step is a sum of sparse columns; without it both are computed from the transformed
    /// rows (slower, less memory).
    /// Default 2 MiB: the cache pays while it stays in the core's caches, and beyond that its
    /// dense columns cost more than the rows they replace (`benches/cycle.rs`; figures in
    /// docs/benchmarks.md, "The active-set backend alone"). 0 disables the cache.
    pub gram_cache_bytes: usize,
    /// Compute `‖H z + f + Aᵀ y + y_b‖∞` at the end of each solve (costs `n²`). Default false:
    /// the method keeps stationarity exact by construction, so this is a diagnostic.
    pub compute_dual_residual: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            max_iter: 1000,
            time_limit: None,
            primal_tol: 1e-8,
            dual_tol: 1e-12,
            singular_tol: 1e-11,
            infeasibility_tol: 1e-6,
            cold_start_after_failure: true,
            gram_cache_bytes: 2 << 20,
            compute_dual_residual: false,
        }
    }
}

impl Settings {
    /// Checks every field; the solver calls this on construction and on `update_settings`.
    /// Returns the first problem as a [`SettingsError`] naming the field: a tolerance that is
    /// not finite and > 0, `max_iter = 0`, a zero `time_limit`. `O(1)`, no allocation.
    pub fn validate(&self) -> Result<(), SettingsError> {
        for (field, value) in [
            ("primal_tol", self.primal_tol),
            ("dual_tol", self.dual_tol),
            ("singular_tol", self.singular_tol),
            ("infeasibility_tol", self.infeasibility_tol),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SettingsError::Tolerance { field, value });
            }
        }
        if self.max_iter == 0 {
            return Err(SettingsError::ZeroIterations);
        }
        if self.time_limit == Some(Duration::ZERO) {
            return Err(SettingsError::ZeroTimeLimit);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        assert!(Settings::default().validate().is_ok());
        let s = Settings {
            primal_tol: -1.0,
            ..Settings::default()
        };
        assert_eq!(
            s.validate().unwrap_err().to_string(),
            "`primal_tol` is -1, expected a finite number > 0"
        );
        let s = Settings {
            max_iter: 0,
            ..Settings::default()
        };
        assert_eq!(s.validate(), Err(SettingsError::ZeroIterations));
    }
}
