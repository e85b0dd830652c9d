//! The estimator's design, off the real-time thread: the augmented model, its observability
//! and the steady-state Kalman gain from the filter's Riccati equation.

use mpc_condense::dare::solve_dare;
use mpc_config::estimator::{DisturbanceModel, NoiseCovariances};
use mpc_traits::ConfigError;
use nalgebra::{DMatrix, DVector};

/// The model the filter predicts with, over one control period `T`, and the structure of
/// its disturbance. [`augmented`](Self::augmented), [`check_observable`](Self::check_observable)
/// and [`gain`](Self::gain) panic when `a` is not square or `b` does not have nx rows.
#[derive(Debug, Clone)]
pub struct EstimatorModel {
    /// `A` over `T`, nx × nx.
    pub a: DMatrix<f64>,
    /// `B` over `T`, nx × nu.
    pub b: DMatrix<f64>,
    /// `c` over `T`, nx.
    pub c: DVector<f64>,
    /// The disturbance model.
    pub disturbance: DisturbanceModel,
}

/// The steady-state gain and the a priori error covariance it came from.
#[derive(Debug, Clone)]
pub struct KalmanGain {
    /// `L`, `(nx + n_d) × nx`: the correction `x̂ = x̂⁻ + L (y − C x̂⁻)`.
    pub gain: DMatrix<f64>,
    /// `P`, the stationary a priori error covariance of the augmented state.
    pub covariance: DMatrix<f64>,
}

impl EstimatorModel {
    /// States.
    pub fn nx(&self) -> usize {
        self.a.nrows()
    }

    /// Inputs.
    pub fn nu(&self) -> usize {
        self.b.ncols()
    }

    /// Disturbance states `n_d`.
    pub fn nd(&self) -> usize {
        self.disturbance.count(self.nx(), self.nu())
    }

    /// `B_d` (nx × n_d): how the disturbance enters the dynamics. Allocates.
    pub fn b_d(&self) -> DMatrix<f64> {
        match self.disturbance {
            DisturbanceModel::Input => self.b.clone(),
            _ => DMatrix::zeros(self.nx(), self.nd()),
        }
    }

    /// `C_d` (nx × n_d): how the disturbance enters the measurement (`y = x + C_d d`).
    /// Allocates.
    pub fn c_d(&self) -> DMatrix<f64> {
        let mut c = DMatrix::zeros(self.nx(), self.nd());
        if self.disturbance == DisturbanceModel::Output {
            for j in 0..self.nd() {
                c[(2 * j, j)] = 1.0;
            }
        }
        c
    }

    /// The augmented pair `(A_a, C_a)` of `[x; d]`: `A_a = [[A, B_d], [0, I]]`,
    /// `C_a = [I, C_d]`. Allocates.
    pub fn augmented(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let (nx, nd) = (self.nx(), self.nd());
        let mut aa = DMatrix::identity(nx + nd, nx + nd);
        aa.view_mut((0, 0), (nx, nx)).copy_from(&self.a);
        aa.view_mut((0, nx), (nx, nd)).copy_from(&self.b_d());
        let mut ca = DMatrix::zeros(nx, nx + nd);
        ca.view_mut((0, 0), (nx, nx)).fill_with_identity();
        ca.view_mut((0, nx), (nx, nd)).copy_from(&self.c_d());
        (aa, ca)
    }

