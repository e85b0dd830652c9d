//! Collision rows in the closed loop (`mpc_collision::CollisionStageTerms` given to the
//! controller with `set_stage_terms`), on example-robot-data arms simulated by mpc-sim's
//! nonlinear plant at 1 kHz, `prediction_model: along_plan`, the riccati solver:
//!
//! * UR5: a joint-space reference that swings the wrist into a sphere of radius 0.05 m and
//!   back. On the plant's states the exact distance of every link capsule to the sphere stays
//!   ≥ 0, the arm tracks the reference again once it has left the sphere, every cycle solves.
//! * xArm7: a joint-space reference that folds the arm onto itself (the first of a few folds
//!   whose far end puts a self-collision pair into contact); no pair comes closer than the
//!   safety distance, to 1 mm (the linearisation's error along the fold), every cycle solves.
//!
//! The distances are measured by the scene on the plant's joint positions, independently of
//! the controller's linearisation.

use model_urdf::example_robots::{self as erd, UR5, XARM7};
use model_urdf::{ReferenceFrame, RigidBodyModel};
use mpc_collision::{
    ClosestPairs, CollisionLinearizer, CollisionScene, CollisionStageTerms, GeometryOptions,
    Obstacle, ObstacleShape, PairRules, RobotGeometry, RowSettings, Softness, Sphere,
};
use mpc_config::config::SolverKind;
use mpc_config::params::{ParamValue, Parameters};
use mpc_controller::{LoanedInterfaces, MpcController};
use mpc_sim::arm::arm_robot;
use mpc_sim::prediction::prediction_model;
use mpc_sim::scenario::{Overrides, Scenario};
use mpc_sim::settings::PredictionModel;
use mpc_sim::sim::initial_plant;
use nalgebra::{Isometry3, Point3, Rotation3, UnitQuaternion};
use std::time::Duration;

const RATE: f64 = 1000.0;

/// Slack penalties above the rows' multipliers against the arm defaults' position weight
/// (10⁵ per rad²): the rows hold exactly while they can.
const STIFF: Softness = Softness::Soft { l1: 1e6, l2: 1e8 };

/// The URDF path and the geometry options resolving example-robot-data's meshes.
fn example(relative: &str) -> Option<(std::path::PathBuf, GeometryOptions)> {
    let path = erd::installed(relative)?;
    let package = erd::robots_dir()?.parent()?.to_path_buf();
    let options = GeometryOptions {
        package_dirs: vec![("example-robot-data".into(), package)],
        ..GeometryOptions::default()
    };
    Some((path, options))
}

/// Every URDF link's pose (document order of `scene`) at `q`, by the model's kinematics.
fn link_poses(model: &RigidBodyModel, scene: &CollisionScene, q: &[f64]) -> Vec<Isometry3<f64>> {
    let mut ws = model.kinematics_workspace();
    model.forward_kinematics(&mut ws, q).unwrap();
    scene
        .geometry()
        .link_names()
        .iter()
        .map(|name| match model.frame_id(name) {
            Ok(f) => {
                let p = model.frame_placement(&ws, f).unwrap();
                let r = Rotation3::from_matrix_unchecked(p.rotation);
                Isometry3::from_parts(p.position.into(), UnitQuaternion::from_rotation_matrix(&r))
            }
            Err(_) => Isometry3::identity(),
        })
        .collect()
}

/// The smallest exact signed distance over the scene's pairs (obstacles and self pairs) at `q`.
fn min_distance(model: &RigidBodyModel, scene: &mut CollisionScene, q: &[f64]) -> f64 {
    let poses = link_poses(model, scene, q);
    let mut one = ClosestPairs::with_capacity(1);
    scene
        .closest_pairs(&poses, 0.0, f64::MAX, &mut one)
        .unwrap();
    one.as_slice()
        .first()
        .map_or(f64::INFINITY, |p| p.contact.distance)
}

