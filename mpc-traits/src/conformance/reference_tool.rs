//! One policy for tests that check our output against an independent reference tool (a
//! Python package, a program) that may not be installed:
//!
//! - tool present: the test runs;
//! - tool missing and the environment variable `CI` is set (to anything but empty, `false`
//!   or `0`, as CI services set `CI=true`): the test **fails**, naming the install command —
//!   in CI a reference check must run, not silently pass;
//! - tool missing elsewhere: the test prints `SKIPPED: <why>; install with: <command>` on
//!   stderr and passes (returns early).
//!
//! The SKIPPED line is written to the process's stderr directly, not through `eprintln!`,
//! so that the test harness's output capture does not hide it for a passing test.
//!
//! ```no_run
//! use mpc_traits::conformance::reference_tool;
//! // In a #[test]:
//! if !reference_tool::python_modules(&["rosbags"], "python3 -m pip install rosbags") {
//!     return; // SKIPPED (outside CI)
//! }
//! // ... run the check with the reference tool ...
//! ```
//!
//! This module depends on nothing but `std`, so it can move with the test kit.

use std::io::Write;
use std::process::{Command, Stdio};
use std::thread;

/// True when running in CI: `CI` is set to anything but empty, `false` or `0`.
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| ci_value_means_ci(&v))
}

fn ci_value_means_ci(v: &str) -> bool {
    let v = v.trim();
    !v.is_empty() && !v.eq_ignore_ascii_case("false") && v != "0"
}

/// What to do about a reference tool that is not available.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Missing {
    /// Fail the test (in CI).
    Fail,
    /// Say SKIPPED and pass (elsewhere).
    Skip,
}

/// The policy: [`Missing::Fail`] in CI, [`Missing::Skip`] elsewhere.
pub fn policy(ci: bool) -> Missing {
    if ci {
        Missing::Fail
    } else {
        Missing::Skip
    }
}

/// The line a skipped test prints.
pub fn skipped_line(why: &str, install: &str) -> String {
    format!("SKIPPED: {why}; install with: {install}")
}

/// Applies the policy to a tool whose availability is known: `true` = run the test;
/// `false` = the caller returns (SKIPPED was printed). Panics (fails the test) in CI when
/// the tool is missing. `why` says what is missing and what did not run.
pub fn require(available: bool, why: &str, install: &str) -> bool {
    if available {
        return true;
    }
    match policy(in_ci()) {
        Missing::Fail => {
            panic!("{why}; a reference tool is required in CI (CI is set), install with: {install}")
        }
        Missing::Skip => {
            let _ = writeln!(std::io::stderr(), "{}", skipped_line(why, install));
            false
        }
    }
}

/// True when `python3` can import every module in `modules`.
pub fn python_can_import(modules: &[&str]) -> bool {
    let script = modules
        .iter()
        .map(|m| format!("import {m}"))
        .collect::<Vec<_>>()
        .join("; ");
    Command::new("python3")
        .args(["-c", &script])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// [`require`] for Python modules: `true` when `python3` imports all of `modules`.
pub fn python_modules(modules: &[&str], install: &str) -> bool {
    require(
        python_can_import(modules),
        &format!(
            "python3 with `{}` is not available, so this check against it did not run",
            modules.join("`, `")
        ),
        install,
    )
}

/// Runs `python3 -c script` with `input` on its standard input and returns its standard output:
/// how a test asks a Python reference (Pinocchio, …) for its numbers. Call it after
/// [`python_modules`] said the modules are there. Panics (fails the test) when `python3` does
/// not start, exits unsuccessfully (the panic carries its stderr) or prints other than UTF-8.
/// Costs one `python3` process; `input` is written from a second thread, so a script that
/// prints before it has read everything cannot deadlock against a full pipe.
pub fn python_output(script: &str, input: &str) -> String {
    let mut child = Command::new("python3")
        .args(["-c", script])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 starts");
    let mut stdin = child.stdin.take().expect("the child's stdin is piped");
    let input = input.to_owned();
    let writer = thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output().expect("python3 runs to its end");
    let written = writer.join().expect("the stdin writer does not panic");
    assert!(
        out.status.success(),
        "the Python reference script failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    written.expect("the Python reference script reads its input");
    String::from_utf8(out.stdout).expect("the Python reference script prints UTF-8")
}

/// True when `program` runs (`program args…` exits successfully), e.g. `("cmake", &["--version"])`.
pub fn program_runs(program: &str, args: &[&str]) -> bool {
    Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ci_values() {
        for v in ["true", "1", "yes", "TRUE"] {
            assert!(ci_value_means_ci(v), "{v}");
        }
        for v in ["", "false", "False", "0", " "] {
            assert!(!ci_value_means_ci(v), "{v:?}");
        }
    }

    #[test]
    fn policy_fails_in_ci_and_skips_elsewhere() {
        assert_eq!(policy(true), Missing::Fail);
        assert_eq!(policy(false), Missing::Skip);
        assert_eq!(
            skipped_line("x is missing", "pip install x"),
            "SKIPPED: x is missing; install with: pip install x"
        );
    }

    #[test]
    fn an_available_tool_runs_and_a_missing_module_is_detected() {
        assert!(require(true, "never printed", "nothing"));
        assert!(!python_can_import(&["no_such_module_mpc_reference_tool"]));
        assert!(!program_runs("no-such-program-mpc-reference-tool", &[]));
    }

    #[test]
    fn python_output_feeds_stdin_and_returns_stdout_or_fails_with_stderr() {
        let python = program_runs("python3", &["--version"]);
        if !require(python, "python3 is not available", "install python3") {
            return;
        }
        let script = "import sys\nfor line in sys.stdin: print(2 * int(line))";
        assert_eq!(python_output(script, "1\n20\n"), "2\n40\n");
        let failed = std::panic::catch_unwind(|| python_output("raise SystemExit('no')", ""));
        let message = *failed.unwrap_err().downcast::<String>().unwrap();
        assert!(
            message.contains("failed") && message.contains("no"),
            "{message}"
        );
    }
}
