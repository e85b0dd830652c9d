//! The contract every [`QpSolver`] backend must meet, as reusable checks for backend tests.
//!
//! Each backend crate runs these against its own constructor, so all backends are held to the
//! same known solutions, the same dual sign convention and the same update / error semantics
//! (instead of each crate copying its own fixtures). The checks panic with a message naming the
//! fixture and the quantity on failure: they are meant to be called from `#[test]` functions.
//!
//! [`reference_tool`] holds the one skip policy of tests that need an independent reference
//! tool (fail in CI, say SKIPPED with the install command elsewhere) and runs a Python
//! reference script; [`allocation_report`] is the verdict and output of the allocation tests
//! that are their own `main`.
//!
//! ```
//! use mpc_traits::conformance;
//! // A backend's test: `conformance::check_known_solutions(&|p, s| Ok(Box::new(MySolver::setup(p, s)?)), &settings, 1e-6);`
//! assert!(conformance::fixtures().len() >= 4);
//! ```

pub mod allocation_report;
pub mod reference_tool;

use crate::error::SolverError;
use crate::qp::{CscMatrix, QpBounds, QpProblem};
use crate::solver::{QpSettings, QpSolver, SolverStatus};

/// A backend constructor: set up a boxed solver for a problem.
pub type SetupFn<'a> =
    &'a dyn Fn(&QpProblem, &QpSettings) -> Result<Box<dyn QpSolver>, SolverError>;

/// A QP with a solution derived by hand (derivations in [`fixtures`]' source).
#[derive(Debug, Clone)]
pub struct Fixture {
    /// What the fixture exercises.
    pub name: &'static str,
    /// The problem.
    pub problem: QpProblem,
    /// Its unique minimiser.
    pub solution: Vec<f64>,
    /// Bound duals at the solution.
    pub dual_bounds: Vec<f64>,
    /// Row duals at the solution.
    pub dual_rows: Vec<f64>,
    /// Optimal objective `½ zᵀPz + qᵀz`.
    pub objective: f64,
}

const INF: f64 = f64::INFINITY;

fn dense_upper(n: usize, p: &[f64]) -> CscMatrix {
    CscMatrix::from_fn_pattern(
        n,
        n,
        |r, c| r <= c && p[c * n + r] != 0.0,
        |r, c| p[c * n + r],
    )
}

fn dense(m: usize, n: usize, a_row_major: &[f64]) -> CscMatrix {
    CscMatrix::from_fn_pattern(
        m,
        n,
        |r, c| a_row_major[r * n + c] != 0.0,
        |r, c| a_row_major[r * n + c],
    )
}

/// The smallest primal-infeasible QP: one variable, `min ½z²` with `z ≥ 0` as a bound and
/// `z ≤ −1` as a row. For backend tests of what an infeasible solve leaves behind.
pub fn row_infeasible_1d() -> QpProblem {
    QpProblem {
        p: dense_upper(1, &[1.0]),
        q: vec![0.0],
        a: dense(1, 1, &[1.0]),
        l: vec![-INF],
        u: vec![-1.0],
        lb: vec![0.0],
        ub: vec![INF],
    }
}

/// `min x₁² + x₂² − 2x₁ + 4x₂` with no rows and free variables: solution `(1, −2)`. For
/// backend tests of the problem without constraints.
pub fn unconstrained_2d() -> QpProblem {
    QpProblem {
        p: dense_upper(2, &[2.0, 0.0, 0.0, 2.0]),
        q: vec![-2.0, 4.0],
        a: CscMatrix::zeros(0, 2),
        l: vec![],
        u: vec![],
        lb: vec![-INF; 2],
        ub: vec![INF; 2],
    }
}

