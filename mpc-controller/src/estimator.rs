//! The state and disturbance estimator (`estimator: kalman`): offset-free MPC.
//!
//! The prediction model is augmented with constant disturbances `d` (`disturbance`):
//!
//! ```text
//! input:   x⁺ = A x + B (u + d) + c,   d⁺ = d,   y = x
//! output:  x⁺ = A x + B u + c,         d⁺ = d,   y = x + C_d d    (C_d picks the positions)
//! none:    x⁺ = A x + B u + c,                   y = x
//! ```
//!
//! over one control period `T` (stage 0 of the prediction grid). A steady-state Kalman filter
//! estimates `[x; d]` from the measured state `y` (positions and velocities, both noisy):
//! every cycle `x̂ = x̂⁻ + L (y − C_a x̂⁻)` before the solve and `x̂⁻ ← A_a x̂ + B_a u + c_a`
//! after the command is written, with the gain `L` of the filter's Riccati equation
//! ([`design`]), computed at configure and again, on the caller's thread, when a noise
//! parameter is retuned (the real-time thread copies it in, as it does new weights).
//!
//! The MPC is given `x̂` (its velocities are the filtered velocity) and the disturbance:
//!
//! - `input`: the QP plans the total effort `v = u + d̂` with the nominal model, its input
//!   bounds shifted by `d̂` ([`MpcSolver::set_input_offset`]), `u₋₁ + d̂` as the previous
//!   input, and the command is `v₀ − d̂`. At a steady state with `d̂ = d` the plant sees
//!   exactly the effort the nominal closed loop would apply: a constant disturbance or a
//!   constant model error (payload, friction, a wrong mass) leaves no offset;
//! - `output`: the reference positions are shifted by `−d̂`, so that the measured positions
//!   `x + d̂` settle on the reference;
//! - `none`: a plain filter (filtered state, no offset removal).
//!
//! With a time-varying prediction model the filter predicts with each cycle's stage 0 (the
//! model the MPC used), the gain staying that of the configured model. Nothing here allocates
//! after construction.
//!
//! [`MpcSolver::set_input_offset`]: mpc_traits::mpc::MpcSolver::set_input_offset

pub mod design;
pub(crate) mod retune;
pub(crate) mod runtime;

pub use design::{EstimatorModel, KalmanGain};

use mpc_config::estimator::DisturbanceModel;
use mpc_traits::model::Stage;

/// The steady-state Kalman filter of the real-time loop, on the augmented state `[x; d]`.
#[derive(Debug, Clone)]
pub struct KalmanFilter {
    model: EstimatorModel,
    nx: usize,
    nd: usize,
    /// `L`, row-major `(nx + n_d) × nx`.
    gain: Vec<f64>,
    /// `x̂⁻`: the prediction for this cycle.
    prior: Vec<f64>,
    /// `x̂`: the estimate after this cycle's measurement.
    post: Vec<f64>,
    innovation: Vec<f64>,
    effort: Vec<f64>,
}

impl KalmanFilter {
    /// A filter for `model` with `gain` ([`EstimatorModel::gain`]), starting at `x = 0`,
    /// `d = 0`. A gain of other sizes than `(nx + n_d) × nx` is ignored (the gain stays 0).
    /// Allocates (configure time), `O((nx + n_d)·nx)`.
    pub fn new(model: EstimatorModel, gain: &KalmanGain) -> Self {
        let (nx, nd, nu) = (model.nx(), model.nd(), model.nu());
        let mut f = Self {
            model,
            nx,
            nd,
            gain: vec![0.0; (nx + nd) * nx],
            prior: vec![0.0; nx + nd],
            post: vec![0.0; nx + nd],
            innovation: vec![0.0; nx],
            effort: vec![0.0; nu],
        };
        f.set_gain(&row_major(&gain.gain));
        f
    }

    /// The disturbance model.
    pub fn disturbance_model(&self) -> DisturbanceModel {
        self.model.disturbance
    }

    /// Replaces the gain (row-major `(nx + n_d) × nx`); other lengths are ignored. No
    /// allocation, `O((nx + n_d)·nx)`.
    pub fn set_gain(&mut self, gain: &[f64]) {
        if gain.len() == self.gain.len() {
            self.gain.copy_from_slice(gain);
        }
    }

    /// Starts from the state `x` (nx values) with no disturbance (activation). `false`
    /// (nothing changed) when `x` has the wrong length. No allocation, `O(nx + n_d)`.
    pub fn reset(&mut self, x: &[f64]) -> bool {
        if x.len() != self.nx {
            return false;
        }
        self.prior.fill(0.0);
        self.prior[..self.nx].copy_from_slice(x);
        self.post.copy_from_slice(&self.prior);
        true
    }

    /// The measurement update with `y` (nx measured states). `false` (nothing changed)
    /// when `y` has the wrong length. No allocation, `O((nx + n_d)·nx)`.
    pub fn correct(&mut self, y: &[f64]) -> bool {
        let (nx, nd) = (self.nx, self.nd);
        if y.len() != nx {
            return false;
        }
        for ((e, yi), p) in self.innovation.iter_mut().zip(y).zip(&self.prior) {
            *e = yi - p;
        }
        if self.model.disturbance == DisturbanceModel::Output {
            for j in 0..nd {
                self.innovation[2 * j] -= self.prior[nx + j];
            }
        }
        for r in 0..nx + nd {
            let row = &self.gain[r * nx..(r + 1) * nx];
            let mut v = self.prior[r];
            for (l, e) in row.iter().zip(&self.innovation) {
                v += l * e;
            }
            self.post[r] = v;
        }
        true
    }

