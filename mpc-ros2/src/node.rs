//! [`MpcNode`]: the controller as a running ROS 2 node.

use crate::action::{ActionEndpoints, ActionSide};
use crate::config::NodeConfig;
use crate::dds::{self, Throttle};
use crate::error::NodeError;
use crate::joint_state::JointStateMap;
use crate::lifecycle::{
    self, ChangeStateRequest, ChangeStateResponse, EmptyRequest, GetAvailableStatesResponse,
    GetAvailableTransitionsResponse, GetStateResponse, TransitionEvent,
};
use crate::msgs::{Float64MultiArray, JointState, JointTrajectory, Path, PoseStamped};
use crate::names::{node_name, topic_name};
use crate::parameters;
use crate::pose::NodeTask;
use crate::rosout::{node_log, NodeLog};
use crate::rt::{
    CommandReader, ControlLoop, DiagnosticsStream, LifecycleClient, LoopMonitor, LoopSettings,
    LoopTransition, NodeStatus, Shared, StateWriter,
};
use futures::future::{Either, FusedFuture};
use futures::{FutureExt, StreamExt};
use log::Level;
use mpc_config::config::MpcConfig;
use mpc_controller::realtime::set_current_thread_fifo;
use mpc_controller::{
    ControllerStats, LifecycleState, MpcController, ParameterHandle, ReferenceWriter,
    TrajectoryHandle,
};
use mpc_task::ControllerTask;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParameterTypesRequest,
    GetParameterTypesResponse, GetParametersRequest, GetParametersResponse, ListParametersRequest,
    ListParametersResponse, SetParametersAtomicallyResponse, SetParametersRequest,
    SetParametersResponse,
};
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeOptions, Publisher, Server, ServiceTypeName,
};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a `~/change_state` call waits for the control loop to take the transition.
const TRANSITION_TIMEOUT: Duration = Duration::from_secs(5);

/// Counters of a running node (since start).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeStats {
    /// What the node is doing now.
    pub status: NodeStatus,
    /// Ticks of the real-time loop.
    pub ticks: u64,
    /// Times the controller was activated (first joint state, recovery under `PublishZero`,
    /// the first joint state after an `activate` transition).
    pub activations: u64,
    /// Times joint states went stale while active.
    pub stale_events: u64,
    /// Ticks that started more than a period late (the schedule then restarts).
    pub overruns: u64,
    /// `update()` calls that returned an error (a fallback command was still written).
    pub update_errors: u64,
    /// Joint state messages used (every controlled joint present once, finite).
    pub joint_states_received: u64,
    /// Joint state messages dropped (undecodable, a missing or repeated joint, bad lengths,
    /// NaN).
    pub joint_states_rejected: u64,
    /// Reference messages accepted by the controller's reference buffer.
    pub references_accepted: u64,
    /// Reference messages rejected (undecodable, or refused by the reference buffer; logged
    /// with the reason).
    pub references_rejected: u64,
    /// `~/joint_trajectory` messages the controller accepted.
    pub trajectories_accepted: u64,
    /// `~/joint_trajectory` messages refused (undecodable, or the controller's refusal).
    pub trajectories_rejected: u64,
    /// `~/pose_reference` and `~/path` messages the pose task took (0 without a task).
    pub poses_accepted: u64,
    /// `~/pose_reference` and `~/path` messages refused (undecodable, another frame, a
    /// non-unit quaternion, a path of another length).
    pub poses_rejected: u64,
    /// Parameter sets accepted through the parameter services (one per parameter of a
    /// `set_parameters` request, one per `set_parameters_atomically` request).
    pub parameter_sets_accepted: u64,
    /// Parameter sets refused (the caller got `successful: false` and the reason), counted as
    /// the accepted ones.
    pub parameter_sets_refused: u64,
    /// Effort commands published.
    pub commands_published: u64,
    /// Diagnostics messages published (one per control cycle).
    pub diagnostics_published: u64,
    /// Cycles whose diagnostics were dropped because the publisher fell more than a second
    /// behind (the ring between the threads was full).
    pub diagnostics_dropped: u64,
    /// Publishes that failed (commands, diagnostics, `/parameter_events`,
    /// `~/transition_event`; e.g. a reliable reader's window full).
    pub publish_errors: u64,
    /// The controller's own counters (cycles, optimal, fallbacks, retunes applied, …).
    pub controller: ControllerStats,
}

/// A running controller node. Dropping it shuts it down (use [`shutdown`](Self::shutdown) to
/// get the controller back).
///
/// Threads: `mpc-rt` (the control loop, see [`crate::rt`]), `mpc-dds-in` (joint states,
/// references, trajectories, poses, parameter and lifecycle services, the ROS 2 spinner),
/// `mpc-dds-out` (commands, diagnostics, status log lines) and `mpc-action`
/// (`~/follow_joint_trajectory`, `~/controller_state`).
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
    log: Arc<NodeLog>,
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
    joint_trajectory: ros2_client::Subscription<JointTrajectory>,
    /// `~/pose_reference` and `~/path`, with a pose task only.
    pose_topics: Option<PoseTopics>,
    services: Services,
    lifecycle: LifecycleServices,
}

