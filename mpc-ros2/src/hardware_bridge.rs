//! The hardware side over DDS: what `joint_state_broadcaster` and a
//! `JointGroupEffortController` are to a real robot, for a simulation.
//!
//! A simulation loop owns a [`HardwareBridge`] and, every step:
//!
//! 1. reads [`latest_command`](HardwareBridge::latest_command) — the newest effort command
//!    received on the command topic (validated: one finite value per joint), or `None` before
//!    the first one — and applies it to the plant, holding it until a newer one arrives (as
//!    `JointGroupEffortController` does);
//! 2. steps the plant;
//! 3. calls [`publish_joint_state`](HardwareBridge::publish_joint_state) with positions and
//!    velocities (at the rate it likes: every step, or every few steps).
//!
//! ```no_run
//! use mpc_ros2::hardware_bridge::{HardwareBridge, HardwareBridgeConfig};
//! # fn main() -> Result<(), mpc_ros2::NodeError> {
//! let mut bridge = HardwareBridge::start(HardwareBridgeConfig::new(&["joint1", "joint2"]))?;
//! let (mut q, mut qd, mut u) = ([0.0; 2], [0.0; 2], [0.0; 2]);
//! for k in 0..1000u64 {
//!     if let Some(cmd) = bridge.latest_command() {
//!         u.copy_from_slice(cmd.values);
//!     }
//!     // ... step the plant with `u` ...
//!     bridge.publish_joint_state(std::time::Duration::from_millis(k), &q, &qd, &u)?;
//!     std::thread::sleep(std::time::Duration::from_millis(1));
//! }
//! # Ok(()) }
//! ```
//!
//! Publishing happens on the caller's thread (a DDS write: it allocates and makes a system
//! call, so the plant loop is a soft real-time loop, as a Gazebo plugin is). Commands arrive on
//! the bridge's own thread and reach the caller through a wait-free buffer.

use crate::config::DdsConfig;
use crate::dds::{self, Throttle};
use crate::error::NodeError;
use crate::msgs::{Float64MultiArray, Header, JointState, Time};
use crate::names::{node_name, topic_name};
use futures::StreamExt;
use log::warn;
use ros2_client::{Name, Node, NodeOptions, Publisher};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

const LOG: &str = "mpc_ros2::hardware_bridge";

/// Settings of the hardware bridge.
#[derive(Debug, Clone, PartialEq)]
pub struct HardwareBridgeConfig {
    /// Node name (default `sim_hardware`).
    pub node_name: String,
    /// Namespace (default `/`).
    pub namespace: String,
    /// Joint names, in the order of the command array (the effort controller's `joints`).
    pub joints: Vec<String>,
    /// Where to publish joint states (default `/joint_states`).
    pub joint_states_topic: String,
    /// Where commands arrive (default `/effort_controller/commands`).
    pub command_topic: String,
    /// `frame_id` of the joint states' header (default empty, as joint_state_broadcaster).
    pub frame_id: String,
    /// DDS participant.
    pub dds: DdsConfig,
}

impl HardwareBridgeConfig {
    /// Defaults for these joints.
    pub fn new(joints: &[&str]) -> Self {
        Self {
            node_name: "sim_hardware".into(),
            namespace: "/".into(),
            joints: joints.iter().map(|j| j.to_string()).collect(),
            joint_states_topic: "/joint_states".into(),
            command_topic: "/effort_controller/commands".into(),
            frame_id: String::new(),
            dds: DdsConfig::default(),
        }
    }
}

/// The newest effort command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command<'a> {
    /// One effort per joint, in the configured joint order; finite.
    pub values: &'a [f64],
    /// Commands accepted so far (increases by one per new command).
    pub seq: u64,
    /// Time since it arrived.
    pub age: Duration,
}

/// Counters of the bridge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BridgeStats {
    /// Commands accepted.
    pub commands_received: u64,
    /// Commands dropped (wrong length, non-finite value, undecodable).
    pub commands_rejected: u64,
    /// Joint states published.
    pub joint_states_published: u64,
}

#[derive(Debug, Clone)]
struct CommandSlot {
    seq: u64,
    received: Option<Instant>,
    values: Vec<f64>,
}

#[derive(Debug, Default)]
struct Counters {
    received: AtomicU64,
    rejected: AtomicU64,
}

/// Publishes joint states and receives effort commands for a simulated robot.
pub struct HardwareBridge {
    joints: Vec<String>,
    frame_id: String,
    publisher: Publisher<JointState>,
    commands: triple_buffer::Output<CommandSlot>,
    counters: Arc<Counters>,
    published: u64,
    stop: Option<futures::channel::oneshot::Sender<()>>,
    thread: Option<JoinHandle<()>>,
    domain_id: u16,
}

