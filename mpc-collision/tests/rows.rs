//! The linearised collision rows on the UR5 and xArm7: `∇_q d` against central differences
//! of the exact distance along each joint (obstacle and self-collision pairs), the rows
//! written from it (`G x̄ − lower = d − d_safe`, unused rows inactive, other rows untouched),
//! the provider along a plan, and the refusals naming the field.

mod common;
use common::*;
use model_urdf::example_robots::{UR5, XARM7};
use model_urdf::RigidBodyModel;
use mpc_collision::{
    CollisionError, CollisionLinearizer, CollisionScene, CollisionStageTerms, Obstacle,
    ObstacleShape, OrientedBox, PairRules, RobotGeometry, RowSettings, Softness, Sphere,
    StageError, INACTIVE_LOWER,
};
use mpc_traits::terms::{GeneralTerms, PerStage, StagePoint, StageTerms};
use nalgebra::{DMatrix, Isometry3, Point3, Vector3};

fn sphere(name: &str, c: [f64; 3], r: f64) -> Obstacle {
    Obstacle::new(
        name,
        ObstacleShape::Sphere(Sphere::new(Point3::from(c), r).unwrap()),
    )
    .unwrap()
}

/// The model and the scene of an example robot, or `None` (SKIPPED) without the package.
fn robot(
    relative: &str,
    rules: &PairRules,
    obstacles: Vec<Obstacle>,
) -> Option<(RigidBodyModel, CollisionScene)> {
    let (path, options) = example_robot(relative)?;
    let model = RigidBodyModel::from_urdf_file(&path).unwrap();
    let geometry = RobotGeometry::from_urdf_file(&path, &options).unwrap();
    Some((
        model,
        CollisionScene::new(geometry, rules, obstacles).unwrap(),
    ))
}

/// Every pair within reach, many rows: the pairs of a configuration are found again at its
/// neighbours.
fn wide() -> RowSettings {
    RowSettings {
        max_rows: 200,
        activation: 2.0,
        safety: 0.0,
        ..RowSettings::default()
    }
}

/// `∇_q d` of every pair at `q` against `(d(q + h eⱼ) − d(q − h eⱼ)) / 2h`; returns the pairs
/// checked.
fn check_gradients(lin: &mut CollisionLinearizer, q: &[f64]) -> usize {
    let base = lin.linearize(q, 0.0).unwrap().clone();
    let h = 1e-6;
    let mut checked = 0;
    for i in 0..base.len() {
        let pair = base.pair(i);
        let grad = base.gradient(i).to_vec();
        let mut fd = vec![0.0; q.len()];
        let mut found = true;
        for j in 0..q.len() {
            let mut d = [0.0; 2];
            for (side, sign) in [(0, 1.0), (1, -1.0)] {
                let mut qs = q.to_vec();
                qs[j] += sign * h;
                let out = lin.linearize(&qs, 0.0).unwrap();
                match (0..out.len()).find(|&m| out.pair(m) == pair) {
                    Some(m) => d[side] = out.distance(m),
                    None => found = false,
                }
            }
            fd[j] = (d[0] - d[1]) / (2.0 * h);
        }
        if !found {
            continue;
        }
        let scale = 1.0 + grad.iter().map(|g| g.abs()).fold(0.0, f64::max);
        for j in 0..q.len() {
            assert!(
                (grad[j] - fd[j]).abs() <= 1e-6 * scale,
                "{pair:?} at q = {q:?}: ∂d/∂q{j} = {} analytic, {} by central differences",
                grad[j],
                fd[j]
            );
        }
        checked += 1;
    }
    checked
}

