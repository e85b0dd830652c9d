//! Small dense kernels on plain slices.
//!
//! At the sizes this solver targets (n ≤ a few hundred) hand-written loops over
//! contiguous slices beat calling into a BLAS: there is no dispatch overhead and
//! the compiler vectorises the multi-accumulator loops below.

/// Dot product of two equally long slices.
///
/// Four independent accumulators break the floating-point dependency chain so
/// the loop vectorises (the summation order is fixed, hence deterministic).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let b = &b[..a.len()];
    let mut acc = [0.0f64; 4];
    let chunks_a = a.chunks_exact(4);
    let chunks_b = b.chunks_exact(4);
    let rem_a = chunks_a.remainder();
    let rem_b = chunks_b.remainder();
    for (x, y) in chunks_a.zip(chunks_b) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut tail = 0.0;
    for (x, y) in rem_a.iter().zip(rem_b) {
        tail += x * y;
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

/// `y += alpha * x` over equally long slices.
#[inline]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Error of [`cholesky_in_place`]: the matrix is not (numerically) positive definite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct NotPositiveDefinite {
    /// Index of the first non-positive pivot.
    pub(crate) index: usize,
    /// Value of that pivot (before the square root).
    pub(crate) pivot: f64,
}

/// Where `H`'s trailing diagonal block starts: the smallest `b` such that every row `i ≥ b`
/// has no entry left of its diagonal (for MPC QPs, the soft-constraint slacks, which `H`
/// weighs on the diagonal alone). Rows from `b` on are then trivial in the factorisation and
/// its inverse. `O(n²)` reads.
pub(crate) fn diagonal_tail_start(n: usize, h: &[f64]) -> usize {
    let mut b = n;
    while b > 0
        && h[(b - 1) * n..(b - 1) * n + (b - 1)]
            .iter()
            .all(|v| *v == 0.0)
    {
        b -= 1;
    }
    b
}

/// A Cholesky pivot at or below this fraction of its diagonal entry is taken as zero: `H`
/// is singular to working precision (a condition number of the order of its inverse).
const SINGULAR_PIVOT: f64 = 1e4 * f64::EPSILON;

