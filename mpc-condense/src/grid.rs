//! The prediction grid: a first interval of one control period `T`, then steps of `dt`.
//!
//! # Why
//!
//! The controller re-solves every `T` and applies `u₀` for `T` only; the plan's later inputs
//! are a forecast on the model's own step `dt`. A grid of `N` equal steps of `dt` would
//! predict `u₀` held for `dt` (10× too long at 1 kHz with `dt = 10 ms`) and weigh the first
//! move as a full-step move. With σ = `T/dt`, the grid is
//!
//! ```text
//! t₀ = 0,   t₁ = T,   t_k = T + (k−1)·dt        h₀ = T,   h_k = dt (k ≥ 1)
//! ```
//!
//! and every term of the cost is the discretisation of its integral on that grid:
//!
//! - stage `k` (input `u_k`, state `x_{k+1}`) weighs `h_k/dt`: `σ·Q` on `x₁`, `σ·R` on `u₀`;
//! - `S` discretises `∫ u̇ᵀ s u̇ dt` with `S = s/dt`: `u_k` is the input held over interval
//!   `k`, so the move `Δu_k = u_k − u_{k−1}` spans the time between the two intervals'
//!   midpoints, `τ_k = (h_{k−1} + h_k)/2` (`h₋₁ = T`: `u₋₁` was applied over the last
//!   period) — `T` for `k = 0`, `(T + dt)/2` for `k = 1`, then `dt` — and it weighs
//!   `S·dt/τ_k`: `S/σ` for the first move, `S·2/(1 + σ)` for the second. A ramp sampled at
//!   the midpoints then pays exactly `∫ s u̇² dt`;
//! - the rate rows bound `Δu_k` by `rate·τ_k`: `σ·Δ` for `k = 0`, `(1 + σ)/2·Δ` for `k = 1`;
//! - stage 0's model is discretised over `T` ([`resample_stage`]).
//!
//! At `T = dt` (σ = 1) every scale is exactly `1.0` and stage 0 is the model's own: the QP
//! is bit-identical to the uniform grid's (tested).

use mpc_traits::error::ConfigError;
use mpc_traits::model::{LtiModel, ModelBase, Stage};
use nalgebra::{DMatrix, DVector};

/// The grid's shape: how long the first interval is, in prediction steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictionGrid {
    first: f64,
}

impl Default for PredictionGrid {
    fn default() -> Self {
        Self::uniform()
    }
}

impl PredictionGrid {
    /// `N` equal steps of `dt` (the loop runs at `1/dt`).
    pub fn uniform() -> Self {
        Self { first: 1.0 }
    }

    /// A first interval of `first_interval_steps = T/dt` prediction steps, then `dt` steps.
    /// Refused (a [`ConfigError`] naming `expected_period`) unless finite and > 0.
    pub fn with_first_interval(first_interval_steps: f64) -> Result<Self, ConfigError> {
        if first_interval_steps.is_finite() && first_interval_steps > 0.0 {
            Ok(Self {
                first: first_interval_steps,
            })
        } else {
            Err(ConfigError::new(
                "expected_period",
                format!(
                    "the first prediction interval (control period / dt) must be finite and > 0, got {first_interval_steps}"
                ),
            ))
        }
    }

    /// σ = `T/dt`.
    pub fn first_interval_steps(&self) -> f64 {
        self.first
    }

    /// True for `T = dt` exactly.
    pub fn is_uniform(&self) -> bool {
        self.first == 1.0
    }

    /// `h_k/dt`: the weight of stage `k`'s cost (`Q` on `x_{k+1}`, `R` on `u_k`).
    pub fn stage_scale(&self, k: usize) -> f64 {
        if k == 0 {
            self.first
        } else {
            1.0
        }
    }

