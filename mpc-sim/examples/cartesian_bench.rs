//! Times the task-space `cartesian` loop beside the joint-space loop on the same arm, in one
//! run: UR5 and xArm7 from example-robot-data, controller at 1 kHz, `along_plan`, N = 20,
//! `solver: riccati`; the joint-space loop is the arm's default sine scenario, the cartesian
//! one the tool circle (`mpc_sim::cartesian`). The runs alternate (joint, cartesian, joint,
//! cartesian) so that a drift of the machine falls on both. Prints, per run, the cycles,
//! `update()`'s compute time (median, p99; the controller's own measure), solved % and holds,
//! and for the cartesian runs the same-instant tool position and orientation RMS.
//!
//! `cargo run --release -p mpc-sim --example cartesian_bench [seconds]` (default 10 s).

use model_urdf::example_robots as erd;
use model_urdf::RigidBodyModel;
use mpc_sim::cartesian::{run_cartesian, CartesianSettings};
use mpc_sim::scenario::{Overrides, Scenario};
use mpc_sim::settings::PredictionModel;
use mpc_sim::sim::Simulation;
use std::sync::Arc;

fn quantile(t: &mut [f64], p: f64) -> f64 {
    t.sort_by(f64::total_cmp);
    t[((t.len() - 1) as f64 * p).round() as usize]
}

fn joint_space(model: &RigidBodyModel, seconds: f64) -> (u64, f64, f64, u64, u64) {
    let robot = Arc::new(mpc_sim::arm::arm_robot(model.clone()).unwrap());
    let overrides = Overrides {
        duration: Some(seconds),
        rate: Some(1000.0),
        prediction_model: Some(PredictionModel::AlongPlan),
        ..Default::default()
    };
    let scenario = Scenario::defaults(&robot, "joint", &overrides).unwrap();
    let mut sim = Simulation::new(scenario).unwrap();
    let mut times = Vec::with_capacity(sim.total_cycles() as usize);
    while !sim.finished() {
        sim.step().unwrap();
        if let Some(r) = sim.manager().controller().last_cycle() {
            times.push(r.compute_time.as_secs_f64());
        }
    }
    let s = sim.summary();
    let (m, p) = (quantile(&mut times, 0.5), quantile(&mut times, 0.99));
    (s.cycles, m, p, s.optimal + s.approximate, s.holds)
}

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .map_or(10.0, |s| s.parse().expect("seconds"));
    for urdf in [erd::UR5, erd::XARM7] {
        let Some(path) = erd::find(urdf) else {
            eprintln!("{urdf} not found ({})", erd::INSTALL);
            continue;
        };
        let model = RigidBodyModel::from_urdf_file(path).unwrap();
        for round in 0..2 {
            let (cycles, m, p, solved, holds) = joint_space(&model, seconds);
            println!(
                "{urdf} round {round} joint-space: {cycles} cycles, update median {:.1} µs, p99 {:.1} µs, solved {:.2} %, holds {holds}",
                m * 1e6,
                p * 1e6,
                100.0 * solved as f64 / cycles as f64
            );
            let s = CartesianSettings {
                duration: seconds,
                ..Default::default()
            };
            let r = run_cartesian(&model, &s).unwrap();
            println!(
                "{urdf} round {round} cartesian:   {} cycles, update median {:.1} µs, p99 {:.1} µs, solved {:.2} %, holds {}, position RMS {:.3} mm (max {:.3}), orientation RMS {:.5} rad",
                r.cycles,
                r.update_quantile(0.5) * 1e6,
                r.update_quantile(0.99) * 1e6,
                100.0 * r.solved_fraction(),
                r.holds,
                r.position_rms * 1e3,
                r.position_max * 1e3,
                r.orientation_rms
            );
        }
    }
}
