//! The real-time thread: the controller's `update()` at a fixed rate, fed by wait-free buffers.
//!
//! ```text
//!  DDS in thread ──StateSlot (triple buffer)──► RT thread ──CommandSlot (triple buffer)──► DDS out thread
//!  /joint_states                                 update()                                   command topic
//!  ~/reference ──ReferenceWriter──────────────►  (controller)  ──DiagnosticsStream (ring)──► ~/diagnostics
//!  parameter services ──ParameterHandle───────►                ──stats (triple buffer)────► MpcNode::stats
//! ```
//!
//! Per tick the thread reads the newest joint state, decides from its age whether it may
//! control, runs one `update()` (or not), writes the command slot and wakes the publishing
//! thread (`Thread::unpark`: an atomic and at most a futex wake, never a lock). It never logs,
//! never allocates (with a solver whose solve allocates nothing: not Clarabel, nor OSQP with
//! `polish`) and never takes a lock a DDS thread can hold while active; what it has to
//! say goes through atomics (read with [`LoopMonitor`] and
//! [`MpcNode::stats`](crate::MpcNode::stats)) that the publishing thread turns into log lines.
//! The only exceptions are lifecycle transitions (activation, re-activation after a stale
//! period under [`StalePolicy::PublishZero`], and the [`LoopTransition`]s), which are not
//! control cycles.

use crate::config::StalePolicy;
use mpc_controller::{ControllerStats, LifecycleState, LoanedInterfaces, MpcController};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::Thread;
use std::time::{Duration, Instant};
use triple_buffer::{Input, Output};

/// What the node is doing, as seen from outside.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeStatus {
    /// Configured; no fresh joint state since start (or since an `activate` transition), so
    /// not controlling (nothing published).
    WaitingForJointStates,
    /// Controlling: a command is published every cycle.
    Active,
    /// Joint states are older than the timeout: not controlling (see [`StalePolicy`]).
    Stale,
    /// A fresh joint state arrived but the controller refused to activate on it (e.g. the
    /// state violates a hard bound); retried once per second. Nothing is published.
    ActivationFailed,
    /// The node was shut down.
    Stopped,
    /// Deactivated through the lifecycle services (`~/change_state`): configured, not
    /// controlling, nothing published (the effort controller holds the last command).
    Inactive,
    /// Cleaned up through the lifecycle services: the controller is unconfigured (every
    /// parameter settable), nothing published.
    Unconfigured,
    /// Shut down through the lifecycle services (`shutdown` transition): the controller is
    /// finalized; the node does nothing more until it is stopped.
    Finalized,
}

impl NodeStatus {
    fn code(self) -> u8 {
        self as u8
    }

    fn from_code(c: u8) -> Self {
        match c {
            0 => Self::WaitingForJointStates,
            1 => Self::Active,
            2 => Self::Stale,
            3 => Self::ActivationFailed,
            5 => Self::Inactive,
            6 => Self::Unconfigured,
            7 => Self::Finalized,
            _ => Self::Stopped,
        }
    }
}

/// The newest joint state, in the model's order.
#[derive(Debug, Clone)]
pub(crate) struct StateSlot {
    /// Messages accepted so far (0 = none yet).
    pub(crate) seq: u64,
    /// When the message arrived (steady clock).
    pub(crate) received: Option<Instant>,
    /// `[q₁, q̇₁, …]`, nx values.
    pub(crate) x: Vec<f64>,
}

impl StateSlot {
    pub(crate) fn new(nx: usize) -> Self {
        Self {
            seq: 0,
            received: None,
            x: vec![0.0; nx],
        }
    }
}

/// The command of one tick.
#[derive(Debug, Clone)]
pub(crate) struct CommandSlot {
    /// Tick counter of the RT loop.
    pub(crate) tick: u64,
    /// Whether this command is to be published.
    pub(crate) publish: bool,
    /// Efforts, nu values.
    pub(crate) values: Vec<f64>,
}

