//! The discrete algebraic Riccati equation, for the terminal weight.
//!
//! Solves `P = Q + AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA` by the structure-preserving doubling
//! algorithm (Chu, Fan, Lin 2005): with `G₀ = B R⁻¹ Bᵀ`, `H₀ = Q`, `A₀ = A`,
//!
//! ```text
//! W_k     = (I + G_k H_k)⁻¹
//! A_{k+1} = A_k W_k A_k
//! G_{k+1} = G_k + A_k W_k G_k A_kᵀ
//! H_{k+1} = H_k + A_kᵀ H_k W_k A_k
//! ```
//!
//! `H_k → P` quadratically when `(A, B)` is stabilisable and `(A, Q^{½})` detectable. Plain
//! Riccati iteration would need thousands of steps for a fast-sampled unstable plant (the
//! upright RRBot at dt = 0.01); doubling needs a few dozen. The result is checked against the
//! equation itself before it is returned.

use nalgebra::DMatrix;

/// Why the DARE could not be solved.
#[derive(Debug, Clone, PartialEq)]
pub enum DareError {
    /// `R` is not positive definite.
    SingularR,
    /// The iteration did not converge (unstabilisable pair, or badly conditioned).
    NoConvergence {
        /// Relative residual of the last iterate.
        residual: f64,
    },
}

impl std::fmt::Display for DareError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DareError::SingularR => write!(f, "the DARE needs R positive definite (all R_diag > 0)"),
            DareError::NoConvergence { residual } => write!(
                f,
                "the DARE did not converge (relative residual {residual:.2e}): is (A, B) stabilisable?"
            ),
        }
    }
}

/// Relative residual `‖Q + AᵀPA − AᵀPB(R+BᵀPB)⁻¹BᵀPA − P‖ / ‖P‖` (Frobenius norms);
/// `∞` when `R + BᵀPB` is singular. Allocates; `O(n³ + m³ + n²m)` for `A` `n × n`, `B`
/// `n × m`. Panics if the shapes do not match.
pub fn dare_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let btp = b.transpose() * p;
    let s = r + &btp * b;
    let Some(s_inv) = s.try_inverse() else {
        return f64::INFINITY;
    };
    let atp = a.transpose() * p;
    let rhs = q + &atp * a - &atp * b * s_inv * &btp * a;
    (rhs - p).norm() / p.norm().max(1e-300)
}

/// Solves the DARE for `(A, B, Q, R)` (`A` `n × n`, `B` `n × m`, `Q` `n × n`, `R` `m × m`)
/// and returns `P` (`n × n`, symmetric). Refuses an `R` without a Cholesky factor
/// ([`DareError::SingularR`]) and an iterate that does not satisfy the equation to a relative
/// residual of `1e-8` ([`DareError::NoConvergence`]: `(A, B)` not stabilisable, or badly
/// conditioned). Cost: at most 200 doubling steps of `O(n³)` each (a few dozen in practice)
/// and `O(m³ + n·m·(n + m))` for `B R⁻¹ Bᵀ`; allocates (configure time). Panics if the
/// shapes do not match.
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, DareError> {
    let n = a.nrows();
    let r_inv = r.clone().cholesky().ok_or(DareError::SingularR)?.inverse();
    let mut ak = a.clone();
    let mut gk = b * r_inv * b.transpose();
    let mut hk = q.clone();
    let eye = DMatrix::<f64>::identity(n, n);
    for _ in 0..200 {
        let Some(w) = (&eye + &gk * &hk).try_inverse() else {
            break;
        };
        let aw = &ak * &w;
        let a_next = &aw * &ak;
        let g_next = &gk + &aw * &gk * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &w * &ak;
        let change = (&h_next - &hk).norm() / h_next.norm().max(1e-300);
        ak = a_next;
        gk = (&g_next + g_next.transpose()) * 0.5;
        hk = (&h_next + h_next.transpose()) * 0.5;
        if change < 1e-13 {
            break;
        }
    }
    let residual = dare_residual(a, b, q, r, &hk);
    if residual.is_finite() && residual < 1e-8 {
        Ok(hk)
    } else {
        Err(DareError::NoConvergence { residual })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    #[test]
    fn scalar_dare_matches_the_closed_form() {
        // x+ = a x + b u: p = q + a²p − a²b²p²/(r + b²p) ⇒ b²p² + (r − a²r − qb²)p − qr = 0.
        let (a, b, q, r) = (1.2_f64, 0.5_f64, 2.0_f64, 0.3_f64);
        let (qa, qb, qc) = (b * b, r - a * a * r - q * b * b, -q * r);
        let p_exact = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        let p = solve_dare(&dmatrix![a], &dmatrix![b], &dmatrix![q], &dmatrix![r]).unwrap();
        assert!((p[(0, 0)] - p_exact).abs() < 1e-10 * p_exact);
    }

    #[test]
    fn fast_sampled_unstable_plant_converges() {
        // Inverted pendulum, dt = 0.01.
        let dt = 0.01;
        let a = dmatrix![1.0, dt; 20.0 * dt, 1.0 - 0.7 * dt];
        let b = dmatrix![0.0; dt];
        let p = solve_dare(
            &a,
            &b,
            &DMatrix::from_diagonal(&nalgebra::dvector![100.0, 1.0]),
            &dmatrix![0.1],
        )
        .unwrap();
        assert!(
            dare_residual(
                &a,
                &b,
                &DMatrix::from_diagonal(&nalgebra::dvector![100.0, 1.0]),
                &dmatrix![0.1],
                &p
            ) < 1e-9
        );
        assert!(p.symmetric_eigenvalues().min() > 0.0);
    }

    #[test]
    fn unstabilisable_pair_is_an_error() {
        // An unstable mode the input cannot reach.
        let a = dmatrix![2.0, 0.0; 0.0, 0.5];
        let b = dmatrix![0.0; 1.0];
        let e = solve_dare(&a, &b, &DMatrix::identity(2, 2), &dmatrix![1.0]);
        assert!(matches!(e, Err(DareError::NoConvergence { .. })));
    }
}
