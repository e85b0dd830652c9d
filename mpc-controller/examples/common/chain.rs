//! The mass-spring chain the examples (and the tests that run them) control: `masses` masses
//! joined by springs, wall-anchored at both ends, with an exact zero-order-hold model.

use mpc_traits::model::{ModelBase, Stage};
use nalgebra::{DMatrix, DVector};

/// `m ẍ_i = k (x_{i−1} − 2x_i + x_{i+1}) − c ẋ_i + F_i`, wall-anchored at both ends,
/// discretised with the exact zero-order hold (matrix exponential of the augmented system).
pub struct MassSpringChain {
    /// `A` (nx × nx).
    pub a: DMatrix<f64>,
    /// `B` (nx × nu).
    pub b: DMatrix<f64>,
    c: DVector<f64>,
}

impl MassSpringChain {
    /// The chain of `masses` equal masses, spring `stiffness`, `damping`, sampled at `dt`.
    pub fn new(masses: usize, mass: f64, stiffness: f64, damping: f64, dt: f64) -> Self {
        let (nx, nu) = (2 * masses, masses);
        // Interleaved state [x1, v1, x2, v2, …], as the controller assembles it from the
        // `<joint>/position` and `<joint>/velocity` state interfaces.
        let mut m = DMatrix::zeros(nx + nu, nx + nu);
        for i in 0..masses {
            let (p, v) = (2 * i, 2 * i + 1);
            m[(p, v)] = 1.0;
            m[(v, p)] = -2.0 * stiffness / mass;
            if i > 0 {
                m[(v, p - 2)] = stiffness / mass;
            }
            if i + 1 < masses {
                m[(v, p + 2)] = stiffness / mass;
            }
            m[(v, v)] = -damping / mass;
            m[(v, nx + i)] = 1.0 / mass;
        }
        let e = (m * dt).exp();
        Self {
            a: e.view((0, 0), (nx, nx)).into_owned(),
            b: e.view((0, nx), (nx, nu)).into_owned(),
            c: DVector::zeros(nx),
        }
    }
}

impl ModelBase for MassSpringChain {
    fn nx(&self) -> usize {
        self.a.nrows()
    }
    fn nu(&self) -> usize {
        self.b.ncols()
    }
    fn stage(&self, _k: usize) -> Stage<'_> {
        Stage {
            a: &self.a,
            b: &self.b,
            c: &self.c,
        }
    }
}
