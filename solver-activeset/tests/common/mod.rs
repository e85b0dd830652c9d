//! Test fixtures shared by the integration tests and the benches: a plain QP
//! container, the Clarabel reference solve, and a condensed MPC problem generator.
#![allow(dead_code, clippy::needless_range_loop, clippy::type_complexity)]

pub mod mpc;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus as ClStatus, SupportedConeT,
};
use solver_activeset::DenseQp;

/// Plain QP data: `min ½zᵀHz + fᵀz, l ≤ Az ≤ u, lb ≤ z ≤ ub` (`A` row-major).
#[derive(Debug, Clone)]
pub struct Qp {
    pub n: usize,
    pub m: usize,
    pub h: Vec<f64>,
    pub f: Vec<f64>,
    pub a: Vec<f64>,
    pub l: Vec<f64>,
    pub u: Vec<f64>,
    pub lb: Vec<f64>,
    pub ub: Vec<f64>,
}

impl Qp {
    pub fn dense(&self) -> DenseQp {
        DenseQp::new(
            self.h.clone(),
            self.f.clone(),
            self.a.clone(),
            self.l.clone(),
            self.u.clone(),
            self.lb.clone(),
            self.ub.clone(),
        )
        .expect("fixture data is valid")
    }

    pub fn objective(&self, z: &[f64]) -> f64 {
        let n = self.n;
        let mut s = 0.0;
        for i in 0..n {
            let hz: f64 = (0..n).map(|j| self.h[i * n + j] * z[j]).sum();
            s += 0.5 * z[i] * hz + self.f[i] * z[i];
        }
        s
    }

    pub fn row_value(&self, i: usize, z: &[f64]) -> f64 {
        (0..self.n).map(|j| self.a[i * self.n + j] * z[j]).sum()
    }

    /// Largest violation of any bound or row at `z`.
    pub fn violation(&self, z: &[f64]) -> f64 {
        let mut v: f64 = 0.0;
        for k in 0..self.n {
            v = v.max(self.lb[k] - z[k]).max(z[k] - self.ub[k]);
        }
        for i in 0..self.m {
            let r = self.row_value(i, z);
            v = v.max(self.l[i] - r).max(r - self.u[i]);
        }
        v
    }
}

/// How Clarabel ended, reduced to what the tests compare.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RefStatus {
    Solved,
    Infeasible,
    Other,
}

/// Clarabel's answer with duals mapped to the OSQP sign convention.
#[derive(Debug, Clone)]
pub struct Reference {
    pub status: RefStatus,
    pub z: Vec<f64>,
    pub objective: f64,
    pub y_bound: Vec<f64>,
    pub y_row: Vec<f64>,
}

/// A conic row: coefficients as (col, val), rhs, which: (is_bound, index, sign).
type ConicRow = (Vec<(usize, f64)>, f64, (bool, usize, f64));

/// The bounds and rows of `qp` as (equality, `≤`) rows, variable bounds first.
fn conic_rows(qp: &Qp) -> (Vec<ConicRow>, Vec<ConicRow>) {
    let n = qp.n;
    let mut eq: Vec<ConicRow> = Vec::new();
    let mut ineq: Vec<ConicRow> = Vec::new();
    let dense_row = |i: usize| -> Vec<(usize, f64)> {
        (0..n)
            .filter_map(|j| {
                let v = qp.a[i * n + j];
                (v != 0.0).then_some((j, v))
            })
            .collect()
    };
    for k in 0..n {
        let (lo, hi) = (qp.lb[k], qp.ub[k]);
        if lo == hi {
            eq.push((vec![(k, 1.0)], hi, (true, k, 1.0)));
            continue;
        }
        if hi.is_finite() {
            ineq.push((vec![(k, 1.0)], hi, (true, k, 1.0)));
        }
        if lo.is_finite() {
            ineq.push((vec![(k, -1.0)], -lo, (true, k, -1.0)));
        }
    }
    for i in 0..qp.m {
        let (lo, hi) = (qp.l[i], qp.u[i]);
        let row = dense_row(i);
        if lo == hi {
            eq.push((row, hi, (false, i, 1.0)));
            continue;
        }
        if hi.is_finite() {
            ineq.push((row.clone(), hi, (false, i, 1.0)));
        }
        if lo.is_finite() {
            let neg = row.iter().map(|&(j, v)| (j, -v)).collect();
            ineq.push((neg, -lo, (false, i, -1.0)));
        }
    }
    (eq, ineq)
}

