//! [`MpcNode`]: the controller as a running ROS 2 node.

use crate::config::NodeConfig;
use crate::dds::{self, Throttle};
use crate::error::NodeError;
use crate::joint_state::JointStateMap;
use crate::msgs::{Float64MultiArray, JointState};
use crate::names::{node_name, topic_name};
use crate::parameters;
use crate::rt::{
    CommandReader, ControlLoop, DiagnosticsStream, LoopMonitor, LoopSettings, NodeStatus, Shared,
    StateWriter,
};
use futures::future::FusedFuture;
use futures::{FutureExt, StreamExt};
use log::{debug, info, warn};
use mpc_config::config::MpcConfig;
use mpc_controller::realtime::set_current_thread_fifo;
use mpc_controller::{
    ControllerStats, LifecycleState, MpcController, ParameterHandle, ReferenceWriter,
};
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParameterTypesRequest,
    GetParameterTypesResponse, GetParametersRequest, GetParametersResponse, ListParametersRequest,
    ListParametersResponse, SetParametersAtomicallyResponse, SetParametersRequest,
    SetParametersResponse,
};
use ros2_client::{Name, Node, NodeOptions, Publisher, Server, ServiceTypeName};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

const LOG: &str = "mpc_ros2";

/// Counters of a running node (since start).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeStats {
    /// What the node is doing now.
    pub status: NodeStatus,
    /// Ticks of the real-time loop.
    pub ticks: u64,
    /// Times the controller was activated (first joint state, recovery under `PublishZero`).
    pub activations: u64,
    /// Times joint states went stale while active.
    pub stale_events: u64,
    /// Ticks that started more than a period late.
    pub overruns: u64,
    /// `update()` calls that returned an error (a hold command was still written).
    pub update_errors: u64,
    /// Joint state messages used / dropped (missing joint, bad lengths, NaN).
    pub joint_states_received: u64,
    /// Joint state messages dropped.
    pub joint_states_rejected: u64,
    /// Reference messages accepted by the controller's reference buffer.
    pub references_accepted: u64,
    /// Reference messages rejected (logged with the reason).
    pub references_rejected: u64,
    /// Parameter sets accepted through the parameter services.
    pub parameter_sets_accepted: u64,
    /// Parameter sets refused (the caller got `successful: false` and the reason).
    pub parameter_sets_refused: u64,
    /// Effort commands published.
    pub commands_published: u64,
    /// Diagnostics messages published (one per control cycle).
    pub diagnostics_published: u64,
    /// Cycles whose diagnostics were dropped because the publisher fell more than a second
    /// behind (the ring between the threads was full).
    pub diagnostics_dropped: u64,
    /// Publishes that failed (e.g. a reliable reader's window full).
    pub publish_errors: u64,
    /// The controller's own counters (cycles, optimal, fallbacks, retunes applied, …).
    pub controller: ControllerStats,
}

/// A running controller node. Dropping it shuts it down (use [`shutdown`](Self::shutdown) to
/// get the controller back).
///
/// Threads: `mpc-rt` (the control loop, see [`crate::rt`]), `mpc-dds-in` (joint states,
/// references, parameter services, the ROS 2 spinner) and `mpc-dds-out` (commands,
/// diagnostics, status log lines).
pub struct MpcNode {
    shared: Arc<Shared>,
    monitor: LoopMonitor,
    stop_in: Option<futures::channel::oneshot::Sender<()>>,
    rt: Option<JoinHandle<MpcController>>,
    threads: Vec<JoinHandle<()>>,
    params: ParameterHandle,
    references: ReferenceWriter,
    domain_id: u16,
    fqn: String,
    period: Duration,
    realtime_priority: Option<u8>,
}

impl std::fmt::Debug for MpcNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MpcNode")
            .field("name", &self.fqn)
            .field("domain_id", &self.domain_id)
            .field("status", &self.status())
            .finish()
    }
}

/// Everything the DDS-in thread owns: the endpoints (borrowed by the streams) and the
/// handlers' state (mutated by them), kept apart so both borrows can coexist.
struct Inputs {
    node: Node,
    endpoints: Endpoints,
    handlers: Handlers,
    stop: futures::channel::oneshot::Receiver<()>,
}

