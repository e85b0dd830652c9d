//! `trajectory_msgs/msg/JointTrajectory` and `JointTrajectoryPoint`, and the
//! `builtin_interfaces/msg/Duration` of their `time_from_start`.

use super::{separator, Header, RosMessage};
use crate::cdr::{CdrError, CdrReader, CdrWriter};
use serde::{Deserialize, Serialize};

macro_rules! duration_def {
    () => {
        "int32 sec\nuint32 nanosec\n"
    };
}
macro_rules! point_def {
    () => {
        "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\nbuiltin_interfaces/Duration time_from_start\n"
    };
}
pub(crate) use {duration_def, point_def};

/// `builtin_interfaces/msg/Duration`: a signed span of seconds and nanoseconds.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Duration {
    /// Whole seconds (negative for a negative span).
    pub sec: i32,
    /// Nanoseconds added to `sec`, `0..1_000_000_000`.
    pub nanosec: u32,
}

impl Duration {
    /// Total nanoseconds.
    pub fn as_nanos(&self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }

    /// From a `std::time::Duration` (saturating at `i32::MAX` s).
    pub fn from_std(d: std::time::Duration) -> Self {
        Self {
            sec: i32::try_from(d.as_secs()).unwrap_or(i32::MAX),
            nanosec: d.subsec_nanos(),
        }
    }

    pub(crate) fn write(&self, w: &mut CdrWriter<'_>) {
        w.i32(self.sec);
        w.u32(self.nanosec);
    }

    pub(crate) fn read(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Self {
            sec: r.i32("time_from_start.sec")?,
            nanosec: r.u32("time_from_start.nanosec")?,
        })
    }
}

impl RosMessage for Duration {
    const TYPE_NAME: &'static str = "builtin_interfaces/msg/Duration";
    const DEFINITION: &'static str = duration_def!();
    const TYPE_HASH: &'static str =
        "RIHS01_e8d009f659816f758b75334ee1a9ca5b5c0b859843261f14c7f937349599d93b";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.write(w);
        Ok(())
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        *self = Self::read(r)?;
        Ok(())
    }
}

/// `trajectory_msgs/msg/JointTrajectoryPoint`: one point of a joint trajectory. Each field
/// is empty or one value per joint name of the trajectory (not enforced here).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectoryPoint {
    /// Positions, rad or m.
    pub positions: Vec<f64>,
    /// Velocities.
    pub velocities: Vec<f64>,
    /// Accelerations.
    pub accelerations: Vec<f64>,
    /// Efforts.
    pub effort: Vec<f64>,
    /// When the point is to be reached, after the trajectory's header stamp.
    pub time_from_start: Duration,
}

impl JointTrajectoryPoint {
    pub(crate) fn write(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        w.f64_sequence("points[].positions", &self.positions)?;
        w.f64_sequence("points[].velocities", &self.velocities)?;
        w.f64_sequence("points[].accelerations", &self.accelerations)?;
        w.f64_sequence("points[].effort", &self.effort)?;
        self.time_from_start.write(w);
        Ok(())
    }

    pub(crate) fn read_into(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        r.f64_sequence_into("points[].positions", &mut self.positions)?;
        r.f64_sequence_into("points[].velocities", &mut self.velocities)?;
        r.f64_sequence_into("points[].accelerations", &mut self.accelerations)?;
        r.f64_sequence_into("points[].effort", &mut self.effort)?;
        self.time_from_start = Duration::read(r)?;
        Ok(())
    }
}

impl RosMessage for JointTrajectoryPoint {
    const TYPE_NAME: &'static str = "trajectory_msgs/msg/JointTrajectoryPoint";
    const DEFINITION: &'static str = concat!(
        point_def!(),
        separator!(),
        "MSG: builtin_interfaces/Duration\n",
        duration_def!()
    );
    const TYPE_HASH: &'static str =
        "RIHS01_de8907036d8bd45aac6f30cc9044a3d4a329c42cbf719aff7d95a584cfa532d7";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.write(w)
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.read_into(r)
    }
}

/// `trajectory_msgs/msg/JointTrajectory`: joint names and points; the header stamp is the
/// start time (zero = now, as joint_trajectory_controller reads it).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectory {
    /// Start time and frame.
    pub header: Header,
    /// The joints, in the order of every point's values.
    pub joint_names: Vec<String>,
    /// The points.
    pub points: Vec<JointTrajectoryPoint>,
}

impl RosMessage for JointTrajectory {
    const TYPE_NAME: &'static str = "trajectory_msgs/msg/JointTrajectory";
    const DEFINITION: &'static str = concat!(
        "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n",
        separator!(),
        "MSG: std_msgs/Header\n",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
        separator!(),
        "MSG: builtin_interfaces/Time\n",
        "int32 sec\nuint32 nanosec\n",
        separator!(),
        "MSG: trajectory_msgs/JointTrajectoryPoint\n",
        point_def!(),
        separator!(),
        "MSG: builtin_interfaces/Duration\n",
        duration_def!()
    );
    const TYPE_HASH: &'static str =
        "RIHS01_179b33eba59d676f6d967ac71fe35e7ca2f64b2f3928f4a018cec115e213796e";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.header.write(w)?;
        w.string_sequence("joint_names", &self.joint_names)?;
        w.sequence_len("points", self.points.len())?;
        for p in &self.points {
            p.write(w)?;
        }
        Ok(())
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.header.read_into(r)?;
        r.string_sequence_into("joint_names", &mut self.joint_names)?;
        // A point is at least four sequence lengths and a duration.
        let count = r.sequence_len("points", 24)?;
        self.points.truncate(count);
        for i in 0..count {
            if i == self.points.len() {
                self.points.push(JointTrajectoryPoint::default());
            }
            self.points[i].read_into(r)?;
        }
        Ok(())
    }
}