/// The pose task's subscriptions.
struct PoseTopics {
    pose: ros2_client::Subscription<PoseStamped>,
    path: ros2_client::Subscription<Path>,
}

/// What the DDS-in thread publishes about itself: `/parameter_events`, `~/transition_event`.
struct Events {
    parameters: Publisher<raw::ParameterEvent>,
    transitions: Publisher<TransitionEvent>,
}

struct Handlers {
    map: JointStateMap,
    state_tx: StateWriter,
    writer: ReferenceWriter,
    trajectories: TrajectoryHandle,
    /// The wall-clock time of the control loop's time zero (for trajectory stamps).
    clock_origin: std::time::SystemTime,
    params: ParameterHandle,
    shared: Arc<Shared>,
    joint_state_throttle: Throttle,
    reference_throttle: Throttle,
    trajectory_throttle: Throttle,
    request_throttle: Throttle,
    /// The pose task (`~/pose_reference`, `~/path`), if the node was started with one.
    task: Option<NodeTask>,
    pose_throttle: Throttle,
    lifecycle: LifecycleClient,
    events: Events,
    log: Arc<NodeLog>,
    fqn: String,
}

/// The managed-node services (`lifecycle_msgs`), see [`crate::lifecycle`].
struct LifecycleServices {
    get_state: Server<EmptyRequest, GetStateResponse>,
    change_state: Server<ChangeStateRequest, ChangeStateResponse>,
    get_available_states: Server<EmptyRequest, GetAvailableStatesResponse>,
    get_available_transitions: Server<EmptyRequest, GetAvailableTransitionsResponse>,
    get_transition_graph: Server<EmptyRequest, GetAvailableTransitionsResponse>,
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
    log: Arc<NodeLog>,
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

/// The node's topics, subscriptions, publishers, parameter and lifecycle services: what the
/// DDS-in thread reads and publishes, and the command and diagnostics publishers of the
/// DDS-out thread.
fn create_endpoints(
    node: &mut Node,
    ctx: &Context,
    fqn: &str,
    config: &NodeConfig,
    with_task: bool,
) -> Result<
    (
        Endpoints,
        Events,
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
    let joint_trajectory_t = topic(
        node,
        &resolve("joint_trajectory", "~/joint_trajectory")?,
        JointTrajectory::type_name(),
        &dds::reliable_reader(),
    )?;
    let joint_trajectory = node
        .create_subscription(&joint_trajectory_t, None)
        .map_err(|e| NodeError::dds("the ~/joint_trajectory subscription", e))?;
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
    let lifecycle = LifecycleServices::create(node, fqn, config.service_mapping)?;
    let parameters = node
        .create_publisher(
            &ctx.get_parameter_events_topic(),
            Some(dds::parameter_events()),
        )
        .map_err(|e| NodeError::dds("the /parameter_events publisher", e))?;
    let transition_t = topic(
        node,
        &resolve("transition_event", "~/transition_event")?,
        MessageTypeName::new("lifecycle_msgs", "TransitionEvent"),
        &dds::events(),
    )?;
    let transitions = node
        .create_publisher(&transition_t, None)
        .map_err(|e| NodeError::dds("the ~/transition_event publisher", e))?;
    let pose_topics = if with_task {
        Some(create_pose_topics(node, fqn)?)
    } else {
        None
    };
    let endpoints = Endpoints {
        joint_states,
        reference,
        joint_trajectory,
        pose_topics,
        services,
        lifecycle,
    };
    let events = Events {
        parameters,
        transitions,
    };
    Ok((endpoints, events, commands, diagnostics))
}

/// The pose task's `~/pose_reference` and `~/path` subscriptions (reliable, as the
/// references').
fn create_pose_topics(node: &mut Node, fqn: &str) -> Result<PoseTopics, NodeError> {
    let resolve = |field: &'static str, topic: &str| -> Result<Name, NodeError> {
        topic_name(topic, fqn).map_err(|reason| NodeError::Config { field, reason })
    };
    let pose_t = node
        .create_topic(
            &resolve("pose_reference", "~/pose_reference")?,
            PoseStamped::type_name(),
            &dds::reliable_reader(),
        )
        .map_err(|e| NodeError::dds("topic ~/pose_reference", e))?;
    let path_t = node
        .create_topic(
            &resolve("path", "~/path")?,
            Path::type_name(),
            &dds::reliable_reader(),
        )
        .map_err(|e| NodeError::dds("topic ~/path", e))?;
    Ok(PoseTopics {
        pose: node
            .create_subscription(&pose_t, None)
            .map_err(|e| NodeError::dds("the ~/pose_reference subscription", e))?,
        path: node
            .create_subscription(&path_t, None)
            .map_err(|e| NodeError::dds("the ~/path subscription", e))?,
    })
}

