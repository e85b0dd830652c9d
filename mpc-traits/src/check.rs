//! Checks the vocabulary's types share (the problem's boxes in [`crate::mpc`], the general
//! terms' bounds in [`crate::terms`]), in a module of their own so that neither depends on the
//! other for them.

use crate::error::ConfigError;

/// Lengths, NaN and order of an interval `[lo, hi]` of `len` entries, naming the field. The
/// one place this check is written: the boxes here and the terminal set's bounds use it.
pub(crate) fn check_interval(
    lo_name: &str,
    hi_name: &str,
    lo: &[f64],
    hi: &[f64],
    len: usize,
) -> Result<(), ConfigError> {
    for (name, v) in [(lo_name, lo), (hi_name, hi)] {
        if v.len() != len {
            return Err(ConfigError::new(
                name,
                format!("expected {len} values, got {}", v.len()),
            ));
        }
        if let Some(i) = v.iter().position(|x| x.is_nan()) {
            return Err(ConfigError::new(format!("{name}[{i}]"), "is NaN"));
        }
    }
    for i in 0..len {
        match interval_fault(lo[i], hi[i]) {
            // Refused above, naming the side.
            None | Some(IntervalFault::Nan) => {}
            Some(IntervalFault::Reversed) => {
                return Err(ConfigError::new(
                    format!("{lo_name}[{i}]"),
                    format!("lower bound {} is above {hi_name}[{i}] = {}", lo[i], hi[i]),
                ))
            }
            Some(IntervalFault::Unreachable) => {
                return Err(ConfigError::new(
                    format!("{lo_name}[{i}]"),
                    "an interval cannot start at +inf or end at -inf",
                ))
            }
        }
    }
    Ok(())
}

/// Why one entry `[lo, hi]` is not an interval: the per-entry rule every bound check of the
/// vocabulary applies (the boxes and terminal set above, the per-cycle term updates in
/// [`crate::terms`]), so that a bound accepted at build is accepted for a cycle and back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum IntervalFault {
    /// An end is NaN.
    Nan,
    /// The lower end is above the upper one.
    Reversed,
    /// It starts at +∞ or ends at −∞: no value lies in it.
    Unreachable,
}

/// The fault of the entry `[lo, hi]`, or `None` when it is an interval (`lo ≤ hi`, no NaN,
/// `lo < +∞`, `hi > −∞`; infinite ends otherwise allowed, `lo == hi` an equality). Checked
/// in that order. Constant time.
pub(crate) fn interval_fault(lo: f64, hi: f64) -> Option<IntervalFault> {
    if lo.is_nan() || hi.is_nan() {
        Some(IntervalFault::Nan)
    } else if lo > hi {
        Some(IntervalFault::Reversed)
    } else if lo == f64::INFINITY || hi == f64::NEG_INFINITY {
        Some(IntervalFault::Unreachable)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_per_entry_rule() {
        let inf = f64::INFINITY;
        for (lo, hi) in [
            (0.0, 1.0),
            (1.0, 1.0),
            (-inf, inf),
            (-inf, -1.0),
            (2.0, inf),
        ] {
            assert_eq!(interval_fault(lo, hi), None, "[{lo}, {hi}]");
        }
        assert_eq!(interval_fault(f64::NAN, 1.0), Some(IntervalFault::Nan));
        assert_eq!(interval_fault(0.0, f64::NAN), Some(IntervalFault::Nan));
        assert_eq!(interval_fault(1.0, 0.0), Some(IntervalFault::Reversed));
        assert_eq!(interval_fault(inf, inf), Some(IntervalFault::Unreachable));
        assert_eq!(interval_fault(-inf, -inf), Some(IntervalFault::Unreachable));
    }
}
