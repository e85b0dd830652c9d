//! [`QpSettings`] → Clarabel's `DefaultSettings` (table and tolerance reasoning in the crate docs).

use clarabel::solver::{DefaultSettings, DefaultSettingsBuilder};
use mpc_traits::solver::QpSettings;
use mpc_traits::SolverError;

/// Builds Clarabel settings from validated [`QpSettings`].
pub(crate) fn clarabel_settings(s: &QpSettings) -> Result<DefaultSettings<f64>, SolverError> {
    s.validate()?;
    let positive_min = match (s.eps_abs > 0.0, s.eps_rel > 0.0) {
        (true, true) => s.eps_abs.min(s.eps_rel),
        (true, false) => s.eps_abs,
        _ => s.eps_rel,
    };
    let d = DefaultSettings::<f64>::default();
    DefaultSettingsBuilder::<f64>::default()
        .max_iter(s.max_iter)
        .time_limit(s.time_limit.map_or(f64::INFINITY, |t| t.as_secs_f64()))
        .verbose(s.verbose)
        .tol_gap_abs(s.eps_abs)
        .tol_gap_rel(s.eps_rel)
        .tol_feas(positive_min)
        .reduced_tol_gap_abs(d.reduced_tol_gap_abs.max(s.eps_abs))
        .reduced_tol_gap_rel(d.reduced_tol_gap_rel.max(s.eps_rel))
        .reduced_tol_feas(d.reduced_tol_feas.max(positive_min))
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .build()
        .map_err(|e| SolverError::Setup {
            backend: "clarabel",
            message: format!("settings rejected: {e}"),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn tolerances_and_limits_are_mapped() {
        let s = QpSettings {
            eps_abs: 1e-6,
            eps_rel: 1e-4,
            max_iter: 50,
            time_limit: Some(Duration::from_millis(5)),
            ..Default::default()
        };
        let c = clarabel_settings(&s).unwrap();
        assert_eq!(
            (c.tol_gap_abs, c.tol_gap_rel, c.tol_feas),
            (1e-6, 1e-4, 1e-6)
        );
        assert_eq!(c.max_iter, 50);
        assert!((c.time_limit - 0.005).abs() < 1e-12);
        assert!(!c.presolve_enable && !c.verbose);
        assert!(c.reduced_tol_gap_rel >= 1e-4);
    }

    #[test]
    fn a_zero_tolerance_is_not_used_for_feasibility() {
        let s = QpSettings {
            eps_abs: 0.0,
            eps_rel: 1e-7,
            ..Default::default()
        };
        assert_eq!(clarabel_settings(&s).unwrap().tol_feas, 1e-7);
        assert!(clarabel_settings(&QpSettings {
            max_iter: 0,
            ..Default::default()
        })
        .is_err());
    }
}
