//! After the scene and the buffers exist, a stage's closest pairs (distances to every
//! obstacle kind, moving ones included, and the self-collision pairs) and moving an obstacle
//! allocate nothing, and neither do the refusals of bad poses, times and obstacle updates;
//! nor does a cycle of the collision rows provider (`CollisionStageTerms::update`: forward
//! kinematics, pairs and Jacobians at every stage of a plan, the rows written).
//!
//! Counted with `allocation-counter` (per thread, inside `measure` only); its own `main` so
//! that nothing else runs on the thread.

mod common;
use allocation_counter::measure;
use common::*;
use model_urdf::example_robots::XARM7;
use mpc_collision::{
    ClosestPairs, CollisionLinearizer, CollisionScene, CollisionStageTerms, HalfSpace, Obstacle,
    ObstacleShape, OrientedBox, PairRules, RobotGeometry, RowSettings, Sphere,
};
use mpc_traits::terms::{GeneralTerms, StagePoint, StageTerms};
use nalgebra::{Isometry3, Point3, Vector3};

fn main() {
    let Some((path, options)) = example_robot(XARM7) else {
        return;
    };
    let pairs_ok = closest_pairs_allocate_nothing(&path, options.clone());
    let rows_ok = provider_allocates_nothing(&path, options);
    let passed = usize::from(pairs_ok) + usize::from(rows_ok);
    println!(
        "\ntest result: {}. {passed} passed; {} failed; 0 ignored; 0 measured; 0 filtered out\n",
        if passed == 2 { "ok" } else { "FAILED" },
        2 - passed
    );
    if passed != 2 {
        std::process::exit(1);
    }
}

fn obstacles() -> Vec<Obstacle> {
    let ball = Sphere::new(Point3::new(0.3, 0.1, 0.4), 0.05).unwrap();
    let crate_box = OrientedBox::new(
        Isometry3::translation(0.4, -0.3, 0.2),
        Vector3::new(0.1, 0.1, 0.2),
    )
    .unwrap();
    vec![
        Obstacle::new("ball", ObstacleShape::Sphere(ball))
            .unwrap()
            .with_velocity(Vector3::new(0.0, -0.1, 0.0))
            .unwrap(),
        Obstacle::new("crate", ObstacleShape::Box(crate_box)).unwrap(),
        Obstacle::new(
            "table",
            ObstacleShape::HalfSpace(HalfSpace::new(Vector3::z(), -0.05).unwrap()),
        )
        .unwrap(),
    ]
}

fn closest_pairs_allocate_nothing(
    path: &std::path::Path,
    options: mpc_collision::GeometryOptions,
) -> bool {
    let robot = read_robot(path);
    let geometry = RobotGeometry::from_urdf_file(path, &options).unwrap();
    let mut scene = CollisionScene::new(geometry, &PairRules::default(), obstacles()).unwrap();
    let stages = 20;
    let poses: Vec<Vec<Isometry3<f64>>> = (0..stages)
        .map(|k| link_poses(&robot, &[0.1 * k as f64, 0.5, -0.2, 1.0, 0.3, 0.8, -0.4]))
        .collect();
    let mut buffers: Vec<ClosestPairs> = (0..stages)
        .map(|_| ClosestPairs::with_capacity(8))
        .collect();
    let mut bad = poses[0].clone();
    bad[3].translation.vector.y = f64::NAN;
    let mut kept = 0;
    let info = measure(|| {
        for round in 0..10 {
            for (k, (p, out)) in poses.iter().zip(buffers.iter_mut()).enumerate() {
                let t = 0.01 * (round * stages + k) as f64;
                scene.closest_pairs(p, t, 0.5, out).unwrap();
                kept += out.as_slice().len();
            }
            // The ball moves (as a tracked obstacle would), a bad update is refused.
            let moved =
                Sphere::new(Point3::new(0.3, 0.1 + 0.01 * round as f64, 0.4), 0.05).unwrap();
            scene
                .set_obstacle_motion(
                    0,
                    ObstacleShape::Sphere(moved),
                    Vector3::new(0.0, -0.1, 0.0),
                )
                .unwrap();
            let nan = ObstacleShape::Sphere(Sphere {
                center: Point3::origin(),
                radius: f64::NAN,
            });
            assert!(scene.set_obstacle_motion(0, nan, Vector3::zeros()).is_err());
            assert!(scene.set_obstacle_motion(7, nan, Vector3::zeros()).is_err());
            assert!(scene
                .closest_pairs(&bad, 0.0, 0.5, &mut buffers[0])
                .is_err());
            assert!(scene
                .closest_pairs(&poses[0][1..], 0.0, 0.5, &mut buffers[0])
                .is_err());
            assert!(scene
                .closest_pairs(&poses[0], f64::INFINITY, 0.5, &mut buffers[0])
                .is_err());
        }
    });
    println!(
        "closest pairs, {} capsules, {} self pairs, 3 obstacles, {stages} stages x 10: {} allocations, {} bytes, {kept} pairs kept",
        scene.world_capsules().len(),
        scene.self_pairs().len(),
        info.count_total,
        info.bytes_total
    );
    assert!(kept > 0, "the test kept no pair: it would prove nothing");
    let ok = info.count_total == 0 && info.count_current == 0;
    println!(
        "test closest_pairs_allocate_nothing ... {}",
        if ok { "ok" } else { "FAILED" }
    );
    ok
}

