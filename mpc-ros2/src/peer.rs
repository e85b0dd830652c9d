//! The other side of the node's interface: publish references, read diagnostics, set and get
//! parameters over DDS — what `ros2 topic pub`, `ros2 topic echo` and `ros2 param set` do, for
//! tests, demos (a reference generator next to a simulation) and tools.
//!
//! Calls are synchronous with explicit timeouts; nothing here is meant for a real-time loop.

use crate::config::{DdsConfig, ServiceMapping};
use crate::dds;
use crate::error::NodeError;
use crate::msgs::{Float64MultiArray, JointTrajectory, Path, PoseStamped};
use crate::names::{node_name, topic_name};
use crate::parameters::{from_wire, to_wire};
use mpc_config::params::ParamValue;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    GetParametersRequest, GetParametersResponse, SetParametersRequest, SetParametersResponse,
};
use ros2_client::{Client, Name, Node, NodeOptions, Publisher, ServiceTypeName, Subscription};
use std::time::{Duration, Instant};

/// A ROS 2 node that talks to an [`MpcNode`](crate::MpcNode) (or any node with the same topic
/// and service names) by its fully qualified name.
pub struct Peer {
    node: Node,
    target: String,
    domain_id: u16,
}

impl std::fmt::Debug for Peer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Peer")
            .field("target", &self.target)
            .field("domain_id", &self.domain_id)
            .finish()
    }
}

/// Publishes `~/reference` of the target node.
pub struct ReferencePublisher {
    publisher: Publisher<Float64MultiArray>,
}

/// Publishes one of the target node's message topics (`~/joint_trajectory`,
/// `~/pose_reference`, `~/path`).
pub struct MessagePublisher<M: serde::Serialize + std::fmt::Debug> {
    publisher: Publisher<M>,
    what: &'static str,
}

impl<M: serde::Serialize + std::fmt::Debug> MessagePublisher<M> {
    /// Publishes a message; refuses (naming the topic) what the DDS writer refuses.
    pub fn publish(&self, message: M) -> Result<(), NodeError> {
        self.publisher
            .publish(message)
            .map_err(|e| NodeError::dds(self.what, format!("{e:?}")))
    }
}

/// Publishes `~/joint_trajectory` of the target node.
pub type TrajectoryPublisher = MessagePublisher<JointTrajectory>;

/// Reads `~/diagnostics` of the target node.
pub struct DiagnosticsSubscription {
    subscription: Subscription<Float64MultiArray>,
}

/// Calls the target node's `get_parameters` / `set_parameters` services.
pub struct ParameterClient {
    set: Client<SetParametersRequest, SetParametersResponse>,
    get: Client<GetParametersRequest, GetParametersResponse>,
}

/// Why a service call did not produce an answer.
#[derive(Debug, thiserror::Error)]
pub enum CallError {
    /// No reply within the timeout (no such node, not discovered yet, or a middleware whose
    /// service mapping differs).
    #[error("no reply from {service} within {timeout:?}")]
    Timeout {
        /// The service.
        service: String,
        /// The timeout.
        timeout: Duration,
    },
    /// The request could not be sent or the reply not read.
    #[error("{0}")]
    Dds(String),
    /// The reply has a value of a type no controller parameter has.
    #[error("{0}")]
    Value(String),
}

impl Peer {
    /// Creates a node `name` (in `/`) that talks to the node `target` (fully qualified, e.g.
    /// `/mpc_controller`). Refuses ([`NodeError::Config`]) an invalid `name` (field
    /// `node_name`) or domain (`ROS_DOMAIN_ID`), and ([`NodeError::Dds`]) a participant or node
    /// DDS cannot create; `target` is checked when an endpoint is made (field `target`).
    /// Allocates, builds a DDS participant.
    pub fn start(name: &str, target: &str, dds_config: &DdsConfig) -> Result<Self, NodeError> {
        let (ctx, domain_id) = dds::context(dds_config)?;
        let node = ctx
            .new_node(
                node_name("/", name)?,
                NodeOptions::new()
                    .enable_rosout(false)
                    .start_parameter_services(false),
            )
            .map_err(|e| NodeError::dds(format!("node /{name}"), e))?;
        Ok(Self {
            node,
            target: target.to_string(),
            domain_id,
        })
    }

    /// The DDS domain in use.
    pub fn domain_id(&self) -> u16 {
        self.domain_id
    }