    /// The measurement update of a cycle without a valid measurement: the prediction stands
    /// as the estimate (`x̂ = x̂⁻`), so that the next [`predict`](Self::predict) goes on from
    /// it instead of from the last corrected estimate, one period older. No allocation,
    /// `O(nx + n_d)`.
    pub fn skip_correction(&mut self) {
        self.post.copy_from_slice(&self.prior);
    }

    /// The time update over one control period with the command `u` (nu values) just
    /// written, by the configured model or, for a time-varying prediction model, by this
    /// cycle's `stage` (of the filter's sizes). `false` (nothing changed) when a size does not
    /// fit. No allocation, `O(nx·(nx + nu))`.
    pub fn predict(&mut self, u: &[f64], stage: Option<Stage<'_>>) -> bool {
        let nx = self.nx;
        let (a, b, c) = match stage {
            Some(s) => (s.a, s.b, s.c),
            None => (&self.model.a, &self.model.b, &self.model.c),
        };
        let fits = u.len() == self.effort.len()
            && a.shape() == (nx, nx)
            && b.shape() == (nx, self.effort.len())
            && c.len() == nx;
        if !fits {
            return false;
        }
        self.effort.copy_from_slice(u);
        if self.model.disturbance == DisturbanceModel::Input {
            for (e, d) in self.effort.iter_mut().zip(&self.post[nx..]) {
                *e += d;
            }
        }
        for i in 0..nx {
            let mut v = c[i];
            for j in 0..nx {
                v += a[(i, j)] * self.post[j];
            }
            for (j, e) in self.effort.iter().enumerate() {
                v += b[(i, j)] * e;
            }
            self.prior[i] = v;
        }
        let (prior_d, post_d) = (&mut self.prior[nx..], &self.post[nx..]);
        prior_d.copy_from_slice(post_d);
        true
    }

    /// The estimated state `x̂` (after [`correct`](Self::correct)).
    pub fn state(&self) -> &[f64] {
        &self.post[..self.nx]
    }

    /// The estimated disturbance `d̂` (n_d values; empty for `disturbance: none`).
    pub fn disturbance(&self) -> &[f64] {
        &self.post[self.nx..]
    }
}

/// Row-major copy of a matrix's values (design side; allocates).
pub(crate) fn row_major(m: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;
    use mpc_config::estimator::NoiseCovariances;
    use nalgebra::{dmatrix, DVector};

    #[test]
    fn a_constant_input_disturbance_is_estimated_and_the_state_filtered() {
        // A double integrator at dt = 0.01 pushed by a constant 0.3 with zero command.
        let dt = 0.01;
        let model = EstimatorModel {
            a: dmatrix![1.0, dt; 0.0, 1.0],
            b: dmatrix![0.5 * dt * dt; dt],
            c: DVector::zeros(2),
            disturbance: DisturbanceModel::Input,
        };
        let noise = NoiseCovariances {
            process: vec![1e-10; 2],
            disturbance: vec![1e-4],
            measurement: vec![1e-8, 1e-4],
        };
        let gain = model.gain(&noise).unwrap();
        let mut f = KalmanFilter::new(model.clone(), &gain);
        let mut x = [0.0, 0.0];
        f.reset(&x);
        let d = 0.3;
        for _ in 0..2000 {
            assert!(f.correct(&x) && f.predict(&[0.0], None));
            x = [x[0] + dt * x[1] + 0.5 * dt * dt * d, x[1] + dt * d];
        }
        assert!(f.correct(&x));
        // Wrong sizes change nothing and say so.
        let before = f.state().to_vec();
        assert!(!f.correct(&[0.0]) && !f.predict(&[0.0, 0.0], None) && !f.reset(&[]));
        assert_eq!(f.state(), &before[..]);
        assert!(
            (f.disturbance()[0] - d).abs() < 1e-6,
            "{:?}",
            f.disturbance()
        );
        assert!((f.state()[1] - x[1]).abs() < 1e-6);
    }

    /// A cycle without a measurement: the estimate is the prediction, and the next
    /// prediction starts from it — two periods of the model from the last corrected state,
    /// not one.
    #[test]
    fn without_a_measurement_the_prediction_goes_on() {
        let dt = 0.01;
        let model = EstimatorModel {
            a: dmatrix![1.0, dt; 0.0, 1.0],
            b: dmatrix![0.5 * dt * dt; dt],
            c: DVector::zeros(2),
            disturbance: DisturbanceModel::Input,
        };
        let noise = NoiseCovariances {
            process: vec![1e-10; 2],
            disturbance: vec![1e-4],
            measurement: vec![1e-8, 1e-4],
        };
        let gain = model.gain(&noise).unwrap();
        let mut f = KalmanFilter::new(model.clone(), &gain);
        let (x0, u) = (DVector::from_vec(vec![0.1, 0.5]), 2.0);
        f.reset(x0.as_slice());
        assert!(f.predict(&[u], None));
        f.skip_correction();
        let x1 = &model.a * &x0 + &model.b * u;
        assert!((DVector::from_column_slice(f.state()) - &x1).norm() < 1e-15);
        assert!(f.predict(&[u], None));
        f.skip_correction();
        let x2 = &model.a * &x1 + &model.b * u;
        assert!((DVector::from_column_slice(f.state()) - &x2).norm() < 1e-15);
        assert_eq!(f.disturbance(), &[0.0]);
    }
}
