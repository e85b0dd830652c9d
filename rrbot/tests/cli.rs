//! The `rrbot` binary: errors name what is wrong and exit non-zero without a panic; the
//! subcommands produce what they promise.

mod common;

use common::{rrbot, stderr, stdout, temp};
use std::process::{Command, Output};

/// Fails cleanly: non-zero exit, `rrbot: error:` naming `needle`, no panic.
fn assert_clean_failure(o: &Output, needle: &str) {
    let e = stderr(o);
    assert!(!o.status.success(), "expected failure, stderr: {e}");
    assert!(e.contains("rrbot: error:"), "stderr: {e}");
    assert!(e.contains(needle), "stderr should name `{needle}`: {e}");
    assert!(!e.contains("panicked"), "stderr: {e}");
}

#[test]
fn missing_file_is_named() {
    let o = rrbot(&["sim", "--config", "/nonexistent/scenario.yaml"]);
    assert_clean_failure(&o, "/nonexistent/scenario.yaml");
    let o = rrbot(&["report", "--bags", "/nonexistent/bag"]);
    assert_clean_failure(&o, "/nonexistent/bag");
}

#[test]
fn bad_scenario_name_lists_the_known_ones() {
    let o = rrbot(&["sim", "--scenario", "sead", "--duration", "0.1"]);
    assert_clean_failure(&o, "unknown scenario `sead`");
    assert!(stderr(&o).contains("seed, hard-baseline, tracking"));
}

#[test]
fn malformed_configs_name_the_problem() {
    let bad_yaml = temp("bad.yaml");
    std::fs::write(&bad_yaml, "mpc_controller:\n  ros__parameters: [1, 2\n").unwrap();
    let o = rrbot(&["sim", "--config", bad_yaml.to_str().unwrap()]);
    assert_clean_failure(&o, "not valid YAML");

    let tracking = include_str!("../config/tracking.yaml");
    let cases = [
        (
            "Q_diag: [100.0, 300.0, 100.0, 300.0]",
            "Q_diag: [100.0, -1.0, 100.0, 300.0]",
            "Q_diag[1]",
        ),
        ("duration: 65.0", "duration: -3", "sim.duration"),
        ("frequency: 0.5", "frequncy: 0.5", "frequncy"),
        ("R_diag: [0.05, 0.05]", "R_diag: [0.05, \"x\"]", "R_diag"),
        ("update_rate: 100", "update_rate: 333", "update_rate"),
    ];
    for (i, (from, to, needle)) in cases.iter().enumerate() {
        let f = temp(&format!("bad{i}.yaml"));
        assert!(tracking.contains(from), "{from}");
        std::fs::write(&f, tracking.replace(from, to)).unwrap();
        let o = rrbot(&["sim", "--config", f.to_str().unwrap()]);
        assert_clean_failure(&o, needle);
        assert!(
            stderr(&o).contains(f.to_str().unwrap()),
            "names the file: {}",
            stderr(&o)
        );
        std::fs::remove_file(&f).ok();
    }
    std::fs::remove_file(&bad_yaml).ok();
}

#[test]
fn a_horizon_too_large_for_memory_is_refused_at_configure_not_an_abort() {
    // Once "memory allocation of 25600000000 bytes failed" inside CondensedQp::new.
    let tracking = include_str!("../config/tracking.yaml");
    let f = temp("horizon10000.yaml");
    let text = tracking.replace("prediction_horizon: 20", "prediction_horizon: 10000");
    assert_ne!(text, tracking);
    std::fs::write(&f, text).unwrap();
    // The default (riccati: its working-set factor is quadratic in N) and a QP backend on
    // each formulation.
    for (solver, formulation) in [
        ("riccati", None),
        ("activeset", Some("condensed")),
        ("activeset", Some("sparse")),
    ] {
        let mut args = vec!["solve", "--config", f.to_str().unwrap(), "--solver", solver];
        if let Some(kind) = formulation {
            args.extend(["--formulation", kind]);
        }
        let o = rrbot(&args);
        assert_clean_failure(&o, "prediction_horizon = 10000");
        let e = stderr(&o);
        let needles = [solver, "max_solver_memory_mb = 1024", "GB"];
        for needle in needles.into_iter().chain(formulation) {
            assert!(e.contains(needle), "names `{needle}`: {e}");
        }
    }
    std::fs::remove_file(&f).ok();
}

