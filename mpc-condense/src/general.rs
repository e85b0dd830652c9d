//! The general terms of [`mpc_traits::terms`] expanded stage by stage, once, for every
//! formulation and structured solver: the output cost as Hessian blocks and reference maps
//! ([`StageCosts`]), the general and terminal rows as a row list with their slacks
//! ([`GeneralRowList`]), and each slack's penalty ([`slack_penalties`]).
//!
//! # The output cost, expanded
//!
//! Stage `k` (`u_k`, `x_{k+1}`) with the grid's stage weight `w_k`, reference `r = r_{k+1}`
//! and `ŷ = E_k r` (`E_k = C_k` for a state reference, `[I; 0]` for an output-space one):
//!
//! ```text
//! w_k (C x + D u − E r)ᵀ W (C x + D u − E r)
//!   = xᵀ Qxx x + 2 xᵀ Qxu u + uᵀ Quu u − 2 xᵀ Lx r − 2 uᵀ Lu r + rᵀ K r
//! Qxx = w CᵀWC   Qxu = w CᵀWD   Quu = w DᵀWD   Lx = w CᵀWE   Lu = w DᵀWE   K = w EᵀWE
//! ```
//!
//! The terminal output `(C_N x_N − E_N r_N)ᵀ W_N (…)` (not scaled: like `P_N` it is the tail
//! past the horizon) is added to the blocks of stage `N−1`, whose state is `x_N`.

use crate::grid::PredictionGrid;
use mpc_traits::mpc::MpcSpec;
use mpc_traits::terms::SoftRow;

mod costs;

pub use costs::{StageCost, StageCosts};

/// Which side of a general or terminal row a QP row enforces, and with which slack.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowSide {
    /// `lower ≤ row ≤ upper`.
    Hard,
    /// `row + ε ≥ lower` (`ε` the row's slack, by its position in the step's slacks).
    SoftLower(usize),
    /// `row − ε ≤ upper`.
    SoftUpper(usize),
}

impl RowSide {
    /// The slack and its coefficient in the row: `+1` on a soft lower side, `−1` on an
    /// upper side; `None` on a hard row.
    pub fn slack(self) -> Option<(usize, f64)> {
        match self {
            RowSide::Hard => None,
            RowSide::SoftLower(e) => Some((e, 1.0)),
            RowSide::SoftUpper(e) => Some((e, -1.0)),
        }
    }
}

/// One QP row made from a general (or terminal) row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GeneralRow {
    /// Index of the row in `G_k` (or `G_N`).
    pub row: usize,
    /// Side and slack.
    pub side: RowSide,
}

/// The QP rows of the general rows of one step and of the terminal set: a hard row is one QP
/// row with both bounds, a soft row two (one per side, sharing the slack; an infinite side is
/// a row with an infinite bound). Slacks are numbered as [`MpcSpec::n_soft`] orders them:
/// per step after the soft state indices; terminal ones from 0 in their own block.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct GeneralRowList {
    /// The rows of every step `k = 0 … N−1` (on `G_k x_{k+1} + H_k u_k`).
    pub stage: Vec<GeneralRow>,
    /// The rows of the terminal set (on `G_N x_N`, at the last step).
    pub terminal: Vec<GeneralRow>,
}

impl GeneralRowList {
    /// The rows of `spec`'s general rows and terminal set. Allocates (setup time);
    /// `O((nc + nt)·soft rows)`.
    pub fn new(spec: &MpcSpec) -> Self {
        let g = &spec.general;
        Self {
            stage: list(g.nc(), g.soft_rows(), spec.soft_indices.len()),
            terminal: list(g.nt(), g.soft_terminal_rows(), 0),
        }
    }

    /// Bounds `(l, u)` of stage row `r` at step `k`, less `offset` (the free response's
    /// value of the row in the condensed form, 0 in the sparse form). `O(1)`. Panics if
    /// `spec` has no general rows or `r`, `k` is out of range.
    pub fn stage_bounds(&self, spec: &MpcSpec, k: usize, r: usize, offset: f64) -> (f64, f64) {
        let rows = spec
            .general
            .rows
            .as_ref()
            .expect("stage rows without general rows");
        let row = self.stage[r];
        side_bounds(
            row.side,
            rows.lower.at(k)[row.row] - offset,
            rows.upper.at(k)[row.row] - offset,
        )
    }

    /// Bounds `(l, u)` of terminal row `r`, less `offset`. `O(1)`. Panics if `spec` has no
    /// terminal set or `r` is out of range.
    pub fn terminal_bounds(&self, spec: &MpcSpec, r: usize, offset: f64) -> (f64, f64) {
        let t = spec
            .general
            .terminal_set
            .as_ref()
            .expect("terminal rows without a terminal set");
        let row = self.terminal[r];
        side_bounds(
            row.side,
            t.lower[row.row] - offset,
            t.upper[row.row] - offset,
        )
    }
}