impl std::fmt::Debug for HardwareBridge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HardwareBridge")
            .field("joints", &self.joints)
            .field("domain_id", &self.domain_id)
            .finish()
    }
}

/// Checks a command against the joints: one value per joint, each finite; `Err` says which
/// (naming the joint). `O(joints)`; allocates only the error's text.
pub fn validate_command(values: &[f64], joints: &[String]) -> Result<(), String> {
    if values.len() != joints.len() {
        return Err(format!(
            "command dropped: expected {} efforts (one per joint {:?}), got {}",
            joints.len(),
            joints,
            values.len()
        ));
    }
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(format!(
            "command dropped: effort {i} (joint `{}`) is not finite ({})",
            joints[i], values[i]
        ));
    }
    Ok(())
}

/// The joint-states and command topic names, resolved against the node's name.
fn bridge_topic_names(cfg: &HardwareBridgeConfig, fqn: &str) -> Result<(Name, Name), NodeError> {
    let js_name = topic_name(&cfg.joint_states_topic, fqn).map_err(|reason| NodeError::Config {
        field: "joint_states_topic",
        reason,
    })?;
    let cmd_name = topic_name(&cfg.command_topic, fqn).map_err(|reason| NodeError::Config {
        field: "command_topic",
        reason,
    })?;
    Ok((js_name, cmd_name))
}

/// The receiving thread's loop: checks each command and hands the valid ones to the
/// real-time side through the triple buffer; rejected ones are counted and logged (throttled).
/// Returns when `stop_rx` fires (or its sender is dropped).
fn receive_commands(
    subscription: ros2_client::Subscription<Float64MultiArray>,
    stop_rx: futures::channel::oneshot::Receiver<()>,
    joints: &[String],
    mut tx: triple_buffer::Input<CommandSlot>,
    c: &Counters,
) {
    let mut throttle = Throttle::default();
    let mut stream = std::pin::pin!(subscription.async_stream());
    let mut stop = futures::FutureExt::fuse(stop_rx);
    futures::executor::block_on(async {
        loop {
            futures::select! {
                m = stream.select_next_some() => {
                    let checked = match m {
                        Ok((m, _)) => validate_command(&m.data, joints).map(|()| m.data),
                        Err(e) => Err(format!("command dropped: undecodable ({e:?})")),
                    };
                    match checked {
                        Ok(values) => {
                            let seq = c.received.fetch_add(1, Ordering::Relaxed) + 1;
                            let slot = tx.input_buffer_mut();
                            slot.values.copy_from_slice(&values);
                            slot.seq = seq;
                            slot.received = Some(Instant::now());
                            tx.publish();
                        }
                        Err(e) => {
                            c.rejected.fetch_add(1, Ordering::Relaxed);
                            if throttle.check(Instant::now()).is_some() {
                                warn!(target: LOG, "{e}");
                            }
                        }
                    }
                }
                _ = stop => break,
            }
        }
    });
}

