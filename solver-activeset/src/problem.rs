//! Dense problem data, validated on construction and on every update.
//!
//! ```text
//!   minimise   ½ zᵀ H z + fᵀ z
//!   subject to lb ≤ z ≤ ub        (n simple bounds; entries may be ±∞)
//!              l  ≤ A z ≤ u       (m general rows;  entries may be ±∞, l = u is an equality)
//! ```
//!
//! `H` is stored as a full symmetric `n × n` array (row- and column-major coincide),
//! `A` row-major `m × n`. Sizes are fixed at construction; the `update_*` methods
//! replace values only.

use thiserror::Error;

/// Invalid problem data. Every variant names the offending field and, where it
/// applies, the index and the expected shape.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProblemError {
    /// A slice has the wrong length.
    #[error("`{field}` has length {actual}, expected {expected}")]
    Length {
        /// Field name.
        field: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        actual: usize,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("`{field}[{index}]` is {value}, expected a finite number")]
    NotFinite {
        /// Field name.
        field: &'static str,
        /// Flat index into the field.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A bound is NaN, or a lower bound is +∞, or an upper bound is −∞.
    #[error(
        "`{field}[{index}]` is {value}: bounds may be ±∞ only on their own side and never NaN"
    )]
    BadBound {
        /// Field name.
        field: &'static str,
        /// Index of the bound.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A lower bound exceeds its upper bound.
    #[error("`{lower}[{index}]` = {lo} exceeds `{upper}[{index}]` = {hi}")]
    CrossedBounds {
        /// Name of the lower-bound field.
        lower: &'static str,
        /// Name of the upper-bound field.
        upper: &'static str,
        /// Index of the pair.
        index: usize,
        /// Lower value.
        lo: f64,
        /// Upper value.
        hi: f64,
    },
    /// `H` is not symmetric.
    #[error("`h` is not symmetric: h[{row},{col}] = {a} but h[{col},{row}] = {b}")]
    NotSymmetric {
        /// Row index.
        row: usize,
        /// Column index.
        col: usize,
        /// `h[row, col]`.
        a: f64,
        /// `h[col, row]`.
        b: f64,
    },
}

/// `(lb, ub, l, u)`, borrowed.
pub(crate) type BoundSlices<'a> = (&'a [f64], &'a [f64], &'a [f64], &'a [f64]);

/// A dense strictly convex QP with simple bounds and two-sided general rows.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseQp {
    n: usize,
    m: usize,
    h: Vec<f64>,
    f: Vec<f64>,
    a: Vec<f64>,
    l: Vec<f64>,
    u: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
}

fn check_len(field: &'static str, v: &[f64], expected: usize) -> Result<(), ProblemError> {
    if v.len() != expected {
        return Err(ProblemError::Length {
            field,
            expected,
            actual: v.len(),
        });
    }
    Ok(())
}