    /// `τ_k/dt`: how many prediction steps the move `Δu_k` spans, midpoint to midpoint of
    /// the intervals of `u_{k−1}` and `u_k` (σ for `k = 0`, `(1 + σ)/2` for `k = 1`, else 1).
    /// The rate row of `Δu_k` is `this · [Δ_lo, Δ_hi]`.
    pub fn move_steps(&self, k: usize) -> f64 {
        match k {
            0 => self.first,
            1 => 0.5 * (1.0 + self.first),
            _ => 1.0,
        }
    }

    /// `dt/τ_k`: the factor on `S` for the move `Δu_k` (exactly 1 on the uniform grid).
    pub fn move_weight_scale(&self, k: usize) -> f64 {
        if k <= 1 && !self.is_uniform() {
            1.0 / self.move_steps(k)
        } else {
            1.0
        }
    }

    /// The step of the previous plan that warm starts step 0 of this cycle's, given the
    /// plan's age in steps ([`MpcInput::plan_age_steps`](mpc_traits::mpc::MpcInput::plan_age_steps)).
    /// On a non-uniform grid step 0 is `[T, 2T)` in the old plan's time, which is inside its
    /// step 1 (`[T, T + dt)`); later steps shift by the age.
    pub fn warm_source_of_first(&self, age: usize) -> usize {
        if self.is_uniform() {
            age
        } else {
            1
        }
    }
}

/// A model whose stage 0 spans `T` and whose later stages are the base model's (`dt`).
/// The base's stage `k ≥ 1` keeps its matrices (for a time-varying model linearised at
/// `k·dt`, the grid's stage `k` starts at `T + (k−1)·dt`, less than one step earlier).
pub struct GridModel<'a> {
    base: &'a dyn ModelBase,
    first: Option<LtiModel>,
}

impl<'a> GridModel<'a> {
    /// Stage 0 of `base` resampled to the grid's first interval ([`resample_stage`]); on a
    /// uniform grid the base itself, untouched (no allocation). Refused, naming `A_data`, as
    /// [`resample_stage`] refuses; resampling allocates and costs as it does there.
    pub fn new(base: &'a dyn ModelBase, grid: PredictionGrid) -> Result<Self, ConfigError> {
        let first = if grid.is_uniform() {
            None
        } else {
            let s = base.stage(0);
            let (a, b, c) = resample_stage(s.a, s.b, s.c, grid.first_interval_steps())?;
            Some(LtiModel::new(a, b, c).map_err(|e| ConfigError::new("A_data", e.to_string()))?)
        };
        Ok(Self { base, first })
    }
}

impl<'a> GridModel<'a> {
    /// The staged model a formulation is built from: [`new`](Self::new), or for a model
    /// that will change (`time_varying` builds) `base` as it is, stage 0 not resampled — its
    /// first update (before any solve) brings stage 0 over the first interval, so resampling
    /// the configured one would be wasted, and it fails for stiff models whose `dt`
    /// transition has eigenvalues near 0. Refused only as [`new`](Self::new) is.
    pub fn for_build(
        base: &'a dyn ModelBase,
        grid: PredictionGrid,
        time_varying: bool,
    ) -> Result<Self, ConfigError> {
        if time_varying {
            Ok(Self { base, first: None })
        } else {
            Self::new(base, grid)
        }
    }
}

/// Checks that a model given to `update_model` has the solver's sizes (`nx`, `nu`): refused
/// with [`SolverError::Dimension`](mpc_traits::SolverError::Dimension) naming `model (nx)` or
/// `model (nu)`. `O(1)`, no allocation.
pub fn check_model_size(
    staged: &dyn ModelBase,
    nx: usize,
    nu: usize,
) -> Result<(), mpc_traits::SolverError> {
    for (what, expected, got) in [
        ("model (nx)", nx, staged.nx()),
        ("model (nu)", nu, staged.nu()),
    ] {
        if expected != got {
            return Err(mpc_traits::SolverError::Dimension {
                what,
                expected,
                got,
            });
        }
    }
    Ok(())
}