fn side_bounds(side: RowSide, lo: f64, hi: f64) -> (f64, f64) {
    match side {
        RowSide::Hard => (lo, hi),
        RowSide::SoftLower(_) => (lo, f64::INFINITY),
        RowSide::SoftUpper(_) => (f64::NEG_INFINITY, hi),
    }
}

fn list(rows: usize, soft: &[SoftRow], first_slack: usize) -> Vec<GeneralRow> {
    let mut out = Vec::new();
    for row in 0..rows {
        match soft.iter().position(|s| s.row == row) {
            Some(s) => {
                let e = first_slack + s;
                out.push(GeneralRow {
                    row,
                    side: RowSide::SoftLower(e),
                });
                out.push(GeneralRow {
                    row,
                    side: RowSide::SoftUpper(e),
                });
            }
            None => out.push(GeneralRow {
                row,
                side: RowSide::Hard,
            }),
        }
    }
    out
}

/// The blocks of the rate weight `Σ v_k Δu_kᵀ S Δu_k` over the stacked inputs, `Δu_k =
/// u_k − u_{k−1}`: calls `add(r, c, w)` for each input block `(r, c)` that gets `w·S`
/// (`+v_k` on `(k, k)`, and for `k ≥ 1` `+v_k` on `(k−1, k−1)`, `−v_k` on `(k, k−1)` and
/// `(k−1, k)`), `v_k` the grid's move weight. Both QP forms place the full rate weight with it.
pub fn rate_blocks(grid: &PredictionGrid, horizon: usize, mut add: impl FnMut(usize, usize, f64)) {
    for k in 0..horizon {
        let v = grid.move_weight_scale(k);
        add(k, k, v);
        if k > 0 {
            add(k - 1, k - 1, v);
            add(k, k - 1, -v);
            add(k - 1, k, -v);
        }
    }
}

/// A slack's `(l1, l2)`: its cost is `l1·ε + l2·ε²`.
pub type SlackWeight = (f64, f64);

/// The L1 and L2 weights of every slack: `(per step, terminal)`, each a list of `(l1, l2)`
/// in slack order — the soft state indices with `spec.slack`, then the soft general rows,
/// and the soft terminal rows with their own. Allocates; `O(n_soft + n_soft_terminal)`.
pub fn slack_penalties(spec: &MpcSpec) -> (Vec<SlackWeight>, Vec<SlackWeight>) {
    let state = spec
        .soft_indices
        .iter()
        .map(|_| (spec.slack.rho1, spec.slack.rho2));
    let rows = spec.general.soft_rows().iter().map(|s| (s.l1, s.l2));
    let terminal = spec
        .general
        .soft_terminal_rows()
        .iter()
        .map(|s| (s.l1, s.l2));
    (state.chain(rows).collect(), terminal.collect())
}

/// `(l1, l2)` of every slack in the order of the slack vector ([`MpcSolver::slacks`]):
/// step-major, then the terminal ones. Allocates; `O(N·n_soft + n_soft_terminal)`.
///
/// [`MpcSolver::slacks`]: mpc_traits::mpc::MpcSolver::slacks
pub fn slack_penalties_in_order(spec: &MpcSpec) -> Vec<(f64, f64)> {
    let (per_step, terminal) = slack_penalties(spec);
    let mut all: Vec<_> = (0..spec.horizon).flat_map(|_| per_step.clone()).collect();
    all.extend(terminal);
    all
}

#[cfg(test)]
mod tests {
    use super::*;
    use mpc_traits::mpc::{SlackPenalty, TerminalCost, Weights};
    use mpc_traits::terms::{
        GeneralRows, GeneralTerms, OutputCost, PerStage, ReferenceSpace, TerminalOutput,
    };
    use nalgebra::dmatrix;

    fn spec(general: GeneralTerms) -> MpcSpec {
        MpcSpec {
            horizon: 3,
            weights: Weights {
                q: vec![1.0, 1.0],
                r: vec![1.0],
                s: vec![0.0],
            },
            terminal: TerminalCost::None,
            state_lower: vec![f64::NEG_INFINITY; 2],
            state_upper: vec![f64::INFINITY; 2],
            soft_indices: vec![],
            slack: SlackPenalty {
                rho1: 1.0,
                rho2: 1.0,
            },
            input_lower: vec![-1.0],
            input_upper: vec![1.0],
            delta_lower: vec![f64::NEG_INFINITY],
            delta_upper: vec![f64::INFINITY],
            general,
        }
    }