/// Small strictly convex QPs with known solutions and duals (all strictly complementary, so the
/// duals are unique).
pub fn fixtures() -> Vec<Fixture> {
    vec![
        // min ½‖z − c‖², c = (2, −3, 0.5), −1 ≤ z ≤ 1: z = clamp(c) = (1, −1, 0.5).
        // y_b = −(z − c) = (1, −2, 0): upper active (+), lower active (−), inactive (0).
        Fixture {
            name: "active variable bounds",
            problem: QpProblem {
                p: dense_upper(3, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]),
                q: vec![-2.0, 3.0, -0.5],
                a: CscMatrix::zeros(0, 3),
                l: vec![],
                u: vec![],
                lb: vec![-1.0; 3],
                ub: vec![1.0; 3],
            },
            solution: vec![1.0, -1.0, 0.5],
            dual_bounds: vec![1.0, -2.0, 0.0],
            dual_rows: vec![],
            objective: 0.5 * (1.0 + 1.0 + 0.25) - (2.0 + 3.0 + 0.25),
        },
        // min ½(z0² + 2 z1²)  s.t. z0 + z1 = 3: z0 + y = 0, 2 z1 + y = 0 → z = (2, 1), y = −2.
        Fixture {
            name: "equality row",
            problem: QpProblem {
                p: dense_upper(2, &[1.0, 0.0, 0.0, 2.0]),
                q: vec![0.0, 0.0],
                a: dense(1, 2, &[1.0, 1.0]),
                l: vec![3.0],
                u: vec![3.0],
                lb: vec![-INF; 2],
                ub: vec![INF; 2],
            },
            solution: vec![2.0, 1.0],
            dual_bounds: vec![0.0, 0.0],
            dual_rows: vec![-2.0],
            objective: 3.0,
        },
        // min ½‖z‖²  s.t. z0 + z1 ≥ 3 (no upper side), z0 − z1 ≤ −1 (no lower side), a free
        // row, one-sided inactive variable bounds. Both rows active: z = (1, 2);
        // (1, 2) + y0 (1, 1) + y1 (1, −1) = 0 → y0 = −1.5 (lower active), y1 = 0.5 (upper).
        Fixture {
            name: "rows with one infinite side",
            problem: QpProblem {
                p: dense_upper(2, &[1.0, 0.0, 0.0, 1.0]),
                q: vec![0.0, 0.0],
                a: dense(3, 2, &[1.0, 1.0, 1.0, -1.0, 2.0, 1.0]),
                l: vec![3.0, -INF, -INF],
                u: vec![INF, -1.0, INF],
                lb: vec![-10.0, -INF],
                ub: vec![INF, 10.0],
            },
            solution: vec![1.0, 2.0],
            dual_bounds: vec![0.0, 0.0],
            dual_rows: vec![-1.5, 0.5, 0.0],
            objective: 2.5,
        },
        // OSQP's demo problem: P = [4 1; 1 2], q = (1, 1), z0 + z1 = 1, 0 ≤ z ≤ 0.7 as rows.
        // z = (0.3, 0.7): P z + q = (2.9, 2.7) → y = (−2.9, 0, 0.2).
        Fixture {
            name: "coupled Hessian, equality and upper-active rows",
            problem: QpProblem {
                p: dense_upper(2, &[4.0, 1.0, 1.0, 2.0]),
                q: vec![1.0, 1.0],
                a: dense(3, 2, &[1.0, 1.0, 1.0, 0.0, 0.0, 1.0]),
                l: vec![1.0, 0.0, 0.0],
                u: vec![1.0, 0.7, 0.7],
                lb: vec![-INF; 2],
                ub: vec![INF; 2],
            },
            solution: vec![0.3, 0.7],
            dual_bounds: vec![0.0, 0.0],
            dual_rows: vec![-2.9, 0.0, 0.2],
            objective: 0.5 * (4.0 * 0.09 + 2.0 * 0.21 + 2.0 * 0.49) + 1.0,
        },
    ]
}

