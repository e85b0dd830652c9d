//! The QP objective of a formulation at a point, evaluated densely: the check the formulation
//! tests compare against an independent evaluation of the documented cost.

use mpc_condense::Formulation;
use nalgebra::{DMatrix, DVector};

/// `½ zᵀPz` for `P` stored as its upper triangle, through the dense symmetric matrix.
fn half_quad(p: &mpc_traits::qp::CscMatrix, z: &[f64]) -> f64 {
    let d = DMatrix::from_column_slice(p.nrows, p.ncols, &p.to_dense_col_major());
    let full = &d + d.transpose() - DMatrix::from_diagonal(&d.diagonal());
    let zv = DVector::from_column_slice(z);
    0.5 * zv.dot(&(full * &zv))
}

/// `½ zᵀPz + qᵀz + const` of the formulation's QP as last refreshed.
pub fn qp_cost(f: &Formulation, z: &[f64]) -> f64 {
    let p = f.problem();
    half_quad(&p.p, z) + p.q.iter().zip(z).map(|(a, b)| a * b).sum::<f64>() + f.constant()
}