    /// Checks that every disturbance can be estimated. The state is measured (`C = I`), so
    /// the augmented model is observable iff `[[A − I, B_d], [I, C_d]]` has full column rank
    /// (the only new mode is the disturbances' eigenvalue 1). A null vector names the
    /// disturbance that a change of the state can mimic: [`ConfigError`] on `disturbance`.
    /// Allocates; an SVD of `2nx × (nx + n_d)`, `O(nx·(nx + n_d)²)`.
    pub fn check_observable(&self) -> Result<(), ConfigError> {
        let (nx, nd) = (self.nx(), self.nd());
        if nd == 0 {
            return Ok(());
        }
        let mut m = DMatrix::zeros(2 * nx, nx + nd);
        let a_minus_i = &self.a - DMatrix::identity(nx, nx);
        m.view_mut((0, 0), (nx, nx)).copy_from(&a_minus_i);
        m.view_mut((0, nx), (nx, nd)).copy_from(&self.b_d());
        m.view_mut((nx, 0), (nx, nx)).fill_with_identity();
        m.view_mut((nx, nx), (nx, nd)).copy_from(&self.c_d());
        let svd = m.svd(false, true);
        let Some(v_t) = svd.v_t else {
            return Err(ConfigError::new(
                "disturbance",
                "the observability check failed (SVD)",
            ));
        };
        let s = &svd.singular_values;
        let scale = s.max().max(1.0);
        let (k, smin) =
            s.iter().enumerate().fold(
                (0, f64::INFINITY),
                |b, (i, &v)| if v < b.1 { (i, v) } else { b },
            );
        if smin > 1e-9 * scale {
            return Ok(());
        }
        let null = v_t.row(k);
        let (j, _) = (0..nd).fold((0, -1.0), |b, j| {
            let w = null[nx + j].abs();
            if w > b.1 {
                (j, w)
            } else {
                b
            }
        });
        let why = match self.disturbance {
            DisturbanceModel::Input => format!(
                "input disturbance {j} cannot be estimated: column {j} of B is zero or a combination of the other columns, so its effect cannot be told from the other inputs'"
            ),
            _ => format!(
                "output disturbance {j} (an offset of position state {}) cannot be estimated: the model holds that position at rest without effort (A has no stiffness there), so a constant offset is indistinguishable from the arm standing elsewhere; use disturbance: input",
                2 * j
            ),
        };
        Err(ConfigError::new("disturbance", why))
    }

