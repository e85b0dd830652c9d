//! Property tests: agreement with Clarabel on random strictly convex QPs and on random
//! condensed MPC problems, plus the solver's own KKT conditions.
//!
//! Tolerances, and why:
//! * Our own KKT conditions are checked tightly (1e-8 scaled): an active-set solution
//!   is exact up to rounding, primal feasibility is enforced to `primal_tol = 1e-9`,
//!   and stationarity holds by construction (`z = −H⁻¹(f + Aᵀy)`).
//! * Against Clarabel (stopped at gap and feasibility 1e-10): the objective at our `z`
//!   within 1e-7·(1 + |f*|) (the solver's reported objective is checked against that value
//!   separately, with the cancellation error its cheap formula has), `z` within
//!   max(1e-5·(1 + ‖z*‖∞), √(2δ/μ)). A feasible point whose objective is δ above the
//!   optimum is within `√(2δ/μ)` of it for `μ = λ_min(H)`; δ is measured (Clarabel's
//!   objective minus ours, plus its infeasibility times our ‖y‖₁), not assumed: the gap
//!   tolerance is relative, so δ reaches 1e-10·|f*|, and a weakly active bound then sits
//!   ~1e-4 off its side (see `z_determined_to`). A wrong active set makes our objective
//!   the larger one, δ ≈ 0, and the 1e-5 floor catches the O(1) move in `z`.
//! * Active set: wherever Clarabel's multiplier is clearly non-zero (> 1e-5) ours must
//!   hold the same side, and wherever ours is clearly non-zero Clarabel's must have the
//!   same sign, and the same value within max(1e-4·(1 + |y|), the bound that
//!   stationarity of both points puts on the difference, see `duals_determined_to`).
//!   Weakly active constraints (multiplier ≈ 0) may legitimately differ, and
//!   degenerate families (duplicate / dependent rows) have non-unique multipliers, so
//!   only `z` and the objective are compared there.

#![allow(clippy::needless_range_loop)]

mod common;

use common::mpc::{CondensedMpc, Limits, NU, NX};
use common::{clarabel, random_hessian, random_matrix, Qp, RefStatus, Rng};
use proptest::prelude::*;
use solver_activeset::{ActiveState, Settings, Solver, SolverStatus};

const INF: f64 = f64::INFINITY;

