//! `metadata.yaml`, the index rosbag2 writes beside the storage files.
//!
//! Written as version 9 (Jazzy). Read leniently: versions 4 to 9, missing optional keys
//! defaulted, `offered_qos_profiles` either a YAML list (v9) or a YAML string (v8 and older).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// The metadata version this crate writes (Jazzy's).
pub const METADATA_VERSION: u32 = 9;

/// File name of the metadata inside a bag folder.
pub const METADATA_FILE: &str = "metadata.yaml";

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct MetadataFile {
    pub rosbag2_bagfile_information: BagInfo,
}

#[derive(Debug, Default, Clone, Copy, Serialize, Deserialize)]
pub(crate) struct Nanoseconds {
    pub nanoseconds: u64,
}

#[derive(Debug, Default, Clone, Copy, Serialize, Deserialize)]
pub(crate) struct SinceEpoch {
    pub nanoseconds_since_epoch: u64,
}

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct BagInfo {
    pub version: u32,
    pub storage_identifier: String,
    #[serde(default)]
    pub duration: Nanoseconds,
    #[serde(default)]
    pub starting_time: SinceEpoch,
    #[serde(default)]
    pub message_count: u64,
    #[serde(default)]
    pub topics_with_message_count: Vec<TopicWithCount>,
    #[serde(default)]
    pub compression_format: String,
    #[serde(default)]
    pub compression_mode: String,
    #[serde(default)]
    pub relative_file_paths: Vec<String>,
    #[serde(default)]
    pub files: Vec<FileInfo>,
    #[serde(default)]
    pub custom_data: Option<BTreeMap<String, String>>,
    #[serde(default)]
    pub ros_distro: Option<String>,
}

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct TopicWithCount {
    pub topic_metadata: TopicMetadata,
    #[serde(default)]
    pub message_count: u64,
}

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct TopicMetadata {
    pub name: String,
    #[serde(rename = "type")]
    pub type_name: String,
    #[serde(default = "cdr")]
    pub serialization_format: String,
    #[serde(default)]
    pub offered_qos_profiles: QosField,
    #[serde(default)]
    pub type_description_hash: String,
}

fn cdr() -> String {
    "cdr".to_string()
}

/// `offered_qos_profiles`: a list in version 9, a YAML document in a string before.
#[derive(Debug, Serialize, Deserialize)]
#[serde(untagged)]
pub(crate) enum QosField {
    Text(String),
    List(Vec<serde_norway::Value>),
}

impl Default for QosField {
    fn default() -> Self {
        Self::Text(String::new())
    }
}

impl QosField {
    /// The profiles as YAML text, whichever form they were stored in.
    pub fn to_text(&self) -> String {
        match self {
            Self::Text(s) => s.clone(),
            Self::List(v) if v.is_empty() => String::new(),
            Self::List(v) => serde_norway::to_string(v)
                .map(|s| s.trim_end().to_string())
                .unwrap_or_default(),
        }
    }
}

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct FileInfo {
    pub path: String,
    #[serde(default)]
    pub starting_time: SinceEpoch,
    #[serde(default)]
    pub duration: Nanoseconds,
    #[serde(default)]
    pub message_count: u64,
}

/// What a bag's `metadata.yaml` says about the recording as a whole.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagMetadata {
    /// rosbag2 metadata version (8 for Iron, 9 for Jazzy, …).
    pub version: u32,
    /// Storage plugin: `mcap` or `sqlite3`.
    pub storage_identifier: String,
    /// Time between the first and the last message, ns.
    pub duration_ns: u64,
    /// Timestamp of the first message, ns (sim time counts from 0).
    pub starting_time_ns: u64,
    /// Messages over all topics.
    pub message_count: u64,
    /// Storage files, relative to the bag folder.
    pub relative_file_paths: Vec<String>,
    /// `compression_format` (empty when uncompressed).
    pub compression_format: String,
    /// `compression_mode` (empty, `file` or `message`).
    pub compression_mode: String,
    /// The ROS distribution that recorded it, if stated.
    pub ros_distro: Option<String>,
}

impl From<&BagInfo> for BagMetadata {
    fn from(i: &BagInfo) -> Self {
        Self {
            version: i.version,
            storage_identifier: i.storage_identifier.clone(),
            duration_ns: i.duration.nanoseconds,
            starting_time_ns: i.starting_time.nanoseconds_since_epoch,
            message_count: i.message_count,
            relative_file_paths: i.relative_file_paths.clone(),
            compression_format: i.compression_format.clone(),
            compression_mode: i.compression_mode.clone(),
            ros_distro: i.ros_distro.clone(),
        }
    }
}