impl ModelBase for GridModel<'_> {
    fn nx(&self) -> usize {
        self.base.nx()
    }
    fn nu(&self) -> usize {
        self.base.nu()
    }
    fn stage(&self, k: usize) -> Stage<'_> {
        match (&self.first, k) {
            (Some(m), 0) => m.stage(0),
            _ => self.base.stage(k),
        }
    }
    fn is_time_invariant(&self) -> bool {
        self.first.is_none() && self.base.is_time_invariant()
    }
}

/// `(A, B, c)` of one stage.
pub type StageMatrices = (DMatrix<f64>, DMatrix<f64>, DVector<f64>);

/// The augmented ZOH matrix `[[A, B, c], [0, I, 0], [0, 0, 1]]` of one stage.
fn augmented(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DVector<f64>) -> DMatrix<f64> {
    let (nx, nu) = (a.nrows(), b.ncols());
    let mut m = DMatrix::identity(nx + nu + 1, nx + nu + 1);
    m.view_mut((0, 0), (nx, nx)).copy_from(a);
    m.view_mut((0, nx), (nx, nu)).copy_from(b);
    m.view_mut((0, nx + nu), (nx, 1)).copy_from(c);
    m
}

/// Principal square root by the Denman–Beavers iteration (`None` if it breaks down, as for
/// an eigenvalue on the closed negative real axis).
fn sqrtm(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let (mut y, mut z) = (a.clone(), DMatrix::identity(n, n));
    for _ in 0..100 {
        let (yi, zi) = (y.clone().try_inverse()?, z.clone().try_inverse()?);
        let y_next = (&y + zi) * 0.5;
        let z_next = (&z + yi) * 0.5;
        let change = (&y_next - &y).norm() / y_next.norm();
        y = y_next;
        z = z_next;
        if change < 1e-15 {
            return Some(y);
        }
    }
    None
}

/// Principal logarithm by inverse scaling and squaring: square roots until `‖X − I‖ ≤ 0.05`,
/// then the series of `log(I + E)`, times `2^k`.
fn logm(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = m.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let mut x = m.clone();
    let mut roots = 0;
    while (&x - &eye).norm() > 0.05 {
        x = sqrtm(&x)?;
        roots += 1;
        if roots > 60 {
            return None;
        }
    }
    let e = &x - &eye;
    let (mut term, mut sum) = (e.clone(), e.clone());
    // ‖E‖ ≤ 0.05: the 24th term is below 1e-32.
    for j in 2..=24 {
        term = &term * &e;
        let sign = if j % 2 == 0 { -1.0 } else { 1.0 };
        sum += &term * (sign / j as f64);
    }
    Some(sum * 2f64.powi(roots))
}

