//! Weight matrices shared by both formulations: the per-step state weight and the terminal
//! weight `P_N`.

use crate::dare::solve_dare;
use mpc_traits::error::ConfigError;
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::{TerminalCost, Weights};
use nalgebra::DMatrix;

/// `P_N` for the given terminal cost (see [`TerminalCost`]).
///
/// For [`TerminalCost::Dare`] the Riccati equation is solved for the dynamics of the last
/// stage (`k = N−1`; for an LTI model, the model), and `P_N = P_∞ − Q` so that the total
/// weight on `x_N`, `Q + P_N`, is the infinite-horizon cost-to-go `P_∞`. `model` is the
/// model on steps of `dt` (not resampled to the control period): past the horizon the plan
/// continues on `dt` steps, so `P_N` does not depend on the controller's period.
///
/// Returns `P_N` (`nx × nx`, symmetric). Refused (naming `terminal`) for `Dare` when an
/// input weight is not positive or the DARE has no solution ([`solve_dare`]).
/// Cost: `O(nx²)` for `None` / `ScaledQ`, one DARE (`O(nx³)` per doubling step) for `Dare`;
/// allocates.
pub fn terminal_weight(
    model: &dyn ModelBase,
    horizon: usize,
    terminal: TerminalCost,
    weights: &Weights,
) -> Result<DMatrix<f64>, ConfigError> {
    let nx = model.nx();
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&weights.q));
    match terminal {
        TerminalCost::None => Ok(DMatrix::zeros(nx, nx)),
        TerminalCost::ScaledQ(f) => Ok(q * f),
        TerminalCost::Dare => {
            if weights.r.iter().any(|r| *r <= 0.0) {
                return Err(ConfigError::new(
                    "terminal",
                    "the DARE terminal weight needs every input weight (weights.r) > 0",
                ));
            }
            let stage = model.stage(horizon.saturating_sub(1));
            let r = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&weights.r));
            let p = solve_dare(stage.a, stage.b, &q, &r)
                .map_err(|e| ConfigError::new("terminal", e.to_string()))?;
            let pn = p - q;
            Ok((&pn + pn.transpose()) * 0.5)
        }
    }
}

/// The weight on `x_k` in the stacked cost: `scale·Q` for `k < N`, `scale·Q + P_N` for
/// `k = N` (`k` is 1-based as in the cost; `step = k − 1`; `scale` the stage's
/// [`PredictionGrid::stage_scale`](crate::grid::PredictionGrid::stage_scale), exactly 1 on a
/// uniform grid). `P_N`, the cost-to-go of the `dt` tail past the horizon, is not scaled.
pub fn state_weight_entry(
    q: &[f64],
    terminal: &DMatrix<f64>,
    step: usize,
    horizon: usize,
    scale: f64,
    (i, j): (usize, usize),
) -> f64 {
    let diag = if i == j { q[i] * scale } else { 0.0 };
    if step + 1 == horizon {
        diag + terminal[(i, j)]
    } else {
        diag
    }
}

/// Copies weight values into `dst` in place (lengths are equal by construction: no
/// allocation; `O(nx + nu)`). Panics if a length differs.
pub fn copy_weights(dst: &mut Weights, src: &Weights) {
    dst.q.copy_from_slice(&src.q);
    dst.r.copy_from_slice(&src.r);
    dst.s.copy_from_slice(&src.s);
}
