//! Signed distances between a capsule and a sphere, a box, a half-space or another capsule,
//! with witness points, the unit normal and the gradient with respect to the segment's end
//! points. Exact for these pairs (the derivations are in the workspace's `docs/collision.md`);
//! each call is a bounded number of operations on the stack (`O(1)`) and allocates nothing.
//! None fails or panics: degenerate and touching pairs take the fallback normals described
//! at each function.

use crate::shapes::{Capsule, HalfSpace, OrientedBox, Sphere};
use nalgebra::{Point3, Vector3};

/// Squared lengths below this are a degenerate segment (a ball), and distances below
/// [`TOUCH`] a touching pair whose normal cannot come from the witness points.
const DEGENERATE_SQ: f64 = 1e-20;
/// Distance between witness points below which the normal is chosen by the fallback rule.
const TOUCH: f64 = 1e-12;

/// The result of a distance query between a capsule (the link) and another shape.
///
/// `distance` is the signed distance: the gap between the shapes when they are apart,
/// minus the penetration depth (the shortest translation that separates them) when they
/// overlap. `normal` is a unit vector pointing from the other shape towards the capsule:
/// moving the capsule by `ε·normal` increases the distance by `ε` (to first order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Signed distance (m): > 0 apart, < 0 overlapping.
    pub distance: f64,
    /// Unit normal from the other shape towards the capsule.
    pub normal: Vector3<f64>,
    /// Witness point on the capsule's surface (`segment point − radius · normal`).
    pub point_on_capsule: Point3<f64>,
    /// Witness point on the other shape (`point_on_capsule − distance · normal`).
    pub point_on_other: Point3<f64>,
    /// Parameter of the capsule's segment point behind the witness, `a + s (b − a)`.
    pub s: f64,
    /// For a capsule–capsule pair, the same parameter on the second capsule's segment.
    pub other_s: Option<f64>,
}

impl Contact {
    /// The gradient of `distance` with respect to the capsule's end points `a` and `b`:
    /// `((1 − s) n, s n)`. With a point Jacobian `J_p(q)` of the witness point (fixed in the
    /// link), `∇_q d = nᵀ J_p(q)`, the same as `(1 − s) nᵀ J_a + s nᵀ J_b`. Exact where the
    /// witness is unique (away from ties such as a segment parallel to a face or a plane).
    pub fn gradient_wrt_ends(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.normal * (1.0 - self.s), self.normal * self.s)
    }

    /// For a capsule–capsule pair, the gradient with respect to the second capsule's end
    /// points: `(−(1 − t) n, −t n)`; `None` for other pairs.
    pub fn other_gradient_wrt_ends(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        self.other_s
            .map(|t| (-self.normal * (1.0 - t), -self.normal * t))
    }

    /// The same contact seen from the other capsule (capsule–capsule pairs; `None` for
    /// others): normal reversed, witnesses and parameters swapped.
    pub fn swapped(&self) -> Option<Contact> {
        self.other_s.map(|t| Contact {
            distance: self.distance,
            normal: -self.normal,
            point_on_capsule: self.point_on_other,
            point_on_other: self.point_on_capsule,
            s: t,
            other_s: Some(self.s),
        })
    }
}

/// A contact from the segment point `p` (parameter `s`) of `capsule`, the distance between
/// `p` and the other shape's core (`core_distance`, signed) and the normal.
fn contact_from_core(
    capsule: &Capsule,
    s: f64,
    core_distance: f64,
    normal: Vector3<f64>,
) -> Contact {
    let p = capsule.point_at(s);
    let point_on_capsule = p - normal * capsule.radius;
    let distance = core_distance - capsule.radius;
    Contact {
        distance,
        normal,
        point_on_capsule,
        point_on_other: point_on_capsule - normal * distance,
        s,
        other_s: None,
    }
}