/// Cholesky factorisation `H = L Lᵀ`.
///
/// `h` holds the symmetric `n × n` matrix (only its lower triangle is read, row-major,
/// which for a symmetric matrix equals column-major upper). `l` receives `L` row-major
/// with an explicit zero upper triangle. Rows from [`diagonal_tail_start`] on are the square
/// roots of their diagonal alone (their products with earlier rows are exact zeros, so the
/// result is the same to the bit).
pub(crate) fn cholesky_in_place(
    n: usize,
    h: &[f64],
    l: &mut [f64],
) -> Result<(), NotPositiveDefinite> {
    debug_assert_eq!(h.len(), n * n);
    debug_assert_eq!(l.len(), n * n);
    l.fill(0.0);
    let tail = diagonal_tail_start(n, h);
    for i in 0..n {
        let first = if i >= tail { i } else { 0 };
        for j in first..=i {
            let s = h[i * n + j] - dot(&l[i * n..i * n + j], &l[j * n..j * n + j]);
            if i == j {
                // A relative pivot test: cancellation leaves noise of a small multiple of
                // eps·H_ii, so a pivot below SINGULAR_PIVOT·H_ii is rounding, not curvature
                // (H is singular to working precision: its factor would be noise).
                if s.is_nan() || s <= SINGULAR_PIVOT * h[i * n + i].abs() || !s.is_finite() {
                    return Err(NotPositiveDefinite { index: i, pivot: s });
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    Ok(())
}

/// `R⁻¹ = L⁻ᵀ` (upper triangular, row-major) from the Cholesky factor `L`.
///
/// Row `k` of `L⁻ᵀ` is column `k` of `L⁻¹`, i.e. the solution of `L x = e_k`,
/// which is zero above index `k`; rows are written in place one at a time.
///
/// With `tail` from [`diagonal_tail_start`], rows `i ≥ tail` of `L` are diagonal, so row `k`
/// of `R⁻¹` is zero from `max(k + 1, tail)` on (skipped: exact zeros).
pub(crate) fn inverse_transpose_of_lower(n: usize, tail: usize, l: &[f64], rinv: &mut [f64]) {
    rinv.fill(0.0);
    for k in 0..n {
        let row = &mut rinv[k * n..(k + 1) * n];
        row[k] = 1.0 / l[k * n + k];
        for i in k + 1..tail.max(k + 1).min(n) {
            let s = dot(&l[i * n + k..i * n + i], &row[k..i]);
            row[i] = -s / l[i * n + i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dot_matches_naive_for_all_tail_lengths() {
        for len in 0..11 {
            let a: Vec<f64> = (0..len).map(|i| i as f64 * 0.5 - 1.0).collect();
            let b: Vec<f64> = (0..len).map(|i| (i * i) as f64 - 3.0).collect();
            let naive: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert!((dot(&a, &b) - naive).abs() < 1e-12);
        }
    }

    #[test]
    fn cholesky_and_inverse_reproduce_identity() {
        let n = 4;
        let m = [
            4.0, 1.0, 0.5, 0.0, 1.0, 3.0, 0.2, 0.1, 0.5, 0.2, 2.0, 0.3, 0.0, 0.1, 0.3, 1.5,
        ];
        let mut l = vec![0.0; n * n];
        cholesky_in_place(n, &m, &mut l).unwrap();
        let mut rinv = vec![0.0; n * n];
        inverse_transpose_of_lower(n, diagonal_tail_start(n, &m), &l, &mut rinv);
        // Rinv Rinvᵀ = H⁻¹  ⇒  H · Rinv Rinvᵀ = I.
        for i in 0..n {
            for j in 0..n {
                let mut s = 0.0;
                for k in 0..n {
                    let hinv_kj: f64 = (0..n).map(|c| rinv[k * n + c] * rinv[j * n + c]).sum();
                    s += m[i * n + k] * hinv_kj;
                }
                let expect = if i == j { 1.0 } else { 0.0 };
                assert!((s - expect).abs() < 1e-12, "({i},{j}) = {s}");
            }
        }
    }

    /// A dense block followed by a diagonal one (slacks): the tail is found, and the factor
    /// and the inverse are those of the dense path to the bit.
    #[test]
    fn a_diagonal_tail_gives_the_same_factor_and_inverse() {
        let n = 6;
        let mut h = vec![0.0; n * n];
        let dense = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        for i in 0..3 {
            for j in 0..3 {
                h[i * n + j] = dense[i * 3 + j];
            }
        }
        for i in 3..n {
            h[i * n + i] = 0.5 + i as f64;
        }
        assert_eq!(diagonal_tail_start(n, &h), 3);
        assert_eq!(diagonal_tail_start(3, &dense), 3);
        let mut l = vec![0.0; n * n];
        cholesky_in_place(n, &h, &mut l).unwrap();
        let (mut fast, mut full) = (vec![0.0; n * n], vec![0.0; n * n]);
        inverse_transpose_of_lower(n, 3, &l, &mut fast);
        inverse_transpose_of_lower(n, n, &l, &mut full);
        assert_eq!(fast, full);
        for i in 3..n {
            assert_eq!(l[i * n + i], h[i * n + i].sqrt());
            assert!(l[i * n..i * n + i].iter().all(|v| *v == 0.0));
        }
    }

    #[test]
    fn cholesky_rejects_indefinite() {
        let m = [1.0, 2.0, 2.0, 1.0];
        let mut l = vec![0.0; 4];
        let err = cholesky_in_place(2, &m, &mut l).unwrap_err();
        assert_eq!(err.index, 1);
    }
}