/// Counters and state shared between the threads (all lock-free).
#[derive(Debug)]
pub(crate) struct Shared {
    pub(crate) status: AtomicU8,
    pub(crate) stop: AtomicBool,
    pub(crate) ticks: AtomicU64,
    pub(crate) stale_events: AtomicU64,
    pub(crate) overruns: AtomicU64,
    pub(crate) update_errors: AtomicU64,
    pub(crate) activations: AtomicU64,
    pub(crate) joint_states_received: AtomicU64,
    pub(crate) joint_states_rejected: AtomicU64,
    pub(crate) references_accepted: AtomicU64,
    pub(crate) references_rejected: AtomicU64,
    pub(crate) trajectories_accepted: AtomicU64,
    pub(crate) trajectories_rejected: AtomicU64,
    pub(crate) poses_accepted: AtomicU64,
    pub(crate) poses_rejected: AtomicU64,
    pub(crate) parameter_sets_accepted: AtomicU64,
    pub(crate) parameter_sets_refused: AtomicU64,
    pub(crate) commands_published: AtomicU64,
    pub(crate) diagnostics_published: AtomicU64,
    pub(crate) diagnostics_dropped: AtomicU64,
    pub(crate) publish_errors: AtomicU64,
    /// A lifecycle transition asked of the loop ([`LoopTransition::code`], 0 = none), taken
    /// between two ticks.
    pub(crate) lifecycle_request: AtomicU8,
    /// Why the last activation failed (written with `try_lock` by the RT thread, so it never
    /// waits; read by the publishing thread for the log).
    pub(crate) activation_error: Mutex<Option<String>>,
}

impl Shared {
    pub(crate) fn new() -> Self {
        Self {
            status: AtomicU8::new(NodeStatus::WaitingForJointStates.code()),
            stop: AtomicBool::new(false),
            ticks: AtomicU64::new(0),
            stale_events: AtomicU64::new(0),
            overruns: AtomicU64::new(0),
            update_errors: AtomicU64::new(0),
            activations: AtomicU64::new(0),
            joint_states_received: AtomicU64::new(0),
            joint_states_rejected: AtomicU64::new(0),
            references_accepted: AtomicU64::new(0),
            references_rejected: AtomicU64::new(0),
            trajectories_accepted: AtomicU64::new(0),
            trajectories_rejected: AtomicU64::new(0),
            poses_accepted: AtomicU64::new(0),
            poses_rejected: AtomicU64::new(0),
            parameter_sets_accepted: AtomicU64::new(0),
            parameter_sets_refused: AtomicU64::new(0),
            commands_published: AtomicU64::new(0),
            diagnostics_published: AtomicU64::new(0),
            diagnostics_dropped: AtomicU64::new(0),
            publish_errors: AtomicU64::new(0),
            lifecycle_request: AtomicU8::new(0),
            activation_error: Mutex::new(None),
        }
    }

    pub(crate) fn status(&self) -> NodeStatus {
        NodeStatus::from_code(self.status.load(Ordering::Acquire))
    }

    fn set_status(&self, s: NodeStatus) {
        self.status.store(s.code(), Ordering::Release);
    }

    pub(crate) fn bump(counter: &AtomicU64) {
        counter.fetch_add(1, Ordering::Relaxed);
    }
}

/// A lifecycle transition of the control loop (ROS 2's managed-node transitions, see
/// [`crate::lifecycle`]), asked through a [`LifecycleClient`] and taken by the loop between
/// two ticks (a transition is not a control cycle: configure allocates).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopTransition {
    /// Unconfigured → inactive: the controller's `on_configure` (with the node's joints).
    Configure,
    /// Inactive → unconfigured: `on_cleanup`.
    Cleanup,
    /// Inactive → active: the controller activates on the next fresh joint state.
    Activate,
    /// Active → inactive: `on_deactivate`; nothing more is published.
    Deactivate,
    /// Any → finalized: `on_shutdown`.
    Shutdown,
}

impl LoopTransition {
    fn code(self) -> u8 {
        match self {
            Self::Configure => 1,
            Self::Cleanup => 2,
            Self::Activate => 3,
            Self::Deactivate => 4,
            Self::Shutdown => 5,
        }
    }

    fn from_code(c: u8) -> Option<Self> {
        Some(match c {
            1 => Self::Configure,
            2 => Self::Cleanup,
            3 => Self::Activate,
            4 => Self::Deactivate,
            5 => Self::Shutdown,
            _ => return None,
        })
    }
}

/// Asks the control loop for lifecycle transitions and waits for the outcome; the non-real-time
/// end ([`ControlLoop::lifecycle_client`]). One caller at a time.
pub struct LifecycleClient {
    shared: Arc<Shared>,
    replies: std::sync::mpsc::Receiver<Result<(), String>>,
}

