//! The arm's collision geometry for the `obstacle` and `self_collision` scenarios: the URDF's
//! `<collision>` elements as link capsules (mpc-collision), restricted to the links the
//! controlled chain has as frames, the sphere on the circle or the arm's own pairs
//! (`self_collision`), and the scene that measures their distances.

use model_urdf::RigidBodyModel;
use mpc_collision::{
    CollisionError, CollisionScene, GeometryOptions, Obstacle, ObstacleShape, PairRules,
    RobotGeometry, Sphere,
};
use nalgebra::{Isometry3, Point3, Rotation3, UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};

/// The ROS packages the URDF's `package://NAME/…` mesh names use, each resolved to the
/// nearest folder up from the URDF's own named `NAME` (example-robot-data's
/// `package://example-robot-data/robots/…` is the folder holding its `robots/`), or holding a
/// folder `NAME`. A package found nowhere is left out (the mesh's error then names it).
/// Reads no file; looks at the folders up from the URDF's. Allocates.
pub fn package_dirs(urdf: &Path, text: &str) -> Vec<(String, PathBuf)> {
    let mut names: Vec<&str> = text
        .split("package://")
        .skip(1)
        .filter_map(|rest| rest.split('/').next())
        .filter(|n| !n.is_empty())
        .collect();
    names.sort_unstable();
    names.dedup();
    let dir = urdf.parent().map(Path::to_path_buf).unwrap_or_default();
    let dir = dir.canonicalize().unwrap_or(dir);
    names
        .into_iter()
        .filter_map(|name| {
            dir.ancestors().find_map(|a| {
                if a.file_name().is_some_and(|f| f == name) {
                    Some((name.to_string(), a.to_path_buf()))
                } else if a.join(name).is_dir() {
                    Some((name.to_string(), a.join(name)))
                } else {
                    None
                }
            })
        })
        .collect()
}

/// The link capsules of the URDF at `urdf` for the links of `model` (the controlled chain's
/// frames) that have geometry, its `package://` meshes resolved by [`package_dirs`]. Refuses
/// an unreadable file ([`CollisionError::Io`], naming it) and what mpc-collision's URDF
/// reader refuses (a mesh it cannot find or read, naming it). Allocates (setup time): the
/// file is read once and its geometry built twice.
pub fn arm_geometry(urdf: &Path, model: &RigidBodyModel) -> Result<RobotGeometry, CollisionError> {
    let text = std::fs::read_to_string(urdf).map_err(|e| CollisionError::Io {
        path: urdf.display().to_string(),
        message: e.to_string(),
    })?;
    let mut options = GeometryOptions {
        package_dirs: package_dirs(urdf, &text),
        base_dir: urdf.parent().map(Path::to_path_buf),
        ..GeometryOptions::default()
    };
    let all = RobotGeometry::from_urdf_str(&text, &options)?;
    let links: Vec<String> = all
        .link_names()
        .iter()
        .filter(|l| model.frame_id(l).is_ok())
        .filter(|l| all.capsules_of(l).is_ok_and(|c| !c.is_empty()))
        .cloned()
        .collect();
    options.links = Some(links);
    RobotGeometry::from_urdf_str(&text, &options)
}

/// The scene of `geometry` and one sphere (`centre`, `radius`), obstacle pairs only (the
/// `obstacle` scenario does not add self-collision rows). Refuses a non-finite centre or a
/// radius that is not finite and positive, as mpc-collision does. Allocates (setup time).
pub fn sphere_scene(
    geometry: RobotGeometry,
    centre: &Vector3<f64>,
    radius: f64,
) -> Result<CollisionScene, CollisionError> {
    let ball = Sphere::new(Point3::from(*centre), radius)?;
    let obstacle = Obstacle::new("sphere", ObstacleShape::Sphere(ball))?;
    let obstacles_only = PairRules {
        min_joints_apart: usize::MAX,
        ..PairRules::default()
    };
    CollisionScene::new(geometry, &obstacles_only, vec![obstacle])
}

/// The scene of `geometry` with no obstacle and the self-collision pairs of
/// `PairRules::default()` (links at least two moving joints apart), less the capsule pairs
/// that already overlap at `model`'s zero configuration (conservative capsules of links two
/// joints apart often meet around a short link; a pair in contact everywhere would only hold
/// the arm still: `CollisionScene::deny_overlapping_at`). Refuses what mpc-collision's
/// scene refuses. Allocates (setup time).
pub fn self_scene(
    geometry: RobotGeometry,
    model: &RigidBodyModel,
) -> Result<CollisionScene, CollisionError> {
    let mut scene = CollisionScene::new(geometry, &PairRules::default(), vec![])?;
    let mut ws = model.kinematics_workspace();
    let mut poses = Vec::new();
    link_poses(model, &mut ws, &scene, &vec![0.0; model.dof()], &mut poses);
    scene.deny_overlapping_at(&poses)?;
    Ok(scene)
}

/// Every scene link's pose at `q` into `out`, in the scene's link order (the links not in
/// the model, none after [`arm_geometry`], at the identity). `out` is left empty when the
/// forward kinematics fail (a `q` of the wrong length or not finite). One forward-kinematics
/// pass; allocates only when `out` grows.
pub fn link_poses(
    model: &RigidBodyModel,
    ws: &mut model_urdf::KinematicsWorkspace,
    scene: &CollisionScene,
    q: &[f64],
    out: &mut Vec<Isometry3<f64>>,
) {
    out.clear();
    if model.forward_kinematics(ws, q).is_err() {
        return;
    }
    for name in scene.geometry().link_names() {
        let pose = model
            .frame_id(name)
            .ok()
            .and_then(|f| model.frame_placement(ws, f).ok())
            .map_or_else(Isometry3::identity, |p| {
                let r = Rotation3::from_matrix_unchecked(p.rotation);
                Isometry3::from_parts(p.position.into(), UnitQuaternion::from_rotation_matrix(&r))
            });
        out.push(pose);
    }
}
