//! Task-space references: a pose (position and unit quaternion) and a twist.

use crate::error::{check_values, TaskError};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// How far from 1 a reference quaternion's norm may be (rounding of a hand-typed or
/// transmitted unit quaternion; anything further is a mistake, not renormalised silently).
pub const UNIT_TOLERANCE: f64 = 1e-6;

/// A frame pose to track: the origin's position in the world and the frame's orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseReference {
    /// Position of the frame origin in the world (root link) frame, m.
    pub position: Vector3<f64>,
    /// The frame's orientation in the world.
    pub orientation: UnitQuaternion<f64>,
}

impl PoseReference {
    /// A pose from a position (m) and a quaternion `[w, x, y, z]` (the scalar first, as
    /// Eigen/Pinocchio; ROS's `geometry_msgs/Quaternion` is `x, y, z, w`: reorder). Refuses a
    /// non-finite entry and a quaternion whose norm is further than [`UNIT_TOLERANCE`] from 1,
    /// naming `position` or `orientation`; a near-unit one is normalised. No allocation
    /// except for an error.
    ///
    /// ```
    /// use mpc_task::PoseReference;
    /// let pose = PoseReference::new([0.4, 0.0, 0.3], [1.0, 0.0, 0.0, 0.0]).unwrap();
    /// assert_eq!(pose.rotation(), nalgebra::Matrix3::identity());
    /// let e = PoseReference::new([0.4, 0.0, 0.3], [1.0, 1.0, 0.0, 0.0]).unwrap_err();
    /// assert!(e.to_string().contains("`orientation` must be a unit quaternion"));
    /// ```
    pub fn new(position: [f64; 3], wxyz: [f64; 4]) -> Result<Self, TaskError> {
        Self::named("position", "orientation", position, wxyz)
    }

    /// [`new`](Self::new) with the caller's field names in the errors (e.g.
    /// `reference[3].orientation`).
    pub fn named(
        position_field: &str,
        orientation_field: &str,
        position: [f64; 3],
        wxyz: [f64; 4],
    ) -> Result<Self, TaskError> {
        check_values(position_field, &position, false)?;
        check_values(orientation_field, &wxyz, false)?;
        let q = Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
        let norm = q.norm();
        if (norm - 1.0).abs() > UNIT_TOLERANCE {
            return Err(TaskError::NonUnitQuaternion {
                field: orientation_field.to_owned(),
                norm,
            });
        }
        Ok(Self {
            position: Vector3::from(position),
            orientation: UnitQuaternion::from_quaternion(q),
        })
    }

    /// The orientation as a rotation matrix (the frame's axes in world coordinates).
    pub fn rotation(&self) -> Matrix3<f64> {
        self.orientation.to_rotation_matrix().into_inner()
    }
}

/// A frame twist to track: the origin's linear velocity and the angular velocity, both in
/// world axes (what [`TaskTerm::LinearVelocity`](crate::TaskTerm::LinearVelocity) and
/// [`TaskTerm::AngularVelocity`](crate::TaskTerm::AngularVelocity) output).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TwistReference {
    /// Linear velocity of the frame origin, m/s, world axes.
    pub linear: Vector3<f64>,
    /// Angular velocity, rad/s, world axes.
    pub angular: Vector3<f64>,
}

impl TwistReference {
    /// A twist from its parts; refuses a non-finite entry naming `linear` or `angular`
    /// ([`TaskError::InvalidValue`], which allocates; success does not).
    pub fn new(linear: [f64; 3], angular: [f64; 3]) -> Result<Self, TaskError> {
        check_values("linear", &linear, false)?;
        check_values("angular", &angular, false)?;
        Ok(Self {
            linear: Vector3::from(linear),
            angular: Vector3::from(angular),
        })
    }
}
