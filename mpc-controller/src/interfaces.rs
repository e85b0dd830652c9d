//! What the controller claims from the hardware, ros2_control style, and the loaned slices
//! `update()` reads and writes.
//!
//! With `joints: [joint1, joint2]` the controller claims the command interfaces
//! `joint1/effort, joint2/effort` and reads the state interfaces
//! `joint1/position, joint1/velocity, joint2/position, joint2/velocity`. The loaned state slice
//! in that order *is* the model's state vector `[q1, qd1, q2, qd2]`, so the model must order its
//! states that way (nx = 2·joints, nu = joints, checked at configure).
//!
//! With `joints: []` (a model that is not a joint chain, e.g. the mass-spring example) nothing
//! is claimed by name ([`InterfaceConfigurationType::None`]); the caller hands the raw state
//! vector (nx values) and receives the raw input vector (nu values).

/// How interfaces are claimed, as ros2_control's `interface_configuration_type`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterfaceConfigurationType {
    /// Every interface the hardware has (not used by this controller).
    All,
    /// The interfaces listed by name.
    Individual,
    /// None by name: the caller passes raw vectors in model order.
    None,
}

/// The interfaces a controller claims, as ros2_control's `InterfaceConfiguration`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InterfaceConfiguration {
    /// How they are claimed.
    pub kind: InterfaceConfigurationType,
    /// Full names `<joint>/<interface>`, in the order of the loaned slices.
    pub names: Vec<String>,
}

/// Position interface name.
pub const HW_IF_POSITION: &str = "position";
/// Velocity interface name.
pub const HW_IF_VELOCITY: &str = "velocity";
/// Effort interface name.
pub const HW_IF_EFFORT: &str = "effort";

impl InterfaceConfiguration {
    /// `<joint>/effort` for each joint ([`None`](InterfaceConfigurationType::None) for no
    /// joints). Allocates the names.
    pub fn commands(joints: &[String]) -> Self {
        Self::from_names(
            joints
                .iter()
                .map(|j| format!("{j}/{HW_IF_EFFORT}"))
                .collect(),
        )
    }

    /// `<joint>/position, <joint>/velocity` for each joint
    /// ([`None`](InterfaceConfigurationType::None) for no joints). Allocates the names.
    pub fn states(joints: &[String]) -> Self {
        Self::from_names(
            joints
                .iter()
                .flat_map(|j| {
                    [
                        format!("{j}/{HW_IF_POSITION}"),
                        format!("{j}/{HW_IF_VELOCITY}"),
                    ]
                })
                .collect(),
        )
    }

    fn from_names(names: Vec<String>) -> Self {
        let kind = if names.is_empty() {
            InterfaceConfigurationType::None
        } else {
            InterfaceConfigurationType::Individual
        };
        Self { kind, names }
    }
}

/// The interfaces loaned to one `update()` call, in the order of the interface configurations
/// (`state`: nx values, `command`: nu values).
#[derive(Debug)]
pub struct LoanedInterfaces<'a> {
    /// State interface values, as
    /// [`state_interface_configuration`](crate::MpcController::state_interface_configuration).
    pub state: &'a [f64],
    /// Command interface values, as
    /// [`command_interface_configuration`](crate::MpcController::command_interface_configuration).
    pub command: &'a mut [f64],
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_interleave_position_and_velocity_per_joint() {
        let j = vec!["joint1".to_string(), "joint2".to_string()];
        assert_eq!(
            InterfaceConfiguration::states(&j).names,
            [
                "joint1/position",
                "joint1/velocity",
                "joint2/position",
                "joint2/velocity"
            ]
        );
        assert_eq!(
            InterfaceConfiguration::commands(&j).names,
            ["joint1/effort", "joint2/effort"]
        );
        assert_eq!(
            InterfaceConfiguration::commands(&[]).kind,
            InterfaceConfigurationType::None
        );
    }
}