#[test]
fn bad_arguments_are_refused() {
    let o = rrbot(&["solve", "--x0", "0,zero,0,0"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("`zero`"), "{}", stderr(&o));
    let o = rrbot(&["solve", "--x0", "0,0,0"]);
    assert_clean_failure(&o, "x0");
    let o = rrbot(&["sim", "--solver", "qpoases"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("qpoases"));
}

#[test]
fn sim_writes_its_folder_and_report_reads_it() {
    let out = temp("sim");
    let o = rrbot(&["sim", "--duration", "0.5", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("tracking"), "{text}");
    assert!(text.contains(out.to_str().unwrap()));
    for f in [
        "bag/metadata.yaml",
        "bag/bag_0.mcap",
        "scenario.yaml",
        "report.md",
        "tracking_dashboard.png",
        "tracking_dashboard.svg",
        "tracking_latency.png",
        "tracking_latency.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // The same folder again: refused, not overwritten.
    let again = rrbot(&["sim", "--duration", "0.5", "--out", out.to_str().unwrap()]);
    assert_clean_failure(&again, "already exists");

    let o = rrbot(&["report", "--bags", out.join("bag").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("aggregate"));
    assert!(stdout(&o).contains(" 50 "), "50 cycles: {}", stdout(&o));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn solve_prints_one_cycle_as_json() {
    let o = rrbot(&[
        "solve",
        "--scenario",
        "tracking",
        "--x0",
        "0.02,0,-0.01,0",
        "--reference",
        "0,0,0,0",
        "--u-prev",
        "0,0",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["status"], "Solved");
    assert_eq!(v["u0"].as_array().unwrap().len(), 2);
    assert_eq!(v["inputs"].as_array().unwrap().len(), 20);
    assert_eq!(v["slacks"].as_array().unwrap().len(), 20);
    assert!(v["iterations"].as_u64().is_some());
    assert!(v["objective"].as_f64().unwrap() > 0.0);
    // The rate bound holds: |u0 - u_prev| <= 10 N m/s * 0.01 s.
    for u in v["u0"].as_array().unwrap() {
        assert!(u.as_f64().unwrap().abs() <= 0.1 + 1e-9);
    }
}

#[test]
fn bench_alternates_and_compares() {
    let out = temp("bench");
    let o = rrbot(&[
        "bench",
        "--solvers",
        "activeset,clarabel",
        "--runs",
        "2",
        "--duration",
        "0.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("B/A") && text.contains("B−A"), "{text}");
    assert!(text.contains("tracking/clarabel/condensed"));
    // Alternating order: A1 B1 A2 B2.
    let log = stderr(&o);
    let order: Vec<usize> = ["A = tracking/activeset", "B = tracking/clarabel"]
        .iter()
        .flat_map(|p| log.match_indices(p).map(|(i, _)| i).collect::<Vec<_>>())
        .collect();
    assert_eq!(order.len(), 4, "{log}");
    let a: Vec<usize> = log.match_indices("A = ").map(|(i, _)| i).collect();
    let b: Vec<usize> = log.match_indices("B = ").map(|(i, _)| i).collect();
    assert!(a[0] < b[0] && b[0] < a[1] && a[1] < b[1], "{log}");
    for v in [
        "tracking-activeset-condensed",
        "tracking-clarabel-condensed",
    ] {
        for r in ["run_01", "run_02"] {
            assert!(out.join(v).join(r).join("metadata.yaml").is_file());
        }
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn help_explains_every_subcommand() {
    let o = rrbot(&["--help"]);
    let h = stdout(&o);
    for s in ["sim", "report", "bench", "solve", "model"] {
        assert!(h.contains(s), "{h}");
    }
    let o = rrbot(&["sim", "--help"]);
    let h = stdout(&o);
    for flag in [
        "--scenario",
        "--config",
        "--solver",
        "--formulation",
        "--duration",
        "--rate",
        "--out",
        "--realtime",
    ] {
        assert!(h.contains(flag), "{flag}: {h}");
    }
}

/// `rrbot model | head -1`, `rrbot solve | head -1`: a reader that goes away ends the output
/// quietly (exit 0, no panic message), as Unix tools do.
#[test]
fn a_closed_stdout_pipe_ends_the_output_without_a_panic() {
    use std::process::Stdio;
    for args in [&["model"][..], &["solve"][..]] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_rrbot"))
            .args(args)
            .current_dir(std::env::temp_dir())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the rrbot binary runs");
        // Close the read end before the program writes: its write meets a broken pipe.
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let e = stderr(&o);
        assert!(!e.contains("panicked"), "{args:?}: {e}");
        assert!(o.status.success(), "{args:?}: {e}");
    }
}

/// `--rt-priority` is for paced runs, in SCHED_FIFO's range; a valid one is applied or the
/// system's refusal is reported, and the run goes on either way.
#[test]
fn rt_priority_is_checked_and_applied_or_refused_aloud() {
    let o = rrbot(&["sim", "--rt-priority", "10", "--duration", "0.05"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--realtime"), "{}", stderr(&o));
    let o = rrbot(&[
        "sim",
        "--realtime",
        "--rt-priority",
        "0",
        "--duration",
        "0.05",
    ]);
    assert_clean_failure(&o, "--rt-priority");
    let out = temp("rt");
    let o = rrbot(&[
        "sim",
        "--realtime",
        "--rt-priority",
        "10",
        "--duration",
        "0.1",
        "--no-plots",
        "-o",
        out.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("SCHED_FIFO"), "{e}");
    let _ = std::fs::remove_dir_all(&out);
}