impl std::fmt::Debug for LifecycleClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LifecycleClient").finish()
    }
}

impl LifecycleClient {
    /// Asks for `t` and waits up to `timeout` for the loop to take it (it does so before its
    /// next tick); `Err` is the reason it was refused (a transition not available from the
    /// node's status, the controller's refusal, a configure with other joints) or that the
    /// loop did not answer (it is not running). Blocks the caller; not for the real-time
    /// thread.
    pub fn request(&self, t: LoopTransition, timeout: std::time::Duration) -> Result<(), String> {
        while self.replies.try_recv().is_ok() {} // a late answer to an earlier request
        self.shared
            .lifecycle_request
            .store(t.code(), Ordering::Release);
        match self.replies.recv_timeout(timeout) {
            Ok(r) => r,
            Err(_) => {
                let _ = self.shared.lifecycle_request.compare_exchange(
                    t.code(),
                    0,
                    Ordering::AcqRel,
                    Ordering::Relaxed,
                );
                Err(format!(
                    "the control loop did not take the transition within {timeout:?} (is it running?)"
                ))
            }
        }
    }
}

/// How long to wait before retrying a refused activation.
const ACTIVATION_RETRY: Duration = Duration::from_secs(1);

/// Timing and staleness settings of a [`ControlLoop`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopSettings {
    /// Tick period (the controller's expected period).
    pub period: Duration,
    /// A state older than this is stale.
    pub stale_timeout: Duration,
    /// What to do while stale.
    pub policy: StalePolicy,
}

/// Writes joint states (in the model's order) for the loop; the non-real-time end.
pub struct StateWriter {
    input: Input<StateSlot>,
    seq: u64,
}

impl std::fmt::Debug for StateWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StateWriter")
            .field("seq", &self.seq)
            .finish()
    }
}

impl StateWriter {
    /// The slot to fill (nx values, all of them: it holds an older state), then
    /// [`publish`](Self::publish) it. Wait-free, no allocation.
    pub fn state_mut(&mut self) -> &mut [f64] {
        &mut self.input.input_buffer_mut().x
    }

    /// Publishes the filled slot, stamped `received` (when the measurement arrived; the loop
    /// judges staleness from it). Wait-free, no allocation.
    pub fn publish(&mut self, received: Instant) {
        self.seq += 1;
        let slot = self.input.input_buffer_mut();
        slot.seq = self.seq;
        slot.received = Some(received);
        self.input.publish();
    }

    /// Copies `x` (nx values) and publishes it, stamped now. Panics if `x` is not nx values
    /// long.
    pub fn write(&mut self, x: &[f64]) {
        self.state_mut().copy_from_slice(x);
        self.publish(Instant::now());
    }
}

/// The command of one tick, as read by [`CommandReader::read_new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickCommand<'a> {
    /// Tick counter of the loop.
    pub tick: u64,
    /// Whether to send it to the actuators (false while waiting or stale under
    /// [`StalePolicy::StopPublishing`]).
    pub publish: bool,
    /// Efforts, nu values.
    pub values: &'a [f64],
}

/// Reads the newest command of the loop; the non-real-time end.
pub struct CommandReader {
    output: Output<CommandSlot>,
}

impl std::fmt::Debug for CommandReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CommandReader").finish()
    }
}

impl CommandReader {
    /// The newest tick's command if a tick ran since the last call (older ticks' commands
    /// are skipped). Wait-free, no allocation.
    pub fn read_new(&mut self) -> Option<TickCommand<'_>> {
        if !self.output.update() {
            return None;
        }
        let s = self.output.output_buffer();
        Some(TickCommand {
            tick: s.tick,
            publish: s.publish,
            values: &s.values,
        })
    }
}

/// Status and counters of a running [`ControlLoop`], readable from any thread.
pub struct LoopMonitor {
    pub(crate) shared: Arc<Shared>,
    pub(crate) stats: Mutex<Output<ControllerStats>>,
}

impl std::fmt::Debug for LoopMonitor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LoopMonitor")
            .field("status", &self.status())
            .finish()
    }
}

impl LoopMonitor {
    /// What the loop is doing.
    pub fn status(&self) -> NodeStatus {
        self.shared.status()
    }

    /// Ticks run.
    pub fn ticks(&self) -> u64 {
        self.shared.ticks.load(Ordering::Relaxed)
    }