/// The controller parameters of mpc-sim's arm defaults at 1 kHz with `along_plan` and
/// riccati, plus the collision rows of `settings` as the general rows.
fn parameters(scenario: &Scenario, settings: &RowSettings, nx: usize) -> Parameters {
    let mut p = scenario.parameters.clone();
    let t = settings.template(nx);
    let d = |v: Vec<f64>| ParamValue::DoubleArray(v);
    p.set("G_data", d(t.g.transpose().as_slice().to_vec()))
        .unwrap();
    p.set("constraint_lower", d(t.lower.clone())).unwrap();
    p.set("constraint_upper", d(t.upper.clone())).unwrap();
    let soft: Vec<i64> = t.soft.iter().map(|s| s.row as i64).collect();
    p.set("constraint_soft_indices", ParamValue::IntegerArray(soft))
        .unwrap();
    p.set(
        "constraint_soft_l1",
        d(t.soft.iter().map(|s| s.l1).collect()),
    )
    .unwrap();
    p.set(
        "constraint_soft_l2",
        d(t.soft.iter().map(|s| s.l2).collect()),
    )
    .unwrap();
    p.set("reference_preview", ParamValue::Bool(false)).unwrap();
    p
}

/// The scenario of mpc-sim's arm defaults for `model`, starting at rest at `q_start`.
fn scenario(model: &RigidBodyModel, q_start: &[f64], seconds: f64) -> Scenario {
    let robot = arm_robot(model.clone()).unwrap().shared();
    let over = Overrides {
        rate: Some(RATE),
        duration: Some(seconds),
        solver: Some(SolverKind::Riccati),
        prediction_model: Some(PredictionModel::AlongPlan),
        initial_state: Some(q_start.iter().flat_map(|&q| [q, 0.0]).collect()),
        ..Default::default()
    };
    let mut s = Scenario::defaults(&robot, "collision", &over).unwrap();
    s.sim.prediction_model.linearize_at = q_start.to_vec();
    s
}

/// What a run saw.
struct Run {
    /// Joint positions of the plant after each cycle.
    q: Vec<Vec<f64>>,
    /// The reference of each cycle.
    reference: Vec<Vec<f64>>,
    solved: usize,
    cycles: usize,
}

/// The closed loop: the controller with the collision rows, the plant, `reference(t)`.
fn run(
    model: &RigidBodyModel,
    scenario: &Scenario,
    rows: (CollisionLinearizer, RowSettings),
    reference: impl Fn(f64) -> Vec<f64>,
) -> Run {
    let n = model.dof();
    let period = 1.0 / RATE;
    let (linearizer, settings) = rows;
    let dt = scenario.config.dt;
    let provider = CollisionStageTerms::new(linearizer, period, dt).unwrap();
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.set_parameters(parameters(scenario, &settings, 2 * n))
        .unwrap();
    let prediction = prediction_model(model, &scenario.sim.prediction_model, dt).unwrap();
    c.set_model(Box::new(prediction.model)).unwrap();
    c.set_parameter("prediction_model", ParamValue::String("along_plan".into()))
        .unwrap();
    c.set_linearizer(Box::new(model.linearizer())).unwrap();
    c.set_expected_period(Duration::from_secs_f64(period))
        .unwrap();
    c.set_stage_terms(Box::new(provider)).unwrap();
    c.on_configure().unwrap();
    let mut plant = initial_plant(model.clone(), scenario).unwrap();
    let hold = model.static_hold(plant.position()).unwrap();
    plant.set_effort(hold.as_slice()).unwrap();
    let state = |p: &mpc_sim::plant::Plant| -> Vec<f64> {
        p.position()
            .iter()
            .zip(p.velocity())
            .flat_map(|(&q, &v)| [q, v])
            .collect()
    };
    c.on_activate(&state(&plant), Some(hold.as_slice()))
        .unwrap();
    let writer = c.reference_writer();
    let cycles = (scenario.sim.duration * RATE).round() as usize;
    let mut out = Run {
        q: vec![],
        reference: vec![],
        solved: 0,
        cycles,
    };
    let mut u = hold.as_slice().to_vec();
    for k in 0..cycles {
        let t = k as f64 * period;
        let r = reference(t);
        let rv: Vec<f64> = {
            let ahead = reference(t + 1e-3);
            r.iter()
                .zip(&ahead)
                .flat_map(|(&a, &b)| [a, (b - a) / 1e-3])
                .collect()
        };
        writer.write(&rv).unwrap();
        let x = state(&plant);
        let report = c
            .try_update(
                Duration::from_secs_f64(t),
                Duration::from_secs_f64(period),
                LoanedInterfaces {
                    state: &x,
                    command: &mut u,
                },
            )
            .unwrap();
        if report.fallback_reason.is_none() {
            out.solved += 1;
        }
        assert!(u.iter().all(|v| v.is_finite()), "cycle {k}: {u:?}");
        plant.set_effort(&u).unwrap();
        plant.advance().unwrap();
        out.q.push(plant.position().to_vec());
        out.reference.push(r);
    }
    out
}

