//! What the trace examples share: their argument and output formats (the pytest side
//! writes the arguments and reads the lines, `python/tests/conftest.py`).

/// A comma-separated list of numbers (an argument). Panics with the expected format.
pub fn values(arg: &str) -> Vec<f64> {
    arg.split(',')
        .map(|v| v.trim().parse().expect("a comma-separated list of numbers"))
        .collect()
}

/// `v` as one output line: space-separated, each number as Rust's `{:?}` prints it (the
/// shortest text that reads back to the same bits).
pub fn line(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(" ")
}
