//! The real-time thread: the controller's `update()` at a fixed rate, fed by wait-free buffers.
//!
//! ```text
//!  DDS in thread ──StateSlot (triple buffer)──► RT thread ──CommandSlot (triple buffer)──► DDS out thread
//!  /joint_states                                 update()                                   command topic
//!  ~/reference ──ReferenceWriter──────────────►  (controller)  ──DiagnosticsReader────────► ~/diagnostics
//!  parameter services ──ParameterHandle───────►                ──stats (triple buffer)────► NodeHandle::stats
//! ```
//!
//! Per tick the thread reads the newest joint state, decides from its age whether it may
//! control, runs one `update()` (or not), writes the command slot and wakes the publishing
//! thread (`Thread::unpark`: an atomic and at most a futex wake, never a lock). It never logs,
//! never allocates and never takes a lock a DDS thread can hold while active; what it has to
//! say goes through atomics ([`Shared`]) that the publishing thread turns into log lines.
//! The only exceptions are lifecycle transitions (activation, and re-activation after a stale
//! period under [`StalePolicy::PublishZero`]), which are not control cycles.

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
    /// Configured; no joint state received yet, so not controlling (nothing published).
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
    pub(crate) parameter_sets_accepted: AtomicU64,
    pub(crate) parameter_sets_refused: AtomicU64,
    pub(crate) commands_published: AtomicU64,
    pub(crate) diagnostics_published: AtomicU64,
    pub(crate) publish_errors: AtomicU64,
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
            parameter_sets_accepted: AtomicU64::new(0),
            parameter_sets_refused: AtomicU64::new(0),
            commands_published: AtomicU64::new(0),
            diagnostics_published: AtomicU64::new(0),
            publish_errors: AtomicU64::new(0),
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

/// How long to wait before retrying a refused activation.
const ACTIVATION_RETRY: Duration = Duration::from_secs(1);

/// The real-time loop. Built on the calling thread, then moved into its own thread.
pub(crate) struct RtLoop {
    pub(crate) controller: MpcController,
    pub(crate) period: Duration,
    pub(crate) stale_timeout: Duration,
    pub(crate) policy: StalePolicy,
    pub(crate) state_rx: Output<StateSlot>,
    pub(crate) command_tx: Input<CommandSlot>,
    pub(crate) stats_tx: Input<ControllerStats>,
    pub(crate) shared: Arc<Shared>,
    pub(crate) notify: Thread,
    pub(crate) command: Vec<f64>,
    pub(crate) zeros: Vec<f64>,
    pub(crate) start: Instant,
    pub(crate) tick: u64,
    pub(crate) last_activation_attempt: Option<Instant>,
}

impl RtLoop {
    /// One tick at `now`. Allocation-free while active (the counting-allocator test drives this).
    pub(crate) fn tick(&mut self, now: Instant) {
        self.state_rx.update();
        let slot = self.state_rx.output_buffer();
        let fresh = slot
            .received
            .is_some_and(|t| now.saturating_duration_since(t) <= self.stale_timeout);
        let status = self.shared.status();
        let mut publish = false;
        if fresh {
            let ready = match status {
                NodeStatus::Active => true,
                NodeStatus::Stale if self.policy == StalePolicy::StopPublishing => {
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
                NodeStatus::Stopped => false,
            };
            if ready {
                let slot = self.state_rx.output_buffer();
                let io = LoanedInterfaces {
                    state: &slot.x,
                    command: &mut self.command,
                };
                let time = now.saturating_duration_since(self.start);
                if self.controller.try_update(time, self.period, io).is_err() {
                    // Bad state data still yields a safe (hold) command; count it.
                    Shared::bump(&self.shared.update_errors);
                }
                publish = true;
            }
        } else if status == NodeStatus::Active {
            self.shared.set_status(NodeStatus::Stale);
            Shared::bump(&self.shared.stale_events);
        }
        if self.shared.status() == NodeStatus::Stale && self.policy == StalePolicy::PublishZero {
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
        self.notify.unpark();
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

    /// Runs ticks at the period until asked to stop; returns the controller, deactivated.
    pub(crate) fn run(mut self) -> MpcController {
        let mut next = Instant::now();
        while !self.shared.stop.load(Ordering::Acquire) {
            next += self.period;
            let now = Instant::now();
            if now > next + self.period {
                // More than a whole period late: count it and restart the schedule from now
                // rather than firing a burst of catch-up cycles.
                Shared::bump(&self.shared.overruns);
                next = now;
            } else if next > now {
                std::thread::sleep(next - now);
            }
            self.tick(Instant::now());
        }
        if self.controller.state() == LifecycleState::Active {
            let _ = self.controller.on_deactivate();
        }
        self.shared.set_status(NodeStatus::Stopped);
        self.notify.unpark();
        self.controller
    }
}
