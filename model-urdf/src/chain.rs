//! The serial kinematic chain read from a URDF: moving joints root first, each with the rigid
//! body it moves (fixed joints already folded in).

use crate::error::UrdfError;
use crate::spatial::{BodyInertia, Transform};
use nalgebra::{Unit, Vector3};

/// The kind of a moving joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis with position limits.
    Revolute,
    /// Rotation about the axis without position limits.
    Continuous,
    /// Translation along the axis.
    Prismatic,
}

impl JointKind {
    /// True for revolute and continuous joints.
    pub fn is_rotational(self) -> bool {
        !matches!(self, JointKind::Prismatic)
    }
}

/// Joint limits from the URDF `<limit>` element. `None` where the URDF gives no limit.
///
/// URDF ≤ 1.1 writes an absent effort/velocity as 0 and a continuous joint has no position
/// limits; both are read as `None` here ("no limit stated") rather than "must not move".
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: Option<f64>,
    /// Upper position limit (rad or m).
    pub upper: Option<f64>,
    /// Maximum speed magnitude (rad/s or m/s).
    pub velocity: Option<f64>,
    /// Maximum effort magnitude (N m or N).
    pub effort: Option<f64>,
}

/// Joint friction from the URDF `<dynamics>` element.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointDynamics {
    /// Viscous damping coefficient (N m s/rad or N s/m): torque `−damping · q̇`.
    pub damping: f64,
    /// Coulomb (dry) friction magnitude (N m or N).
    pub friction: f64,
}

/// One moving joint and the rigid body it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    /// The joint's URDF name.
    pub name: String,
    /// Its kind.
    pub kind: JointKind,
    /// The URDF link it moves (the first link of its rigid body).
    pub child_link: String,
    /// Transform from the previous body's frame (the root body for the first joint) to this
    /// joint's frame at `q = 0`, including any fixed joints in between.
    pub origin: Transform,
    /// The unit joint axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Limits.
    pub limits: JointLimits,
    /// Damping and friction.
    pub dynamics: JointDynamics,
    /// Inertia of the rigid body moved by this joint (child link plus links fixed to it), in
    /// the child link's frame.
    pub body: BodyInertia,
}

/// A serial chain of moving joints, root first.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// The `<robot name>`.
    pub robot_name: String,
    /// The root link (fixed to the world; gravity is expressed in its frame).
    pub root_link: String,
    /// The moving joints, from the root outward.
    pub joints: Vec<ChainJoint>,
}

impl Chain {
    /// Number of moving joints (degrees of freedom).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The moving joints' names, root first.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    /// The index of the moving joint called `name`.
    pub fn joint_index(&self, name: &str) -> Result<usize, UrdfError> {
        self.joints
            .iter()
            .position(|j| j.name == name)
            .ok_or_else(|| UrdfError::UnknownJoint {
                name: name.to_owned(),
                known: self.joints.iter().map(|j| j.name.clone()).collect(),
            })
    }

    /// The moving joint called `name`.
    pub fn joint(&self, name: &str) -> Result<&ChainJoint, UrdfError> {
        self.joint_index(name).map(|i| &self.joints[i])
    }
}
