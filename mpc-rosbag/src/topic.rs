//! [`TopicInfo`]: one topic of a bag as a storage (MCAP or sqlite3) describes it. A module of
//! its own so that the storages produce it without depending on the reader that uses them.

/// One topic of a bag, as the storage describes it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// Topic name.
    pub name: String,
    /// ROS type, e.g. `std_msgs/msg/Float64MultiArray`.
    pub type_name: String,
    /// Serialization format (`cdr`).
    pub serialization_format: String,
    /// Messages recorded (counted from the storage, not trusted from `metadata.yaml`).
    pub message_count: u64,
    /// Offered QoS profiles as YAML text (list or legacy string form, as stored).
    pub offered_qos_profiles: String,
    /// RIHS01 type hash, empty if the recorder did not store one.
    pub type_hash: String,
    /// Message definition stored with the bag (MCAP schema), if any.
    pub definition: Option<String>,
}
