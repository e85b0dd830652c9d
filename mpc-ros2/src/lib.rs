//! The MPC controller as a ROS 2 node over DDS (ros2-client / RustDDS).
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod config;
mod dds;
pub mod error;
pub mod hardware_bridge;
pub mod joint_state;
pub mod msgs;
pub mod names;
mod node;
pub mod parameters;
pub mod peer;
pub mod rt;

pub use config::{DdsConfig, DiscoveryRange, NodeConfig, ServiceMapping, StalePolicy};
pub use error::NodeError;
pub use node::{MpcNode, NodeStats};
pub use rt::NodeStatus;
