//! The controller's overhead: one closed-loop cycle through `MpcController::update()` against
//! the same cycle calling the solver directly (`MpcSolver::solve`), RRBot size (nx = 4, nu = 2,
//! two soft velocities, N = 20), for every compiled-in backend and formulation. Read the
//! result as a ratio between the two variants of one backend in the same run.

use criterion::{criterion_group, criterion_main, Criterion};
use mpc_config::config::MpcConfig;
use mpc_config::params::{ParamValue, Parameters};
use mpc_controller::backends::available;
use mpc_controller::{DefaultSolverBuilder, LoanedInterfaces, MpcController, SolverBuilder};
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::MpcInput;
use std::sync::Arc;
use std::time::Duration;

/// The tests' RRBot configuration (horizon 10 there; set to 20 below).
const YAML: &str = include_str!("../tests/common/rrbot.yaml");

fn plant(x: &mut [f64; 4], u: &[f64]) {
    let dt = 0.01;
    for j in 0..2 {
        x[2 * j] += dt * x[2 * j + 1] + 0.5 * dt * dt * u[j];
        x[2 * j + 1] += dt * u[j];
    }
}

fn reference(k: u64) -> [f64; 4] {
    let t = k as f64 * 0.01;
    let q = 0.05 * (std::f64::consts::PI * t).sin();
    [q, 0.0, q, 0.0]
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("cycle_rrbot_n20");
    for kind in available() {
        for formulation in ["condensed", "sparse"] {
            let mut p = Parameters::from_yaml_str(YAML, None).unwrap();
            p.set("prediction_horizon", ParamValue::Integer(20))
                .unwrap();
            p.set("solver", ParamValue::String(kind.name().into()))
                .unwrap();
            p.set("formulation", ParamValue::String(formulation.into()))
                .unwrap();

            // Direct: the solver alone.
            let cfg = MpcConfig::from_parameters(&p).unwrap();
            let model: Arc<dyn ModelBase> = Arc::new(cfg.model.clone().unwrap());
            let mut solver = DefaultSolverBuilder.build(model, &cfg).unwrap();
            let (mut x, mut u, mut k) = ([0.0; 4], [0.0; 2], 0u64);
            g.bench_function(format!("{}/{formulation}/solver.solve", kind.name()), |b| {
                b.iter(|| {
                    let r = reference(k);
                    solver
                        .solve(&MpcInput {
                            x0: &x,
                            reference: &r,
                            u_prev: &u,
                            first_step_scale: 1.0,
                            input_reference: &[],
                        })
                        .unwrap();
                    u.copy_from_slice(&solver.inputs()[..2]);
                    plant(&mut x, &u);
                    k += 1;
                })
            });

            // Through the controller: reference buffer, guard, diagnostics, publication.
            let mut ctl = MpcController::new();
            ctl.on_init().unwrap();
            ctl.set_parameters(p).unwrap();
            ctl.on_configure().unwrap();
            let (mut x, mut u, mut k) = ([0.0; 4], [0.0; 2], 0u64);
            ctl.on_activate(&x, None).unwrap();
            let writer = ctl.reference_writer();
            g.bench_function(
                format!("{}/{formulation}/controller.update", kind.name()),
                |b| {
                    b.iter(|| {
                        writer.write(&reference(k)).unwrap();
                        ctl.update(
                            Duration::ZERO,
                            Duration::from_millis(10),
                            LoanedInterfaces {
                                state: &x,
                                command: &mut u,
                            },
                        );
                        plant(&mut x, &u);
                        k += 1;
                    })
                },
            );
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
