//! The per-cycle cost of the collision rows provider (`CollisionStageTerms::update`: every
//! stage's forward kinematics, closest pairs, Jacobians and rows along a plan) at N = 20 and
//! N = 50 with M = 8 rows per stage, on the UR5 (a sphere and a box, no self pairs) and the
//! xArm7 (the same obstacles and its self-collision pairs), beside one stage's closest pairs
//! alone for the ratio. PyPI `example-robot-data` is needed (skipped with a note otherwise).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use model_urdf::RigidBodyModel;
use mpc_collision::{
    CollisionLinearizer, CollisionScene, CollisionStageTerms, Obstacle, ObstacleShape, OrientedBox,
    PairRules, RobotGeometry, RowSettings, Sphere,
};
use mpc_traits::terms::{GeneralTerms, StagePoint, StageTerms};
use nalgebra::{Isometry3, Point3, Vector3};
use std::time::Duration;

#[path = "../tests/common/mod.rs"]
mod common;

fn obstacles() -> Vec<Obstacle> {
    let ball = Sphere::new(Point3::new(0.35, 0.3, 0.5), 0.05).unwrap();
    let crate_box = OrientedBox::new(
        Isometry3::translation(-0.4, 0.3, 0.3),
        Vector3::new(0.1, 0.15, 0.2),
    )
    .unwrap();
    vec![
        Obstacle::new("ball", ObstacleShape::Sphere(ball)).unwrap(),
        Obstacle::new("crate", ObstacleShape::Box(crate_box)).unwrap(),
    ]
}

fn provider(c: &mut Criterion) {
    let arms = [
        (
            "ur5",
            model_urdf::example_robots::UR5,
            usize::MAX,
            vec![0.3, -1.2, 1.4, -1.0, 1.2, 0.4],
        ),
        (
            "xarm7",
            model_urdf::example_robots::XARM7,
            2,
            vec![-2.5, 0.0, 0.0, 0.5, 0.0, 0.5, 0.0],
        ),
    ];
    for (name, relative, apart, q0) in arms {
        let Some((path, options)) = common::example_robot(relative) else {
            eprintln!("SKIPPED: the {name} provider needs example-robot-data");
            continue;
        };
        let model = RigidBodyModel::from_urdf_file(&path).unwrap();
        let geometry = RobotGeometry::from_urdf_file(&path, &options).unwrap();
        let rules = PairRules {
            min_joints_apart: apart,
            ..PairRules::default()
        };
        let scene = CollisionScene::new(geometry, &rules, obstacles()).unwrap();
        let settings = RowSettings {
            max_rows: 8,
            activation: 0.3,
            ..RowSettings::default()
        };
        let nx = 2 * model.dof();
        let lin = CollisionLinearizer::new(model, scene, settings, &q0).unwrap();
        let pairs = lin.scene().self_pairs().len();
        let capsules = lin.scene().world_capsules().len();
        let mut one = lin.clone();
        c.bench_function(&format!("{name} one stage linearised ({capsules} capsules x 2 obstacles + {pairs} self pairs, M = 8)"), |b| {
            b.iter(|| one.linearize(black_box(&q0), 0.0).map(|p| p.len()).unwrap())
        });
        let mut p = CollisionStageTerms::new(lin, 0.001, 0.01).unwrap();
        for n in [20, 50] {
            let mut terms = GeneralTerms {
                rows: Some(settings.template(nx).into_general_rows()),
                ..Default::default()
            }
            .per_stage(n);
            let x0: Vec<f64> = q0.iter().flat_map(|&q| [q, 0.0]).collect();
            let plan: Vec<f64> = (0..n)
                .flat_map(|k| q0.iter().flat_map(move |&q| [q + 0.005 * k as f64, 0.0]))
                .collect();
            let u = vec![0.0; nx / 2];
            let at = StagePoint {
                x0: &x0,
                u_prev: &u,
                plan_states: &plan,
                plan_inputs: &[],
                age: 0,
                keep_later_stages: false,
            };
            c.bench_function(&format!("{name} provider cycle N = {n}, M = 8"), |b| {
                b.iter(|| p.update(black_box(&at), &mut terms).unwrap())
            });
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = provider
}
criterion_main!(benches);
