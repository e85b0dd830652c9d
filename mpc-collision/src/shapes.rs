//! The primitive shapes: [`Sphere`], [`Capsule`] (a segment swept by a ball), [`OrientedBox`]
//! and [`HalfSpace`], each checked for sense when made and movable by a rigid pose. Every
//! function here is `O(1)` and allocates nothing, except for a refusal's message
//! ([`CollisionError::InvalidShape`], naming the field).

use crate::error::CollisionError;
use nalgebra::{Isometry3, Point3, Unit, Vector3};

/// A ball: the points within `radius` of `center`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre (m).
    pub center: Point3<f64>,
    /// Radius (m), finite and positive.
    pub radius: f64,
}

/// A capsule: the points within `radius` of the segment from `a` to `b` (`a = b` is a ball).
/// Link geometry is always capsules; a point on the segment is `a + s (b − a)`, `s ∈ [0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    /// First end point of the segment (m).
    pub a: Point3<f64>,
    /// Second end point of the segment (m).
    pub b: Point3<f64>,
    /// Radius (m), finite and non-negative (0: the bare segment).
    pub radius: f64,
}

/// A solid box: half extents along the axes of its `pose` (the box frame's origin is its centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientedBox {
    /// The box frame in the world: centre and orientation.
    pub pose: Isometry3<f64>,
    /// Half the edge lengths along the box frame's x, y, z (m), finite and non-negative.
    pub half_extents: Vector3<f64>,
}

/// A solid half-space `{x : n·x ≤ offset}` (e.g. a table: its top is the plane, `n` points up,
/// away from the solid).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfSpace {
    /// Unit normal, pointing out of the solid.
    pub normal: Unit<Vector3<f64>>,
    /// The plane's offset along the normal (m): the plane is `n·x = offset`.
    pub offset: f64,
}

fn finite_point(p: &Point3<f64>) -> bool {
    p.iter().all(|x| x.is_finite())
}

fn check_radius(field: &'static str, r: f64, positive: bool) -> Result<(), CollisionError> {
    let ok = r.is_finite() && if positive { r > 0.0 } else { r >= 0.0 };
    if ok {
        Ok(())
    } else {
        Err(CollisionError::InvalidShape {
            field,
            reason: format!(
                "{r} must be finite and {}",
                if positive { "positive" } else { "non-negative" }
            ),
        })
    }
}

fn check_point(field: &'static str, p: &Point3<f64>) -> Result<(), CollisionError> {
    if finite_point(p) {
        Ok(())
    } else {
        Err(CollisionError::InvalidShape {
            field,
            reason: format!("{p:?} must be finite"),
        })
    }
}

impl Sphere {
    /// A ball; refuses a non-finite centre or a radius that is not finite and positive.
    pub fn new(center: Point3<f64>, radius: f64) -> Result<Self, CollisionError> {
        check_point("sphere center", &center)?;
        check_radius("sphere radius", radius, true)?;
        Ok(Self { center, radius })
    }

    /// The ball moved rigidly by `pose`.
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Self {
        Self {
            center: pose * self.center,
            radius: self.radius,
        }
    }
}

impl Capsule {
    /// A capsule; refuses non-finite end points or a radius that is not finite and
    /// non-negative.
    pub fn new(a: Point3<f64>, b: Point3<f64>, radius: f64) -> Result<Self, CollisionError> {
        check_point("capsule end point a", &a)?;
        check_point("capsule end point b", &b)?;
        check_radius("capsule radius", radius, false)?;
        Ok(Self { a, b, radius })
    }

    /// The capsule moved rigidly by `pose` (a link's capsule, given in the link frame, by the
    /// link's pose in the world). Two point transforms, no allocation.
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Self {
        Self {
            a: pose * self.a,
            b: pose * self.b,
            radius: self.radius,
        }
    }

    /// The point `a + s (b − a)` of the segment.
    pub fn point_at(&self, s: f64) -> Point3<f64> {
        self.a + (self.b - self.a) * s
    }

    /// Length of the segment (m).
    pub fn length(&self) -> f64 {
        (self.b - self.a).norm()
    }
}

impl OrientedBox {
    /// A box; refuses a non-finite pose or half extents that are not finite and non-negative.
    pub fn new(pose: Isometry3<f64>, half_extents: Vector3<f64>) -> Result<Self, CollisionError> {
        let t = &pose.translation.vector;
        let q = &pose.rotation.quaternion().coords;
        if !t.iter().chain(q.iter()).all(|x| x.is_finite()) {
            return Err(CollisionError::InvalidShape {
                field: "box pose",
                reason: "the translation and rotation must be finite".into(),
            });
        }
        for &h in half_extents.iter() {
            check_radius("box half extents", h, false)?;
        }
        Ok(Self { pose, half_extents })
    }

    /// The box moved rigidly by `pose`.
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Self {
        Self {
            pose: pose * self.pose,
            half_extents: self.half_extents,
        }
    }
}

impl HalfSpace {
    /// The half-space `{x : n̂·x ≤ offset}` with `n̂ = normal / |normal|`; refuses a zero or
    /// non-finite normal and a non-finite offset.
    pub fn new(normal: Vector3<f64>, offset: f64) -> Result<Self, CollisionError> {
        let norm = normal.norm();
        if !(norm.is_finite() && norm > 1e-12 && offset.is_finite()) {
            return Err(CollisionError::InvalidShape {
                field: "half-space normal",
                reason: format!(
                    "normal {normal:?} must be finite and non-zero, offset {offset} finite"
                ),
            });
        }
        Ok(Self {
            normal: Unit::new_unchecked(normal / norm),
            offset,
        })
    }

    /// The half-space whose plane passes through `point`, solid on the side opposite `normal`.
    pub fn through(point: Point3<f64>, normal: Vector3<f64>) -> Result<Self, CollisionError> {
        check_point("half-space point", &point)?;
        let h = Self::new(normal, 0.0)?;
        Ok(Self {
            offset: h.normal.dot(&point.coords),
            ..h
        })
    }

    /// Signed distance of a point: positive outside the solid.
    pub fn signed_distance(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&p.coords) - self.offset
    }
}