    /// The steady-state gain for `noise`: `P = A_a P A_aᵀ − A_a P C_aᵀ (C_a P C_aᵀ + V)⁻¹
    /// C_a P A_aᵀ + diag(W, W_d)` (the control DARE of `(A_aᵀ, C_aᵀ)`, solved by
    /// [`solve_dare`]), `L = P C_aᵀ (C_a P C_aᵀ + V)⁻¹`.
    ///
    /// Refused ([`ConfigError`]): a disturbance that cannot be estimated
    /// ([`check_observable`](Self::check_observable), on `disturbance`), no stabilising
    /// solution (on `estimator`), an innovation covariance that is not positive definite
    /// (on `estimator_measurement_noise`), a gain that is not finite (on `estimator`).
    /// Allocates (configure time); `O((nx + n_d)³)` per doubling step of [`solve_dare`].
    /// Panics when `noise` does not fit the model: nx measurement variances, and nx + n_d
    /// process and disturbance variances together (a validated configuration fits).
    pub fn gain(&self, noise: &NoiseCovariances) -> Result<KalmanGain, ConfigError> {
        self.check_observable()?;
        let (aa, ca) = self.augmented();
        let w: Vec<f64> = noise
            .process
            .iter()
            .chain(&noise.disturbance)
            .copied()
            .collect();
        let q = DMatrix::from_diagonal(&DVector::from_vec(w));
        let r = DMatrix::from_diagonal(&DVector::from_column_slice(&noise.measurement));
        let p = solve_dare(&aa.transpose(), &ca.transpose(), &q, &r).map_err(|e| {
            ConfigError::new(
                "estimator",
                format!("the Kalman filter's Riccati equation has no stabilising solution for these noise covariances: {e}"),
            )
        })?;
        let s = &ca * &p * ca.transpose() + &r;
        let s_inv = s.cholesky().map(|c| c.inverse()).ok_or_else(|| {
            ConfigError::new(
                "estimator_measurement_noise",
                "the innovation covariance C P Cᵀ + V is not positive definite",
            )
        })?;
        let gain = &p * ca.transpose() * s_inv;
        if gain.iter().any(|v| !v.is_finite()) {
            return Err(ConfigError::new(
                "estimator",
                "the Kalman gain is not finite",
            ));
        }
        Ok(KalmanGain {
            gain,
            covariance: p,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    fn noise(w: &[f64], wd: &[f64], v: &[f64]) -> NoiseCovariances {
        NoiseCovariances {
            process: w.to_vec(),
            disturbance: wd.to_vec(),
            measurement: v.to_vec(),
        }
    }

    #[test]
    fn scalar_gain_matches_the_closed_form() {
        // x⁺ = a x + w, y = x + v: p = a²p − a²p²/(p + r) + q ⇒ p² + (r − a²r − q)p − qr = 0,
        // and the filter gain is l = p / (p + r).
        let (a, q, r) = (0.9_f64, 0.04_f64, 0.25_f64);
        let (bq, cq) = (r - a * a * r - q, -q * r);
        let p = (-bq + (bq * bq - 4.0 * cq).sqrt()) / 2.0;
        let m = EstimatorModel {
            a: dmatrix![a],
            b: dmatrix![1.0],
            c: DVector::zeros(1),
            disturbance: DisturbanceModel::None,
        };
        let k = m.gain(&noise(&[q], &[], &[r])).unwrap();
        assert!(
            (k.covariance[(0, 0)] - p).abs() < 1e-12,
            "{} vs {p}",
            k.covariance
        );
        assert!((k.gain[(0, 0)] - p / (p + r)).abs() < 1e-12);
    }

    #[test]
    fn input_disturbance_of_an_integrator_matches_the_riccati_recursion() {
        // x⁺ = x + (u + d), d⁺ = d, y = x: the gain of the doubling solver against the
        // covariance recursion P ← A(P − P Cᵀ (C P Cᵀ + V)⁻¹ C P)Aᵀ + W run to convergence.
        let (w, wd, v) = (1e-6, 1e-3, 1e-2);
        let m = EstimatorModel {
            a: dmatrix![1.0],
            b: dmatrix![1.0],
            c: DVector::zeros(1),
            disturbance: DisturbanceModel::Input,
        };
        let k = m.gain(&noise(&[w], &[wd], &[v])).unwrap();
        let (aa, ca) = m.augmented();
        let q = DMatrix::from_diagonal(&nalgebra::dvector![w, wd]);
        let mut p = DMatrix::<f64>::identity(2, 2);
        for _ in 0..200_000 {
            let s = (&ca * &p * ca.transpose())[(0, 0)] + v;
            let pc = &p * ca.transpose();
            p = &aa * (&p - &pc * pc.transpose() / s) * aa.transpose() + &q;
        }
        let s = (&ca * &p * ca.transpose())[(0, 0)] + v;
        let l = &p * ca.transpose() / s;
        assert!((&k.gain - &l).norm() < 1e-9 * l.norm(), "{} vs {l}", k.gain);
        // Both components nonzero: the disturbance is estimated.
        assert!(k.gain[(1, 0)] > 0.0);
    }

    #[test]
    fn an_input_without_effect_is_named() {
        let m = EstimatorModel {
            a: dmatrix![1.0, 0.01; 0.0, 1.0],
            b: dmatrix![0.0, 0.0; 0.01, 0.0],
            c: DVector::zeros(2),
            disturbance: DisturbanceModel::Input,
        };
        let e = m
            .gain(&noise(&[1e-6; 2], &[1e-3; 2], &[1e-4; 2]))
            .unwrap_err();
        assert_eq!(e.field, "disturbance");
        assert!(e.message.contains("input disturbance 1"), "{e}");
    }

    #[test]
    fn an_output_offset_of_a_free_joint_is_named() {
        // A double integrator: a constant position offset looks like the joint resting
        // elsewhere.
        let m = EstimatorModel {
            a: dmatrix![1.0, 0.01; 0.0, 1.0],
            b: dmatrix![0.00005; 0.01],
            c: DVector::zeros(2),
            disturbance: DisturbanceModel::Output,
        };
        let e = m.gain(&noise(&[1e-6; 2], &[1e-3], &[1e-4; 2])).unwrap_err();
        assert!(e.message.contains("output disturbance 0"), "{e}");
        // With stiffness (a spring to the origin) the offset is observable.
        let stiff = EstimatorModel {
            a: dmatrix![1.0, 0.01; -0.1, 1.0],
            ..m
        };
        assert!(stiff.gain(&noise(&[1e-6; 2], &[1e-3], &[1e-4; 2])).is_ok());
    }
}
