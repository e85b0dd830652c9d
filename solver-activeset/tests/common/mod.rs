//! Test fixtures shared by the integration tests and the benches: a plain QP
//! container, the Clarabel reference solve, and a condensed MPC problem generator.
#![allow(dead_code)]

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

/// Solves `qp` with Clarabel: equalities as a zero cone, every finite one-sided bound
/// as a row of a nonnegative cone (`a z ≤ u` → `a z + s = u`; `a z ≥ l` → `−a z + s = −l`),
/// infinite bounds dropped. Tight tolerances (1e-10) so that the comparison measures
/// the active-set solver, not the interior point's stopping rule.
pub fn clarabel(qp: &Qp) -> Reference {
    let n = qp.n;
    // (coefficients of the row as (col, val), rhs, which: (is_bound, index, sign))
    let mut eq: Vec<(Vec<(usize, f64)>, f64, (bool, usize, f64))> = Vec::new();
    let mut ineq: Vec<(Vec<(usize, f64)>, f64, (bool, usize, f64))> = Vec::new();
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
    let p = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
    let mut cones = Vec::new();
    if !eq.is_empty() {
        cones.push(SupportedConeT::ZeroConeT(eq.len()));
    }
    if !ineq.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(ineq.len()));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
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
    Reference {
        status,
        z: sol.x.clone(),
        objective: sol.obj_val,
        y_bound,
        y_row,
    }
}
