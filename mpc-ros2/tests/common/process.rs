//! The node as a separate process (the `mpc_controller_node` binary) and Python peers, each
//! with a hard time limit and its output collected line by line while it runs.

use std::io::{BufRead, BufReader, Read};
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A scratch directory for one test, removed on drop.
pub struct Scratch(pub PathBuf);

impl Scratch {
    pub fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("mpc_ros2_{tag}_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    /// Writes the test controller's parameters (see `controller_yaml`) and returns the path.
    pub fn params(&self) -> PathBuf {
        let path = self.0.join("mpc.yaml");
        std::fs::write(&path, super::controller_yaml()).unwrap();
        path
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A child process whose stderr is read into `lines` as it comes (so a test can wait for a
/// line); killed on drop if still running.
pub struct Proc {
    pub child: Child,
    pub lines: Arc<Mutex<Vec<String>>>,
    reader: Option<std::thread::JoinHandle<()>>,
}

impl Proc {
    pub fn spawn(mut cmd: Command) -> Self {
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("{cmd:?} does not start: {e}"));
        let lines = Arc::new(Mutex::new(Vec::new()));
        let stderr = child.stderr.take().unwrap();
        let l = lines.clone();
        let reader = std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                l.lock().unwrap().push(line);
            }
        });
        Self {
            child,
            lines,
            reader: Some(reader),
        }
    }

    /// The node binary on `domain` with the test controller's parameters, logging at `info`.
    pub fn node(scratch: &Scratch, domain: u16, extra: &[&str]) -> Self {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_mpc_controller_node"));
        cmd.arg("--params")
            .arg(scratch.params())
            .args(["--domain-id", &domain.to_string()])
            .args(extra);
        Self::spawn(cmd)
    }

    /// Waits until a stderr line contains `needle`; returns it.
    pub fn wait_line(&self, needle: &str, timeout: Duration) -> Option<String> {
        super::eventually(timeout, || {
            self.lines
                .lock()
                .unwrap()
                .iter()
                .find(|l| l.contains(needle))
                .cloned()
        })
    }

    /// How many stderr lines contain `needle`.
    pub fn count_lines(&self, needle: &str) -> usize {
        self.lines
            .lock()
            .unwrap()
            .iter()
            .filter(|l| l.contains(needle))
            .count()
    }

    /// Everything on stderr so far.
    pub fn stderr(&self) -> String {
        self.lines.lock().unwrap().join("\n")
    }

    /// Waits up to `timeout` for the process to end (killing it after that); returns its status
    /// (`None` = it had to be killed) and its stdout.
    pub fn finish(&mut self, timeout: Duration) -> (Option<ExitStatus>, String) {
        let end = Instant::now() + timeout;
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break Some(s);
            }
            if Instant::now() >= end {
                let _ = self.child.kill();
                let _ = self.child.wait();
                break None;
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut out = String::new();
        if let Some(mut o) = self.child.stdout.take() {
            let _ = o.read_to_string(&mut out);
        }
        if let Some(r) = self.reader.take() {
            let _ = r.join();
        }
        (status, out)
    }

    /// Sends `signal` (e.g. `INT`, `TERM`) with `kill(1)`.
    pub fn signal(&self, signal: &str) {
        send_signal(self.child.id(), signal);
    }
}

/// Sends `signal` to `pid` with `kill(1)` (the crate forbids `unsafe`, so no libc call).
pub fn send_signal(pid: u32, signal: &str) {
    let ok = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(pid.to_string())
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "kill -{signal} {pid} failed");
}

impl Drop for Proc {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// The environment of an rclpy peer on `domain`: Fast DDS (rmw_fastrtps_cpp, Jazzy's default),
/// localhost discovery as the node's default.
pub fn rclpy_env(cmd: &mut Command, domain: u16) {
    cmd.env("ROS_DOMAIN_ID", domain.to_string())
        .env("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env_remove("ROS_LOCALHOST_ONLY")
        .env_remove("ROS_STATIC_PEERS")
        .env_remove("FASTRTPS_DEFAULT_PROFILES_FILE")
        .env("PYTHONUNBUFFERED", "1");
}

/// Runs `tests/<script>` with `args` under python3 as an rclpy peer on `domain`; parses the one
/// JSON line it prints. Returns (exit code, report, stderr).
pub fn run_rclpy_peer(
    script: &str,
    domain: u16,
    args: &[&str],
    timeout: Duration,
) -> (Option<i32>, serde_json::Value, String) {
    let mut cmd = Command::new("python3");
    cmd.arg(format!("{}/tests/{script}", env!("CARGO_MANIFEST_DIR")))
        .args(args);
    run_peer(cmd, domain, timeout)
}

/// Runs a peer command (a Python script and its arguments, maybe behind a shell that sets
/// up its environment first) as an rclpy peer on `domain`; parses the one JSON line it
/// prints. Returns (exit code, report, stderr).
pub fn run_peer(
    mut cmd: Command,
    domain: u16,
    timeout: Duration,
) -> (Option<i32>, serde_json::Value, String) {
    rclpy_env(&mut cmd, domain);
    let mut p = Proc::spawn(cmd);
    let (status, out) = p.finish(timeout);
    let err = p.stderr();
    let report = out
        .lines()
        .rev()
        .find_map(|l| serde_json::from_str(l.trim()).ok())
        .unwrap_or_else(|| {
            panic!("peer printed no JSON; status {status:?}\nstdout: {out}\nstderr: {err}")
        });
    (status.and_then(|s| s.code()), report, err)
}

/// Every check the peer reports must hold; prints the report either way.
pub fn assert_checks(report: &serde_json::Value, code: Option<i32>, node: &Proc, peer_err: &str) {
    println!("rclpy peer report: {report:#}");
    let failed: Vec<&String> = report["checks"]
        .as_object()
        .expect("checks")
        .iter()
        .filter(|(_, ok)| ok != &&serde_json::Value::Bool(true))
        .map(|(name, _)| name)
        .collect();
    assert!(
        failed.is_empty() && code == Some(0),
        "failed checks {failed:?} (exit {code:?})\nreport: {report:#}\npeer stderr: {peer_err}\nnode stderr:\n{}",
        node.stderr()
    );
}
