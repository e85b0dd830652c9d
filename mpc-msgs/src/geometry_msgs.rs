//! `geometry_msgs`: `Vector3`, `Quaternion`, `Transform`, `Twist` — what a multi-DOF
//! trajectory point is made of (`trajectory_msgs/MultiDOFJointTrajectoryPoint`) — and
//! `PoseStamped` with the `Pose` and `Point` it holds (a tool pose and its reference).

use super::{separator, Header, RosMessage};
use crate::cdr::{CdrError, CdrReader, CdrWriter};
use serde::{Deserialize, Serialize};

macro_rules! vector3_def {
    () => {
        "float64 x\nfloat64 y\nfloat64 z\n"
    };
}
macro_rules! quaternion_def {
    () => {
        "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
    };
}
macro_rules! transform_def {
    () => {
        "Vector3 translation\nQuaternion rotation\n"
    };
}
macro_rules! twist_def {
    () => {
        "Vector3  linear\nVector3  angular\n"
    };
}
/// `Transform`'s definition with its dependencies (after the first line of a parent's).
// Used by the action branch's multi-DOF trajectory, as the re-export below.
#[allow(unused_macros)]
macro_rules! transform_deps {
    () => {
        concat!(
            "MSG: geometry_msgs/Transform\n",
            transform_def!(),
            separator!(),
            "MSG: geometry_msgs/Vector3\n",
            vector3_def!(),
            separator!(),
            "MSG: geometry_msgs/Quaternion\n",
            quaternion_def!()
        )
    };
}
// Used by the action branch's multi-DOF trajectory (merged into main after this one).
#[allow(unused_imports)]
pub(crate) use {transform_deps, twist_def};

/// `geometry_msgs/msg/Point`: a position, m.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion` (default: the identity, `w = 1`, as ROS initialises it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/msg/Transform`: a translation and a rotation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    /// Translation.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}

/// `geometry_msgs/msg/Twist`: linear and angular velocity.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Linear part.
    pub linear: Vector3,
    /// Angular part.
    pub angular: Vector3,
}

impl Vector3 {
    pub(crate) fn write(&self, w: &mut CdrWriter<'_>) {
        w.f64(self.x);
        w.f64(self.y);
        w.f64(self.z);
    }
    pub(crate) fn read(r: &mut CdrReader<'_>, field: &'static str) -> Result<Self, CdrError> {
        Ok(Self {
            x: r.f64(field)?,
            y: r.f64(field)?,
            z: r.f64(field)?,
        })
    }
}

impl Transform {
    /// Bytes on the wire (seven `float64`).
    #[allow(dead_code)] // read by the action branch's multi-DOF trajectory
    pub(crate) const SIZE: usize = 56;

    pub(crate) fn write(&self, w: &mut CdrWriter<'_>) {
        self.translation.write(w);
        let q = &self.rotation;
        for v in [q.x, q.y, q.z, q.w] {
            w.f64(v);
        }
    }
    pub(crate) fn read(r: &mut CdrReader<'_>, field: &'static str) -> Result<Self, CdrError> {
        let translation = Vector3::read(r, field)?;
        let rotation = Quaternion {
            x: r.f64(field)?,
            y: r.f64(field)?,
            z: r.f64(field)?,
            w: r.f64(field)?,
        };
        Ok(Self {
            translation,
            rotation,
        })
    }
}

impl Twist {
    /// Bytes on the wire (six `float64`).
    #[allow(dead_code)] // read by the action branch's multi-DOF trajectory
    pub(crate) const SIZE: usize = 48;

    pub(crate) fn write(&self, w: &mut CdrWriter<'_>) {
        self.linear.write(w);
        self.angular.write(w);
    }
    pub(crate) fn read(r: &mut CdrReader<'_>, field: &'static str) -> Result<Self, CdrError> {
        Ok(Self {
            linear: Vector3::read(r, field)?,
            angular: Vector3::read(r, field)?,
        })
    }
}

/// `RosMessage` for a type with `write`/`read(field)` above.
macro_rules! geometry_message {
    ($ty:ty, $name:literal, $def:expr, $hash:literal) => {
        impl RosMessage for $ty {
            const TYPE_NAME: &'static str = $name;
            const DEFINITION: &'static str = $def;
            const TYPE_HASH: &'static str = $hash;

            fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
                self.write(w);
                Ok(())
            }

            fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
                *self = Self::read(r, $name)?;
                Ok(())
            }
        }
    };
}

