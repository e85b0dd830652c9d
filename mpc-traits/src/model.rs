//! Prediction models: the [`ModelBase`] trait and the LTI / LTV models.
//!
//! A model gives, for each prediction stage `k = 0..N−1`, the affine discrete-time dynamics
//!
//! ```text
//! x_{k+1} = A_k x_k + B_k u_k + c_k
//! ```
//!
//! Linear time-invariant models return the same matrices for every stage (and say so through
//! [`ModelBase::is_time_invariant`], which lets formulations cache more). `c_k` is zero for a
//! purely linear model and carries, for a model linearised away from an equilibrium, the drift
//! of the nonlinear dynamics (e.g. gravity not balanced by the operating-point input).

use crate::error::ModelError;
use nalgebra::{DMatrix, DVector};

/// The dynamics of one prediction stage.
#[derive(Debug, Clone, Copy)]
pub struct Stage<'a> {
    /// State transition matrix, `nx × nx`.
    pub a: &'a DMatrix<f64>,
    /// Input matrix, `nx × nu`.
    pub b: &'a DMatrix<f64>,
    /// Affine term, length `nx`.
    pub c: &'a DVector<f64>,
}

/// One stage's matrices, writable: how a time-varying model is refilled in place.
#[derive(Debug)]
pub struct StageMut<'a> {
    /// State transition matrix, `nx × nx`.
    pub a: &'a mut DMatrix<f64>,
    /// Input matrix, `nx × nu`.
    pub b: &'a mut DMatrix<f64>,
    /// Affine term, length `nx`.
    pub c: &'a mut DVector<f64>,
}

/// A nonlinear model that can be linearised and discretised about any point without
/// allocating: what a time-varying prediction model (`prediction_model: at_state |
/// along_plan`) calls every cycle, once per stage.
///
/// `linearize(x, u, dt, out)` writes the affine discrete model of the dynamics over `dt`
/// seconds with `u` held (zero-order hold), linearised about `(x, u)`, in **absolute**
/// coordinates:
///
/// ```text
/// x⁺ ≈ A x' + B u' + c     for (x', u') near (x, u),   with   A x + B u + c = x⁺(x, u)
/// ```
///
/// up to the discretisation's own error (exactly so for an exact ZOH of the linearisation).
/// Implementations keep every buffer they need from construction.
///
/// ```
/// use mpc_traits::model::{Linearizer, LtvModel, StageMut};
/// use mpc_traits::ModelError;
/// /// A pendulum `θ̈ = −sin θ + u`, linearised and discretised by explicit Euler.
/// struct Pendulum;
/// impl Linearizer for Pendulum {
///     fn nx(&self) -> usize { 2 }
///     fn nu(&self) -> usize { 1 }
///     fn linearize(&mut self, x: &[f64], u: &[f64], dt: f64, out: StageMut<'_>)
///         -> Result<(), ModelError> {
///         let (th, w) = (x[0], x[1]);
///         let (a, b) = ([[1.0, dt], [-th.cos() * dt, 1.0]], [0.0, dt]);
///         let next = [th + dt * w, w + dt * (-th.sin() + u[0])];
///         for i in 0..2 {
///             for j in 0..2 { out.a[(i, j)] = a[i][j]; }
///             out.b[(i, 0)] = b[i];
///             out.c[i] = next[i] - a[i][0] * th - a[i][1] * w - b[i] * u[0];
///         }
///         Ok(())
///     }
/// }
/// let mut stages = LtvModel::zeros(2, 1, 3).unwrap();
/// Pendulum.linearize(&[0.3, 0.0], &[0.0], 0.01, stages.stage_mut(1)).unwrap();
/// use mpc_traits::model::ModelBase;
/// assert!((stages.stage(1).a[(1, 0)] + 0.3f64.cos() * 0.01).abs() < 1e-15);
/// ```
pub trait Linearizer: Send {
    /// Number of states.
    fn nx(&self) -> usize;
    /// Number of inputs.
    fn nu(&self) -> usize;
    /// Writes the discrete affine model over `dt` about `(x, u)` into `out` (shapes
    /// `nx × nx`, `nx × nu`, `nx`): `x⁺ ≈ A x + B u + c`. Called on the real-time thread for
    /// every stage a cycle re-linearises: must not allocate, block or panic. Refuse a point it
    /// cannot linearise at (a non-finite entry, a singular mass matrix) with an `Err` naming
    /// it; `out` is then unspecified and the controller falls back for that cycle. The
    /// controller's cycle time grows with its cost (a URDF arm: `O(n³)` in the joints, the
    /// matrix exponential included).
    fn linearize(
        &mut self,
        x: &[f64],
        u: &[f64],
        dt: f64,
        out: StageMut<'_>,
    ) -> Result<(), ModelError>;
}

