//! What a loop runs beyond its scenario's parameters ([`Attachments`]): a stage-terms provider
//! and a per-cycle hook ([`CycleHook`]) — apart from the loop so that the providers' builders
//! (the task scenarios) need not depend on it ([`sim`](crate::sim) re-exports both).

use crate::error::SimError;
use crate::manager::ControllerManager;
use mpc_controller::{MpcController, ReferenceWriter};
use mpc_traits::terms::StageTerms;

/// What a loop runs beyond the scenario's parameters: values of the general terms computed
/// every cycle, and a hook that writes what the controller reads (a task path, a reference of
/// its own) instead of the scenario's sine
/// ([`Simulation::with_attachments`](crate::sim::Simulation::with_attachments)). The default
/// has neither: the scenario's sine alone.
#[derive(Default)]
pub struct Attachments {
    /// The provider of the general terms' values (outputs and rows along the plan), handed to
    /// the controller before it configures
    /// ([`configured_controller_with`](crate::sim::configured_controller_with)). Several
    /// compose as one `mpc_traits::terms::StageTermsStack`.
    pub stage_terms: Option<Box<dyn StageTerms>>,
    /// Called before every cycle's update instead of the sine reference being written, and
    /// after it.
    pub hook: Option<Box<dyn CycleHook>>,
}

impl std::fmt::Debug for Attachments {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Attachments")
            .field("stage_terms", &self.stage_terms.is_some())
            .field("hook", &self.hook.is_some())
            .finish()
    }
}

/// What a loop with [`Attachments::hook`] does before each controller update, in place of
/// writing the scenario's sine reference: writes the controller's inputs for the cycle (a
/// task path through `mpc_task::TaskPathWriter`, a reference or a trajectory through the
/// controller's writer or handle), and what it reads back after the update. Runs on the
/// loop's thread: for the loop to stay allocation-free, [`before_update`](Self::before_update)
/// and [`after_update`](Self::after_update) must not allocate.
pub trait CycleHook: Send {
    /// Once, when the loop has configured and activated `controller`, before the first
    /// cycle: takes what it writes through (its trajectory handle, say). An error stops the
    /// build. Default: nothing.
    fn attach(&mut self, controller: &MpcController) -> Result<(), SimError> {
        let _ = controller;
        Ok(())
    }

    /// The length of [`reference`](Self::reference), fixed for the run (0: nothing is
    /// recorded on the reference topic).
    fn reference_len(&self) -> usize;

    /// Before the update of the cycle starting at `t` (s) of period `period` (s); `writer`
    /// is the controller's reference writer. An error stops the run
    /// ([`Simulation::step`](crate::sim::Simulation::step) returns it).
    fn before_update(
        &mut self,
        t: f64,
        period: f64,
        writer: &ReferenceWriter,
    ) -> Result<(), SimError>;

    /// After the update of the cycle, before it is recorded, with the plant still at the
    /// cycle's start: reads what the controller published (its feedback, its cycle report).
    /// Default: nothing.
    fn after_update(&mut self, manager: &ControllerManager) {
        let _ = manager;
    }

    /// The reference message of the last cycle, as recorded on the reference topic
    /// ([`reference_len`](Self::reference_len) values).
    fn reference(&self) -> &[f64];
}
