//! `mpc_controller_node`: the MPC controller as a standalone ROS 2 node.
//!
//! ```text
//! mpc_controller_node --params controller.yaml [--name mpc_controller] [--namespace /]
//!     [--rate 100] [--command-topic /effort_controller/commands] ...
//! ```
//!
//! The parameter file is the controller's YAML (flat, or ros2_control's
//! `<name>: ros__parameters: {…}` form); the model comes from its `A_data`/`B_data`/`c_data`,
//! or from a URDF (`--urdf robot.urdf`, linearised at `--linearize-at`, re-linearised every
//! cycle with `prediction_model: at_state | along_plan`). `--task-frame tool0` tracks that
//! link's pose (`~/pose_reference`, `~/path`) instead of the joint reference.

use clap::Parser;
use model_urdf::{RigidBodyModel, UrdfModelSource};
use mpc_controller::MpcController;
use mpc_robot::SetupError;
use mpc_ros2::{
    DdsConfig, DiscoveryRange, MpcNode, NodeConfig, NodeError, NodeStatus, ServiceMapping,
    StalePolicy,
};
use mpc_task::pose_task::{DEFAULT_ORIENTATION_WEIGHT, DEFAULT_POSITION_WEIGHT};
use mpc_task::{ControllerTask, PoseTaskSpec};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Runs the MPC controller as a ROS 2 node over DDS: subscribes ~/reference and the joint
/// states, publishes effort commands and ~/diagnostics, serves ROS 2 parameters and the
/// lifecycle services, logs to /rosout. SIGINT or SIGTERM (or a lifecycle `shutdown`) stops it
/// cleanly: the control loop first (no command published after), then a summary line.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    /// Controller parameter YAML (flat, or `<name>: ros__parameters:` as ros2_control's).
    #[arg(long)]
    params: PathBuf,
    /// Which `<name>: ros__parameters:` section to read when the file has several
    /// (default: the node name).
    #[arg(long)]
    controller_name: Option<String>,
    /// Node name.
    #[arg(long, default_value = "mpc_controller")]
    name: String,
    /// Node namespace.
    #[arg(long, default_value = "/")]
    namespace: String,
    /// Control rate in Hz (default: 1/dt from the parameters).
    #[arg(long)]
    rate: Option<f64>,
    /// SCHED_FIFO priority (1..=99) of the real-time thread, as ros2_control's controller
    /// manager (50). Needs privileges; without them the node warns and runs anyway.
    #[arg(long, value_name = "PRIORITY")]
    rt_priority: Option<u8>,
    /// Joint states topic (sensor_msgs/msg/JointState).
    #[arg(long, default_value = "/joint_states")]
    joint_states_topic: String,
    /// Effort command topic (std_msgs/msg/Float64MultiArray), the `~/commands` of a
    /// JointGroupEffortController.
    #[arg(long, default_value = "/effort_controller/commands")]
    command_topic: String,
    /// Joint states older than this (milliseconds) are stale: the node stops commanding.
    #[arg(long, default_value_t = 100)]
    stale_timeout_ms: u64,
    /// While joint states are stale: `stop` publishing (the effort controller holds the last
    /// command) or publish `zero` effort.
    #[arg(long, default_value = "stop")]
    stale_policy: String,
    /// Service layout of the parameter services: `fastdds` (rmw_fastrtps_cpp, ROS 2's default)
    /// or `cyclone` (rmw_cyclonedds_cpp).
    #[arg(long, default_value = "fastdds")]
    service_mapping: String,
    /// DDS domain (default: ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    domain_id: Option<u16>,
    /// `localhost` (this machine only) or `subnet` (all interfaces). Default: localhost, or
    /// ROS_AUTOMATIC_DISCOVERY_RANGE when set.
    #[arg(long)]
    discovery_range: Option<String>,
    /// Stop after this many seconds, in (0, 3.2e7] (default: run until interrupted).
    #[arg(long)]
    duration: Option<f64>,
    /// The robot's URDF: the prediction model comes from it (for the `joints` parameter's
    /// joints, at `dt`) instead of `A_data`/`B_data`/`c_data`.
    #[arg(long, value_name = "FILE")]
    urdf: Option<PathBuf>,
    /// Joint positions the URDF model is linearised at, comma-separated (default all zero).
    #[arg(
        long,
        value_name = "Q",
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "urdf"
    )]
    linearize_at: Vec<f64>,
    /// Track this URDF link's pose: subscribes `~/pose_reference` (geometry_msgs/PoseStamped)
    /// and `~/path` (nav_msgs/Path); holds the pose at the first joint state until one arrives.
    #[arg(long, value_name = "LINK", requires = "urdf")]
    task_frame: Option<String>,
    /// The task's position weights (world x, y, z; 1/m²), comma-separated.
    #[arg(long, value_name = "W", value_delimiter = ',', requires = "task_frame",
          default_values_t = [DEFAULT_POSITION_WEIGHT; 3])]
    position_weight: Vec<f64>,
    /// The task's orientation weights (the frame's axes; 1/rad²), comma-separated.
    #[arg(long, value_name = "W", value_delimiter = ',', requires = "task_frame",
          default_values_t = [DEFAULT_ORIENTATION_WEIGHT; 3])]
    orientation_weight: Vec<f64>,
    /// Log level: error, warn, info, debug.
    #[arg(long, default_value = "info")]
    log_level: String,
}

