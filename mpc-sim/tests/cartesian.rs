//! The `cartesian` loop on the UR5 (example-robot-data): the tool on a circle of 0.1 m at
//! 0.2 Hz, orientation held, controlled at 1 kHz with task outputs linearised along the plan.
//! Same-instant accuracy by forward kinematics of the plant's joints: position RMS ≤ 1 mm,
//! orientation RMS ≤ 0.01 rad, every cycle solved, no hold. A shortened run (the ramp and
//! the first part of the circle); no timing is asserted.

use model_urdf::example_robots as erd;
use model_urdf::RigidBodyModel;
use mpc_sim::cartesian::{run_cartesian, CartesianSettings};
use mpc_traits::conformance::reference_tool;

#[test]
fn ur5_tool_tracks_the_circle_to_a_millimetre() {
    let found = erd::find(erd::UR5);
    let why = format!(
        "example-robot-data's `{}` was not found, so it did not run",
        erd::UR5
    );
    if !reference_tool::require(found.is_some(), &why, erd::INSTALL) {
        return;
    }
    let model = RigidBodyModel::from_urdf_file(found.unwrap()).unwrap();
    let s = CartesianSettings {
        duration: 2.5,
        ..Default::default()
    };
    let r = run_cartesian(&model, &s).unwrap();
    println!(
        "travel {:.3} m, position RMS {:.3} mm (max {:.3} mm), orientation RMS {:.4} rad, solved {:.1} %, holds {}",
        r.travel,
        r.position_rms * 1e3,
        r.position_max * 1e3,
        r.orientation_rms,
        100.0 * r.solved_fraction(),
        r.holds
    );
    // 2.5 s is the ramp and about 0.4 of a revolution: the tool is well away from its start.
    assert!(r.travel > 0.15, "the tool moved only {} m", r.travel);
    assert_eq!(r.holds, 0);
    assert_eq!(r.solved_fraction(), 1.0);
    assert!(r.position_rms <= 1e-3, "position RMS {} m", r.position_rms);
    assert!(
        r.orientation_rms <= 0.01,
        "orientation RMS {} rad",
        r.orientation_rms
    );
}

#[test]
fn an_unknown_tool_link_is_refused_by_name() {
    let Some(path) = erd::find(erd::UR5) else {
        return; // the test above reports the skip
    };
    let model = RigidBodyModel::from_urdf_file(path).unwrap();
    let s = CartesianSettings {
        tool_link: Some("tool9".into()),
        duration: 0.01,
        ..Default::default()
    };
    let e = run_cartesian(&model, &s).unwrap_err().to_string();
    assert!(e.contains("tool_link") && e.contains("tool0"), "{e}");
}
