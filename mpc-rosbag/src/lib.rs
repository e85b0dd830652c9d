//! rosbag2 recordings of the MPC topics, without a ROS install: a writer producing bags that
//! ROS 2 tools open, and a reader for those and for bags a real `ros2 bag record` made.
//!
//! - [`msgs`] (the `mpc-msgs` crate, re-exported): `std_msgs/Float64MultiArray`,
//!   `sensor_msgs/JointState`, `trajectory_msgs/JointTrajectory`, `geometry_msgs/PoseStamped`,
//!   `nav_msgs/Path`, the control_msgs types and what they contain, each with its ROS name,
//!   concatenated `.msg` definition and RIHS01 hash ([`RosMessage`]). The same types the DDS
//!   node (`mpc-ros2`) publishes.
//! - [`cdr`] (from `mpc-msgs`): the XCDR1 little-endian encoder/decoder (allocation-aware,
//!   panic-free on garbage).
//! - [`BagWriter`]: a bag folder with `metadata.yaml` (version 9, storage `mcap`) and
//!   `<name>_0.mcap`.
//! - [`Bag`]: opens a bag folder, a `.mcap` file, or (feature `sqlite`) a `.db3` storage; lists
//!   topics with types and counts, iterates a topic's messages decoded to a typed message.
//!
//! # Bag layout
//!
//! ```text
//! run_01/                      the bag folder (must not exist before recording)
//! ├── metadata.yaml            rosbag2_bagfile_information, version 9:
//! │                              storage_identifier: mcap, duration, starting_time,
//! │                              message_count, topics_with_message_count (name, type,
//! │                              serialization_format: cdr, offered_qos_profiles as a YAML
//! │                              list, type_description_hash), relative_file_paths, files,
//! │                              compression_format/mode: "", custom_data, ros_distro
//! └── run_01_0.mcap            MCAP, profile `ros2`, zstd chunks (default):
//!                                schema per type: name `std_msgs/msg/Float64MultiArray`,
//!                                  encoding `ros2msg`, data = concatenated .msg definition
//!                                channel per topic: message encoding `cdr`, metadata
//!                                  `offered_qos_profiles` (same YAML as metadata.yaml) and
//!                                  `topic_type_hash` (RIHS01)
//!                                messages: log_time = publish_time = timestamp (ns), sequence
//!                                  numbered per channel from 1
//!                                metadata record `rosbag2` {serialized_metadata: …}
//! ```
//!
//! Timestamps are whatever the caller passes; this project's simulator passes sim time in
//! nanoseconds from 0 (so `ros2 bag info` shows a start in 1970).
//!
//! # Example
//!
//! ```
//! use mpc_rosbag::msgs::{Float64MultiArray, JointState};
//! use mpc_rosbag::{Bag, BagWriter, QosProfile};
//!
//! # fn main() -> Result<(), mpc_rosbag::BagError> {
//! let dir = std::env::temp_dir().join(format!("mpc_rosbag_doc_{}", std::process::id()));
//! # let _ = std::fs::remove_dir_all(&dir);
//! let mut writer = BagWriter::create(&dir)?;
//! let qos = QosProfile::default_publisher();
//! let diag = writer.add_topic::<Float64MultiArray>("/mpc_controller/diagnostics", &qos)?;
//! let joints = writer.add_topic::<JointState>("/joint_states", &qos)?;
//! let mut js = JointState {
//!     name: vec!["joint1".into()],
//!     position: vec![0.0],
//!     ..Default::default()
//! };
//! for k in 0..10u64 {
//!     let t = k * 10_000_000; // 100 Hz sim time, ns
//!     writer.write(diag, t, &Float64MultiArray::from_slice(&[k as f64, 1.0]))?;
//!     js.position[0] = 0.01 * k as f64;
//!     writer.write(joints, t, &js)?;
//! }
//! let summary = writer.finish()?;
//! assert_eq!(summary.message_count, 20);
//!
//! let bag = Bag::open(&dir)?;
//! assert_eq!(bag.topic("/joint_states").unwrap().message_count, 10);
//! let first = bag.messages::<Float64MultiArray>("/mpc_controller/diagnostics")?.next().unwrap()?;
//! assert_eq!(first.message.data, vec![0.0, 1.0]);
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok(()) }
//! ```
//!
//! # Reading real recordings
//!
//! [`Bag::open`] accepts what Jazzy's `ros2 bag record` writes (metadata version 8 or 9,
//! `offered_qos_profiles` as a YAML list or a YAML string, zstd- or lz4-compressed MCAP chunks,
//! several storage files) and, with the `sqlite` cargo feature, the older sqlite3 storage
//! (`.db3`, tables `topics` and `messages`). The feature is off by default because it compiles
//! SQLite from C (slow on a small machine). Topic counts come from
//! the storage itself (MCAP summary statistics, or a scan of a file without summary), not from
//! `metadata.yaml`. A truncated MCAP (a recorder killed before closing) is an error naming the
//! file, not silently a shorter run. Bags compressed per file or per message
//! (`compression_mode: file|message`) are refused with a message saying so.
//!
//! # Dependencies
//!
//! `mcap` (the container; features `zstd` and `lz4` because real bags are compressed),
//! `serde` + `serde_norway` (metadata.yaml, QoS YAML), `thiserror` (errors naming file and
//! problem), optional `rusqlite` with SQLite bundled (feature `sqlite`, the `.db3` storage).
// docs.rs (`--cfg docsrs`, nightly): badges naming the cargo feature each gated item needs.
#![cfg_attr(docsrs, feature(doc_cfg))]
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub use mpc_msgs::cdr;
mod chunk_guard;
mod error;
mod metadata;
pub use mpc_msgs as msgs;
mod qos;
mod reader;
#[cfg(feature = "sqlite")]
mod sqlite;
mod topic;
mod writer;

pub use error::BagError;
pub use metadata::{BagMetadata, METADATA_FILE, METADATA_VERSION};
pub use msgs::RosMessage;
pub use qos::{QosDurability, QosDuration, QosHistory, QosLiveliness, QosProfile, QosReliability};
pub use reader::{Bag, Messages, RawMessage, RawMessages, Stamped};
pub use topic::TopicInfo;
pub use writer::{
    BagSummary, BagWriter, ChunkCompression, RawTopic, Topic, TopicSpec, WriterOptions,
};

/// Whether `path` looks like a bag: a folder with `metadata.yaml`, or a `.mcap`/`.db3` file.
/// Looks at the file system only (no file is opened); never fails.
pub fn is_bag(path: &std::path::Path) -> bool {
    if path.is_dir() {
        return path.join(METADATA_FILE).is_file();
    }
    path.is_file()
        && matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("mcap") | Some("db3")
        )
}

// The README's example runs as a doctest too, so the crates.io page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
