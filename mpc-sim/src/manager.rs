//! A loop shaped like ros2_control's `controller_manager`: it owns the hardware component and
//! the controller, hands the controller the interfaces it claims, and runs
//!
//! ```text
//! every controller period:
//!     hardware.read()  →  controller.update(time, period)  →  hardware.write()
//! ```
//!
//! Interfaces are matched by name: the controller's `state_interface_configuration()` and
//! `command_interface_configuration()` (e.g. `joint1/position`) must each be exported by the
//! hardware, or [`ControllerManager::new`] fails naming the missing one — as
//! `controller_manager` refuses to activate a controller whose interfaces do not exist. The
//! loaned slices are assembled in the controller's order through index maps built once, so
//! [`update`](ControllerManager::update) copies a few numbers and allocates nothing.

use crate::hardware::{HardwareReturn, SimulatedSystem};
use mpc_controller::{
    CycleReport, InterfaceConfigurationType, LoanedInterfaces, MpcController, UpdateError,
};
use std::time::Duration;
use thiserror::Error;

/// Why the controller could not be attached to the hardware.
#[derive(Debug, Error)]
pub enum ManagerError {
    /// The controller claims an interface the hardware does not export.
    #[error("the controller claims {kind} interface `{name}`, which the hardware does not export (it exports {exported:?}); check `joints` in the controller parameters")]
    MissingInterface {
        /// `state` or `command`.
        kind: &'static str,
        /// The interface claimed.
        name: String,
        /// What the hardware exports.
        exported: Vec<String>,
    },
    /// The controller claims no interface by name (`joints: []`).
    #[error("the controller claims no interfaces: set `joints` (e.g. [joint1, joint2]) in its parameters so it can be attached to the hardware")]
    NoInterfaces,
    /// The controller is not configured.
    #[error("the controller must be configured before it is attached to the hardware (it is {0})")]
    NotConfigured(String),
}

/// What one controller-manager cycle did.
#[derive(Debug, Clone, Copy)]
pub struct ManagerCycle {
    /// The controller's own report, or why its cycle was not normal.
    pub controller: Result<CycleReport, UpdateError>,
    /// `read()` result.
    pub read: HardwareReturn,
    /// `write()` result.
    pub write: HardwareReturn,
}

/// The controller manager: hardware, one controller, and the interface maps between them.
pub struct ControllerManager {
    hardware: SimulatedSystem,
    controller: MpcController,
    /// `state_map[i]` = hardware state index of the controller's i-th state interface.
    state_map: Vec<usize>,
    /// `command_map[j]` = hardware command index of the controller's j-th command interface.
    command_map: Vec<usize>,
    state_buf: Vec<f64>,
    command_buf: Vec<f64>,
}

fn map_names(
    kind: &'static str,
    claimed: &[String],
    exported: &[String],
) -> Result<Vec<usize>, ManagerError> {
    claimed
        .iter()
        .map(|name| {
            exported
                .iter()
                .position(|e| e == name)
                .ok_or_else(|| ManagerError::MissingInterface {
                    kind,
                    name: name.clone(),
                    exported: exported.to_vec(),
                })
        })
        .collect()
}

impl ControllerManager {
    /// Attaches a configured controller to the hardware. Refuses a controller not configured
    /// ([`ManagerError::NotConfigured`], naming its state), one that claims no interfaces
    /// ([`ManagerError::NoInterfaces`]) and a claimed interface the hardware does not export
    /// ([`ManagerError::MissingInterface`], naming it). Allocates the index maps (setup time),
    /// `O(claimed · exported)`.
    pub fn new(hardware: SimulatedSystem, controller: MpcController) -> Result<Self, ManagerError> {
        if controller.config().is_none() {
            return Err(ManagerError::NotConfigured(controller.state().to_string()));
        }
        let states = controller.state_interface_configuration();
        let commands = controller.command_interface_configuration();
        if states.kind == InterfaceConfigurationType::None
            || commands.kind == InterfaceConfigurationType::None
        {
            return Err(ManagerError::NoInterfaces);
        }
        let state_map = map_names("state", &states.names, hardware.export_state_interfaces())?;
        let command_map = map_names(
            "command",
            &commands.names,
            hardware.export_command_interfaces(),
        )?;
        Ok(Self {
            state_buf: vec![0.0; state_map.len()],
            command_buf: vec![0.0; command_map.len()],
            state_map,
            command_map,
            hardware,
            controller,
        })
    }

    /// The state the controller would see now, in its order: what `on_activate` takes as the
    /// initial state. Calls the hardware's `read` (a noisy sensor draws a sample). No
    /// allocation.
    pub fn claimed_state(&mut self) -> &[f64] {
        self.hardware.read(Duration::ZERO, Duration::ZERO);
        let hw = self.hardware.state_values();
        for (dst, &src) in self.state_buf.iter_mut().zip(&self.state_map) {
            *dst = hw[src];
        }
        &self.state_buf
    }

    /// One cycle: read, update, write. A command the update does not write (an update error)
    /// stays as the hardware held it; every result is in the [`ManagerCycle`], nothing is an
    /// error here. Allocates nothing.
    pub fn update(&mut self, time: Duration, period: Duration) -> ManagerCycle {
        let read = self.hardware.read(time, period);
        let hw = self.hardware.state_values();
        for (dst, &src) in self.state_buf.iter_mut().zip(&self.state_map) {
            *dst = hw[src];
        }
        // The controller writes into the loaned command slice; start from what the hardware
        // holds so a cycle that writes nothing (an error) leaves the command unchanged.
        let hw_cmd = self.hardware.command_values();
        for (dst, &src) in self.command_buf.iter_mut().zip(&self.command_map) {
            *dst = hw_cmd[src];
        }
        let controller = self.controller.try_update(
            time,
            period,
            LoanedInterfaces {
                state: &self.state_buf,
                command: &mut self.command_buf,
            },
        );
        let hw_cmd = self.hardware.command_values_mut();
        for (&src, &dst) in self.command_buf.iter().zip(&self.command_map) {
            hw_cmd[dst] = src;
        }
        let write = self.hardware.write(time, period);
        ManagerCycle {
            controller,
            read,
            write,
        }
    }

    /// The hardware component.
    pub fn hardware(&self) -> &SimulatedSystem {
        &self.hardware
    }

    /// The hardware component, mutably (to advance the physics between cycles).
    pub fn hardware_mut(&mut self) -> &mut SimulatedSystem {
        &mut self.hardware
    }

    /// The controller.
    pub fn controller(&self) -> &MpcController {
        &self.controller
    }

    /// The controller, mutably (lifecycle calls).
    pub fn controller_mut(&mut self) -> &mut MpcController {
        &mut self.controller
    }

    /// Activates the controller from the hardware's current state ([`claimed_state`]) and
    /// command; refuses what the controller's `on_activate` refuses. Allocates two vectors.
    ///
    /// [`claimed_state`]: Self::claimed_state
    pub fn activate(&mut self) -> Result<(), mpc_controller::ControllerError> {
        let x0 = self.claimed_state().to_vec();
        let hw_cmd = self.hardware.command_values();
        let u0: Vec<f64> = self.command_map.iter().map(|&i| hw_cmd[i]).collect();
        self.controller.on_activate(&x0, Some(&u0))
    }
}
