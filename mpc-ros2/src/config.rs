//! Node settings (what is not a controller parameter): names, topics, rate, staleness, DDS.

use crate::error::NodeError;
use std::time::Duration;

/// What the node does when joint states go stale (none received for
/// [`NodeConfig::stale_timeout`]).
///
/// Either way the controller does not run on an old state, the node logs the transition
/// (and the recovery), and [`NodeStatus::Stale`](crate::NodeStatus::Stale) is reported.
/// What differs is what the effort controller is left with:
///
/// - [`StopPublishing`](Self::StopPublishing) (default): nothing more is published.
///   `JointGroupEffortController` keeps applying the **last command it received** until a new
///   one arrives (it has no timeout of its own). That is the right choice when the loss is a
///   monitoring glitch and the last effort is what holds the robot (an arm against gravity:
///   zero effort would drop it), and when a watchdog on the ros2_control side (hardware
///   interface or a safety controller) owns the decision to stop. On recovery the controller
///   resumes from the fresh state with that same last command as `u₋₁`, so the rate limits
///   stay honest.
/// - [`PublishZero`](Self::PublishZero): zero effort is published every cycle while stale.
///   Right for robots whose safe state is "no effort" (brakes, horizontal joints, a compliant
///   system), wrong for a gravity-loaded arm. On recovery the controller is re-activated at
///   the fresh state with `u₋₁ = 0` (the effort actually applied), and holds that state until a
///   new reference arrives — after an outage the robot may have moved, and jumping back to an
///   old reference is not a decision to make silently.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StalePolicy {
    /// Stop publishing commands (the effort controller holds its last command).
    #[default]
    StopPublishing,
    /// Publish zero effort every cycle while stale.
    PublishZero,
}

impl StalePolicy {
    /// Parses `stop` (or `stop_publishing`) / `zero` (or `publish_zero`); anything else is
    /// [`NodeError::Config`] naming `stale_policy`.
    pub fn parse(s: &str) -> Result<Self, NodeError> {
        match s {
            "stop" | "stop_publishing" => Ok(Self::StopPublishing),
            "zero" | "publish_zero" => Ok(Self::PublishZero),
            other => Err(NodeError::Config {
                field: "stale_policy",
                reason: format!("unknown policy `{other}`; expected stop | zero"),
            }),
        }
    }
}

/// How service requests and replies are laid out on DDS. ROS 2 middlewares differ here, so the
/// parameter services only work with a ROS 2 system whose RMW uses the same mapping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ServiceMapping {
    /// The "enhanced" RPC-over-DDS mapping used by `rmw_fastrtps_cpp`, ROS 2 Jazzy's default
    /// middleware: the request id travels as a sample identity, the payload is the bare request.
    #[default]
    FastDds,
    /// The layout of `rmw_cyclonedds_cpp`: a 16-byte header (client GUID half, sequence
    /// number) before the request and the reply.
    Cyclone,
}

impl ServiceMapping {
    /// Parses `fastdds` (or `fastrtps`, `enhanced`) / `cyclone` (or `cyclonedds`); anything
    /// else is [`NodeError::Config`] naming `service_mapping`.
    pub fn parse(s: &str) -> Result<Self, NodeError> {
        match s {
            "fastdds" | "fastrtps" | "enhanced" => Ok(Self::FastDds),
            "cyclone" | "cyclonedds" => Ok(Self::Cyclone),
            other => Err(NodeError::Config {
                field: "service_mapping",
                reason: format!("unknown service mapping `{other}`; expected fastdds | cyclone"),
            }),
        }
    }

    pub(crate) fn to_ros2_client(self) -> ros2_client::ServiceMapping {
        match self {
            Self::FastDds => ros2_client::ServiceMapping::Enhanced,
            Self::Cyclone => ros2_client::ServiceMapping::Cyclone,
        }
    }
}

/// Where DDS discovery looks for peers (ROS 2's `ROS_AUTOMATIC_DISCOVERY_RANGE`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DiscoveryRange {
    /// This machine only: locators and multicast restricted to 127.0.0.1, discovery announced
    /// to the well-known unicast ports on localhost. The default.
    #[default]
    Localhost,
    /// Every network interface (ROS's default outside this project).
    Subnet,
}

