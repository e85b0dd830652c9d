//! Which bounds of a [`QpProblem`](crate::qp::QpProblem) are finite: part of its structure.
//!
//! Backends drop infinite bound sides at setup (a row with no finite side costs work and a
//! one-sided row needs one cone row, not two), so a later [`QpBounds`] update must keep the
//! same pattern. [`BoundPattern`] records it at setup and checks every update against it, with
//! an error that names the entry; all backends use it so they accept exactly the same updates.

use crate::error::SolverError;
use crate::qp::QpBounds;

/// The finite sides of one bound pair `lo ≤ v ≤ hi`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BoundShape {
    /// Both sides infinite.
    Free,
    /// Only the lower side is finite.
    LowerOnly,
    /// Only the upper side is finite.
    UpperOnly,
    /// Both sides finite, `lo < hi`.
    Interval,
    /// Both sides finite, `lo = hi`.
    Equality,
}

impl BoundShape {
    /// The shape of `lo ≤ v ≤ hi`.
    pub fn of(lo: f64, hi: f64) -> Self {
        match (lo.is_finite(), hi.is_finite()) {
            (false, false) => Self::Free,
            (true, false) => Self::LowerOnly,
            (false, true) => Self::UpperOnly,
            (true, true) if lo == hi => Self::Equality,
            (true, true) => Self::Interval,
        }
    }

    /// True when the lower side is finite.
    pub fn has_lower(self) -> bool {
        matches!(self, Self::LowerOnly | Self::Interval | Self::Equality)
    }

    /// True when the upper side is finite.
    pub fn has_upper(self) -> bool {
        matches!(self, Self::UpperOnly | Self::Interval | Self::Equality)
    }

    fn describe(self) -> &'static str {
        match self {
            Self::Free => "both sides infinite",
            Self::LowerOnly => "only the lower side finite",
            Self::UpperOnly => "only the upper side finite",
            Self::Interval => "both sides finite",
            Self::Equality => "an equality (lower = upper)",
        }
    }
}

/// The [`BoundShape`] of every variable bound and row bound, as set up.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BoundPattern {
    /// One per variable (`lb`, `ub`).
    pub vars: Vec<BoundShape>,
    /// One per general row (`l`, `u`).
    pub rows: Vec<BoundShape>,
}

impl BoundPattern {
    /// Records the pattern of `bounds`.
    pub fn of(bounds: QpBounds<'_>) -> Self {
        let shapes = |lo: &[f64], hi: &[f64]| {
            lo.iter()
                .zip(hi)
                .map(|(&a, &b)| BoundShape::of(a, b))
                .collect()
        };
        Self {
            vars: shapes(bounds.lb, bounds.ub),
            rows: shapes(bounds.l, bounds.u),
        }
    }

    /// Checks that `bounds` (already length-checked, e.g. by [`crate::qp::check_bounds`]) has
    /// the same finite sides as at setup.
    ///
    /// With `keep_equalities`, a bound that was an equality at setup must stay one (backends
    /// that turn equalities into a single equality constraint need this); an interval may
    /// always narrow to an equality.
    pub fn check(&self, bounds: QpBounds<'_>, keep_equalities: bool) -> Result<(), SolverError> {
        let groups = [
            ("variable bound", &self.vars, bounds.lb, bounds.ub),
            ("row bound", &self.rows, bounds.l, bounds.u),
        ];
        for (what, shapes, lo, hi) in groups {
            for (i, &setup) in shapes.iter().enumerate() {
                let now = BoundShape::of(lo[i], hi[i]);
                let same_sides =
                    setup.has_lower() == now.has_lower() && setup.has_upper() == now.has_upper();
                let eq_kept = !keep_equalities
                    || setup != BoundShape::Equality
                    || now == BoundShape::Equality;
                if !(same_sides && eq_kept) {
                    return Err(SolverError::InvalidData(format!(
                        "{what} {i}: was set up with {} but is now [{}, {}] ({}); which bounds \
                         are infinite{} is fixed at setup: set the problem up again",
                        setup.describe(),
                        lo[i],
                        hi[i],
                        now.describe(),
                        if keep_equalities {
                            " and which are equalities"
                        } else {
                            ""
                        },
                    )));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const INF: f64 = f64::INFINITY;

    fn b<'a>(lb: &'a [f64], ub: &'a [f64], l: &'a [f64], u: &'a [f64]) -> QpBounds<'a> {
        QpBounds { lb, ub, l, u }
    }

    #[test]
    fn finiteness_changes_are_refused_with_the_index() {
        let p = BoundPattern::of(b(&[0.0, -INF], &[1.0, INF], &[-INF], &[2.0]));
        assert!(p
            .check(b(&[0.5, -INF], &[0.7, INF], &[-INF], &[-3.0]), true)
            .is_ok());
        let e = p
            .check(b(&[0.0, -INF], &[1.0, 4.0], &[-INF], &[2.0]), false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("variable bound 1") && e.contains("both sides infinite"),
            "{e}"
        );
        let e = p
            .check(b(&[0.0, -INF], &[1.0, INF], &[0.0], &[2.0]), false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("row bound 0"), "{e}");
    }

    #[test]
    fn equalities_may_be_required_to_stay() {
        let p = BoundPattern::of(b(&[1.0], &[1.0], &[0.0], &[1.0]));
        let opened = b(&[1.0], &[2.0], &[0.0], &[1.0]);
        assert!(p.check(opened, false).is_ok());
        assert!(p.check(opened, true).is_err());
        // An interval narrowing to an equality is always fine.
        assert!(p.check(b(&[1.0], &[1.0], &[0.5], &[0.5]), true).is_ok());
    }
}
