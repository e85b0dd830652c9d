//! The QoS profile a recorded publisher offered, in rosbag2's YAML form.
//!
//! rosbag2 stores the offered profiles twice: in `metadata.yaml` (`offered_qos_profiles` of each
//! topic) and in the MCAP channel metadata (key `offered_qos_profiles`, a YAML string). `rosbags`
//! matches the two and silently yields no messages when they differ, so the writer renders both
//! from the same [`QosProfile`] values. Version 9 (Jazzy) writes a YAML list with enum names
//! (`keep_last`, `reliable`, …); version 8 wrote a YAML string with integer enums.

use serde::{Deserialize, Serialize};

/// History policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QosHistory {
    /// Middleware default.
    SystemDefault,
    /// Keep the last `depth` samples.
    KeepLast,
    /// Keep everything.
    KeepAll,
    /// Unknown.
    Unknown,
}

/// Reliability policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QosReliability {
    /// Middleware default.
    SystemDefault,
    /// Retransmit until acknowledged.
    Reliable,
    /// Fire and forget.
    BestEffort,
    /// Unknown.
    Unknown,
    /// Match whatever the peers offer.
    BestAvailable,
}

/// Durability policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QosDurability {
    /// Middleware default.
    SystemDefault,
    /// Late joiners get the last samples.
    TransientLocal,
    /// No history for late joiners.
    Volatile,
    /// Unknown.
    Unknown,
    /// Match whatever the peers offer.
    BestAvailable,
}

/// Liveliness policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QosLiveliness {
    /// Middleware default.
    SystemDefault,
    /// Asserted by the middleware.
    Automatic,
    /// Asserted by the node (deprecated in ROS).
    ManualByNode,
    /// Asserted per topic by the publisher.
    ManualByTopic,
    /// Unknown.
    Unknown,
    /// Match whatever the peers offer.
    BestAvailable,
}

/// A duration as rosbag2 writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosDuration {
    /// Seconds.
    pub sec: i64,
    /// Nanoseconds.
    pub nsec: i64,
}

impl QosDuration {
    /// rmw's "infinite" duration (`RMW_DURATION_INFINITE`), as rosbag2 records it.
    pub const INFINITE: Self = Self {
        sec: 9_223_372_036,
        nsec: 854_775_807,
    };
}

/// One offered QoS profile (field order as rosbag2 writes it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosProfile {
    /// History.
    pub history: QosHistory,
    /// History depth.
    pub depth: u32,
    /// Reliability.
    pub reliability: QosReliability,
    /// Durability.
    pub durability: QosDurability,
    /// Deadline.
    pub deadline: QosDuration,
    /// Lifespan.
    pub lifespan: QosDuration,
    /// Liveliness.
    pub liveliness: QosLiveliness,
    /// Liveliness lease duration.
    pub liveliness_lease_duration: QosDuration,
    /// Whether the topic name bypasses ROS namespacing.
    pub avoid_ros_namespace_conventions: bool,
}

impl QosProfile {
    /// rclcpp's default publisher profile: keep last 10, reliable, volatile, automatic.
    pub const fn default_publisher() -> Self {
        Self {
            history: QosHistory::KeepLast,
            depth: 10,
            reliability: QosReliability::Reliable,
            durability: QosDurability::Volatile,
            deadline: QosDuration::INFINITE,
            lifespan: QosDuration::INFINITE,
            liveliness: QosLiveliness::Automatic,
            liveliness_lease_duration: QosDuration::INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }
}

impl Default for QosProfile {
    fn default() -> Self {
        Self::default_publisher()
    }
}

/// Renders profiles as the version-9 YAML list text used in the MCAP channel metadata.
pub(crate) fn profiles_yaml(profiles: &[QosProfile]) -> Result<String, serde_norway::Error> {
    if profiles.is_empty() {
        return Ok(String::new());
    }
    Ok(serde_norway::to_string(profiles)?.trim_end().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_uses_enum_names_and_round_trips() {
        let text = profiles_yaml(&[QosProfile::default_publisher()]).unwrap();
        assert!(text.starts_with("- history: keep_last\n"), "{text}");
        assert!(text.contains("reliability: reliable"), "{text}");
        assert!(text.contains("sec: 9223372036"), "{text}");
        let back: Vec<QosProfile> = serde_norway::from_str(&text).unwrap();
        assert_eq!(back, vec![QosProfile::default_publisher()]);
    }
}