    #[test]
    fn a_state_reference_expands_to_full_weights_around_it() {
        // C = [I; 0], D = [0; I], W = [[Q, M], [Mᵀ, R]]: the cost (x−r)ᵀQ(x−r) + 2(x−r)ᵀMu + uᵀRu.
        let w = dmatrix![2.0, 0.5, 0.1; 0.5, 1.0, 0.0; 0.1, 0.0, 3.0];
        let o = OutputCost {
            offset: None,
            c: PerStage::same(dmatrix![1.0, 0.0; 0.0, 1.0; 0.0, 0.0]),
            d: Some(PerStage::same(dmatrix![0.0; 0.0; 1.0])),
            w: PerStage::same(w.clone()),
            reference: ReferenceSpace::States,
            terminal: Some(TerminalOutput {
                c: dmatrix![1.0, 0.0],
                w: dmatrix![5.0],
            }),
        };
        let s = spec(GeneralTerms {
            output: Some(o),
            ..Default::default()
        });
        s.validate(2, 1).unwrap();
        let grid = PredictionGrid::with_first_interval(0.5).unwrap();
        let c = StageCosts::new(&s, &grid, 2, 1).unwrap();
        let q = w.view((0, 0), (2, 2)).into_owned();
        assert_eq!(c.stage(1).qxx, q);
        assert_eq!(c.stage(1).lx, q);
        assert_eq!(c.stage(1).qxu, w.view((0, 2), (2, 1)).into_owned());
        assert_eq!(c.stage(1).lu, w.view((2, 0), (1, 2)).into_owned());
        assert_eq!(c.stage(1).quu, dmatrix![3.0]);
        assert_eq!(c.stage(0).qxx, &q * 0.5); // the grid's stage weight
        assert_eq!(c.stage(2).qxx[(0, 0)], 2.0 + 5.0); // terminal output, unscaled
    }

    /// A refill recomputes the stages whose values changed and leaves the others bitwise: every
    /// stage equals a fresh expansion of the new values, whichever stages changed (terminal
    /// output included).
    #[test]
    fn a_refill_equals_a_fresh_expansion_whichever_stages_changed() {
        let stage = |k: usize, v: f64| dmatrix![1.0 + v, 0.1 * k as f64; 0.3, v];
        let o = |v: [f64; 3], terminal: f64| OutputCost {
            offset: None,
            c: PerStage::each((0..3).map(|k| stage(k, v[k])).collect()),
            d: Some(PerStage::each(
                (0..3).map(|k| dmatrix![v[k]; 0.5]).collect(),
            )),
            w: PerStage::same(dmatrix![2.0, 0.5; 0.5, 1.0]),
            reference: ReferenceSpace::Outputs { dim: 2 },
            terminal: Some(TerminalOutput {
                c: dmatrix![terminal, 1.0; 0.0, 1.0],
                w: dmatrix![5.0, 0.0; 0.0, 1.0],
            }),
        };
        let spec_of = |o: OutputCost| {
            spec(GeneralTerms {
                output: Some(o),
                ..Default::default()
            })
        };
        let grid = PredictionGrid::with_first_interval(0.5).unwrap();
        let first = spec_of(o([0.1, 0.2, 0.3], 1.0));
        first.validate(2, 1).unwrap();
        let mut costs = StageCosts::new(&first, &grid, 2, 1).unwrap();
        for (v, t) in [
            ([0.1, 0.7, 0.3], 1.0), // stage 1 only
            ([0.1, 0.7, 0.3], 2.0), // the terminal output only
            ([0.9, 0.7, 0.3], 2.0), // stage 0 only
            ([0.9, 0.7, 0.3], 2.0), // nothing
        ] {
            let new = o(v, t);
            costs.refill(&new, &grid);
            let fresh = StageCosts::new(&spec_of(new), &grid, 2, 1).unwrap();
            for k in 0..3 {
                assert_eq!(costs.stage(k), fresh.stage(k), "{v:?}, {t}: stage {k}");
            }
        }
    }

    #[test]
    fn soft_rows_become_two_rows_sharing_a_slack_after_the_state_slacks() {
        let mut s = spec(GeneralTerms {
            rows: Some(GeneralRows {
                g: PerStage::same(dmatrix![1.0, 0.0; 0.0, 1.0]),
                h: None,
                lower: PerStage::same(vec![-1.0, -1.0]),
                upper: PerStage::same(vec![1.0, 1.0]),
                soft: vec![SoftRow {
                    row: 1,
                    l1: 3.0,
                    l2: 4.0,
                }],
            }),
            ..Default::default()
        });
        s.state_lower[0] = -2.0;
        s.soft_indices = vec![0];
        s.validate(2, 1).unwrap();
        let l = GeneralRowList::new(&s);
        let sides: Vec<_> = l.stage.iter().map(|r| (r.row, r.side)).collect();
        assert_eq!(
            sides,
            [
                (0, RowSide::Hard),
                (1, RowSide::SoftLower(1)),
                (1, RowSide::SoftUpper(1))
            ]
        );
        assert_eq!(l.stage_bounds(&s, 0, 1, 0.5), (-1.5, f64::INFINITY));
        assert_eq!(slack_penalties(&s).0, [(1.0, 1.0), (3.0, 4.0)]);
        assert_eq!(s.n_soft(), 2);
    }
}