/// The `~/follow_joint_trajectory` action server and the `~/controller_state` publisher of
/// the `mpc-action` thread ([`crate::action`]).
fn create_action(
    node: &mut Node,
    fqn: &str,
    config: &NodeConfig,
) -> Result<ActionEndpoints, NodeError> {
    let resolve = |field: &'static str, topic: &str| -> Result<Name, NodeError> {
        topic_name(topic, fqn).map_err(|reason| NodeError::Config { field, reason })
    };
    crate::action::create(
        node,
        &resolve("follow_joint_trajectory", "~/follow_joint_trajectory")?,
        &resolve("controller_state", "~/controller_state")?,
        config.service_mapping.to_ros2_client(),
    )
}

/// Starts the `mpc-rt` thread. `SCHED_FIFO` is set from inside the thread, before its first
/// tick; the result comes back here to be logged (the RT thread does not log). Returns the
/// priority in effect (`None` when none was asked for or the system refused it).
fn spawn_realtime(
    control: ControlLoop,
    priority: Option<u8>,
    log: &NodeLog,
) -> Result<(JoinHandle<MpcController>, Option<u8>), NodeError> {
    let (fifo_tx, fifo_rx) = std::sync::mpsc::sync_channel(1);
    let rt = spawn("mpc-rt", move || {
        let _ = fifo_tx.send(priority.map(set_current_thread_fifo));
        control.run()
    })?;
    let realtime_priority = match fifo_rx.recv() {
        Ok(Some(Ok(()))) => {
            node_log!(
                log,
                Level::Info,
                "mpc-rt runs under SCHED_FIFO priority {}",
                priority.unwrap_or(0)
            );
            priority
        }
        Ok(Some(Err(e))) => {
            node_log!(log, Level::Warn, "{e}");
            None
        }
        _ => None,
    };
    Ok((rt, realtime_priority))
}

