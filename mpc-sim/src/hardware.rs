//! A simulated hardware component shaped like a ros2_control
//! `hardware_interface::SystemInterface`.
//!
//! It wraps the [`Plant`] and exports, per joint of the URDF chain,
//!
//! - state interfaces `<joint>/position` (rad) and `<joint>/velocity` (rad/s),
//! - command interfaces `<joint>/effort` (N·m),
//!
//! as the RRBot's `<ros2_control>` block declares them. As in ros2_control, the controller
//! manager calls [`read`](SimulatedSystem::read) (hardware → state interfaces) before the
//! controllers' `update()` and [`write`](SimulatedSystem::write) (command interfaces →
//! hardware) after it. The physics runs on its own clock, [`advance`](SimulatedSystem::advance)
//! one step at a time, the last written effort held in between.
//!
//! A non-finite command is refused by `write` ([`HardwareReturn::Error`], the previous effort
//! stays applied); the controller never produces one, but a hardware component must not
//! trust that.

use crate::plant::{Plant, PlantError};
use crate::realism::{SensorSettings, Sensors};
use std::time::Duration;

/// ros2_control's `hardware_interface::return_type`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HardwareReturn {
    /// Done.
    Ok,
    /// Refused (see [`SimulatedSystem::faults`]).
    Error,
}

/// The simulated system component of an arm: the plant, its interfaces, and the sensors
/// between them.
#[derive(Debug, Clone)]
pub struct SimulatedSystem {
    plant: Plant,
    state_names: Vec<String>,
    command_names: Vec<String>,
    /// State interface values, in the order of `state_names`.
    state: Vec<f64>,
    /// Command interface values, in the order of `command_names` (the controller writes them
    /// through the controller manager).
    command: Vec<f64>,
    faults: u64,
    /// Delay, quantisation and noise between the plant and the state interfaces
    /// (`sim.sensors`); `None`: the true state at once.
    sensors: Option<Sensors>,
    /// The plant's true state, interleaved (scratch of the sensors).
    truth: Vec<f64>,
}

impl SimulatedSystem {
    /// Wraps a plant; the interfaces are named after its chain's joints, the state interfaces
    /// holding the plant's state. Allocates (setup time).
    pub fn new(plant: Plant) -> Self {
        let joints: Vec<String> = plant
            .model()
            .chain()
            .joint_names()
            .iter()
            .map(|s| s.to_string())
            .collect();
        let state_names = joints
            .iter()
            .flat_map(|j| [format!("{j}/position"), format!("{j}/velocity")])
            .collect::<Vec<_>>();
        let command_names = joints
            .iter()
            .map(|j| format!("{j}/effort"))
            .collect::<Vec<_>>();
        let mut sys = Self {
            state: vec![0.0; state_names.len()],
            command: vec![0.0; command_names.len()],
            state_names,
            command_names,
            truth: vec![0.0; 2 * plant.dof()],
            plant,
            faults: 0,
            sensors: None,
        };
        sys.copy_state();
        sys
    }

    /// Puts `settings`' sensors between the plant and the state interfaces (the delay line
    /// starts filled with the current state), and samples them once into the state
    /// interfaces. Sensors that change nothing are left out. Allocates the delay line.
    pub fn with_sensors(mut self, settings: &SensorSettings) -> Self {
        if !settings.is_none() {
            self.copy_truth();
            self.sensors = Some(Sensors::new(settings.clone(), &self.truth));
            self.copy_state();
        }
        self
    }

    fn copy_truth(&mut self) {
        for i in 0..self.plant.dof() {
            self.truth[2 * i] = self.plant.position()[i];
            self.truth[2 * i + 1] = self.plant.velocity()[i];
        }
    }