#[test]
fn ur5_obstacle_gradients_match_central_differences() {
    let obstacles = vec![
        sphere("ball", [0.35, 0.35, 0.5], 0.05),
        Obstacle::new(
            "crate",
            ObstacleShape::Box(
                OrientedBox::new(
                    Isometry3::translation(-0.4, 0.3, 0.3),
                    Vector3::new(0.1, 0.15, 0.2),
                )
                .unwrap(),
            ),
        )
        .unwrap(),
    ];
    let rules = PairRules {
        min_joints_apart: usize::MAX, // obstacles only here
        ..PairRules::default()
    };
    let Some((model, scene)) = robot(UR5, &rules, obstacles) else {
        return;
    };
    let q0 = [0.3, -1.2, 1.4, -1.0, 1.2, 0.4];
    let mut lin = CollisionLinearizer::new(model, scene, wide(), &q0).unwrap();
    let mut checked = 0;
    for k in 0..5 {
        let q: Vec<f64> = q0
            .iter()
            .enumerate()
            .map(|(j, v)| v + 0.13 * (k * j) as f64 % 0.7)
            .collect();
        checked += check_gradients(&mut lin, &q);
    }
    assert!(checked >= 20, "only {checked} pairs checked");
}

#[test]
fn xarm7_self_collision_gradients_match_central_differences() {
    let Some((model, mut scene)) = robot(XARM7, &PairRules::default(), vec![]) else {
        return;
    };
    let zero = [0.0; 7];
    let mut probe = CollisionLinearizer::new(model.clone(), scene.clone(), wide(), &zero).unwrap();
    // The pairs in contact at zero would hold the arm still (CollisionScene docs).
    probe.linearize(&zero, 0.0).unwrap();
    let poses = link_poses_of(&model, &scene, &zero);
    scene.deny_overlapping_at(&poses).unwrap();
    let mut lin = CollisionLinearizer::new(model, scene, wide(), &zero).unwrap();
    let mut checked = 0;
    for q in [
        [0.2, 0.5, -0.3, 1.2, 0.4, 0.9, -0.2],
        [-0.7, 1.0, 0.6, 2.0, -0.5, 1.4, 0.3],
        [1.1, -0.4, 0.2, 0.8, 1.0, -0.6, 0.7],
    ] {
        checked += check_gradients(&mut lin, &q);
    }
    assert!(checked >= 30, "only {checked} pairs checked");
}

/// The link poses (document order) by the library's kinematics, for the scene's pair pruning.
fn link_poses_of(model: &RigidBodyModel, scene: &CollisionScene, q: &[f64]) -> Vec<Isometry3<f64>> {
    let mut ws = model.kinematics_workspace();
    model.forward_kinematics(&mut ws, q).unwrap();
    scene
        .geometry()
        .link_names()
        .iter()
        .map(|name| match model.frame_id(name) {
            Ok(f) => {
                let p = model.frame_placement(&ws, f).unwrap();
                let r = nalgebra::Rotation3::from_matrix_unchecked(p.rotation);
                Isometry3::from_parts(
                    p.position.into(),
                    nalgebra::UnitQuaternion::from_rotation_matrix(&r),
                )
            }
            Err(_) => Isometry3::identity(),
        })
        .collect()
}

