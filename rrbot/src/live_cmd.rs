//! `rrbot live` (feature `dds`): the closed loop across processes over DDS.
//!
//! `--role both` (the default) runs the hardware side here and starts the controller side as
//! a child process (this same binary, `--role controller`), tied to this one by a pipe on
//! its stdin: when this process ends, however it ends, the pipe closes and the controller
//! stops. `--role hardware` and `--role controller` run one side each, for two terminals, or
//! next to a real ROS 2 system.

use crate::cli_args::{CliError, ScenarioSelect, TOOL};
use clap::{Args, ValueEnum};
use mpc_ros2::{DdsConfig, DiscoveryRange};
use mpc_sim::cli::args::SimOverrides;
use mpc_sim::cli::run::{on_loop_thread, print_outputs, with_progress};
use mpc_sim::output::{fresh_dir, run_label, write_log};
use mpc_sim::scenario::Scenario;
use rrbot::live::{start_controller, LiveError, LiveHardware, LiveOptions, LiveSummary};
use std::ffi::OsString;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Which side(s) of the loop this process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Role {
    /// The hardware side here, the controller side in a child process.
    Both,
    /// The simulated robot (joint states out, commands in) and the reference publisher;
    /// records the run and writes its folder.
    Hardware,
    /// The controller node only; runs until interrupted.
    Controller,
}

/// Arguments of `rrbot live`.
#[derive(Debug, Clone, Args)]
pub struct LiveArgs {
    #[command(flatten)]
    pub select: ScenarioSelect,
    #[command(flatten)]
    pub overrides: SimOverrides,
    /// Which side(s) to run: `both` (hardware here, controller in a child process),
    /// `hardware` or `controller`.
    #[arg(long, value_enum, default_value = "both")]
    pub role: Role,
    /// Output folder of the run (hardware side). Default:
    /// ./rrbot-out/<scenario>-live-<UTC timestamp>. Must not already hold a bag.
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Do not draw the dashboard and latency plots.
    #[arg(long)]
    pub no_plots: bool,
    /// DDS domain (default: ROS_DOMAIN_ID, else 0).
    #[arg(long, value_name = "ID")]
    pub domain_id: Option<u16>,
    /// `localhost` (this machine only) or `subnet`. Default: ROS_AUTOMATIC_DISCOVERY_RANGE
    /// when set, else localhost.
    #[arg(long, value_name = "RANGE")]
    pub discovery_range: Option<String>,
    /// Controller node name.
    #[arg(long, default_value = "mpc_controller")]
    pub name: String,
    /// Controller node namespace.
    #[arg(long, default_value = "/")]
    pub namespace: String,
    /// Joint states topic (sensor_msgs/msg/JointState).
    #[arg(long, default_value = "/joint_states")]
    pub joint_states_topic: String,
    /// Effort command topic (std_msgs/msg/Float64MultiArray).
    #[arg(long, default_value = "/effort_controller/commands")]
    pub command_topic: String,
    /// Seconds the hardware side waits for the first command (and tolerates silence during
    /// the run) before giving up, in (0, 86400].
    #[arg(long, value_name = "SECONDS", default_value_t = 20.0)]
    pub connect_timeout: f64,
    /// Publish joint states every this many physics steps (1 = at the physics rate).
    #[arg(long, value_name = "STEPS", default_value_t = 1)]
    pub joint_state_every: u64,
    /// SCHED_FIFO priority (1..=99) of the controller's real-time thread and of the plant's
    /// loop (ros2_control's controller manager uses 50). Needs root, CAP_SYS_NICE or an
    /// rtprio limit; without them both sides say so and run at normal priority.
    #[arg(long, value_name = "PRIORITY")]
    pub rt_priority: Option<u8>,
    /// Log level of the DDS node(s): error, warn, info, debug.
    #[arg(long, default_value = "warn")]
    pub log_level: String,
    /// (Used by `--role both` for its child.) Stop when stdin closes.
    #[arg(long, hide = true)]
    pub stop_on_stdin_eof: bool,
}

fn bad(field: &'static str, message: String) -> CliError {
    CliError::Argument { field, message }
}

impl LiveArgs {
    fn options(&self) -> Result<LiveOptions, CliError> {
        let discovery = DiscoveryRange::resolve(self.discovery_range.as_deref())
            .map_err(|e| bad("--discovery-range", e.to_string()))?;
        // A day bounds it: a Duration (and an Instant plus it) holds that on every platform.
        if !(self.connect_timeout.is_finite()
            && self.connect_timeout > 0.0
            && self.connect_timeout <= 86_400.0)
        {
            return Err(bad(
                "--connect-timeout",
                format!(
                    "expected seconds in (0, 86400], got {}",
                    self.connect_timeout
                ),
            ));
        }
        if self.joint_state_every == 0 {
            return Err(bad("--joint-state-every", "expected 1 or more".into()));
        }
        Ok(LiveOptions {
            dds: DdsConfig {
                domain_id: self.domain_id,
                discovery,
            },
            node_name: self.name.clone(),
            namespace: self.namespace.clone(),
            joint_states_topic: self.joint_states_topic.clone(),
            command_topic: self.command_topic.clone(),
            connect_timeout: Duration::from_secs_f64(self.connect_timeout),
            joint_state_every: self.joint_state_every,
            rt_priority: self.rt_priority,
        })
    }
}

