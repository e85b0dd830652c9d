//! Real arms (PyPI example-robot-data, never copied here) in closed loop with their
//! defaults: from rest at mid-range, tracking a 0.3 rad, 0.25 Hz sine on every joint, 100 Hz,
//! the `fixed` prediction model. Every cycle solves, the run stays finite and the tracking
//! error stays bounded (same-instant RMS ≤ 5 mrad over 1.5 s from rest; measured 1.7–2.3).

mod common;

use model_urdf::example_robots as erd;
use mpc_sim::settings::PredictionModel;
use mpc_sim::sim::{RunSummary, Simulation};

/// Runs `relative`'s defaults for `duration` s at 100 Hz.
fn run(relative: &str, tip_link: Option<&str>, duration: f64) -> Option<RunSummary> {
    run_with(relative, tip_link, duration, 100.0, PredictionModel::Fixed)
}

/// Runs `relative`'s defaults for `duration` s at `rate` Hz with the prediction model `kind`.
fn run_with(
    relative: &str,
    tip_link: Option<&str>,
    duration: f64,
    rate: f64,
    kind: PredictionModel,
) -> Option<RunSummary> {
    let robot = common::robot(relative, tip_link)?;
    let mut scenario = common::defaults(&robot, duration, rate);
    scenario.sim.prediction_model.kind = kind;
    let mut sim = Simulation::new(scenario).unwrap();
    let s = sim.run(false, None).unwrap();
    assert_eq!(s.cycles, (duration * rate).round() as u64, "{relative}");
    assert!(s.all_finite, "{relative}: {s:?}");
    assert_eq!(s.update_errors + s.hardware_errors, 0, "{relative}: {s:?}");
    Some(s)
}

/// Every cycle optimal, no hold, same-instant position RMS within `rms` rad.
fn assert_tracks(relative: &str, s: &RunSummary, rms: f64) {
    assert_eq!(s.optimal, s.cycles, "{relative}: 100 % solved: {s:?}");
    assert_eq!(s.holds, 0, "{relative}: {s:?}");
    assert!(
        s.aligned_position_rms <= rms,
        "{relative}: position RMS {} rad > {rms}",
        s.aligned_position_rms
    );
}

#[test]
fn ur5_tracks_its_default_reference() {
    if let Some(s) = run(erd::UR5, None, 1.5) {
        assert_tracks("UR5", &s, 0.005);
    }
}

#[test]
fn xarm7_tracks_its_default_reference() {
    if let Some(s) = run(erd::XARM7, None, 1.5) {
        assert_tracks("xArm7", &s, 0.005);
    }
}

#[test]
fn kinova_tracks_its_default_reference() {
    if let Some(s) = run(erd::KINOVA, None, 1.5) {
        assert_tracks("Kinova", &s, 0.005);
    }
}

#[test]
fn z1_tracks_its_default_reference() {
    if let Some(s) = run(erd::Z1, None, 1.5) {
        assert_tracks("Z1", &s, 0.005);
    }
}

/// The Panda's second finger mimics the first; Talos's left arm is a sub-chain of a
/// humanoid tree. Both load and run (their tracking is not what is checked here).
#[test]
fn panda_with_its_fingers_and_the_talos_left_arm_load_and_run() {
    run(erd::PANDA, None, 0.5);
    run(erd::TALOS_REDUCED, Some("arm_left_7_link"), 0.5);
}

/// Re-linearised from the URDF every cycle, the UR5 tracks closer than with the model
/// linearised once (measured over 2 s at 100 Hz: see docs/benchmarks.md for 20 s runs).
#[test]
fn ur5_re_linearised_every_cycle_tracks_closer_than_the_fixed_model() {
    let Some(fixed) = run(erd::UR5, None, 2.0) else {
        return;
    };
    for kind in [PredictionModel::AtState, PredictionModel::AlongPlan] {
        let s = run_with(erd::UR5, None, 2.0, 100.0, kind).expect("found above");
        assert_tracks("UR5", &s, 0.005);
        assert!(
            s.aligned_position_rms < 0.8 * fixed.aligned_position_rms,
            "{kind}: RMS {} vs fixed {}",
            s.aligned_position_rms,
            fixed.aligned_position_rms
        );
    }
}

/// The stiff xArm7 (damping rate 14 600 s⁻¹ on its last joint) at 1 kHz: with the fixed
/// model stage 0 cannot be resampled to 1 ms, but re-linearised each stage is discretised
/// over its own interval, so it configures and runs.
#[test]
fn the_stiff_xarm7_runs_at_1_khz_along_the_plan() {
    if let Some(s) = run_with(erd::XARM7, None, 0.1, 1000.0, PredictionModel::AlongPlan) {
        assert_eq!(s.optimal, s.cycles, "{s:?}");
    }
}
