//! The plant's per-step costs and the two ways to linearise, on the RRBot. Read the results
//! as ratios within one run: forward dynamics vs an RK4 step (≈ 4×), analytic vs
//! finite-difference Jacobians.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use model_urdf::{rk4_step, DerivativeMethod, RigidBodyModel, Rk4Workspace};
use nalgebra::DMatrix;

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

fn dynamics(c: &mut Criterion) {
    let rrbot = RigidBodyModel::from_urdf_str(RRBOT_URDF).unwrap();
    bench_model(c, "rrbot", &rrbot);
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
