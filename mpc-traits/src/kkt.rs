//! KKT residuals of a primal-dual point, in the sign convention of [`crate::qp`].
//!
//! For `min ½ zᵀPz + qᵀz  s.t.  lb ≤ z ≤ ub,  l ≤ Az ≤ u` with duals `y_b` (bounds) and `y`
//! (rows), a point is optimal when
//!
//! ```text
//! primal:        lb ≤ z ≤ ub,  l ≤ Az ≤ u
//! stationarity:  P z + q + Aᵀ y + y_b = 0
//! sign and complementarity, per constraint with value v = a_iᵀz (or z_j) and dual y_i:
//!                y_i > 0  only if  v = u_i  (so u_i is finite),
//!                y_i < 0  only if  v = l_i  (so l_i is finite)
//! ```
//!
//! [`QpProblem::kkt_residuals`] measures each condition with an ∞-norm, with absolute (unscaled)
//! values: backends use it to report comparable residuals, tests use it to check a backend's
//! duals really follow the convention.

use crate::qp::QpProblem;

/// How far a point is from satisfying the KKT conditions (all ∞-norms, unscaled).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KktResiduals {
    /// Largest bound or row violation, `max(l − Az, Az − u, lb − z, z − ub, 0)`.
    pub primal: f64,
    /// `‖P z + q + Aᵀ y + y_b‖∞`.
    pub dual: f64,
    /// Largest `|y⁺ (u − v)| + |y⁻ (v − l)|` over all constraints, with `v` the constraint value;
    /// `+∞` when a dual has a sign whose bound is infinite (the convention is violated).
    pub complementarity: f64,
    /// `½ zᵀPz + qᵀz`.
    pub objective: f64,
}

/// Work vectors for [`QpProblem::kkt_residuals_with`], so repeated evaluation does not allocate.
#[derive(Debug, Clone, Default)]
pub struct KktScratch {
    az: Vec<f64>,
    grad: Vec<f64>,
}

impl KktScratch {
    /// Scratch sized for `n` variables and `m` rows.
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            az: vec![0.0; m],
            grad: vec![0.0; n],
        }
    }
}

impl QpProblem {
    /// KKT residuals of `(z, y_bounds, y_rows)`; allocates its work vectors (see
    /// [`QpProblem::kkt_residuals_with`] for the allocation-free form).
    ///
    /// # Panics
    /// If a slice length does not match the problem (n, n, m).
    pub fn kkt_residuals(&self, z: &[f64], y_bounds: &[f64], y_rows: &[f64]) -> KktResiduals {
        let mut scratch = KktScratch::new(self.n(), self.m());
        self.kkt_residuals_with(z, y_bounds, y_rows, &mut scratch)
    }

    /// KKT residuals of `(z, y_bounds, y_rows)` using caller-provided work vectors (resized
    /// only if they are too small).
    ///
    /// # Panics
    /// If a slice length does not match the problem (n, n, m).
    pub fn kkt_residuals_with(
        &self,
        z: &[f64],
        y_bounds: &[f64],
        y_rows: &[f64],
        scratch: &mut KktScratch,
    ) -> KktResiduals {
        let (n, m) = (self.n(), self.m());
        assert!(
            z.len() == n && y_bounds.len() == n && y_rows.len() == m,
            "kkt_residuals: expected lengths (n, n, m) = ({n}, {n}, {m}), got ({}, {}, {})",
            z.len(),
            y_bounds.len(),
            y_rows.len()
        );
        scratch.az.resize(m, 0.0);
        scratch.grad.resize(n, 0.0);
        let az = &mut scratch.az[..m];
        let grad = &mut scratch.grad[..n];

        // grad = P z with P symmetric, stored as its upper triangle.
        grad.fill(0.0);
        for c in 0..n {
            for k in self.p.colptr[c]..self.p.colptr[c + 1] {
                let (r, v) = (self.p.rowval[k], self.p.nzval[k]);
                grad[r] += v * z[c];
                if r != c {
                    grad[c] += v * z[r];
                }
            }
        }
        let mut objective = 0.0;
        for j in 0..n {
            objective += 0.5 * z[j] * grad[j] + self.q[j] * z[j];
        }
        // grad += q + y_b + Aᵀ y; az = A z.
        az.fill(0.0);
        for c in 0..n {
            grad[c] += self.q[c] + y_bounds[c];
            for k in self.a.colptr[c]..self.a.colptr[c + 1] {
                let (r, v) = (self.a.rowval[k], self.a.nzval[k]);
                grad[c] += v * y_rows[r];
                az[r] += v * z[c];
            }
        }
        let dual = grad.iter().fold(0.0_f64, |acc, g| acc.max(g.abs()));

        let mut primal = 0.0_f64;
        let mut complementarity = 0.0_f64;
        let mut visit = |v: f64, lo: f64, hi: f64, y: f64| {
            primal = primal.max(lo - v).max(v - hi);
            let c = if y > 0.0 {
                y * (hi - v).abs()
            } else if y < 0.0 {
                -y * (v - lo).abs()
            } else {
                0.0
            };
            complementarity = complementarity.max(c);
        };
        for j in 0..n {
            visit(z[j], self.lb[j], self.ub[j], y_bounds[j]);
        }
        for i in 0..m {
            visit(az[i], self.l[i], self.u[i], y_rows[i]);
        }
        KktResiduals {
            primal,
            dual,
            complementarity,
            objective,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::qp::{CscMatrix, QpProblem};

    /// min ½(z0² + z1²) − z0 − z1  s.t. z0 ≤ 0.5, z0 + z1 = 1: optimum z = (0.5, 0.5).
    fn problem() -> QpProblem {
        QpProblem {
            p: CscMatrix::from_fn_pattern(2, 2, |r, c| r == c, |_, _| 1.0),
            q: vec![-1.0, -1.0],
            a: CscMatrix::from_fn_pattern(1, 2, |_, _| true, |_, _| 1.0),
            l: vec![1.0],
            u: vec![1.0],
            lb: vec![f64::NEG_INFINITY; 2],
            ub: vec![0.5, f64::INFINITY],
        }
    }

    #[test]
    fn optimal_point_has_zero_residuals() {
        // Stationarity: z1 − 1 + y = 0 → y = 0.5; z0 − 1 + y + yb0 = 0 → yb0 = 0 (degenerate).
        let r = problem().kkt_residuals(&[0.5, 0.5], &[0.0, 0.0], &[0.5]);
        assert!(r.primal < 1e-15 && r.dual < 1e-15 && r.complementarity < 1e-15);
        assert!((r.objective - (0.25 - 1.0)).abs() < 1e-15);
    }

    #[test]
    fn wrong_sign_is_detected() {
        // A positive dual on a variable whose upper bound is infinite breaks the convention.
        let r = problem().kkt_residuals(&[0.5, 0.5], &[0.0, 1.0], &[0.5]);
        assert_eq!(r.complementarity, f64::INFINITY);
        assert!(r.dual > 0.5);
    }
}
