//! The robot a scenario runs on — a *preset*: its rigid-body model (read from the URDF) and
//! the defaults a scenario file starts from.
//!
//! The closed loop itself ([`crate::sim`]) is the same for every arm; what differs is held
//! here: the dynamics, the controller parameters and `sim:` settings a scenario that leaves
//! a key out gets, the built-in scenarios, and how the run is labelled. The `rrbot` demo is
//! one preset (its URDF, its hand-written scenarios, its own `sim:` defaults);
//! [`crate::arm::arm_robot`] makes one for any serial arm from its URDF alone.

use crate::settings::SimSettings;
use model_urdf::RigidBodyModel;
use mpc_config::params::Parameters;
use std::sync::Arc;

/// A robot and the defaults of its scenarios.
#[derive(Debug, Clone)]
pub struct Robot {
    /// Short name for messages, labels and folder names (`rrbot`, `ur5`).
    pub name: String,
    /// The dynamics: the plant is integrated from it and the prediction model linearised
    /// from it.
    pub model: RigidBodyModel,
    /// The controller parameters a scenario's `mpc_controller: ros__parameters:` section
    /// overrides key by key. `None`: mpc-config's declared defaults, which leave the weights
    /// and input bounds required, so a scenario must bring its own controller section.
    pub parameters: Option<Parameters>,
    /// Controller update rate (Hz) when the scenario's `controller_manager` gives none.
    pub update_rate: f64,
    /// The `sim:` settings a scenario overrides key by key.
    pub sim: SimSettings,
    /// Built-in scenarios, `(name, YAML text)`, for `--scenario NAME`.
    pub builtins: Vec<(String, String)>,
    /// Prefix of the bag's `metadata.yaml` custom-data keys (`rrbot` → `rrbot.scenario`).
    pub metadata_prefix: String,
    /// The URDF file the model was read from, when it was (the task scenarios read its
    /// `<collision>` geometry and resolve its meshes next to it).
    pub description: Option<std::path::PathBuf>,
    /// A remark added to the run summary when the largest |q| reached exceeds the threshold
    /// (rad), e.g. the RRBot's "the arm left the upright region".
    pub position_note: Option<(f64, String)>,
}

impl Robot {
    /// The built-in scenarios' names, in order.
    pub fn builtin_names(&self) -> Vec<String> {
        self.builtins.iter().map(|(n, _)| n.clone()).collect()
    }

    /// The moving joints' names, root first.
    pub fn joint_names(&self) -> Vec<String> {
        self.model
            .chain()
            .joint_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// Shared, for the scenarios built from it (each [`Scenario`](crate::scenario::Scenario)
    /// holds an `Arc` of it).
    pub fn shared(self) -> Arc<Robot> {
        Arc::new(self)
    }
}
