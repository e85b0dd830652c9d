//! `control_msgs`: `JointTolerance`, `JointComponentTolerance` (a `FollowJointTrajectory`
//! goal's tolerances) and `JointTrajectoryControllerState` (what joint_trajectory_controller
//! publishes on `~/controller_state`). The layouts and type hashes are control_msgs 5.x's
//! (ROS 2 Jazzy).

use super::multi_dof_trajectory::{joint_trajectory_deps, multi_dof_point_deps};
use super::{separator, Header, JointTrajectoryPoint, MultiDOFJointTrajectoryPoint, RosMessage};
use crate::cdr::{CdrError, CdrReader, CdrWriter};
use serde::{Deserialize, Serialize};

macro_rules! joint_tolerance_def {
    () => {
        "string name\nfloat64 position\nfloat64 velocity\nfloat64 acceleration\n"
    };
}
macro_rules! component_tolerance_def {
    () => {
        "uint16 X_AXIS=1\nuint16 Y_AXIS=2\nuint16 Z_AXIS=3\nuint16 TRANSLATION=4\nuint16 ROTATION=5\nstring joint_name\nuint16 component\nfloat64 position\nfloat64 velocity\nfloat64 acceleration\n"
    };
}
pub(crate) use {component_tolerance_def, joint_tolerance_def};

/// `control_msgs/msg/JointTolerance`: the tolerance of one joint; for each of position,
/// velocity and acceleration `> 0` a bound, `0` none given (the controller's default), `−1` no
/// bound at all.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTolerance {
    /// The joint.
    pub name: String,
    /// Position bound (rad or m).
    pub position: f64,
    /// Velocity bound.
    pub velocity: f64,
    /// Acceleration bound.
    pub acceleration: f64,
}

impl JointTolerance {
    /// The smallest encoding: an empty name and three `float64` (with padding).
    pub(crate) const MIN_SIZE: usize = 28;
}

impl RosMessage for JointTolerance {
    const TYPE_NAME: &'static str = "control_msgs/msg/JointTolerance";
    const DEFINITION: &'static str = joint_tolerance_def!();
    const TYPE_HASH: &'static str =
        "RIHS01_c254f9cece0f3b733017b6990fd46d1326e25242d6b8844398c97d9a88e7d648";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        w.string("tolerance.name", &self.name)?;
        w.f64(self.position);
        w.f64(self.velocity);
        w.f64(self.acceleration);
        Ok(())
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        r.string_into("tolerance.name", &mut self.name)?;
        self.position = r.f64("tolerance.position")?;
        self.velocity = r.f64("tolerance.velocity")?;
        self.acceleration = r.f64("tolerance.acceleration")?;
        Ok(())
    }
}

/// `control_msgs/msg/JointComponentTolerance`: a tolerance on one component of a multi-DOF
/// joint (the constants name the components).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointComponentTolerance {
    /// The joint.
    pub joint_name: String,
    /// Which component ([`X_AXIS`](Self::X_AXIS) … [`ROTATION`](Self::ROTATION)).
    pub component: u16,
    /// Position bound.
    pub position: f64,
    /// Velocity bound.
    pub velocity: f64,
    /// Acceleration bound.
    pub acceleration: f64,
}

impl JointComponentTolerance {
    /// `X_AXIS`.
    pub const X_AXIS: u16 = 1;
    /// `Y_AXIS`.
    pub const Y_AXIS: u16 = 2;
    /// `Z_AXIS`.
    pub const Z_AXIS: u16 = 3;
    /// `TRANSLATION`.
    pub const TRANSLATION: u16 = 4;
    /// `ROTATION`.
    pub const ROTATION: u16 = 5;
    /// The smallest encoding.
    pub(crate) const MIN_SIZE: usize = 32;
}

impl RosMessage for JointComponentTolerance {
    const TYPE_NAME: &'static str = "control_msgs/msg/JointComponentTolerance";
    const DEFINITION: &'static str = component_tolerance_def!();
    const TYPE_HASH: &'static str =
        "RIHS01_739ea7566931944d33830fa10f1bf5e7a7fbdc3172bce7a7eaac642bd6e3ffa4";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        w.string("component_tolerance.joint_name", &self.joint_name)?;
        w.u16(self.component);
        w.f64(self.position);
        w.f64(self.velocity);
        w.f64(self.acceleration);
        Ok(())
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        r.string_into("component_tolerance.joint_name", &mut self.joint_name)?;
        self.component = r.u16("component_tolerance.component")?;
        self.position = r.f64("component_tolerance.position")?;
        self.velocity = r.f64("component_tolerance.velocity")?;
        self.acceleration = r.f64("component_tolerance.acceleration")?;
        Ok(())
    }
}