geometry_message!(
    Vector3,
    "geometry_msgs/msg/Vector3",
    vector3_def!(),
    "RIHS01_cc12fe83e4c02719f1ce8070bfd14aecd40f75a96696a67a2a1f37f7dbb0765d"
);
geometry_message!(
    Transform,
    "geometry_msgs/msg/Transform",
    concat!(
        transform_def!(),
        separator!(),
        "MSG: geometry_msgs/Vector3\n",
        vector3_def!(),
        separator!(),
        "MSG: geometry_msgs/Quaternion\n",
        quaternion_def!()
    ),
    "RIHS01_beb83fbe698636351461f6f35d1abb20010c43d55374d81bd041f1ba2581fddc"
);
geometry_message!(
    Twist,
    "geometry_msgs/msg/Twist",
    concat!(
        twist_def!(),
        separator!(),
        "MSG: geometry_msgs/Vector3\n",
        vector3_def!()
    ),
    "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a"
);

impl RosMessage for Quaternion {
    const TYPE_NAME: &'static str = "geometry_msgs/msg/Quaternion";
    const DEFINITION: &'static str = quaternion_def!();
    const TYPE_HASH: &'static str =
        "RIHS01_8a765f66778c8ff7c8ab94afcc590a2ed5325a1d9a076ffff38fbce36f458684";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        for v in [self.x, self.y, self.z, self.w] {
            w.f64(v);
        }
        Ok(())
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        let f = Self::TYPE_NAME;
        *self = Self {
            x: r.f64(f)?,
            y: r.f64(f)?,
            z: r.f64(f)?,
            w: r.f64(f)?,
        };
        Ok(())
    }
}

/// `geometry_msgs/msg/Pose`: a position and an orientation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// The position, m.
    pub position: Point,
    /// The orientation.
    pub orientation: Quaternion,
}

impl Pose {
    /// From a position `[x, y, z]` (m) and a quaternion `[w, x, y, z]` (the order nalgebra
    /// and mpc-task use; the message's own is `x, y, z, w`).
    pub fn from_arrays(position: [f64; 3], wxyz: [f64; 4]) -> Self {
        let [x, y, z] = position;
        let [qw, qx, qy, qz] = wxyz;
        Self {
            position: Point { x, y, z },
            orientation: Quaternion {
                x: qx,
                y: qy,
                z: qz,
                w: qw,
            },
        }
    }

    pub(crate) fn write(&self, w: &mut CdrWriter<'_>) {
        let (p, q) = (&self.position, &self.orientation);
        for v in [p.x, p.y, p.z, q.x, q.y, q.z, q.w] {
            w.f64(v);
        }
    }

    pub(crate) fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Self {
            position: Point {
                x: r.f64("pose.position.x")?,
                y: r.f64("pose.position.y")?,
                z: r.f64("pose.position.z")?,
            },
            orientation: Quaternion {
                x: r.f64("pose.orientation.x")?,
                y: r.f64("pose.orientation.y")?,
                z: r.f64("pose.orientation.z")?,
                w: r.f64("pose.orientation.w")?,
            },
        })
    }
}

/// `geometry_msgs/msg/PoseStamped`: a pose with a time and the frame it is given in (what
/// RViz and Foxglove draw as an arrow).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Time and frame.
    pub header: Header,
    /// The pose in `header.frame_id`.
    pub pose: Pose,
}

impl RosMessage for PoseStamped {
    const TYPE_NAME: &'static str = "geometry_msgs/msg/PoseStamped";
    const DEFINITION: &'static str = concat!(
        "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
        separator!(),
        "MSG: std_msgs/Header\n",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
        separator!(),
        "MSG: builtin_interfaces/Time\n",
        "int32 sec\nuint32 nanosec\n",
        separator!(),
        "MSG: geometry_msgs/Pose\n",
        "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
        separator!(),
        "MSG: geometry_msgs/Point\n",
        vector3_def!(),
        separator!(),
        "MSG: geometry_msgs/Quaternion\n",
        quaternion_def!()
    );
    const TYPE_HASH: &'static str =
        "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.header.write(w)?;
        self.pose.write(w);
        Ok(())
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.header.read_into(r)?;
        self.pose = Pose::read(r)?;
        Ok(())
    }
}
