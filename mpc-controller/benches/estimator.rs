//! The estimator's cost per cycle: one measurement update and one time update of the
//! steady-state Kalman filter (`estimator: kalman`, `disturbance: input`), for the RRBot's
//! size (nx = 4, nu = 2: six augmented states) and a UR5's (nx = 12, nu = 6: eighteen), and
//! the whole `update()` with and without the estimator on the RRBot configuration of the
//! tests (N = 20, active set, condensed). The target is ≤ 2 µs per cycle on the RRBot.

use criterion::{criterion_group, criterion_main, Criterion};
use mpc_config::estimator::{DisturbanceModel, NoiseCovariances};
use mpc_config::params::{ParamValue, Parameters};
use mpc_controller::estimator::{EstimatorModel, KalmanFilter};
use mpc_controller::{LoanedInterfaces, MpcController};
use nalgebra::{DMatrix, DVector};
use std::hint::black_box;
use std::time::Duration;

const YAML: &str = include_str!("../tests/common/rrbot.yaml");

/// `joints` free joints of unit inertia at dt = 10 ms (interleaved `[q, q̇]`).
fn joints_model(joints: usize) -> EstimatorModel {
    let (nx, dt) = (2 * joints, 0.01);
    let mut a = DMatrix::identity(nx, nx);
    let mut b = DMatrix::zeros(nx, joints);
    for j in 0..joints {
        a[(2 * j, 2 * j + 1)] = dt;
        b[(2 * j, j)] = 0.5 * dt * dt;
        b[(2 * j + 1, j)] = dt;
    }
    EstimatorModel {
        a,
        b,
        c: DVector::zeros(nx),
        disturbance: DisturbanceModel::Input,
    }
}

fn filter_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("kalman_filter_cycle");
    for (name, joints) in [("rrbot_nx4_nu2", 2), ("ur5_nx12_nu6", 6)] {
        let model = joints_model(joints);
        let nx = 2 * joints;
        let noise = NoiseCovariances {
            process: vec![1e-8; nx],
            disturbance: vec![1e-3; joints],
            measurement: vec![1e-8; nx],
        };
        let gain = model.gain(&noise).unwrap();
        let mut f = KalmanFilter::new(model, &gain);
        assert!(f.reset(&vec![0.0; nx]));
        let y = vec![0.01; nx];
        let u = vec![0.1; joints];
        g.bench_function(name, |bch| {
            bch.iter(|| {
                let ok = f.correct(black_box(&y)) && f.predict(black_box(&u), None);
                black_box((ok, f.state()[0]))
            })
        });
    }
    g.finish();
}

fn controller(estimator: bool) -> MpcController {
    let mut p = Parameters::from_yaml_str(YAML, None).unwrap();
    p.set("prediction_horizon", ParamValue::Integer(20))
        .unwrap();
    p.set("solver", ParamValue::String("activeset".into()))
        .unwrap();
    p.set("terminal_cost", ParamValue::String("dare".into()))
        .unwrap();
    if estimator {
        p.set("estimator", ParamValue::String("kalman".into()))
            .unwrap();
    }
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.set_parameters(p).unwrap();
    c.on_configure().unwrap();
    c.on_activate(&[0.0; 4], None).unwrap();
    c.reference_writer()
        .write(&[0.05, 0.0, -0.05, 0.0])
        .unwrap();
    c
}

fn update_with_and_without(c: &mut Criterion) {
    let mut g = c.benchmark_group("update_rrbot_n20_activeset_condensed");
    for (name, on) in [("estimator_none", false), ("estimator_kalman", true)] {
        let mut ctl = controller(on);
        let mut x = [0.0; 4];
        let mut u = [0.0; 2];
        g.bench_function(name, |bch| {
            bch.iter(|| {
                ctl.update(
                    Duration::ZERO,
                    Duration::ZERO,
                    LoanedInterfaces {
                        state: &x,
                        command: &mut u,
                    },
                );
                for j in 0..2 {
                    x[2 * j] += 0.01 * x[2 * j + 1] + 0.00005 * u[j];
                    x[2 * j + 1] += 0.01 * u[j];
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, filter_step, update_with_and_without);
criterion_main!(benches);