    /// The controller's counters as of the last tick. Takes the monitor's own lock (never the
    /// loop's), no allocation.
    pub fn controller_stats(&self) -> ControllerStats {
        let mut rx = self.stats.lock().unwrap_or_else(|p| p.into_inner());
        rx.update();
        *rx.output_buffer()
    }

    /// Cycles whose diagnostics the [`DiagnosticsStream`] had no room for.
    pub fn diagnostics_dropped(&self) -> u64 {
        self.shared.diagnostics_dropped.load(Ordering::Relaxed)
    }

    /// Asks [`ControlLoop::run`] to return after the current tick.
    pub fn request_stop(&self) {
        self.shared.stop.store(true, Ordering::Release);
    }
}

/// The real-time control loop without DDS: ticks at a fixed period, reads the newest state
/// from a [`StateWriter`], runs the controller (activating it on the first fresh state) and
/// hands each tick's command to a [`CommandReader`]. The node wires DDS to both ends; a test
/// or another transport can drive it directly.
pub struct ControlLoop {
    controller: MpcController,
    settings: LoopSettings,
    state_rx: Output<StateSlot>,
    command_tx: Input<CommandSlot>,
    stats_tx: Input<ControllerStats>,
    shared: Arc<Shared>,
    notify: Option<Thread>,
    command: Vec<f64>,
    zeros: Vec<f64>,
    start: Instant,
    tick: u64,
    last_activation_attempt: Option<Instant>,
    /// Every cycle's diagnostics to the publisher, when a stream was asked for.
    diagnostics_tx: Option<rtrb::Producer<f64>>,
    /// The longest diagnostics array for the model's sizes (with the estimator's block).
    diagnostics_len: usize,
    /// Where lifecycle outcomes go, when a [`LifecycleClient`] was asked for.
    lifecycle_tx: Option<std::sync::mpsc::SyncSender<Result<(), String>>>,
    /// The joints the loop's buffers were sized for (a reconfigure must keep them).
    joints: Vec<String>,
    /// Set by a lifecycle transition: the schedule restarts after it (not an overrun).
    transitioned: bool,
}

/// Every control cycle's diagnostics array, in order, from the real-time thread to one
/// reader (the `~/diagnostics` publisher): a wait-free ring of whole arrays. Unlike the
/// controller's latest-value [`DiagnosticsReader`](mpc_controller::DiagnosticsReader), a
/// reader that is late (a DDS publish that took a while) catches up instead of skipping
/// cycles; only when the ring is full does the real-time thread drop a cycle, and counts it
/// ([`NodeStats::diagnostics_dropped`](crate::NodeStats::diagnostics_dropped)).
pub struct DiagnosticsStream {
    rx: rtrb::Consumer<f64>,
    len: usize,
    scratch: Vec<f64>,
}

impl std::fmt::Debug for DiagnosticsStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DiagnosticsStream")
            .field("array_len", &self.len)
            .field("queued_values", &self.rx.slots())
            .finish()
    }
}

impl DiagnosticsStream {
    /// The longest array the stream holds: the diagnostics layout with the estimator's
    /// block for the model's sizes (an array without it is shorter).
    pub fn array_len(&self) -> usize {
        self.len
    }

    /// Calls `f` with each cycle's array not read yet, oldest first; returns how many.
    /// Wait-free towards the real-time thread, no allocation, `O(arrays · array_len)`.
    pub fn drain(&mut self, mut f: impl FnMut(&[f64])) -> usize {
        let mut n = 0;
        while let Ok(&len) = self.rx.peek() {
            // The writer commits a record whole, so its length is followed by its values.
            let Ok(chunk) = self.rx.read_chunk(1 + len as usize) else {
                break;
            };
            let (a, b) = chunk.as_slices();
            if b.is_empty() {
                f(&a[1..]);
            } else if a.len() == 1 {
                f(b);
            } else {
                // The array wraps around the end of the ring.
                self.scratch.clear();
                self.scratch.extend_from_slice(&a[1..]);
                self.scratch.extend_from_slice(b);
                f(&self.scratch);
            }
            chunk.commit_all();
            n += 1;
        }
        n
    }
}

impl std::fmt::Debug for ControlLoop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ControlLoop")
            .field("settings", &self.settings)
            .field("tick", &self.tick)
            .finish()
    }
}