/// A unit vector perpendicular to `d` (any, chosen deterministically); `+z` for `d ≈ 0`.
fn perpendicular(d: &Vector3<f64>) -> Vector3<f64> {
    if d.norm_squared() <= DEGENERATE_SQ {
        return Vector3::z();
    }
    let least = d.iamin();
    let axis = Vector3::ith(least, 1.0);
    d.cross(&axis).normalize()
}

/// The parameter of the point of segment `[a, b]` closest to `p` (½ for a degenerate one).
fn closest_param(a: &Point3<f64>, b: &Point3<f64>, p: &Point3<f64>) -> f64 {
    let d = b - a;
    let dd = d.norm_squared();
    if dd <= DEGENERATE_SQ {
        return 0.5;
    }
    ((p - a).dot(&d) / dd).clamp(0.0, 1.0)
}

/// Capsule against a sphere: `d = |p − c| − r − R` with `p` the segment point closest to the
/// centre. A centre on the segment takes a normal perpendicular to the segment.
pub fn capsule_sphere(capsule: &Capsule, sphere: &Sphere) -> Contact {
    let s = closest_param(&capsule.a, &capsule.b, &sphere.center);
    let v = capsule.point_at(s) - sphere.center;
    let norm = v.norm();
    let normal = if norm > TOUCH {
        v / norm
    } else {
        perpendicular(&(capsule.b - capsule.a))
    };
    contact_from_core(capsule, s, norm - sphere.radius, normal)
}

/// Capsule against a half-space: the end point deepest along the normal decides,
/// `d = min(n·a, n·b) − offset − r`; a segment parallel to the plane takes its midpoint.
pub fn capsule_half_space(capsule: &Capsule, half: &HalfSpace) -> Contact {
    let da = half.signed_distance(&capsule.a);
    let db = half.signed_distance(&capsule.b);
    let s = lower_end(da, db);
    let core = half.signed_distance(&capsule.point_at(s));
    contact_from_core(capsule, s, core, half.normal.into_inner())
}

/// The parameter of the segment end with the lower value (0 for `a`, 1 for `b`, ½ for a tie).
fn lower_end(va: f64, vb: f64) -> f64 {
    if (va - vb).abs() <= 1e-12 * (1.0 + va.abs() + vb.abs()) {
        0.5
    } else if va < vb {
        0.0
    } else {
        1.0
    }
}

/// Capsule against capsule (self-collision): the closest points `p`, `q` of the two segments,
/// `d = |p − q| − r₁ − r₂`, normal `(p − q)/|p − q|` (from the second towards the first).
/// Intersecting segments take the normal `d₁ × d₂` (or a perpendicular of a segment when they
/// are parallel). Parallel overlapping segments take the middle of the overlap.
pub fn capsule_capsule(first: &Capsule, second: &Capsule) -> Contact {
    let (s, t) = segment_segment(first, second);
    let p = first.point_at(s);
    let q = second.point_at(t);
    let v = p - q;
    let norm = v.norm();
    let normal = if norm > TOUCH {
        v / norm
    } else {
        let d1 = first.b - first.a;
        let d2 = second.b - second.a;
        let c = d1.cross(&d2);
        if c.norm_squared() > DEGENERATE_SQ * (1.0 + d1.norm_squared() * d2.norm_squared()) {
            c.normalize()
        } else if d1.norm_squared() > DEGENERATE_SQ {
            perpendicular(&d1)
        } else {
            perpendicular(&d2)
        }
    };
    let distance = norm - first.radius - second.radius;
    Contact {
        distance,
        normal,
        point_on_capsule: p - normal * first.radius,
        point_on_other: q + normal * second.radius,
        s,
        other_s: Some(t),
    }
}

