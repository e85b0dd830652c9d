//! The signed distances against brute-force sampling and independent formulas, their
//! symmetry and sign, and their gradients against finite differences (away from the kinks:
//! a finite difference that changes with its step is a kink and is skipped).

use mpc_collision::{
    capsule_box, capsule_capsule, capsule_half_space, capsule_sphere, Capsule, Contact, HalfSpace,
    OrientedBox, Sphere,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

fn point() -> impl Strategy<Value = Point3<f64>> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| Point3::new(x, y, z))
}

fn capsule() -> impl Strategy<Value = Capsule> {
    (point(), point(), 0.0..0.3f64).prop_map(|(a, b, r)| Capsule::new(a, b, r).unwrap())
}

fn rotation() -> impl Strategy<Value = UnitQuaternion<f64>> {
    (-3.2..3.2f64, -1.6..1.6f64, -3.2..3.2f64)
        .prop_map(|(r, p, y)| UnitQuaternion::from_euler_angles(r, p, y))
}

fn oriented_box() -> impl Strategy<Value = OrientedBox> {
    (
        point(),
        rotation(),
        0.05..0.6f64,
        0.05..0.6f64,
        0.05..0.6f64,
    )
        .prop_map(|(c, q, x, y, z)| {
            OrientedBox::new(
                Isometry3::from_parts(Translation3::from(c.coords), q),
                Vector3::new(x, y, z),
            )
            .unwrap()
        })
}

/// Distance of a point to the box's solid, written independently: in the box frame, the
/// excess of each coordinate over its half extent.
fn point_box_distance(bx: &OrientedBox, p: &Point3<f64>) -> f64 {
    let local = bx.pose.inverse_transform_point(p);
    let excess = Vector3::from_fn(|i, _| (local[i].abs() - bx.half_extents[i]).max(0.0));
    excess.norm()
}

const SAMPLES: usize = 4000;

fn samples(c: &Capsule) -> impl Iterator<Item = Point3<f64>> + '_ {
    (0..=SAMPLES).map(move |i| c.point_at(i as f64 / SAMPLES as f64))
}

/// The witnesses, normal and distance agree with each other.
fn consistent(c: &Contact) {
    assert!((c.normal.norm() - 1.0).abs() < 1e-9, "{c:?}");
    let gap = c.point_on_capsule - c.point_on_other;
    assert!((gap - c.normal * c.distance).norm() < 1e-9, "{c:?}");
    assert!((0.0..=1.0).contains(&c.s));
}

/// Central differences of `f` in every coordinate of `a` and `b` with two steps; `None` if
/// they disagree (a kink), else the gradient.
fn fd_gradient(cap: &Capsule, f: &dyn Fn(&Capsule) -> f64) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let grad = |h: f64| {
        let mut ga = Vector3::zeros();
        let mut gb = Vector3::zeros();
        for i in 0..3 {
            let (mut p, mut m) = (*cap, *cap);
            p.a[i] += h;
            m.a[i] -= h;
            ga[i] = (f(&p) - f(&m)) / (2.0 * h);
            let (mut p, mut m) = (*cap, *cap);
            p.b[i] += h;
            m.b[i] -= h;
            gb[i] = (f(&p) - f(&m)) / (2.0 * h);
        }
        (ga, gb)
    };
    let (a1, b1) = grad(1e-6);
    let (a2, b2) = grad(1e-5);
    ((a1 - a2).norm() + (b1 - b2).norm() < 1e-6).then_some((a1, b1))
}

