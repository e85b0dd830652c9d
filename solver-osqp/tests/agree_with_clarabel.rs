//! OSQP and Clarabel agree on random feasible strictly convex QPs.
//!
//! Problems: `mpc_traits::conformance::random_qp` — `P = MᵀM + 0.1·I` (so `λ_min(P) ≥ 0.1`),
//! bounds of every kind (intervals, one-sided, equalities, free) placed around a feasible
//! point, so the optimum exists, is unique, and has many active constraints.
//!
//! Tolerances and why:
//! - Clarabel runs at 1e-10 (an interior point method reaches it in a few more iterations):
//!   it is the reference.
//! - OSQP runs at `eps_abs = eps_rel = 1e-7` with polishing. A polished solution solves the
//!   KKT system of the identified active set exactly (to linear-solve precision): then the two
//!   agree to ~1e-9. Polishing is refused when ADMM has not yet identified the active set
//!   (weakly active or nearly degenerate constraints); OSQP then returns its ADMM point, whose
//!   KKT residual is ε ≈ 1e-7 · (1 + ‖data‖). For a strongly convex objective (modulus
//!   μ = λ_min(P) ≥ 0.1) a residual ε puts the point within roughly κ·ε/μ of the optimum, κ being
//!   the Hoffman constant of the active constraints (it grows when random rows are nearly
//!   dependent) — so errors of 1e-6…1e-4 are expected in those cases, not bugs.
//! - Measured over 2000 seeds (n < 25, m < 30): polishing was refused in 1.25 % of them;
//!   the worst relative errors were `‖Δz‖∞ / (1 + ‖z‖∞) = 4.6e-5` and
//!   `|Δobj| / (1 + |obj|) = 7.9e-6`. The bounds below are 4× and 6× those: `2e-4` and `5e-5`.
//!   A wrong active set or a sign error moves the optimum by far more than that on these
//!   order-one problems.

use mpc_traits::conformance::random_qp;
use mpc_traits::solver::{QpSettings, QpSolver, SolverStatus};
use proptest::prelude::*;
use solver_clarabel::ClarabelSolver;
use solver_osqp::OsqpSolver;

fn osqp_settings() -> QpSettings {
    QpSettings {
        eps_abs: 1e-7,
        eps_rel: 1e-7,
        polish: true,
        max_iter: 20_000,
        ..Default::default()
    }
}

fn clarabel_settings() -> QpSettings {
    QpSettings {
        eps_abs: 1e-10,
        eps_rel: 1e-10,
        ..Default::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn osqp_and_clarabel_agree(seed in any::<u64>(), n in 1usize..25, m in 0usize..30) {
        let problem = random_qp(seed, n, m);
        let mut c = ClarabelSolver::setup(&problem, &clarabel_settings()).unwrap();
        let mut o = OsqpSolver::setup(&problem, &osqp_settings()).unwrap();
        let ic = c.solve();
        let io = o.solve();
        prop_assert_eq!(ic.status, SolverStatus::Solved, "clarabel: {:?}", ic);
        prop_assert_eq!(io.status, SolverStatus::Solved, "osqp: {:?}", io);

        let z_scale = 1.0 + c.primal().iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let dz = c.primal().iter().zip(o.primal()).fold(0.0_f64, |a, (x, y)| a.max((x - y).abs()));
        let dobj = (ic.objective - io.objective).abs();
        prop_assert!(dz <= 2e-4 * z_scale, "‖Δz‖∞ = {:e} (scale {})", dz, z_scale);
        prop_assert!(dobj <= 5e-5 * (1.0 + ic.objective.abs()), "|Δobj| = {:e}, obj {}", dobj, ic.objective);
    }
}