impl ControlLoop {
    /// A loop for a configured (inactive) controller; allocates every buffer now. The loop
    /// ticks at `settings.period`: set the controller's expected period to it
    /// (`MpcController::set_expected_period`). Refuses ([`NodeError::Config`](crate::NodeError))
    /// a controller that is not configured (field `controller`) and a zero period or stale
    /// timeout (field `period`).
    pub fn new(
        controller: MpcController,
        settings: LoopSettings,
    ) -> Result<(Self, StateWriter, CommandReader, LoopMonitor), crate::NodeError> {
        Self::with_shared(controller, settings, Arc::new(Shared::new()))
    }

    pub(crate) fn with_shared(
        controller: MpcController,
        settings: LoopSettings,
        shared: Arc<Shared>,
    ) -> Result<(Self, StateWriter, CommandReader, LoopMonitor), crate::NodeError> {
        let Some(cfg) = controller.config() else {
            return Err(crate::NodeError::Config {
                field: "controller",
                reason: format!(
                    "must be configured (inactive), it is {}",
                    controller.state()
                ),
            });
        };
        if settings.period.is_zero() || settings.stale_timeout.is_zero() {
            return Err(crate::NodeError::Config {
                field: "period",
                reason: "period and stale timeout must be > 0".into(),
            });
        }
        let (nx, nu) = (cfg.nx(), cfg.nu());
        let joints = cfg.joints.clone();
        let (state_tx, state_rx) = triple_buffer::triple_buffer(&StateSlot::new(nx));
        let (command_tx, command_rx) = triple_buffer::triple_buffer(&CommandSlot {
            tick: 0,
            publish: false,
            values: vec![0.0; nu],
        });
        let (stats_tx, stats_rx) = triple_buffer::triple_buffer(&ControllerStats::default());
        let lp = Self {
            controller,
            settings,
            state_rx,
            command_tx,
            stats_tx,
            shared: shared.clone(),
            notify: None,
            command: vec![0.0; nu],
            zeros: vec![0.0; nu],
            start: Instant::now(),
            tick: 0,
            last_activation_attempt: None,
            diagnostics_tx: None,
            diagnostics_len: mpc_diagnostics::DiagnosticsLayout::with_estimate(nx, nu).len(),
            lifecycle_tx: None,
            joints,
            transitioned: false,
        };
        Ok((
            lp,
            StateWriter {
                input: state_tx,
                seq: 0,
            },
            CommandReader { output: command_rx },
            LoopMonitor {
                shared,
                stats: Mutex::new(stats_rx),
            },
        ))
    }

    /// The wall-clock time of the loop's time zero (the `time` its `update()` calls count
    /// from): a ROS stamp `s` is the loop time `s − clock_origin()`.
    pub fn clock_origin(&self) -> std::time::SystemTime {
        std::time::SystemTime::now() - self.start.elapsed()
    }

    /// A stream of every cycle's diagnostics, with room for `cycles` arrays of the longest
    /// layout for this model's sizes (the one with the estimator's block; allocated now), so
    /// that a configuration with or without an estimator — also one reconfigured through the
    /// lifecycle — streams every cycle. Asking again replaces the previous stream.
    pub fn diagnostics_stream(&mut self, cycles: usize) -> DiagnosticsStream {
        let len = self.diagnostics_len;
        let (tx, rx) = rtrb::RingBuffer::new((1 + len) * cycles.max(1));
        self.diagnostics_tx = Some(tx);
        DiagnosticsStream {
            rx,
            len,
            scratch: Vec::with_capacity(len),
        }
    }

    /// Copies this cycle's diagnostics into the stream, or counts a drop when it is full.
    fn stream_diagnostics(&mut self) {
        let (Some(tx), Some(d)) = (self.diagnostics_tx.as_mut(), self.controller.diagnostics())
        else {
            return;
        };
        // A record is the array's length, then the array: the layout depends on the
        // configuration (the estimator's block), which a lifecycle reconfigure may change.
        let d = d.as_slice();
        match tx.write_chunk(1 + d.len()) {
            Ok(mut chunk) if d.len() <= self.diagnostics_len => {
                let (a, b) = chunk.as_mut_slices();
                let record = std::iter::once(d.len() as f64).chain(d.iter().copied());
                for (slot, v) in a.iter_mut().chain(b.iter_mut()).zip(record) {
                    *slot = v;
                }
                chunk.commit_all();
            }
            // Full (the reader is far behind): drop (an uncommitted chunk is discarded) and
            // count.
            _ => Shared::bump(&self.shared.diagnostics_dropped),
        }
    }