#[test]
fn rows_hold_the_linearisation_and_leave_other_rows_alone() {
    let Some((model, scene)) = robot(
        UR5,
        &PairRules {
            min_joints_apart: usize::MAX,
            ..Default::default()
        },
        vec![sphere("ball", [0.35, 0.3, 0.5], 0.05)],
    ) else {
        return;
    };
    let settings = RowSettings {
        max_rows: 6,
        activation: 0.1,
        safety: 0.02,
        first_row: 2,
        ..RowSettings::default()
    };
    let q = [0.3, -1.2, 1.4, -1.0, 1.2, 0.4];
    let mut lin = CollisionLinearizer::new(model, scene, settings, &q).unwrap();
    let pairs = lin.linearize(&q, 0.0).unwrap().clone();
    assert!(
        (1..6).contains(&pairs.len()),
        "want some rows used and some unused, got {}",
        pairs.len()
    );
    let nc = 10;
    let mut g = DMatrix::from_element(nc, 12, 7.0);
    let mut lower = vec![3.0; nc];
    lin.write_rows(&q, &mut g, None, &mut lower).unwrap();
    let x: Vec<f64> = q.iter().flat_map(|&v| [v, 0.25]).collect();
    for r in 0..nc {
        let gx: f64 = (0..12).map(|c| g[(r, c)] * x[c]).sum();
        match r.checked_sub(2) {
            Some(i) if i < pairs.len() => {
                assert!(
                    (gx - lower[r] - (pairs.distance(i) - 0.02)).abs() < 1e-12,
                    "row {r}"
                );
                assert!((0..6).all(|j| g[(r, 2 * j + 1)] == 0.0), "velocity columns");
            }
            Some(i) if i < 6 => {
                assert!(g.row(r).iter().all(|&v| v == 0.0));
                assert_eq!(lower[r], INACTIVE_LOWER);
            }
            _ => {
                assert!(g.row(r).iter().all(|&v| v == 7.0), "row {r} is another's");
                assert_eq!(lower[r], 3.0);
            }
        }
    }
    let mut short = DMatrix::zeros(7, 12);
    let err = lin
        .write_rows(&q, &mut short, None, &mut [0.0; 7])
        .unwrap_err();
    assert!(
        matches!(err, StageError::RowStorage { needed_rows: 8, .. }),
        "{err}"
    );
    // A short configuration or an input block without the rows is refused, nothing written.
    let before = g.clone();
    let err = lin
        .write_rows(&q[..5], &mut g, None, &mut lower)
        .unwrap_err();
    assert!(
        matches!(
            err,
            StageError::StateLength {
                expected: 6,
                got: 5
            }
        ),
        "{err}"
    );
    let mut h = DMatrix::from_element(7, 6, 1.0);
    let err = lin
        .write_rows(&q, &mut g, Some(&mut h), &mut lower)
        .unwrap_err();
    assert!(
        matches!(err, StageError::RowStorage { needed_rows: 8, .. }),
        "{err}"
    );
    assert_eq!((g, h), (before, DMatrix::from_element(7, 6, 1.0)));
}

/// The UR5 provider over a still ball, keeping stages, its per-stage terms and the state of
/// each stage's plan point (`q + shift_k`).
fn keeping_provider(
    margin: f64,
) -> Option<(CollisionStageTerms, CollisionLinearizer, GeneralTerms)> {
    let ball = sphere("ball", [0.35, 0.6, 0.5], 0.05);
    let (model, scene) = robot(
        UR5,
        &PairRules {
            min_joints_apart: usize::MAX,
            ..Default::default()
        },
        vec![ball],
    )?;
    let settings = RowSettings {
        max_rows: 3,
        activation: 1.0,
        ..RowSettings::default()
    };
    let lin = CollisionLinearizer::new(model, scene, settings, &KEEP_Q).unwrap();
    let provider = CollisionStageTerms::new(lin.clone(), 0.001, 0.01)
        .unwrap()
        .keeping_stages(KEEP_N, 0.01, margin)
        .unwrap();
    let terms = GeneralTerms {
        rows: Some(settings.template(12).into_general_rows()),
        ..Default::default()
    }
    .per_stage(KEEP_N);
    Some((provider, lin, terms))
}

const KEEP_N: usize = 5;
const KEEP_Q: [f64; 6] = [0.3, -1.2, 1.4, -1.0, 1.2, 0.4];

/// A plan with stage `k` at `KEEP_Q + 0.02 k`, stage `moved` shifted by `by` more.
fn keeping_plan(moved: usize, by: f64) -> Vec<f64> {
    (0..KEEP_N)
        .flat_map(|k| {
            let extra = if k == moved { by } else { 0.0 };
            KEEP_Q
                .iter()
                .flat_map(move |&v| [v + 0.02 * k as f64 + extra, 0.1])
        })
        .collect()
}

/// The cycle's point: the plan, and whether the later stages are kept.
fn keeping_point<'a>(x0: &'a [f64], plan: &'a [f64], keep: bool) -> StagePoint<'a> {
    StagePoint {
        x0,
        u_prev: &[0.0; 6],
        plan_states: plan,
        plan_inputs: &[],
        age: 0,
        keep_later_stages: keep,
    }
}

/// Writes a sentinel into every stage's first lower bound.
fn poison(terms: &mut GeneralTerms) {
    for l in terms.rows.as_mut().unwrap().lower.values_mut() {
        l[0] = 123.0;
    }
}

