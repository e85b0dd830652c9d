//! The time-varying prediction model (`prediction_model: at_state | along_plan`): where each
//! stage is linearised, the storage of the stages, and when it runs.
//!
//! # Where each stage is linearised
//!
//! The solver's prediction grid has stage 0 over the control period `T` and the later stages
//! over `dt` (docs/formulation.md); each stage is discretised over its own interval by the
//! user's [`Linearizer`].
//!
//! - `at_state`: every stage about the measured state `x` and the last applied command
//!   `u₋₁`, in the cycle, before the solve (it needs the measurement).
//! - `along_plan`: stage `k` about the point `j(k)` of the plan just solved, shifted to the
//!   next cycle: `j(0) = max(1, a)`, `j(k) = k + a` with `a` the steps the plan will have
//!   aged by then ([`MpcInput::plan_age_steps`](mpc_traits::mpc::MpcInput::plan_age_steps):
//!   1 at `T = dt`, 0 at 1 kHz with `dt = 10 ms`) — state `x_j` (the prediction; `x_N` past the
//!   end) and input `u_j` (`u_{N−1}` past the end). Nothing of it depends on the next
//!   measurement, so it runs right after the command is written (the *preparation*), and the
//!   next cycle's *feedback* — from reading the state to writing the command — is the QP
//!   refresh and solve alone. When there is no usable plan (the first cycle, a failed solve)
//!   the cycle falls back to `at_state` for that cycle.
//!
//! Everything here is allocation-free after construction.

use mpc_config::config::PredictionModel;
use mpc_traits::model::{Linearizer, LtvModel};
use mpc_traits::ModelError;

/// A linearizer and the stages it fills.
pub(crate) struct Relinearization {
    mode: PredictionModel,
    linearizer: Box<dyn Linearizer>,
    stages: LtvModel,
    /// Stage 0's interval (the control period `T`) and the later stages' (`dt`), seconds.
    first_interval: f64,
    dt: f64,
    /// The steps a plan ages between two cycles (`round(T/dt)`).
    age: usize,
    /// True when `stages` were prepared along the last plan for the coming cycle.
    prepared: bool,
}

impl Relinearization {
    /// Storage for `horizon` stages; `first_interval` = `T`, `dt` the prediction step.
    pub(crate) fn new(
        mode: PredictionModel,
        linearizer: Box<dyn Linearizer>,
        horizon: usize,
        first_interval: f64,
        dt: f64,
    ) -> Result<Self, ModelError> {
        let stages = LtvModel::zeros(linearizer.nx(), linearizer.nu(), horizon)?;
        Ok(Self {
            mode,
            linearizer,
            stages,
            first_interval,
            dt,
            age: (first_interval / dt + 0.5).floor() as usize,
            prepared: false,
        })
    }

    /// A new control period `T`: stage 0's interval and the plan's age per cycle. Forgets
    /// a preparation.
    pub(crate) fn set_first_interval(&mut self, first_interval: f64) {
        self.first_interval = first_interval;
        self.age = (first_interval / self.dt + 0.5).floor() as usize;
        self.prepared = false;
    }

    /// The stages on the prediction grid, as last linearised.
    pub(crate) fn stages(&self) -> &LtvModel {
        &self.stages
    }

    /// True when the stages were prepared along the last plan (`along_plan`).
    pub(crate) fn is_prepared(&self) -> bool {
        self.prepared
    }

    /// Forgets a preparation (activation, a failed solve): the next cycle linearises at
    /// the state.
    pub(crate) fn invalidate(&mut self) {
        self.prepared = false;
    }

    /// True for `along_plan`: the stages are prepared after the command is written.
    pub(crate) fn prepares_along_plan(&self) -> bool {
        self.mode == PredictionModel::AlongPlan
    }

    /// Takes the linearizer back (cleanup), leaving the storage.
    pub(crate) fn into_linearizer(self) -> Box<dyn Linearizer> {
        self.linearizer
    }

    /// Every stage about `(x, u)`: stage 0 over `T`, stage 1 over `dt`, copied to the rest.
    pub(crate) fn linearize_at(&mut self, x: &[f64], u: &[f64]) -> Result<(), ModelError> {
        self.prepared = false;
        let (first, dt) = (self.first_interval, self.dt);
        self.linearizer
            .linearize(x, u, first, self.stages.stage_mut(0))?;
        let n = self.stages.len();
        if n > 1 {
            self.linearizer
                .linearize(x, u, dt, self.stages.stage_mut(1))?;
            self.stages.copy_stage(1, 2..n);
        }
        Ok(())
    }

    /// Stage `k` about the point `j(k)` of the plan (module docs): `x_now` is the state the
    /// plan started from, `states` its `x₁ … x_N`, `inputs` its `u₀ … u_{N−1}`.
    pub(crate) fn linearize_along(
        &mut self,
        x_now: &[f64],
        states: &[f64],
        inputs: &[f64],
    ) -> Result<(), ModelError> {
        self.prepared = false;
        let n = self.stages.len();
        let (nx, nu) = (self.linearizer.nx(), self.linearizer.nu());
        for k in 0..n {
            let j = if k == 0 {
                self.age.max(1)
            } else {
                k + self.age
            };
            let x = match j.min(n) {
                0 => x_now,
                s => &states[(s - 1) * nx..s * nx],
            };
            let i = j.min(n - 1);
            let u = &inputs[i * nu..(i + 1) * nu];
            let interval = if k == 0 { self.first_interval } else { self.dt };
            self.linearizer
                .linearize(x, u, interval, self.stages.stage_mut(k))?;
        }
        self.prepared = true;
        Ok(())
    }
}
