//! # mpc-ros2
//!
//! The MPC controller ([`mpc_controller::MpcController`]) as a ROS 2 node over DDS, with no
//! ROS installation: [`ros2-client`](ros2_client) over RustDDS speaks the RTPS protocol and
//! CDR payloads of ROS 2's default middleware. See `README.md` for running it next to a real
//! ros2_control system.
//!
//! ## What the node does ([`MpcNode`])
//!
//! Node `mpc_controller` (name, namespace configurable in [`NodeConfig`]):
//!
//! - subscribes `~/reference` (`std_msgs/msg/Float64MultiArray`): written into the
//!   controller's wait-free reference buffer through its
//!   [`ReferenceWriter`](mpc_controller::ReferenceWriter); a message of the wrong length or
//!   with a NaN is logged with the writer's reason and dropped, the last good reference stays;
//! - subscribes `~/joint_trajectory` (`trajectory_msgs/msg/JointTrajectory`, as
//!   joint_trajectory_controller does): handed to the controller's
//!   [`TrajectoryHandle`](mpc_controller::TrajectoryHandle) (module
//!   [`trajectory`](mpc_controller::trajectory): joint_trajectory_controller's rules, sampled
//!   onto the prediction grid), the header stamp mapped onto the control loop's clock
//!   ([`trajectory`]); a refusal is logged with its reason and counted
//!   ([`NodeStats::trajectories_rejected`]), the trajectory in force stays;
//! - serves the action `~/follow_joint_trajectory` (`control_msgs/action/FollowJointTrajectory`,
//!   joint_trajectory_controller's: goals, feedback, cancel, results with their
//!   `error_code`) and publishes `~/controller_state`
//!   (`control_msgs/msg/JointTrajectoryControllerState`) on its own thread, `mpc-action`;
//! - with a pose task ([`MpcNode::start_with_task`], see [Tool poses](#tool-poses)),
//!   subscribes `~/pose_reference` (`geometry_msgs/msg/PoseStamped`) and `~/path`
//!   (`nav_msgs/msg/Path`);
//! - subscribes `/joint_states` (`sensor_msgs/msg/JointState`): the controller's joints are
//!   picked by name in any order ([`joint_state::JointStateMap`]), state
//!   `[q₁, q̇₁, q₂, q̇₂, …]`;
//! - publishes effort commands (`std_msgs/msg/Float64MultiArray`, one per joint in the
//!   `joints` order) on `/effort_controller/commands`, the `~/commands` input of ros2_control's
//!   `effort_controllers/JointGroupEffortController`. **The effort controller's `joints` must
//!   list the same joints in the same order**: a command array carries no names;
//! - publishes `~/diagnostics` every cycle, none skipped between the real-time thread and
//!   the publisher unless it falls a second behind ([`NodeStats::diagnostics_dropped`]) (the
//!   self-describing layout of [`mpc_diagnostics`], 34 values for nx = 4, nu = 2);
//! - serves the ROS 2 parameter services ([`parameters`]): every parameter of
//!   [`PARAMETERS`](mpc_config::params::PARAMETERS) with its type, value and description;
//!   `Q_diag`/`R_diag`/`S_diag` and the estimator's `estimator_*_noise` covariances settable
//!   while active through the controller's [`ParameterHandle`](mpc_controller::ParameterHandle)
//!   (a refused value answers `successful: false` with the reason), the rest read-only while
//!   configured;
//! - serves the managed-node lifecycle services (`~/change_state` and the rest,
//!   [`lifecycle`]) mapped onto the controller's lifecycle: deactivate, clean up, change a
//!   structural parameter, configure and activate again without a restart;
//! - publishes `/parameter_events` on every accepted set and its log lines on `/rosout`
//!   (`rcl_interfaces/msg/Log`), as an rcl node does;
//! - stops commanding when joint states are older than [`NodeConfig::stale_timeout`], and says
//!   so; what the robot is left with is the [`StalePolicy`].
//!
//! ## Tool poses
//!
//! A node started with a pose task ([`MpcNode::start_with_task`]: the controller given a URDF
//! model and the task by `mpc_robot::give_urdf_model` / `give_task`; the binary's `--urdf`,
//! `--task-frame`) writes what arrives on `~/pose_reference` and `~/path` into the task's
//! wait-free writer on the DDS-in thread. Poses are in the URDF's root link (a `frame_id`
//! must be empty or that link: there is no tf); the quaternion is reordered from ROS's
//! `x, y, z, w`; a path holds `N` poses, pose `k` for the state `x_{k+1}`, or one for every
//! stage, its stamps not read. A refusal (another frame, a non-finite value, a quaternion
//! further than 1e-6 from unit, another path length) is logged naming the field and counted
//! ([`NodeStats::poses_rejected`]); the pose in force stays. Until a pose arrives the node holds
//! the frame's pose at the first joint state, and after an `activate` transition at the newest.
//!
//! ## Threads (real time first)
//!
//! ```text
//!  mpc-dds-in  ── joint state ──► StateWriter ═══╗          ╔═══► CommandReader ── mpc-dds-out ──► commands
//!  (DDS reads, ── reference ───► ReferenceWriter ║  mpc-rt  ║     DiagnosticsStream (ring) ─────► ~/diagnostics
//!   services)  ── param set ───► ParameterHandle ╚► tick() ═╝     (wait-free buffers and ring ═══)
//! ```
//!
//! [`rt::ControlLoop`] is the real-time part: a fixed-period loop that reads the newest state,
//! calls `update()` and writes the command, touching only wait-free buffers and atomics — no
//! allocation with a solver whose solve allocates nothing (`tests/rt_alloc.rs` counts the
//! ticks' heap operations while another thread writes states, references and retunes), no lock
//! a DDS thread can hold, no logging. All DDS work (decoding, parameter validation and the
//! Hessian rebuild of a retune, publishing, logging) runs on the two DDS threads and, for the
//! action and `~/controller_state`, on `mpc-action`, which never blocks the control loop.
//! Lifecycle transitions (activation on the first joint state, re-activation after
//! a stale period under [`StalePolicy::PublishZero`], the `~/change_state` transitions) happen
//! on the RT thread between ticks but are not control cycles.
//!
//! ## DDS
//!
//! Discovery is loopback-only by default ([`DiscoveryRange::Localhost`]) and the domain is
//! `ROS_DOMAIN_ID` ([`DdsConfig`]). Parameter services use the Fast DDS request/reply layout
//! by default; [`ServiceMapping::Cyclone`] serves rmw_cyclonedds_cpp's layout. Both are tested
//! against Eclipse Cyclone DDS (PyPI `cyclonedds`) as an independent peer, and the default
//! against real ROS 2: rclpy on rmw_fastrtps_cpp (Fast DDS) from the PyPI `ros-jazzy-*`
//! wheels (`tests/rclpy_interop.rs`).
//!
//! ## Pieces for other programs
//!
//! - [`hardware_bridge::HardwareBridge`]: the robot side (joint states out, commands in) for a
//!   simulation, as `joint_state_broadcaster` + `JointGroupEffortController` are for hardware;
//! - [`peer::Peer`]: the tool side (publish references, read diagnostics, get/set parameters),
//!   as `ros2 topic pub` / `ros2 param set`;
//! - [`logging`]: the stderr logger of the binaries built on this crate;
//! - [`msgs`]: the ROS messages, the shared `mpc-msgs` types (the bags' too).
//!
//! ## Example
//!
//! A controller and a simulated robot, both over DDS on loopback:
//!
//! ```no_run
//! use mpc_controller::MpcController;
//! use mpc_ros2::hardware_bridge::{HardwareBridge, HardwareBridgeConfig};
//! use mpc_ros2::{MpcNode, NodeConfig, NodeStatus};
//! use std::time::Duration;
//!
//! let yaml = "joints: [j1]\ndt: 0.01\nA_data: [1, 0.01, 0, 1]\nB_data: [0.00005, 0.01]\n\
//!             Q_diag: [10, 1]\nR_diag: [0.1]\ninput_lower: [-1]\ninput_upper: [1]\n";
//! let mut controller = MpcController::new();
//! controller.on_init()?;
//! controller.load_parameters_yaml(yaml, None)?;
//! let node = MpcNode::start(controller, NodeConfig::default())?;
//!
//! let mut robot = HardwareBridge::start(HardwareBridgeConfig::new(&["j1"]))?;
//! let (mut q, mut qd, mut u) = (0.2, 0.0, 0.0);
//! for k in 0..2000u64 {
//!     if let Some(cmd) = robot.latest_command() {
//!         u = cmd.values[0];
//!     }
//!     (q, qd) = (q + 0.001 * qd, qd + 0.001 * u); // 1 kHz unit mass
//!     robot.publish_joint_state(Duration::from_millis(k), &[q], &[qd], &[u])?;
//!     std::thread::sleep(Duration::from_millis(1));
//! }
//! assert_eq!(node.status(), NodeStatus::Active);
//! println!("{:#?}", node.stats());
//! node.shutdown();
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! (Not run as a doctest: it needs a few seconds of wall-clock time and DDS discovery; the
//! `loopback` integration test does the same with assertions.) A doc test that runs:
//!
//! ```
//! use mpc_ros2::joint_state::JointStateMap;
//! let map = JointStateMap::new(&["joint1".into(), "joint2".into()]);
//! let mut x = [0.0; 4];
//! map.extract(&["joint2".into(), "joint1".into()], &[0.2, 0.1], &[-0.2, -0.1], &mut x)?;
//! assert_eq!(x, [0.1, -0.1, 0.2, -0.2]);
//! # Ok::<(), mpc_ros2::joint_state::JointStateError>(())
//! ```
//!
//! ## Dependencies
//!
//! `ros2-client` (ROS 2 names, QoS, topics, services, discovery info; DDS backend only),
//! `rustdds` (the participant: domain and loopback-only discovery), `futures` (executor and
//! `select!` for ros2-client's async streams), `mpc-msgs` (the message types, shared with the
//! bags), `triple_buffer` (wait-free buffers to and from the RT thread), `rtrb` (the wait-free
//! diagnostics ring, so no cycle is skipped), `mpc-controller` / `mpc-config` /
//! `mpc-diagnostics` (the controller, its parameter table, the diagnostics layout), `mpc-task`
//! / `mpc-robot` / `model-urdf` (the pose task, the binary's URDF model), `serde` /
//! `serde_json` (the `lifecycle_msgs` types, an action cancel's goal), `log`, `thiserror`,
//! `clap` and `ctrlc` (the `mpc_controller_node` binary's command line and signals).
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod action;
pub mod config;
mod dds;
pub mod error;
mod goal;
pub mod hardware_bridge;
pub mod joint_state;
pub mod lifecycle;
pub mod logging;
pub mod msgs;
pub mod names;
mod node;
pub mod parameters;
pub mod peer;
mod pose;
mod rosout;
pub mod rt;
pub mod trajectory;

pub use config::{DdsConfig, DiscoveryRange, NodeConfig, ServiceMapping, StalePolicy};
pub use error::NodeError;
pub use node::{MpcNode, NodeStats};
pub use rt::NodeStatus;
