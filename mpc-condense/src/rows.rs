//! Constraint rows common to both formulations: state bounds (hard, or softened by a slack)
//! and input-rate bounds.

use crate::grid::PredictionGrid;
use mpc_traits::mpc::MpcSpec;

/// Which side of a state bound a row enforces, and with which slack.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateRowKind {
    /// `lo ≤ x_k[i] ≤ hi` (condensed only: in the sparse form hard bounds are variable bounds).
    Hard,
    /// `x_k[i] + ε_{k,s} ≥ lo`, with `s` the soft index's position.
    SoftLower(usize),
    /// `x_k[i] − ε_{k,s} ≤ hi`.
    SoftUpper(usize),
}

/// One state-bound row of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateRow {
    /// State index `i`.
    pub state: usize,
    /// Side and slack.
    pub kind: StateRowKind,
}

/// The state-bound rows of one step (the same for every step), hard ones included if asked.
/// States without finite bounds get no row; a soft state gets one row per finite side.
/// Allocates (setup time); `O(nx·soft_indices.len())`.
pub fn state_rows_per_step(spec: &MpcSpec, include_hard: bool) -> Vec<StateRow> {
    let mut rows = Vec::new();
    for i in 0..spec.state_lower.len() {
        let (lo, hi) = (spec.state_lower[i], spec.state_upper[i]);
        match spec.soft_indices.iter().position(|&s| s == i) {
            Some(s) => {
                if lo.is_finite() {
                    rows.push(StateRow {
                        state: i,
                        kind: StateRowKind::SoftLower(s),
                    });
                }
                if hi.is_finite() {
                    rows.push(StateRow {
                        state: i,
                        kind: StateRowKind::SoftUpper(s),
                    });
                }
            }
            None if include_hard && (lo.is_finite() || hi.is_finite()) => rows.push(StateRow {
                state: i,
                kind: StateRowKind::Hard,
            }),
            None => {}
        }
    }
    rows
}

/// Bounds `(l, u)` of a state row whose left-hand side excludes `offset` (the free response
/// in the condensed form, 0 in the sparse form).
pub fn state_row_bounds(spec: &MpcSpec, row: StateRow, offset: f64) -> (f64, f64) {
    let (lo, hi) = (spec.state_lower[row.state], spec.state_upper[row.state]);
    match row.kind {
        StateRowKind::Hard => (lo - offset, hi - offset),
        StateRowKind::SoftLower(_) => (lo - offset, f64::INFINITY),
        StateRowKind::SoftUpper(_) => (f64::NEG_INFINITY, hi - offset),
    }
}

/// Inputs with at least one finite rate bound (each gets one rate row per step). Allocates
/// (setup time); `O(nu)`.
pub fn rate_inputs(spec: &MpcSpec) -> Vec<usize> {
    (0..spec.delta_lower.len())
        .filter(|&j| spec.delta_lower[j].is_finite() || spec.delta_upper[j].is_finite())
        .collect()
}

/// Bounds of the rate row of input `j` at step `k`: `u_k − u_{k−1} ∈ [Δlo, Δhi]` from
/// [`MpcSpec::rate_interval`], scaled by the steps the move spans: `first_step_scale` (the
/// time since `u₋₁` was applied, in steps) at `k = 0`, the grid's
/// [`PredictionGrid::move_steps`] at `k = 1`, 1 after. For `k = 0` the row is `u_0` alone and `u_{−1}`
/// moves to the bounds.
pub fn rate_row_bounds(
    spec: &MpcSpec,
    grid: &PredictionGrid,
    j: usize,
    k: usize,
    u_prev: &[f64],
    first_step_scale: f64,
) -> (f64, f64) {
    let (lo, hi) = match k {
        0 => spec.rate_interval(j, 0, first_step_scale),
        // `rate_interval` scales step 0 only; the grid's second move spans (T + dt)/2.
        1 if !grid.is_uniform() => spec.rate_interval(j, 0, grid.move_steps(1)),
        _ => spec.rate_interval(j, k, first_step_scale),
    };
    let shift = if k == 0 { u_prev[j] } else { 0.0 };
    (lo + shift, hi + shift)
}

/// Writes the rate-row bounds of every step into `l[start..]`, `u[start..]` (step-major,
/// `inputs.len()` rows per step). Only bounds change with `u_prev` and `first_step_scale`:
/// the row matrix is fixed. No allocation; `O(N·inputs.len())`. Panics if `l` or `u` is
/// shorter than `start + N·inputs.len()`.
#[allow(clippy::too_many_arguments)]
pub fn write_rate_bounds(
    spec: &MpcSpec,
    grid: &PredictionGrid,
    inputs: &[usize],
    u_prev: &[f64],
    first_step_scale: f64,
    start: usize,
    l: &mut [f64],
    u: &mut [f64],
) {
    let nr = inputs.len();
    for k in 0..spec.horizon {
        for (r, &j) in inputs.iter().enumerate() {
            let (lo, hi) = rate_row_bounds(spec, grid, j, k, u_prev, first_step_scale);
            l[start + k * nr + r] = lo;
            u[start + k * nr + r] = hi;
        }
    }
}
