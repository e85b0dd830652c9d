//! Obstacles: a named sphere, box or half-space in the world, standing still or moving with a
//! constant linear velocity (its pose at time `t` is its pose at 0 translated by `v t`).

use crate::distance::{capsule_box, capsule_half_space, capsule_sphere, Contact};
use crate::error::CollisionError;
use crate::shapes::{Capsule, HalfSpace, OrientedBox, Sphere};
use nalgebra::{Translation3, Vector3};

/// The shape of an obstacle, in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObstacleShape {
    /// A ball.
    Sphere(Sphere),
    /// An oriented box.
    Box(OrientedBox),
    /// A half-space (a table top, a wall, a floor).
    HalfSpace(HalfSpace),
}

impl ObstacleShape {
    /// The shape translated by `offset` (m).
    pub fn translated(&self, offset: &Vector3<f64>) -> Self {
        match self {
            Self::Sphere(s) => Self::Sphere(Sphere {
                center: s.center + offset,
                ..*s
            }),
            Self::Box(b) => Self::Box(OrientedBox {
                pose: Translation3::from(*offset) * b.pose,
                ..*b
            }),
            Self::HalfSpace(h) => Self::HalfSpace(HalfSpace {
                offset: h.offset + h.normal.dot(offset),
                ..*h
            }),
        }
    }

    /// The field of the first out-of-range parameter, without allocating (what
    /// [`Self::check`] reports with the value).
    fn check_fields(&self) -> Result<(), &'static str> {
        let finite = |xs: &[f64]| xs.iter().all(|x| x.is_finite());
        match self {
            Self::Sphere(s) if !finite(s.center.coords.as_slice()) => Err("sphere center"),
            Self::Sphere(s) if !(s.radius.is_finite() && s.radius > 0.0) => Err("sphere radius"),
            Self::Box(b)
                if !finite(b.pose.translation.vector.as_slice())
                    || !finite(b.pose.rotation.quaternion().coords.as_slice()) =>
            {
                Err("box pose")
            }
            Self::Box(b) if !b.half_extents.iter().all(|h| h.is_finite() && *h >= 0.0) => {
                Err("box half extents")
            }
            Self::HalfSpace(h)
                if !finite(h.normal.as_slice())
                    || (h.normal.norm() - 1.0).abs() > 1e-9
                    || !h.offset.is_finite() =>
            {
                Err("half-space normal")
            }
            _ => Ok(()),
        }
    }

    /// Checks the shape's parameters as its constructor does and, for a half-space, that the
    /// normal is a unit vector (within 10⁻⁹): [`CollisionError::InvalidShape`] naming the
    /// field. `O(1)`; only the error allocates.
    pub fn check(&self) -> Result<(), CollisionError> {
        match self {
            Self::Sphere(s) => Sphere::new(s.center, s.radius).map(drop),
            Self::Box(b) => OrientedBox::new(b.pose, b.half_extents).map(drop),
            Self::HalfSpace(h) => {
                let n = h.normal.into_inner();
                HalfSpace::new(n, h.offset).map(drop)?;
                if (n.norm() - 1.0).abs() > 1e-9 {
                    return Err(CollisionError::InvalidShape {
                        field: "half-space normal",
                        reason: format!("{n:?} must be a unit vector"),
                    });
                }
                Ok(())
            }
        }
    }

    /// The signed distance from `capsule` to this shape (see [`Contact`]). `O(1)`, no
    /// allocation.
    pub fn distance_to(&self, capsule: &Capsule) -> Contact {
        match self {
            Self::Sphere(s) => capsule_sphere(capsule, s),
            Self::Box(b) => capsule_box(capsule, b),
            Self::HalfSpace(h) => capsule_half_space(capsule, h),
        }
    }
}

/// A named obstacle: its shape at time 0 and a constant linear velocity (m/s).
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    name: String,
    shape: ObstacleShape,
    velocity: Vector3<f64>,
}

impl Obstacle {
    /// A standing obstacle; refuses an empty or blank name ([`CollisionError::InvalidArgument`],
    /// `obstacle name`) and a shape whose parameters are out of range (the shapes' fields are
    /// public, so they are checked again here: [`CollisionError::InvalidObstacle`] naming the
    /// obstacle and the field). Allocates (the name).
    pub fn new(name: impl Into<String>, shape: ObstacleShape) -> Result<Self, CollisionError> {
        let name = name.into();
        if name.trim().is_empty() {
            return Err(CollisionError::InvalidArgument {
                field: "obstacle name",
                reason: "must not be empty (errors and diagnostics name obstacles by it)".into(),
            });
        }
        if let Err(CollisionError::InvalidShape { field, reason }) = shape.check() {
            return Err(CollisionError::InvalidObstacle {
                obstacle: name,
                field,
                reason,
            });
        }
        Ok(Self {
            name,
            shape,
            velocity: Vector3::zeros(),
        })
    }

    /// The same obstacle moving with `velocity` (m/s, world frame); refuses a non-finite one.
    pub fn with_velocity(mut self, velocity: Vector3<f64>) -> Result<Self, CollisionError> {
        if !velocity.iter().all(|v| v.is_finite()) {
            return Err(CollisionError::InvalidObstacle {
                obstacle: self.name,
                field: "velocity",
                reason: format!("{velocity:?} must be finite"),
            });
        }
        self.velocity = velocity;
        Ok(self)
    }

    /// The obstacle's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The shape at time 0.
    pub fn shape(&self) -> &ObstacleShape {
        &self.shape
    }

    /// The velocity (m/s).
    pub fn velocity(&self) -> &Vector3<f64> {
        &self.velocity
    }

    /// Replaces the shape and velocity in place (an obstacle tracked by a sensor or sent over
    /// DDS), keeping the name; checks them without allocating: on a bad one, nothing changes
    /// and the field at fault is returned.
    pub fn set_motion(
        &mut self,
        shape: ObstacleShape,
        velocity: Vector3<f64>,
    ) -> Result<(), &'static str> {
        shape.check_fields()?;
        if !velocity.iter().all(|v| v.is_finite()) {
            return Err("velocity");
        }
        self.shape = shape;
        self.velocity = velocity;
        Ok(())
    }

    /// The shape at time `t` (s): translated by `velocity · t`. No allocation.
    pub fn shape_at(&self, t: f64) -> ObstacleShape {
        if t == 0.0 || self.velocity == Vector3::zeros() {
            self.shape
        } else {
            self.shape.translated(&(self.velocity * t))
        }
    }
}