struct Endpoints {
    joint_states: ros2_client::Subscription<JointState>,
    reference: ros2_client::Subscription<Float64MultiArray>,
    services: Services,
}

struct Handlers {
    map: JointStateMap,
    state_tx: StateWriter,
    writer: ReferenceWriter,
    params: ParameterHandle,
    shared: Arc<Shared>,
    joint_state_throttle: Throttle,
}

struct Services {
    get: Server<GetParametersRequest, GetParametersResponse>,
    get_types: Server<GetParameterTypesRequest, GetParameterTypesResponse>,
    set: Server<SetParametersRequest, SetParametersResponse>,
    set_atomically: Server<SetParametersRequest, SetParametersAtomicallyResponse>,
    list: Server<ListParametersRequest, ListParametersResponse>,
    describe: Server<DescribeParametersRequest, DescribeParametersResponse>,
}

/// Everything the DDS-out thread owns.
struct Outputs {
    commands: Publisher<Float64MultiArray>,
    diagnostics: Publisher<Float64MultiArray>,
    command_rx: CommandReader,
    stream: DiagnosticsStream,
    shared: Arc<Shared>,
    idle: Duration,
    command_topic: String,
    stale_timeout: Duration,
}

fn spawn<T: Send + 'static>(
    name: &'static str,
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<JoinHandle<T>, NodeError> {
    std::thread::Builder::new()
        .name(name.into())
        .spawn(f)
        .map_err(|source| NodeError::Thread { name, source })
}

/// Configures the controller if it is not yet and sets the loop period it will be called at;
/// returns its configuration and that period. The node needs joint names to pick joints out
/// of `/joint_states`.
fn prepare_controller(
    controller: &mut MpcController,
    config: &NodeConfig,
) -> Result<(MpcConfig, Duration), NodeError> {
    match controller.state() {
        LifecycleState::Unconfigured => controller.on_configure()?,
        LifecycleState::Inactive => {}
        other => {
            return Err(NodeError::Config {
                field: "controller",
                reason: format!(
                    "the controller must be unconfigured or inactive (initialised with on_init, parameters loaded), it is {other}"
                ),
            })
        }
    }
    let cfg = controller.config().expect("configured above").clone();
    let period = match config.rate_hz {
        Some(hz) => Duration::from_secs_f64(1.0 / hz),
        None => Duration::from_secs_f64(cfg.dt),
    };
    controller.set_expected_period(period)?;
    if cfg.joints.is_empty() {
        return Err(NodeError::Config {
            field: "joints",
            reason: "the node picks joints out of /joint_states by name: set the controller parameter `joints` (e.g. [joint1, joint2])".into(),
        });
    }
    Ok((cfg, period))
}

/// The node's topics, subscriptions, publishers and parameter services: what the DDS-in
/// thread reads, and the command and diagnostics publishers of the DDS-out thread.
fn create_endpoints(
    node: &mut Node,
    fqn: &str,
    config: &NodeConfig,
) -> Result<
    (
        Endpoints,
        Publisher<Float64MultiArray>,
        Publisher<Float64MultiArray>,
    ),
    NodeError,