fn settings() -> Settings {
    Settings {
        primal_tol: 1e-9,
        ..Settings::default()
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// Solves with our solver (cold), checks our KKT conditions, returns the solver.
/// Also solves without the Gram cache (the other primal-step path) and compares.
fn solve_checked(qp: &Qp) -> Solver {
    let mut s = Solver::new(qp.dense(), settings()).unwrap();
    let info = s.solve();
    let mut plain = Solver::new(
        qp.dense(),
        Settings {
            gram_cache_bytes: 0,
            ..settings()
        },
    )
    .unwrap();
    let plain_info = plain.solve();
    assert_eq!(plain_info.status, info.status);
    let zscale = 1.0 + max_abs(s.solution());
    assert!(
        max_diff(plain.solution(), s.solution()) <= 1e-8 * zscale,
        "with and without the Gram cache: |Δz| = {:e}",
        max_diff(plain.solution(), s.solution())
    );
    assert_eq!(info.status, SolverStatus::Solved, "{info:?}");
    let z = s.solution();
    let scale = 1.0 + max_abs(z) + max_abs(&qp.f);
    let (prim, stat, comp, sign) = qp.kkt(z, s.bound_duals(), s.row_duals());
    assert!(prim <= 1e-8 * scale, "primal violation {prim:e}");
    assert!(stat <= 1e-8 * scale, "stationarity {stat:e}");
    assert!(comp <= 1e-8 * scale, "complementarity {comp:e}");
    assert_eq!(sign, 0.0, "multiplier on an infinite side");
    for (k, st) in s.bound_working_set().iter().enumerate() {
        let y = s.bound_duals()[k];
        match st {
            ActiveState::Upper => assert!(y >= -1e-9, "bound {k} upper with y = {y}"),
            ActiveState::Lower => assert!(y <= 1e-9, "bound {k} lower with y = {y}"),
            ActiveState::Inactive => assert_eq!(y, 0.0),
        }
    }
    // The cheap objective ½fᵀz − ½Σλ_i a_iᵀz cancels in proportion to the multipliers.
    let lam_scale: f64 = s
        .bound_duals()
        .iter()
        .zip(z)
        .map(|(y, v)| (y * v).abs())
        .sum::<f64>()
        + s.row_duals()
            .iter()
            .zip(s.row_values())
            .map(|(y, v)| (y * v).abs())
            .sum::<f64>();
    let direct = qp.objective(z);
    assert!(
        (info.objective - direct).abs() <= 1e-10 * (1.0 + direct.abs() + lam_scale),
        "objective {} vs direct {direct}",
        info.objective
    );
    s
}

/// Compares with Clarabel on objective, `z` and (optionally) the active set.
fn agree(qp: &Qp, compare_active_set: bool) {
    let ours = solve_checked(qp);
    let r = clarabel(qp);
    assert_eq!(
        r.status,
        RefStatus::Solved,
        "Clarabel did not solve a feasible problem"
    );
    // The objective at our solution, evaluated directly: the reported one is checked
    // against it in `solve_checked`, with the error its formula has when multipliers are
    // large (a square system of 11 equalities in 11 variables has |λ| ~ 7e4, where the
    // reported value is 1.3e-6 off while z agrees with Clarabel to 7e-11).
    let obj = qp.objective(ours.solution());
    assert!(
        (obj - r.objective).abs() <= 1e-7 * (1.0 + r.objective.abs()),
        "objective {obj} vs Clarabel {}",
        r.objective
    );
    let dz = max_diff(ours.solution(), &r.z);
    let dz_tol = (1e-5 * (1.0 + max_abs(&r.z))).max(z_determined_to(qp, &ours, &r.z));
    assert!(dz <= dz_tol, "|Δz| = {dz:e} > {dz_tol:e}");
    if !compare_active_set || !licq_holds(qp, &r.z) {
        return;
    }
    let pairs = ours
        .bound_duals()
        .iter()
        .zip(&r.y_bound)
        .chain(ours.row_duals().iter().zip(&r.y_row));
    let states = ours
        .bound_working_set()
        .iter()
        .chain(ours.row_working_set());
    // Clarabel's duals are accurate relative to the problem's scale (its tolerances are
    // relative), so "clearly active" is judged against the largest multiplier.
    let y_tol = 1e-5
        * (1.0
            + r.y_bound
                .iter()
                .chain(&r.y_row)
                .fold(0.0f64, |m, v| m.max(v.abs())));
    let dy_tol = duals_determined_to(qp, &ours, &r);
    for (c, ((&y, &yr), &st)) in pairs.zip(states).enumerate() {
        if st == ActiveState::Inactive && within_z_resolution(qp, ours.solution(), c, yr, dz_tol) {
            // Inactive for us but nearer its side than the reference resolves z (kept
            // case: 2.75e-7 away, Clarabel y = −3.6e-3 at 1e-10, −1.2e-5 at 1e-12).
        } else if yr > y_tol {
            assert_eq!(
                st,
                ActiveState::Upper,
                "constraint {c}: Clarabel y = {yr}, ours {y}"
            );
        } else if yr < -y_tol {
            assert_eq!(
                st,
                ActiveState::Lower,
                "constraint {c}: Clarabel y = {yr}, ours {y}"
            );
        }
        if y.abs() > y_tol {
            assert!(y * yr > 0.0, "constraint {c}: ours y = {y}, Clarabel {yr}");
            assert!(
                (y - yr).abs() <= (1e-4 * (1.0 + y.abs())).max(dy_tol),
                "constraint {c}: y {y} vs {yr} (allowed {dy_tol:e})"
            );
        }
    }
}

/// How far Clarabel's `zc` may honestly be from our `z*` if ours is optimal.
///
/// For `f` strongly convex with `μ = λ_min(H)` and `zc` feasible, optimality of `z*`
/// (`∇f(z*)ᵀ(zc − z*) ≥ 0`) gives `f(zc) − f(z*) ≥ ½μ‖zc − z*‖²`, so
/// `‖zc − z*‖∞ ≤ √(2δ/μ)` with `δ = f(zc) − f(z*)`; a `zc` that violates constraints by
/// `v` adds at most `‖y*‖₁·v` to `δ`, and rounding in the two objectives `1e-13·(1 + |f|)`.
/// This matters where a bound is weakly active (multiplier ~1e-4): Clarabel's gap
/// tolerance is relative (absolute gap up to 1e-10·|f*|, 1.3e-8 at f* = 134), and an
/// interior point leaves such a bound `gap / y` away from its side, ~1e-4 in `z`, while
/// the objective agrees to 1e-10 (kept as `weakly_active_bound_near_clarabels_gap`).
/// If ours is not optimal, `f(z*) > f(zc)` pushes `δ` to zero and the plain 1e-5 holds.
fn z_determined_to(qp: &Qp, ours: &Solver, zc: &[f64]) -> f64 {
    let z = ours.solution();
    let y_l1: f64 = ours
        .bound_duals()
        .iter()
        .chain(ours.row_duals())
        .map(|y| y.abs())
        .sum();
    let (fc, fz) = (qp.objective(zc), qp.objective(z));
    let delta = (fc - fz).max(0.0) + y_l1 * qp.violation(zc) + 1e-13 * (1.0 + fz.abs());
    (2.0 * delta / min_eigenvalue(&qp.h, qp.n)).sqrt()
}

/// Whether constraint `c` (bounds first, then rows) lies, at our `z`, within the
/// distance `dz_tol` in `z` can move it (`dz_tol·‖a_c‖₁`) of the side `yr` points to.
/// The reference's `z` is only resolved to `dz_tol`, and an interior point gives such a
/// constraint a multiplier ≈ gap/slack even when its true multiplier is 0.
fn within_z_resolution(qp: &Qp, z: &[f64], c: usize, yr: f64, dz_tol: f64) -> bool {
    let n = qp.n;
    let (v, lo, hi, a1) = if c < n {
        (z[c], qp.lb[c], qp.ub[c], 1.0)
    } else {
        let r = c - n;
        let a1: f64 = qp.a[r * n..(r + 1) * n].iter().map(|x| x.abs()).sum();
        (qp.row_value(r, z), qp.l[r], qp.u[r], a1)
    };
    let side = if yr > 0.0 { hi } else { lo };
    side.is_finite() && (v - side).abs() <= dz_tol * a1
}

/// How far Clarabel's multipliers on our working set W may be from ours, given LICQ.
///
/// Both points are stationary up to residuals `r_o`, `r_c`; subtracting the two gives
/// `A_Wᵀ(y_c,W − y_W) = r_c − r_o − H(z_c − z) − A_Sᵀ y_c,S`, with S the constraints
/// Clarabel gives a multiplier and we leave inactive. So `‖Δy_W‖₂` is at most the norm of
/// the right-hand side over `σ_min(A_W)`. The S term is what matters: an interior point
/// gives a constraint `s` away from its bound a multiplier ≈ gap/s (2.6e-4 at
/// s = 1.1e-6 in the kept case of 7 stages, target 0), and chained rate rows
/// (σ_min small) spread that over W at 100 times its size.
fn duals_determined_to(qp: &Qp, ours: &Solver, r: &common::Reference) -> f64 {
    let n = qp.n;
    let z = ours.solution();
    let states: Vec<ActiveState> = ours
        .bound_working_set()
        .iter()
        .chain(ours.row_working_set())
        .copied()
        .collect();
    let yo: Vec<f64> = ours
        .bound_duals()
        .iter()
        .chain(ours.row_duals())
        .copied()
        .collect();
    let yc: Vec<f64> = r.y_bound.iter().chain(&r.y_row).copied().collect();
    let row = |c: usize| -> Vec<f64> {
        if c < n {
            let mut e = vec![0.0; n];
            e[c] = 1.0;
            e
        } else {
            qp.a[(c - n) * n..(c - n + 1) * n].to_vec()
        }
    };
    // The right-hand side's terms, each measured on its own: Clarabel's stationarity
    // residual r_c, ours r_o, H(z_c − z) and the pull A_Sᵀ y_c,S of the S multipliers.
    let (mut rc, mut ro) = (qp.f.clone(), qp.f.clone());
    for i in 0..n {
        for j in 0..n {
            rc[i] += qp.h[i * n + j] * r.z[j];
            ro[i] += qp.h[i * n + j] * z[j];
        }
    }
    let mut spur = vec![0.0; n];
    for c in 0..yc.len() {
        let a = row(c);
        for i in 0..n {
            rc[i] += a[i] * yc[c];
            ro[i] += a[i] * yo[c];
            if states[c] == ActiveState::Inactive {
                spur[i] += a[i] * yc[c];
            }
        }
    }
    let mut hdz = vec![0.0; n];
    for i in 0..n {
        hdz[i] = (0..n).map(|j| qp.h[i * n + j] * (r.z[j] - z[j])).sum();
    }
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let bound = norm(&rc) + norm(&ro) + norm(&hdz) + norm(&spur);
    let w: Vec<Vec<f64>> = (0..yc.len())
        .filter(|&c| states[c] != ActiveState::Inactive)
        .map(row)
        .collect();
    if w.is_empty() {
        return 0.0;
    }
    let k = w.len();
    let mut gram = vec![0.0; k * k];
    for a in 0..k {
        for b in 0..k {
            gram[a * k + b] = w[a].iter().zip(&w[b]).map(|(x, y)| x * y).sum();
        }
    }
    bound / min_eigenvalue(&gram, k).sqrt()
}

/// A lower bound on `λ_min(H)` for symmetric positive definite `H` (row-major `n × n`):
/// bisection on whether `H − tI` has a Cholesky factor; the lower end of the bracket.
fn min_eigenvalue(h: &[f64], n: usize) -> f64 {
    let positive_definite = |t: f64| {
        let mut l = vec![0.0; n * n];
        for j in 0..n {
            let d = h[j * n + j] - t - (0..j).map(|k| l[j * n + k] * l[j * n + k]).sum::<f64>();
            if d <= 0.0 {
                return false;
            }
            l[j * n + j] = d.sqrt();
            for i in j + 1..n {
                let s: f64 = (0..j).map(|k| l[i * n + k] * l[j * n + k]).sum();
                l[i * n + j] = (h[i * n + j] - s) / l[j * n + j];
            }
        }
        true
    };
    let (mut lo, mut hi) = (
        0.0,
        (0..n).map(|i| h[i * n + i]).fold(f64::INFINITY, f64::min),
    );
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if positive_definite(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Whether the constraints tight at `z` (within 1e-7) have linearly independent rows,
/// i.e. the multipliers are unique and the active sets can be compared.
fn licq_holds(qp: &Qp, z: &[f64]) -> bool {
    let n = qp.n;
    let tight = |v: f64, lo: f64, hi: f64| (v - lo).abs() <= 1e-7 || (v - hi).abs() <= 1e-7;
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for k in 0..n {
        if tight(z[k], qp.lb[k], qp.ub[k]) {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            rows.push(e);
        }
    }
    for r in 0..qp.m {
        if tight(qp.row_value(r, z), qp.l[r], qp.u[r]) {
            rows.push(qp.a[r * n..(r + 1) * n].to_vec());
        }
    }
    // Modified Gram–Schmidt: a row that (nearly) vanishes is dependent.
    for mut v in rows {
        let norm0 = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        for b in &basis {
            let d: f64 = v.iter().zip(b).map(|(x, y)| x * y).sum();
            for (x, y) in v.iter_mut().zip(b) {
                *x -= d * y;
            }
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm <= 1e-6 * norm0 {
            return false;
        }
        basis.push(v.iter().map(|x| x / norm).collect());
    }
    true
}

/// One random condensed MPC problem (see `condensed_mpc_agrees`), compared with Clarabel.
fn condensed_mpc_case(
    horizon: usize,
    x0: [f64; 4],
    v_scale: f64,
    u_prev: [f64; 2],
    target: [f64; 2],
) {
    let mut mpc = CondensedMpc::new(horizon);
    let x = [x0[0], x0[1], v_scale * x0[2], v_scale * x0[3]];
    mpc.refresh(&x, &u_prev, &[target[0], target[1], 0.0, 0.0]);
    agree(&mpc.qp, true);
}

/// Found by `condensed_mpc_agrees`: u₁ at stage 6 sits on its bound 3 with multiplier
/// 6.9e-5. Ours has KKT residuals ~1e-14 and f = 133.71308164288510; Clarabel at 1e-10
/// stops with that bound 8.9e-5 away (f higher by 7.9e-9, complementarity 8.8e-5), at
/// 1e-12 6.3e-7 away, at 1e-14 1.4e-8 away with the same f. The z tolerance follows
/// from the objective gap (`z_determined_to`: μ = 0.030, so 7.2e-4 here).
#[test]
fn weakly_active_bound_near_clarabels_gap() {
    let (horizon, v_scale) = (7, 1.8716098641037555);
    let x0 = [
        0.6928235179896586,
        -0.9611432053319813,
        0.8065330902975381,
        -0.44580916804888837,
    ];
    let (u_prev, target) = (
        [-2.094249128905933, 2.2499606303741744],
        [0.0, -0.0808415004843974],
    );
    condensed_mpc_case(horizon, x0, v_scale, u_prev, target);
    // Who is right: Clarabel pushed to 1e-14 lands on our z.
    let mut mpc = CondensedMpc::new(horizon);
    let x = [x0[0], x0[1], v_scale * x0[2], v_scale * x0[3]];
    mpc.refresh(&x, &u_prev, &[target[0], target[1], 0.0, 0.0]);
    let ours = solve_checked(&mpc.qp);
    let (tight, status, _) = common::clarabel_with(&mpc.qp, 1e-14);
    assert_eq!(tight.status, RefStatus::Solved, "{status}");
    let dz = max_diff(ours.solution(), &tight.z);
    assert!(dz <= 1e-6, "Clarabel at 1e-14: |Δz| = {dz:e}");
}

/// Feasible by construction: bounds placed around a random point `z*`.
/// `mix` chooses the kinds of bounds: (interval, one-sided, equality, free) weights.
fn random_feasible(seed: u64, n: usize, m: usize, width: f64, eq_share: f64) -> Qp {
    let mut rng = Rng::new(seed);
    let h = random_hessian(&mut rng, n, 0.1);
    let f: Vec<f64> = (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect();
    let a = random_matrix(&mut rng, m, n, 0.5);
    let zs: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let place = |rng: &mut Rng, v: f64| -> (f64, f64) {
        let k = rng.unit();
        let (lo, hi) = (v - width * rng.unit(), v + width * rng.unit());
        if k < eq_share {
            (v, v)
        } else if k < eq_share + 0.5 * (1.0 - eq_share) {
            (lo, hi)
        } else if k < eq_share + 0.7 * (1.0 - eq_share) {
            (lo, INF)
        } else if k < eq_share + 0.9 * (1.0 - eq_share) {
            (-INF, hi)
        } else {
            (-INF, INF)
        }
    };
    let (lb, ub): (Vec<f64>, Vec<f64>) = zs.iter().map(|&v| place(&mut rng, v)).unzip();
    let az: Vec<f64> = (0..m)
        .map(|r| (0..n).map(|c| a[r * n + c] * zs[c]).sum())
        .collect();
    let (l, u): (Vec<f64>, Vec<f64>) = az.iter().map(|&v| place(&mut rng, v)).unzip();
    Qp {
        n,
        m,
        h,
        f,
        a,
        l,
        u,
        lb,
        ub,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, .. ProptestConfig::default() })]

    /// Mixed bounds around a feasible point: some active, some not, a few equalities.
    #[test]
    fn random_qps_agree(seed in any::<u64>(), n in 2usize..14, m in 0usize..16) {
        let qp = random_feasible(seed, n, m, 1.0, 0.05);
        agree(&qp, true);
    }

    /// Wide bounds around the unconstrained minimiser: nothing active, z = −H⁻¹f.
    #[test]
    fn inactive_constraints(seed in any::<u64>(), n in 2usize..12, m in 0usize..10) {
        let mut qp = random_feasible(seed, n, m, 1.0, 0.0);
        let zu = {
            let s = Solver::new(
                Qp { m: 0, a: vec![], l: vec![], u: vec![], lb: vec![-INF; n], ub: vec![INF; n], ..qp.clone() }.dense(),
                settings(),
            ).unwrap();
            let mut s = s;
            s.solve();
            s.solution().to_vec()
        };
        for k in 0..n {
            qp.lb[k] = zu[k] - 1.0;
            qp.ub[k] = zu[k] + 1.0;
        }
        for r in 0..m {
            let v = qp.row_value(r, &zu);
            qp.l[r] = v - 1.0;
            qp.u[r] = v + 1.0;
        }
        let s = solve_checked(&qp);
        prop_assert_eq!(s.info().working_set_size, 0);
        prop_assert!(max_diff(s.solution(), &zu) < 1e-10);
        agree(&qp, true);
    }

    /// A tight box far from the unconstrained minimiser: most bounds saturate.
    #[test]
    fn saturated_bounds(seed in any::<u64>(), n in 2usize..12, m in 0usize..6) {
        let mut qp = random_feasible(seed, n, m, 2.0, 0.0);
        let mut rng = Rng::new(seed ^ 0xABCD);
        for k in 0..n {
            qp.f[k] = 50.0 * if rng.unit() < 0.5 { 1.0 } else { -1.0 };
            qp.lb[k] = -0.1;
            qp.ub[k] = 0.1;
        }
        for r in 0..m {
            qp.l[r] = -INF;
            qp.u[r] = INF;
        }
        let s = solve_checked(&qp);
        prop_assert!(s.info().working_set_size >= n / 2);
        agree(&qp, true);
    }

    /// Many equality rows (l = u) and equality bounds.
    #[test]
    fn equality_constrained(seed in any::<u64>(), n in 3usize..14, m in 1usize..10) {
        let m = m.min(n - 1);
        let qp = random_feasible(seed, n, m, 0.5, 0.6);
        agree(&qp, true);
    }

    /// Degenerate: duplicated rows, a row that is the sum of two others with matching
    /// bounds (so all three can be active at once), and exact ties (H = I, symmetric f).
    #[test]
    fn degenerate(seed in any::<u64>(), n in 3usize..10, m in 2usize..8) {
        let mut qp = random_feasible(seed, n, m, 0.3, 0.1);
        let mut rng = Rng::new(seed ^ 0x1234);
        // Duplicate every row, and add r0 + r1 with bounds u0 + u1 / l0 + l1.
        let (a0, l0, u0) = (qp.a.clone(), qp.l.clone(), qp.u.clone());
        qp.a.extend_from_slice(&a0);
        qp.l.extend_from_slice(&l0);
        qp.u.extend_from_slice(&u0);
        let sum: Vec<f64> = (0..n).map(|c| a0[c] + a0[n + c]).collect();
        qp.a.extend_from_slice(&sum);
        qp.l.push(l0[0] + l0[1]);
        qp.u.push(u0[0] + u0[1]);
        qp.m = 2 * m + 1;
        // Push the minimiser hard against the rows.
        for v in qp.f.iter_mut() {
            *v *= 1.0 + 10.0 * rng.unit();
        }
        agree(&qp, false);
    }

    /// Exact ties: H = I, f = −c·1, one budget row Σz ≤ 1 and a symmetric box.
    #[test]
    fn symmetric_ties(n in 2usize..10, c in 0.5f64..5.0) {
        let mut h = vec![0.0; n * n];
        for i in 0..n { h[i * n + i] = 1.0; }
        let qp = Qp {
            n, m: 2, h, f: vec![-c; n],
            a: [vec![1.0; n], vec![1.0; n]].concat(),
            l: vec![-INF, -INF], u: vec![1.0, 1.0],
            lb: vec![-1.0; n], ub: vec![1.0 / n as f64; n],
        };
        agree(&qp, false);
    }

    /// Infeasible: rows r0, r1 and r0 + r1 with u(r0 + r1) < l0 + l1; reported infeasible
    /// by both solvers, never solved.
    #[test]
    fn infeasible_is_reported(seed in any::<u64>(), n in 2usize..10, m in 2usize..8, gap in 0.01f64..1.0) {
        let mut qp = random_feasible(seed, n, m, 0.5, 0.0);
        let l0 = if qp.l[0].is_finite() { qp.l[0] } else { qp.u[0].min(0.0) - 1.0 };
        let l1 = if qp.l[1].is_finite() { qp.l[1] } else { qp.u[1].min(0.0) - 1.0 };
        qp.l[0] = l0;
        qp.l[1] = l1;
        qp.u[0] = qp.u[0].max(l0);
        qp.u[1] = qp.u[1].max(l1);
        let sum: Vec<f64> = (0..n).map(|c| qp.a[c] + qp.a[n + c]).collect();
        qp.a.extend_from_slice(&sum);
        qp.l.push(-INF);
        qp.u.push(l0 + l1 - gap);
        qp.m += 1;
        let mut s = Solver::new(qp.dense(), settings()).unwrap();
        let info = s.solve();
        prop_assert_eq!(info.status, SolverStatus::PrimalInfeasible, "{:?}", info);
        prop_assert_eq!(clarabel(&qp).status, RefStatus::Infeasible);
        // The next solve starts cold (failure) and is again infeasible, not solved.
        prop_assert_eq!(s.solve().status, SolverStatus::PrimalInfeasible);
    }

    /// Hot start from the optimal working set: same answer in at most one iteration.
    /// Hot start from a random (wrong) working set: same answer.
    #[test]
    fn hot_starts_agree_with_cold(seed in any::<u64>(), n in 2usize..14, m in 0usize..16) {
        let qp = random_feasible(seed, n, m, 1.0, 0.05);
        let cold = solve_checked(&qp);
        let (bw, rw) = (cold.bound_working_set().to_vec(), cold.row_working_set().to_vec());
        let mut hot = Solver::new(qp.dense(), settings()).unwrap();
        hot.set_working_set(&bw, &rw).unwrap();
        let info = hot.solve();
        prop_assert_eq!(info.status, SolverStatus::Solved);
        prop_assert!(info.iterations <= 1, "{:?}", info);
        prop_assert!(max_diff(hot.solution(), cold.solution()) < 1e-9);

        let mut rng = Rng::new(seed ^ 0x5555);
        let pick = |rng: &mut Rng| match rng.below(3) {
            0 => ActiveState::Inactive,
            1 => ActiveState::Lower,
            _ => ActiveState::Upper,
        };
        let wb: Vec<ActiveState> = (0..n).map(|_| pick(&mut rng)).collect();
        let wr: Vec<ActiveState> = (0..m).map(|_| pick(&mut rng)).collect();
        let mut wrong = Solver::new(qp.dense(), settings()).unwrap();
        wrong.set_working_set(&wb, &wr).unwrap();
        let info = wrong.solve();
        prop_assert_eq!(info.status, SolverStatus::Solved);
        let scale = 1.0 + max_abs(cold.solution());
        prop_assert!(max_diff(wrong.solution(), cold.solution()) < 1e-8 * scale);

        // Random dual values as the warm start (signs pick the working set).
        let yb: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let yr: Vec<f64> = (0..m).map(|_| rng.uniform(-2.0, 2.0)).collect();
        wrong.set_working_set_from_duals(&yb, &yr, 0.5).unwrap();
        let info = wrong.solve();
        prop_assert_eq!(info.status, SolverStatus::Solved);
        prop_assert!(max_diff(wrong.solution(), cold.solution()) < 1e-8 * scale);
    }

    /// Random condensed MPC problems of RRBot shape: random state, last input and
    /// setpoint — inactive, saturated and slack-active cases all occur.
    #[test]
    fn condensed_mpc_agrees(
        horizon in 2usize..12,
        x0 in prop::array::uniform4(-1.0f64..1.0),
        v_scale in 0.0f64..3.0,
        u_prev in prop::array::uniform2(-3.0f64..3.0),
        target in prop::array::uniform2(-1.4f64..1.4),
    ) {
        condensed_mpc_case(horizon, x0, v_scale, u_prev, target);
    }

    /// A position beyond its hard bound cannot be recovered in one step with |u| ≤ 3:
    /// both solvers report infeasibility.
    #[test]
    fn infeasible_mpc_is_reported(horizon in 2usize..10, excess in 0.05f64..0.5, joint in 0usize..2) {
        let mut mpc = CondensedMpc::with_limits(horizon, Limits::default());
        let mut x = [0.0; NX];
        x[joint] = mpc.limits.q_max + excess;
        mpc.refresh(&x, &[0.0; NU], &[0.0; NX]);
        let mut s = Solver::new(mpc.qp.dense(), settings()).unwrap();
        prop_assert_eq!(s.solve().status, SolverStatus::PrimalInfeasible);
        prop_assert_eq!(clarabel(&mpc.qp).status, RefStatus::Infeasible);
    }
}