/// Stage `(A, B, c)` over one step resampled to `steps` steps (`steps = T/dt`), for an input
/// held over the interval: with `M` the augmented matrix `[[A, B, c], [0, I, 0], [0, 0, 1]]`,
/// the result is the top rows of `M^steps = exp(steps · log M)`.
///
/// This is exact for a model that is the zero-order hold of a continuous one over `dt`
/// (every URDF model here is: `M = exp(M_c·dt)`, so `M^σ = exp(M_c·σ·dt)`, the ZOH over
/// `T`), and it needs nothing but the discrete matrices, so a user's `A_data`/`B_data` get
/// the same treatment. Refused (naming `A_data`) when `M` has no real principal logarithm
/// (an eigenvalue of `A` on the negative real axis: no continuous model with a held input
/// samples to it, so there is nothing to resample) or the result does not check out.
///
/// Allocates (setup time). Cost `O((nx + nu)³)` per matrix product or inverse, for the square
/// roots of the logarithm (at most 60, each at most 100 Denman–Beavers steps of two inverses),
/// its 23 series terms and two exponentials. Panics unless `b` and `c` have `A`'s rows.
pub fn resample_stage(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DVector<f64>,
    steps: f64,
) -> Result<StageMatrices, ConfigError> {
    let (nx, nu) = (a.nrows(), b.ncols());
    let m = augmented(a, b, c);
    let refuse = |why: &str| {
        ConfigError::new(
            "A_data",
            format!(
                "cannot resample stage 0 to the control period ({steps} prediction steps): {why}; run the loop at 1/dt, or give a model whose A has no eigenvalue on the negative real axis"
            ),
        )
    };
    let log = logm(&m).ok_or_else(|| refuse("the matrix logarithm does not converge"))?;
    let back = log.clone().exp();
    let residual = (&back - &m).norm() / m.norm();
    if residual.is_nan() || residual >= 1e-9 {
        return Err(refuse(&format!(
            "exp(log M) misses M by {residual:.1e} (relative)"
        )));
    }
    let mt = (log * steps).exp();
    if mt.iter().any(|v| !v.is_finite()) {
        return Err(refuse("the result is not finite"));
    }
    Ok((
        mt.view((0, 0), (nx, nx)).clone_owned(),
        mt.view((0, nx), (nx, nu)).clone_owned(),
        mt.view((0, nx + nu), (nx, 1)).column(0).clone_owned(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{dmatrix, dvector};

    /// ZOH of `ẋ = A x + B u + c` over `h` by the augmented exponential.
    fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DVector<f64>, h: f64) -> DMatrix<f64> {
        let (nx, nu) = (a.nrows(), b.ncols());
        let mut m = DMatrix::zeros(nx + nu + 1, nx + nu + 1);
        m.view_mut((0, 0), (nx, nx)).copy_from(&(a * h));
        m.view_mut((0, nx), (nx, nu)).copy_from(&(b * h));
        m.view_mut((0, nx + nu), (nx, 1)).copy_from(&(c * h));
        m.exp()
    }

    #[test]
    fn resampling_a_zoh_model_is_the_zoh_over_the_new_interval() {
        // An unstable, coupled plant with drift (an upright double pendulum's shape).
        let ac = dmatrix![0.0, 1.0, 0.0, 0.0;
                          30.0, -0.5, -12.0, 0.1;
                          0.0, 0.0, 0.0, 1.0;
                          -25.0, 0.2, 40.0, -0.7];
        let bc = dmatrix![0.0, 0.0; 8.0, -11.0; 0.0, 0.0; -11.0, 25.0];
        let cc = dvector![0.0, 0.3, 0.0, -0.2];
        let dt = 0.01;
        let md = zoh(&ac, &bc, &cc, dt);
        let (ad, bd, cd) = (
            md.view((0, 0), (4, 4)).clone_owned(),
            md.view((0, 4), (4, 2)).clone_owned(),
            md.view((0, 6), (4, 1)).column(0).clone_owned(),
        );
        for steps in [0.1, 0.2, 0.5, 2.0] {
            let exact = zoh(&ac, &bc, &cc, steps * dt);
            let (a, b, c) = resample_stage(&ad, &bd, &cd, steps).unwrap();
            let err_a = (&a - exact.view((0, 0), (4, 4))).norm();
            let err_b = (&b - exact.view((0, 4), (4, 2))).norm();
            let err_c = (&c - exact.view((0, 6), (4, 1)).column(0)).norm();
            assert!(
                err_a < 1e-11 && err_b < 1e-11 && err_c < 1e-11,
                "σ = {steps}: {err_a:e} {err_b:e} {err_c:e}"
            );
        }
    }

    #[test]
    fn a_model_with_no_real_logarithm_is_refused_naming_a_data() {
        let e = resample_stage(&dmatrix![-1.0], &dmatrix![1.0], &dvector![0.0], 0.1).unwrap_err();
        assert_eq!(e.field, "A_data");
    }

    #[test]
    fn the_uniform_grid_changes_nothing() {
        let g = PredictionGrid::uniform();
        for k in 0..4 {
            assert_eq!(g.stage_scale(k), 1.0);
            assert_eq!(g.move_steps(k), 1.0);
            assert_eq!(g.move_weight_scale(k), 1.0);
        }
        assert_eq!(g.warm_source_of_first(1), 1);
        assert!(PredictionGrid::with_first_interval(0.0).is_err());
        assert!(PredictionGrid::with_first_interval(f64::NAN).is_err());
    }
}