> {
    let resolve = |field: &'static str, topic: &str| -> Result<Name, NodeError> {
        topic_name(topic, fqn).map_err(|reason| NodeError::Config { field, reason })
    };
    let f64_array = Float64MultiArray::type_name;
    let topic = |node: &mut Node, n: &Name, ty, qos: &ros2_client::QosProfile| {
        node.create_topic(n, ty, qos)
            .map_err(|e| NodeError::dds(format!("topic {n}"), e))
    };
    let reference_t = topic(
        node,
        &resolve("reference", "~/reference")?,
        f64_array(),
        &dds::reliable_reader(),
    )?;
    let diagnostics_t = topic(
        node,
        &resolve("diagnostics", "~/diagnostics")?,
        f64_array(),
        &dds::diagnostics_writer(),
    )?;
    let commands_t = topic(
        node,
        &resolve("command_topic", &config.command_topic)?,
        f64_array(),
        &dds::latest_value_writer(),
    )?;
    let joint_states_t = topic(
        node,
        &resolve("joint_states_topic", &config.joint_states_topic)?,
        JointState::type_name(),
        &dds::joint_state_reader(),
    )?;
    let reference = node
        .create_subscription(&reference_t, None)
        .map_err(|e| NodeError::dds("the ~/reference subscription", e))?;
    let joint_states = node
        .create_subscription(&joint_states_t, None)
        .map_err(|e| NodeError::dds("the joint states subscription", e))?;
    let diagnostics = node
        .create_publisher(&diagnostics_t, None)
        .map_err(|e| NodeError::dds("the ~/diagnostics publisher", e))?;
    let commands = node
        .create_publisher(&commands_t, None)
        .map_err(|e| NodeError::dds("the command publisher", e))?;
    let services = Services::create(node, fqn, config.service_mapping)?;
    let endpoints = Endpoints {
        joint_states,
        reference,
        services,
    };
    Ok((endpoints, commands, diagnostics))
}

/// Starts the `mpc-rt` thread. `SCHED_FIFO` is set from inside the thread, before its first
/// tick; the result comes back here to be logged (the RT thread does not log). Returns the
/// priority in effect (`None` when none was asked for or the system refused it).
fn spawn_realtime(
    control: ControlLoop,
    priority: Option<u8>,
) -> Result<(JoinHandle<MpcController>, Option<u8>), NodeError> {
    let (fifo_tx, fifo_rx) = std::sync::mpsc::sync_channel(1);
    let rt = spawn("mpc-rt", move || {
        let _ = fifo_tx.send(priority.map(set_current_thread_fifo));
        control.run()
    })?;
    let realtime_priority = match fifo_rx.recv() {
        Ok(Some(Ok(()))) => {
            info!(target: LOG, "mpc-rt runs under SCHED_FIFO priority {}", priority.unwrap_or(0));
            priority
        }
        Ok(Some(Err(e))) => {
            warn!(target: LOG, "{e}");
            None
        }
        _ => None,
    };
    Ok((rt, realtime_priority))
}

/// One line at start-up saying where the node runs and what it reads and writes.
fn log_started(
    fqn: &str,
    domain_id: u16,
    config: &NodeConfig,
    period: Duration,
    joints: &[String],
) {
    info!(
        target: LOG,
        "{fqn} on ROS_DOMAIN_ID {domain_id} ({:?} discovery): {:.1} Hz, joints {:?}, \
         ~/reference + {} in, {} + ~/diagnostics out, parameter services ({:?} mapping)",
        config.dds.discovery,
        1.0 / period.as_secs_f64(),
        joints,
        config.joint_states_topic,
        config.command_topic,
        config.service_mapping,
    );
}