/// A discrete-time affine prediction model. Implement this for your own robot.
///
/// ```
/// use mpc_traits::model::{ModelBase, Stage, LtiModel};
/// use nalgebra::{dmatrix, dvector};
/// // A double integrator with dt = 0.1.
/// let m = LtiModel::new(
///     dmatrix![1.0, 0.1; 0.0, 1.0],
///     dmatrix![0.005; 0.1],
///     dvector![0.0, 0.0],
/// ).unwrap();
/// assert_eq!((m.nx(), m.nu()), (2, 1));
/// let s: Stage = m.stage(7);
/// assert_eq!(s.a[(0, 1)], 0.1);
/// ```
pub trait ModelBase: Send + Sync {
    /// Number of states.
    fn nx(&self) -> usize;
    /// Number of inputs.
    fn nu(&self) -> usize;
    /// Dynamics of stage `k` (`0 ≤ k < N`) as borrowed views: `A` `nx × nx`, `B` `nx × nu`,
    /// `c` `nx`. Called per stage by the solvers, also on the real-time thread of a
    /// time-varying model: must not allocate; `O(1)` (a borrow). A `k` past the stages a
    /// model holds answers its last one (as [`LtvModel`] does).
    fn stage(&self, k: usize) -> Stage<'_>;
    /// True when [`stage`](Self::stage) returns the same matrices for every `k` (lets a
    /// solver build one stage's products and share them). `O(1)`.
    fn is_time_invariant(&self) -> bool {
        true
    }
}

/// A linear time-invariant affine model `x⁺ = A x + B u + c`.
#[derive(Debug, Clone, PartialEq)]
pub struct LtiModel {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DVector<f64>,
}

fn check_finite(name: &'static str, m: &DMatrix<f64>) -> Result<(), ModelError> {
    for c in 0..m.ncols() {
        for r in 0..m.nrows() {
            if !m[(r, c)].is_finite() {
                return Err(ModelError::NonFinite {
                    name,
                    row: r,
                    col: c,
                });
            }
        }
    }
    Ok(())
}

impl LtiModel {
    /// Builds the model, checking shapes (`A` square `nx × nx`, `B` `nx × nu`, `c` length `nx`)
    /// and that every entry is finite.
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, c: DVector<f64>) -> Result<Self, ModelError> {
        let nx = a.nrows();
        if a.ncols() != nx {
            return Err(ModelError::Shape {
                name: "A",
                expected_rows: nx,
                expected_cols: nx,
                rows: a.nrows(),
                cols: a.ncols(),
            });
        }
        if b.nrows() != nx {
            return Err(ModelError::Shape {
                name: "B",
                expected_rows: nx,
                expected_cols: b.ncols(),
                rows: b.nrows(),
                cols: b.ncols(),
            });
        }
        if c.len() != nx {
            return Err(ModelError::Shape {
                name: "c",
                expected_rows: nx,
                expected_cols: 1,
                rows: c.len(),
                cols: 1,
            });
        }
        if nx == 0 || b.ncols() == 0 {
            return Err(ModelError::Empty { nx, nu: b.ncols() });
        }
        check_finite("A", &a)?;
        check_finite("B", &b)?;
        check_finite("c", &DMatrix::from_column_slice(nx, 1, c.as_slice()))?;
        Ok(Self { a, b, c })
    }

    /// A purely linear model (`c = 0`).
    pub fn linear(a: DMatrix<f64>, b: DMatrix<f64>) -> Result<Self, ModelError> {
        let nx = a.nrows();
        Self::new(a, b, DVector::zeros(nx))
    }

    /// Builds from row-major data, as the configuration's `A_data` / `B_data` lists.
    pub fn from_row_major(
        nx: usize,
        nu: usize,
        a_data: &[f64],
        b_data: &[f64],
        c_data: Option<&[f64]>,
    ) -> Result<Self, ModelError> {
        if a_data.len() != nx * nx {
            return Err(ModelError::Shape {
                name: "A",
                expected_rows: nx,
                expected_cols: nx,
                rows: a_data.len() / nx.max(1),
                cols: nx,
            });
        }
        if b_data.len() != nx * nu {
            return Err(ModelError::Shape {
                name: "B",
                expected_rows: nx,
                expected_cols: nu,
                rows: b_data.len() / nu.max(1),
                cols: nu,
            });
        }
        let c = match c_data {
            Some(c) => DVector::from_column_slice(c),
            None => DVector::zeros(nx),
        };
        Self::new(
            DMatrix::from_row_slice(nx, nx, a_data),
            DMatrix::from_row_slice(nx, nu, b_data),
            c,
        )
    }

    /// `A`.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    /// `B`.
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    /// `c`.
    pub fn c(&self) -> &DVector<f64> {
        &self.c
    }
}

