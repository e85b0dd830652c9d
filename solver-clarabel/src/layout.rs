//! How a [`QpProblem`]'s bounds become Clarabel cone rows, fixed at setup (table in the crate
//! docs): every finite side of a bound is one row of `A_c`, equalities first. The
//! [`ConeLayout`] remembers, for every stacked row, which bound it came from, so bound updates
//! write `b` in place and duals are folded back.

use clarabel::algebra::CscMatrix as ClarabelCsc;
use clarabel::solver::SupportedConeT;
use mpc_traits::pattern::{BoundPattern, BoundShape};
use mpc_traits::qp::{CscMatrix, QpBounds, QpProblem};
use mpc_traits::SolverError;

/// Which side of a bound a cone row encodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    /// Zero cone: `a z + s = u`, `s = 0`.
    Equality,
    /// `a z + s = u`, `s ≥ 0`.
    Upper,
    /// `−a z + s = −l`, `s ≥ 0`.
    Lower,
}

impl Side {
    /// Sign of the row in `A_c` relative to the original constraint; also the factor that turns
    /// Clarabel's dual of the row into our `y` (see the crate docs for the derivation).
    fn sign(self) -> f64 {
        match self {
            Side::Equality | Side::Upper => 1.0,
            Side::Lower => -1.0,
        }
    }
}

/// The original constraint a cone row comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Source {
    /// General row `i` of `A`.
    Row(usize),
    /// Simple bound of variable `j`.
    Var(usize),
}

#[derive(Debug, Clone, Copy)]
struct ConeRow {
    source: Source,
    side: Side,
}

/// Where a stored entry of `A_c` takes its value from.
#[derive(Debug, Clone, Copy)]
enum EntrySource {
    /// `sign · A.nzval[k]`.
    A { k: usize, sign: f64 },
    /// A constant `±1` of a variable-bound row.
    Identity,
}

/// The fixed mapping between a [`QpProblem`] and Clarabel's conic form.
#[derive(Debug, Clone)]
pub(crate) struct ConeLayout {
    n: usize,
    m: usize,
    rows: Vec<ConeRow>,
    n_eq: usize,
    pattern: BoundPattern,
    entries: Vec<EntrySource>,
}

/// Stacked row order: all equalities, then all one-sided rows; sources in order. Returns the
/// rows and the number of equalities.
fn stack_rows(pattern: &BoundPattern) -> (Vec<ConeRow>, usize) {
    let sources = pattern
        .rows
        .iter()
        .enumerate()
        .map(|(i, s)| (Source::Row(i), *s))
        .chain(
            pattern
                .vars
                .iter()
                .enumerate()
                .map(|(j, s)| (Source::Var(j), *s)),
        );
    let mut eq_rows = Vec::new();
    let mut nn_rows = Vec::new();
    for (source, shape) in sources {
        let row = |side| ConeRow { source, side };
        match shape {
            BoundShape::Free => {}
            BoundShape::Equality => eq_rows.push(row(Side::Equality)),
            BoundShape::UpperOnly => nn_rows.push(row(Side::Upper)),
            BoundShape::LowerOnly => nn_rows.push(row(Side::Lower)),
            BoundShape::Interval => {
                nn_rows.push(row(Side::Upper));
                nn_rows.push(row(Side::Lower));
            }
        }
    }
    let n_eq = eq_rows.len();
    let mut rows = eq_rows;
    rows.append(&mut nn_rows);
    (rows, n_eq)
}

/// For every original constraint (`m` general rows, then `n` variable bounds), the stacked rows
/// it produced.
fn targets(rows: &[ConeRow], m: usize, n: usize) -> (Vec<Vec<usize>>, Vec<Vec<usize>>) {
    let mut row_targets: Vec<Vec<usize>> = vec![Vec::new(); m];
    let mut var_targets: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (r, cr) in rows.iter().enumerate() {
        match cr.source {
            Source::Row(i) => row_targets[i].push(r),
            Source::Var(j) => var_targets[j].push(r),
        }
    }
    (row_targets, var_targets)
}

