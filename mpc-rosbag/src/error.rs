//! Errors of the bag writer and reader; each names the file (or topic) and what is wrong.

use std::path::PathBuf;

use thiserror::Error;

use crate::cdr::CdrError;

/// Everything that can go wrong writing or reading a bag.
#[derive(Debug, Error)]
pub enum BagError {
    /// A file could not be created, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The bag folder to create exists already (rosbag2 never overwrites a recording).
    #[error("{}: exists already, not overwriting a recording", path.display())]
    AlreadyExists {
        /// The folder.
        path: PathBuf,
    },
    /// The path is neither a bag folder (with `metadata.yaml`) nor a `.mcap`/`.db3` file.
    #[error("{}: not a rosbag2 bag (expected a folder with metadata.yaml, or a .mcap or .db3 file)", path.display())]
    NotABag {
        /// The path given.
        path: PathBuf,
    },
    /// `metadata.yaml` is not valid YAML or lacks a required key.
    #[error("{}: invalid rosbag2 metadata: {source}", path.display())]
    Yaml {
        /// The metadata file.
        path: PathBuf,
        /// The parser's message (names the key and line).
        source: serde_norway::Error,
    },
    /// The bag uses something this reader does not support.
    #[error("{}: {what}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What is unsupported and what would be needed.
        what: String,
    },
    /// The MCAP container is malformed or truncated.
    #[error("{}: invalid MCAP: {source}", path.display())]
    Mcap {
        /// The MCAP file.
        path: PathBuf,
        /// The MCAP library's error.
        source: mcap::McapError,
    },
    /// The sqlite3 storage could not be read.
    #[cfg(feature = "sqlite")]
    #[error("{}: sqlite3 storage: {source}", path.display())]
    Sqlite {
        /// The `.db3` file.
        path: PathBuf,
        /// The SQLite error.
        source: rusqlite::Error,
    },
    /// The requested topic is not in the bag.
    #[error("{}: no topic `{topic}` (topics: {})", path.display(), available.join(", "))]
    UnknownTopic {
        /// The bag.
        path: PathBuf,
        /// The topic asked for.
        topic: String,
        /// The topics there are.
        available: Vec<String>,
    },
    /// The topic carries another message type than the one asked for.
    #[error("{}: topic `{topic}` has type `{found}`, not `{expected}`", path.display())]
    TypeMismatch {
        /// The bag.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Type requested.
        expected: String,
        /// Type recorded.
        found: String,
    },
    /// A message payload could not be decoded.
    #[error("{}: topic `{topic}`, message {index} (log time {log_time_ns} ns): {source}", path.display())]
    Decode {
        /// The bag.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// 0-based index of the message within the topic.
        index: u64,
        /// Its log time.
        log_time_ns: u64,
        /// What is wrong with the payload.
        source: CdrError,
    },
    /// A message could not be encoded.
    #[error("topic `{topic}`: {source}")]
    Encode {
        /// The topic.
        topic: String,
        /// What went wrong.
        source: CdrError,
    },
    /// A topic given to the writer is invalid (bad name, duplicate, unknown handle).
    #[error("topic `{topic}`: {problem}")]
    InvalidTopic {
        /// The topic.
        topic: String,
        /// What is wrong.
        problem: String,
    },
}

impl BagError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn mcap(path: impl Into<PathBuf>, source: mcap::McapError) -> Self {
        // An I/O failure inside the MCAP writer is still an I/O failure of that file.
        match source {
            mcap::McapError::Io(e) => Self::io(path, e),
            source => Self::Mcap {
                path: path.into(),
                source,
            },
        }
    }
}