impl MpcNode {
    /// Configures the controller if it is not yet (it must be initialised, with its parameters
    /// loaded and a model given in code or in `A_data`/`B_data`), creates the ROS 2 node and
    /// starts the three threads. The controller activates when the first complete joint state
    /// arrives (that state becomes the initial reference, u₋₁ = 0).
    pub fn start(mut controller: MpcController, config: NodeConfig) -> Result<Self, NodeError> {
        config.validate()?;
        let (cfg, period) = prepare_controller(&mut controller, &config)?;

        let fqn = config.fully_qualified_name();
        let name = node_name(&config.namespace, &config.node_name)?;
        let (ctx, domain_id) = dds::context(&config.dds)?;
        let options = NodeOptions::new()
            .enable_rosout(false)
            .start_parameter_services(false);
        let mut node = ctx
            .new_node(name, options)
            .map_err(|e| NodeError::dds(format!("node {fqn}"), e))?;
        let (endpoints, commands, diagnostics) = create_endpoints(&mut node, &fqn, &config)?;

        let shared = Arc::new(Shared::new());
        let (stop_in, stop_rx) = futures::channel::oneshot::channel();
        let params = controller.parameter_handle();
        let references = controller.reference_writer();
        let settings = LoopSettings {
            period,
            stale_timeout: config.stale_timeout,
            policy: config.stale_policy,
        };
        let (mut control, state_tx, command_rx, monitor) =
            ControlLoop::with_shared(controller, settings, shared.clone())?;
        // Room for a second of cycles (at least 64): a publisher that stalls that long drops.
        let ring_cycles = ((1.0 / period.as_secs_f64()).ceil() as usize).clamp(64, 10_000);
        let stream = control.diagnostics_stream(ring_cycles);

        let outputs = Outputs {
            commands,
            diagnostics,
            command_rx,
            stream,
            shared: shared.clone(),
            idle: (4 * period).max(Duration::from_millis(20)),
            command_topic: config.command_topic.clone(),
            stale_timeout: config.stale_timeout,
        };
        let out = spawn("mpc-dds-out", move || outputs.run())?;
        let inputs = Inputs {
            node,
            endpoints,
            handlers: Handlers {
                map: JointStateMap::new(&cfg.joints),
                state_tx,
                writer: references.clone(),
                params: params.clone(),
                shared: shared.clone(),
                joint_state_throttle: Throttle::default(),
            },
            stop: stop_rx,
        };
        let input = spawn("mpc-dds-in", move || inputs.run())?;
        control.notify(out.thread().clone());
        let (rt, realtime_priority) = spawn_realtime(control, config.rt_priority)?;
        log_started(&fqn, domain_id, &config, period, &cfg.joints);
        Ok(Self {
            shared,
            monitor,
            stop_in: Some(stop_in),
            rt: Some(rt),
            threads: vec![input, out],
            params,
            references,
            domain_id,
            fqn,
            period,
            realtime_priority,
        })
    }

    /// The `SCHED_FIFO` priority the real-time thread runs at: `None` when none was asked for
    /// ([`NodeConfig::rt_priority`](crate::NodeConfig::rt_priority)) or the system refused it
    /// (logged as a warning).
    pub fn realtime_priority(&self) -> Option<u8> {
        self.realtime_priority
    }

    /// What the node is doing now.
    pub fn status(&self) -> NodeStatus {
        self.shared.status()
    }

    /// Counters since start.
    pub fn stats(&self) -> NodeStats {
        let s = &self.shared;
        let load = |c: &std::sync::atomic::AtomicU64| c.load(Ordering::Relaxed);
        let controller = self.monitor.controller_stats();
        NodeStats {
            status: s.status(),
            ticks: load(&s.ticks),
            activations: load(&s.activations),
            stale_events: load(&s.stale_events),
            overruns: load(&s.overruns),
            update_errors: load(&s.update_errors),
            joint_states_received: load(&s.joint_states_received),
            joint_states_rejected: load(&s.joint_states_rejected),
            references_accepted: load(&s.references_accepted),
            references_rejected: load(&s.references_rejected),
            parameter_sets_accepted: load(&s.parameter_sets_accepted),
            parameter_sets_refused: load(&s.parameter_sets_refused),
            commands_published: load(&s.commands_published),
            diagnostics_published: load(&s.diagnostics_published),
            diagnostics_dropped: load(&s.diagnostics_dropped),
            publish_errors: load(&s.publish_errors),
            controller,
        }
    }

