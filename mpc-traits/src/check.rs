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
        if lo[i] > hi[i] {
            return Err(ConfigError::new(
                format!("{lo_name}[{i}]"),
                format!("lower bound {} is above {hi_name}[{i}] = {}", lo[i], hi[i]),
            ));
        }
        if lo[i] == f64::INFINITY || hi[i] == f64::NEG_INFINITY {
            return Err(ConfigError::new(
                format!("{lo_name}[{i}]"),
                "an interval cannot start at +inf or end at -inf",
            ));
        }
    }
    Ok(())
}
