//! The C++ test program `tests/cpp/parity.cpp`, compiled with the system `g++ -std=c++17
//! -Wall -Wextra -Werror` against the static library, drives the nonlinear RRBot through the
//! C ABI with what the Rust controller offers beyond a fixed model and a setpoint: the
//! time-varying prediction models from the URDF (`along_plan` must track a half-radian move
//! better than the model fixed at q0), the state estimator (offset-free against a constant
//! torque, its estimate read back), N-step previews, output references and joint trajectories
//! (with their refusals' `FollowJointTrajectory` codes) — with no heap operation in any update,
//! counted on the C side.

use std::process::Command;

mod common;
use common::{build_program, gxx_available, scratch_dir, workspace};

#[test]
fn cpp_program_reaches_the_rust_controllers_features_through_the_c_abi() {
    if !gxx_available() {
        return;
    }
    let dir = scratch_dir("parity");
    let exe = build_program("parity", &dir);
    let out = Command::new(&exe)
        .arg(workspace().join("rrbot/description/rrbot.urdf"))
        .output()
        .expect("run the C++ program");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stdout}");
    assert!(
        out.status.success(),
        "C++ program failed:\n{stdout}\n{stderr}"
    );
    assert!(stdout.contains(" 0 failed"), "{stdout}");
    std::fs::remove_dir_all(&dir).ok();
}