fn run(args: Args) -> Result<(), String> {
    let level =
        mpc_ros2::logging::parse_level(&args.log_level).map_err(|e| format!("--log-level: {e}"))?;
    mpc_ros2::logging::init(level, "")?;

    let discovery =
        DiscoveryRange::resolve(args.discovery_range.as_deref()).map_err(|e| e.to_string())?;
    let config = NodeConfig {
        node_name: args.name.clone(),
        namespace: args.namespace.clone(),
        rate_hz: args.rate,
        rt_priority: args.rt_priority,
        joint_states_topic: args.joint_states_topic.clone(),
        command_topic: args.command_topic.clone(),
        stale_timeout: Duration::from_millis(args.stale_timeout_ms),
        stale_policy: StalePolicy::parse(&args.stale_policy).map_err(|e| e.to_string())?,
        service_mapping: ServiceMapping::parse(&args.service_mapping).map_err(|e| e.to_string())?,
        dds: DdsConfig {
            domain_id: args.domain_id,
            discovery,
        },
    };
    if let Some(d) = args.duration {
        // A year bounds it: an Instant plus it is representable everywhere.
        if !(d.is_finite() && d > 0.0 && d <= 3.2e7) {
            return Err(format!(
                "--duration: expected seconds in (0, 3.2e7], got {d}"
            ));
        }
    }

    let mut controller = MpcController::new();
    controller.on_init().map_err(|e| e.to_string())?;
    let text = std::fs::read_to_string(&args.params)
        .map_err(|e| format!("--params {}: {e}", args.params.display()))?;
    let section = args.controller_name.as_deref().unwrap_or(&args.name);
    // A flat file has no sections; a ros2_control file is read at the node's name unless told.
    let load = controller.load_parameters_yaml(&text, Some(section));
    if load.is_err() {
        controller
            .load_parameters_yaml(&text, None)
            .map_err(|e| format!("--params {}: {e}", args.params.display()))?;
    }
    // Before the node starts, so that a signal during start-up is not lost. ctrlc installs
    // its handler even where the signal was ignored (a background job of a script inherits
    // SIGINT ignored).
    let (signal_tx, signal_rx) = std::sync::mpsc::channel();
    ctrlc::set_handler(move || {
        let _ = signal_tx.send(());
    })
    .map_err(|e| format!("installing the SIGINT/SIGTERM handler: {e}"))?;
    let task = give_robot(&mut controller, &args)?;
    let started = Instant::now();
    let node = match task {
        Some(task) => MpcNode::start_with_task(controller, task, config),
        None => MpcNode::start(controller, config),
    }
    .map_err(|e: NodeError| e.to_string())?;
    let until = args.duration.map(|d| started + Duration::from_secs_f64(d));
    let why = loop {
        match signal_rx.recv_timeout(Duration::from_millis(100)) {
            Ok(()) => break "SIGINT/SIGTERM",
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break "signal handler gone",
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
        }
        if until.is_some_and(|t| Instant::now() >= t) {
            break "--duration elapsed";
        }
        if node.status() == NodeStatus::Finalized {
            break "lifecycle shutdown";
        }
    };
    mpc_ros2::logging::shutting_down();
    // Stops the control loop first: no command is published after this returns.
    let (_, stats) = node.shutdown_with_stats();
    eprintln!("{stats:#?}");
    eprintln!("{}", summary_line(why, started.elapsed(), &stats));
    Ok(())
}

/// Gives the controller the `--urdf` model and the `--task-frame` task (mpc-robot's rule, the
/// C ABI's and Python's); returns the task to start the node with.
fn give_robot(c: &mut MpcController, args: &Args) -> Result<Option<ControllerTask>, String> {
    let Some(path) = &args.urdf else {
        return Ok(None);
    };
    let urdf =
        std::fs::read_to_string(path).map_err(|e| format!("--urdf {}: {e}", path.display()))?;
    let source = UrdfModelSource {
        urdf,
        linearize_at: args.linearize_at.clone(),
    };
    let refused = |flag: &str| {
        let flag = flag.to_string();
        move |e: SetupError| format!("{flag}: {e}")
    };
    mpc_robot::give_urdf_model(c, &source).map_err(refused("--urdf"))?;
    let Some(frame) = &args.task_frame else {
        return Ok(None);
    };
    let spec = PoseTaskSpec {
        frame: frame.clone(),
        position_weight: three("--position-weight", &args.position_weight)?,
        orientation_weight: three("--orientation-weight", &args.orientation_weight)?,
    };
    let robot = RigidBodyModel::from_urdf_str(&source.urdf)
        .map_err(|e| format!("--urdf {}: {e}", path.display()))?;
    let mut task = ControllerTask::new(spec);
    mpc_robot::give_task(c, &mut task, robot, &source.linearize_at)
        .map_err(refused("--task-frame"))?;
    Ok(Some(task))
}

/// The three comma-separated values of `flag`; refuses another count, naming the flag.
fn three(flag: &str, v: &[f64]) -> Result<[f64; 3], String> {
    <[f64; 3]>::try_from(v).map_err(|_| {
        format!(
            "{flag}: expected 3 comma-separated values (x, y, z), got {}",
            v.len()
        )
    })
}

/// One line with what the run did, the last thing the binary prints.
fn summary_line(why: &str, elapsed: Duration, s: &mpc_ros2::NodeStats) -> String {
    format!(
        "mpc_controller_node: stopped ({why}) after {:.1} s: {} ticks, {} overruns, {} commands \
         and {} diagnostics published ({} dropped), {} joint states ({} rejected), {} references \
         ({} rejected), {} poses ({} rejected), {} parameter sets ({} refused), {} publish errors",
        elapsed.as_secs_f64(),
        s.ticks,
        s.overruns,
        s.commands_published,
        s.diagnostics_published,
        s.diagnostics_dropped,
        s.joint_states_received,
        s.joint_states_rejected,
        s.references_accepted,
        s.references_rejected,
        s.poses_accepted,
        s.poses_rejected,
        s.parameter_sets_accepted,
        s.parameter_sets_refused,
        s.publish_errors,
    )
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