/// `A_c` column by column (rows sorted within each column), and where each stored entry's
/// value comes from.
fn stacked_matrix(
    a: &CscMatrix,
    rows: &[ConeRow],
    row_targets: &[Vec<usize>],
    var_targets: &[Vec<usize>],
) -> (ClarabelCsc<f64>, Vec<EntrySource>) {
    let n = var_targets.len();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    let mut entries = Vec::new();
    let mut column: Vec<(usize, f64, EntrySource)> = Vec::new();
    colptr.push(0);
    for (c, bound_rows) in var_targets.iter().enumerate() {
        column.clear();
        for k in a.colptr[c]..a.colptr[c + 1] {
            for &r in &row_targets[a.rowval[k]] {
                let sign = rows[r].side.sign();
                column.push((r, sign * a.nzval[k], EntrySource::A { k, sign }));
            }
        }
        for &r in bound_rows {
            column.push((r, rows[r].side.sign(), EntrySource::Identity));
        }
        column.sort_by_key(|e| e.0);
        for &(r, v, e) in &column {
            rowval.push(r);
            nzval.push(v);
            entries.push(e);
        }
        colptr.push(rowval.len());
    }
    (
        ClarabelCsc::new(rows.len(), n, colptr, rowval, nzval),
        entries,
    )
}

impl ConeLayout {
    /// Builds the layout and Clarabel's `A_c` (with its values) from a validated problem.
    pub(crate) fn new(problem: &QpProblem) -> (Self, ClarabelCsc<f64>) {
        let (n, m) = (problem.n(), problem.m());
        let pattern = BoundPattern::of(problem.bounds());

        let (rows, n_eq) = stack_rows(&pattern);
        let (row_targets, var_targets) = targets(&rows, m, n);
        let (a_c, entries) = stacked_matrix(&problem.a, &rows, &row_targets, &var_targets);
        let layout = Self {
            n,
            m,
            rows,
            n_eq,
            pattern,
            entries,
        };
        (layout, a_c)
    }

    /// Number of cone rows.
    pub(crate) fn n_cone_rows(&self) -> usize {
        self.rows.len()
    }