    /// Joint names, in chain order. Allocates.
    pub fn joint_names(&self) -> Vec<String> {
        self.plant
            .model()
            .chain()
            .joint_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// `export_state_interfaces()`: `<joint>/position, <joint>/velocity` per joint.
    pub fn export_state_interfaces(&self) -> &[String] {
        &self.state_names
    }

    /// `export_command_interfaces()`: `<joint>/effort` per joint.
    pub fn export_command_interfaces(&self) -> &[String] {
        &self.command_names
    }

    fn copy_state(&mut self) {
        match self.sensors.as_mut() {
            Some(s) => s.measure(&mut self.state),
            None => {
                for i in 0..self.plant.dof() {
                    self.state[2 * i] = self.plant.position()[i];
                    self.state[2 * i + 1] = self.plant.velocity()[i];
                }
            }
        }
    }

    /// `read(time, period)`: samples the plant into the state interfaces (through the
    /// sensors, when there are any: each read draws new velocity noise). Always
    /// [`HardwareReturn::Ok`]; no allocation.
    pub fn read(&mut self, _time: Duration, _period: Duration) -> HardwareReturn {
        self.copy_state();
        HardwareReturn::Ok
    }

    /// `write(time, period)`: applies the command interfaces to the drives (saturated at the
    /// URDF effort limit by the plant). A non-finite command is refused:
    /// [`HardwareReturn::Error`], counted in [`faults`](Self::faults), the previous effort
    /// still applied. No allocation.
    pub fn write(&mut self, _time: Duration, _period: Duration) -> HardwareReturn {
        match self.plant.set_effort(&self.command) {
            Ok(()) => HardwareReturn::Ok,
            Err(_) => {
                self.faults += 1;
                HardwareReturn::Error
            }
        }
    }

    /// One physics step of the plant ([`Plant::advance`], refusing what it refuses), the new
    /// true state fed to the sensors' delay line. No allocation.
    pub fn advance(&mut self) -> Result<(), PlantError> {
        self.plant.advance()?;
        if self.sensors.is_some() {
            self.copy_truth();
            if let Some(s) = self.sensors.as_mut() {
                s.record(&self.truth);
            }
        }
        Ok(())
    }

    /// The plant, for an external torque ([`Plant::set_external_effort`]).
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    /// State interface values (as last read).
    pub fn state_values(&self) -> &[f64] {
        &self.state
    }

    /// Command interface values.
    pub fn command_values(&self) -> &[f64] {
        &self.command
    }

    /// Command interface values, for the controller manager to fill.
    pub fn command_values_mut(&mut self) -> &mut [f64] {
        &mut self.command
    }

    /// The plant (for the applied effort, saturation count, true state).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// `write` calls refused for a non-finite command.
    pub fn faults(&self) -> u64 {
        self.faults
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_urdf::RigidBodyModel;

    #[test]
    fn exports_ros2_control_interface_names_and_rejects_nan() {
        let model = RigidBodyModel::from_urdf_str(crate::RRBOT_URDF_FOR_TESTS).unwrap();
        let plant = Plant::new(model, 1e-3, &[0.1, 0.0], &[0.0, 0.2]).unwrap();
        let mut hw = SimulatedSystem::new(plant);
        assert_eq!(
            hw.export_state_interfaces(),
            [
                "joint1/position",
                "joint1/velocity",
                "joint2/position",
                "joint2/velocity"
            ]
        );
        assert_eq!(
            hw.export_command_interfaces(),
            ["joint1/effort", "joint2/effort"]
        );
        assert_eq!(hw.read(Duration::ZERO, Duration::ZERO), HardwareReturn::Ok);
        assert_eq!(hw.state_values(), &[0.1, 0.0, 0.0, 0.2]);
        hw.command_values_mut().copy_from_slice(&[1.0, 4.0]);
        assert_eq!(hw.write(Duration::ZERO, Duration::ZERO), HardwareReturn::Ok);
        assert_eq!(hw.plant().effort(), &[1.0, 3.0]);
        hw.command_values_mut()[0] = f64::NAN;
        assert_eq!(
            hw.write(Duration::ZERO, Duration::ZERO),
            HardwareReturn::Error
        );
        assert_eq!(hw.plant().effort(), &[1.0, 3.0]);
        assert_eq!(hw.faults(), 1);
    }
}
