//! What the binary's tests share: running `rrbot`, reading its output, scratch folders.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs the `rrbot` binary with `args` in the temporary directory.
pub fn rrbot(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rrbot"))
        .args(args)
        .current_dir(std::env::temp_dir())
        .output()
        .expect("the rrbot binary runs")
}

/// Its stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Its stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A path in the temporary directory, unique to this test process and `name`, removed if a
/// previous run left it.
pub fn temp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("rrbot-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    let _ = std::fs::remove_file(&p);
    p
}
