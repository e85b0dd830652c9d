//! Products of the small stage matrices (`nx`, `nu` ≤ a few tens), and the Cholesky factor and
//! solve of a small symmetric positive definite matrix held row-major in a slice, without
//! allocating.
//!
//! nalgebra hands dynamically sized products above a few dozen entries to `matrixmultiply`,
//! which allocates a packing buffer on every call: on the real-time path of a model that
//! changes every cycle, one allocation per product. At these sizes a plain loop over
//! contiguous columns is as fast and allocates nothing.

use nalgebra::{Dim, Matrix, RawStorage, RawStorageMut, U1};

/// `c = a · b` (column-major loops: `c[:, j] = Σ_k a[:, k] b[k, j]`).
pub(crate) fn mul_into<R1, C1, S1, R2, C2, S2, R3, C3, S3>(
    c: &mut Matrix<f64, R3, C3, S3>,
    a: &Matrix<f64, R1, C1, S1>,
    b: &Matrix<f64, R2, C2, S2>,
) where
    R1: Dim,
    C1: Dim,
    S1: RawStorage<f64, R1, C1>,
    R2: Dim,
    C2: Dim,
    S2: RawStorage<f64, R2, C2>,
    R3: Dim,
    C3: Dim,
    S3: RawStorageMut<f64, R3, C3>,
{
    let (m, inner, n) = (a.nrows(), a.ncols(), b.ncols());
    debug_assert_eq!((b.nrows(), c.nrows(), c.ncols()), (inner, m, n));
    for j in 0..n {
        for i in 0..m {
            c[(i, j)] = 0.0;
        }
        for k in 0..inner {
            let bkj = b[(k, j)];
            if bkj != 0.0 {
                for i in 0..m {
                    c[(i, j)] += a[(i, k)] * bkj;
                }
            }
        }
    }
}

/// `c = aᵀ · b` (`c[i, j] = a[:, i] · b[:, j]`).
pub(crate) fn mul_tr_into<R1, C1, S1, R2, C2, S2, R3, C3, S3>(
    c: &mut Matrix<f64, R3, C3, S3>,
    a: &Matrix<f64, R1, C1, S1>,
    b: &Matrix<f64, R2, C2, S2>,
) where
    R1: Dim,
    C1: Dim,
    S1: RawStorage<f64, R1, C1>,
    R2: Dim,
    C2: Dim,
    S2: RawStorage<f64, R2, C2>,
    R3: Dim,
    C3: Dim,
    S3: RawStorageMut<f64, R3, C3>,
{
    let (inner, m, n) = (a.nrows(), a.ncols(), b.ncols());
    debug_assert_eq!((b.nrows(), c.nrows(), c.ncols()), (inner, m, n));
    for j in 0..n {
        for i in 0..m {
            let mut s = 0.0;
            for k in 0..inner {
                s += a[(k, i)] * b[(k, j)];
            }
            c[(i, j)] = s;
        }
    }
}

/// `y = a · x + y` for a column `x` (used for `w_k = A_k w_{k−1} + c_k`).
pub(crate) fn mul_add_vec<R1, C1, S1, R2, S2, R3, S3>(
    y: &mut Matrix<f64, R3, U1, S3>,
    a: &Matrix<f64, R1, C1, S1>,
    x: &Matrix<f64, R2, U1, S2>,
) where
    R1: Dim,
    C1: Dim,
    S1: RawStorage<f64, R1, C1>,
    R2: Dim,
    S2: RawStorage<f64, R2, U1>,
    R3: Dim,
    S3: RawStorageMut<f64, R3, U1>,
{
    for k in 0..a.ncols() {
        let xk = x[k];
        for i in 0..a.nrows() {
            y[i] += a[(i, k)] * xk;
        }
    }
}

/// A pivot that was not positive (or not finite): the matrix is not positive definite. Holds
/// the pivot's index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotPositiveDefinite(pub usize);

/// Lower Cholesky factor `L` (`m = L Lᵀ`) of the symmetric matrix whose lower triangle is in
/// `m` (row-major `n × n`), in place over that triangle (the upper one is not read). Refuses
/// at the first pivot that is not positive and finite, `m` then partly overwritten. No
/// allocation; `O(n³/6)`. Panics if `m` holds fewer than `n²` values.
#[inline]
pub fn cholesky_in_place(m: &mut [f64], n: usize) -> Result<(), NotPositiveDefinite> {
    for j in 0..n {
        let mut d = m[j * n + j];
        for l in 0..j {
            d -= m[j * n + l] * m[j * n + l];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err(NotPositiveDefinite(j));
        }
        let d = d.sqrt();
        m[j * n + j] = d;
        for i in j + 1..n {
            let mut acc = m[i * n + j];
            for l in 0..j {
                acc -= m[i * n + l] * m[j * n + l];
            }
            m[i * n + j] = acc / d;
        }
    }
    Ok(())
}

/// `x ← (L Lᵀ)⁻¹ x` for the factor `l` of [`cholesky_in_place`] (row-major `n × n`, lower
/// triangle; `x` of length `n`): [`cholesky_forward`], then [`cholesky_backward`]. No
/// allocation; `O(n²)`. Panics if `l` holds fewer than `n²` values or `x` fewer than `n`.
#[inline]
pub fn cholesky_solve(l: &[f64], n: usize, x: &mut [f64]) {
    cholesky_forward(l, n, x);
    cholesky_backward(l, n, x);
}

/// `x ← L⁻¹ x` (forward substitution) for the factor `l` of [`cholesky_in_place`]: the half
/// of [`cholesky_solve`] whose squared norm is `xᵀ (L Lᵀ)⁻¹ x`. No allocation; `O(n²/2)`.
/// Panics if `l` holds fewer than `n²` values or `x` fewer than `n`.
#[inline]
pub fn cholesky_forward(l: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        let mut acc = x[i];
        for j in 0..i {
            acc -= l[i * n + j] * x[j];
        }
        x[i] = acc / l[i * n + i];
    }
}

/// `x ← L⁻ᵀ x` (back substitution) for the factor `l` of [`cholesky_in_place`]. No
/// allocation; `O(n²/2)`. Panics if `l` holds fewer than `n²` values or `x` fewer than `n`.
#[inline]
pub fn cholesky_backward(l: &[f64], n: usize, x: &mut [f64]) {
    for i in (0..n).rev() {
        let mut acc = x[i];
        for j in i + 1..n {
            acc -= l[j * n + i] * x[j];
        }
        x[i] = acc / l[i * n + i];
    }
}
