//! The closed loop across processes over DDS (feature `dds`): the simulated robot and the
//! controller node as separate ROS 2 participants, as a Gazebo + ros2_control setup runs
//! them, with the ROS 2 wire protocol between the pieces.
//!
//! ```text
//!  hardware side (LiveHardware)                controller side (MpcNode)
//!  ────────────────────────────                 ─────────────────────────
//!  plant, RK4 at the physics rate, paced to the wall clock
//!    every physics step:
//!      latest effort ◄── /effort_controller/commands ── update() at the controller rate
//!      /joint_states ──────────────────────────────────► newest joint state
//!    every controller period:
//!      sine reference ── /mpc_controller/reference ───► reference buffer
//!      recorder ◄─────── /mpc_controller/diagnostics ── every cycle
//! ```
//!
//! The controller side is the `mpc-ros2` node with the scenario's controller
//! ([`configured_controller`]: the same parameters, prediction model and expected period as
//! `rrbot sim`); it runs its update on its own real-time thread and keeps all DDS work off it.
//! The hardware side plays `joint_state_broadcaster` and a `JointGroupEffortController` over
//! the plant ([`mpc_ros2::hardware_bridge`]) and is the scenario's reference publisher.
//!
//! Nothing is shared but DDS: the two sides can run in one process or two (`rrbot live`
//! starts the controller side as a child process), or the controller side can be a real
//! ROS 2 controller and the hardware side this simulation, or the other way round.
//!
//! ## What is recorded
//!
//! The hardware side records what it observes, one entry per **diagnostics message
//! received** (one per controller cycle): the diagnostics as published by the controller, the
//! last reference sent, and the plant's joint state at the physics step the message arrived
//! in, stamped with that step's time (ns since the start of the run, the clock of the
//! published joint states). The bag has the same topics and layout as a simulated run's
//! ([`mpc_sim::record`]), so `rrbot report` reads both alike; the tracking error in the
//! diagnostics is the controller's own (its state against its reference).
//!
//! The plant is the scenario's (`sim.plant`'s model differences included), but the hardware
//! side applies neither `sim.plant.disturbance` nor `sim.sensors`: the joint states it
//! publishes are the plant's true state.
//!
//! ## Before the run
//!
//! The plant is held at its initial state and its joint state published every 10 ms until the
//! first effort command arrives ([`LiveHardware::wait_for_controller`]): the node activates on
//! its first joint state, with that state as its reference. Then the clock starts.

