//! The input reference of `input_reference: model`: the input the prediction model needs to
//! follow the state reference, which the diagonal input weight `R` then weighs the plan around
//! (`(u_k − ū_k)ᵀ R (u_k − ū_k)`, [`MpcInput::input_reference`](mpc_traits::mpc::MpcInput)).
//!
//! For stage `k ≥ 1`, from the reference states `r_k` and `r_{k+1}` one step `dt` apart and that
//! stage's dynamics `x_{k+1} = A_k x_k + B_k u_k + c_k`:
//!
//! ```text
//! ū_k = argmin_u ‖B_k u − (r_{k+1} − A_k r_k − c_k)‖² = (B_kᵀB_k + εI)⁻¹ B_kᵀ (r_{k+1} − A_k r_k − c_k)
//! ```
//!
//! — the inverse dynamics of the discretised model along the reference: for an arm at rest the
//! effort that holds it against gravity, along a trajectory that plus the effort that
//! accelerates it. Stage 0 spans the control period `T = σ·dt`, not `dt`, and has no reference
//! state at its start: its `ū` is the line through stage 1's and stage 2's, taken at stage 0's
//! midpoint (`ū₀ = ū₁ + (1 + σ)/2 · (ū₁ − ū₂)`; with `N = 2` stage 1's, with `N = 1` the input
//! that holds `r₁`). Taking stage 1's as it is would lag a changing feed-forward by a step, an
//! input error that the feedback then settles against. `ε` is
//! `10⁻¹²` of `BᵀB`'s mean diagonal, so that an input the model cannot move (a zero column of
//! `B`) gets `ū = 0` instead of a failure. Without this term `R` weighs the input itself, and a
//! plan that needs a holding effort settles short of the reference by that weight.

use mpc_condense::small::{cholesky_in_place, cholesky_solve};
use mpc_traits::model::ModelBase;

/// `ū₀ … ū_{N−1}` and the scratch of its least-squares solves, sized at configure.
#[derive(Debug, Clone)]
pub(crate) struct ModelInputReference {
    nx: usize,
    nu: usize,
    /// `N · nu` values.
    values: Vec<f64>,
    /// `BᵀB` (`nu × nu`, row-major; factored in place by `mpc_condense::small`), `r_{k+1} − A r_k − c` (`nx`), and the
    /// right-hand side `Bᵀ(…)` (`nu`), solved in place.
    gram: Vec<f64>,
    residual: Vec<f64>,
    rhs: Vec<f64>,
}

impl ModelInputReference {
    /// Buffers for `nx` states, `nu` inputs and `horizon` stages. Allocates (configure).
    pub(crate) fn new(nx: usize, nu: usize, horizon: usize) -> Self {
        Self {
            nx,
            nu,
            values: vec![0.0; nu * horizon],
            gram: vec![0.0; nu * nu],
            residual: vec![0.0; nx],
            rhs: vec![0.0; nu],
        }
    }

    /// Computes `ū` (module docs) for the state reference `reference` (`nx` values: one
    /// setpoint for every step, or `N · nx`: `r₁ … r_N`) on `model`'s stages, stage 0 spanning
    /// `first_step_scale = T/dt` steps. No allocation; `O(N · nx · nu · (nx + nu))`.
    pub(crate) fn compute(
        &mut self,
        model: &dyn ModelBase,
        reference: &[f64],
        first_step_scale: f64,
    ) -> &[f64] {
        let (nx, nu) = (self.nx, self.nu);
        let horizon = self.values.len() / nu;
        let r = |k: usize| {
            // r_k for k = 1 … N: the setpoint, or step k − 1 of the trajectory.
            let at = if reference.len() == nx { 0 } else { k - 1 };
            &reference[at * nx..(at + 1) * nx]
        };
        if horizon == 1 {
            self.solve_stage(model, 0, r(1), r(1));
            return &self.values;
        }
        for k in 1..horizon {
            self.solve_stage(model, k, r(k), r(k + 1));
        }
        // Stage 1's midpoint is (1 + σ)/2 steps after stage 0's.
        let lead = if horizon > 2 {
            0.5 * (1.0 + first_step_scale)
        } else {
            0.0
        };
        for j in 0..nu {
            let (u1, u2) = (
                self.values[nu + j],
                self.values[(2 * nu + j).min(nu * horizon - 1)],
            );
            self.values[j] = u1 + lead * (u1 - u2);
        }
        &self.values
    }

