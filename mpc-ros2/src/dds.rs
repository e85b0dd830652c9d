//! The DDS participant (domain, discovery range) and the QoS profiles of each endpoint.

use crate::config::{DdsConfig, DiscoveryRange};
use crate::error::NodeError;
use ros2_client::qos::{Durability, History, QosProfile, WhenFull};
use ros2_client::Context;
use std::net::Ipv4Addr;
use std::time::{Duration, Instant};

/// Creates the ROS 2 context: a RustDDS participant on the configured domain; with
/// [`DiscoveryRange::Localhost`] it advertises and multicasts on 127.0.0.1 only (its unicast
/// sockets still bind to all addresses, as RustDDS does, but no locator outside loopback is
/// announced, so no remote peer is told where to send).
pub(crate) fn context(cfg: &DdsConfig) -> Result<(Context, u16), NodeError> {
    let domain = cfg.resolve_domain()?;
    let mut builder = rustdds::DomainParticipantBuilder::new(domain);
    if cfg.discovery == DiscoveryRange::Localhost {
        builder = builder.with_only_networks([Ipv4Addr::LOCALHOST]);
    }
    let participant = builder
        .build()
        .map_err(|e| NodeError::dds(format!("the DDS participant on domain {domain}"), e))?;
    let ctx = Context::from_domain_participant(participant)
        .map_err(|e| NodeError::dds("the ROS 2 context", e))?;
    Ok((ctx, domain))
}

/// Streams whose newest sample is all that matters (joint states, commands): reliable when
/// the peer is, keep-last 1, and a publish never waits for a slow reader.
pub(crate) fn latest_value_writer() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .history(History::KeepLast { depth: 1 })
}

/// `/joint_states` reader: best-effort matches both reliable (`joint_state_broadcaster`) and
/// best-effort (sensor-data) publishers; keep-last 1 (only the newest state is used).
pub(crate) fn joint_state_reader() -> QosProfile {
    QosProfile::subscription_default()
}

/// `~/reference` reader and command reader: reliable, keep-last 10 (ROS's default profile,
/// which `ros2 topic pub` matches), so a trajectory is not lost to a dropped packet.
pub(crate) fn reliable_reader() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_reliable(WhenFull::Fail)
        .history(History::KeepLast { depth: 10 })
}

/// `~/diagnostics` writer: reliable, keep-last 10 (ROS's default profile, what `ros2 topic
/// echo` and `ros2 bag record` expect), never waiting for a slow reader.
pub(crate) fn diagnostics_writer() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .history(History::KeepLast { depth: 10 })
}

/// Services: ROS's default service profile (reliable, volatile, keep-last 10).
pub(crate) fn service() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Wait(Duration::from_millis(100)))
        .history(History::KeepLast { depth: 10 })
}

/// An action's status topic: rcl_action's status profile (reliable, transient-local,
/// keep-last 1), so a client that joins late sees the goals' statuses.
pub(crate) fn action_status() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// `/rosout` writer: rcl's rosout profile (reliable, transient-local, keep-last 1000), so a
/// console that subscribes late still gets the recent lines.
pub(crate) fn rosout() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1000 })
}

/// `/parameter_events` writer: rcl's parameter-events profile (reliable, volatile, keep-last
/// 1000), so a burst of changes reaches a slow reader whole.
pub(crate) fn parameter_events() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 1000 })
}

/// `~/transition_event` writer: ROS's default profile (reliable, volatile, keep-last 10), as
/// rcl_lifecycle publishes it.
pub(crate) fn events() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .history(History::KeepLast { depth: 10 })
}

/// Logs a repeated warning at most once per second, with how many were suppressed (a bad
/// publisher at 1 kHz must not flood the log).
#[derive(Debug, Default)]
pub(crate) struct Throttle {
    last: Option<Instant>,
    suppressed: u64,
    in_window: u32,
}

impl Throttle {
    /// `Some(n)` when this occurrence should be logged (`n` = occurrences suppressed since).
    pub(crate) fn check(&mut self, now: Instant) -> Option<u64> {
        match self.last {
            Some(t) if now.saturating_duration_since(t) < Duration::from_secs(1) => {
                self.suppressed += 1;
                None
            }
            _ => {
                self.last = Some(now);
                self.in_window = 1;
                Some(std::mem::take(&mut self.suppressed))
            }
        }
    }

    /// Like [`check`](Self::check), but lets up to `burst` occurrences through per second
    /// (each one logged; the rest counted and reported with the next one logged).
    pub(crate) fn check_burst(&mut self, now: Instant, burst: u32) -> Option<u64> {
        match self.last {
            Some(t) if now.saturating_duration_since(t) < Duration::from_secs(1) => {
                if self.in_window < burst {
                    self.in_window += 1;
                    Some(0)
                } else {
                    self.suppressed += 1;
                    None
                }
            }
            _ => self.check(now),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn throttle_logs_once_per_second() {
        let mut t = Throttle::default();
        let t0 = Instant::now();
        assert_eq!(t.check(t0), Some(0));
        assert_eq!(t.check(t0 + Duration::from_millis(10)), None);
        assert_eq!(t.check(t0 + Duration::from_millis(20)), None);
        assert_eq!(t.check(t0 + Duration::from_millis(1100)), Some(2));
        let mut b = Throttle::default();
        let ms = |n| t0 + Duration::from_millis(n);
        assert_eq!(b.check_burst(ms(0), 2), Some(0));
        assert_eq!(b.check_burst(ms(1), 2), Some(0));
        assert_eq!(b.check_burst(ms(2), 2), None);
        assert_eq!(b.check_burst(ms(1001), 2), Some(1));
    }
}