    /// The cones, in the row order of `A_c`.
    pub(crate) fn cones(&self) -> Vec<SupportedConeT<f64>> {
        let n_nn = self.rows.len() - self.n_eq;
        let mut cones = Vec::with_capacity(2);
        if self.n_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(self.n_eq));
        }
        if n_nn > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(n_nn));
        }
        cones
    }

    /// Checks that `bounds` has the finite sides and the equalities set up (an interval may
    /// narrow to an equality: its two rows still describe it; an equality cannot open up).
    pub(crate) fn check_shape(&self, bounds: QpBounds<'_>) -> Result<(), SolverError> {
        self.pattern.check(bounds, true)
    }

    /// Writes Clarabel's right-hand side `b` for these bounds (shape already checked).
    pub(crate) fn fill_b(&self, bounds: QpBounds<'_>, b: &mut [f64]) {
        for (r, cr) in self.rows.iter().enumerate() {
            let (lo, hi) = match cr.source {
                Source::Row(i) => (bounds.l[i], bounds.u[i]),
                Source::Var(j) => (bounds.lb[j], bounds.ub[j]),
            };
            b[r] = match cr.side {
                Side::Equality | Side::Upper => hi,
                Side::Lower => -lo,
            };
        }
    }

    /// Writes the values of `A_c` from the values of `A` (in `A`'s pattern).
    pub(crate) fn fill_a_values(&self, a_values: &[f64], out: &mut [f64]) {
        for (o, e) in out.iter_mut().zip(&self.entries) {
            if let EntrySource::A { k, sign } = *e {
                *o = sign * a_values[k];
            }
        }
    }

    /// Folds Clarabel's cone duals `z` back into our duals: `y = z_upper − z_lower (+ z_eq)`.
    pub(crate) fn fold_duals(&self, z: &[f64], y_bounds: &mut [f64], y_rows: &mut [f64]) {
        debug_assert_eq!((y_bounds.len(), y_rows.len()), (self.n, self.m));
        y_bounds.fill(0.0);
        y_rows.fill(0.0);
        for (cr, &zr) in self.rows.iter().zip(z) {
            let y = match cr.source {
                Source::Row(i) => &mut y_rows[i],
                Source::Var(j) => &mut y_bounds[j],
            };
            *y += cr.side.sign() * zr;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mpc_traits::qp::CscMatrix;

    const INF: f64 = f64::INFINITY;

    fn problem() -> QpProblem {
        // Two variables, three rows: [1 1] interval, [1 0] upper only, [0 1] free.
        QpProblem {
            p: CscMatrix::from_fn_pattern(2, 2, |r, c| r == c, |_, _| 1.0),
            q: vec![0.0, 0.0],
            a: CscMatrix::from_fn_pattern(
                3,
                2,
                |r, c| !(r == 1 && c == 1 || r == 2 && c == 0),
                |_, _| 2.0,
            ),
            l: vec![-1.0, -INF, -INF],
            u: vec![1.0, 3.0, INF],
            lb: vec![0.5, -INF],
            ub: vec![0.5, INF],
        }
    }

    #[test]
    fn rows_are_stacked_equalities_first_and_infinite_sides_dropped() {
        let p = problem();
        let (layout, a_c) = ConeLayout::new(&p);
        // eq: z0 = 0.5; nn: row0 upper, row0 lower, row1 upper. Row 2 and z1 are free.
        assert_eq!(layout.n_cone_rows(), 4);
        assert_eq!(layout.n_eq, 1);
        let mut b = vec![0.0; 4];
        layout.fill_b(p.bounds(), &mut b);
        assert_eq!(b, vec![0.5, 1.0, 1.0, 3.0]);
        // Column 0 holds e_0 (eq row), +2 (row0 up), −2 (row0 low), +2 (row1 up).
        assert_eq!(a_c.colptr, vec![0, 4, 6]);
        assert_eq!(a_c.rowval[..4], [0, 1, 2, 3]);
        assert_eq!(a_c.nzval[..4], [1.0, 2.0, -2.0, 2.0]);
        assert_eq!(a_c.nzval[4..], [2.0, -2.0]);
    }

    #[test]
    fn a_values_and_duals_map_back() {
        let p = problem();
        let (layout, a_c) = ConeLayout::new(&p);
        let mut vals = a_c.nzval.clone();
        layout.fill_a_values(&[3.0, 4.0, 5.0, 6.0], &mut vals);
        // A nzval order: (0,0)=3, (1,0)=4, (0,1)=5, (2,1)=6.
        assert_eq!(vals, vec![1.0, 3.0, -3.0, 4.0, 5.0, -5.0]);
        let (mut yb, mut yr) = (vec![9.0; 2], vec![9.0; 3]);
        layout.fold_duals(&[0.7, 2.0, 0.5, 1.0], &mut yb, &mut yr);
        assert_eq!(yb, vec![0.7, 0.0]);
        assert_eq!(yr, vec![1.5, 1.0, 0.0]);
    }

    #[test]
    fn shape_changes_are_refused_except_interval_to_equality() {
        let p = problem();
        let (layout, _) = ConeLayout::new(&p);
        let mut q = p.clone();
        q.l[0] = 1.0; // interval → equality: allowed
        assert!(layout.check_shape(q.bounds()).is_ok());
        q.u[2] = 1.0; // free → upper only: refused
        let e = layout.check_shape(q.bounds()).unwrap_err().to_string();
        assert!(e.contains("row bound 2"), "{e}");
        let mut q = p.clone();
        q.ub[0] = 0.7; // equality → interval: refused
        let e = layout.check_shape(q.bounds()).unwrap_err().to_string();
        assert!(e.contains("variable bound 0"), "{e}");
    }
}