/// `rrbot live`.
pub fn run(args: &LiveArgs) -> Result<(), CliError> {
    let scenario = args.select.load(&args.overrides)?;
    let options = args.options()?;
    // The node's checks (names, topics, domain) before anything starts.
    mpc_ros2::NodeConfig {
        node_name: options.node_name.clone(),
        namespace: options.namespace.clone(),
        joint_states_topic: options.joint_states_topic.clone(),
        command_topic: options.command_topic.clone(),
        dds: options.dds.clone(),
        rt_priority: options.rt_priority,
        ..Default::default()
    }
    .validate()
    .map_err(LiveError::from)?;
    let level =
        mpc_ros2::logging::parse_level(&args.log_level).map_err(|e| bad("--log-level", e))?;
    let prefix = if args.role == Role::Controller {
        "rrbot live (controller): "
    } else {
        "rrbot live: "
    };
    // A second logger (a test calling `run` twice) is harmless: keep the first.
    let _ = mpc_ros2::logging::init(level, prefix);
    match args.role {
        Role::Controller => run_controller(args, &scenario, &options),
        Role::Hardware => run_hardware(args, scenario, options, None),
        Role::Both => {
            let child = spawn_controller()?;
            run_hardware(args, scenario, options, Some(child))
        }
    }
}

/// The process-wide stop flag: set by Ctrl-C (SIGINT/SIGTERM), by the end of stdin for a
/// controller child, or when the controller process ends. Every role stops cleanly on it:
/// the controller prints its counters, the hardware side writes what it recorded.
fn stop_flag() -> Arc<AtomicBool> {
    static STOP: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    STOP.get_or_init(|| {
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        // Refused only if a handler exists already; Ctrl-C then ends the process as usual.
        let _ = ctrlc::set_handler(move || s.store(true, Ordering::Relaxed));
        stop
    })
    .clone()
}

/// Sets `stop` when stdin reaches its end (the parent process closed the pipe or ended).
fn stop_on_stdin_eof(stop: Arc<AtomicBool>) {
    std::thread::spawn(move || {
        let mut buf = [0u8; 64];
        let mut stdin = std::io::stdin();
        while matches!(stdin.read(&mut buf), Ok(n) if n > 0) {}
        stop.store(true, Ordering::Relaxed);
    });
}

fn run_controller(
    args: &LiveArgs,
    scenario: &Scenario,
    options: &LiveOptions,
) -> Result<(), CliError> {
    let (node, warnings) = start_controller(scenario, options)?;
    // Ctrl-C is handled from here on, before the announcement a script may wait for.
    let stop = stop_flag();
    for w in warnings {
        eprintln!("rrbot live (controller): {w}");
    }
    eprintln!(
        "rrbot live (controller): node {} on DDS domain {}, {} at {} Hz{}; waiting for joint states on {}",
        node.fully_qualified_name(),
        node.domain_id(),
        run_label(scenario, false),
        scenario.update_rate,
        match node.realtime_priority() {
            Some(p) => format!(", SCHED_FIFO {p}"),
            None => String::new(),
        },
        options.joint_states_topic,
    );
    if args.stop_on_stdin_eof {
        stop_on_stdin_eof(stop.clone());
    }
    while !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let s = node.stats();
    mpc_ros2::logging::shutting_down();
    node.shutdown();
    eprintln!(
        "rrbot live (controller): {} ticks, {} commands and {} diagnostics published ({} \
         dropped), {} optimal / {} fallback cycles, {} overruns, {} stale events, {} references \
         accepted / {} rejected",
        s.ticks,
        s.commands_published,
        s.diagnostics_published,
        s.diagnostics_dropped,
        s.controller.optimal,
        s.controller.fallbacks,
        s.overruns,
        s.stale_events,
        s.references_accepted,
        s.references_rejected,
    );
    Ok(())
}

/// The arguments of this process for its controller child: the same, with the role replaced.
fn child_arguments() -> Vec<OsString> {
    let mut out = Vec::new();
    let mut args = std::env::args_os().skip(1);
    while let Some(a) = args.next() {
        let s = a.to_string_lossy();
        if s == "--role" {
            args.next();
        } else if !s.starts_with("--role=") {
            out.push(a);
        }
    }
    out.extend(["--role", "controller", "--stop-on-stdin-eof"].map(OsString::from));
    out
}

fn spawn_controller() -> Result<Child, CliError> {
    let exe = std::env::current_exe().map_err(|e| CliError::Process {
        what: "finding this program to start the controller".into(),
        error: e,
    })?;
    Command::new(&exe)
        .args(child_arguments())
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| CliError::Process {
            what: format!("starting the controller process {}", exe.display()),
            error: e,
        })
}