fn check_gradient(cap: &Capsule, contact: &Contact, f: &dyn Fn(&Capsule) -> f64) {
    if cap.length() < 1e-3 {
        return; // a ball: the split of the gradient between the ends is a convention
    }
    if let Some((fa, fb)) = fd_gradient(cap, f) {
        let (ga, gb) = contact.gradient_wrt_ends();
        assert!(
            (fa - ga).norm() < 1e-5 && (fb - gb).norm() < 1e-5,
            "analytic ({ga:?}, {gb:?}) vs finite differences ({fa:?}, {fb:?}) for {contact:?}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn sphere_matches_sampling_and_gradient(cap in capsule(), c in point(), r in 0.01..0.5f64) {
        let sphere = Sphere::new(c, r).unwrap();
        let contact = capsule_sphere(&cap, &sphere);
        consistent(&contact);
        let brute = samples(&cap).map(|p| (p - c).norm()).fold(f64::INFINITY, f64::min)
            - r - cap.radius;
        let resolution = cap.length() / SAMPLES as f64;
        prop_assert!(contact.distance <= brute + 1e-12);
        prop_assert!(brute - contact.distance <= resolution);
        // The witness on the sphere is on its surface.
        prop_assert!(((contact.point_on_other - c).norm() - r).abs() < 1e-9);
        // A ball is a zero-length capsule: the capsule–capsule query agrees.
        let ball = Capsule::new(c, c, r).unwrap();
        prop_assert!((capsule_capsule(&cap, &ball).distance - contact.distance).abs() < 1e-12);
        check_gradient(&cap, &contact, &|k| capsule_sphere(k, &sphere).distance);
    }

    #[test]
    fn half_space_matches_formula_and_gradient(cap in capsule(), n in point(), off in -0.5..0.5f64) {
        prop_assume!(n.coords.norm() > 0.1);
        let h = HalfSpace::new(n.coords, off).unwrap();
        let contact = capsule_half_space(&cap, &h);
        consistent(&contact);
        let unit = n.coords.normalize();
        let expected = (unit.dot(&cap.a.coords) - off).min(unit.dot(&cap.b.coords) - off) - cap.radius;
        prop_assert!((contact.distance - expected).abs() < 1e-12);
        // The witness on the plane is on it.
        prop_assert!(h.signed_distance(&contact.point_on_other).abs() < 1e-9);
        check_gradient(&cap, &contact, &|k| capsule_half_space(k, &h).distance);
    }

    #[test]
    fn capsules_are_symmetric_and_match_sampling(c1 in capsule(), c2 in capsule()) {
        let d12 = capsule_capsule(&c1, &c2);
        let d21 = capsule_capsule(&c2, &c1);
        consistent(&d12);
        prop_assert!((d12.distance - d21.distance).abs() < 1e-12);
        // Apart (a unique pair of witnesses): the normals are opposite.
        if d12.distance + c1.radius + c2.radius > 1e-6 {
            prop_assert!((d12.normal + d21.normal).norm() < 1e-6);
        }
        let swapped = d12.swapped().unwrap();
        prop_assert!((swapped.normal + d12.normal).norm() < 1e-15);
        // Brute force: a grid over both segments, then each grid point of the first against
        // the exact closest point of the second (a point–segment distance).
        let n = 400;
        let mut brute = f64::INFINITY;
        for i in 0..=n {
            let p = c1.point_at(i as f64 / n as f64);
            let d = c2.b - c2.a;
            let t = if d.norm_squared() > 0.0 { ((p - c2.a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
            brute = brute.min((p - c2.point_at(t)).norm());
        }
        let brute = brute - c1.radius - c2.radius;
        prop_assert!(d12.distance <= brute + 1e-12);
        prop_assert!(brute - d12.distance <= c1.length() / n as f64 + 1e-12);
        check_gradient(&c1, &d12, &|k| capsule_capsule(k, &c2).distance);
        // The second capsule's gradient, through the swapped contact.
        let other = capsule_capsule(&c2, &c1);
        check_gradient(&c2, &other, &|k| capsule_capsule(&c1, k).distance);
        if let (Some((ga, gb)), Some(t)) = (d12.other_gradient_wrt_ends(), d12.other_s) {
            prop_assert!((ga + gb + d12.normal).norm() < 1e-12);
            prop_assert!((0.0..=1.0).contains(&t));
        }
    }

    #[test]
    fn box_apart_matches_sampling(cap in capsule(), bx in oriented_box()) {
        let contact = capsule_box(&cap, &bx);
        consistent(&contact);
        let core = samples(&cap).map(|p| point_box_distance(&bx, &p)).fold(f64::INFINITY, f64::min);
        let resolution = cap.length() / SAMPLES as f64;
        if core > resolution {
            // Apart: the exact value is at most the sampled one, and within the resolution.
            let brute = core - cap.radius;
            prop_assert!(contact.distance <= brute + 1e-12, "{contact:?} vs {brute}");
            prop_assert!(brute - contact.distance <= resolution + 1e-12, "{contact:?} vs {brute}");
            // The witness on the box is on its surface.
            prop_assert!(point_box_distance(&bx, &contact.point_on_other) < 1e-9);
        } else {
            // The segment meets the box (up to the sampling): a penetration.
            prop_assert!(contact.distance <= -cap.radius + resolution, "{contact:?}");
        }
        // Sign: negative exactly when the capsule overlaps the box.
        if core < cap.radius - resolution - 1e-9 {
            prop_assert!(contact.distance < 0.0, "{contact:?} vs sampled core distance {core}");
        }
        if contact.distance > 1e-9 {
            prop_assert!(core >= cap.radius);
        }
        check_gradient(&cap, &contact, &|k| capsule_box(k, &bx).distance);
    }

    /// The penetration depth is a separating translation and the shortest one: moving the
    /// segment by (depth + ε) along the normal separates it from the box; moving it by
    /// 0.99·depth in any sampled direction does not.
    #[test]
    fn box_penetration_is_the_shortest_separating_translation(
        u in point(), b in point(), bx in oriented_box(), dirs in prop::collection::vec(point(), 64)
    ) {
        // One end inside the box: a penetration.
        let a = bx.pose * Point3::from(u.coords.component_mul(&bx.half_extents) * 0.9);
        let seg = Capsule::new(a, b, 0.0).unwrap();
        let contact = capsule_box(&seg, &bx);
        prop_assume!(contact.distance < -1e-3);
        let depth = -contact.distance;
        let moved = |v: Vector3<f64>| Capsule::new(a + v, b + v, 0.0).unwrap();
        let out = capsule_box(&moved(contact.normal * (depth + 1e-6)), &bx);
        prop_assert!(out.distance > 0.0 && out.distance < 2e-6, "{out:?}");
        let still_in = capsule_box(&moved(contact.normal * (0.99 * depth)), &bx);
        prop_assert!(still_in.distance < 0.0);
        for d in dirs {
            prop_assume!(d.coords.norm() > 0.1);
            let v = d.coords.normalize() * (0.99 * depth);
            let sampled_core = samples(&moved(v)).map(|p| point_box_distance(&bx, &p)).fold(f64::INFINITY, f64::min);
            // Still meeting the box: some segment point within the sampling resolution.
            prop_assert!(sampled_core <= seg.length() / SAMPLES as f64 + 1e-9,
                "moving by {v:?} (0.99 of the depth {depth}) separated the segment");
        }
    }
}

#[test]
fn capsule_against_box_face_edge_and_inside() {
    let bx = OrientedBox::new(Isometry3::identity(), Vector3::new(0.5, 0.5, 0.5)).unwrap();
    // Above the top face, parallel to it: distance 0.5, normal +z.
    let cap = Capsule::new(Point3::new(-0.2, 0.0, 1.0), Point3::new(0.2, 0.0, 1.0), 0.0).unwrap();
    let c = capsule_box(&cap, &bx);
    assert!((c.distance - 0.5).abs() < 1e-12 && (c.normal - Vector3::z()).norm() < 1e-12);
    // Across an edge: the segment x = 1, z = 1 along y is √0.5 from the edge (0.5, y, 0.5).
    let cap = Capsule::new(Point3::new(1.0, -2.0, 1.0), Point3::new(1.0, 2.0, 1.0), 0.1).unwrap();
    let c = capsule_box(&cap, &bx);
    assert!((c.distance - (0.5f64.sqrt() - 0.1)).abs() < 1e-12);
    // Piercing along x through the centre: the depth is the half width across (0.5).
    let cap = Capsule::new(Point3::new(-2.0, 0.0, 0.0), Point3::new(2.0, 0.0, 0.0), 0.1).unwrap();
    let c = capsule_box(&cap, &bx);
    assert!((c.distance + 0.6).abs() < 1e-12, "{c:?}");
    // Cutting a corner off (the case where the deepest point is not the depth): the segment
    // on x + y = 0.9 in the plane z = 0 needs (1 − 0.9)/√2 along (1, 1, 0)/√2.
    let cap = Capsule::new(
        Point3::new(-0.5, 1.4, 0.0),
        Point3::new(1.4, -0.5, 0.0),
        0.0,
    )
    .unwrap();
    let c = capsule_box(&cap, &bx);
    assert!((c.distance + 0.1 / 2f64.sqrt()).abs() < 1e-12, "{c:?}");
    let diag = Vector3::new(1.0, 1.0, 0.0).normalize();
    assert!((c.normal - diag).norm() < 1e-12, "{c:?}");
}

#[test]
fn degenerate_cases_have_unit_normals() {
    let p = Point3::new(0.1, 0.2, 0.3);
    let ball = Capsule::new(p, p, 0.1).unwrap();
    // Sphere centred on the segment; two crossing segments; two identical balls.
    let c = capsule_sphere(&ball, &Sphere::new(p, 0.2).unwrap());
    assert!((c.distance + 0.3).abs() < 1e-12 && (c.normal.norm() - 1.0).abs() < 1e-12);
    let x = Capsule::new(Point3::new(-1.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), 0.1).unwrap();
    let y = Capsule::new(Point3::new(0.0, -1.0, 0.0), Point3::new(0.0, 1.0, 0.0), 0.1).unwrap();
    let c = capsule_capsule(&x, &y);
    assert!((c.distance + 0.2).abs() < 1e-12 && (c.normal.z.abs() - 1.0).abs() < 1e-12);
    let c = capsule_capsule(&ball, &ball);
    assert!((c.distance + 0.2).abs() < 1e-12 && (c.normal.norm() - 1.0).abs() < 1e-12);
    // Parallel overlapping segments: the witnesses are the middle of the overlap.
    let x2 = Capsule::new(Point3::new(0.0, 0.5, 0.0), Point3::new(3.0, 0.5, 0.0), 0.1).unwrap();
    let c = capsule_capsule(&x, &x2);
    assert!((c.s - 0.75).abs() < 1e-12 && (c.other_s.unwrap() - 1.0 / 6.0).abs() < 1e-12);
    assert!((c.distance - 0.3).abs() < 1e-12);
}

/// A segment cutting across an edge of the box (the edge parallel to z at x = y = ½): the
/// depth comes from the edge × segment axis, every segment point is equally deep along it, and
/// the end-point gradient must split where the segment's line passes the edge (s ≈ 0.4), not
/// at the midpoint (a case the property test once found through a tilted thin box).
#[test]
fn edge_penetration_gradient_splits_at_the_edge_crossing() {
    let bx = OrientedBox::new(Isometry3::identity(), Vector3::new(0.5, 0.5, 0.5)).unwrap();
    let cap = Capsule::new(
        Point3::new(-0.5, 1.4, -0.2),
        Point3::new(1.9, -1.0, 0.3),
        0.02,
    )
    .unwrap();
    let contact = capsule_box(&cap, &bx);
    let diag = Vector3::new(1.0, 1.0, 0.0).normalize();
    assert!((contact.normal - diag).norm() < 1e-12, "{contact:?}");
    assert!(
        (contact.distance + 0.1 / 2f64.sqrt() + 0.02).abs() < 1e-12,
        "{contact:?}"
    );
    assert!((contact.s - 0.95 / 2.4).abs() < 1e-12, "{contact:?}");
    let f = |k: &Capsule| capsule_box(k, &bx).distance;
    let (fa, fb) = fd_gradient(&cap, &f).expect("smooth here");
    let (ga, gb) = contact.gradient_wrt_ends();
    assert!(
        (fa - ga).norm() < 1e-6 && (fb - gb).norm() < 1e-6,
        "{contact:?}: ({fa:?}, {fb:?})"
    );
}