/// `a + (b − a)·s(t)`: out over `[0.2, 1.2]` s, held until 1.7 s, back by 2.7 s (half-cosine
/// profiles), then held at `a`.
fn there_and_back(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    let ramp = |x: f64| 0.5 - 0.5 * (std::f64::consts::PI * x.clamp(0.0, 1.0)).cos();
    let s = if t < 1.7 {
        ramp(t - 0.2)
    } else {
        1.0 - ramp(t - 1.7)
    };
    a.iter().zip(b).map(|(&a, &b)| a + (b - a) * s).collect()
}

#[test]
fn ur5_goes_no_closer_than_contact_to_a_sphere_on_its_path_and_tracks_again_after() {
    let Some((path, options)) = example(UR5) else {
        return;
    };
    let model = RigidBodyModel::from_urdf_file(&path).unwrap();
    let q_a = [0.0, -1.3, 1.6, -1.8, -1.57, 0.0];
    let mut q_b = q_a;
    q_b[0] += 0.9; // the shoulder pans the wrist sideways
                   // The sphere where the wrist's last link is at the swing's far end.
    let mut ws = model.kinematics_workspace();
    model.forward_kinematics(&mut ws, &q_b).unwrap();
    let wrist = model.frame_id("wrist_3_link").unwrap();
    let centre = model.frame_placement(&ws, wrist).unwrap().position;
    let ball = Sphere::new(Point3::from(centre), 0.05).unwrap();
    let obstacle = Obstacle::new("ball", ObstacleShape::Sphere(ball)).unwrap();
    let obstacles_only = PairRules {
        min_joints_apart: usize::MAX,
        ..PairRules::default()
    };
    let geometry = RobotGeometry::from_urdf_file(&path, &options).unwrap();
    let scene = CollisionScene::new(geometry, &obstacles_only, vec![obstacle]).unwrap();
    let mut judge = scene.clone();
    let settings = RowSettings {
        max_rows: 4,
        activation: 0.15,
        safety: 0.01,
        softness: STIFF,
        first_row: 0,
    };
    let linearizer = CollisionLinearizer::new(model.clone(), scene, settings, &q_a).unwrap();
    // Without the rows the reference itself would cut deep into the sphere.
    assert!(min_distance(&model, &mut judge, &q_b) < -0.05);
    let _ = ReferenceFrame::LocalWorldAligned;

    let sc = scenario(&model, &q_a, 4.0);
    let r = run(&model, &sc, (linearizer, settings), |t| {
        there_and_back(&q_a, &q_b, t)
    });
    assert_eq!(r.solved, r.cycles, "every cycle solved");
    let distances: Vec<f64> =
        r.q.iter()
            .map(|q| min_distance(&model, &mut judge, q))
            .collect();
    let (worst, at) = distances
        .iter()
        .enumerate()
        .map(|(k, &d)| (d, k))
        .fold((f64::INFINITY, 0), |m, v| if v.0 < m.0 { v } else { m });
    println!("UR5: minimum distance to the sphere {worst:.5} m at cycle {at}");
    assert!(
        worst >= 0.0,
        "penetrated the sphere by {} m at cycle {at}",
        -worst
    );
    // Blocked: the arm stayed away from the far end while the reference was there.
    let blocked = ((1.2 * RATE) as usize..(1.7 * RATE) as usize)
        .map(|k| (r.q[k][0] - r.reference[k][0]).abs())
        .fold(0.0, f64::max);
    assert!(
        blocked > 0.05,
        "the arm was never held back ({blocked} rad)"
    );
    // Free again: tracking the reference at the end.
    let last = r.q.last().unwrap();
    let err = last
        .iter()
        .zip(&q_a)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("UR5: final joint error {err:.2e} rad");
    assert!(err < 5e-3, "not back on the reference: {last:?}");
}

