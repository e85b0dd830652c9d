//! The arms' built-in `robust` scenario on the UR5 (PyPI example-robot-data, under the
//! workspace's skip policy): links 20 % heavier than the URDF, a 2 kg payload on the last
//! link, Coulomb friction, a step torque and noisy velocities. With the offset-free MPC
//! every cycle solves and it tracks within 4 mrad; without the estimator the payload's
//! weight leaves it measurably worse.

mod common;

use model_urdf::example_robots as erd;
use mpc_config::estimator::EstimatorKind;
use mpc_sim::scenario::{Overrides, Scenario};
use mpc_sim::sim::{RunSummary, Simulation};

fn run(estimator: EstimatorKind, duration: f64) -> Option<RunSummary> {
    let robot = common::robot(erd::UR5, None)?;
    let o = Overrides {
        duration: Some(duration),
        estimator: Some(estimator),
        ..Default::default()
    };
    let scenario = Scenario::builtin(&robot, mpc_sim::robust::NAME, &o).unwrap();
    let mut sim = Simulation::new(scenario).unwrap();
    Some(sim.run(false, None).unwrap())
}

#[test]
fn ur5_with_a_payload_tracks_within_4_mrad_with_the_estimator_and_worse_without() {
    let (Some(on), Some(off)) = (
        run(EstimatorKind::Kalman, 8.0),
        run(EstimatorKind::None, 8.0),
    ) else {
        return;
    };
    println!(
        "UR5 robust, 8 s: position RMS {:.5} rad with the estimator, {:.5} without",
        on.aligned_position_rms, off.aligned_position_rms
    );
    assert!(on.all_finite && off.all_finite);
    assert_eq!(on.optimal, on.cycles, "100 % solved: {on:?}");
    assert_eq!(on.holds, 0);
    assert!(on.aligned_position_rms <= 0.004, "{on:?}");
    assert!(
        off.aligned_position_rms > 1.2 * on.aligned_position_rms,
        "{} vs {}",
        off.aligned_position_rms,
        on.aligned_position_rms
    );
}