    fn topic(
        &mut self,
        private: &str,
        qos: &ros2_client::QosProfile,
    ) -> Result<rustdds::Topic, NodeError> {
        self.typed_topic(private, Float64MultiArray::type_name(), qos)
    }

    fn typed_topic(
        &mut self,
        private: &str,
        ty: ros2_client::MessageTypeName,
        qos: &ros2_client::QosProfile,
    ) -> Result<rustdds::Topic, NodeError> {
        let n = topic_name(private, &self.target).map_err(|reason| NodeError::Config {
            field: "target",
            reason,
        })?;
        self.node
            .create_topic(&n, ty, qos)
            .map_err(|e| NodeError::dds(format!("topic {n}"), e))
    }

    fn message_publisher<M: serde::Serialize + std::fmt::Debug>(
        &mut self,
        private: &'static str,
        ty: ros2_client::MessageTypeName,
    ) -> Result<MessagePublisher<M>, NodeError> {
        let t = self.typed_topic(private, ty, &dds::reliable_reader())?;
        let publisher = self
            .node
            .create_publisher(&t, None)
            .map_err(|e| NodeError::dds(format!("the {private} publisher"), e))?;
        Ok(MessagePublisher {
            publisher,
            what: private,
        })
    }

    /// A publisher of the target's `~/joint_trajectory` (reliable, keep-last 10). Refuses an
    /// invalid target name (field `target`) and what DDS refuses; the other endpoint makers
    /// refuse alike.
    pub fn trajectory_publisher(&mut self) -> Result<TrajectoryPublisher, NodeError> {
        self.message_publisher("~/joint_trajectory", JointTrajectory::type_name())
    }

    /// A publisher of the target's `~/pose_reference` (a node started with a pose task).
    pub fn pose_publisher(&mut self) -> Result<MessagePublisher<PoseStamped>, NodeError> {
        self.message_publisher("~/pose_reference", PoseStamped::type_name())
    }

    /// A publisher of the target's `~/path` (a node started with a pose task).
    pub fn path_publisher(&mut self) -> Result<MessagePublisher<Path>, NodeError> {
        self.message_publisher("~/path", Path::type_name())
    }

    /// A publisher of the target's `~/reference` (reliable, keep-last 10).
    pub fn reference_publisher(&mut self) -> Result<ReferencePublisher, NodeError> {
        let t = self.topic("~/reference", &dds::diagnostics_writer())?;
        let publisher = self
            .node
            .create_publisher(&t, None)
            .map_err(|e| NodeError::dds("the reference publisher", e))?;
        Ok(ReferencePublisher { publisher })
    }

    /// A subscription to the target's `~/diagnostics` (reliable, keep-last 10).
    pub fn diagnostics_subscription(&mut self) -> Result<DiagnosticsSubscription, NodeError> {
        let t = self.topic("~/diagnostics", &dds::reliable_reader())?;
        let subscription = self
            .node
            .create_subscription(&t, None)
            .map_err(|e| NodeError::dds("the diagnostics subscription", e))?;
        Ok(DiagnosticsSubscription { subscription })
    }

    /// A client of the target's parameter services, with the given service mapping.
    pub fn parameter_client(
        &mut self,
        mapping: ServiceMapping,
    ) -> Result<ParameterClient, NodeError> {
        let m = mapping.to_ros2_client();
        let name = |s: &str| {
            Name::new(&self.target, s)
                .map_err(|e| NodeError::dds(format!("service {}/{s}", self.target), e))
        };
        let (set_name, get_name) = (name("set_parameters")?, name("get_parameters")?);
        let set = self
            .node
            .create_client(
                m,
                &set_name,
                &ServiceTypeName::new("rcl_interfaces", "SetParameters"),
                dds::service(),
                dds::service(),
            )
            .map_err(|e| NodeError::dds("the set_parameters client", e))?;
        let get = self
            .node
            .create_client(
                m,
                &get_name,
                &ServiceTypeName::new("rcl_interfaces", "GetParameters"),
                dds::service(),
                dds::service(),
            )
            .map_err(|e| NodeError::dds("the get_parameters client", e))?;
        Ok(ParameterClient { set, get })
    }
}

