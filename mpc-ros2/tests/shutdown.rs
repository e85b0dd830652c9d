//! SIGINT and SIGTERM end the node binary cleanly: it exits 0 within a bound, prints its final
//! summary line, and publishes no command after it — also when a script started it in the
//! background, where a non-interactive shell leaves SIGINT ignored for the job.

mod common;

use common::process::{send_signal, Proc, Scratch};
use common::{eventually, Plant};
use std::process::Command;
use std::time::Duration;

/// Runs the node against a plant until it commands, signals it, and checks the clean end.
/// `background`: start it through `bash -c 'node … & wait'` and signal the node's pid.
fn signal_ends_cleanly(domain: u16, signal: &str, background: bool) {
    let scratch = Scratch::new(&format!("shutdown_{domain}"));
    let plant = Plant::start(domain, [0.0; 4]);
    let pid_file = scratch.0.join("node.pid");
    let mut node = if background {
        let mut cmd = Command::new("bash");
        cmd.arg("-c")
            .arg(r#""$0" --params "$1" --domain-id "$2" & echo $! > "$3"; wait $!"#)
            .arg(env!("CARGO_BIN_EXE_mpc_controller_node"))
            .arg(scratch.params())
            .arg(domain.to_string())
            .arg(&pid_file);
        Proc::spawn(cmd)
    } else {
        Proc::node(&scratch, domain, &[])
    };
    let pid = if background {
        eventually(Duration::from_secs(10), || {
            std::fs::read_to_string(&pid_file)
                .ok()
                .and_then(|s| s.trim().parse::<u32>().ok())
        })
        .expect("the script wrote the node's pid")
    } else {
        node.child.id()
    };
    let commanding = eventually(Duration::from_secs(30), || {
        (plant.commands_seen() > 20).then_some(())
    });
    assert!(commanding.is_some(), "{}", node.stderr());

    send_signal(pid, signal);
    let (status, _) = node.finish(Duration::from_secs(20));
    assert!(
        status.is_some_and(|s| s.success()),
        "{signal} ended the node with {status:?}\n{}",
        node.stderr()
    );
    let summary = node
        .wait_line(
            "mpc_controller_node: stopped (SIGINT/SIGTERM)",
            Duration::ZERO,
        )
        .unwrap_or_else(|| panic!("no summary line:\n{}", node.stderr()));
    println!("{summary}");
    assert_eq!(
        node.stderr().lines().last(),
        Some(summary.as_str()),
        "the summary is the last line"
    );
    // Nothing is published after the end: the plant's command count stays where it was.
    let seen = plant.commands_seen();
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(
        plant.commands_seen(),
        seen,
        "a command arrived after the node ended"
    );
}

#[test]
fn sigint_ends_the_node_cleanly() {
    signal_ends_cleanly(184, "INT", false);
}

#[test]
fn sigterm_ends_the_node_cleanly() {
    signal_ends_cleanly(186, "TERM", false);
}

#[test]
fn sigint_ends_the_node_started_in_the_background_by_a_script() {
    signal_ends_cleanly(187, "INT", true);
}

#[test]
fn sigterm_ends_the_node_started_in_the_background_by_a_script() {
    signal_ends_cleanly(188, "TERM", true);
}