    /// Waits (polling every 5 ms) until `pred(stats)` holds or `timeout` passes; returns the
    /// last stats and whether it held. For tests and supervisors.
    pub fn wait_until(
        &self,
        timeout: Duration,
        mut pred: impl FnMut(&NodeStats) -> bool,
    ) -> (NodeStats, bool) {
        let end = Instant::now() + timeout;
        loop {
            let s = self.stats();
            if pred(&s) {
                return (s, true);
            }
            if Instant::now() >= end {
                return (s, false);
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// The controller's parameter handle (the same the parameter services use).
    pub fn parameter_handle(&self) -> &ParameterHandle {
        &self.params
    }

    /// The controller's reference writer (the same `~/reference` feeds).
    pub fn reference_writer(&self) -> &ReferenceWriter {
        &self.references
    }

    /// The DDS domain in use.
    pub fn domain_id(&self) -> u16 {
        self.domain_id
    }

    /// The node's fully qualified name, e.g. `/mpc_controller`.
    pub fn fully_qualified_name(&self) -> &str {
        &self.fqn
    }

    /// The control period.
    pub fn period(&self) -> Duration {
        self.period
    }

    fn stop(&mut self) -> Option<MpcController> {
        self.shared.stop.store(true, Ordering::Release);
        if let Some(tx) = self.stop_in.take() {
            let _ = tx.send(());
        }
        let controller = self.rt.take().and_then(|h| h.join().ok());
        for h in self.threads.drain(..) {
            h.thread().unpark();
            let _ = h.join();
        }
        controller
    }

    /// Stops the threads (the controller is deactivated: nothing more is published, and the
    /// effort controller keeps the last command, as in ros2_control) and returns the
    /// controller.
    pub fn shutdown(mut self) -> Option<MpcController> {
        let c = self.stop();
        info!(target: LOG, "{} stopped", self.fqn);
        c
    }
}

impl Drop for MpcNode {
    fn drop(&mut self) {
        if self.rt.is_some() {
            self.stop();
        }
    }
}

impl Services {
    fn create(
        node: &mut Node,
        fqn: &str,
        mapping: crate::config::ServiceMapping,
    ) -> Result<Self, NodeError> {
        let m = mapping.to_ros2_client();
        fn server<Req, Resp>(
            node: &mut Node,
            fqn: &str,
            m: ros2_client::ServiceMapping,
            service: &str,
            ty: &str,
        ) -> Result<Server<Req, Resp>, NodeError>
        where
            Req: ros2_client::Message + Clone + 'static,
            Resp: ros2_client::Message + 'static,
        {
            let name = Name::new(fqn, service)
                .map_err(|e| NodeError::dds(format!("service name {fqn}/{service}"), e))?;
            node.create_server(
                m,
                &name,
                &ServiceTypeName::new("rcl_interfaces", ty),
                dds::service(),
                dds::service(),
            )
            .map_err(|e| NodeError::dds(format!("the {fqn}/{service} service"), e))
        }
        Ok(Self {
            get: server(node, fqn, m, "get_parameters", "GetParameters")?,
            get_types: server(node, fqn, m, "get_parameter_types", "GetParameterTypes")?,
            set: server(node, fqn, m, "set_parameters", "SetParameters")?,
            set_atomically: server(
                node,
                fqn,
                m,
                "set_parameters_atomically",
                "SetParametersAtomically",
            )?,
            list: server(node, fqn, m, "list_parameters", "ListParameters")?,
            describe: server(node, fqn, m, "describe_parameters", "DescribeParameters")?,
        })
    }
}

fn suppressed(n: u64) -> String {
    if n == 0 {
        String::new()
    } else {
        format!(" ({n} similar messages suppressed)")
    }
}

impl Handlers {
    fn on_joint_state(&mut self, m: &JointState) {
        let received = Instant::now();
        match self
            .map
            .extract(&m.name, &m.position, &m.velocity, self.state_tx.state_mut())
        {
            Ok(()) => {
                Shared::bump(&self.shared.joint_states_received);
                self.state_tx.publish(received);
            }
            Err(e) => {
                Shared::bump(&self.shared.joint_states_rejected);
                if let Some(n) = self.joint_state_throttle.check(Instant::now()) {
                    warn!(target: LOG, "{e}{}", suppressed(n));
                }
            }
        }
    }

    fn on_reference(&self, m: &Float64MultiArray) {
        let offset = m.layout.data_offset as usize;
        let result = match m.data.get(offset..) {
            Some(values) => self.writer.write(values).map_err(|e| e.to_string()),
            None => Err(format!(
                "reference rejected: layout.data_offset = {offset} is past the {} values",
                m.data.len()
            )),
        };
        match result {
            Ok(()) => {
                Shared::bump(&self.shared.references_accepted);
                debug!(target: LOG, "reference accepted ({} values)", m.data.len() - offset);
            }
            Err(e) => {
                Shared::bump(&self.shared.references_rejected);
                warn!(target: LOG, "~/reference: {e}");
            }
        }
    }

    fn count_sets(&self, oks: impl IntoIterator<Item = bool>) {
        for ok in oks {
            Shared::bump(if ok {
                &self.shared.parameter_sets_accepted
            } else {
                &self.shared.parameter_sets_refused
            });
        }
    }

    fn log_refusals<'a>(
        &self,
        results: impl IntoIterator<
            Item = (
                &'a str,
                &'a ros2_client::parameters::raw::SetParametersResult,
            ),
        >,
    ) {
        for (name, r) in results {
            if r.successful {
                info!(target: LOG, "parameter `{name}` set");
            } else {
                warn!(target: LOG, "parameter `{name}` refused: {}", r.reason);
            }
        }
    }
}

fn service_error<E: std::fmt::Debug>(service: &str, e: E) {
    warn!(target: LOG, "{service}: {e:?}");
}

impl Inputs {
    fn run(mut self) {
        let spinner = match self.node.spinner() {
            Ok(s) => Some(s),
            Err(e) => {
                warn!(target: LOG, "ROS 2 spinner not started ({e}); discovery info still flows");
                None
            }
        };
        let Inputs {
            node,
            endpoints,
            mut handlers,
            stop,
        } = self;
        futures::executor::block_on(serve(&node, &endpoints, &mut handlers, spinner, stop));
        drop(endpoints);
        drop(node);
    }
}

/// The DDS-in thread's event loop. Longer than a screen on purpose: one `select!` over every
/// stream the thread serves (joint states, references, six parameter services, the spinner,
/// stop) is a flat dispatch table with one short arm per stream; the arms already call out to
/// the handlers and to [`parameters`].
async fn serve(
    node: &Node,
    e: &Endpoints,
    h: &mut Handlers,
    spinner: Option<ros2_client::Spinner>,
    stop: futures::channel::oneshot::Receiver<()>,
) {
    let mut spin = match spinner {
        Some(s) => async move {
            if let Err(e) = s.spin().await {
                warn!(target: LOG, "ROS 2 spinner stopped: {e}");
            }
        }
        .boxed()
        .fuse(),
        None => futures::future::pending().boxed().fuse(),
    };
    let mut js = std::pin::pin!(e.joint_states.async_stream());
    let mut rf = std::pin::pin!(e.reference.async_stream());
    let s = &e.services;
    let mut get = s.get.receive_request_stream();
    let mut get_types = s.get_types.receive_request_stream();
    let mut set = s.set.receive_request_stream();
    let mut set_atomically = s.set_atomically.receive_request_stream();
    let mut list = s.list.receive_request_stream();
    let mut describe = s.describe.receive_request_stream();
    let mut stop = stop.fuse();
    loop {
        futures::select! {
            m = js.select_next_some() => match m {
                Ok((m, _)) => h.on_joint_state(&m),
                Err(err) => {
                    Shared::bump(&h.shared.joint_states_rejected);
                    if let Some(n) = h.joint_state_throttle.check(Instant::now()) {
                        warn!(target: LOG, "joint states: undecodable message: {err:?}{}", suppressed(n));
                    }
                }
            },
            m = rf.select_next_some() => match m {
                Ok((m, _)) => h.on_reference(&m),
                Err(err) => {
                    Shared::bump(&h.shared.references_rejected);
                    warn!(target: LOG, "~/reference: undecodable message dropped: {err:?}");
                }
            },
            r = get.select_next_some() => match r {
                Ok((id, req)) => {
                    let resp = parameters::get_parameters(&h.params, &req.names);
                    s.get.async_send_response(id, resp).await.unwrap_or_else(|e| service_error("get_parameters", e));
                }
                Err(err) => service_error("get_parameters request", err),
            },
            r = get_types.select_next_some() => match r {
                Ok((id, req)) => {
                    let resp = parameters::get_parameter_types(&req.names);
                    s.get_types.async_send_response(id, resp).await.unwrap_or_else(|e| service_error("get_parameter_types", e));
                }
                Err(err) => service_error("get_parameter_types request", err),
            },
            r = set.select_next_some() => match r {
                Ok((id, req)) => {
                    let resp = parameters::set_parameters(&h.params, &req.parameter);
                    h.count_sets(resp.results.iter().map(|r| r.successful));
                    h.log_refusals(req.parameter.iter().map(|p| p.name.as_str()).zip(resp.results.iter()));
                    s.set.async_send_response(id, resp).await.unwrap_or_else(|e| service_error("set_parameters", e));
                }
                Err(err) => service_error("set_parameters request", err),
            },
            r = set_atomically.select_next_some() => match r {
                Ok((id, req)) => {
                    let resp = parameters::set_parameters_atomically(&h.params, &req.parameter);
                    h.count_sets([resp.result.successful]);
                    h.log_refusals([("(atomic set)", &resp.result)]);
                    s.set_atomically.async_send_response(id, resp).await.unwrap_or_else(|e| service_error("set_parameters_atomically", e));
                }
                Err(err) => service_error("set_parameters_atomically request", err),
            },
            r = list.select_next_some() => match r {
                Ok((id, req)) => {
                    let resp = parameters::list_parameters(&req.prefixes, req.depth);
                    s.list.async_send_response(id, resp).await.unwrap_or_else(|e| service_error("list_parameters", e));
                }
                Err(err) => service_error("list_parameters request", err),
            },
            r = describe.select_next_some() => match r {
                Ok((id, req)) => {
                    let resp = parameters::describe_parameters(&h.params, &req.names);
                    s.describe.async_send_response(id, resp).await.unwrap_or_else(|e| service_error("describe_parameters", e));
                }
                Err(err) => service_error("describe_parameters request", err),
            },
            _ = spin => {},
            _ = stop => break,
        }
    }
    // Let the spinner see the stop and finish before the node is dropped (else it logs that it
    // could not be told to stop).
    if !spin.is_terminated() {
        node.stop_spinner();
        spin.await;
    }
}

impl Outputs {
    fn run(mut self) {
        let mut last_status = self.shared.status();
        let mut buf = Float64MultiArray::default();
        loop {
            std::thread::park_timeout(self.idle);
            if let Some(cmd) = self.command_rx.read_new() {
                if cmd.publish {
                    match self
                        .commands
                        .publish(Float64MultiArray::from_slice(cmd.values))
                    {
                        Ok(()) => Shared::bump(&self.shared.commands_published),
                        Err(_) => Shared::bump(&self.shared.publish_errors),
                    }
                }
            }
            self.publish_diagnostics(&mut buf);
            let status = self.shared.status();
            if status != last_status {
                self.log_transition(last_status, status);
                last_status = status;
            }
            if status == NodeStatus::Stopped || self.shared.stop.load(Ordering::Acquire) {
                // The cycles of the last wake-up, which the drain above may have missed.
                self.publish_diagnostics(&mut buf);
                break;
            }
        }
    }

    /// Publishes every cycle's diagnostics not published yet, oldest first.
    fn publish_diagnostics(&mut self, buf: &mut Float64MultiArray) {
        let (publisher, shared) = (&self.diagnostics, &self.shared);
        self.stream.drain(|d| {
            buf.data.clear();
            buf.data.extend_from_slice(d);
            match publisher.publish(buf.clone()) {
                Ok(()) => Shared::bump(&shared.diagnostics_published),
                Err(_) => Shared::bump(&shared.publish_errors),
            }
        });
    }

    fn log_transition(&self, from: NodeStatus, to: NodeStatus) {
        match to {
            NodeStatus::Active if from == NodeStatus::Stale => info!(
                target: LOG,
                "joint states are fresh again: commanding {} again", self.command_topic
            ),
            NodeStatus::Active => info!(
                target: LOG,
                "first joint state received: controller active, commanding {}", self.command_topic
            ),
            NodeStatus::Stale => warn!(
                target: LOG,
                "no joint state for {:?}: STOPPED COMMANDING (stale joint states; see the stale policy)",
                self.stale_timeout
            ),
            NodeStatus::ActivationFailed => {
                let reason = self
                    .shared
                    .activation_error
                    .lock()
                    .map(|g| g.clone())
                    .unwrap_or_default()
                    .unwrap_or_default();
                warn!(target: LOG, "controller refused to activate: {reason} (retrying every second)");
            }
            NodeStatus::WaitingForJointStates => {}
            NodeStatus::Stopped => info!(target: LOG, "control loop stopped"),
        }
    }
}