/// The parameters `(s, t)` of the closest points of two segments (Ericson, *Real-Time
/// Collision Detection* §5.1.9, with the middle of the overlap for parallel segments).
fn segment_segment(first: &Capsule, second: &Capsule) -> (f64, f64) {
    let d1 = first.b - first.a;
    let d2 = second.b - second.a;
    let r = first.a - second.a;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    if a <= DEGENERATE_SQ && e <= DEGENERATE_SQ {
        return (0.5, 0.5);
    }
    if a <= DEGENERATE_SQ {
        return (
            0.5,
            closest_param(&second.a, &second.b, &first.point_at(0.5)),
        );
    }
    let c = d1.dot(&r);
    if e <= DEGENERATE_SQ {
        return (
            closest_param(&first.a, &first.b, &second.point_at(0.5)),
            0.5,
        );
    }
    let b = d1.dot(&d2);
    let denom = a * e - b * b;
    let s = if denom > 1e-12 * a * e {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        parallel_start(a, b, c)
    };
    let t = (b * s + f) / e;
    if t < 0.0 {
        (((-c) / a).clamp(0.0, 1.0), 0.0)
    } else if t > 1.0 {
        (((b - c) / a).clamp(0.0, 1.0), 1.0)
    } else {
        (s, t)
    }
}

/// For parallel segments: the middle of the overlap of the second segment's projection with
/// `[0, 1]` on the first, or the end of `[0, 1]` nearest to it.
fn parallel_start(a: f64, b: f64, c: f64) -> f64 {
    let (u, v) = (-c / a, (b - c) / a);
    let (lo, hi) = (u.min(v), u.max(v));
    if hi < 0.0 {
        0.0
    } else if lo > 1.0 {
        1.0
    } else {
        0.5 * (lo.max(0.0) + hi.min(1.0))
    }
}

/// Capsule against an oriented box. Apart: the exact minimum over `s` of the distance from
/// the segment point to the box (a convex, piecewise quadratic function of `s`, minimised
/// piece by piece between the points where the segment crosses the box's face planes).
/// Overlapping: the penetration depth of segment and box by the separating axes of their
/// Minkowski difference (the box's three face normals and the cross products of its edges
/// with the segment), minus the radius.
pub fn capsule_box(capsule: &Capsule, bx: &OrientedBox) -> Contact {
    let a = bx.pose.inverse_transform_point(&capsule.a);
    let b = bx.pose.inverse_transform_point(&capsule.b);
    let e = &bx.half_extents;
    let (s, sq) = box_segment_closest(e, &a, &b);
    let (s, core, local_normal) = if sq > TOUCH * TOUCH {
        let p = a + (b - a) * s;
        let gap = p - clamp_to_box(e, &p);
        let norm = sq.sqrt();
        (s, norm, gap / norm)
    } else {
        let (depth, n, s) = box_segment_penetration(e, &a, &b);
        (s, -depth, n)
    };
    contact_from_core(capsule, s, core, bx.pose.rotation * local_normal)
}

fn clamp_to_box(e: &Vector3<f64>, p: &Point3<f64>) -> Point3<f64> {
    Point3::new(
        p.x.clamp(-e.x, e.x),
        p.y.clamp(-e.y, e.y),
        p.z.clamp(-e.z, e.z),
    )
}

fn sq_distance_to_box(e: &Vector3<f64>, p: &Point3<f64>) -> f64 {
    (p - clamp_to_box(e, p)).norm_squared()
}