use model_urdf::Finding;
use mpc_diagnostics::{DiagnosticsLayout, TailField};
use mpc_ros2::hardware_bridge::{HardwareBridge, HardwareBridgeConfig};
use mpc_ros2::peer::{DiagnosticsSubscription, Peer, ReferencePublisher};
use mpc_ros2::{DdsConfig, MpcNode, NodeConfig, NodeError};
use mpc_sim::plant::Plant;
use mpc_sim::record::RunLog;
use mpc_sim::reference::SineReference;
use mpc_sim::scenario::Scenario;
use mpc_sim::sim::{
    aligned_position_rms, configured_controller, initial_plant, ConfiguredController, Progress,
    RunSummary, SimError,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use thiserror::Error;

/// A live run's error, as the shared command line reports it.
impl From<LiveError> for mpc_sim::cli::args::CliError {
    fn from(e: LiveError) -> Self {
        Self::Other(Box::new(e))
    }
}

/// Why a live run could not be set up or went wrong.
#[derive(Debug, Error)]
pub enum LiveError {
    /// Building the controller, the plant or the recorder failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A DDS endpoint could not be created or a publish failed.
    #[error("DDS: {0}")]
    Dds(#[from] NodeError),
    /// No effort command arrived in time.
    #[error("no effort command on {topic} within {waited:?}{}; is the controller side running on the same ROS_DOMAIN_ID ({domain})?", if *.during_run { " during the run" } else { "" })]
    NoController {
        /// The command topic.
        topic: String,
        /// How long the hardware side waited.
        waited: Duration,
        /// The DDS domain.
        domain: u16,
        /// True when commands stopped arriving after the run had started.
        during_run: bool,
    },
    /// Stopped (Ctrl-C, or the controller process ended) before the controller answered.
    #[error("stopped before the controller answered")]
    Interrupted,
}

/// Where the two sides meet.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveOptions {
    /// DDS participant (domain, discovery range) of both sides.
    pub dds: DdsConfig,
    /// Node name of the controller (default `mpc_controller`).
    pub node_name: String,
    /// Namespace of the controller (default `/`).
    pub namespace: String,
    /// Joint states topic (default `/joint_states`).
    pub joint_states_topic: String,
    /// Effort command topic (default `/effort_controller/commands`).
    pub command_topic: String,
    /// How long the hardware side waits for the first command, and the longest silence of
    /// the command topic it tolerates during the run (default 20 s: discovery plus the
    /// controller process starting).
    pub connect_timeout: Duration,
    /// The hardware side publishes joint states every this many physics steps (default 1:
    /// at the physics rate, 1 kHz for the built-in scenarios).
    pub joint_state_every: u64,
    /// `SCHED_FIFO` priority of the controller node's real-time thread (see
    /// [`NodeConfig::rt_priority`]); `None` keeps the normal policy.
    pub rt_priority: Option<u8>,
}

impl Default for LiveOptions {
    fn default() -> Self {
        let node = NodeConfig::default();
        Self {
            dds: DdsConfig::default(),
            node_name: node.node_name,
            namespace: node.namespace,
            joint_states_topic: node.joint_states_topic,
            command_topic: node.command_topic,
            connect_timeout: Duration::from_secs(20),
            joint_state_every: 1,
            rt_priority: None,
        }
    }
}

impl LiveOptions {
    fn node_config(&self, scenario: &Scenario) -> NodeConfig {
        NodeConfig {
            node_name: self.node_name.clone(),
            namespace: self.namespace.clone(),
            rate_hz: Some(scenario.update_rate),
            joint_states_topic: self.joint_states_topic.clone(),
            command_topic: self.command_topic.clone(),
            dds: self.dds.clone(),
            rt_priority: self.rt_priority,
            ..NodeConfig::default()
        }
    }
}

/// Starts the controller side: the scenario's controller as an `mpc-ros2` node at the
/// scenario's update rate. Returns the node and the configuration check's warnings. Refuses
/// what [`configured_controller`] refuses ([`LiveError::Sim`]) and a node that cannot start
/// ([`LiveError::Dds`]).
pub fn start_controller(
    scenario: &Scenario,
    options: &LiveOptions,
) -> Result<(MpcNode, Vec<Finding>), LiveError> {
    let ConfiguredController {
        controller,
        warnings,
        ..
    } = configured_controller(scenario)?;
    let node = MpcNode::start(controller, options.node_config(scenario))?;
    Ok((node, warnings))
}

/// What a live run counted beyond the simulation's counters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LiveSummary {
    /// The counters shared with simulated runs (`cycles` = diagnostics messages recorded).
    pub run: RunSummary,
    /// Effort commands received.
    pub commands_received: u64,
    /// Commands refused by the bridge (wrong length, NaN).
    pub commands_rejected: u64,
    /// Joint states published.
    pub joint_states_published: u64,
    /// Diagnostics messages that did not fit the layout (wrong length) and were not recorded.
    pub diagnostics_rejected: u64,
    /// Diagnostics messages not recorded because the recorder was full (a controller running
    /// faster than the scenario's rate).
    pub diagnostics_unrecorded: u64,
    /// True when the run was stopped before its end (Ctrl-C, the controller process ended):
    /// the counters and the recording cover the part that ran.
    pub interrupted: bool,
    /// Largest age of the command applied at a physics step, counted from its arrival at the
    /// hardware side (up to about a controller period when commands arrive on time; the
    /// transport's latency before the arrival is not in it).
    pub max_command_age: Duration,
    /// Mean age of the command applied at a physics step, counted as for the largest.
    pub mean_command_age: Duration,
}

