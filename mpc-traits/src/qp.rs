//! Quadratic programs as the backends receive them.
//!
//! Every formulation produces a [`QpProblem`]:
//!
//! ```text
//! minimise    ½ zᵀ P z + qᵀ z
//! subject to  lb ≤ z ≤ ub          (simple variable bounds, n of them)
//!             l  ≤ A z ≤ u          (general rows, m of them; l = u for equalities)
//! ```
//!
//! `P` is symmetric positive semidefinite and stored as its **upper triangle** (diagonal
//! included) in compressed sparse column form, the convention of both OSQP and Clarabel. Bounds
//! may be `±f64::INFINITY`; which entries are infinite is part of the problem's *structure* and
//! must not change through [`QpBounds`] updates (backends drop infinite rows at setup).
//!
//! **Dual sign convention** (OSQP's): the KKT stationarity condition is
//! `P z + q + Aᵀ y_rows + y_bounds = 0`, so `y > 0` means the upper bound is active and `y < 0`
//! means the lower bound is active.

use crate::error::SolverError;

/// A compressed-sparse-column matrix with sorted row indices in each column.
#[derive(Debug, Clone, PartialEq)]
pub struct CscMatrix {
    /// Rows.
    pub nrows: usize,
    /// Columns.
    pub ncols: usize,
    /// Column pointers, length `ncols + 1`.
    pub colptr: Vec<usize>,
    /// Row index of every stored entry.
    pub rowval: Vec<usize>,
    /// Value of every stored entry.
    pub nzval: Vec<f64>,
}

impl CscMatrix {
    /// An empty `nrows × ncols` matrix (no stored entry). Allocates `ncols + 1` pointers.
    pub fn zeros(nrows: usize, ncols: usize) -> Self {
        Self {
            nrows,
            ncols,
            colptr: vec![0; ncols + 1],
            rowval: Vec::new(),
            nzval: Vec::new(),
        }
    }

    /// Builds from a dense column-major closure, keeping entries where `keep(row, col)` holds.
    ///
    /// The pattern is decided by `keep`, not by the values: a structurally non-zero entry that
    /// happens to be zero now stays in the pattern, so later value updates keep the sparsity.
    /// Calls `keep` for every entry and `value` for the kept ones: `O(nrows · ncols)`;
    /// allocates the pattern. Refuses nothing ([`validate`](Self::validate) checks values).
    pub fn from_fn_pattern(
        nrows: usize,
        ncols: usize,
        keep: impl Fn(usize, usize) -> bool,
        value: impl Fn(usize, usize) -> f64,
    ) -> Self {
        let mut colptr = Vec::with_capacity(ncols + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for c in 0..ncols {
            for r in 0..nrows {
                if keep(r, c) {
                    rowval.push(r);
                    nzval.push(value(r, c));
                }
            }
            colptr.push(rowval.len());
        }
        Self {
            nrows,
            ncols,
            colptr,
            rowval,
            nzval,
        }
    }

    /// Number of stored entries. `O(1)`.
    pub fn nnz(&self) -> usize {
        self.nzval.len()
    }

    /// Checks the structural invariants (pointer lengths, sorted in-range rows, finite values):
    /// refused with [`SolverError::InvalidData`] naming the matrix (`name`). `O(nnz + ncols)`.
    pub fn validate(&self, name: &'static str) -> Result<(), SolverError> {
        let bad = |m: String| Err(SolverError::InvalidData(format!("{name}: {m}")));
        if self.colptr.len() != self.ncols + 1 || self.colptr[0] != 0 {
            return bad(format!(
                "colptr must have {} entries starting at 0",
                self.ncols + 1
            ));
        }
        if self.rowval.len() != self.nzval.len() || *self.colptr.last().unwrap() != self.nnz() {
            return bad("rowval, nzval and colptr disagree on the number of entries".into());
        }
        for c in 0..self.ncols {
            let (s, e) = (self.colptr[c], self.colptr[c + 1]);
            if s > e {
                return bad(format!("colptr decreases at column {c}"));
            }
            for k in s..e {
                if self.rowval[k] >= self.nrows || (k > s && self.rowval[k] <= self.rowval[k - 1]) {
                    return bad(format!(
                        "row indices of column {c} must be sorted and < {}",
                        self.nrows
                    ));
                }
                if !self.nzval[k].is_finite() {
                    return bad(format!("non-finite value at ({}, {c})", self.rowval[k]));
                }
            }
        }
        Ok(())
    }

    /// Dense column-major copy (`nrows * ncols`), for tests and dense backends. Allocates;
    /// `O(nrows · ncols + nnz)`.
    pub fn to_dense_col_major(&self) -> Vec<f64> {
        let mut d = vec![0.0; self.nrows * self.ncols];
        self.scatter_col_major(&mut d);
        d
    }

    /// Writes the stored entries into a dense column-major buffer (other entries untouched).
    /// Panics on a buffer shorter than `nrows · ncols`. `O(nnz + ncols)`, no allocation.
    pub fn scatter_col_major(&self, out: &mut [f64]) {
        for c in 0..self.ncols {
            for k in self.colptr[c]..self.colptr[c + 1] {
                out[c * self.nrows + self.rowval[k]] = self.nzval[k];
            }
        }
    }

    /// `y += self · x`. Panics on an `x` shorter than `ncols` or a `y` shorter than `nrows`.
    /// `O(nnz + ncols)`, no allocation.
    pub fn mul_add(&self, x: &[f64], y: &mut [f64]) {
        for c in 0..self.ncols {
            let xc = x[c];
            for k in self.colptr[c]..self.colptr[c + 1] {
                y[self.rowval[k]] += self.nzval[k] * xc;
            }
        }
    }
}

/// The bounds of a QP, borrowed: what changes every cycle besides the linear term.
#[derive(Debug, Clone, Copy)]
pub struct QpBounds<'a> {
    /// Variable lower bounds (length n).
    pub lb: &'a [f64],
    /// Variable upper bounds (length n).
    pub ub: &'a [f64],
    /// Row lower bounds (length m).
    pub l: &'a [f64],
    /// Row upper bounds (length m).
    pub u: &'a [f64],
}

