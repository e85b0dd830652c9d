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

/// Solves `L Lᵀ X = B` in place for every column of `b` (`B` becomes `X`): the same
/// operations, in the same order, as [`solve_in_place`] per column, but row by row across
/// all columns — the columns' substitutions are independent, so their divisions and
/// dependent subtractions overlap instead of each column waiting on its own (one column
/// at a time is latency-bound).
pub(crate) fn solve_columns_in_place(l: &DMatrix<f64>, b: &mut DMatrix<f64>) {
    solve_columns(l, b, false);
}

/// `out = (L Lᵀ)⁻¹`, by [`solve_columns_in_place`] from `I`; column `j`'s forward
/// substitution starts at row `j` (above it, it is zero).
pub(crate) fn inverse_in_place(l: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    out.fill_with_identity();
    solve_columns(l, out, true);
}

/// `identity_start`: column `j` of `b` is zero above row `j`.
fn solve_columns(l: &DMatrix<f64>, b: &mut DMatrix<f64>, identity_start: bool) {
    let n = l.nrows();
    let l = l.as_slice();
    // L y = b: y_i = (b_i − Σ_{k<i} L_ik y_k) / L_ii, subtracting in ascending k.
    for i in 0..n {
        let lii = l[i * n + i];
        for (j, col) in b.as_mut_slice().chunks_exact_mut(n).enumerate() {
            let start = if identity_start { j } else { 0 };
            if i < start {
                continue;
            }
            let mut s = col[i];
            for (k, ck) in col.iter().enumerate().take(i).skip(start) {
                s -= l[k * n + i] * ck;
            }
            col[i] = s / lii;
        }
    }
    // Lᵀ x = y: x_i = (y_i − Σ_{k>i} L_ki x_k) / L_ii (column i of L below the diagonal).
    for i in (0..n).rev() {
        let li = &l[i * n..(i + 1) * n];
        for col in b.as_mut_slice().chunks_exact_mut(n) {
            let (head, tail) = col.split_at_mut(i + 1);
            let mut s = head[i];
            for (lki, xk) in li[i + 1..].iter().zip(tail.iter()) {
                s -= lki * xk;
            }
            head[i] = s / li[i];
        }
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
    fn column_solves_and_inverse_match_the_single_solve() {
        let a = dmatrix![4.0, 1.0, 0.5; 1.0, 3.0, 0.2; 0.5, 0.2, 2.0];
        let mut l = a.clone();
        factor_in_place(&mut l).unwrap();
        let b = dmatrix![1.0, -2.0; 0.5, 0.0; -3.0, 4.0];
        let mut x = b.clone();
        solve_columns_in_place(&l, &mut x);
        let mut inv = DMatrix::zeros(3, 3);
        inverse_in_place(&l, &mut inv);
        for j in 0..2 {
            let mut col = b.column(j).iter().copied().collect::<Vec<_>>();
            solve_in_place(&l, &mut col);
            assert_eq!(x.column(j).as_slice(), &col[..]);
        }
        assert!((&a * &inv - DMatrix::identity(3, 3)).abs().max() < 1e-15);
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
