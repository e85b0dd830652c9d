//! How a [`QpProblem`] becomes OSQP's single constraint block `l ≤ [A; I] z ≤ u` (table in the
//! crate docs): general rows first, then one identity row per variable bound, rows whose both
//! sides are infinite dropped, `±∞` mapped to `±OSQP_INFTY`. The [`Stacking`] keeps the index
//! maps so updates write in place and duals split back into rows and bounds.

use mpc_traits::qp::{QpBounds, QpProblem};

/// OSQP 0.6's infinity (`OSQP_INFTY` in `constants.h`): bounds at or beyond it are treated as
/// absent. IEEE infinities must not reach OSQP: its infeasibility test multiplies bounds by
/// (possibly zero) certificate entries, and `∞ · 0` is NaN.
pub(crate) const OSQP_INFTY: f64 = 1e30;

/// Marks a constraint with no stacked row (both sides infinite).
const DROPPED: usize = usize::MAX;

/// Marks a stacked entry that is a constant 1 of an identity row.
const IDENTITY: usize = usize::MAX;

fn to_osqp(v: f64) -> f64 {
    v.clamp(-OSQP_INFTY, OSQP_INFTY)
}

/// The fixed mapping between a [`QpProblem`] and OSQP's stacked constraints.
#[derive(Debug, Clone)]
pub(crate) struct Stacking {
    /// Stacked row of each general row, or [`DROPPED`].
    row_index: Vec<usize>,
    /// Stacked row of each variable bound, or [`DROPPED`].
    var_index: Vec<usize>,
    /// Number of stacked rows.
    pub(crate) m_stacked: usize,
    /// Stacked matrix, CSC.
    pub(crate) colptr: Vec<usize>,
    pub(crate) rowval: Vec<usize>,
    pub(crate) values: Vec<f64>,
    /// Source of every stacked entry: index into `A`'s values, or [`IDENTITY`].
    entry_source: Vec<usize>,
}

impl Stacking {
    /// Builds the stacking (and the stacked matrix with its values) of a validated problem.
    pub(crate) fn new(problem: &QpProblem) -> Self {
        let (n, m) = (problem.n(), problem.m());
        let mut next = 0;
        let mut number = |keep: bool| {
            if keep {
                next += 1;
                next - 1
            } else {
                DROPPED
            }
        };
        let finite_side = |lo: f64, hi: f64| lo.is_finite() || hi.is_finite();
        let row_index: Vec<_> = (0..m)
            .map(|i| number(finite_side(problem.l[i], problem.u[i])))
            .collect();
        let var_index: Vec<_> = (0..n)
            .map(|j| number(finite_side(problem.lb[j], problem.ub[j])))
            .collect();
        let m_stacked = next;

        // Renumbering is monotone and identity rows come after all general rows, so each
        // column stays sorted: its A entries, then its identity entry.
        let a = &problem.a;
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::with_capacity(a.nnz() + n);
        let mut values = Vec::with_capacity(a.nnz() + n);
        let mut entry_source = Vec::with_capacity(a.nnz() + n);
        colptr.push(0);
        for (c, &bound_row) in var_index.iter().enumerate() {
            for k in a.colptr[c]..a.colptr[c + 1] {
                let r = row_index[a.rowval[k]];
                if r != DROPPED {
                    rowval.push(r);
                    values.push(a.nzval[k]);
                    entry_source.push(k);
                }
            }
            if bound_row != DROPPED {
                rowval.push(bound_row);
                values.push(1.0);
                entry_source.push(IDENTITY);
            }
            colptr.push(rowval.len());
        }
        Self {
            row_index,
            var_index,
            m_stacked,
            colptr,
            rowval,
            values,
            entry_source,
        }
    }

