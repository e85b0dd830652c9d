//! Everything a solve writes to, sized once from `(n, m)`.
//!
//! faer-style: [`Workspace::new`] is the only place that allocates; the solve works
//! in place on these buffers. [`Workspace::required_f64s`] reports the size up front.

use crate::ldl::{Singular, WorkingSetLdl};
use crate::transform::Transform;
use crate::working_set::Kind;

/// Marker for "not in the working set" in [`Workspace::pos_of`].
pub(crate) const NOT_IN_W: usize = usize::MAX;

/// Pivots below this fraction of `‖m_c‖²` are re-measured directly before the
/// singular test (rare: only nearly dependent constraints get there).
const RECHECK_PIVOT: f64 = 1e-6;

/// Working set, its factorisation and the primal/dual scratch vectors.
#[derive(Debug, Clone)]
pub(crate) struct Workspace {
    /// `M_W M_Wᵀ = L D Lᵀ`.
    pub(crate) ldl: WorkingSetLdl,
    /// Whether `ldl` matches the current `H`, `A` and `con` (false after a refactor).
    pub(crate) factor_valid: bool,
    /// Constraint index at each working-set position.
    pub(crate) con: Vec<usize>,
    /// Side held at each position.
    pub(crate) kind: Vec<Kind>,
    /// Current (dual-feasible) multipliers, per position.
    pub(crate) lam: Vec<f64>,
    /// Subproblem solution `λ*`, per position.
    pub(crate) lam_star: Vec<f64>,
    /// Gram entries of an entering constraint / singular direction, per position.
    pub(crate) scratch: Vec<f64>,
    /// Position of each constraint in the working set, or [`NOT_IN_W`].
    pub(crate) pos_of: Vec<usize>,
    /// Constraint values at the unconstrained minimiser: `[z_unc; A z_unc]` with
    /// `z_unc = −H⁻¹ f` (joint numbering: bounds `0..n`, rows `n..n+m`).
    pub(crate) v_unc: Vec<f64>,
    /// Constraint values at the primal iterate: `[z; A z]`.
    pub(crate) v: Vec<f64>,
    /// `n`-vector scratch (`M_Wᵀ λ`, residuals).
    pub(crate) t: Vec<f64>,
    /// Constraints set aside for now as redundant (dependent on the working set and
    /// satisfied up to rounding), and the list of them for a quick reset.
    pub(crate) redundant: Vec<bool>,
    redundant_list: Vec<usize>,
    redundant_count: usize,
}

impl Workspace {
    /// Number of `f64` the workspace holds for `n` variables and `m` rows
    /// (the [`Transform`] adds `(n + m)·n + n²` more).
    pub(crate) fn required_f64s(n: usize, m: usize) -> usize {
        let cap = n + 1;
        (cap + 1) * cap + 3 * cap + 5 * cap + 4 * n + 2 * m + (n + m)
    }

    pub(crate) fn new(n: usize, m: usize) -> Self {
        // At most n linearly independent constraints fit in R^n; one more row of room
        // lets the singular test run when the working set is full.
        let cap = n + 1;
        Self {
            ldl: WorkingSetLdl::new(n),
            factor_valid: false,
            con: vec![0; cap],
            kind: vec![Kind::Upper; cap],
            lam: vec![0.0; cap],
            lam_star: vec![0.0; cap],
            scratch: vec![0.0; cap],
            pos_of: vec![NOT_IN_W; n + m],
            v_unc: vec![0.0; n + m],
            v: vec![0.0; n + m],
            t: vec![0.0; n],
            redundant: vec![false; n + m],
            redundant_list: vec![0; n + m],
            redundant_count: 0,
        }
    }

    /// Size of the working set.
    #[inline]
    pub(crate) fn len(&self) -> usize {
        self.ldl.len()
    }

    /// Sets constraint `c` aside as redundant until the working set loses a member.
    pub(crate) fn set_redundant(&mut self, c: usize) {
        if !self.redundant[c] {
            self.redundant[c] = true;
            self.redundant_list[self.redundant_count] = c;
            self.redundant_count += 1;
        }
    }

    /// Forgets every set-aside constraint.
    pub(crate) fn clear_redundant(&mut self) {
        for &c in &self.redundant_list[..self.redundant_count] {
            self.redundant[c] = false;
        }
        self.redundant_count = 0;
    }

    /// Empties the working set.
    pub(crate) fn clear(&mut self) {
        for i in 0..self.len() {
            self.pos_of[self.con[i]] = NOT_IN_W;
        }
        self.ldl.clear();
        self.factor_valid = true;
    }

    /// Appends constraint `c` held on side `kind` with shifted bound `b̃ = rhs`
    /// (`m_cᵀ u = b̃`) and multiplier 0, or reports that its row depends on the
    /// working set.
    pub(crate) fn try_add(
        &mut self,
        tr: &Transform,
        c: usize,
        kind: Kind,
        rhs: f64,
        tol: f64,
    ) -> Result<(), Singular> {
        let w = self.len();
        for i in 0..w {
            self.scratch[i] = tr.gram(self.con[i], c);
        }
        let gamma = tr.norm_sq(c);
        let mut pivot = self.ldl.stage(&self.scratch[..w], gamma);
        if pivot.is_nan() || pivot <= RECHECK_PIVOT * gamma {
            // The cancellation γ − lᵀDl loses digits in proportion to the condition of
            // M_W M_Wᵀ (a dependent row can come out at 1e-11·γ instead of 0). Re-measure
            // the distance directly: d = ‖m_c − M_Wᵀ c‖², accurate to rounding in the
            // residual, so dependent rows are told apart from merely close ones.
            self.ldl.singular_direction(&mut self.scratch[..w]);
            self.t.fill(0.0);
            tr.add_row(1.0, c, &mut self.t);
            for i in 0..w {
                tr.add_row(-self.scratch[i], self.con[i], &mut self.t);
            }
            pivot = self.t.iter().map(|v| v * v).sum();
        }
        if self.ldl.is_full() || !pivot.is_finite() || pivot <= tol * gamma {
            return Err(Singular);
        }
        self.ldl.commit(pivot, -rhs);
        self.con[w] = c;
        self.kind[w] = kind;
        self.lam[w] = 0.0;
        self.pos_of[c] = w;
        Ok(())
    }

    /// Removes the constraint at position `k` (downdating the factorisation).
    pub(crate) fn remove(&mut self, k: usize) {
        let w = self.len();
        self.pos_of[self.con[k]] = NOT_IN_W;
        self.ldl.remove(k);
        self.con.copy_within(k + 1..w, k);
        self.kind.copy_within(k + 1..w, k);
        self.lam.copy_within(k + 1..w, k);
        for i in k..w - 1 {
            self.pos_of[self.con[i]] = i;
        }
    }
}
