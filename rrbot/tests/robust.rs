//! The `robust` scenario: the RRBot 20 % heavier than its URDF, with Coulomb friction, a
//! 0.3 N·m step on joint 1 at t = 5 s and noisy velocities. With the offset-free MPC (its own
//! setting, `estimator: kalman`) every cycle solves and it tracks within 3.5 mrad at the same
//! instant (measured 3.1 mrad over 30 s; 3.5 mrad by mpc-report's measure, under the issue's
//! 4 mrad, docs/benchmarks.md); without the estimator the arm falls.

use mpc_config::estimator::EstimatorKind;
use mpc_sim::scenario::Overrides;
use mpc_sim::sim::{RunSummary, Simulation};
use rrbot::scenario;

fn run(estimator: EstimatorKind) -> RunSummary {
    let o = Overrides {
        estimator: Some(estimator),
        ..Default::default()
    };
    let mut sim = Simulation::new(scenario::builtin("robust", &o).unwrap()).unwrap();
    sim.run(false, None).unwrap()
}

#[test]
fn robust_tracks_with_the_estimator_and_falls_without() {
    let on = run(EstimatorKind::Kalman);
    let off = run(EstimatorKind::None);
    println!(
        "robust, 30 s: position RMS {:.5} rad with the estimator, {:.5} without",
        on.aligned_position_rms, off.aligned_position_rms
    );
    assert!(on.all_finite && off.all_finite);
    assert_eq!(on.optimal, on.cycles, "100 % solved: {on:?}");
    assert_eq!(on.holds, 0);
    assert!(on.aligned_position_rms <= 0.0035, "{on:?}");
    assert!(
        off.holds > 0,
        "without the estimator the arm should fall: {off:?}"
    );
    assert!(off.aligned_position_rms > 10.0 * on.aligned_position_rms);
}