/// The hardware side: plant, bridge, reference publisher and recorder.
pub struct LiveHardware {
    scenario: Scenario,
    options: LiveOptions,
    plant: Plant,
    bridge: HardwareBridge,
    references: ReferencePublisher,
    diagnostics: DiagnosticsSubscription,
    // Kept alive: the reference publisher and the subscription belong to this node.
    _peer: Peer,
    reference: SineReference,
    layout: DiagnosticsLayout,
    log: RunLog,
    summary: LiveSummary,
    /// The command and cycle index of the last diagnostics recorded (for the effort rate
    /// between consecutive cycles).
    last_control: Vec<f64>,
    last_cycle: Option<f64>,
    max_command_rate: f64,
}

impl std::fmt::Debug for LiveHardware {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveHardware")
            .field("scenario", &self.scenario.name)
            .field("recorded", &self.log.len())
            .finish()
    }
}

/// Extra recording room beyond the nominal cycle count: a controller whose timer runs a little
/// fast over a long run, and the cycles between activation and the start of the clock.
fn log_capacity(cycles: u64) -> usize {
    (cycles + cycles / 10 + 200) as usize
}

impl LiveHardware {
    /// Builds the plant at the scenario's initial state and the DDS endpoints (joint states
    /// out, commands in, reference out, diagnostics in), and sizes the recorder for the run
    /// (the scenario's cycles plus a tenth plus 200, allocated now). Refuses a plant that
    /// cannot be built ([`LiveError::Sim`]) and endpoints that cannot be created
    /// ([`LiveError::Dds`]).
    pub fn new(scenario: Scenario, options: LiveOptions) -> Result<Self, LiveError> {
        let robot = scenario.robot.model.clone();
        let joints: Vec<String> = robot
            .chain()
            .joint_names()
            .iter()
            .map(|s| s.to_string())
            .collect();
        let plant = initial_plant(robot, &scenario)?;
        let config = &scenario.config;
        let mut bridge_config =
            HardwareBridgeConfig::new(&joints.iter().map(String::as_str).collect::<Vec<_>>());
        bridge_config.joint_states_topic = options.joint_states_topic.clone();
        bridge_config.command_topic = options.command_topic.clone();
        bridge_config.dds = options.dds.clone();
        let bridge = HardwareBridge::start(bridge_config)?;
        let target = options.node_config(&scenario).fully_qualified_name();
        let mut peer = Peer::start("rrbot_reference", &target, &options.dds)?;
        let references = peer.reference_publisher()?;
        let diagnostics = peer.diagnostics_subscription()?;
        let reference = SineReference::on_grid(
            scenario.sim.reference.clone(),
            std::time::Duration::from_nanos(scenario.period_ns()).as_secs_f64(),
            config.dt,
            config.spec.horizon,
        );
        let nu = config.nu();
        let layout = DiagnosticsLayout::new(config.nx(), nu);
        let log = RunLog::with_capacity(
            joints,
            config.nx(),
            layout.len(),
            reference.message_len(),
            log_capacity(scenario.cycles()),
        );
        Ok(Self {
            scenario,
            options,
            plant,
            bridge,
            references,
            diagnostics,
            _peer: peer,
            reference,
            layout,
            log,
            summary: LiveSummary::default(),
            last_control: vec![0.0; nu],
            last_cycle: None,
            max_command_rate: 0.0,
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The recorded cycles.
    pub fn log(&self) -> &RunLog {
        &self.log
    }

    /// The DDS domain in use.
    pub fn domain_id(&self) -> u16 {
        self.bridge.domain_id()
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    fn publish_state(&mut self, stamp: Duration) -> Result<(), LiveError> {
        self.bridge.publish_joint_state(
            stamp,
            self.plant.position(),
            self.plant.velocity(),
            self.plant.effort(),
        )?;
        Ok(())
    }

    /// Holds the plant at its initial state, publishing it every 10 ms, until the first
    /// effort command arrives; returns how long that took. Fails when `stop` is set
    /// ([`LiveError::Interrupted`]), when the connect timeout passes
    /// ([`LiveError::NoController`]) and on a failed publish ([`LiveError::Dds`]). Diagnostics
    /// received before the first command are discarded.
    pub fn wait_for_controller(&mut self, stop: &AtomicBool) -> Result<Duration, LiveError> {
        let start = Instant::now();
        while self.bridge.latest_command().is_none() {
            if stop.load(Ordering::Relaxed) {
                return Err(LiveError::Interrupted);
            }
            if start.elapsed() > self.options.connect_timeout {
                return Err(self.no_controller(start.elapsed(), false));
            }
            self.publish_state(Duration::ZERO)?;
            std::thread::sleep(Duration::from_millis(10));
        }
        // Diagnostics of the cycles before the clock starts belong to no time of the run.
        while self.diagnostics.next().is_some() {}
        Ok(start.elapsed())
    }

    fn no_controller(&self, waited: Duration, during_run: bool) -> LiveError {
        LiveError::NoController {
            topic: self.options.command_topic.clone(),
            waited,
            domain: self.bridge.domain_id(),
            during_run,
        }
    }

    /// Records one diagnostics message with the plant's state at `t_ns` (the physics time of
    /// the step it arrived in, the clock the joint states are stamped with).
    fn record(&mut self, diag: &[f64], t_ns: u64) {
        if diag.len() != self.layout.len() {
            self.summary.diagnostics_rejected += 1;
            return;
        }
        if !self.log.push(
            t_ns,
            diag,
            self.reference.last_message(),
            self.plant.position(),
            self.plant.velocity(),
            self.plant.effort(),
        ) {
            self.summary.diagnostics_unrecorded += 1;
            return;
        }
        let flag = |f: TailField| diag[self.layout.tail(f)] > 0.5;
        let s = &mut self.summary.run;
        s.cycles += 1;
        if flag(TailField::HoldFlag) {
            s.holds += 1;
        } else if flag(TailField::ApproximateFlag) {
            s.approximate += 1;
        } else if diag[DiagnosticsLayout::SOLVED] > 0.5 {
            s.optimal += 1;
        }
        s.deadline_misses += flag(TailField::DeadlineMissed) as u64;
        // The effort rate the drive sees: the commands of consecutive cycles, one controller
        // period apart. (Not from the commands as applied here: a stall of this process
        // coalesces several commands into one, and not between log entries, whose arrival
        // stamps jitter.)
        let cycle = diag[self.layout.tail(TailField::CycleIndex)];
        let control = &diag[self.layout.control()];
        if self.last_cycle == Some(cycle - 1.0) {
            let period = self.scenario.period_ns() as f64 * 1e-9;
            for (a, b) in self.last_control.iter().zip(control) {
                self.max_command_rate = self.max_command_rate.max((b - a).abs() / period);
            }
        }
        self.last_cycle = Some(cycle);
        self.last_control.copy_from_slice(control);
    }

    /// Runs the scenario for its duration, paced to the wall clock at the physics rate, until
    /// done or `stop` is set (then [`LiveSummary::interrupted`] says so and the summary covers
    /// what ran), then waits 50 ms for the last diagnostics. Call
    /// [`wait_for_controller`](Self::wait_for_controller) first: without a command yet, or
    /// when the last one is older than the connect timeout, it fails
    /// ([`LiveError::NoController`]); a failed publish is [`LiveError::Dds`] and a physics
    /// step that fails [`LiveError::Sim`]. Takes the scenario's `sim.duration` of wall clock.
    pub fn run(
        &mut self,
        stop: &AtomicBool,
        progress: Option<&Arc<Progress>>,
    ) -> Result<LiveSummary, LiveError> {
        let h_ns = self.scenario.physics_step_ns();
        let per_cycle = self.scenario.physics_steps_per_cycle().max(1);
        let total_steps = self.scenario.cycles() * per_cycle;
        let every = self.options.joint_state_every.max(1);
        let (mut age_sum, mut age_count) = (Duration::ZERO, 0u32);
        let start = Instant::now();
        self.summary.run.realtime = true;
        let mut steps_run = 0;
        for i in 0..total_steps {
            if stop.load(Ordering::Relaxed) {
                self.summary.interrupted = true;
                break;
            }
            let scheduled = start + Duration::from_nanos(i * h_ns);
            let now = Instant::now();
            if now < scheduled {
                std::thread::sleep(scheduled - now);
            }
            let late = Instant::now().saturating_duration_since(scheduled);
            let s = &mut self.summary.run;
            s.max_wake_latency = s.max_wake_latency.max(late);
            let t_ns = i * h_ns;

            if i % per_cycle == 0 {
                let message = self.reference.message(t_ns as f64 * 1e-9);
                self.references.publish(message)?;
                if let Some(p) = progress {
                    p.set(i / per_cycle);
                }
            }
            let age = match self.bridge.latest_command() {
                Some(cmd) => {
                    self.plant.set_effort(cmd.values).map_err(SimError::from)?;
                    cmd.age
                }
                // Only before `wait_for_controller`: the bridge keeps its newest command.
                None => return Err(self.no_controller(start.elapsed(), true)),
            };
            if age > self.options.connect_timeout {
                return Err(self.no_controller(age, true));
            }
            self.summary.max_command_age = self.summary.max_command_age.max(age);
            age_sum += age;
            age_count = age_count.saturating_add(1);
            if i % every == 0 {
                self.publish_state(Duration::from_nanos(t_ns))?;
            }
            while let Some(diag) = self.diagnostics.next() {
                self.record(&diag, t_ns);
            }
            self.plant.advance().map_err(SimError::from)?;
            steps_run = i + 1;
            for q in self.plant.position() {
                let s = &mut self.summary.run;
                s.max_abs_position = s.max_abs_position.max(q.abs());
            }
            if Instant::now() > scheduled + Duration::from_nanos(h_ns) {
                self.summary.run.loop_overruns += 1;
            }
        }
        // The last cycles' diagnostics may still be on the way; the plant is at its final time.
        let end_ns = steps_run * h_ns;
        let drain_until = Instant::now() + Duration::from_millis(50);
        while Instant::now() < drain_until {
            match self.diagnostics.next() {
                Some(diag) => self.record(&diag, end_ns),
                None => std::thread::sleep(Duration::from_millis(2)),
            }
        }
        let s = &mut self.summary;
        s.run.wall_time = start.elapsed();
        s.run.sim_time = end_ns as f64 * 1e-9;
        s.mean_command_age = age_sum.checked_div(age_count).unwrap_or_default();
        Ok(self.summary())
    }

    /// The counters so far, with the aligned RMS over the recording
    /// ([`aligned_position_rms`]): `O(cycles · joints)`.
    pub fn summary(&self) -> LiveSummary {
        let mut s = self.summary;
        let bridge = self.bridge.stats();
        s.commands_received = bridge.commands_received;
        s.commands_rejected = bridge.commands_rejected;
        s.joint_states_published = bridge.joint_states_published;
        s.run.saturations = self.plant.saturations();
        s.run.stop_hits = self.plant.stop_hits();
        s.run.all_finite = self.log.all_finite();
        s.run.aligned_position_rms = aligned_position_rms(&self.log, &self.reference);
        s.run.max_effort_rate = self.max_command_rate;
        s
    }
}
