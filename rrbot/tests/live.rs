//! `rrbot live` (feature `dds`): the closed loop over DDS on loopback — the controller node
//! and the simulated RRBot as two DDS participants, in one process and, through the binary,
//! in two. Each test uses its own DDS domain so that tests running at once do not meet.

mod common;

use common::{rrbot, stderr, stdout, temp};
use mpc_config::params::ParamValue;
use mpc_ros2::peer::Peer;
use mpc_ros2::{DdsConfig, ServiceMapping};
use mpc_sim::scenario::{Overrides, Scenario};
use rrbot::live::{start_controller, LiveError, LiveHardware, LiveOptions};
use rrbot::scenario;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

fn options(domain: u16) -> LiveOptions {
    LiveOptions {
        dds: DdsConfig {
            domain_id: Some(domain),
            ..Default::default()
        },
        connect_timeout: Duration::from_secs(15),
        ..Default::default()
    }
}

fn tracking(seconds: f64) -> Scenario {
    let over = Overrides {
        duration: Some(seconds),
        ..Default::default()
    };
    scenario::builtin("tracking", &over).unwrap()
}

/// Three seconds of the `tracking` scenario over DDS, with a live retune, a refused retune
/// and a malformed reference sent by a third node while the loop runs.
#[test]
fn the_arm_tracks_over_dds_through_a_retune_and_a_malformed_reference() {
    let domain = 161;
    let scenario = tracking(3.0);
    let (node, warnings) = start_controller(&scenario, &options(domain)).unwrap();
    assert!(!model_urdf::validate::has_errors(&warnings), "{warnings:?}");
    let mut hw = LiveHardware::new(scenario, options(domain)).unwrap();
    let stop = AtomicBool::new(false);
    hw.wait_for_controller(&stop).unwrap();

    let summary = std::thread::scope(|scope| {
        let run = scope.spawn(|| hw.run(&stop, None));
        let mut tool =
            Peer::start("rrbot_live_test", "/mpc_controller", &options(domain).dds).unwrap();
        let params = tool.parameter_client(ServiceMapping::FastDds).unwrap();
        let refs = tool.reference_publisher().unwrap();
        // Waits are on events with generous bounds: the service call waits for its answer,
        // the malformed reference is sent until the node has counted it.
        let set = |name: &str, v: Vec<f64>| {
            params
                .set(name, &ParamValue::DoubleArray(v), Duration::from_secs(30))
                .expect("the parameter service answers")
        };
        // The tracking scenario's R, doubled: accepted while active.
        assert_eq!(set("R_diag", vec![0.02, 0.02]), Ok(()));
        // Negative weights are refused, with the reason.
        let refused = set("Q_diag", vec![-1.0, 0.0, 0.0, 0.0]).unwrap_err();
        assert!(refused.contains("Q_diag"), "{refused}");
        // Three values are neither a setpoint (4) nor a preview (N·4): dropped. Sent until the
        // node has rejected one (its subscription may match the new publisher late) or the
        // run ends.
        while node.stats().references_rejected == 0 && !run.is_finished() {
            refs.publish(&[0.1, 0.0, 0.1]).unwrap();
            std::thread::sleep(Duration::from_millis(20));
        }
        run.join().unwrap()
    })
    .unwrap();

    let stats = node.stats();
    node.shutdown();
    let run = summary.run;
    assert!(
        run.cycles >= 280 && run.cycles <= 320,
        "3 s at 100 Hz: {run:?}"
    );
    assert!(
        run.optimal as f64 >= 0.95 * run.cycles as f64,
        "optimal cycles: {run:?}"
    );
    assert_eq!(run.holds, 0, "{run:?}");
    assert!(run.all_finite);
    // The arm stays up and follows the 0.05 rad sine (the start-up transient included: the
    // simulation's own RMS over the same 3 s is 0.008 rad).
    assert!(run.max_abs_position < 0.15, "{run:?}");
    assert!(run.aligned_position_rms < 0.02, "{run:?}");
    assert!(run.max_effort_rate <= 10.0 * 1.01, "rate limit: {run:?}");
    assert_eq!(summary.diagnostics_rejected, 0);
    assert_eq!(summary.commands_rejected, 0);
    assert!(summary.commands_received >= 280, "{summary:?}");
    assert!(stats.parameter_sets_accepted >= 1, "{stats:?}");
    assert!(stats.parameter_sets_refused >= 1, "{stats:?}");
    assert!(stats.references_rejected >= 1, "{stats:?}");
    assert!(stats.controller.retunes_applied >= 1, "{stats:?}");
    // Every cycle's diagnostics went out (none dropped between the threads) and the hardware
    // side recorded all it received.
    assert_eq!(stats.diagnostics_dropped, 0, "{stats:?}");
    assert!(stats.diagnostics_published >= run.cycles, "{stats:?}");
}

#[test]
fn the_hardware_side_alone_says_that_no_controller_answers() {
    let mut o = options(162);
    o.connect_timeout = Duration::from_millis(800);
    let mut hw = LiveHardware::new(tracking(1.0), o).unwrap();
    match hw.wait_for_controller(&AtomicBool::new(false)) {
        Err(e @ LiveError::NoController { .. }) => {
            let m = e.to_string();
            assert!(m.contains("/effort_controller/commands"), "{m}");
            assert!(m.contains("ROS_DOMAIN_ID (162)"), "{m}");
        }
        other => panic!("expected NoController, got {other:?}"),
    }
}