#[test]
fn xarm7_folding_into_its_base_keeps_every_pair_apart() {
    let Some((path, options)) = example(XARM7) else {
        return;
    };
    let model = RigidBodyModel::from_urdf_file(&path).unwrap();
    let geometry = RobotGeometry::from_urdf_file(&path, &options).unwrap();
    let mut scene = CollisionScene::new(geometry, &PairRules::default(), vec![]).unwrap();
    // Capsules of links two joints apart that already overlap at zero would hold the arm
    // still; they are left out (the crate's rule for conservative capsules).
    let zero = vec![0.0; model.dof()];
    scene
        .deny_overlapping_at(&link_poses(&model, &scene, &zero))
        .unwrap();
    let q_a = [0.0, -0.3, 0.0, 0.6, 0.0, 0.9, 0.0];
    let safety = 0.01;
    let mut judge = scene.clone();
    // The first of these folds (shoulder forward, elbow and wrist folded back) that drives a
    // pair into contact: the forearm or the wrist into the base or the upper arm.
    let candidates = [
        [0.0, 0.2, 0.0, 3.5, 0.0, 0.9, 0.0],
        [0.0, 1.2, 0.0, 3.6, 0.0, 1.5, 0.0],
        [0.0, 1.8, 0.0, 3.0, 0.0, 2.5, 0.0],
        [0.0, -0.3, 0.0, 3.8, 0.0, 2.8, 0.0],
        [0.0, 2.0, 0.0, 3.9, 0.0, 3.1, 0.0],
        [0.0, 0.5, 0.0, 3.9, 0.0, 3.1, 0.0],
        [0.0, -1.5, 0.0, 3.0, 0.0, 0.0, 0.0],
        [0.0, -2.0, 0.0, 3.5, 0.0, 2.0, 0.0],
        [0.0, 1.0, 0.0, 3.9, 0.0, -1.6, 0.0],
    ];
    let reaches: Vec<f64> = candidates
        .iter()
        .map(|q| min_distance(&model, &mut judge, q))
        .collect();
    println!("xArm7: minimum pair distance at the candidate far ends {reaches:?} m");
    let Some(pick) = reaches.iter().position(|&d| d < -0.01) else {
        panic!("no candidate reference drives a pair into contact: {reaches:?}");
    };
    let q_b = candidates[pick];
    let settings = RowSettings {
        max_rows: 10,
        activation: 0.15,
        safety,
        softness: Softness::Soft { l1: 1e7, l2: 1e9 },
        first_row: 0,
    };
    let linearizer = CollisionLinearizer::new(model.clone(), scene, settings, &q_a).unwrap();
    let sc = scenario(&model, &q_a, 3.0);
    let r = run(&model, &sc, (linearizer, settings), |t| {
        there_and_back(&q_a, &q_b, t)
    });
    assert_eq!(r.solved, r.cycles, "every cycle solved");
    let worst =
        r.q.iter()
            .map(|q| min_distance(&model, &mut judge, q))
            .fold(f64::INFINITY, f64::min);
    println!("xArm7: minimum self-collision pair distance {worst:.5} m (safety {safety} m)");
    assert!(worst >= safety - 1e-3, "pairs came within {worst} m");
}