fn check_finite(field: &'static str, v: &[f64]) -> Result<(), ProblemError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(ProblemError::NotFinite {
            field,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

fn check_bounds(
    lower: &'static str,
    lo: &[f64],
    upper: &'static str,
    hi: &[f64],
) -> Result<(), ProblemError> {
    for (index, (&a, &b)) in lo.iter().zip(hi).enumerate() {
        if a.is_nan() || a == f64::INFINITY {
            return Err(ProblemError::BadBound {
                field: lower,
                index,
                value: a,
            });
        }
        if b.is_nan() || b == f64::NEG_INFINITY {
            return Err(ProblemError::BadBound {
                field: upper,
                index,
                value: b,
            });
        }
        if a > b {
            return Err(ProblemError::CrossedBounds {
                lower,
                upper,
                index,
                lo: a,
                hi: b,
            });
        }
    }
    Ok(())
}

/// Checks a Hessian's length, finiteness and symmetry.
pub(crate) fn validate_hessian(n: usize, h: &[f64]) -> Result<(), ProblemError> {
    check_len("h", h, n * n)?;
    check_finite("h", h)?;
    for row in 0..n {
        for col in row + 1..n {
            let (a, b) = (h[row * n + col], h[col * n + row]);
            // Symmetric up to rounding of whoever assembled it.
            if (a - b).abs() > 1e-12 * (1.0 + a.abs().max(b.abs())) {
                return Err(ProblemError::NotSymmetric { row, col, a, b });
            }
        }
    }
    Ok(())
}

impl DenseQp {
    /// Validates and stores a problem. `n = f.len()`, `m = l.len()`;
    /// `h` is `n × n` symmetric, `a` is `m × n` **row-major**.
    ///
    /// Positive definiteness of `h` is checked when a [`crate::Solver`] factors it.
    ///
    /// Refused with the first [`ProblemError`] found, naming the field (and index): a length
    /// that does not fit `n`, `m`; a non-finite value in `h`, `f` or `a`; an asymmetric `h`;
    /// a NaN bound, an infinity on the wrong side, crossed bounds. Keeps the vectors (no
    /// copy); `O(n² + m·n)`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        h: Vec<f64>,
        f: Vec<f64>,
        a: Vec<f64>,
        l: Vec<f64>,
        u: Vec<f64>,
        lb: Vec<f64>,
        ub: Vec<f64>,
    ) -> Result<Self, ProblemError> {
        let n = f.len();
        let m = l.len();
        validate_hessian(n, &h)?;
        check_len("f", &f, n)?;
        check_finite("f", &f)?;
        check_len("a", &a, m * n)?;
        check_finite("a", &a)?;
        check_len("u", &u, m)?;
        check_bounds("l", &l, "u", &u)?;
        check_len("lb", &lb, n)?;
        check_len("ub", &ub, n)?;
        check_bounds("lb", &lb, "ub", &ub)?;
        Ok(Self {
            n,
            m,
            h,
            f,
            a,
            l,
            u,
            lb,
            ub,
        })
    }

    /// Number of variables `n`.
    pub fn num_variables(&self) -> usize {
        self.n
    }
    /// Number of general rows `m`.
    pub fn num_rows(&self) -> usize {
        self.m
    }
    /// `H`, `n × n` symmetric.
    pub fn hessian(&self) -> &[f64] {
        &self.h
    }
    /// `f`, length `n`.
    pub fn linear_term(&self) -> &[f64] {
        &self.f
    }
    /// `A`, `m × n` row-major.
    pub fn constraint_matrix(&self) -> &[f64] {
        &self.a
    }
    /// Row lower bounds `l`.
    pub fn row_lower(&self) -> &[f64] {
        &self.l
    }
    /// Row upper bounds `u`.
    pub fn row_upper(&self) -> &[f64] {
        &self.u
    }
    /// Variable lower bounds `lb`.
    pub fn var_lower(&self) -> &[f64] {
        &self.lb
    }
    /// Variable upper bounds `ub`.
    pub fn var_upper(&self) -> &[f64] {
        &self.ub
    }

    /// Replaces `f` (no allocation, `O(n)`). Refused (naming `f`: length, a value not
    /// finite), nothing changed.
    pub fn update_linear_term(&mut self, f: &[f64]) -> Result<(), ProblemError> {
        check_len("f", f, self.n)?;
        check_finite("f", f)?;
        self.f.copy_from_slice(f);
        Ok(())
    }

    /// Replaces `l` and `u` (no allocation, `O(m)`). Refused (naming `l` or `u`: length, a
    /// bad or crossed bound), nothing changed.
    pub fn update_row_bounds(&mut self, l: &[f64], u: &[f64]) -> Result<(), ProblemError> {
        check_len("l", l, self.m)?;
        check_len("u", u, self.m)?;
        check_bounds("l", l, "u", u)?;
        self.l.copy_from_slice(l);
        self.u.copy_from_slice(u);
        Ok(())
    }

    /// Replaces `lb` and `ub` (no allocation, `O(n)`). Refused (naming `lb` or `ub`: length,
    /// a bad or crossed bound), nothing changed.
    pub fn update_var_bounds(&mut self, lb: &[f64], ub: &[f64]) -> Result<(), ProblemError> {
        check_len("lb", lb, self.n)?;
        check_len("ub", ub, self.n)?;
        check_bounds("lb", lb, "ub", ub)?;
        self.lb.copy_from_slice(lb);
        self.ub.copy_from_slice(ub);
        Ok(())
    }

    /// Replaces `H` (values only; the caller refactors). Refused (naming `h`: length, a value
    /// not finite, not symmetric), nothing changed. No allocation, `O(n²)`.
    pub fn update_hessian(&mut self, h: &[f64]) -> Result<(), ProblemError> {
        validate_hessian(self.n, h)?;
        self.h.copy_from_slice(h);
        Ok(())
    }

    /// Replaces `A` (row-major, values only; the caller recomputes the transform). Refused
    /// (naming `a`: length, a value not finite), nothing changed. No allocation, `O(m·n)`.
    pub fn update_constraint_matrix(&mut self, a: &[f64]) -> Result<(), ProblemError> {
        check_len("a", a, self.m * self.n)?;
        check_finite("a", a)?;
        self.a.copy_from_slice(a);
        Ok(())
    }

    /// Replaces `A` without validation (lengths and finiteness checked by the caller: the
    /// `QpSolver` adapter checks the CSC values it scatters).
    pub(crate) fn set_constraint_matrix_unchecked(&mut self, a: &[f64]) {
        self.a.copy_from_slice(a);
    }

    /// Replaces `f` and all bounds without validation: for callers that validated the
    /// same conditions already (the `QpSolver` adapter runs the framework's checks).
    pub(crate) fn set_unchecked(&mut self, f: Option<&[f64]>, bounds: Option<BoundSlices<'_>>) {
        if let Some(f) = f {
            self.f.copy_from_slice(f);
        }
        if let Some((lb, ub, l, u)) = bounds {
            self.lb.copy_from_slice(lb);
            self.ub.copy_from_slice(ub);
            self.l.copy_from_slice(l);
            self.u.copy_from_slice(u);
        }
    }

    /// Bounds `(lower, upper)` of constraint `c` in the solver's joint numbering:
    /// `c < n` is the simple bound on `z_c`, `c ≥ n` is general row `c − n`.
    #[inline]
    pub(crate) fn bounds_of(&self, c: usize) -> (f64, f64) {
        if c < self.n {
            (self.lb[c], self.ub[c])
        } else {
            (self.l[c - self.n], self.u[c - self.n])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok() -> DenseQp {
        DenseQp::new(
            vec![2.0, 0.0, 0.0, 2.0],
            vec![1.0, 1.0],
            vec![1.0, 1.0],
            vec![-1.0],
            vec![1.0],
            vec![f64::NEG_INFINITY; 2],
            vec![f64::INFINITY; 2],
        )
        .unwrap()
    }

    #[test]
    fn errors_name_the_field() {
        let mut p = ok();
        let e = p.update_row_bounds(&[2.0], &[1.0]).unwrap_err();
        assert!(
            e.to_string().contains("`l[0]` = 2 exceeds `u[0]` = 1"),
            "{e}"
        );
        let e = p.update_linear_term(&[1.0]).unwrap_err();
        assert!(
            e.to_string().contains("`f` has length 1, expected 2"),
            "{e}"
        );
        let e = p.update_linear_term(&[1.0, f64::NAN]).unwrap_err();
        assert!(e.to_string().contains("`f[1]`"), "{e}");
        let e = p
            .update_var_bounds(&[f64::INFINITY, 0.0], &[1.0, 1.0])
            .unwrap_err();
        assert!(matches!(
            e,
            ProblemError::BadBound {
                field: "lb",
                index: 0,
                ..
            }
        ));
        let e = p.update_hessian(&[2.0, 1.0, 0.0, 2.0]).unwrap_err();
        assert!(matches!(e, ProblemError::NotSymmetric { .. }));
        // Nothing was half-applied.
        assert_eq!(p, ok());
    }
}