impl HardwareBridge {
    /// Creates the node (publisher of joint states, keep-last 1; subscriber of commands,
    /// reliable, keep-last 10) and its thread, `hw-bridge-in`. Refuses ([`NodeError::Config`]
    /// naming the field) no `joints`, an invalid node name, topic or domain, and what DDS
    /// ([`NodeError::Dds`]) or the OS ([`NodeError::Thread`]) refuses. Dropping the bridge
    /// stops and joins the thread.
    pub fn start(cfg: HardwareBridgeConfig) -> Result<Self, NodeError> {
        if cfg.joints.is_empty() {
            return Err(NodeError::Config {
                field: "joints",
                reason: "the hardware bridge needs at least one joint".into(),
            });
        }
        let name = node_name(&cfg.namespace, &cfg.node_name)?;
        let fqn = name.fully_qualified_name();
        let (ctx, domain_id) = dds::context(&cfg.dds)?;
        let mut node = ctx
            .new_node(
                name,
                NodeOptions::new()
                    .enable_rosout(false)
                    .start_parameter_services(false),
            )
            .map_err(|e| NodeError::dds(format!("node {fqn}"), e))?;
        let (js_name, cmd_name) = bridge_topic_names(&cfg, &fqn)?;
        let js_topic = node
            .create_topic(
                &js_name,
                JointState::type_name(),
                &dds::latest_value_writer(),
            )
            .map_err(|e| NodeError::dds(format!("topic {js_name}"), e))?;
        let cmd_topic = node
            .create_topic(
                &cmd_name,
                Float64MultiArray::type_name(),
                &dds::reliable_reader(),
            )
            .map_err(|e| NodeError::dds(format!("topic {cmd_name}"), e))?;
        let publisher = node
            .create_publisher(&js_topic, None)
            .map_err(|e| NodeError::dds("the joint states publisher", e))?;
        let subscription: ros2_client::Subscription<Float64MultiArray> = node
            .create_subscription(&cmd_topic, None)
            .map_err(|e| NodeError::dds("the command subscription", e))?;

        let n = cfg.joints.len();
        let (tx, commands) = triple_buffer::triple_buffer(&CommandSlot {
            seq: 0,
            received: None,
            values: vec![0.0; n],
        });
        let counters = Arc::new(Counters::default());
        let (stop, stop_rx) = futures::channel::oneshot::channel::<()>();
        let joints = cfg.joints.clone();
        let c = counters.clone();
        let thread = std::thread::Builder::new()
            .name("hw-bridge-in".into())
            .spawn(move || {
                // The node lives as long as the thread that reads its subscription.
                let _node: Node = node;
                receive_commands(subscription, stop_rx, &joints, tx, &c);
            })
            .map_err(|source| NodeError::Thread {
                name: "hw-bridge-in",
                source,
            })?;
        Ok(Self {
            joints: cfg.joints,
            frame_id: cfg.frame_id,
            publisher,
            commands,
            counters,
            published: 0,
            stop: Some(stop),
            thread: Some(thread),
            domain_id,
        })
    }

    /// The joints, in command order.
    pub fn joints(&self) -> &[String] {
        &self.joints
    }

    /// The DDS domain in use.
    pub fn domain_id(&self) -> u16 {
        self.domain_id
    }

    /// Publishes a `sensor_msgs/JointState` with `stamp` (the plant's clock: sim time or wall
    /// time since an epoch of the caller's choosing). `effort` may be empty. Lengths must match
    /// the joints and values must be finite: a simulation that produces a NaN must stop, not
    /// publish it ([`NodeError::Config`] naming `position`, `velocity` or `effort`;
    /// [`NodeError::Dds`] when the write fails). Allocates the message and writes to DDS on
    /// the caller's thread.
    pub fn publish_joint_state(
        &mut self,
        stamp: Duration,
        position: &[f64],
        velocity: &[f64],
        effort: &[f64],
    ) -> Result<(), NodeError> {
        let n = self.joints.len();
        for (field, v, allow_empty) in [
            ("position", position, false),
            ("velocity", velocity, false),
            ("effort", effort, true),
        ] {
            if !(v.len() == n || (allow_empty && v.is_empty())) {
                return Err(NodeError::Config {
                    field,
                    reason: format!("expected {n} values (one per joint), got {}", v.len()),
                });
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(NodeError::Config {
                    field,
                    reason: format!("value {i} (joint `{}`) is not finite", self.joints[i]),
                });
            }
        }
        let msg = JointState {
            header: Header {
                stamp: Time::from_duration(stamp),
                frame_id: self.frame_id.clone(),
            },
            name: self.joints.clone(),
            position: position.to_vec(),
            velocity: velocity.to_vec(),
            effort: effort.to_vec(),
        };
        self.publisher
            .publish(msg)
            .map_err(|e| NodeError::dds("a joint state sample", format!("{e:?}")))?;
        self.published += 1;
        Ok(())
    }

    /// The newest valid command, `None` before the first one. Wait-free, no allocation.
    pub fn latest_command(&mut self) -> Option<Command<'_>> {
        self.commands.update();
        let slot = self.commands.output_buffer();
        let received = slot.received?;
        Some(Command {
            values: &slot.values,
            seq: slot.seq,
            age: received.elapsed(),
        })
    }

    /// Counters.
    pub fn stats(&self) -> BridgeStats {
        BridgeStats {
            commands_received: self.counters.received.load(Ordering::Relaxed),
            commands_rejected: self.counters.rejected.load(Ordering::Relaxed),
            joint_states_published: self.published,
        }
    }
}

impl Drop for HardwareBridge {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_are_checked_against_the_joints() {
        let j = vec!["joint1".to_string(), "joint2".to_string()];
        assert!(validate_command(&[0.1, -0.2], &j).is_ok());
        assert!(validate_command(&[0.1], &j)
            .unwrap_err()
            .contains("expected 2 efforts"));
        assert!(validate_command(&[0.1, f64::INFINITY], &j)
            .unwrap_err()
            .contains("joint2"));
    }
}