    /// The requesting end of the loop's lifecycle transitions (asking again replaces it).
    pub fn lifecycle_client(&mut self) -> LifecycleClient {
        let (tx, rx) = std::sync::mpsc::sync_channel(1);
        self.lifecycle_tx = Some(tx);
        LifecycleClient {
            shared: self.shared.clone(),
            replies: rx,
        }
    }

    /// Takes a lifecycle transition (between ticks; may allocate: configure builds the solver).
    #[cold]
    fn transition(&mut self, t: LoopTransition) {
        let result = self.take_transition(t);
        self.transitioned = true;
        if let Some(tx) = &self.lifecycle_tx {
            let _ = tx.try_send(result);
        }
    }

    fn take_transition(&mut self, t: LoopTransition) -> Result<(), String> {
        use NodeStatus as N;
        let status = self.shared.status();
        let lifecycle_active = matches!(
            status,
            N::WaitingForJointStates | N::Active | N::Stale | N::ActivationFailed
        );
        let refuse = |what: &str| Err(format!("cannot {what}: the node is {status:?}"));
        let c = &mut self.controller;
        match t {
            LoopTransition::Deactivate if lifecycle_active => {
                if c.state() == LifecycleState::Active {
                    c.on_deactivate().map_err(|e| e.to_string())?;
                }
                self.shared.set_status(N::Inactive);
            }
            LoopTransition::Activate if status == N::Inactive => {
                self.last_activation_attempt = None;
                self.shared.set_status(N::WaitingForJointStates);
            }
            LoopTransition::Cleanup if status == N::Inactive => {
                c.on_cleanup().map_err(|e| e.to_string())?;
                self.shared.set_status(N::Unconfigured);
            }
            LoopTransition::Configure if status == N::Unconfigured => {
                c.on_configure().map_err(|e| e.to_string())?;
                let cfg = c.config().expect("configured");
                if cfg.joints != self.joints {
                    let reason = format!(
                        "joints {:?}: this node was started for joints {:?} (its buffers are \
                         sized for them); changing the joints needs a restart",
                        cfg.joints, self.joints
                    );
                    let _ = c.on_cleanup();
                    return Err(reason);
                }
                self.shared.set_status(N::Inactive);
            }
            LoopTransition::Shutdown if status != N::Finalized && status != N::Stopped => {
                if c.state() != LifecycleState::Finalized {
                    c.on_shutdown().map_err(|e| e.to_string())?;
                }
                self.shared.set_status(N::Finalized);
            }
            LoopTransition::Deactivate => return refuse("deactivate"),
            LoopTransition::Activate => return refuse("activate"),
            LoopTransition::Cleanup => return refuse("clean up"),
            LoopTransition::Configure => return refuse("configure"),
            LoopTransition::Shutdown => return refuse("shut down"),
        }
        Ok(())
    }

    /// Wakes `thread` (with `unpark`) after every tick: the consumer of the commands.
    pub fn notify(&mut self, thread: Thread) {
        self.notify = Some(thread);
    }

    /// The controller (for inspection between ticks).
    pub fn controller(&self) -> &MpcController {
        &self.controller
    }