/// One line at start-up saying where the node runs and what it reads and writes.
fn log_started(
    log: &NodeLog,
    fqn: &str,
    domain_id: u16,
    config: &NodeConfig,
    period: Duration,
    joints: &[String],
) {
    node_log!(
        log,
        Level::Info,
        "{fqn} on ROS_DOMAIN_ID {domain_id} ({:?} discovery): {:.1} Hz, joints {:?}, \
         ~/reference + ~/joint_trajectory + {} in, {} + ~/diagnostics out, parameter and lifecycle services \
         ({:?} mapping), /rosout, /parameter_events",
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
    /// loaded and a model given in code or in `A_data`/`B_data`), sets its expected period to
    /// the node's rate, creates the ROS 2 node and starts the four threads. The controller
    /// activates when the first complete joint state arrives (that state becomes the initial
    /// reference, u₋₁ = 0).
    ///
    /// Refuses: [`NodeError::Config`] for a setting [`NodeConfig::validate`] refuses, a
    /// controller neither unconfigured nor inactive (field `controller`) or without `joints`
    /// (field `joints`); [`NodeError::Controller`] for what `on_configure` or
    /// `set_expected_period` refuses; [`NodeError::Dds`] for a participant, topic, endpoint or
    /// service DDS cannot create; [`NodeError::Thread`]. Allocates, builds the DDS participant
    /// and waits for the real-time thread to report its scheduling: not real-time.
    pub fn start(controller: MpcController, config: NodeConfig) -> Result<Self, NodeError> {
        Self::start_with(controller, None, config)
    }

    /// [`start`](Self::start) with a pose task: the controller tracks `task`'s frame (built
    /// and given to it, e.g. by `mpc_robot::give_task`, before configure), and the node
    /// subscribes `~/pose_reference` (`geometry_msgs/msg/PoseStamped`) and `~/path`
    /// (`nav_msgs/msg/Path`) into its writer ([tool poses](crate#tool-poses)). Until a pose
    /// arrives it holds the frame's pose at the first joint state (and, after an `activate`
    /// transition, at the newest one). Refuses a task not built (`NodeError::Config`, field
    /// `task`) and what [`start`](Self::start) refuses.
    pub fn start_with_task(
        controller: MpcController,
        task: ControllerTask,
        config: NodeConfig,
    ) -> Result<Self, NodeError> {
        Self::start_with(controller, Some(task), config)
    }

    fn start_with(
        mut controller: MpcController,
        task: Option<ControllerTask>,
        config: NodeConfig,
    ) -> Result<Self, NodeError> {
        config.validate()?;
        let (cfg, period) = prepare_controller(&mut controller, &config)?;
        let task = match task {
            Some(t) => Some(NodeTask::new(t, cfg.nx()).ok_or_else(|| NodeError::Config {
                field: "task",
                reason: "the pose task is not built: give it to the controller (mpc_robot::give_task) before starting the node".into(),
            })?),
            None => None,
        };

        let fqn = config.fully_qualified_name();
        let name = node_name(&config.namespace, &config.node_name)?;
        let (ctx, domain_id) = dds::context(&config.dds)?;
        let options = NodeOptions::new()
            .enable_rosout(false)
            .start_parameter_services(false);
        let mut node = ctx
            .new_node(name, options)
            .map_err(|e| NodeError::dds(format!("node {fqn}"), e))?;
        let rosout = node
            .create_publisher(&ctx.get_rosout_topic(), Some(dds::rosout()))
            .map_err(|e| NodeError::dds("the /rosout publisher", e))?;
        let log = Arc::new(NodeLog::new(Some(rosout), &fqn));
        let (endpoints, events, commands, diagnostics) =
            create_endpoints(&mut node, &ctx, &fqn, &config, task.is_some())?;
        let action_endpoints = create_action(&mut node, &fqn, &config)?;

        let shared = Arc::new(Shared::new());
        let (stop_in, stop_rx) = futures::channel::oneshot::channel();
        let params = controller.parameter_handle();
        let references = controller.reference_writer();
        let trajectories = controller.trajectory_handle();
        let trajectories_for_action = trajectories.clone();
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
        let lifecycle_client = control.lifecycle_client();
        let clock_origin = control.clock_origin();

        let outputs = Outputs {
            commands,
            diagnostics,
            command_rx,
            stream,
            shared: shared.clone(),
            idle: (4 * period).max(Duration::from_millis(20)),
            command_topic: config.command_topic.clone(),
            stale_timeout: config.stale_timeout,
            log: log.clone(),
        };
        let out = spawn("mpc-dds-out", move || outputs.run())?;
        let inputs = Inputs {
            node,
            endpoints,
            handlers: Handlers {
                map: JointStateMap::new(&cfg.joints),
                state_tx,
                writer: references.clone(),
                trajectories,
                clock_origin,
                params: params.clone(),
                shared: shared.clone(),
                joint_state_throttle: Throttle::default(),
                reference_throttle: Throttle::default(),
                trajectory_throttle: Throttle::default(),
                request_throttle: Throttle::default(),
                task,
                pose_throttle: Throttle::default(),
                lifecycle: lifecycle_client,
                events,
                log: log.clone(),
                fqn: fqn.clone(),
            },
            stop: stop_rx,
        };
        let input = spawn("mpc-dds-in", move || inputs.run())?;
        let action = ActionSide::new(
            action_endpoints,
            trajectories_for_action,
            clock_origin,
            shared.clone(),
            log.clone(),
            cfg.joints.clone(),
        );
        let act = spawn("mpc-action", move || action.run())?;
        control.notify(out.thread().clone());
        let (rt, realtime_priority) = spawn_realtime(control, config.rt_priority, &log)?;
        log_started(&log, &fqn, domain_id, &config, period, &cfg.joints);
        Ok(Self {
            shared,
            monitor,
            stop_in: Some(stop_in),
            rt: Some(rt),
            threads: vec![input, out, act],
            params,
            references,
            domain_id,
            fqn,
            period,
            realtime_priority,
            log,
        })
    }

    /// The `SCHED_FIFO` priority the real-time thread runs at: `None` when none was asked for
    /// ([`NodeConfig::rt_priority`](crate::NodeConfig::rt_priority)) or the system refused it
    /// (logged as a warning). `O(1)`.
    pub fn realtime_priority(&self) -> Option<u8> {
        self.realtime_priority
    }

    /// What the node is doing now (an atomic load).
    pub fn status(&self) -> NodeStatus {
        self.shared.status()
    }

    /// Counters since start: atomic loads, and the controller's counters through the
    /// monitor's lock (never the real-time thread's). No allocation.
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
            trajectories_accepted: load(&s.trajectories_accepted),
            trajectories_rejected: load(&s.trajectories_rejected),
            poses_accepted: load(&s.poses_accepted),
            poses_rejected: load(&s.poses_rejected),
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
    /// last stats and whether it held. Blocks the caller; for tests and supervisors.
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

    /// The control period: `1 / rate_hz`, or the controller's `dt`.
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
    /// controller; `None` when the real-time thread panicked. Blocks until every thread has
    /// joined.
    pub fn shutdown(self) -> Option<MpcController> {
        self.shutdown_with_stats().0
    }

    /// [`shutdown`](Self::shutdown), and the counters once every thread has stopped (the
    /// final ones: nothing is published after).
    pub fn shutdown_with_stats(mut self) -> (Option<MpcController>, NodeStats) {
        let c = self.stop();
        node_log!(self.log, Level::Info, "{} stopped", self.fqn);
        (c, self.stats())
    }
}

impl Drop for MpcNode {
    fn drop(&mut self) {
        if self.rt.is_some() {
            self.stop();
        }
    }
}

/// A service server `fqn/service` of type `package/srv/ty` with the node's QoS.
fn service_server<Req, Resp>(
    node: &mut Node,
    fqn: &str,
    m: ros2_client::ServiceMapping,
    package: &str,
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
        &ServiceTypeName::new(package, ty),
        dds::service(),
        dds::service(),
    )
    .map_err(|e| NodeError::dds(format!("the {fqn}/{service} service"), e))
}

