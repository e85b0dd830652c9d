//! `trajectory_msgs/msg/MultiDOFJointTrajectory` and `MultiDOFJointTrajectoryPoint`: part of
//! a `FollowJointTrajectory` goal and of `JointTrajectoryControllerState` (the framework's
//! controllers move single-DOF joints only and leave them empty, but must read and write them).

use super::geometry_msgs::{transform_deps, twist_def, Transform, Twist};
use super::std_msgs::{header_def, time_def};
use super::trajectory_msgs::duration_def;
use super::{separator, Duration, Header, RosMessage};
use crate::cdr::{CdrError, CdrReader, CdrWriter};
use serde::{Deserialize, Serialize};

macro_rules! multi_dof_point_def {
    () => {
        "geometry_msgs/Transform[] transforms\ngeometry_msgs/Twist[] velocities\ngeometry_msgs/Twist[] accelerations\nbuiltin_interfaces/Duration time_from_start\n"
    };
}
/// The multi-DOF point's definition and its geometry dependencies, for a parent that lists
/// `builtin_interfaces/Duration` before it.
macro_rules! multi_dof_point_deps {
    () => {
        concat!(
            "MSG: trajectory_msgs/MultiDOFJointTrajectoryPoint\n",
            $crate::multi_dof_trajectory::multi_dof_point_def!(),
            $crate::separator!(),
            $crate::geometry_msgs::transform_deps!(),
            $crate::separator!(),
            "MSG: geometry_msgs/Twist\n",
            $crate::geometry_msgs::twist_def!()
        )
    };
}
/// `JointTrajectory`'s dependencies (Header, Time, JointTrajectoryPoint, Duration).
macro_rules! joint_trajectory_deps {
    () => {
        concat!(
            "MSG: std_msgs/Header\n",
            $crate::std_msgs::header_def!(),
            $crate::separator!(),
            "MSG: builtin_interfaces/Time\n",
            $crate::std_msgs::time_def!(),
            $crate::separator!(),
            "MSG: trajectory_msgs/JointTrajectoryPoint\n",
            $crate::trajectory_msgs::point_def!(),
            $crate::separator!(),
            "MSG: builtin_interfaces/Duration\n",
            $crate::trajectory_msgs::duration_def!()
        )
    };
}
pub(crate) use {joint_trajectory_deps, multi_dof_point_def, multi_dof_point_deps};

/// `trajectory_msgs/msg/MultiDOFJointTrajectoryPoint`: one point of a multi-DOF trajectory.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MultiDOFJointTrajectoryPoint {
    /// One pose per joint.
    pub transforms: Vec<Transform>,
    /// One twist per joint, or none.
    pub velocities: Vec<Twist>,
    /// One acceleration twist per joint, or none.
    pub accelerations: Vec<Twist>,
    /// When the point is to be reached, after the trajectory's header stamp.
    pub time_from_start: Duration,
}

impl MultiDOFJointTrajectoryPoint {
    /// The smallest encoding: three empty sequences and a duration.
    pub(crate) const MIN_SIZE: usize = 20;
}

impl RosMessage for MultiDOFJointTrajectoryPoint {
    const TYPE_NAME: &'static str = "trajectory_msgs/msg/MultiDOFJointTrajectoryPoint";
    const DEFINITION: &'static str = concat!(
        multi_dof_point_def!(),
        separator!(),
        transform_deps!(),
        separator!(),
        "MSG: geometry_msgs/Twist\n",
        twist_def!(),
        separator!(),
        "MSG: builtin_interfaces/Duration\n",
        duration_def!()
    );
    const TYPE_HASH: &'static str =
        "RIHS01_6ada1085b5ee64eaa069b074968e69f0e27c8c5e6f5bb0586dd1c834ef0e32b8";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        w.sequence_len("transforms", self.transforms.len())?;
        for t in &self.transforms {
            t.write(w);
        }
        for (field, twists) in [
            ("velocities", &self.velocities),
            ("accelerations", &self.accelerations),
        ] {
            w.sequence_len(field, twists.len())?;
            for t in twists {
                t.write(w);
            }
        }
        self.time_from_start.write(w);
        Ok(())
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        r.sequence_into(
            "transforms",
            Transform::SIZE,
            &mut self.transforms,
            |r, t| {
                *t = Transform::read(r, "transforms[]")?;
                Ok(())
            },
        )?;
        r.sequence_into("velocities", Twist::SIZE, &mut self.velocities, |r, t| {
            *t = Twist::read(r, "velocities[]")?;
            Ok(())
        })?;
        r.sequence_into(
            "accelerations",
            Twist::SIZE,
            &mut self.accelerations,
            |r, t| {
                *t = Twist::read(r, "accelerations[]")?;
                Ok(())
            },
        )?;
        self.time_from_start = Duration::read(r)?;
        Ok(())
    }
}

/// `trajectory_msgs/msg/MultiDOFJointTrajectory`: multi-DOF joint names and points.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MultiDOFJointTrajectory {
    /// Start time and frame.
    pub header: Header,
    /// The joints, in the order of every point's values.
    pub joint_names: Vec<String>,
    /// The points.
    pub points: Vec<MultiDOFJointTrajectoryPoint>,
}

impl RosMessage for MultiDOFJointTrajectory {
    const TYPE_NAME: &'static str = "trajectory_msgs/msg/MultiDOFJointTrajectory";
    const DEFINITION: &'static str = concat!(
        "std_msgs/Header header\nstring[] joint_names\nMultiDOFJointTrajectoryPoint[] points\n",
        separator!(),
        "MSG: std_msgs/Header\n",
        header_def!(),
        separator!(),
        "MSG: builtin_interfaces/Time\n",
        time_def!(),
        separator!(),
        multi_dof_point_deps!(),
        separator!(),
        "MSG: builtin_interfaces/Duration\n",
        duration_def!()
    );
    const TYPE_HASH: &'static str =
        "RIHS01_3a18fd095292a65cfde8833c72985a30af981f3ec44494655c6267262b443a4a";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.header.write(w)?;
        w.string_sequence("joint_names", &self.joint_names)?;
        w.sequence_len("points", self.points.len())?;
        for p in &self.points {
            p.write_fields(w)?;
        }
        Ok(())
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.header.read_into(r)?;
        r.string_sequence_into("joint_names", &mut self.joint_names)?;
        r.sequence_into(
            "points",
            MultiDOFJointTrajectoryPoint::MIN_SIZE,
            &mut self.points,
            |r, p| p.read_fields(r),
        )
    }
}