    /// Writes the stacked `l`, `u` (OSQP infinities) for these bounds.
    pub(crate) fn fill_bounds(&self, b: QpBounds<'_>, l: &mut [f64], u: &mut [f64]) {
        let groups = [(&self.row_index, b.l, b.u), (&self.var_index, b.lb, b.ub)];
        for (index, lo, hi) in groups {
            for (i, &r) in index.iter().enumerate() {
                if r != DROPPED {
                    l[r] = to_osqp(lo[i]);
                    u[r] = to_osqp(hi[i]);
                }
            }
        }
    }

    /// Writes the stacked matrix values from `A`'s values (identity entries untouched).
    pub(crate) fn fill_values(&mut self, a_values: &[f64]) {
        for (v, &k) in self.values.iter_mut().zip(&self.entry_source) {
            if k != IDENTITY {
                *v = a_values[k];
            }
        }
    }

    /// Splits stacked duals into bound and row duals (0 for dropped constraints).
    pub(crate) fn split_duals(&self, y: &[f64], bounds: &mut [f64], rows: &mut [f64]) {
        for (out, index) in [(rows, &self.row_index), (bounds, &self.var_index)] {
            for (o, &r) in out.iter_mut().zip(index) {
                *o = if r == DROPPED { 0.0 } else { y[r] };
            }
        }
    }

    /// Joins bound and row duals into stacked duals (duals of dropped constraints ignored).
    pub(crate) fn join_duals(&self, bounds: &[f64], rows: &[f64], y: &mut [f64]) {
        for (src, index) in [(rows, &self.row_index), (bounds, &self.var_index)] {
            for (&s, &r) in src.iter().zip(index) {
                if r != DROPPED {
                    y[r] = s;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mpc_traits::qp::CscMatrix;

    const INF: f64 = f64::INFINITY;

    #[test]
    fn free_rows_are_dropped_and_infinities_clamped() {
        // A = [1 2; 0 3; 4 0], row 1 free; z1 free.
        let a = [[1.0, 2.0], [0.0, 3.0], [4.0, 0.0]];
        let p = QpProblem {
            p: CscMatrix::from_fn_pattern(2, 2, |r, c| r == c, |_, _| 1.0),
            q: vec![0.0; 2],
            a: CscMatrix::from_fn_pattern(3, 2, |r, c| a[r][c] != 0.0, |r, c| a[r][c]),
            l: vec![-1.0, -INF, -INF],
            u: vec![1.0, INF, 5.0],
            lb: vec![0.0, -INF],
            ub: vec![INF, INF],
        };
        let mut s = Stacking::new(&p);
        assert_eq!(s.m_stacked, 3); // rows 0, 2 and the bound of z0
        assert_eq!(s.colptr, vec![0, 3, 4]);
        assert_eq!(s.rowval, vec![0, 1, 2, 0]);
        assert_eq!(s.values, vec![1.0, 4.0, 1.0, 2.0]);
        let (mut l, mut u) = (vec![0.0; 3], vec![0.0; 3]);
        s.fill_bounds(p.bounds(), &mut l, &mut u);
        assert_eq!(l, vec![-1.0, -OSQP_INFTY, 0.0]);
        assert_eq!(u, vec![1.0, 5.0, OSQP_INFTY]);
        // A values in A's order: (0,0), (2,0), (0,1), (1,1).
        s.fill_values(&[10.0, 40.0, 20.0, 30.0]);
        assert_eq!(s.values, vec![10.0, 40.0, 1.0, 20.0]);
        let (mut yb, mut yr) = (vec![9.0; 2], vec![9.0; 3]);
        s.split_duals(&[0.5, -0.25, -2.0], &mut yb, &mut yr);
        assert_eq!(
            (yb.clone(), yr.clone()),
            (vec![-2.0, 0.0], vec![0.5, 0.0, -0.25])
        );
        let mut y = vec![0.0; 3];
        s.join_duals(&yb, &yr, &mut y);
        assert_eq!(y, vec![0.5, -0.25, -2.0]);
    }
}