/// Which stages hold the sentinel still (were kept).
fn kept(terms: &GeneralTerms) -> Vec<bool> {
    terms
        .rows
        .as_ref()
        .unwrap()
        .lower
        .values()
        .iter()
        .map(|l| l[0] == 123.0)
        .collect()
}

#[test]
fn a_kept_stage_keeps_its_rows_until_its_plan_moves_or_a_pair_comes_near() {
    let Some((mut provider, mut check, mut terms)) = keeping_provider(0.005) else {
        return;
    };
    let x0: Vec<f64> = KEEP_Q.iter().flat_map(|&v| [v, 0.0]).collect();
    let plan = keeping_plan(0, 0.0);
    let at = |plan, keep| keeping_point(&x0, plan, keep);
    // The first cycle linearises every stage, whatever the plan says.
    poison(&mut terms);
    provider.update(&at(&plan, true), &mut terms).unwrap();
    assert_eq!(kept(&terms), [false; KEEP_N]);
    // Nothing moved: stages 1.. keep their rows, stage 0 is new.
    poison(&mut terms);
    provider.update(&at(&plan, true), &mut terms).unwrap();
    assert_eq!(kept(&terms), [false, true, true, true, true]);
    // Stage 2's plan moved beyond the tolerance: linearised again there, at its new point.
    let moved = keeping_plan(2, 0.011);
    poison(&mut terms);
    provider.update(&at(&moved, true), &mut terms).unwrap();
    assert_eq!(kept(&terms), [false, true, false, true, true]);
    let q2: Vec<f64> = KEEP_Q.iter().map(|&v| v + 0.04 + 0.011).collect();
    let expect = check
        .linearize(&q2, 0.002 + 0.001 + 2.0 * 0.01)
        .unwrap()
        .clone();
    let lower = terms.rows.as_ref().unwrap().lower.at(2);
    let off: f64 = expect.gradient(0).iter().zip(&q2).map(|(g, q)| g * q).sum();
    assert!((lower[0] - (0.01 - expect.distance(0) + off)).abs() < 1e-12);
    // A cycle that does not keep the later stages (a hand-over) linearises them all.
    poison(&mut terms);
    provider.update(&at(&moved, false), &mut terms).unwrap();
    assert_eq!(kept(&terms), [false; KEEP_N]);
    // After the linearizer was lent out (obstacles may have moved), all again.
    provider.update(&at(&moved, true), &mut terms).unwrap();
    let _ = provider.linearizer_mut();
    poison(&mut terms);
    provider.update(&at(&moved, true), &mut terms).unwrap();
    assert_eq!(kept(&terms), [false; KEEP_N]);
    // So does a clock set from outside.
    provider.set_time(1.0);
    poison(&mut terms);
    provider.update(&at(&moved, true), &mut terms).unwrap();
    assert_eq!(kept(&terms), [false; KEEP_N]);
    // And write_stages, the call for another provider's update, writes every stage.
    poison(&mut terms);
    provider
        .write_stages(&at(&moved, true), terms.rows.as_mut().unwrap())
        .unwrap();
    assert_eq!(kept(&terms), [false; KEEP_N]);
}

#[test]
fn near_pairs_and_moving_obstacles_are_linearised_every_cycle() {
    let x0: Vec<f64> = KEEP_Q.iter().flat_map(|&v| [v, 0.0]).collect();
    let plan = keeping_plan(0, 0.0);
    let at = keeping_point(&x0, &plan, true);
    // A margin that makes every pair near: nothing is kept.
    let Some((mut provider, _, mut terms)) = keeping_provider(10.0) else {
        return;
    };
    for _ in 0..3 {
        poison(&mut terms);
        provider.update(&at, &mut terms).unwrap();
        assert_eq!(kept(&terms), [false; KEEP_N]);
    }
    // A moving ball: its rows are for their stage's time, so nothing is kept either.
    let Some((mut provider, _, mut terms)) = keeping_provider(0.005) else {
        return;
    };
    let ball = *provider.linearizer().scene().obstacles()[0].shape();
    provider
        .linearizer_mut()
        .scene_mut()
        .set_obstacle_motion(0, ball, Vector3::new(0.0, -0.1, 0.0))
        .unwrap();
    for _ in 0..3 {
        poison(&mut terms);
        provider.update(&at, &mut terms).unwrap();
        assert_eq!(kept(&terms), [false; KEEP_N]);
    }
}