/// `(s, squared distance)` of the segment point closest to the box `[−e, e]` (box frame).
fn box_segment_closest(e: &Vector3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> (f64, f64) {
    let d = b - a;
    let mut breaks = [0.0; 8];
    breaks[1] = 1.0;
    let mut n = 2;
    for i in 0..3 {
        if d[i] != 0.0 {
            for side in [-e[i], e[i]] {
                let s = (side - a[i]) / d[i];
                if s > 0.0 && s < 1.0 {
                    breaks[n] = s;
                    n += 1;
                }
            }
        }
    }
    let breaks = &mut breaks[..n];
    breaks.sort_unstable_by(f64::total_cmp);
    let at = |s: f64| sq_distance_to_box(e, &(a + d * s));
    let mut best = (0.0, at(0.0));
    for w in breaks.windows(2) {
        let (s0, s1) = (w[0], w[1]);
        let mid = a + d * (0.5 * (s0 + s1));
        // On this piece each coordinate is either inside its slab or clamped to one face:
        // the squared distance is Σ (αᵢ + dᵢ s)² over the clamped ones.
        let (mut ab, mut bb) = (0.0, 0.0);
        for i in 0..3 {
            let alpha = if mid[i] > e[i] {
                a[i] - e[i]
            } else if mid[i] < -e[i] {
                a[i] + e[i]
            } else {
                continue;
            };
            ab += alpha * d[i];
            bb += d[i] * d[i];
        }
        let interior = if bb > 0.0 {
            (-ab / bb).clamp(s0, s1)
        } else {
            s0
        };
        for s in [interior, s1] {
            let v = at(s);
            if v < best.1 {
                best = (s, v);
            }
        }
    }
    best
}

/// `(depth, unit normal, s)` for a segment meeting the box `[−e, e]` (box frame): the
/// smallest overlap over the separating axes, the normal the direction in which the segment
/// must move to separate, `s` the segment end deepest along it (½ for a tie).
fn box_segment_penetration(
    e: &Vector3<f64>,
    a: &Point3<f64>,
    b: &Point3<f64>,
) -> (f64, Vector3<f64>, f64) {
    let d = b - a;
    // (depth, normal, the axis's edge direction for a cross-product axis)
    let mut best = (f64::INFINITY, Vector3::z(), None);
    let mut consider = |n: Vector3<f64>, edge: Option<usize>| {
        let rb = e.x * n.x.abs() + e.y * n.y.abs() + e.z * n.z.abs();
        let (pa, pb) = (n.dot(&a.coords), n.dot(&b.coords));
        let plus = rb - pa.min(pb);
        let minus = rb + pa.max(pb);
        let candidate = if plus <= minus {
            (plus, n, edge)
        } else {
            (minus, -n, edge)
        };
        if candidate.0 < best.0 {
            best = candidate;
        }
    };
    for i in 0..3 {
        consider(Vector3::ith(i, 1.0), None);
    }
    let dn = d.norm();
    for i in 0..3 {
        let c = Vector3::<f64>::ith(i, 1.0).cross(&d);
        let cn = c.norm();
        if cn > 1e-9 * dn && cn > 0.0 {
            consider(c / cn, Some(i));
        }
    }
    let (depth, n, edge) = best;
    let s = match edge {
        // A face: the segment end deepest along the normal (½ for a segment parallel to it).
        None => lower_end(n.dot(&a.coords), n.dot(&b.coords)),
        // An edge × segment axis: n ⟂ d, so every segment point is equally deep; the facet
        // of the Minkowski difference nearest the origin is met where the segment's line
        // passes the box edge that supports n (the derivation is in docs/collision.md).
        Some(i) => edge_crossing(e, &n, i, a, &d),
    };
    (depth, n, s)
}

/// The parameter of the point of the line `a + s d` closest to the box edge parallel to axis
/// `i` that supports the direction `n` (clamped to the segment).
fn edge_crossing(
    e: &Vector3<f64>,
    n: &Vector3<f64>,
    i: usize,
    a: &Point3<f64>,
    d: &Vector3<f64>,
) -> f64 {
    let mut v = Vector3::from_fn(|j, _| e[j] * n[j].signum());
    v[i] = 0.0;
    let r = a.coords - v;
    let (dd, b) = (d.norm_squared(), d[i]);
    let denom = dd - b * b;
    if denom <= DEGENERATE_SQ {
        return 0.5;
    }
    // Lines a + s d and v + u eᵢ: s = (b f − c)/(dd − b²) with c = d·r, f = r_i.
    ((b * r[i] - d.dot(&r)) / denom).clamp(0.0, 1.0)
}
