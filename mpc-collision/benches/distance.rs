//! The cost of the distance queries, one by kind, and of one stage's closest pairs on the
//! xArm7 (PyPI `example-robot-data`; that part is skipped with a note when it is not
//! installed). Read them as ratios within one run: a stage is one query per pair.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use mpc_collision::{
    capsule_box, capsule_capsule, capsule_half_space, capsule_sphere, Capsule, ClosestPairs,
    CollisionScene, HalfSpace, Obstacle, ObstacleShape, OrientedBox, PairRules, RobotGeometry,
    Sphere,
};
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use std::time::Duration;

#[path = "../tests/common/mod.rs"]
mod common;

fn queries(c: &mut Criterion) {
    let cap = Capsule::new(
        Point3::new(-0.3, 0.2, 0.4),
        Point3::new(0.4, -0.1, 0.7),
        0.05,
    )
    .unwrap();
    let other = Capsule::new(
        Point3::new(0.1, -0.4, 0.2),
        Point3::new(-0.2, 0.5, 0.9),
        0.04,
    )
    .unwrap();
    let sphere = Sphere::new(Point3::new(0.5, 0.3, 0.2), 0.1).unwrap();
    let pose = Isometry3::from_parts(
        Vector3::new(0.6, 0.1, 0.3).into(),
        UnitQuaternion::from_euler_angles(0.3, -0.2, 0.7),
    );
    let apart = OrientedBox::new(pose, Vector3::new(0.1, 0.15, 0.2)).unwrap();
    let through = OrientedBox::new(
        Isometry3::translation(0.0, 0.1, 0.5),
        Vector3::new(0.1, 0.3, 0.2),
    )
    .unwrap();
    let plane = HalfSpace::new(Vector3::z(), 0.1).unwrap();
    let mut g = c.benchmark_group("distance");
    g.bench_function("capsule_sphere", |b| {
        b.iter(|| capsule_sphere(black_box(&cap), &sphere))
    });
    g.bench_function("capsule_half_space", |b| {
        b.iter(|| capsule_half_space(black_box(&cap), &plane))
    });
    g.bench_function("capsule_capsule", |b| {
        b.iter(|| capsule_capsule(black_box(&cap), &other))
    });
    g.bench_function("capsule_box_apart", |b| {
        b.iter(|| capsule_box(black_box(&cap), &apart))
    });
    g.bench_function("capsule_box_penetrating", |b| {
        b.iter(|| capsule_box(black_box(&cap), &through))
    });
    g.finish();
}

fn stage(c: &mut Criterion) {
    let Some((path, options)) = common::example_robot(model_urdf::example_robots::XARM7) else {
        eprintln!("SKIPPED: the xArm7 stage needs example-robot-data");
        return;
    };
    let robot = common::read_robot(&path);
    let geometry = RobotGeometry::from_urdf_file(&path, &options).unwrap();
    let ball = Sphere::new(Point3::new(0.3, 0.1, 0.4), 0.05).unwrap();
    let crate_box = OrientedBox::new(
        Isometry3::translation(0.4, -0.3, 0.2),
        Vector3::new(0.1, 0.1, 0.2),
    )
    .unwrap();
    let obstacles = vec![
        Obstacle::new("ball", ObstacleShape::Sphere(ball)).unwrap(),
        Obstacle::new("crate", ObstacleShape::Box(crate_box)).unwrap(),
        Obstacle::new(
            "table",
            ObstacleShape::HalfSpace(HalfSpace::new(Vector3::z(), -0.05).unwrap()),
        )
        .unwrap(),
    ];
    let mut scene = CollisionScene::new(geometry, &PairRules::default(), obstacles).unwrap();
    let poses = common::link_poses(&robot, &[0.2, 0.5, -0.2, 1.0, 0.3, 0.8, -0.4]);
    let mut out = ClosestPairs::with_capacity(8);
    let name = format!(
        "xarm7 closest_pairs ({} capsules x 3 obstacles + {} self pairs, M = 8)",
        scene.world_capsules().len(),
        scene.self_pairs().len()
    );
    c.bench_function(&name, |b| {
        b.iter(|| {
            scene
                .closest_pairs(black_box(&poses), 0.0, 0.3, &mut out)
                .unwrap()
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = queries, stage
}
criterion_main!(benches);