#[test]
fn keeping_stages_refuses_what_it_cannot_use() {
    let Some((provider, _, _)) = keeping_provider(0.005) else {
        return;
    };
    let fresh = || CollisionStageTerms::new(provider.linearizer().clone(), 0.001, 0.01).unwrap();
    for (horizon, tolerance, margin, field) in [
        (0, 0.01, 0.0, "horizon"),
        (5, f64::NAN, 0.0, "tolerance"),
        (5, -1.0, 0.0, "tolerance"),
        (5, 0.01, -0.1, "margin"),
        (5, 0.01, f64::INFINITY, "margin"),
    ] {
        match fresh().keeping_stages(horizon, tolerance, margin) {
            Err(CollisionError::InvalidArgument { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {:?}", other.map(|_| ())),
        }
    }
}

#[test]
fn the_provider_linearises_each_stage_at_its_planned_state_and_time() {
    // A ball moving along −y: the later stages see it nearer the arm.
    let ball = sphere("ball", [0.35, 0.6, 0.5], 0.05)
        .with_velocity(Vector3::new(0.0, -2.0, 0.0))
        .unwrap();
    let Some((model, scene)) = robot(
        UR5,
        &PairRules {
            min_joints_apart: usize::MAX,
            ..Default::default()
        },
        vec![ball],
    ) else {
        return;
    };
    let settings = RowSettings {
        max_rows: 3,
        activation: 1.0,
        ..RowSettings::default()
    };
    let q = [0.3, -1.2, 1.4, -1.0, 1.2, 0.4];
    let lin = CollisionLinearizer::new(model, scene, settings, &q).unwrap();
    let mut check = lin.clone();
    let mut provider = CollisionStageTerms::new(lin, 0.001, 0.01).unwrap();
    let (n, nx) = (5, 12);
    let mut terms = GeneralTerms {
        rows: Some(settings.template(nx).into_general_rows()),
        ..Default::default()
    }
    .per_stage(n);
    let built = terms.clone();
    let x0: Vec<f64> = q.iter().flat_map(|&v| [v, 0.0]).collect();
    // A plan whose states differ per stage; aged by one step.
    let plan: Vec<f64> = (0..n)
        .flat_map(|k| q.iter().flat_map(move |&v| [v + 0.02 * k as f64, 0.1]))
        .collect();
    let at = StagePoint {
        x0: &x0,
        u_prev: &[0.0; 6],
        plan_states: &plan,
        plan_inputs: &[],
        age: 1,
        keep_later_stages: false,
    };
    provider.update(&at, &mut terms).unwrap();
    built.check_update(&terms).unwrap();
    let rows = terms.rows.as_ref().unwrap();
    for k in 0..n {
        let j = (k + 1).min(n - 1);
        let qk: Vec<f64> = q.iter().map(|&v| v + 0.02 * j as f64).collect();
        let t = 0.001 + k as f64 * 0.01;
        let expect = check.linearize(&qk, t).unwrap().clone();
        let lower = rows.lower.at(k);
        assert_eq!(expect.len(), 3, "stage {k}");
        for (i, &l) in lower.iter().enumerate() {
            let off: f64 = expect.gradient(i).iter().zip(&qk).map(|(g, q)| g * q).sum();
            let want = 0.01 - expect.distance(i) + off;
            assert!((l - want).abs() < 1e-12, "stage {k} row {i}: {l} vs {want}");
        }
    }
    assert!((provider.time() - 0.001).abs() < 1e-15);
    assert!(provider.last_error().is_none());

    // Rows shared by every stage while the plan has five: refused with the reason kept.
    let mut shared = GeneralTerms {
        rows: Some(settings.template(nx).into_general_rows()),
        ..Default::default()
    };
    assert!(provider.update(&at, &mut shared).is_err());
    assert!(matches!(
        provider.last_error(),
        Some(StageError::Terms { .. })
    ));
    // No rows at all.
    assert!(provider.update(&at, &mut GeneralTerms::default()).is_err());
    let _ = PerStage::same(0.0);
}

#[test]
fn bad_input_is_refused_naming_the_field() {
    let Some((model, scene)) = robot(UR5, &PairRules::default(), vec![]) else {
        return;
    };
    let q = [0.3, -1.2, 1.4, -1.0, 1.2, 0.4];
    let field = |e: CollisionError| match e {
        CollisionError::InvalidArgument { field, .. } => field,
        other => panic!("expected a refused argument, got {other}"),
    };
    let bad = [
        (
            RowSettings {
                max_rows: 0,
                ..RowSettings::default()
            },
            "max_rows",
        ),
        (
            RowSettings {
                safety: -0.1,
                ..RowSettings::default()
            },
            "safety",
        ),
        (
            RowSettings {
                activation: 0.005,
                ..RowSettings::default()
            },
            "activation",
        ),
        (
            RowSettings {
                softness: Softness::Soft { l1: 1.0, l2: 0.0 },
                ..RowSettings::default()
            },
            "softness.l2",
        ),
        (
            RowSettings {
                softness: Softness::Soft {
                    l1: f64::NAN,
                    l2: 1.0,
                },
                ..RowSettings::default()
            },
            "softness.l1",
        ),
    ];
    for (settings, name) in bad {
        let e = CollisionLinearizer::new(model.clone(), scene.clone(), settings, &q).unwrap_err();
        assert_eq!(field(e), name);
    }
    let e = CollisionLinearizer::new(
        model.clone(),
        scene.clone(),
        RowSettings::default(),
        &q[..5],
    )
    .unwrap_err();
    assert_eq!(field(e.clone()), "q_start");
    assert!(e.to_string().contains("expected 6"), "{e}");
    let e = CollisionLinearizer::new(
        model.clone(),
        scene.clone(),
        RowSettings::default(),
        &[f64::NAN; 6],
    )
    .unwrap_err();
    assert_eq!(field(e), "q_start");

    // An obstacle that contains the arm at the start: named with the link.
    let (path, options) = example_robot(UR5).unwrap();
    let geometry = RobotGeometry::from_urdf_file(&path, &options).unwrap();
    let mut ws = model.kinematics_workspace();
    model.forward_kinematics(&mut ws, &q).unwrap();
    let elbow = model
        .frame_placement(&ws, model.frame_id("forearm_link").unwrap())
        .unwrap()
        .position;
    let inside = sphere("boulder", [elbow.x, elbow.y, elbow.z], 0.1);
    let crowded = CollisionScene::new(geometry, &PairRules::default(), vec![inside]).unwrap();
    match CollisionLinearizer::new(model.clone(), crowded, RowSettings::default(), &q) {
        Err(CollisionError::ObstacleContainsLink { obstacle, link, .. }) => {
            assert_eq!(obstacle, "boulder");
            assert!(!link.is_empty());
        }
        other => panic!("expected the start check to refuse, got {other:?}"),
    }

    // A scene whose links the model lacks (the UR5's geometry on the xArm7's model).
    let Some((xarm, _)) = robot(XARM7, &PairRules::default(), vec![]) else {
        return;
    };
    match CollisionLinearizer::new(xarm, scene.clone(), RowSettings::default(), &[0.0; 7]) {
        Err(CollisionError::UnknownLink { link, context }) => {
            assert!(scene.geometry().link_names().contains(&link), "{link}");
            assert!(context.contains("kinematic model"), "{context}");
        }
        other => panic!("expected an unknown link, got {other:?}"),
    }

    // Per stage: a configuration of the wrong size or not finite, a non-finite time.
    let mut lin = CollisionLinearizer::new(model, scene, RowSettings::default(), &q).unwrap();
    assert!(matches!(
        lin.linearize(&q[..3], 0.0),
        Err(StageError::StateLength {
            expected: 6,
            got: 3
        })
    ));
    assert!(matches!(
        lin.linearize(&[f64::INFINITY; 6], 0.0),
        Err(StageError::NonFinite { .. })
    ));
    assert!(matches!(
        lin.linearize(&q, f64::NAN),
        Err(StageError::NonFinite { field: "time", .. })
    ));
}