impl DiscoveryRange {
    /// Parses `localhost` / `subnet` (case-insensitive, as ROS's environment variable);
    /// anything else is [`NodeError::Config`] naming `discovery_range`.
    pub fn parse(s: &str) -> Result<Self, NodeError> {
        match s.to_ascii_lowercase().as_str() {
            "localhost" => Ok(Self::Localhost),
            "subnet" => Ok(Self::Subnet),
            other => Err(NodeError::Config {
                field: "discovery_range",
                reason: format!("unknown discovery range `{other}`; expected localhost | subnet"),
            }),
        }
    }
}

impl DiscoveryRange {
    /// The range in force: `flag` (a command-line value) when given, else
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE` when set and not empty, else [`Localhost`](Self::Localhost).
    /// Refuses what [`parse`](Self::parse) refuses.
    pub fn resolve(flag: Option<&str>) -> Result<Self, NodeError> {
        match (flag, std::env::var("ROS_AUTOMATIC_DISCOVERY_RANGE")) {
            (Some(s), _) => Self::parse(s),
            (None, Ok(s)) if !s.is_empty() => Self::parse(&s),
            _ => Ok(Self::Localhost),
        }
    }
}

/// DDS participant settings, shared by the controller node and the hardware bridge.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct DdsConfig {
    /// DDS domain; `None` = `ROS_DOMAIN_ID` from the environment, else 0.
    pub domain_id: Option<u16>,
    /// Discovery range (default: this machine only).
    pub discovery: DiscoveryRange,
}

/// Highest domain id whose RTPS ports fit in 16 bits (port base 7400 + 250·domain).
pub const MAX_DOMAIN_ID: u16 = 232;

impl DdsConfig {
    /// The domain in force: [`domain_id`](Self::domain_id), else `ROS_DOMAIN_ID` when set and
    /// not blank, else 0. Refuses ([`NodeError::Config`] naming `ROS_DOMAIN_ID`) a variable
    /// that is not an integer and a domain above [`MAX_DOMAIN_ID`].
    pub fn resolve_domain(&self) -> Result<u16, NodeError> {
        let id = match self.domain_id {
            Some(d) => d,
            None => match std::env::var("ROS_DOMAIN_ID") {
                Ok(s) if !s.trim().is_empty() => parse_domain_id(&s)?,
                _ => 0,
            },
        };
        if id > MAX_DOMAIN_ID {
            return Err(NodeError::Config {
                field: "ROS_DOMAIN_ID",
                reason: format!("domain {id} is above {MAX_DOMAIN_ID} (RTPS ports would overflow)"),
            });
        }
        Ok(id)
    }
}

/// Parses a `ROS_DOMAIN_ID` value (surrounding whitespace allowed); refuses a value that is
/// not a `u16` ([`NodeError::Config`] naming `ROS_DOMAIN_ID`). The range is checked by
/// [`DdsConfig::resolve_domain`].
pub fn parse_domain_id(s: &str) -> Result<u16, NodeError> {
    s.trim().parse::<u16>().map_err(|_| NodeError::Config {
        field: "ROS_DOMAIN_ID",
        reason: format!("expected an integer 0..={MAX_DOMAIN_ID}, got `{s}`"),
    })
}

/// Settings of the controller node. Controller parameters (weights, bounds, …) are not here:
/// they come from the controller's parameter YAML.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeConfig {
    /// Node name (default `mpc_controller`).
    pub node_name: String,
    /// Namespace (default `/`).
    pub namespace: String,
    /// Control rate in Hz; `None` = `1/dt` of the controller configuration.
    pub rate_hz: Option<f64>,
    /// `SCHED_FIFO` priority (1..=99) of the real-time thread, as ros2_control's controller
    /// manager uses (50); `None` (default) keeps the normal policy. Refused by a system
    /// without the privileges: the node then logs a warning and runs anyway.
    pub rt_priority: Option<u8>,
    /// Joint states topic (default `/joint_states`).
    pub joint_states_topic: String,
    /// Effort command topic (default `/effort_controller/commands`, the `~/commands` input of
    /// a `JointGroupEffortController` named `effort_controller`).
    pub command_topic: String,
    /// A joint state older than this is stale (default 100 ms). Measured from when the message
    /// arrived (the steady clock of this process), so it works whatever clock stamped it.
    pub stale_timeout: Duration,
    /// What to do while joint states are stale.
    pub stale_policy: StalePolicy,
    /// Service layout of the parameter services.
    pub service_mapping: ServiceMapping,
    /// DDS participant.
    pub dds: DdsConfig,
}

impl Default for NodeConfig {
    fn default() -> Self {
        Self {
            node_name: "mpc_controller".into(),
            namespace: "/".into(),
            rate_hz: None,
            rt_priority: None,
            joint_states_topic: "/joint_states".into(),
            command_topic: "/effort_controller/commands".into(),
            stale_timeout: Duration::from_millis(100),
            stale_policy: StalePolicy::default(),
            service_mapping: ServiceMapping::default(),
            dds: DdsConfig::default(),
        }
    }
}

impl NodeConfig {
    /// The fully qualified node name, e.g. `/mpc_controller` or `/robot1/mpc_controller`.
    pub fn fully_qualified_name(&self) -> String {
        if self.namespace == "/" || self.namespace.is_empty() {
            format!("/{}", self.node_name)
        } else {
            format!(
                "{}/{}",
                self.namespace.trim_end_matches('/'),
                self.node_name
            )
        }
    }

    /// Checks what can be checked without the controller, refusing ([`NodeError::Config`]
    /// naming the field) a `rate_hz` outside (0, 10000], an `rt_priority` outside 1..=99, a
    /// zero `stale_timeout`, a topic that is not a valid ROS 2 name (`joint_states_topic`,
    /// `command_topic`), an invalid node name or namespace (`node_name`) and the domain
    /// [`DdsConfig::resolve_domain`] refuses. Reads `ROS_DOMAIN_ID`; allocates.
    pub fn validate(&self) -> Result<(), NodeError> {
        if let Some(r) = self.rate_hz {
            if !(r.is_finite() && r > 0.0 && r <= 10_000.0) {
                return Err(NodeError::Config {
                    field: "rate_hz",
                    reason: format!("must be a number in (0, 10000] Hz, got {r}"),
                });
            }
        }
        if let Some(p) = self.rt_priority {
            if !(1..=99).contains(&p) {
                return Err(NodeError::Config {
                    field: "rt_priority",
                    reason: format!("must be a SCHED_FIFO priority in 1..=99, got {p}"),
                });
            }
        }
        if self.stale_timeout.is_zero() {
            return Err(NodeError::Config {
                field: "stale_timeout",
                reason: "must be > 0".into(),
            });
        }
        for (field, topic) in [
            ("joint_states_topic", &self.joint_states_topic),
            ("command_topic", &self.command_topic),
        ] {
            crate::names::topic_name(topic, &self.fully_qualified_name())
                .map_err(|reason| NodeError::Config { field, reason })?;
        }
        crate::names::node_name(&self.namespace, &self.node_name)?;
        self.dds.resolve_domain()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_policies_parse() {
        let c = NodeConfig {
            namespace: "/robot1".into(),
            ..Default::default()
        };
        assert_eq!(c.fully_qualified_name(), "/robot1/mpc_controller");
        assert_eq!(
            NodeConfig::default().fully_qualified_name(),
            "/mpc_controller"
        );
        assert_eq!(
            StalePolicy::parse("zero").unwrap(),
            StalePolicy::PublishZero
        );
        assert!(StalePolicy::parse("hold").is_err());
        assert_eq!(
            ServiceMapping::parse("cyclone").unwrap(),
            ServiceMapping::Cyclone
        );
        assert_eq!(
            DiscoveryRange::parse("SUBNET").unwrap(),
            DiscoveryRange::Subnet
        );
        assert_eq!(parse_domain_id(" 42 ").unwrap(), 42);
        assert!(parse_domain_id("x").is_err());
        let too_big = DdsConfig {
            domain_id: Some(233),
            ..Default::default()
        };
        assert!(too_big.resolve_domain().is_err());
    }

    #[test]
    fn bad_settings_name_the_field() {
        let bad = |c: NodeConfig| match c.validate() {
            Err(NodeError::Config { field, .. }) => field,
            other => panic!("expected a config error, got {other:?}"),
        };
        assert_eq!(
            bad(NodeConfig {
                rate_hz: Some(0.0),
                ..Default::default()
            }),
            "rate_hz"
        );
        assert_eq!(
            bad(NodeConfig {
                command_topic: "no spaces".into(),
                ..Default::default()
            }),
            "command_topic"
        );
        assert_eq!(
            bad(NodeConfig {
                rt_priority: Some(0),
                ..Default::default()
            }),
            "rt_priority"
        );
        assert_eq!(
            bad(NodeConfig {
                stale_timeout: Duration::ZERO,
                ..Default::default()
            }),
            "stale_timeout"
        );
    }
}
