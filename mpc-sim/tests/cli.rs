//! The `mpc-sim` binary's closed-loop subcommands on a UR5: `sim` writes the same folder as
//! `rrbot sim`, `report` reads it, `bench` compares variants, `solve` prints one cycle.

mod common;

use common::{mpc_sim, stderr, stdout, temp};
use model_urdf::example_robots as erd;

fn ur5() -> Option<String> {
    common::urdf(erd::UR5).map(|p| p.to_string_lossy().into_owned())
}

#[test]
fn sim_writes_its_folder_and_report_reads_it() {
    let Some(ur5) = ur5() else { return };
    let out = temp("sim");
    let o = mpc_sim(&[
        "sim",
        "--urdf",
        &ur5,
        "--duration",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("ur5"), "{text}");
    for f in [
        "bag/metadata.yaml",
        "bag/bag_0.mcap",
        "scenario.yaml",
        "report.md",
        "ur5_dashboard.png",
        "ur5_latency.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let meta = std::fs::read_to_string(out.join("bag/metadata.yaml")).unwrap();
    assert!(meta.contains("mpc_sim.scenario"), "{meta}");
    let o = mpc_sim(&["report", "--bags", out.join("bag").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains(" 50 "), "50 cycles: {}", stdout(&o));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn bench_runs_variants_side_by_side_with_update_times_and_rms() {
    let Some(ur5) = ur5() else { return };
    let out = temp("bench");
    let o = mpc_sim(&[
        "bench",
        "--urdf",
        &ur5,
        "--solvers",
        "activeset",
        "--rates",
        "100,200",
        "--runs",
        "1",
        "--duration",
        "0.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for needle in [
        "median update (µs)",
        "P99 update (µs)",
        "median feedback (µs)",
        "same-instant RMS (rad)",
        "ur5/activeset/condensed@200Hz",
        "B/A",
    ] {
        assert!(text.contains(needle), "{needle}: {text}");
    }
    std::fs::remove_dir_all(&out).ok();
    // The fixed and a re-linearised model side by side in one run.
    let o = mpc_sim(&[
        "bench",
        "--urdf",
        &ur5,
        "--prediction-models",
        "fixed,along_plan",
        "--runs",
        "1",
        "--duration",
        "0.05",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("along_plan"), "{text}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn solve_prints_one_cycle_of_the_arm() {
    let Some(ur5) = ur5() else { return };
    let o = mpc_sim(&["solve", "--urdf", &ur5, "--compact"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["status"], "Solved");
    assert_eq!(v["u0"].as_array().unwrap().len(), 6);
    assert_eq!(v["predicted_states"].as_array().unwrap().len(), 20);
}

/// A double integrator of the user's own (`A_data`/`B_data`, no URDF) with an output cost on
/// the position, a soft row on the velocity and a hard terminal set on the position.
const OWN_MODEL: &str = "prediction_horizon: 5\ndt: 0.1\nA_data: [1.0, 0.1, 0.0, 1.0]\n\
B_data: [0.005, 0.1]\nQ_diag: [0.0, 0.1]\nR_diag: [0.01]\ninput_lower: [-1.0]\n\
input_upper: [1.0]\nC_data: [1.0, 0.0]\nW_diag: [10.0]\nG_data: [0.0, 1.0]\n\
constraint_lower: [-0.2]\nconstraint_upper: [0.2]\nconstraint_soft_indices: [0]\n\
terminal_G_data: [1.0, 0.0]\nterminal_upper: [10.0]\n";

#[test]
fn solve_config_prints_the_whole_plan_of_a_users_own_model() {
    let dir = temp("solve-config");
    std::fs::create_dir_all(&dir).unwrap();
    for (solver, lower) in [("activeset", 0.05), ("clarabel", 0.05), ("activeset", 5.0)] {
        let file = dir.join("own.yaml");
        std::fs::write(&file, format!("{OWN_MODEL}terminal_lower: [{lower}]\n")).unwrap();
        let args = [
            "solve",
            "--config",
            file.to_str().unwrap(),
            "--solver",
            solver,
        ];
        let o = mpc_sim(
            &[
                &args[..],
                &["--x0", "0.0,0.1", "--reference", "0.3", "--compact"],
            ]
            .concat(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        if lower > 1.0 {
            // 5 m in 0.5 s at 1 m/s² is out of reach: the hard terminal set is infeasible.
            assert_eq!(v["status"], "PrimalInfeasible", "{v}");
            continue;
        }
        assert_eq!(v["status"], "Solved", "{v}");
        let (u, x) = (v["u"].as_array().unwrap(), v["x"].as_array().unwrap());
        assert_eq!(
            (u.len(), x.len(), v["slacks"].as_array().unwrap().len()),
            (5, 6, 5)
        );
        let at = |m: &serde_json::Value, i: usize| m[i].as_f64().unwrap();
        assert_eq!((at(&x[0], 0), at(&x[0], 1)), (0.0, 0.1));
        for k in 0..5 {
            let (p, vel, f) = (at(&x[k], 0), at(&x[k], 1), at(&u[k], 0));
            assert!((at(&x[k + 1], 0) - (p + 0.1 * vel + 0.005 * f)).abs() < 1e-9);
            assert!((at(&x[k + 1], 1) - (vel + 0.1 * f)).abs() < 1e-9);
        }
        assert!(
            at(&x[5], 0) >= 0.05 - 1e-6 && at(&x[5], 0) <= 0.5 + 1e-6,
            "{v}"
        );
        assert!(v["objective"].as_f64().unwrap().is_finite());
    }
    let e = mpc_sim(&[
        "solve",
        "--config",
        dir.join("own.yaml").to_str().unwrap(),
        "--solver",
        "activeset",
        "--reference",
        "1,2",
    ]);
    assert!(!e.status.success());
    assert!(stderr(&e).contains("reference"), "{}", stderr(&e));
}

#[test]
fn a_scenario_file_overrides_the_defaults_key_by_key() {
    let Some(ur5) = ur5() else { return };
    let f = temp("slow.yaml");
    std::fs::write(
        &f,
        "controller_manager:\n  ros__parameters:\n    update_rate: 200\n\
         mpc_controller:\n  ros__parameters:\n    prediction_horizon: 10\n\
         sim:\n  duration: 0.1\n  reference:\n    frequency: 0.1\n",
    )
    .unwrap();
    let out = temp("slow");
    let o = mpc_sim(&[
        "sim",
        "--urdf",
        &ur5,
        "--config",
        f.to_str().unwrap(),
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("0.1 s at 200 Hz"), "{}", stderr(&o));
    assert!(stdout(&o).contains(" 20 "), "20 cycles: {}", stdout(&o));
    std::fs::remove_dir_all(&out).ok();
    std::fs::remove_file(&f).ok();
}
