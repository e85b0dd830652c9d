//! Moving obstacles: the shape at time `t` is the shape at 0 translated by `v t`, for every
//! kind; bad velocities and names are refused naming the obstacle.

use mpc_collision::{
    Capsule, CollisionError, HalfSpace, Obstacle, ObstacleShape, OrientedBox, Sphere,
};
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

fn shapes() -> Vec<ObstacleShape> {
    let pose = Isometry3::from_parts(
        Vector3::new(0.3, -0.2, 0.5).into(),
        UnitQuaternion::from_euler_angles(0.3, -0.4, 1.1),
    );
    vec![
        ObstacleShape::Sphere(Sphere::new(Point3::new(0.3, 0.1, 0.2), 0.1).unwrap()),
        ObstacleShape::Box(OrientedBox::new(pose, Vector3::new(0.1, 0.2, 0.05)).unwrap()),
        ObstacleShape::HalfSpace(HalfSpace::new(Vector3::new(0.2, 0.1, 1.0), 0.05).unwrap()),
    ]
}

#[test]
fn a_moving_obstacle_is_the_same_as_the_static_one_moved_and_the_capsule_moved_back() {
    let v = Vector3::new(0.2, -0.1, 0.05);
    let capsule = Capsule::new(
        Point3::new(-0.4, 0.2, 0.9),
        Point3::new(0.5, -0.3, 1.2),
        0.03,
    )
    .unwrap();
    for shape in shapes() {
        let o = Obstacle::new("o", shape).unwrap().with_velocity(v).unwrap();
        for t in [0.0, 0.5, 2.0] {
            // Translating both by −v t leaves the distance unchanged.
            let moved = o.shape_at(t).distance_to(&capsule);
            let back = Capsule::new(capsule.a - v * t, capsule.b - v * t, capsule.radius).unwrap();
            let reference = shape.distance_to(&back);
            assert!(
                (moved.distance - reference.distance).abs() < 1e-12,
                "{shape:?} t = {t}"
            );
            assert!((moved.normal - reference.normal).norm() < 1e-12);
        }
    }
}

#[test]
fn bad_obstacles_are_named() {
    let shape = shapes()[0];
    let err = Obstacle::new("ball", shape)
        .unwrap()
        .with_velocity(Vector3::new(f64::NAN, 0.0, 0.0))
        .unwrap_err();
    assert!(
        matches!(&err, CollisionError::InvalidObstacle { obstacle, field: "velocity", .. } if obstacle == "ball"),
        "{err}"
    );
    assert!(matches!(
        Obstacle::new(" ", shape),
        Err(CollisionError::InvalidArgument {
            field: "obstacle name",
            ..
        })
    ));
    assert!(Sphere::new(Point3::origin(), 0.0).is_err());
    assert!(HalfSpace::new(Vector3::zeros(), 0.0).is_err());
    assert!(OrientedBox::new(Isometry3::identity(), Vector3::new(0.1, -0.1, 0.1)).is_err());
    assert!(Capsule::new(Point3::origin(), Point3::origin(), f64::INFINITY).is_err());
}

#[test]
fn set_motion_checks_without_changing_on_error() {
    let [ball, bx, plane] = shapes()[..] else {
        unreachable!()
    };
    let mut o = Obstacle::new("o", ball).unwrap();
    o.set_motion(bx, Vector3::new(0.1, 0.0, 0.0)).unwrap();
    assert_eq!(o.shape(), &bx);
    let bad = ObstacleShape::Sphere(Sphere {
        center: Point3::origin(),
        radius: f64::NAN,
    });
    assert_eq!(o.set_motion(bad, Vector3::zeros()), Err("sphere radius"));
    assert_eq!(
        o.set_motion(plane, Vector3::new(f64::INFINITY, 0.0, 0.0)),
        Err("velocity")
    );
    let mut h = match plane {
        ObstacleShape::HalfSpace(h) => h,
        _ => unreachable!(),
    };
    h.normal = nalgebra::Unit::new_unchecked(Vector3::new(0.0, 0.0, 2.0));
    assert_eq!(
        o.set_motion(ObstacleShape::HalfSpace(h), Vector3::zeros()),
        Err("half-space normal")
    );
    // Nothing changed.
    assert_eq!(
        (o.shape(), o.velocity()),
        (&bx, &Vector3::new(0.1, 0.0, 0.0))
    );
    assert_eq!(o.name(), "o");
}