impl ModelBase for LtiModel {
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

/// A linear time-varying model: one [`LtiModel`] per stage (e.g. linearised along a trajectory).
#[derive(Debug, Clone, PartialEq)]
pub struct LtvModel {
    stages: Vec<LtiModel>,
}

impl LtvModel {
    /// Builds from per-stage models, which must all have the same `nx`, `nu`.
    pub fn new(stages: Vec<LtiModel>) -> Result<Self, ModelError> {
        let Some(first) = stages.first() else {
            return Err(ModelError::Empty { nx: 0, nu: 0 });
        };
        let (nx, nu) = (first.nx(), first.nu());
        for s in &stages {
            if s.nx() != nx || s.nu() != nu {
                return Err(ModelError::Shape {
                    name: "B",
                    expected_rows: nx,
                    expected_cols: nu,
                    rows: s.nx(),
                    cols: s.nu(),
                });
            }
        }
        Ok(Self { stages })
    }

    /// `stages` stages of zeros (`nx × nx`, `nx × nu`, `nx`): storage that a
    /// [`Linearizer`] fills in place through [`stage_mut`](Self::stage_mut).
    pub fn zeros(nx: usize, nu: usize, stages: usize) -> Result<Self, ModelError> {
        if nx == 0 || nu == 0 || stages == 0 {
            return Err(ModelError::Empty { nx, nu });
        }
        let zero = LtiModel {
            a: DMatrix::zeros(nx, nx),
            b: DMatrix::zeros(nx, nu),
            c: DVector::zeros(nx),
        };
        Ok(Self {
            stages: vec![zero; stages],
        })
    }

    /// Stage `k`'s matrices, writable in place (no allocation). Values written here are not
    /// checked: the writer (a [`Linearizer`]) answers for their finiteness, and the
    /// formulations check what they receive. Panics if `k ≥ len()`.
    pub fn stage_mut(&mut self, k: usize) -> StageMut<'_> {
        let s = &mut self.stages[k];
        StageMut {
            a: &mut s.a,
            b: &mut s.b,
            c: &mut s.c,
        }
    }

    /// Copies stage `from` into every stage of `to` (which must not contain `from`). No
    /// allocation. Panics on an index out of range.
    pub fn copy_stage(&mut self, from: usize, to: std::ops::Range<usize>) {
        assert!(
            !to.contains(&from),
            "copy_stage: {from} is in the target range {to:?}"
        );
        for k in to {
            let (a, b) = if k < from {
                let (lo, hi) = self.stages.split_at_mut(from);
                (&mut lo[k], &hi[0])
            } else {
                let (lo, hi) = self.stages.split_at_mut(k);
                (&mut hi[0], &lo[from])
            };
            a.a.copy_from(&b.a);
            a.b.copy_from(&b.b);
            a.c.copy_from(&b.c);
        }
    }

    /// Number of stages given; stages past the last reuse the last one.
    pub fn len(&self) -> usize {
        self.stages.len()
    }

    /// Always false (construction requires one stage).
    pub fn is_empty(&self) -> bool {
        false
    }
}

impl ModelBase for LtvModel {
    fn nx(&self) -> usize {
        self.stages[0].nx()
    }
    fn nu(&self) -> usize {
        self.stages[0].nu()
    }
    fn stage(&self, k: usize) -> Stage<'_> {
        self.stages[k.min(self.stages.len() - 1)].stage(k)
    }
    fn is_time_invariant(&self) -> bool {
        self.stages.len() == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_and_finiteness_are_checked() {
        let a = DMatrix::identity(2, 2);
        let b = DMatrix::zeros(2, 1);
        assert!(LtiModel::linear(a.clone(), b.clone()).is_ok());
        assert!(matches!(
            LtiModel::linear(a.clone(), DMatrix::zeros(3, 1)),
            Err(ModelError::Shape { name: "B", .. })
        ));
        let mut bad = a.clone();
        bad[(1, 0)] = f64::NAN;
        assert_eq!(
            LtiModel::linear(bad, b).unwrap_err(),
            ModelError::NonFinite {
                name: "A",
                row: 1,
                col: 0
            }
        );
    }

    #[test]
    fn row_major_data_is_read_row_by_row() {
        let m = LtiModel::from_row_major(2, 1, &[1.0, 2.0, 3.0, 4.0], &[5.0, 6.0], None).unwrap();
        assert_eq!(m.a()[(0, 1)], 2.0);
        assert_eq!(m.b()[(1, 0)], 6.0);
    }
}