/// One command starts both sides in two processes and writes the run's folder.
#[test]
fn rrbot_live_runs_the_controller_in_a_second_process_and_records_the_run() {
    let dir = temp("both");
    let o = rrbot(&[
        "live",
        "--duration",
        "2",
        "--domain-id",
        "163",
        "--no-plots",
        "-o",
        dir.to_str().unwrap(),
    ]);
    let (out, err) = (stdout(&o), stderr(&o));
    assert!(o.status.success(), "stdout: {out}\nstderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    // The controller ran in the child and said so when it stopped.
    assert!(
        err.contains("rrbot live (controller): node /mpc_controller"),
        "{err}"
    );
    assert!(
        err.contains("rrbot live (controller):") && err.contains("ticks"),
        "{err}"
    );
    assert!(out.contains("over DDS:"), "{out}");
    assert!(dir.join("bag/metadata.yaml").exists());
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("diagnostics recorded"), "{report}");
    // The bag reads back like a simulated run's.
    let run = mpc_report::RunData::load(dir.join("bag")).unwrap();
    let r = mpc_report::Report::new(&[run], &mpc_report::ReportOptions::default()).unwrap();
    let m = &r.runs[0];
    assert!(m.cycles >= 180, "{m:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_live_arguments_name_the_option() {
    let o = rrbot(&["live", "--connect-timeout", "0"]);
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(err.contains("--connect-timeout"), "{err}");
    let o = rrbot(&[
        "live",
        "--role",
        "controller",
        "--namespace",
        "not a namespace",
    ]);
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(err.contains("namespace"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// Bound on waiting for an event of a child process (discovery, a line on stderr).
const EVENT: Duration = Duration::from_secs(30);

/// Starts `rrbot` with `args`, stdout and stderr piped; a thread forwards stderr line by line
/// so that a test can wait for what the process says.
fn spawn_rrbot(args: &[&str]) -> (std::process::Child, std::sync::mpsc::Receiver<String>) {
    use std::io::BufRead;
    use std::process::Stdio;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_rrbot"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = std::io::BufReader::new(child.stderr.take().unwrap());
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in stderr.lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    (child, rx)
}

/// Collects stderr lines into `seen` until one contains `marker` (true) or [`EVENT`] passes
/// or the stream ends (false).
fn wait_for_line(
    lines: &std::sync::mpsc::Receiver<String>,
    marker: &str,
    seen: &mut String,
) -> bool {
    let end = std::time::Instant::now() + EVENT;
    while let Some(left) = end.checked_duration_since(std::time::Instant::now()) {
        match lines.recv_timeout(left) {
            Ok(line) => {
                seen.push_str(&line);
                seen.push('\n');
                if line.contains(marker) {
                    return true;
                }
            }
            Err(_) => return false,
        }
    }
    false
}

/// Sends SIGINT (what Ctrl-C sends) to a process.
fn interrupt(pid: u32) {
    let ok = std::process::Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -INT {pid}");
}

/// Ctrl-C in the middle of a run: the hardware side stops, writes the folder of what it
/// recorded and says the run was stopped early; its controller child stops with it.
#[test]
fn ctrl_c_stops_a_live_run_and_keeps_what_was_recorded() {
    let dir = temp("interrupted");
    let (child, lines) = spawn_rrbot(&[
        "live",
        "--duration",
        "60",
        "--domain-id",
        "166",
        "--no-plots",
        "-o",
        dir.to_str().unwrap(),
    ]);
    // Discovery is awaited as an event; then two seconds of control at 100 Hz, four times
    // the 50 cycles asserted below.
    let mut err = String::new();
    let running = wait_for_line(&lines, "controller answered", &mut err);
    if running {
        std::thread::sleep(Duration::from_secs(2));
    }
    interrupt(child.id());
    let o = child.wait_with_output().unwrap();
    err.extend(lines.iter().map(|l| l + "\n"));
    assert!(running, "the controller never answered: {err}");
    let out = stdout(&o);
    assert!(o.status.success(), "stdout: {out}\nstderr: {err}");
    assert!(err.contains("stopped after"), "{err}");
    assert!(out.contains("the run was stopped early"), "{out}");
    // The controller child printed its counters as it stopped (its stdin closed).
    assert!(
        err.contains("rrbot live (controller):") && err.contains("ticks"),
        "{err}"
    );
    let run = mpc_report::RunData::load(dir.join("bag")).unwrap();
    let r = mpc_report::Report::new(&[run], &mpc_report::ReportOptions::default()).unwrap();
    assert!(r.runs[0].cycles >= 50, "{:?}", r.runs[0]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--role controller` runs until Ctrl-C, then prints its counters and exits cleanly.
#[test]
fn ctrl_c_stops_the_controller_role_cleanly() {
    let (child, lines) = spawn_rrbot(&["live", "--role", "controller", "--domain-id", "167"]);
    // The node says it waits for joint states once Ctrl-C is handled.
    let mut err = String::new();
    let started = wait_for_line(&lines, "waiting for joint states", &mut err);
    interrupt(child.id());
    let o = child.wait_with_output().unwrap();
    err.extend(lines.iter().map(|l| l + "\n"));
    assert!(started, "the controller never started: {err}");
    assert!(o.status.success(), "{err}");
    assert!(err.contains("ticks"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