impl Services {
    fn create(
        node: &mut Node,
        fqn: &str,
        mapping: crate::config::ServiceMapping,
    ) -> Result<Self, NodeError> {
        let m = mapping.to_ros2_client();
        const PACKAGE: &str = "rcl_interfaces";
        Ok(Self {
            get: service_server(node, fqn, m, PACKAGE, "get_parameters", "GetParameters")?,
            get_types: service_server(
                node,
                fqn,
                m,
                PACKAGE,
                "get_parameter_types",
                "GetParameterTypes",
            )?,
            set: service_server(node, fqn, m, PACKAGE, "set_parameters", "SetParameters")?,
            set_atomically: service_server(
                node,
                fqn,
                m,
                PACKAGE,
                "set_parameters_atomically",
                "SetParametersAtomically",
            )?,
            list: service_server(node, fqn, m, PACKAGE, "list_parameters", "ListParameters")?,
            describe: service_server(
                node,
                fqn,
                m,
                PACKAGE,
                "describe_parameters",
                "DescribeParameters",
            )?,
        })
    }
}

impl LifecycleServices {
    fn create(
        node: &mut Node,
        fqn: &str,
        mapping: crate::config::ServiceMapping,
    ) -> Result<Self, NodeError> {
        let m = mapping.to_ros2_client();
        const PACKAGE: &str = "lifecycle_msgs";
        Ok(Self {
            get_state: service_server(node, fqn, m, PACKAGE, "get_state", "GetState")?,
            change_state: service_server(node, fqn, m, PACKAGE, "change_state", "ChangeState")?,
            get_available_states: service_server(
                node,
                fqn,
                m,
                PACKAGE,
                "get_available_states",
                "GetAvailableStates",
            )?,
            get_available_transitions: service_server(
                node,
                fqn,
                m,
                PACKAGE,
                "get_available_transitions",
                "GetAvailableTransitions",
            )?,
            get_transition_graph: service_server(
                node,
                fqn,
                m,
                PACKAGE,
                "get_transition_graph",
                "GetAvailableTransitions",
            )?,
        })
    }
}

