//! [`SimError`]: why a simulation could not be built or run — its own module so that the
//! pieces the loop is built from (the task scenarios, the attachments) can name it without
//! depending on the loop ([`sim`](crate::sim) re-exports it).

use crate::manager::ManagerError;
use crate::plant::PlantError;
use model_urdf::{Finding, LinearizeError, UrdfError};
use mpc_controller::trajectory::TrajectoryError;
use mpc_controller::{ControllerError, ReferenceError};
use mpc_rosbag::BagError;
use thiserror::Error;

/// Why a simulation could not be built or run.
#[derive(Debug, Error)]
pub enum SimError {
    /// The URDF could not be read.
    #[error("robot description: {0}")]
    Urdf(UrdfError),
    /// The configuration does not fit the robot description (model-urdf's checks).
    #[error("the controller configuration does not fit the robot description:\n  {}", findings.iter().map(|f| f.to_string()).collect::<Vec<_>>().join("\n  "))]
    Validation {
        /// Every finding (errors and warnings).
        findings: Vec<Finding>,
    },
    /// Linearising the URDF model failed.
    #[error("prediction model: {0}")]
    Model(LinearizeError),
    /// The plant could not be built or stepped.
    #[error("plant: {0}")]
    Plant(PlantError),
    /// A controller lifecycle call failed.
    #[error("controller {call}: {error}")]
    Controller {
        /// The lifecycle call.
        call: &'static str,
        /// The controller's error.
        error: ControllerError,
    },
    /// The controller could not be attached to the hardware.
    #[error("controller manager: {0}")]
    Manager(ManagerError),
    /// The reference writer refused a message (a bug in the scenario's sizes).
    #[error("reference: {0}")]
    Reference(ReferenceError),
    /// The run's recording buffers, sized for every cycle up front, would exceed 4 GiB.
    #[error("a run of {cycles} cycles would need {gib:.1} GiB of recording buffers; shorten sim.duration or lower the rate")]
    TooLong {
        /// Cycles.
        cycles: u64,
        /// Memory needed (GiB).
        gib: f64,
    },
    /// Writing the bag failed.
    #[error("writing the bag: {0}")]
    Bag(BagError),
    /// A task scenario (`sim.task`, [`crate::task`]) could not be built.
    #[error("sim.task.{field}: {message}")]
    Task {
        /// The field of `sim.task` at fault (`tool_link`, `obstacle`, …).
        field: String,
        /// What is wrong and what is expected.
        message: String,
    },
    /// The controller refused a trajectory or a cancel a scenario wrote (naming the point and
    /// field).
    #[error("the controller refused {what}: {error}")]
    Trajectory {
        /// Which write.
        what: &'static str,
        /// The controller's error.
        error: TrajectoryError,
    },
}

// `From` by hand, not `#[from]`: the message already shows the inner error, so it must not
// also be its `source()` (the CLI prints the source chain, which would repeat it).
impl From<UrdfError> for SimError {
    fn from(e: UrdfError) -> Self {
        Self::Urdf(e)
    }
}

impl From<LinearizeError> for SimError {
    fn from(e: LinearizeError) -> Self {
        Self::Model(e)
    }
}

impl From<PlantError> for SimError {
    fn from(e: PlantError) -> Self {
        Self::Plant(e)
    }
}

impl From<ManagerError> for SimError {
    fn from(e: ManagerError) -> Self {
        Self::Manager(e)
    }
}

impl From<ReferenceError> for SimError {
    fn from(e: ReferenceError) -> Self {
        Self::Reference(e)
    }
}

impl From<BagError> for SimError {
    fn from(e: BagError) -> Self {
        Self::Bag(e)
    }
}
