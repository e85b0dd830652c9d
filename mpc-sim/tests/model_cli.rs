//! `mpc-sim model` on real arms: the JSON names joints, mimics and the damping stiffness;
//! errors name what is wrong.

use model_urdf::example_robots::{self as erd, installed};
use std::process::Command;

fn mpc_sim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mpc-sim"))
        .args(args)
        .output()
        .expect("runs")
}

#[test]
fn model_of_the_panda_with_its_mimic_finger() {
    let Some(path) = installed(erd::PANDA) else {
        return;
    };
    let out = mpc_sim(&["model", "--urdf", path.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["joints"].as_array().unwrap().len(), 8);
    assert_eq!(
        json["mimics"][0],
        "panda_finger_joint2 = 1 · panda_finger_joint1 + 0"
    );
    assert_eq!(json["effort_limits"][7], 100.0);
    assert!(json["damping_rate_bound"].as_f64().unwrap() > 0.0);
}

#[test]
fn a_tree_without_tip_link_and_a_missing_urdf_are_errors() {
    let Some(path) = installed(erd::TALOS_REDUCED) else {
        return;
    };
    let out = mpc_sim(&["model", "--urdf", path.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("tip_link"), "{err}");
    let out = mpc_sim(&[
        "model",
        "--urdf",
        path.to_str().unwrap(),
        "--tip-link",
        "arm_left_7_link",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = mpc_sim(&["model"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--urdf"));
}