impl ReferencePublisher {
    /// Publishes a reference (nx values, or N·nx for a trajectory).
    pub fn publish(&self, values: &[f64]) -> Result<(), NodeError> {
        self.publisher
            .publish(Float64MultiArray::from_slice(values))
            .map_err(|e| NodeError::dds("a reference sample", format!("{e:?}")))
    }
}

impl DiagnosticsSubscription {
    /// The newest diagnostics array received since the last call, if any (older ones are
    /// skipped).
    pub fn latest(&self) -> Option<Vec<f64>> {
        let mut last = None;
        while let Ok(Some((m, _))) = self.subscription.take() {
            last = Some(m.data);
        }
        last
    }

    /// The oldest diagnostics array not yet read, if any: one call per controller cycle
    /// received, for a recorder that must not skip cycles (the subscription is reliable and
    /// keeps the last 10 samples, so read at least every 10 cycles).
    pub fn next(&self) -> Option<Vec<f64>> {
        match self.subscription.take() {
            Ok(Some((m, _))) => Some(m.data),
            _ => None,
        }
    }

    /// Waits up to `timeout` for a diagnostics array (polling every 5 ms), the newest one as
    /// [`latest`](Self::latest); `None` when none came. Blocks the caller.
    pub fn wait(&self, timeout: Duration) -> Option<Vec<f64>> {
        let end = Instant::now() + timeout;
        loop {
            if let Some(d) = self.latest() {
                return Some(d);
            }
            if Instant::now() >= end {
                return None;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

/// Sends a request and polls for its reply; resends every 500 ms (a request published before
/// discovery matched the server is lost, as with any volatile DDS writer).
fn call<Req: ros2_client::Message + Clone + 'static, Resp: ros2_client::Message + 'static>(
    client: &Client<Req, Resp>,
    service: &str,
    request: Req,
    timeout: Duration,
) -> Result<Resp, CallError> {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        let id = client
            .send_request(request.clone())
            .map_err(|e| CallError::Dds(format!("{service}: send failed: {e:?}")))?;
        let resend = Instant::now() + Duration::from_millis(500);
        while Instant::now() < resend.min(end) {
            match client.receive_response() {
                Ok(Some((rid, resp))) if rid == id => return Ok(resp),
                Ok(Some(_)) => continue, // a reply to an earlier (resent) request
                Ok(None) => std::thread::sleep(Duration::from_millis(5)),
                Err(e) => return Err(CallError::Dds(format!("{service}: {e:?}"))),
            }
        }
    }
    Err(CallError::Timeout {
        service: service.to_string(),
        timeout,
    })
}

impl ParameterClient {
    /// `set_parameters` with one parameter: `Ok(Ok(()))` accepted, `Ok(Err(reason))` refused.
    /// Blocks up to `timeout`, resending the request every 500 ms until a reply comes (a
    /// request sent before discovery matched is lost); `Err`: [`CallError::Timeout`],
    /// [`CallError::Dds`], or [`CallError::Value`] for an empty reply.
    pub fn set(
        &self,
        name: &str,
        value: &ParamValue,
        timeout: Duration,
    ) -> Result<Result<(), String>, CallError> {
        let req = SetParametersRequest {
            parameter: vec![raw::Parameter {
                name: name.to_string(),
                value: to_wire(value),
            }],
        };
        let resp = call(&self.set, "set_parameters", req, timeout)?;
        let r = resp
            .results
            .first()
            .ok_or_else(|| CallError::Value("set_parameters: empty reply".into()))?;
        Ok(if r.successful {
            Ok(())
        } else {
            Err(r.reason.clone())
        })
    }

    /// `get_parameters`: the values, in the order of `names` (`None` for an unknown name or a
    /// parameter without a value). Blocks and resends as [`set`](Self::set); `Err` as `set`,
    /// [`CallError::Value`] for a value of a type no controller parameter has.
    pub fn get(
        &self,
        names: &[&str],
        timeout: Duration,
    ) -> Result<Vec<Option<ParamValue>>, CallError> {
        let req = GetParametersRequest {
            names: names.iter().map(|n| n.to_string()).collect(),
        };
        let resp = call(&self.get, "get_parameters", req, timeout)?;
        resp.values
            .iter()
            .zip(names)
            .map(|(v, n)| {
                if v.ptype == raw::ParameterType::NOT_SET {
                    Ok(None)
                } else {
                    from_wire(n, v).map(Some).map_err(CallError::Value)
                }
            })
            .collect()
    }
}