/// A convex QP in the form documented at the [module](self) level.
#[derive(Debug, Clone, PartialEq)]
pub struct QpProblem {
    /// Upper triangle of the Hessian, `n × n`.
    pub p: CscMatrix,
    /// Linear term, length n.
    pub q: Vec<f64>,
    /// Constraint matrix, `m × n`.
    pub a: CscMatrix,
    /// Row lower bounds, length m.
    pub l: Vec<f64>,
    /// Row upper bounds, length m.
    pub u: Vec<f64>,
    /// Variable lower bounds, length n.
    pub lb: Vec<f64>,
    /// Variable upper bounds, length n.
    pub ub: Vec<f64>,
}

impl QpProblem {
    /// Number of variables.
    pub fn n(&self) -> usize {
        self.q.len()
    }
    /// Number of general rows.
    pub fn m(&self) -> usize {
        self.l.len()
    }

    /// The current bounds, borrowed.
    pub fn bounds(&self) -> QpBounds<'_> {
        QpBounds {
            lb: &self.lb,
            ub: &self.ub,
            l: &self.l,
            u: &self.u,
        }
    }

    /// Checks dimensions, that `P` is upper triangular, and that the bounds are consistent:
    /// refused with the [`SolverError`] naming what is wrong. `O(nnz(P) + nnz(A) + n + m)`.
    pub fn validate(&self) -> Result<(), SolverError> {
        let n = self.n();
        self.p.validate("P")?;
        self.a.validate("A")?;
        if self.p.nrows != n || self.p.ncols != n {
            return Err(SolverError::Dimension {
                what: "P (square, n = len(q))",
                expected: n,
                got: self.p.ncols,
            });
        }
        for c in 0..n {
            for k in self.p.colptr[c]..self.p.colptr[c + 1] {
                if self.p.rowval[k] > c {
                    return Err(SolverError::InvalidData(format!(
                        "P must be stored as its upper triangle; entry ({}, {c}) is below the diagonal",
                        self.p.rowval[k]
                    )));
                }
            }
        }
        if self.a.ncols != n {
            return Err(SolverError::Dimension {
                what: "A columns",
                expected: n,
                got: self.a.ncols,
            });
        }
        if self.q.iter().any(|v| !v.is_finite()) {
            return Err(SolverError::InvalidData("q has a non-finite entry".into()));
        }
        check_bounds(self.bounds(), n, self.a.nrows)
    }
}

/// Checks lengths and `lower ≤ upper`, no NaN, for a bound update: refused with the
/// [`SolverError`] naming the vector. `O(n + m)`, no allocation unless refused.
pub fn check_bounds(b: QpBounds<'_>, n: usize, m: usize) -> Result<(), SolverError> {
    for (what, v, len) in [
        ("lb", b.lb, n),
        ("ub", b.ub, n),
        ("l", b.l, m),
        ("u", b.u, m),
    ] {
        if v.len() != len {
            return Err(SolverError::Dimension {
                what,
                expected: len,
                got: v.len(),
            });
        }
    }
    for (name, lo, hi) in [("variable bound", b.lb, b.ub), ("row bound", b.l, b.u)] {
        for (i, (a, c)) in lo.iter().zip(hi).enumerate() {
            if a.is_nan() || c.is_nan() || a > c || *a == f64::INFINITY || *c == f64::NEG_INFINITY {
                return Err(SolverError::InvalidData(format!(
                    "{name} {i}: lower {a} and upper {c} do not form an interval"
                )));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pattern_is_kept_for_structural_zeros() {
        let m = CscMatrix::from_fn_pattern(2, 2, |r, c| r <= c, |r, c| (r + c) as f64);
        assert_eq!(m.nnz(), 3);
        assert_eq!(m.nzval, vec![0.0, 1.0, 2.0]);
        assert!(m.validate("m").is_ok());
        assert_eq!(m.to_dense_col_major(), vec![0.0, 0.0, 1.0, 2.0]);
    }

    #[test]
    fn bounds_must_be_intervals() {
        let ok = check_bounds(
            QpBounds {
                lb: &[0.0],
                ub: &[f64::INFINITY],
                l: &[],
                u: &[],
            },
            1,
            0,
        );
        assert!(ok.is_ok());
        let bad = check_bounds(
            QpBounds {
                lb: &[1.0],
                ub: &[0.0],
                l: &[],
                u: &[],
            },
            1,
            0,
        );
        assert!(bad.is_err());
    }
}