    /// One tick at `now`: takes a pending lifecycle transition, then runs `update()` on the
    /// newest state when it is fresh (activating the controller first when it is not active
    /// yet), and hands the command over. Allocation-free and lock-free while active, with a
    /// solver whose solve allocates nothing (`tests/rt_alloc.rs` counts this thread's heap
    /// operations); a transition or an activation may allocate. Costs one `update()`.
    pub fn tick(&mut self, now: Instant) {
        // One atomic load per tick; a transition is taken before the cycle, never during it.
        if self.shared.lifecycle_request.load(Ordering::Acquire) != 0 {
            let code = self.shared.lifecycle_request.swap(0, Ordering::AcqRel);
            if let Some(t) = LoopTransition::from_code(code) {
                self.transition(t);
            }
        }
        self.state_rx.update();
        let slot = self.state_rx.output_buffer();
        let fresh = slot
            .received
            .is_some_and(|t| now.saturating_duration_since(t) <= self.settings.stale_timeout);
        let status = self.shared.status();
        let policy = self.settings.policy;
        let mut publish = false;
        if fresh {
            let ready = match status {
                NodeStatus::Active => true,
                NodeStatus::Stale if policy == StalePolicy::StopPublishing => {
                    // The effort controller held our last command: it is u₋₁ as it is.
                    self.shared.set_status(NodeStatus::Active);
                    true
                }
                NodeStatus::Stale => {
                    // Zero effort was applied: restart from the current state with u₋₁ = 0.
                    let _ = self.controller.on_deactivate();
                    self.activate(now, true)
                }
                NodeStatus::WaitingForJointStates | NodeStatus::ActivationFailed => {
                    self.activate(now, false)
                }
                NodeStatus::Stopped
                | NodeStatus::Inactive
                | NodeStatus::Unconfigured
                | NodeStatus::Finalized => false,
            };
            if ready {
                let slot = self.state_rx.output_buffer();
                let io = LoanedInterfaces {
                    state: &slot.x,
                    command: &mut self.command,
                };
                let time = now.saturating_duration_since(self.start);
                if self
                    .controller
                    .try_update(time, self.settings.period, io)
                    .is_err()
                {
                    // Bad state data still yields a safe (hold) command; count it.
                    Shared::bump(&self.shared.update_errors);
                }
                self.stream_diagnostics();
                publish = true;
            }
        } else if status == NodeStatus::Active {
            self.shared.set_status(NodeStatus::Stale);
            Shared::bump(&self.shared.stale_events);
        }
        if self.shared.status() == NodeStatus::Stale && policy == StalePolicy::PublishZero {
            self.command.copy_from_slice(&self.zeros);
            publish = true;
        }

        let out = self.command_tx.input_buffer_mut();
        out.tick = self.tick;
        out.publish = publish;
        out.values.copy_from_slice(&self.command);
        self.command_tx.publish();
        *self.stats_tx.input_buffer_mut() = self.controller.stats();
        self.stats_tx.publish();
        self.tick += 1;
        self.shared.ticks.store(self.tick, Ordering::Relaxed);
        if let Some(t) = &self.notify {
            t.unpark();
        }
    }

    /// Activates on the newest state (a lifecycle transition, not a control cycle). `zero_u`:
    /// start from `u₋₁ = 0` explicitly (after zero effort was applied).
    fn activate(&mut self, now: Instant, zero_u: bool) -> bool {
        if self.shared.status() == NodeStatus::ActivationFailed
            && self
                .last_activation_attempt
                .is_some_and(|t| now.saturating_duration_since(t) < ACTIVATION_RETRY)
        {
            return false;
        }
        self.last_activation_attempt = Some(now);
        let slot = self.state_rx.output_buffer();
        let u = zero_u.then_some(self.zeros.as_slice());
        match self.controller.on_activate(&slot.x, u) {
            Ok(()) => {
                self.command.copy_from_slice(&self.zeros);
                Shared::bump(&self.shared.activations);
                self.shared.set_status(NodeStatus::Active);
                true
            }
            Err(e) => {
                if let Ok(mut g) = self.shared.activation_error.try_lock() {
                    *g = Some(e.to_string());
                }
                self.shared.set_status(NodeStatus::ActivationFailed);
                false
            }
        }
    }

    /// Runs ticks at the period until [`LoopMonitor::request_stop`]; returns the controller,
    /// deactivated. A tick due more than a period ago is counted as an overrun and the
    /// schedule restarts from now (no burst of catch-up ticks). Call it on the real-time
    /// thread.
    pub fn run(mut self) -> MpcController {
        let period = self.settings.period;
        let mut next = Instant::now();
        while !self.shared.stop.load(Ordering::Acquire) {
            next += period;
            let now = Instant::now();
            if now > next + period {
                // More than a whole period late: count it and restart the schedule from now
                // rather than firing a burst of catch-up cycles.
                Shared::bump(&self.shared.overruns);
                next = now;
            } else if next > now {
                std::thread::sleep(next - now);
            }
            self.tick(Instant::now());
            if std::mem::take(&mut self.transitioned) {
                // A transition (configure builds a solver) took what it took: not an overrun.
                next = Instant::now();
            }
        }
        if self.controller.state() == LifecycleState::Active {
            let _ = self.controller.on_deactivate();
        }
        self.shared.set_status(NodeStatus::Stopped);
        if let Some(t) = &self.notify {
            t.unpark();
        }
        self.controller
    }
}
