//! Test helpers: example-robot-data's URDFs with their package directory, and link poses by
//! a forward kinematics of the tests' own (joint origin, then the joint's motion), written
//! independently of any library kinematics.
#![allow(dead_code)]

use model_urdf::example_robots;
use mpc_collision::GeometryOptions;
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use std::path::PathBuf;
use urdf_rs::{JointType, Robot};

/// The URDF path and options resolving `package://example-robot-data/…`, or `None` (SKIPPED,
/// or a failed test under CI) when the package is not installed: the workspace's one
/// reference-tool policy.
pub fn example_robot(relative: &str) -> Option<(PathBuf, GeometryOptions)> {
    let path = example_robots::installed(relative)?;
    let robots = example_robots::robots_dir()?;
    let package = robots.parent()?.to_path_buf();
    let options = GeometryOptions {
        package_dirs: vec![("example-robot-data".into(), package)],
        ..GeometryOptions::default()
    };
    Some((path, options))
}

pub fn read_robot(path: &std::path::Path) -> Robot {
    urdf_rs::read_file(path).unwrap()
}

fn origin(o: &urdf_rs::Pose) -> Isometry3<f64> {
    let (x, r) = (o.xyz.0, o.rpy.0);
    Isometry3::from_parts(
        Translation3::new(x[0], x[1], x[2]),
        UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
    )
}

/// The pose of every link (document order) with the moving joints at `q` (by joint order
/// among the moving joints of the URDF, missing entries 0).
pub fn link_poses(robot: &Robot, q: &[f64]) -> Vec<Isometry3<f64>> {
    let moving: Vec<&str> = robot
        .joints
        .iter()
        .filter(|j| j.joint_type != JointType::Fixed)
        .map(|j| j.name.as_str())
        .collect();
    let mut poses: Vec<Option<Isometry3<f64>>> = vec![None; robot.links.len()];
    let index = |name: &str| robot.links.iter().position(|l| l.name == name).unwrap();
    // The root: the link no joint has as child.
    for (i, l) in robot.links.iter().enumerate() {
        if !robot.joints.iter().any(|j| j.child.link == l.name) {
            poses[i] = Some(Isometry3::identity());
        }
    }
    while poses.iter().any(Option::is_none) {
        for j in &robot.joints {
            let (p, c) = (index(&j.parent.link), index(&j.child.link));
            if let (Some(parent), None) = (poses[p], poses[c]) {
                let k = moving.iter().position(|m| *m == j.name);
                let value = k.and_then(|k| q.get(k).copied()).unwrap_or(0.0);
                let axis = Unit::new_normalize(Vector3::from(j.axis.xyz.0));
                let motion = match j.joint_type {
                    JointType::Fixed => Isometry3::identity(),
                    JointType::Prismatic => Isometry3::from_parts(
                        Translation3::from(axis.into_inner() * value),
                        UnitQuaternion::identity(),
                    ),
                    _ => Isometry3::from_parts(
                        Translation3::identity(),
                        UnitQuaternion::from_axis_angle(&axis, value),
                    ),
                };
                poses[c] = Some(parent * origin(&j.origin) * motion);
            }
        }
    }
    poses.into_iter().map(Option::unwrap).collect()
}

/// The number of moving joints.
pub fn dof(robot: &Robot) -> usize {
    robot
        .joints
        .iter()
        .filter(|j| j.joint_type != JointType::Fixed)
        .count()
}
