//! Small allocation-free kernels on the QP data.

use mpc_traits::qp::CscMatrix;

/// `½ zᵀ P z` for `P` stored as its upper triangle.
pub fn half_quad_upper(p: &CscMatrix, z: &[f64]) -> f64 {
    let mut acc = 0.0;
    for c in 0..p.ncols {
        for k in p.colptr[c]..p.colptr[c + 1] {
            let r = p.rowval[k];
            let v = p.nzval[k] * z[r] * z[c];
            acc += if r == c { 0.5 * v } else { v };
        }
    }
    acc
}

/// `qᵀ z`.
pub fn dot(q: &[f64], z: &[f64]) -> f64 {
    q.iter().zip(z).map(|(a, b)| a * b).sum()
}

/// Copies the entries of a dense symmetric matrix into the values of `p`'s upper-triangle
/// pattern (the pattern itself is unchanged).
pub fn fill_values_from_dense(p: &mut CscMatrix, dense: &nalgebra::DMatrix<f64>) {
    for c in 0..p.ncols {
        for k in p.colptr[c]..p.colptr[c + 1] {
            p.nzval[k] = dense[(p.rowval[k], c)];
        }
    }
}