/// A deterministic SplitMix64 stream, so random problems need no extra dependency and are
/// reproducible from their seed.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A stream starting from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// An index in `0..n` (`n > 0`; the modulo bias is irrelevant for test fixtures).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// A random strictly convex QP that is feasible by construction.
///
/// `P = MᵀM + 0.1·I` (M sparse, so P has a random sparsity pattern plus its diagonal), `q`,
/// `A` (≈ 40 % dense, every row non-empty) uniform in `[−1, 1]`. A point `z*` in `[−1, 1]ⁿ`
/// is drawn and every bound is placed around `z*` (resp. `A z*`): an interval `[v − a, v + b]`,
/// one-sided, an equality `v`, or free, with `a, b ∈ [0, 1)` — so `z*` is feasible, many bounds
/// are active at the optimum, and the optimum is unique.
pub fn random_qp(seed: u64, n: usize, m: usize) -> QpProblem {
    let mut rng = SplitMix64::new(seed);
    let mut mm = vec![0.0; n * n];
    for v in mm.iter_mut() {
        if rng.unit() < 0.3 {
            *v = rng.uniform(-1.0, 1.0);
        }
    }
    // P = MᵀM + 0.1 I, column-major dense.
    let mut p = vec![0.0; n * n];
    for c in 0..n {
        for r in 0..=c {
            let mut s: f64 = (0..n).map(|k| mm[k * n + r] * mm[k * n + c]).sum();
            if r == c {
                s += 0.1;
            }
            p[c * n + r] = s;
        }
    }
    let q: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let mut a = vec![0.0; m * n];
    for r in 0..m {
        for c in 0..n {
            if rng.unit() < 0.4 {
                a[r * n + c] = rng.uniform(-1.0, 1.0);
            }
        }
        let c = (rng.next_u64() % n.max(1) as u64) as usize;
        if n > 0 && a[r * n + c] == 0.0 {
            a[r * n + c] = 1.0;
        }
    }
    let z_star: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let az: Vec<f64> = (0..m)
        .map(|r| (0..n).map(|c| a[r * n + c] * z_star[c]).sum())
        .collect();
    let mut bound = |v: f64| -> (f64, f64) {
        let kind = rng.unit();
        let (lo, hi) = (v - rng.unit(), v + rng.unit());
        match kind {
            k if k < 0.5 => (lo, hi),
            k if k < 0.65 => (lo, INF),
            k if k < 0.8 => (-INF, hi),
            k if k < 0.9 => (v, v),
            _ => (-INF, INF),
        }
    };
    let (lb, ub): (Vec<f64>, Vec<f64>) = z_star.iter().map(|&v| bound(v)).unzip();
    let (l, u): (Vec<f64>, Vec<f64>) = az.iter().map(|&v| bound(v)).unzip();
    QpProblem {
        p: CscMatrix::from_fn_pattern(
            n,
            n,
            |r, c| r <= c && p[c * n + r] != 0.0,
            |r, c| p[c * n + r],
        ),
        q,
        a: dense(m, n, &a),
        l,
        u,
        lb,
        ub,
    }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0_f64, |acc, (x, y)| acc.max((x - y).abs()))
}

/// Asserts the solver's last iterate satisfies the KKT conditions of `problem` (stationarity
/// in the sign convention of [`crate::qp`], complementarity, feasibility) within `tol`.
pub fn assert_kkt(solver: &dyn QpSolver, problem: &QpProblem, tol: f64, context: &str) {
    let r = problem.kkt_residuals(solver.primal(), solver.dual_bounds(), solver.dual_rows());
    assert!(
        r.primal <= tol && r.dual <= tol && r.complementarity <= tol,
        "{context}: KKT residuals too large (tol {tol:e}): {r:?}"
    );
}

/// Every fixture: status solved, primal, duals and objective as derived, KKT within `tol`.
pub fn check_known_solutions(setup: SetupFn<'_>, settings: &QpSettings, tol: f64) {
    for f in fixtures() {
        let mut s =
            setup(&f.problem, settings).unwrap_or_else(|e| panic!("{}: setup failed: {e}", f.name));
        let info = s.solve();
        assert_eq!(info.status, SolverStatus::Solved, "{}: {info:?}", f.name);
        let checks = [
            ("primal", max_abs_diff(s.primal(), &f.solution)),
            ("bound duals", max_abs_diff(s.dual_bounds(), &f.dual_bounds)),
            ("row duals", max_abs_diff(s.dual_rows(), &f.dual_rows)),
            ("objective", (info.objective - f.objective).abs()),
        ];
        for (what, err) in checks {
            assert!(
                err <= tol,
                "{}: {what} off by {err:e} (tol {tol:e})",
                f.name
            );
        }
        assert_kkt(s.as_ref(), &f.problem, tol, f.name);
        assert!(
            info.primal_residual.is_finite() && info.dual_residual.is_finite(),
            "{}: residuals not reported: {info:?}",
            f.name
        );
    }
}

