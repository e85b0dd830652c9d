//! Bad input is a clear error naming the field, the joint or the option — never a panic.

mod common;

use common::{assert_clean_failure, mpc_sim, temp};
use model_urdf::example_robots as erd;
use mpc_sim::scenario::{Origin, Overrides, Scenario};
use mpc_sim::solve::solve_once;

#[test]
fn a_tree_without_tip_link_is_refused_naming_it() {
    let Some(path) = common::urdf(erd::TALOS_REDUCED) else {
        return;
    };
    let e = mpc_sim::arm::load(&path, &Default::default()).unwrap_err();
    assert!(e.to_string().contains("tip_link"), "{e}");
    let o = mpc_sim(&["sim", "--urdf", path.to_str().unwrap(), "--duration", "0.1"]);
    assert_clean_failure(&o, "tip_link");
}

#[test]
fn a_joint_without_an_effort_limit_is_named() {
    let urdf = r#"<robot name="no_effort">
      <link name="base"/>
      <joint name="hinge" type="revolute">
        <parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
        <limit lower="-1" upper="1" velocity="2"/>
      </joint>
      <link name="arm">
        <inertial><origin xyz="0 0 0.5"/><mass value="1"/>
          <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial>
      </link>
    </robot>"#;
    let f = temp("no_effort.urdf");
    std::fs::write(&f, urdf).unwrap();
    let e = mpc_sim::arm::load(&f, &Default::default()).unwrap_err();
    assert!(e.to_string().contains("`hinge`"), "{e}");
    let o = mpc_sim(&["sim", "--urdf", f.to_str().unwrap()]);
    assert_clean_failure(&o, "hinge");
    std::fs::remove_file(&f).ok();
}

#[test]
fn scenario_values_of_the_wrong_length_name_the_field() {
    let Some(robot) = common::robot(erd::UR5, None) else {
        return;
    };
    let load = |text: &str| {
        Scenario::from_yaml_str(
            &robot,
            "t",
            Origin::Builtin("t".into()),
            text,
            &Overrides::default(),
        )
        .unwrap_err()
        .to_string()
    };
    let e = load("sim:\n  reference:\n    amplitude: [0.1, 0.1]\n");
    assert!(
        e.contains("`sim.reference.amplitude`") && e.contains("6 values"),
        "{e}"
    );
    let e = load("sim:\n  initial_state: [0, 0]\n");
    assert!(e.contains("`sim.initial_state`"), "{e}");
    let e = load("mpc_controller:\n  ros__parameters:\n    R_diag: [1.0]\n");
    assert!(e.contains("R_diag"), "{e}");
    let e = load("sim:\n  prediction_model:\n    kind: sideways\n");
    assert!(e.contains("sideways") && e.contains("kind"), "{e}");
    let e = load("sim:\n  durationn: 3\n");
    assert!(e.contains("unknown field `durationn`"), "{e}");

    let s = Scenario::defaults(&robot, "ur5", &Overrides::default()).unwrap();
    let e = solve_once(&s, &[0.0; 12], &[0.0; 5], &[0.0; 6]).unwrap_err();
    assert!(e.to_string().contains("reference"), "{e}");
    let e = solve_once(&s, &[0.0; 4], &[0.0; 12], &[0.0; 6]).unwrap_err();
    assert!(e.to_string().contains("x0"), "{e}");
}

#[test]
fn bad_command_lines_are_refused() {
    let o = mpc_sim(&["sim"]);
    assert_clean_failure(&o, "--urdf");
    let o = mpc_sim(&["sim", "--urdf", "/no/such/arm.urdf"]);
    assert_clean_failure(&o, "/no/such/arm.urdf");
    let Some(path) = common::urdf(erd::UR5) else {
        return;
    };
    let ur5 = path.to_str().unwrap();
    let o = mpc_sim(&["sim", "--urdf", ur5, "--duration=-1"]);
    assert_clean_failure(&o, "sim.duration");
    let o = mpc_sim(&["sim", "--urdf", ur5, "--rate", "300"]);
    assert_clean_failure(&o, "update_rate");
    let o = mpc_sim(&["sim", "--urdf", ur5, "--lock", "shoulder_pan_joint"]);
    assert_clean_failure(&o, "JOINT=POSITION");
    let o = mpc_sim(&["sim", "--urdf", ur5, "--prediction-model", "sideways"]);
    assert_clean_failure(&o, "fixed, at_state or along_plan");
    let o = mpc_sim(&["solve", "--urdf", ur5, "--x0", "0,0,0"]);
    assert_clean_failure(&o, "x0");
    let o = mpc_sim(&["sim", "--urdf", ur5, "--config", "/no/such/scenario.yaml"]);
    assert_clean_failure(&o, "/no/such/scenario.yaml");
}