/// Upper triangle of `qp.h` as Clarabel's `P`.
fn upper_triangle(qp: &Qp) -> CscMatrix<f64> {
    let n = qp.n;
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..=j {
            let v = qp.h[i * n + j];
            if v != 0.0 {
                pi.push(i);
                pj.push(j);
                pv.push(v);
            }
        }
    }
    CscMatrix::new_from_triplets(n, n, pi, pj, pv)
}

/// Solves `qp` with Clarabel: equalities as a zero cone, every finite one-sided bound
/// as a row of a nonnegative cone (`a z ≤ u` → `a z + s = u`; `a z ≥ l` → `−a z + s = −l`),
/// infinite bounds dropped. Tight tolerances (1e-10) so that the comparison measures
/// the active-set solver, not the interior point's stopping rule; Clarabel's gap test
/// is relative (`gap ≤ tol·max(1, |f|)`), so the absolute gap scales with the objective.
pub fn clarabel(qp: &Qp) -> Reference {
    clarabel_with(qp, 1e-10).0
}

/// Clarabel at gap and feasibility tolerance `tol`; also returns its raw status and iterations.
pub fn clarabel_with(qp: &Qp, tol: f64) -> (Reference, String, u32) {
    let n = qp.n;
    let (eq, ineq) = conic_rows(qp);
    let rows: Vec<_> = eq.iter().chain(ineq.iter()).collect();
    let (mut ri, mut ci, mut vv) = (Vec::new(), Vec::new(), Vec::new());
    for (r, (coef, _, _)) in rows.iter().enumerate() {
        for &(j, v) in coef {
            ri.push(r);
            ci.push(j);
            vv.push(v);
        }
    }
    let a = CscMatrix::new_from_triplets(rows.len(), n, ri, ci, vv);
    let b: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let p = upper_triangle(qp);
    let mut cones = Vec::new();
    if !eq.is_empty() {
        cones.push(SupportedConeT::ZeroConeT(eq.len()));
    }
    if !ineq.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(ineq.len()));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(tol)
        .tol_gap_rel(tol)
        .tol_feas(tol)
        .max_iter(500)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&p, &qp.f, &a, &b, &cones, settings).unwrap();
    solver.solve();
    let sol = &solver.solution;
    let status = match sol.status {
        ClStatus::Solved | ClStatus::AlmostSolved => RefStatus::Solved,
        ClStatus::PrimalInfeasible | ClStatus::AlmostPrimalInfeasible => RefStatus::Infeasible,
        _ => RefStatus::Other,
    };
    let mut y_bound = vec![0.0; n];
    let mut y_row = vec![0.0; qp.m];
    for (r, (_, _, (is_bound, idx, sign))) in rows.iter().enumerate() {
        let y = sign * sol.z[r];
        if *is_bound {
            y_bound[*idx] += y;
        } else {
            y_row[*idx] += y;
        }
    }
    let raw = format!("{:?}", sol.status);
    let reference = Reference {
        status,
        z: sol.x.clone(),
        objective: sol.obj_val,
        y_bound,
        y_row,
    };
    (reference, raw, sol.iterations)
}

impl Qp {
    /// Dense copy of a framework QP (P upper-triangle CSC → full symmetric).
    pub fn from_problem(p: &mpc_traits::qp::QpProblem) -> Self {
        let (n, m) = (p.n(), p.m());
        let mut h = vec![0.0; n * n];
        for c in 0..n {
            for k in p.p.colptr[c]..p.p.colptr[c + 1] {
                let r = p.p.rowval[k];
                h[r * n + c] = p.p.nzval[k];
                h[c * n + r] = p.p.nzval[k];
            }
        }
        let mut a = vec![0.0; m * n];
        for c in 0..n {
            for k in p.a.colptr[c]..p.a.colptr[c + 1] {
                a[p.a.rowval[k] * n + c] = p.a.nzval[k];
            }
        }
        Self {
            n,
            m,
            h,
            f: p.q.clone(),
            a,
            l: p.l.clone(),
            u: p.u.clone(),
            lb: p.lb.clone(),
            ub: p.ub.clone(),
        }
    }