    /// `ū_k` of stage `k` from `from = r_k` to `to = r_{k+1}`, into `values`.
    fn solve_stage(&mut self, model: &dyn ModelBase, k: usize, from: &[f64], to: &[f64]) {
        let (nx, nu) = (self.nx, self.nu);
        let st = model.stage(k);
        for (i, (res, target)) in self.residual.iter_mut().zip(to).enumerate() {
            let ar: f64 = (0..nx).map(|j| st.a[(i, j)] * from[j]).sum();
            *res = target - ar - st.c[i];
        }
        for p in 0..nu {
            self.rhs[p] = (0..nx).map(|i| st.b[(i, p)] * self.residual[i]).sum();
            for q in 0..nu {
                self.gram[p * nu + q] = (0..nx).map(|i| st.b[(i, p)] * st.b[(i, q)]).sum();
            }
        }
        let mean_diagonal = (0..nu).map(|p| self.gram[p * nu + p]).sum::<f64>() / nu as f64;
        let eps = 1e-12 * mean_diagonal + f64::MIN_POSITIVE;
        for p in 0..nu {
            self.gram[p * nu + p] += eps;
        }
        // The regularised Gram matrix is positive definite unless `B` holds a non-finite
        // value; then ū = 0 rather than a NaN.
        match cholesky_in_place(&mut self.gram, nu) {
            Ok(()) => cholesky_solve(&self.gram, nu, &mut self.rhs),
            Err(_) => self.rhs.fill(0.0),
        }
        self.values[k * nu..(k + 1) * nu].copy_from_slice(&self.rhs);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mpc_traits::model::LtiModel;
    use nalgebra::{dmatrix, dvector};

    /// A mass under gravity, Euler-discretised: x = (p, v), v⁺ = v + dt (u − g).
    fn falling_mass(dt: f64) -> LtiModel {
        LtiModel::new(
            dmatrix![1.0, dt; 0.0, 1.0],
            dmatrix![0.0; dt],
            dvector![0.0, -9.81 * dt],
        )
        .unwrap()
    }

    #[test]
    fn a_setpoint_takes_the_holding_input_at_every_stage() {
        let mut ir = ModelInputReference::new(2, 1, 4);
        let u = ir.compute(&falling_mass(0.01), &[0.3, 0.0], 1.0);
        for v in u {
            assert!((v - 9.81).abs() < 1e-9, "{u:?}");
        }
        let mut one = ModelInputReference::new(2, 1, 1);
        assert!((one.compute(&falling_mass(0.01), &[0.3, 0.0], 1.0)[0] - 9.81).abs() < 1e-9);
    }

    #[test]
    fn a_trajectory_adds_the_effort_that_accelerates_it() {
        // v grows by 0.02 per 10 ms step: an acceleration of 2, so ū = 9.81 + 2 (unit mass).
        let dt = 0.01;
        let reference: Vec<f64> = (1..=3).flat_map(|k| [0.0, 0.02 * k as f64]).collect();
        let mut ir = ModelInputReference::new(2, 1, 3);
        let u = ir.compute(&falling_mass(dt), &reference, 1.0).to_vec();
        for v in &u {
            assert!((v - 11.81).abs() < 1e-9, "{u:?}");
        }
    }

    #[test]
    fn an_input_the_model_cannot_move_gets_zero() {
        let m = LtiModel::new(
            dmatrix![1.0, 0.0; 0.0, 1.0],
            dmatrix![0.0, 0.0; 1.0, 0.0],
            dvector![0.0, -1.0],
        )
        .unwrap();
        let mut ir = ModelInputReference::new(2, 2, 2);
        let u = ir.compute(&m, &[0.0, 0.0], 0.1).to_vec();
        assert!((u[0] - 1.0).abs() < 1e-9 && u[1] == 0.0, "{u:?}");
        assert!(u.iter().all(|v| v.is_finite()));
    }
}
