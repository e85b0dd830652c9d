//! In-place Cholesky factorisation and solves on preallocated storage.
//!
//! nalgebra's `Cholesky` takes its matrix by value and drops it on failure; the mass matrix
//! lives in a reused workspace, so this small in-place version keeps the storage whatever
//! happens and never allocates.

use crate::error::DynamicsError;
use nalgebra::DMatrix;

/// Overwrites the lower triangle of the symmetric positive-definite `m` with `L`, where
/// `m = L Lᵀ`. The strict upper triangle is left as it was and never read afterwards.
pub(crate) fn factor_in_place(m: &mut DMatrix<f64>) -> Result<(), DynamicsError> {
    let n = m.nrows();
    for j in 0..n {
        let mut d = m[(j, j)];
        for k in 0..j {
            d -= m[(j, k)] * m[(j, k)];
        }
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return Err(DynamicsError::MassMatrixNotPositiveDefinite { pivot: j, value: d });
        }
        let ljj = d.sqrt();
        m[(j, j)] = ljj;
        for i in (j + 1)..n {
            let mut s = m[(i, j)];
            for k in 0..j {
                s -= m[(i, k)] * m[(j, k)];
            }
            m[(i, j)] = s / ljj;
        }
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` in place (`b` becomes `x`), with `L` from [`factor_in_place`].
pub(crate) fn solve_in_place(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{dmatrix, DVector};

    #[test]
    fn solves_a_spd_system() {
        let a = dmatrix![4.0, 1.0, 0.5; 1.0, 3.0, 0.2; 0.5, 0.2, 2.0];
        let x = DVector::from_vec(vec![0.3, -1.2, 2.0]);
        let mut b = (&a * &x).as_slice().to_vec();
        let mut l = a.clone();
        factor_in_place(&mut l).unwrap();
        solve_in_place(&l, &mut b);
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-14);
        }
    }

    #[test]
    fn rejects_indefinite_and_nan() {
        let mut a = dmatrix![1.0, 2.0; 2.0, 1.0];
        assert!(matches!(
            factor_in_place(&mut a),
            Err(DynamicsError::MassMatrixNotPositiveDefinite { pivot: 1, .. })
        ));
        let mut a = dmatrix![f64::NAN, 0.0; 0.0, 1.0];
        assert!(factor_in_place(&mut a).is_err());
    }
}