/// Nanoseconds since the epoch (the `TransitionEvent` timestamp).
fn now_nanos() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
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
                if let Some(task) = &mut self.task {
                    // Before the loop sees the state: an activation on it plans for its pose.
                    if let Err(e) = task.on_state(self.state_tx.state_mut()) {
                        node_log!(self.log, Level::Warn, "pose task: {e}");
                    }
                }
                self.state_tx.publish(received);
            }
            Err(e) => {
                Shared::bump(&self.shared.joint_states_rejected);
                if let Some(n) = self.joint_state_throttle.check(Instant::now()) {
                    node_log!(self.log, Level::Warn, "{e}{}", suppressed(n));
                }
            }
        }
    }

    fn on_reference(&mut self, m: &Float64MultiArray) {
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
                node_log!(
                    self.log,
                    Level::Debug,
                    "reference accepted ({} values)",
                    m.data.len() - offset
                );
            }
            Err(e) => {
                Shared::bump(&self.shared.references_rejected);
                // Every bad reference is logged up to 10 a second (a broken publisher must not
                // flood the log); the rest are counted.
                if let Some(n) = self.reference_throttle.check_burst(Instant::now(), 10) {
                    node_log!(self.log, Level::Warn, "~/reference: {e}{}", suppressed(n));
                }
            }
        }
    }

    /// `~/joint_trajectory`: converted (the stamp onto the loop's clock) and handed to the
    /// controller; a refusal is logged (up to 10 a second), the trajectory in force stays.
    fn on_joint_trajectory(&mut self, m: &JointTrajectory) {
        let result =
            crate::trajectory::trajectory_from_message(m, self.clock_origin).and_then(|t| {
                self.trajectories
                    .set_trajectory(&t)
                    .map_err(|e| e.to_string())
            });
        match result {
            Ok(id) => {
                Shared::bump(&self.shared.trajectories_accepted);
                node_log!(
                    self.log,
                    Level::Debug,
                    "~/joint_trajectory: trajectory {} accepted ({} points)",
                    id.0,
                    m.points.len()
                )
            }
            Err(e) => {
                Shared::bump(&self.shared.trajectories_rejected);
                if let Some(n) = self.trajectory_throttle.check_burst(Instant::now(), 10) {
                    node_log!(
                        self.log,
                        Level::Warn,
                        "~/joint_trajectory: {e}{}",
                        suppressed(n)
                    );
                }
            }
        }
    }

    /// `~/pose_reference` or `~/path` (`topic`): `result` is the pose task's; a refusal is
    /// logged (up to 10 a second) and counted, the pose in force stays.
    fn count_pose(&mut self, topic: &str, result: Result<(), String>) {
        match result {
            Ok(()) => Shared::bump(&self.shared.poses_accepted),
            Err(e) => {
                Shared::bump(&self.shared.poses_rejected);
                if let Some(n) = self.pose_throttle.check_burst(Instant::now(), 10) {
                    node_log!(self.log, Level::Warn, "{topic}: {e}{}", suppressed(n));
                }
            }
        }
    }

    fn on_pose(&mut self, m: &PoseStamped) {
        let result = match &mut self.task {
            Some(t) => t.on_pose(m),
            None => return,
        };
        self.count_pose("~/pose_reference", result);
    }

    fn on_path(&mut self, m: &Path) {
        let result = match &mut self.task {
            Some(t) => t.on_path(m),
            None => return,
        };
        self.count_pose("~/path", result);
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
                node_log!(self.log, Level::Info, "parameter `{name}` set");
            } else {
                node_log!(
                    self.log,
                    Level::Warn,
                    "parameter `{name}` refused: {}",
                    r.reason
                );
            }
        }
    }

    /// One `/parameter_events` message for the parameters just changed (none: nothing sent),
    /// with their values as they are now, as rclcpp publishes after a set.
    fn publish_parameter_event<'a>(&self, names: impl IntoIterator<Item = &'a str>) {
        let changed: Vec<raw::Parameter> = names
            .into_iter()
            .map(|name| raw::Parameter {
                name: name.to_string(),
                value: parameters::get_parameters(&self.params, &[name.to_string()])
                    .values
                    .remove(0),
            })
            .collect();
        if changed.is_empty() {
            return;
        }
        let event = raw::ParameterEvent {
            stamp: ros2_client::builtin_interfaces::Time::now(),
            node: self.fqn.clone(),
            new_parameters: Vec::new(),
            changed_parameters: changed,
            deleted_parameters: Vec::new(),
        };
        if self.events.parameters.publish(event).is_err() {
            Shared::bump(&self.shared.publish_errors);
        }
    }

    /// `~/change_state`: the transition asked for, if it leaves the current state, taken by the
    /// control loop; the two `~/transition_event`s around it.
    fn on_change_state(&mut self, req: &ChangeStateRequest) -> ChangeStateResponse {
        let current = lifecycle::primary_state(self.shared.status());
        let edge = match lifecycle::resolve(current, &req.transition) {
            Ok(e) => e,
            Err(reason) => {
                node_log!(self.log, Level::Warn, "~/change_state refused: {reason}");
                return ChangeStateResponse { success: false };
            }
        };
        let [into, _] = lifecycle::events(&edge, true, now_nanos());
        self.publish_transition(into);
        if let (LoopTransition::Activate, Some(task)) = (edge.action, &mut self.task) {
            // As joint_trajectory_controller holds its positions: the pose of the newest state.
            if let Err(e) = task.on_activate() {
                node_log!(self.log, Level::Warn, "pose task: {e}");
            }
        }
        let result = self.lifecycle.request(edge.action, TRANSITION_TIMEOUT);
        let [_, out] = lifecycle::events(&edge, result.is_ok(), now_nanos());
        let reached = out.goal_state.label.clone();
        self.publish_transition(out);
        match &result {
            Ok(()) => node_log!(
                self.log,
                Level::Info,
                "lifecycle: {} done, now {reached}",
                edge.label
            ),
            Err(e) => node_log!(
                self.log,
                Level::Warn,
                "lifecycle: {} failed, still {reached}: {e}",
                edge.label
            ),
        }
        ChangeStateResponse {
            success: result.is_ok(),
        }
    }

    fn publish_transition(&self, e: TransitionEvent) {
        if self.events.transitions.publish(e).is_err() {
            Shared::bump(&self.shared.publish_errors);
        }
    }

    /// A request that could not be read or a reply that could not be sent (throttled: a
    /// stream of garbage on a request topic must not flood the log).
    fn service_error<E: std::fmt::Debug>(&mut self, service: &str, e: E) {
        if let Some(n) = self.request_throttle.check_burst(Instant::now(), 10) {
            node_log!(self.log, Level::Warn, "{service}: {e:?}{}", suppressed(n));
        }
    }
}

