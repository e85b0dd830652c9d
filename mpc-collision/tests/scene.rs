//! The scene on the UR5 and xArm7: which self-collision pairs the rules keep, the per-stage
//! closest pairs against brute force, moving obstacles, the start check, bad poses, and the
//! chain rule `∇_q d = nᵀ J_p(q)` against finite differences of the distance over joint
//! angles.

mod common;
use common::*;
use model_urdf::example_robots::{UR5, XARM7};
use mpc_collision::{
    capsule_capsule, ClosestPairs, CollisionError, CollisionScene, HalfSpace, Obstacle,
    ObstacleShape, OrientedBox, PairId, PairRules, RobotGeometry, Sphere, StageError,
};
use nalgebra::{Isometry3, Point3, Vector3};

fn ur5_scene(
    rules: &PairRules,
    obstacles: Vec<Obstacle>,
) -> Option<(CollisionScene, urdf_rs::Robot)> {
    let (path, options) = example_robot(UR5)?;
    let geometry = RobotGeometry::from_urdf_file(&path, &options).unwrap();
    Some((
        CollisionScene::new(geometry, rules, obstacles).unwrap(),
        read_robot(&path),
    ))
}

fn sphere(name: &str, c: [f64; 3], r: f64) -> Obstacle {
    Obstacle::new(
        name,
        ObstacleShape::Sphere(Sphere::new(Point3::from(c), r).unwrap()),
    )
    .unwrap()
}

fn has(pairs: &[(&str, &str)], a: &str, b: &str) -> bool {
    pairs
        .iter()
        .any(|&(x, y)| (x, y) == (a, b) || (x, y) == (b, a))
}

#[test]
fn ur5_pairs_leave_out_adjacent_links_and_follow_the_lists() {
    let Some((scene, _)) = ur5_scene(&PairRules::default(), vec![]) else {
        return;
    };
    let pairs = scene.self_pair_names();
    let g = scene.geometry();
    for &(a, b) in &pairs {
        let (i, j) = (g.link_index(a).unwrap(), g.link_index(b).unwrap());
        assert!(g.joints_between(i, j) >= 2, "{a}–{b} is adjacent");
    }
    assert!(
        !has(&pairs, "shoulder_link", "upper_arm_link"),
        "parent and child"
    );
    assert!(
        !has(&pairs, "wrist_3_link", "ee_link"),
        "the same rigid body"
    );
    assert!(has(&pairs, "base_link", "forearm_link"));
    assert!(has(&pairs, "upper_arm_link", "wrist_2_link"));
    // 8 links with geometry: C(8,2) = 28 pairs, minus the 8 fewer than two moving joints
    // apart: the 6 joints' parent–child pairs, wrist_3–ee_link (one rigid body) and
    // wrist_2–ee_link (across wrist_3's joint alone).
    assert_eq!(pairs.len(), 28 - 8);

    let rules = PairRules::default()
        .with_allowed("upper_arm_link", "shoulder_link")
        .with_denied("base_link", "forearm_link");
    let (scene, _) = ur5_scene(&rules, vec![]).unwrap();
    let pairs = scene.self_pair_names();
    assert!(has(&pairs, "shoulder_link", "upper_arm_link"));
    assert!(!has(&pairs, "base_link", "forearm_link"));
}

#[test]
fn pair_lists_naming_unknown_or_bare_links_are_refused() {
    let Some((path, options)) = example_robot(UR5) else {
        return;
    };
    let geometry = RobotGeometry::from_urdf_file(&path, &options).unwrap();
    let rules = PairRules::default().with_allowed("base_link", "elbow");
    let err = CollisionScene::new(geometry.clone(), &rules, vec![]).unwrap_err();
    assert!(
        matches!(&err, CollisionError::UnknownLink { link, context } if link == "elbow" && *context == "pair allow-list"),
        "{err}"
    );
    let rules = PairRules::default().with_denied("tool0", "base_link");
    let err = CollisionScene::new(geometry.clone(), &rules, vec![]).unwrap_err();
    assert!(
        matches!(&err, CollisionError::NoGeometry { link, context } if link == "tool0" && *context == "pair deny-list"),
        "{err}"
    );
    let err = CollisionScene::new(
        geometry,
        &PairRules::default(),
        vec![sphere("s", [1.0; 3], 0.1), sphere("s", [2.0; 3], 0.1)],
    )
    .unwrap_err();
    assert!(
        matches!(&err, CollisionError::DuplicateObstacle { obstacle } if obstacle == "s"),
        "{err}"
    );
}

#[test]
fn overlapping_pairs_at_a_reference_pose_can_be_denied() {
    let Some((mut scene, robot)) = ur5_scene(&PairRules::default(), vec![]) else {
        return;
    };
    let poses = link_poses(&robot, &[0.0; 6]);
    let before = scene.self_pairs().len();
    let removed = scene.deny_overlapping_at(&poses).unwrap();
    eprintln!("UR5 pairs overlapping at q = 0: {removed:?}");
    assert_eq!(scene.self_pairs().len() + removed.len(), before);
    // What is left is apart at the reference pose.
    scene.set_poses(&poses).unwrap();
    let world = scene.world_capsules();
    for &(i, j) in scene.self_pairs() {
        assert!(capsule_capsule(&world[i], &world[j]).distance >= 0.0);
    }
}

