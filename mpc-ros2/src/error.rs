//! Errors of building and running the node.

use thiserror::Error;

/// Why the node (or the hardware bridge) could not be created or keeps failing.
#[derive(Debug, Error)]
pub enum NodeError {
    /// A node setting is invalid (names the field).
    #[error("node setting `{field}`: {reason}")]
    Config {
        /// The setting, e.g. `command_topic` or `ROS_DOMAIN_ID`.
        field: &'static str,
        /// What is wrong and what is expected.
        reason: String,
    },
    /// The controller refused a lifecycle call or its parameters.
    #[error("controller: {0}")]
    Controller(#[from] mpc_controller::ControllerError),
    /// DDS could not create something (participant, topic, reader, writer, service).
    #[error("DDS: could not create {what}: {reason}")]
    Dds {
        /// What was being created.
        what: String,
        /// The middleware's message.
        reason: String,
    },
    /// A thread could not be started.
    #[error("could not start the `{name}` thread: {source}")]
    Thread {
        /// Thread name.
        name: &'static str,
        /// The OS error.
        source: std::io::Error,
    },
}

impl NodeError {
    pub(crate) fn dds(what: impl Into<String>, e: impl std::fmt::Display) -> Self {
        Self::Dds {
            what: what.into(),
            reason: e.to_string(),
        }
    }
}
