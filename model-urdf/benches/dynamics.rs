//! The plant's per-step costs and the two ways to linearise, on the RRBot. Read the results
//! as ratios within one run: forward dynamics vs an RK4 step (≈ 4×), analytic vs
//! finite-difference Jacobians.
//!
//! Then one stage of the time-varying model, [`UrdfLinearizer`]'s `linearize()`, on UR5
//! (nx = 12) and xArm7 (nx = 14) from PyPI `example-robot-data` (skipped with a note when it is
//! not installed) at dt = 10 ms and 1 ms, beside its two parts — the analytic Jacobians and
//! the allocation-free exponential — and the allocating reference path it replaces.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use model_urdf::example_robots::{self as erd, find};
use model_urdf::{
    interleave, rk4_step, DerivativeMethod, RigidBodyModel, Rk4Workspace, UrdfLinearizer,
    ZohDiscretizer,
};
use mpc_traits::model::{Linearizer, LtvModel};
use nalgebra::DMatrix;
use std::time::Duration;

const RRBOT_URDF: &str = include_str!("../../rrbot/description/rrbot.urdf");

fn bench_model(c: &mut Criterion, name: &str, model: &RigidBodyModel) {
    let n = model.dof();
    let mut ws = model.workspace();
    let mut rk = Rk4Workspace::new(model);
    let q = vec![0.3; n];
    let qd = vec![-0.2; n];
    let tau = vec![0.1; n];
    let mut out = vec![0.0; n];
    let mut m = DMatrix::zeros(n, n);
    let (mut d1, mut d2, mut d3) = (m.clone(), m.clone(), m.clone());
    let mut group = c.benchmark_group(name);
    group.bench_function("forward_dynamics", |b| {
        b.iter(|| model.forward_dynamics(&mut ws, black_box(&q), &qd, &tau, &mut out))
    });
    group.bench_function("inverse_dynamics", |b| {
        b.iter(|| model.inverse_dynamics(&mut ws, black_box(&q), &qd, &tau, &mut out))
    });
    group.bench_function("mass_matrix", |b| {
        b.iter(|| model.mass_matrix(&mut ws, black_box(&q), &mut m))
    });
    group.bench_function("rk4_step", |b| {
        let (mut qs, mut qds) = (q.clone(), qd.clone());
        b.iter(|| {
            qs.copy_from_slice(&q);
            qds.copy_from_slice(&qd);
            rk4_step(model, &mut rk, &mut qs, &mut qds, &tau, 1e-3)
        })
    });
    group.bench_function("forward_dynamics_derivatives", |b| {
        b.iter(|| {
            model.forward_dynamics_derivatives(
                &mut ws,
                black_box(&q),
                &qd,
                &tau,
                &mut out,
                &mut d1,
                &mut d2,
                &mut d3,
            )
        })
    });
    for (label, method) in [
        ("linearize_analytic", DerivativeMethod::Analytic),
        (
            "linearize_central_difference",
            DerivativeMethod::central_difference(),
        ),
    ] {
        group.bench_function(label, |b| {
            b.iter(|| model.linearize(black_box(&q), &qd, &tau, method))
        });
    }
    group.bench_function("linearize_and_discretize", |b| {
        b.iter(|| {
            model
                .linearize(black_box(&q), &qd, &tau, DerivativeMethod::Analytic)
                .and_then(|l| l.discretize(0.01))
        })
    });
    group.finish();
}

/// One LTV stage at the middle of the joint ranges, moving, with the static-hold effort.
fn bench_linearizer(c: &mut Criterion, name: &str, model: &RigidBodyModel) {
    let n = model.dof();
    let q = model.chain().mid_range();
    let qd = vec![0.3; n];
    let u = model.static_hold(&q).unwrap().as_slice().to_vec();
    let x = interleave(&q, &qd).as_slice().to_vec();
    let mut lin: UrdfLinearizer = model.linearizer();
    let mut stages = LtvModel::zeros(2 * n, n, 1).unwrap();
    let mut group = c.benchmark_group(format!("{name}_ltv_stage"));
    group.measurement_time(Duration::from_secs(3));
    for (label, dt) in [("10ms", 0.01), ("1ms", 0.001)] {
        lin.linearize(&x, &u, dt, stages.stage_mut(0)).unwrap();
        let scaling = lin.last_scaling().unwrap();
        println!(
            "{name} dt = {dt}: Padé degree {}, {} squarings",
            scaling.degree, scaling.squarings
        );
        group.bench_function(format!("linearize_{label}"), |b| {
            b.iter(|| lin.linearize(black_box(&x), &u, dt, stages.stage_mut(0)))
        });
        let (a, bm, f0) = (
            lin.continuous_a().clone(),
            lin.continuous_b().clone(),
            lin.drift().clone(),
        );
        let mut zoh = ZohDiscretizer::new(2 * n, n);
        group.bench_function(format!("zoh_discretizer_{label}"), |b| {
            b.iter(|| zoh.discretize(black_box(&a), &bm, &f0, dt, stages.stage_mut(0)))
        });
    }
    let mut ws = model.workspace();
    let (mut qdd, mut m) = (vec![0.0; n], DMatrix::zeros(n, n));
    let (mut d1, mut d2) = (m.clone(), m.clone());
    group.bench_function("forward_dynamics_derivatives", |b| {
        b.iter(|| {
            model.forward_dynamics_derivatives(
                &mut ws,
                black_box(&q),
                &qd,
                &u,
                &mut qdd,
                &mut d1,
                &mut d2,
                &mut m,
            )
        })
    });
    group.bench_function("reference_linearize_and_nalgebra_expm_10ms", |b| {
        b.iter(|| {
            model
                .linearize(black_box(&q), &qd, &u, DerivativeMethod::Analytic)
                .and_then(|l| l.discretize(0.01))
        })
    });
    group.finish();
}

fn dynamics(c: &mut Criterion) {
    let rrbot = RigidBodyModel::from_urdf_str(RRBOT_URDF).unwrap();
    bench_model(c, "rrbot", &rrbot);
    bench_linearizer(c, "rrbot", &rrbot);
    for (name, urdf) in [("ur5", erd::UR5), ("xarm7", erd::XARM7)] {
        match find(urdf) {
            Some(path) => bench_linearizer(c, name, &RigidBodyModel::from_urdf_file(path).unwrap()),
            None => eprintln!(
                "{name}: example-robot-data not found, skipped ({})",
                erd::INSTALL
            ),
        }
    }
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