/// The closest pairs are the `M` smallest of all pair distances within the activation
/// distance, in order, over random joint angles and a moving obstacle.
#[test]
fn closest_pairs_match_brute_force() {
    let moving = sphere("ball", [0.4, 0.1, 0.3], 0.05)
        .with_velocity(Vector3::new(-0.2, 0.0, 0.1))
        .unwrap();
    let table = Obstacle::new(
        "table",
        ObstacleShape::HalfSpace(HalfSpace::new(Vector3::z(), -0.2).unwrap()),
    )
    .unwrap();
    let crate_box = OrientedBox::new(
        Isometry3::translation(0.3, -0.4, 0.2),
        Vector3::new(0.1, 0.2, 0.15),
    )
    .unwrap();
    let crate_box = Obstacle::new("crate", ObstacleShape::Box(crate_box)).unwrap();
    let Some((mut scene, robot)) = ur5_scene(&PairRules::default(), vec![moving, table, crate_box])
    else {
        return;
    };
    let mut out = ClosestPairs::with_capacity(5);
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for round in 0..50 {
        let q: Vec<f64> = (0..6).map(|_| 3.0 * next()).collect();
        let t = 0.1 * round as f64;
        let poses = link_poses(&robot, &q);
        let activation = 0.3;
        scene
            .closest_pairs(&poses, t, activation, &mut out)
            .unwrap();
        // Brute force: every pair, from the geometry and the obstacles directly.
        let world: Vec<_> = scene
            .geometry()
            .capsules()
            .iter()
            .map(|c| c.capsule.transformed(&poses[c.link]))
            .collect();
        let mut all: Vec<f64> = Vec::new();
        for o in scene.obstacles() {
            let shape = o.shape_at(t);
            all.extend(world.iter().map(|c| shape.distance_to(c).distance));
        }
        all.extend(
            scene
                .self_pairs()
                .iter()
                .map(|&(i, j)| capsule_capsule(&world[i], &world[j]).distance),
        );
        all.retain(|&d| d <= activation);
        all.sort_by(f64::total_cmp);
        all.truncate(5);
        let got: Vec<f64> = out.as_slice().iter().map(|p| p.contact.distance).collect();
        assert_eq!(got, all, "round {round}");
        for p in out.as_slice() {
            if let PairId::Obstacle { obstacle: 0, .. } = p.pair {
                // The moving ball at t: its witness is R from its centre there.
                let c = Point3::new(0.4, 0.1, 0.3) + Vector3::new(-0.2, 0.0, 0.1) * t;
                assert!(((p.contact.point_on_other - c).norm() - 0.05).abs() < 1e-9);
            }
        }
    }
}

#[test]
fn the_start_check_names_the_obstacle_and_the_link() {
    let Some((mut scene, robot)) = ur5_scene(
        &PairRules::default(),
        vec![sphere("far", [2.0, 2.0, 2.0], 0.1)],
    ) else {
        return;
    };
    let poses = link_poses(&robot, &[0.0; 6]);
    scene.check_start(&poses).unwrap();
    // A ball around the elbow.
    let elbow = poses[scene.geometry().link_index("forearm_link").unwrap()]
        .translation
        .vector;
    let geometry = scene.geometry().clone();
    let obstacles = vec![
        sphere("far", [2.0, 2.0, 2.0], 0.1),
        sphere("elbow_ball", [elbow.x, elbow.y, elbow.z], 0.05),
    ];
    let mut scene = CollisionScene::new(geometry, &PairRules::default(), obstacles).unwrap();
    let err = scene.check_start(&poses).unwrap_err();
    match &err {
        CollisionError::ObstacleContainsLink {
            obstacle,
            link,
            distance,
        } => {
            assert_eq!(obstacle, "elbow_ball");
            assert!(link == "upper_arm_link" || link == "forearm_link", "{link}");
            assert!(*distance < 0.0);
        }
        other => panic!("{other}"),
    }
    assert!(err.to_string().contains("`elbow_ball`"));
}

#[test]
fn bad_poses_and_times_are_refused() {
    let Some((mut scene, robot)) =
        ur5_scene(&PairRules::default(), vec![sphere("s", [1.0; 3], 0.1)])
    else {
        return;
    };
    let mut out = ClosestPairs::with_capacity(3);
    let mut poses = link_poses(&robot, &[0.0; 6]);
    let err = scene
        .closest_pairs(&poses[1..], 0.0, 0.1, &mut out)
        .unwrap_err();
    assert_eq!(
        err,
        StageError::PoseCount {
            expected: poses.len(),
            got: poses.len() - 1
        }
    );
    let forearm = scene.geometry().link_index("forearm_link").unwrap();
    poses[forearm].translation.vector.x = f64::NAN;
    let err = scene.closest_pairs(&poses, 0.0, 0.1, &mut out).unwrap_err();
    assert_eq!(err, StageError::NonFinitePose { link: forearm });
    assert_eq!(scene.link_name(forearm), "forearm_link");
    let text = scene.check_start(&poses).unwrap_err().to_string();
    assert!(text.contains("`forearm_link`"), "{text}");
    poses[forearm].translation.vector.x = 0.0;
    let err = scene
        .closest_pairs(&poses, f64::NAN, 0.1, &mut out)
        .unwrap_err();
    assert!(matches!(err, StageError::NonFinite { field: "time", .. }));
}