    /// KKT residuals of `(z, y_bound, y_row)` in the OSQP sign convention:
    /// `(primal violation, ‖Hz + f + Aᵀy + y_b‖∞, complementarity, worst wrong-signed dual)`.
    pub fn kkt(&self, z: &[f64], yb: &[f64], yr: &[f64]) -> (f64, f64, f64, f64) {
        let n = self.n;
        let mut stat: f64 = 0.0;
        for i in 0..n {
            let mut g = self.f[i] + yb[i];
            for j in 0..n {
                g += self.h[i * n + j] * z[j];
            }
            for r in 0..self.m {
                g += self.a[r * n + i] * yr[r];
            }
            stat = stat.max(g.abs());
        }
        let mut comp: f64 = 0.0;
        let mut sign: f64 = 0.0;
        // y > 0 needs v at hi, y < 0 needs v at lo: report min(|y|, distance to that side),
        // and a multiplier on an infinite side as a sign error.
        let mut check = |v: f64, lo: f64, hi: f64, y: f64| {
            let side = if y > 0.0 { hi } else { lo };
            if y == 0.0 {
                return;
            }
            if side.is_finite() {
                comp = comp.max(y.abs().min((v - side).abs()));
            } else {
                sign = sign.max(y.abs());
            }
        };
        for k in 0..n {
            check(z[k], self.lb[k], self.ub[k], yb[k]);
        }
        for r in 0..self.m {
            check(self.row_value(r, z), self.l[r], self.u[r], yr[r]);
        }
        (self.violation(z), stat, comp, sign)
    }
}

/// Deterministic random numbers for fixture generation: the workspace's SplitMix64.
pub use mpc_traits::conformance::SplitMix64 as Rng;

/// Random SPD `H = BᵀB + μI` (n × n) and a dense `m × n` matrix with ≈ `density` non-zeros.
pub fn random_hessian(rng: &mut Rng, n: usize, mu: f64) -> Vec<f64> {
    let b: Vec<f64> = (0..n * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            let s: f64 = (0..n).map(|k| b[k * n + i] * b[k * n + j]).sum();
            h[i * n + j] = s + if i == j { mu } else { 0.0 };
        }
    }
    h
}

pub fn random_matrix(rng: &mut Rng, m: usize, n: usize, density: f64) -> Vec<f64> {
    let mut a = vec![0.0; m * n];
    for r in 0..m {
        for c in 0..n {
            if rng.unit() < density {
                a[r * n + c] = rng.uniform(-1.0, 1.0);
            }
        }
        let c = rng.below(n);
        if a[r * n + c] == 0.0 {
            a[r * n + c] = 1.0;
        }
    }
    a
}

impl Qp {
    /// The framework form of this QP (CSC with the non-zero pattern, `P` upper triangle).
    pub fn to_problem(&self) -> mpc_traits::qp::QpProblem {
        use mpc_traits::qp::CscMatrix;
        let n = self.n;
        let h = &self.h;
        let a = &self.a;
        mpc_traits::qp::QpProblem {
            p: CscMatrix::from_fn_pattern(
                n,
                n,
                |r, c| r <= c && h[r * n + c] != 0.0,
                |r, c| h[r * n + c],
            ),
            q: self.f.clone(),
            a: CscMatrix::from_fn_pattern(
                self.m,
                n,
                |r, c| a[r * n + c] != 0.0,
                |r, c| a[r * n + c],
            ),
            l: self.l.clone(),
            u: self.u.clone(),
            lb: self.lb.clone(),
            ub: self.ub.clone(),
        }
    }
}