/// `z0 ≥ 1` as a variable bound and `z0 + z1 ≤ 0`, `z1 ≥ 0` as rows cannot all hold: the
/// status must be [`SolverStatus::PrimalInfeasible`] (never a solved status).
pub fn check_primal_infeasible(setup: SetupFn<'_>, settings: &QpSettings) {
    let problem = QpProblem {
        p: dense_upper(2, &[1.0, 0.0, 0.0, 1.0]),
        q: vec![1.0, -1.0],
        a: dense(2, 2, &[1.0, 1.0, 0.0, 1.0]),
        l: vec![-INF, 0.0],
        u: vec![0.0, INF],
        lb: vec![1.0, -INF],
        ub: vec![INF, INF],
    };
    let mut s = setup(&problem, settings).expect("setup of an infeasible problem must succeed");
    let info = s.solve();
    assert_eq!(info.status, SolverStatus::PrimalInfeasible, "{info:?}");
}

/// A problem perturbed by updates (q, bounds, P values, A values — one by one, and P and A
/// together through `update_matrices`) solves to the same point as a fresh setup of the
/// perturbed problem, within `tol`.
pub fn check_updates_match_fresh_setup(setup: SetupFn<'_>, settings: &QpSettings, tol: f64) {
    let fixture = &fixtures()[3];
    let p0 = &fixture.problem;
    let mut p1 = p0.clone();
    p1.q = vec![-2.0, 0.5];
    p1.p.nzval = p0.p.nzval.iter().map(|v| 1.5 * v).collect();
    p1.a.nzval = p0.a.nzval.iter().map(|v| 0.8 * v).collect();
    p1.l = vec![0.5, -0.2, 0.1];
    p1.u = vec![0.5, 0.9, 0.35];

    let mut fresh = setup(&p1, settings).expect("fresh setup");
    let info_f = fresh.solve();
    assert_eq!(info_f.status, SolverStatus::Solved, "fresh: {info_f:?}");
    // Each matrix on its own (a retune), then both at once (a model that changes every cycle).
    for together in [false, true] {
        let mut updated = setup(p0, settings).expect("setup");
        updated.solve();
        updated.update_linear_term(&p1.q).expect("update q");
        updated.update_bounds(p1.bounds()).expect("update bounds");
        if together {
            updated
                .update_matrices(Some(&p1.p.nzval), Some(&p1.a.nzval))
                .expect("update P and A");
        } else {
            updated.update_hessian(&p1.p.nzval).expect("update P");
            updated
                .update_constraint_matrix(&p1.a.nzval)
                .expect("update A");
        }
        let info_u = updated.solve();
        let how = if together {
            "update_matrices"
        } else {
            "update_hessian + update_constraint_matrix"
        };
        assert_eq!(info_u.status, SolverStatus::Solved, "{how}: {info_u:?}");
        let dz = max_abs_diff(updated.primal(), fresh.primal());
        let dy = max_abs_diff(updated.dual_rows(), fresh.dual_rows());
        let dobj = (info_u.objective - info_f.objective).abs();
        assert!(
            dz <= tol && dy <= tol && dobj <= tol,
            "{how} vs fresh: |Δz| {dz:e}, |Δy| {dy:e}, |Δobj| {dobj:e} (tol {tol:e})"
        );
        assert_kkt(updated.as_ref(), &p1, tol, how);
    }
}