impl Inputs {
    fn run(mut self) {
        let spinner = match self.node.spinner() {
            Ok(s) => Some(s),
            Err(e) => {
                node_log!(
                    self.handlers.log,
                    Level::Warn,
                    "ROS 2 spinner not started ({e}); discovery info still flows"
                );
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

/// Sends a service reply; a failure is logged (throttled) with the service's name.
macro_rules! reply {
    ($h:expr, $server:expr, $id:expr, $resp:expr, $name:literal) => {
        if let Err(e) = $server.async_send_response($id, $resp).await {
            $h.service_error($name, e);
        }
    };
}

/// The DDS-in thread's event loop. Longer than a screen on purpose: one `select!` over every
/// stream the thread serves (joint states, references, six parameter and five lifecycle
/// services, the spinner, stop) is a flat dispatch table with one short arm per stream; the
/// arms call out to the handlers, to [`parameters`] and to [`lifecycle`].
async fn serve(
    node: &Node,
    e: &Endpoints,
    h: &mut Handlers,
    spinner: Option<ros2_client::Spinner>,
    stop: futures::channel::oneshot::Receiver<()>,
) {
    let log = h.log.clone();
    let mut spin = match spinner {
        Some(s) => async move {
            if let Err(e) = s.spin().await {
                node_log!(log, Level::Warn, "ROS 2 spinner stopped: {e}");
            }
        }
        .boxed()
        .fuse(),
        None => futures::future::pending().boxed().fuse(),
    };
    let mut js = std::pin::pin!(e.joint_states.async_stream());
    let mut rf = std::pin::pin!(e.reference.async_stream());
    let mut jt = std::pin::pin!(e.joint_trajectory.async_stream());
    // Without a task the pose streams never yield (the topics do not exist).
    let (pose_stream, path_stream) = match &e.pose_topics {
        Some(t) => (
            Either::Left(t.pose.async_stream()),
            Either::Left(t.path.async_stream()),
        ),
        None => (
            Either::Right(futures::stream::pending()),
            Either::Right(futures::stream::pending()),
        ),
    };
    let mut ps = std::pin::pin!(pose_stream.fuse());
    let mut pa = std::pin::pin!(path_stream.fuse());
    let s = &e.services;
    let mut get = s.get.receive_request_stream();
    let mut get_types = s.get_types.receive_request_stream();
    let mut set = s.set.receive_request_stream();
    let mut set_atomically = s.set_atomically.receive_request_stream();
    let mut list = s.list.receive_request_stream();
    let mut describe = s.describe.receive_request_stream();
    let l = &e.lifecycle;
    let mut get_state = l.get_state.receive_request_stream();
    let mut change_state = l.change_state.receive_request_stream();
    let mut get_available_states = l.get_available_states.receive_request_stream();
    let mut get_available_transitions = l.get_available_transitions.receive_request_stream();
    let mut get_transition_graph = l.get_transition_graph.receive_request_stream();
    let mut stop = stop.fuse();
    loop {
        futures::select! {
            m = js.select_next_some() => match m {
                Ok((m, _)) => h.on_joint_state(&m),
                Err(err) => {
                    Shared::bump(&h.shared.joint_states_rejected);
                    if let Some(n) = h.joint_state_throttle.check(Instant::now()) {
                        node_log!(h.log, Level::Warn, "joint states: undecodable message dropped: {err:?}{}", suppressed(n));
                    }
                }
            },
            m = rf.select_next_some() => match m {
                Ok((m, _)) => h.on_reference(&m),
                Err(err) => {
                    Shared::bump(&h.shared.references_rejected);
                    if let Some(n) = h.reference_throttle.check_burst(Instant::now(), 10) {
                        node_log!(h.log, Level::Warn, "~/reference: undecodable message dropped: {err:?}{}", suppressed(n));
                    }
                }
            },
            m = jt.select_next_some() => match m {
                Ok((m, _)) => h.on_joint_trajectory(&m),
                Err(err) => {
                    Shared::bump(&h.shared.trajectories_rejected);
                    if let Some(n) = h.trajectory_throttle.check_burst(Instant::now(), 10) {
                        node_log!(h.log, Level::Warn, "~/joint_trajectory: undecodable message dropped: {err:?}{}", suppressed(n));
                    }
                }
            },
            m = ps.select_next_some() => match m {
                Ok((m, _)) => h.on_pose(&m),
                Err(err) => h.count_pose("~/pose_reference", Err(format!("undecodable message dropped: {err:?}"))),
            },
            m = pa.select_next_some() => match m {
                Ok((m, _)) => h.on_path(&m),
                Err(err) => h.count_pose("~/path", Err(format!("undecodable message dropped: {err:?}"))),
            },
            r = get.select_next_some() => match r {
                Ok((id, req)) => {
                    let resp = parameters::get_parameters(&h.params, &req.names);
                    reply!(h, s.get, id, resp, "get_parameters");
                }
                Err(err) => h.service_error("get_parameters request", err),
            },
            r = get_types.select_next_some() => match r {
                Ok((id, req)) => {
                    let resp = parameters::get_parameter_types(&req.names);
                    reply!(h, s.get_types, id, resp, "get_parameter_types");
                }
                Err(err) => h.service_error("get_parameter_types request", err),
            },
            r = set.select_next_some() => match r {
                Ok((id, req)) => {
                    let resp = parameters::set_parameters(&h.params, &req.parameter);
                    h.count_sets(resp.results.iter().map(|r| r.successful));
                    h.log_refusals(req.parameter.iter().map(|p| p.name.as_str()).zip(resp.results.iter()));
                    h.publish_parameter_event(
                        req.parameter.iter().zip(resp.results.iter()).filter(|(_, r)| r.successful).map(|(p, _)| p.name.as_str()),
                    );
                    reply!(h, s.set, id, resp, "set_parameters");
                }
                Err(err) => h.service_error("set_parameters request", err),
            },
            r = set_atomically.select_next_some() => match r {
                Ok((id, req)) => {
                    let resp = parameters::set_parameters_atomically(&h.params, &req.parameter);
                    h.count_sets([resp.result.successful]);
                    h.log_refusals([("(atomic set)", &resp.result)]);
                    if resp.result.successful {
                        h.publish_parameter_event(req.parameter.iter().map(|p| p.name.as_str()));
                    }
                    reply!(h, s.set_atomically, id, resp, "set_parameters_atomically");
                }
                Err(err) => h.service_error("set_parameters_atomically request", err),
            },
            r = list.select_next_some() => match r {
                Ok((id, req)) => {
                    let resp = parameters::list_parameters(&req.prefixes, req.depth);
                    reply!(h, s.list, id, resp, "list_parameters");
                }
                Err(err) => h.service_error("list_parameters request", err),
            },
            r = describe.select_next_some() => match r {
                Ok((id, req)) => {
                    let resp = parameters::describe_parameters(&h.params, &req.names);
                    reply!(h, s.describe, id, resp, "describe_parameters");
                }
                Err(err) => h.service_error("describe_parameters request", err),
            },
            r = get_state.select_next_some() => match r {
                Ok((id, _)) => {
                    let current_state = lifecycle::state_msg(lifecycle::primary_state(h.shared.status()));
                    reply!(h, l.get_state, id, GetStateResponse { current_state }, "get_state");
                }
                Err(err) => h.service_error("get_state request", err),
            },
            r = change_state.select_next_some() => match r {
                Ok((id, req)) => {
                    let resp = h.on_change_state(&req);
                    reply!(h, l.change_state, id, resp, "change_state");
                }
                Err(err) => h.service_error("change_state request", err),
            },
            r = get_available_states.select_next_some() => match r {
                Ok((id, _)) => reply!(h, l.get_available_states, id, lifecycle::available_states(), "get_available_states"),
                Err(err) => h.service_error("get_available_states request", err),
            },
            r = get_available_transitions.select_next_some() => match r {
                Ok((id, _)) => {
                    let resp = lifecycle::available_transitions(lifecycle::primary_state(h.shared.status()));
                    reply!(h, l.get_available_transitions, id, resp, "get_available_transitions");
                }
                Err(err) => h.service_error("get_available_transitions request", err),
            },
            r = get_transition_graph.select_next_some() => match r {
                Ok((id, _)) => reply!(h, l.get_transition_graph, id, lifecycle::transition_graph(), "get_transition_graph"),
                Err(err) => h.service_error("get_transition_graph request", err),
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
        let log = &self.log;
        match to {
            NodeStatus::Active if from == NodeStatus::Stale => node_log!(
                log,
                Level::Info,
                "joint states are fresh again: commanding {} again", self.command_topic
            ),
            NodeStatus::Active => node_log!(
                log,
                Level::Info,
                "first joint state received: controller active, commanding {}", self.command_topic
            ),
            NodeStatus::Stale => node_log!(
                log,
                Level::Warn,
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
                node_log!(log, Level::Warn, "controller refused to activate: {reason} (retrying every second)");
            }
            NodeStatus::Inactive => node_log!(
                log,
                Level::Info,
                "inactive: not commanding {} (the effort controller holds the last command)",
                self.command_topic
            ),
            // The lifecycle handler logs these transitions.
            NodeStatus::WaitingForJointStates
            | NodeStatus::Unconfigured
            | NodeStatus::Finalized => {}
            NodeStatus::Stopped => node_log!(log, Level::Info, "control loop stopped"),
        }
    }
}