/// Closes the child's stdin (it stops and prints its counters), waits a few seconds, then
/// kills it if it is still there.
fn stop_child(child: &mut Child) {
    drop(child.stdin.take());
    let until = Instant::now() + Duration::from_secs(5);
    while Instant::now() < until {
        if let Ok(Some(_)) = child.try_wait() {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
}

fn run_hardware(
    args: &LiveArgs,
    scenario: Scenario,
    options: LiveOptions,
    child: Option<Child>,
) -> Result<(), CliError> {
    let child = child.map(Mutex::new);
    let stop = stop_flag();
    let stop = &*stop;
    let done = AtomicBool::new(false);
    /// Sets `done` however the hardware side ends (a panic included), so that the watcher
    /// thread ends and the scope can finish and stop the child.
    struct SetOnDrop<'a>(&'a AtomicBool);
    impl Drop for SetOnDrop<'_> {
        fn drop(&mut self) {
            self.0.store(true, Ordering::Relaxed);
        }
    }
    let result = std::thread::scope(|scope| {
        if let Some(c) = &child {
            // A controller process that ends early ends the run: say so instead of waiting
            // for the connect timeout.
            scope.spawn(|| {
                while !done.load(Ordering::Relaxed) {
                    if let Ok(mut c) = c.lock() {
                        if let Ok(Some(status)) = c.try_wait() {
                            eprintln!("rrbot live: the controller process ended ({status})");
                            stop.store(true, Ordering::Relaxed);
                            return;
                        }
                    }
                    std::thread::sleep(Duration::from_millis(100));
                }
            });
        }
        let _done = SetOnDrop(&done);
        hardware_side(args, scenario, options, stop)
    });
    if let Some(c) = child {
        if let Ok(mut c) = c.into_inner() {
            stop_child(&mut c);
        }
    }
    result
}

fn hardware_side(
    args: &LiveArgs,
    scenario: Scenario,
    options: LiveOptions,
    stop: &AtomicBool,
) -> Result<(), CliError> {
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| fresh_dir(Path::new(TOOL.out_root), &format!("{}-live", scenario.name)));
    if dir.join("bag").exists() {
        return Err(mpc_sim::output::OutputError::Exists {
            path: dir.join("bag"),
        }
        .into());
    }
    let mut hw = LiveHardware::new(scenario.clone(), options.clone())?;
    let result = record_run(args, &scenario, &options, &mut hw, stop, &dir);
    // Quiet the DDS stack's teardown messages (see mpc_ros2::logging), then tear down.
    mpc_ros2::logging::shutting_down();
    drop(hw);
    result
}

fn record_run(
    args: &LiveArgs,
    scenario: &Scenario,
    options: &LiveOptions,
    hw: &mut LiveHardware,
    stop: &AtomicBool,
    dir: &Path,
) -> Result<(), CliError> {
    eprintln!(
        "rrbot live: hardware side on DDS domain {}: {} ({}), physics {} Hz paced to the wall \
         clock; waiting for the controller on {}",
        hw.domain_id(),
        run_label(scenario, true),
        scenario.origin,
        scenario.sim.physics_rate,
        options.command_topic,
    );
    let waited = hw.wait_for_controller(stop)?;
    eprintln!(
        "rrbot live: controller answered after {:.1} s; running {} s",
        waited.as_secs_f64(),
        scenario.sim.duration
    );
    let total = scenario.cycles();
    let summary = with_progress(total, &scenario.name, |p| {
        on_loop_thread(options.rt_priority, "rrbot live", || hw.run(stop, Some(p)))
    })??;
    if summary.interrupted {
        eprintln!(
            "rrbot live: stopped after {:.1} s; writing what was recorded",
            summary.run.sim_time
        );
    }
    eprintln!("rrbot live: writing the bag to {}", dir.display());
    let out = write_log(scenario, hw.log(), &summary.run, dir, !args.no_plots)?;
    let extra = live_markdown(&summary);
    let report = std::fs::read_to_string(&out.report_md).unwrap_or_default();
    std::fs::write(&out.report_md, format!("{report}{extra}")).map_err(|e| {
        CliError::Output(mpc_sim::output::OutputError::Io {
            path: out.report_md.clone(),
            error: e,
        })
    })?;
    print_outputs(&out, &extra)
}

/// The DDS counters of a live run as a Markdown list.
fn live_markdown(s: &LiveSummary) -> String {
    format!(
        "- over DDS: {} joint states published, {} commands received ({} refused), {} \
         diagnostics recorded ({} of the wrong length, {} beyond the recorder's room){}\n\
         - age of the command applied at a physics step: mean {:.2} ms, max {:.2} ms\n",
        s.joint_states_published,
        s.commands_received,
        s.commands_rejected,
        s.run.cycles,
        s.diagnostics_rejected,
        s.diagnostics_unrecorded,
        if s.interrupted {
            "; the run was stopped early"
        } else {
            ""
        },
        s.mean_command_age.as_secs_f64() * 1e3,
        s.max_command_age.as_secs_f64() * 1e3,
    )
}
