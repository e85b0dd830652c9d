//! Errors of loading runs, computing metrics and drawing plots.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong producing a report.
#[derive(Debug, Error)]
pub enum ReportError {
    /// The bag could not be opened or a message could not be decoded.
    #[error(transparent)]
    Bag(#[from] mpc_rosbag::BagError),
    /// The bag has no diagnostics topic.
    #[error("{}: no `{topic}` topic (topics: {})", path.display(), available.join(", "))]
    MissingDiagnostics {
        /// The bag.
        path: PathBuf,
        /// The diagnostics topic looked for.
        topic: String,
        /// The topics the bag has.
        available: Vec<String>,
    },
    /// The diagnostics topic holds no message.
    #[error("{}: `{topic}` has no messages, nothing to report", path.display())]
    EmptyRun {
        /// The bag.
        path: PathBuf,
        /// The diagnostics topic.
        topic: String,
    },
    /// One cycle's diagnostics array is malformed.
    #[error(
        "{}: diagnostics cycle {cycle} (message {cycle}, t = {time_s:.3} s): {problem}",
        source_name
    )]
    BadCycle {
        /// The run (bag path or name).
        source_name: String,
        /// 0-based message index within the diagnostics topic.
        cycle: usize,
        /// Its time since the first diagnostics message, s.
        time_s: f64,
        /// What is wrong (length vs nx/nu, non-finite field, …).
        problem: String,
    },
    /// A position index given by the caller is not a state index.
    #[error("position index {index} is out of range for nx = {nx} (expected indices 0..{nx})")]
    BadPositionIndex {
        /// The index given.
        index: usize,
        /// Number of states.
        nx: usize,
    },
    /// A setting given by the caller is invalid.
    #[error("{field}: {problem}")]
    InvalidOption {
        /// The option.
        field: &'static str,
        /// What is wrong and what is expected.
        problem: String,
    },
    /// No bag was found where bags were expected.
    #[error("{}: no rosbag2 bag here (a folder with metadata.yaml, or a .mcap/.db3 file)", path.display())]
    NoBags {
        /// Where it looked.
        path: PathBuf,
    },
    /// Listing a folder failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The folder.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A plot could not be drawn or written.
    #[error("{}: plotting failed: {message}", path.display())]
    Plot {
        /// The output file.
        path: PathBuf,
        /// The drawing backend's message.
        message: String,
    },
}
