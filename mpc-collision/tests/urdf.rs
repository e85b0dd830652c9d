//! Link geometry from URDF `<collision>` elements: the capsules contain what they stand for
//! (every STL vertex of the example-robot-data arms, box corners, cylinder rims), and bad
//! input is refused naming the link.

mod common;
use common::*;
use model_urdf::example_robots::{PANDA, UR5, XARM7};
use mpc_collision::{Capsule, CollisionError, GeometryOptions, RobotGeometry};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};

/// The vertices of a binary STL file, read here independently of the crate's reader: an
/// 80-byte header, a triangle count, then 50 bytes per triangle (normal, three vertices as
/// little-endian f32, attribute).
fn binary_stl_vertices(path: &std::path::Path) -> Vec<Point3<f64>> {
    let bytes = std::fs::read(path).unwrap();
    let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    assert_eq!(
        bytes.len(),
        84 + 50 * n,
        "{}: not a binary STL",
        path.display()
    );
    let f = |at: usize| f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as f64;
    (0..n)
        .flat_map(|t| (1..4).map(move |v| 84 + 50 * t + 12 * v))
        .map(|at| Point3::new(f(at), f(at + 4), f(at + 8)))
        .collect()
}

fn distance_to_segment(c: &Capsule, p: &Point3<f64>) -> f64 {
    let d = c.b - c.a;
    let s = if d.norm_squared() > 0.0 {
        ((p - c.a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - c.point_at(s)).norm()
}

/// Every vertex of every STL `<collision>` mesh, placed by its origin, lies in one of its
/// link's capsules.
fn meshes_are_covered(relative: &str) {
    let Some((path, options)) = example_robot(relative) else {
        return;
    };
    let geometry = RobotGeometry::from_urdf_file(&path, &options).unwrap();
    let robot = read_robot(&path);
    let package = &options.package_dirs[0];
    let mut checked = 0;
    for link in &robot.links {
        for c in &link.collision {
            let urdf_rs::Geometry::Mesh { filename, scale } = &c.geometry else {
                continue;
            };
            let file = filename
                .strip_prefix(&format!("package://{}/", package.0))
                .unwrap();
            let vertices = binary_stl_vertices(&package.1.join(file));
            let scale = scale.map(|s| s.0).unwrap_or([1.0; 3]);
            let (x, r) = (c.origin.xyz.0, c.origin.rpy.0);
            let pose = Isometry3::from_parts(
                Translation3::new(x[0], x[1], x[2]),
                UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
            );
            let capsules = geometry.capsules_of(&link.name).unwrap();
            for v in &vertices {
                let p = pose * Point3::new(v.x * scale[0], v.y * scale[1], v.z * scale[2]);
                let inside = capsules
                    .iter()
                    .any(|lc| distance_to_segment(&lc.capsule, &p) <= lc.capsule.radius + 1e-9);
                assert!(
                    inside,
                    "{relative}: vertex {p:?} of link `{}` is outside its capsules",
                    link.name
                );
            }
            checked += 1;
        }
        if let Ok(capsules) = geometry.capsules_of(&link.name) {
            for lc in capsules {
                // Conservative, not absurd: an arm link's capsule is well under a metre.
                assert!(
                    lc.capsule.radius < 0.3 && lc.capsule.length() < 1.0,
                    "{}: {:?}",
                    link.name,
                    lc.capsule
                );
                eprintln!(
                    "{relative} {}: length {:.3} radius {:.3}",
                    link.name,
                    lc.capsule.length(),
                    lc.capsule.radius
                );
            }
        }
    }
    assert!(checked >= 7, "{relative}: only {checked} meshes");
}

#[test]
fn ur5_meshes_are_covered() {
    meshes_are_covered(UR5);
}

#[test]
fn xarm7_meshes_are_covered() {
    meshes_are_covered(XARM7);
}

#[test]
fn panda_meshes_and_finger_boxes_are_covered() {
    meshes_are_covered(PANDA);
    let Some((path, options)) = example_robot(PANDA) else {
        return;
    };
    let geometry = RobotGeometry::from_urdf_file(&path, &options).unwrap();
    let robot = read_robot(&path);
    let finger = robot
        .links
        .iter()
        .find(|l| l.name == "panda_leftfinger")
        .unwrap();
    let capsules = geometry.capsules_of("panda_leftfinger").unwrap();
    assert_eq!(capsules.len(), finger.collision.len());
    for (c, lc) in finger.collision.iter().zip(capsules) {
        let urdf_rs::Geometry::Box { size } = &c.geometry else {
            panic!("the finger is boxes");
        };
        let (x, r) = (c.origin.xyz.0, c.origin.rpy.0);
        let pose = Isometry3::from_parts(
            Translation3::new(x[0], x[1], x[2]),
            UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
        );
        for corner in 0..8 {
            let sign = |bit: usize| if corner & (1 << bit) == 0 { -0.5 } else { 0.5 };
            let p = pose * Point3::new(sign(0) * size[0], sign(1) * size[1], sign(2) * size[2]);
            assert!(distance_to_segment(&lc.capsule, &p) <= lc.capsule.radius + 1e-12);
        }
    }
}

const PRIMITIVES: &str = r#"<robot name="prims">
  <link name="base">
    <collision><origin xyz="0.1 0 0.2" rpy="0.3 0.2 0.1"/><geometry><cylinder radius="0.05" length="0.4"/></geometry></collision>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="ball"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="ball"><collision><origin xyz="0 0.3 0"/><geometry><sphere radius="0.07"/></geometry></collision></link>
  <joint name="f" type="fixed"><parent link="ball"/><child link="plate"/></joint>
  <link name="plate"><collision><geometry><box size="0.3 0.1 0.02"/></geometry></collision></link>
  <joint name="f2" type="fixed"><parent link="plate"/><child link="frame"/></joint>
  <link name="frame"/>
  <joint name="f3" type="fixed"><parent link="plate"/><child link="scan"/></joint>
  <link name="scan"><collision><geometry><mesh filename="package://nowhere/scan.dae"/></geometry></collision></link>
</robot>"#;

fn options_without_scan() -> GeometryOptions {
    GeometryOptions {
        links: Some(vec!["base".into(), "ball".into(), "plate".into()]),
        ..GeometryOptions::default()
    }
}

#[test]
fn primitives_become_covering_capsules() {
    let g = RobotGeometry::from_urdf_str(PRIMITIVES, &options_without_scan()).unwrap();
    // Cylinder: the rims (radius 0.05 at z = ±0.2 in the collision frame) are on the capsule.
    let cyl = g.capsules_of("base").unwrap()[0].capsule;
    assert!((cyl.radius - 0.05).abs() < 1e-15 && (cyl.length() - 0.4).abs() < 1e-12);
    let pose = Isometry3::from_parts(
        Translation3::new(0.1, 0.0, 0.2),
        UnitQuaternion::from_euler_angles(0.3, 0.2, 0.1),
    );
    for k in 0..36 {
        let phi = k as f64 * std::f64::consts::PI / 18.0;
        for z in [-0.2, 0.0, 0.2] {
            let p = pose * Point3::new(0.05 * phi.cos(), 0.05 * phi.sin(), z);
            assert!(distance_to_segment(&cyl, &p) <= cyl.radius + 1e-12);
        }
    }
    // Sphere: a ball at its centre.
    let ball = g.capsules_of("ball").unwrap()[0].capsule;
    assert_eq!(
        (ball.a, ball.b, ball.radius),
        (Point3::new(0.0, 0.3, 0.0), Point3::new(0.0, 0.3, 0.0), 0.07)
    );
    // Box 0.3 × 0.1 × 0.02: along x, 0.3 long, radius the half diagonal of 0.1 × 0.02.
    let plate = g.capsules_of("plate").unwrap()[0].capsule;
    assert!((plate.length() - 0.3).abs() < 1e-15);
    assert!((plate.radius - 0.5 * (0.01f64 + 0.0004).sqrt()).abs() < 1e-15);
    // The tree: `plate` is on `ball`'s rigid body, one moving joint from `base`.
    let (base, ball, plate) = (0, 1, 2);
    assert_eq!(g.joints_between(ball, plate), 0);
    assert_eq!(g.joints_between(base, plate), 1);
}

#[test]
fn a_link_without_geometry_is_named() {
    let mut options = options_without_scan();
    options.links.as_mut().unwrap().push("frame".into());
    let err = RobotGeometry::from_urdf_str(PRIMITIVES, &options).unwrap_err();
    assert!(
        matches!(&err, CollisionError::NoGeometry { link, .. } if link == "frame"),
        "{err}"
    );
    assert!(err.to_string().contains("`frame`"));
    let g = RobotGeometry::from_urdf_str(PRIMITIVES, &options_without_scan()).unwrap();
    let err = g.capsules_of("frame").unwrap_err();
    assert!(
        matches!(&err, CollisionError::NoGeometry { link, .. } if link == "frame"),
        "{err}"
    );
    let err = g.capsules_of("elbow").unwrap_err();
    assert!(
        matches!(&err, CollisionError::UnknownLink { link, .. } if link == "elbow"),
        "{err}"
    );
}

#[test]
fn unreadable_meshes_are_named() {
    // A .dae mesh: refused naming the link and the file, with the way out.
    let err = RobotGeometry::from_urdf_str(PRIMITIVES, &GeometryOptions::default()).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("`scan`") && text.contains("scan.dae") && text.contains("override"),
        "{text}"
    );
    // An override replaces it.
    let options = GeometryOptions {
        overrides: vec![(
            "scan".into(),
            vec![Capsule::new(Point3::origin(), Point3::new(0.0, 0.0, 0.1), 0.05).unwrap()],
        )],
        ..GeometryOptions::default()
    };
    let g = RobotGeometry::from_urdf_str(PRIMITIVES, &options).unwrap();
    assert_eq!(g.capsules_of("scan").unwrap().len(), 1);
    // An STL in a package nobody mapped, and a missing file.
    let stl = PRIMITIVES.replace("scan.dae", "scan.stl");
    let text = RobotGeometry::from_urdf_str(&stl, &GeometryOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        text.contains("`scan`") && text.contains("package `nowhere`"),
        "{text}"
    );
    let options = GeometryOptions {
        package_dirs: vec![("nowhere".into(), "/nonexistent".into())],
        ..GeometryOptions::default()
    };
    let text = RobotGeometry::from_urdf_str(&stl, &options)
        .unwrap_err()
        .to_string();
    assert!(
        text.contains("`scan`") && text.contains("/nonexistent/scan.stl"),
        "{text}"
    );
    // An override for a link the URDF lacks.
    let options = GeometryOptions {
        overrides: vec![("elbow".into(), vec![])],
        ..GeometryOptions::default()
    };
    let err = RobotGeometry::from_urdf_str(PRIMITIVES, &options).unwrap_err();
    assert!(
        matches!(&err, CollisionError::UnknownLink { link, .. } if link == "elbow"),
        "{err}"
    );
}

#[test]
fn bad_primitive_sizes_are_named() {
    let bad = PRIMITIVES.replace(r#"radius="0.07""#, r#"radius="-0.07""#);
    let text = RobotGeometry::from_urdf_str(&bad, &options_without_scan())
        .unwrap_err()
        .to_string();
    assert!(
        text.contains("`ball`") && text.contains("sphere") && text.contains("-0.07"),
        "{text}"
    );
}

#[test]
fn bad_overrides_and_obstacles_are_named() {
    use mpc_collision::{Obstacle, ObstacleShape, Sphere};
    let bad = Capsule {
        a: Point3::origin(),
        b: Point3::new(0.0, 0.0, f64::NAN),
        radius: 0.1,
    };
    let options = GeometryOptions {
        overrides: vec![("scan".into(), vec![bad])],
        ..GeometryOptions::default()
    };
    let text = RobotGeometry::from_urdf_str(PRIMITIVES, &options)
        .unwrap_err()
        .to_string();
    assert!(
        text.contains("`scan`") && text.contains("override"),
        "{text}"
    );
    // A sphere built by hand around the constructor is checked again by the obstacle.
    let shape = ObstacleShape::Sphere(Sphere {
        center: Point3::origin(),
        radius: -1.0,
    });
    let err = Obstacle::new("ghost", shape).unwrap_err();
    assert!(
        matches!(&err, CollisionError::InvalidObstacle { obstacle, field: "sphere radius", .. } if obstacle == "ghost"),
        "{err}"
    );
}