/// `∇_q d = nᵀ J_p(q)` with `J_p` the Jacobian of the witness point held fixed in its link
/// (here by finite differences of the tests' own kinematics), against finite differences of
/// the distance itself; for self-collision `nᵀ (J_p₁ − J_p₂)`.
#[test]
fn joint_gradient_by_the_chain_rule_matches_finite_differences() {
    for (relative, q0) in [
        (UR5, vec![0.3, -1.2, 1.9, -0.6, 1.1, 0.2]),
        (XARM7, vec![0.2, 0.7, -0.3, 1.6, 0.4, 0.9, -0.5]),
    ] {
        let Some((path, options)) = example_robot(relative) else {
            return;
        };
        let robot = read_robot(&path);
        let geometry = RobotGeometry::from_urdf_file(&path, &options).unwrap();
        let box_ = OrientedBox::new(
            Isometry3::translation(0.45, 0.3, 0.1),
            Vector3::new(0.1, 0.1, 0.1),
        )
        .unwrap();
        let obstacles = vec![
            sphere("ball", [0.3, 0.2, 0.5], 0.05),
            Obstacle::new("box", ObstacleShape::Box(box_)).unwrap(),
        ];
        let mut scene = CollisionScene::new(geometry, &PairRules::default(), obstacles).unwrap();
        let n = dof(&robot);
        let mut out = ClosestPairs::with_capacity(64);
        scene
            .closest_pairs(&link_poses(&robot, &q0), 0.0, 10.0, &mut out)
            .unwrap();
        let pairs: Vec<_> = out.as_slice().to_vec();
        assert!(pairs.len() > 10);
        let distance_of = |scene: &mut CollisionScene, q: &[f64], pair: PairId| {
            let mut all = ClosestPairs::with_capacity(1000);
            scene
                .closest_pairs(&link_poses(&robot, q), 0.0, 1e9, &mut all)
                .unwrap();
            all.as_slice()
                .iter()
                .find(|p| p.pair == pair)
                .unwrap()
                .contact
                .distance
        };
        let poses0 = link_poses(&robot, &q0);
        let mut checked = 0;
        for p in &pairs {
            let c = &p.contact;
            // The witness points, held fixed in their links.
            let (link1, link2) = match p.pair {
                PairId::Obstacle { capsule, .. } => {
                    (scene.geometry().capsules()[capsule].link, None)
                }
                PairId::SelfCollision { first, second } => {
                    let caps = scene.geometry().capsules();
                    (caps[first].link, Some(caps[second].link))
                }
            };
            let local1 = poses0[link1].inverse_transform_point(&c.point_on_capsule);
            let local2 = link2.map(|l| (l, poses0[l].inverse_transform_point(&c.point_on_other)));
            let h = 1e-6;
            let mut max_err: f64 = 0.0;
            let mut kink = false;
            for k in 0..n {
                let (mut qp, mut qm) = (q0.clone(), q0.clone());
                qp[k] += h;
                qm[k] -= h;
                let (pp, pm) = (link_poses(&robot, &qp), link_poses(&robot, &qm));
                let mut jp = (pp[link1] * local1 - pm[link1] * local1) / (2.0 * h);
                if let Some((l2, local)) = local2 {
                    jp -= (pp[l2] * local - pm[l2] * local) / (2.0 * h);
                }
                let chain = c.normal.dot(&jp);
                let fd = (distance_of(&mut scene, &qp, p.pair)
                    - distance_of(&mut scene, &qm, p.pair))
                    / (2.0 * h);
                // A kink (a tie between witnesses): the difference depends on the step.
                let (mut qp2, mut qm2) = (q0.clone(), q0.clone());
                qp2[k] += 10.0 * h;
                qm2[k] -= 10.0 * h;
                let fd2 = (distance_of(&mut scene, &qp2, p.pair)
                    - distance_of(&mut scene, &qm2, p.pair))
                    / (20.0 * h);
                kink |= (fd - fd2).abs() > 1e-5;
                max_err = max_err.max((chain - fd).abs());
            }
            if !kink {
                assert!(
                    max_err < 1e-6,
                    "{relative} {:?}: chain rule off by {max_err}",
                    p.pair
                );
                checked += 1;
            }
        }
        assert!(
            checked > 10,
            "{relative}: only {checked} pairs away from kinks"
        );
    }
}