/// Misuse is an `Err` naming the problem, never a panic: wrong lengths, non-finite data, a
/// change of which bounds are infinite.
pub fn check_misuse_errors(setup: SetupFn<'_>, settings: &QpSettings) {
    let fixture = &fixtures()[2];
    let p = &fixture.problem;
    let mut s = setup(p, settings).expect("setup");
    let is_dim = |r: Result<(), SolverError>| matches!(r, Err(SolverError::Dimension { .. }));
    let is_data = |r: Result<(), SolverError>| matches!(r, Err(SolverError::InvalidData(_)));
    assert!(is_dim(s.update_linear_term(&[1.0])), "short q");
    assert!(is_data(s.update_linear_term(&[f64::NAN, 0.0])), "NaN in q");
    assert!(is_dim(s.update_hessian(&[1.0])), "short P values");
    assert!(is_dim(s.update_constraint_matrix(&[])), "short A values");
    assert!(is_dim(s.warm_start(&[0.0; 3], None)), "long warm start");
    let mut u = p.u.clone();
    u[2] = 1.0; // the free row gets a finite upper side
    let changed = QpBounds {
        lb: &p.lb,
        ub: &p.ub,
        l: &p.l,
        u: &u,
    };
    match s.update_bounds(changed) {
        Err(SolverError::InvalidData(msg)) => {
            assert!(
                msg.contains("row bound 2"),
                "message must name the entry: {msg}"
            )
        }
        other => panic!("finiteness change must be refused, got {other:?}"),
    }
    let short = QpBounds {
        lb: &p.lb,
        ub: &p.ub,
        l: &p.l[..1],
        u: &p.u[..1],
    };
    assert!(is_dim(s.update_bounds(short)), "short row bounds");
    // A failed update leaves the solver usable.
    assert_eq!(s.solve().status, SolverStatus::Solved);
    assert!(max_abs_diff(s.primal(), &fixture.solution) < 1e-3);
}

/// Generates a backend's contract tests: `known_solutions_and_dual_signs`,
/// `primal_infeasible_is_never_solved`, `updates_match_a_fresh_setup` and
/// `misuse_is_an_error` (the four checks of this module), and the `setup` function they use
/// (the backend's `setup(&QpProblem, &QpSettings) -> Result<Self, SolverError>` boxed as a
/// `dyn QpSolver`). `settings` and `tol` apply to the two accuracy checks; the infeasibility
/// and misuse checks run with the default settings. Use it at the top level of an
/// integration-test file:
///
/// ```ignore
/// mpc_traits::qp_solver_contract_tests!(ClarabelSolver, settings = tight(), tol = 1e-6);
/// ```
#[macro_export]
macro_rules! qp_solver_contract_tests {
    ($backend:ty, settings = $settings:expr, tol = $tol:expr) => {
        fn setup(
            p: &$crate::qp::QpProblem,
            s: &$crate::solver::QpSettings,
        ) -> ::std::result::Result<
            ::std::boxed::Box<dyn $crate::solver::QpSolver>,
            $crate::SolverError,
        > {
            Ok(::std::boxed::Box::new(<$backend>::setup(p, s)?))
        }

        #[test]
        fn known_solutions_and_dual_signs() {
            $crate::conformance::check_known_solutions(&setup, &$settings, $tol);
        }

        #[test]
        fn primal_infeasible_is_never_solved() {
            $crate::conformance::check_primal_infeasible(
                &setup,
                &$crate::solver::QpSettings::default(),
            );
        }

        #[test]
        fn updates_match_a_fresh_setup() {
            $crate::conformance::check_updates_match_fresh_setup(&setup, &$settings, $tol);
        }

        #[test]
        fn misuse_is_an_error() {
            $crate::conformance::check_misuse_errors(
                &setup,
                &$crate::solver::QpSettings::default(),
            );
        }
    };
}

/// Runs every check.
pub fn check_all(setup: SetupFn<'_>, settings: &QpSettings, tol: f64) {
    check_known_solutions(setup, settings, tol);
    check_primal_infeasible(setup, settings);
    check_updates_match_fresh_setup(setup, settings, tol);
    check_misuse_errors(setup, settings);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_qps_are_valid_and_feasible_by_construction() {
        for seed in 0..20 {
            let p = random_qp(seed, 6, 5);
            p.validate().unwrap();
            assert!(p.p.nnz() >= 6, "diagonal always present");
        }
        assert_eq!(random_qp(3, 4, 4), random_qp(3, 4, 4));
    }

    #[test]
    fn fixture_solutions_satisfy_kkt() {
        for f in fixtures() {
            f.problem.validate().unwrap();
            let r = f
                .problem
                .kkt_residuals(&f.solution, &f.dual_bounds, &f.dual_rows);
            assert!(
                r.primal < 1e-12 && r.dual < 1e-12 && r.complementarity < 1e-12,
                "{}: {r:?}",
                f.name
            );
            assert!((r.objective - f.objective).abs() < 1e-12, "{}", f.name);
        }
    }
}