/// `control_msgs/msg/JointTrajectoryControllerState`, as joint_trajectory_controller publishes
/// it on `~/controller_state`: per joint (in `joint_names` order) the reference (desired
/// state), the feedback (measured), the error (reference − feedback) and the output (the
/// command: `effort` for an effort controller).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectoryControllerState {
    /// The control cycle's time.
    pub header: Header,
    /// The joints.
    pub joint_names: Vec<String>,
    /// The desired state.
    pub reference: JointTrajectoryPoint,
    /// The measured state.
    pub feedback: JointTrajectoryPoint,
    /// Reference minus feedback.
    pub error: JointTrajectoryPoint,
    /// The command sent.
    pub output: JointTrajectoryPoint,
    /// Multi-DOF joints (none here).
    pub multi_dof_joint_names: Vec<String>,
    /// Multi-DOF reference.
    pub multi_dof_reference: MultiDOFJointTrajectoryPoint,
    /// Multi-DOF feedback.
    pub multi_dof_feedback: MultiDOFJointTrajectoryPoint,
    /// Multi-DOF error.
    pub multi_dof_error: MultiDOFJointTrajectoryPoint,
    /// Multi-DOF output.
    pub multi_dof_output: MultiDOFJointTrajectoryPoint,
    /// The speed scaling applied to the trajectory's time (1 = none).
    pub speed_scaling_factor: f64,
}

impl RosMessage for JointTrajectoryControllerState {
    const TYPE_NAME: &'static str = "control_msgs/msg/JointTrajectoryControllerState";
    const DEFINITION: &'static str = concat!(
        "std_msgs/Header header\nstring[] joint_names\n",
        "trajectory_msgs/JointTrajectoryPoint reference\ntrajectory_msgs/JointTrajectoryPoint feedback\n",
        "trajectory_msgs/JointTrajectoryPoint error\ntrajectory_msgs/JointTrajectoryPoint output\n",
        "string[] multi_dof_joint_names\n",
        "trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_reference\n",
        "trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_feedback\n",
        "trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_error\n",
        "trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_output\n",
        "float64 speed_scaling_factor\n",
        separator!(),
        joint_trajectory_deps!(),
        separator!(),
        multi_dof_point_deps!()
    );
    const TYPE_HASH: &'static str =
        "RIHS01_51d8dd89cc624cbe9daaeeb4d80d6de9b86168ffdc3be41fefc0953e3c26e480";

    fn write_fields(&self, w: &mut CdrWriter<'_>) -> Result<(), CdrError> {
        self.header.write(w)?;
        w.string_sequence("joint_names", &self.joint_names)?;
        for p in [&self.reference, &self.feedback, &self.error, &self.output] {
            p.write(w)?;
        }
        w.string_sequence("multi_dof_joint_names", &self.multi_dof_joint_names)?;
        for p in [
            &self.multi_dof_reference,
            &self.multi_dof_feedback,
            &self.multi_dof_error,
            &self.multi_dof_output,
        ] {
            p.write_fields(w)?;
        }
        w.f64(self.speed_scaling_factor);
        Ok(())
    }

    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), CdrError> {
        self.header.read_into(r)?;
        r.string_sequence_into("joint_names", &mut self.joint_names)?;
        for p in [
            &mut self.reference,
            &mut self.feedback,
            &mut self.error,
            &mut self.output,
        ] {
            p.read_into(r)?;
        }
        r.string_sequence_into("multi_dof_joint_names", &mut self.multi_dof_joint_names)?;
        for p in [
            &mut self.multi_dof_reference,
            &mut self.multi_dof_feedback,
            &mut self.multi_dof_error,
            &mut self.multi_dof_output,
        ] {
            p.read_fields(r)?;
        }
        self.speed_scaling_factor = r.f64("speed_scaling_factor")?;
        Ok(())
    }
}
