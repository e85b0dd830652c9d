//! What the arm tests share: the example-robot-data URDFs under the workspace's one skip
//! policy, running the binary, scratch paths.
#![allow(dead_code)]

use model_urdf::example_robots::{self as erd};
use mpc_sim::robot::Robot;
use mpc_sim::scenario::{Overrides, Scenario};
use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::Arc;

/// The installed description `relative` (e.g. [`erd::UR5`]), or `None` after printing
/// SKIPPED (outside CI; in CI a missing package fails the test).
pub fn urdf(relative: &str) -> Option<PathBuf> {
    erd::installed(relative)
}

/// The arm's preset from its installed URDF.
pub fn robot(relative: &str, tip_link: Option<&str>) -> Option<Arc<Robot>> {
    let path = urdf(relative)?;
    let options = model_urdf::ChainOptions {
        tip_link: tip_link.map(String::from),
        ..Default::default()
    };
    Some(mpc_sim::arm::load(&path, &options).unwrap().shared())
}

/// The arm's default scenario for `duration` s at `rate` Hz.
pub fn defaults(robot: &Arc<Robot>, duration: f64, rate: f64) -> Scenario {
    let o = Overrides {
        duration: Some(duration),
        rate: Some(rate),
        ..Default::default()
    };
    Scenario::defaults(robot, &robot.name, &o).unwrap()
}

/// Runs the `mpc-sim` binary with `args` in the temporary directory.
pub fn mpc_sim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpc-sim"))
        .args(args)
        .current_dir(std::env::temp_dir())
        .output()
        .expect("the mpc-sim binary runs")
}

/// Its stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Its stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Fails cleanly: non-zero exit, an error naming `needle`, no panic.
pub fn assert_clean_failure(o: &Output, needle: &str) {
    let e = stderr(o);
    assert!(!o.status.success(), "expected failure, stderr: {e}");
    assert!(e.contains(needle), "stderr should name `{needle}`: {e}");
    assert!(!e.contains("panicked"), "stderr: {e}");
}

/// A path in the temporary directory, unique to this test process and `name`, removed if a
/// previous run left it.
pub fn temp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("mpc-sim-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    let _ = std::fs::remove_file(&p);
    p
}
