//! Per-constraint working-set flags: the hot-start input and the final active set.

/// State of one constraint (a simple bound or a general row) in the working set.
///
/// An equality (`l = u`) is always in the working set whatever its flag; it is
/// reported as [`ActiveState::Upper`] when its multiplier is `≥ 0` and as
/// [`ActiveState::Lower`] otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ActiveState {
    /// Not in the working set.
    #[default]
    Inactive,
    /// Held at its lower bound (multiplier `≤ 0`).
    Lower,
    /// Held at its upper bound (multiplier `≥ 0`).
    Upper,
}

impl ActiveState {
    /// The flag a multiplier implies under the OSQP sign convention:
    /// `y > threshold` ⇒ upper, `y < −threshold` ⇒ lower, otherwise inactive.
    pub fn from_dual(y: f64, threshold: f64) -> Self {
        if y > threshold {
            ActiveState::Upper
        } else if y < -threshold {
            ActiveState::Lower
        } else {
            ActiveState::Inactive
        }
    }

    /// True unless [`ActiveState::Inactive`].
    pub fn is_active(self) -> bool {
        self != ActiveState::Inactive
    }
}

/// Which side of a constraint is held in the working set (internal; adds `Equality`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// `a z = l`, multiplier `≤ 0`.
    Lower,
    /// `a z = u`, multiplier `≥ 0`.
    Upper,
    /// `l = u`, multiplier free, never removed.
    Equality,
}

impl Kind {
    /// `+1` for upper, `−1` for lower: the sign a feasible multiplier has.
    /// Equalities have no sign constraint (returns 0).
    #[inline]
    pub(crate) fn sign(self) -> f64 {
        match self {
            Kind::Upper => 1.0,
            Kind::Lower => -1.0,
            Kind::Equality => 0.0,
        }
    }
}