/// One provider cycle at N = 20 along a plan (every stage at its own state), then cycles
/// without a plan (at the state) and one refused (too few rows): nothing allocates.
fn provider_allocates_nothing(
    path: &std::path::Path,
    options: mpc_collision::GeometryOptions,
) -> bool {
    let model = model_urdf::RigidBodyModel::from_urdf_file(path).unwrap();
    let geometry = RobotGeometry::from_urdf_file(path, &options).unwrap();
    let scene = CollisionScene::new(geometry, &PairRules::default(), obstacles()).unwrap();
    let settings = RowSettings {
        max_rows: 8,
        activation: 0.5,
        ..RowSettings::default()
    };
    let q0 = [2.5, 0.0, 0.0, 0.5, 0.0, 0.5, 0.0];
    let lin = CollisionLinearizer::new(model, scene, settings, &q0).unwrap();
    let mut provider = CollisionStageTerms::new(lin, 0.001, 0.01)
        .unwrap()
        .keeping_stages(20, 0.01, 0.005)
        .unwrap();
    let (n, nx) = (20, 14);
    let mut terms = GeneralTerms {
        rows: Some(settings.template(nx).into_general_rows()),
        ..Default::default()
    }
    .per_stage(n);
    let mut shared = GeneralTerms {
        rows: Some(settings.template(nx).into_general_rows()),
        ..Default::default()
    };
    let x0: Vec<f64> = q0.iter().flat_map(|&q| [q, 0.0]).collect();
    let plan: Vec<f64> = (0..n)
        .flat_map(|k| q0.iter().flat_map(move |&q| [q + 0.01 * k as f64, 0.0]))
        .collect();
    let u = [0.0; 7];
    let along = StagePoint {
        x0: &x0,
        u_prev: &u,
        plan_states: &plan,
        plan_inputs: &[],
        age: 0,
        keep_later_stages: false,
    };
    let fresh = StagePoint {
        plan_states: &[],
        ..along
    };
    let keeping = StagePoint {
        keep_later_stages: true,
        ..along
    };
    let mut active = 0;
    let info = measure(|| {
        for _ in 0..10 {
            provider.update(&along, &mut terms).unwrap();
            provider.update(&keeping, &mut terms).unwrap();
            provider.update(&fresh, &mut terms).unwrap();
            assert!(provider.update(&along, &mut shared).is_err());
            let rows = terms.rows.as_ref().unwrap();
            active += rows
                .lower
                .values()
                .iter()
                .flatten()
                .filter(|&&l| l != mpc_collision::INACTIVE_LOWER)
                .count();
        }
    });
    println!(
        "collision rows provider, N = {n}, M = 8, xArm7, 3 obstacles: {} allocations, {} bytes, {active} active rows",
        info.count_total, info.bytes_total
    );
    assert!(
        active > 0,
        "no row was active: the test would prove nothing"
    );
    let ok = info.count_total == 0 && info.count_current == 0;
    println!(
        "test collision_rows_provider_allocates_nothing ... {}",
        if ok { "ok" } else { "FAILED" }
    );
    ok
}
