//! The filter inside the controller's cycle: what the MPC is given instead of the measured
//! state, and how its plan is turned back into commands. Allocation-free after `build`.

use super::retune::{self, GainSession};
use super::{row_major, EstimatorModel, KalmanFilter};
use crate::retune_slot::RetuneReader;
use mpc_condense::grid::resample_stage;
use mpc_config::config::MpcConfig;
use mpc_config::estimator::{DisturbanceModel, EstimatorConfig, NoiseCovariances};
use mpc_traits::model::{ModelBase, Stage};
use mpc_traits::mpc::{MpcInput, MpcSolver};
use mpc_traits::{ConfigError, SolverError};

/// The filter and the buffers of the values it shifts.
pub(crate) struct EstimatorRuntime {
    pub(crate) filter: KalmanFilter,
    /// A gain retuned on a non-real-time thread (row-major).
    gain_rx: RetuneReader<Vec<f64>>,
    /// `u₋₁ + d̂` (input disturbance) or `u₋₁`.
    u_prev: Vec<f64>,
    /// The reference with the positions shifted by `−d̂` (output disturbance only), N·nx.
    reference: Vec<f64>,
    /// The plan as commands, `v_k − d̂` (input disturbance), nu·N.
    plan: Vec<f64>,
    /// The disturbance per input (input model), zeros otherwise.
    offset: Vec<f64>,
}

/// The model the filter predicts with: stage 0 of `model` over the control period.
fn model_over_period(
    model: &dyn ModelBase,
    config: &MpcConfig,
    disturbance: DisturbanceModel,
) -> Result<EstimatorModel, ConfigError> {
    let s = model.stage(0);
    let steps = config.first_interval_steps();
    let (a, b, c) = if steps == 1.0 {
        (s.a.clone(), s.b.clone(), s.c.clone())
    } else {
        resample_stage(s.a, s.b, s.c, steps)?
    };
    Ok(EstimatorModel {
        a,
        b,
        c,
        disturbance,
    })
}

impl EstimatorRuntime {
    /// The filter for `config` (with `noise` instead of the configured covariances when a
    /// retune came before, e.g. for a new control period) and its retune channel; `None`
    /// for `estimator: none`. Checks that the solver can take the disturbance.
    pub(crate) fn build(
        config: &MpcConfig,
        model: &dyn ModelBase,
        solver: &dyn MpcSolver,
        noise: Option<&NoiseCovariances>,
    ) -> Result<Option<(Self, GainSession)>, ConfigError> {
        let Some(EstimatorConfig {
            disturbance,
            noise: configured,
        }) = &config.estimator
        else {
            return Ok(None);
        };
        if *disturbance == DisturbanceModel::Input && !solver.supports_input_offset() {
            return Err(ConfigError::new(
                "disturbance",
                "`input` needs a solver that shifts its input bounds by the estimate (MpcSolver::set_input_offset); the built-in formulations do, this one does not: use output or none",
            ));
        }
        let noise = noise.unwrap_or(configured).clone();
        let em = model_over_period(model, config, *disturbance)?;
        let gain = em.gain(&noise)?;
        let filter = KalmanFilter::new(em.clone(), &gain);
        let (session, gain_rx) = retune::channel(em, noise, row_major(&gain.gain));
        let (nx, nu, n) = (config.nx(), config.nu(), config.spec.horizon);
        let rt = Self {
            filter,
            gain_rx,
            u_prev: vec![0.0; nu],
            reference: vec![0.0; nx * n],
            plan: vec![0.0; nu * n],
            offset: vec![0.0; nu],
        };
        Ok(Some((rt, session)))
    }

    /// Copies in a gain retuned since the last cycle. No allocation.
    pub(crate) fn apply_pending_gain(&mut self) -> bool {
        let Some(gain) = self.gain_rx.take() else {
            return false;
        };
        self.filter.set_gain(gain);
        true
    }

    /// Starts from the measured state (activation).
    pub(crate) fn reset(&mut self, x: &[f64]) {
        // Sizes are the configuration's (checked by on_activate and read_state).
        let _ = self.filter.reset(x);
        self.offset.fill(0.0);
    }

    /// The measurement update with `y`, then the shifted previous input and (output
    /// disturbance) reference for this cycle's solve. No allocation.
    pub(crate) fn begin_cycle(&mut self, y: &[f64], last_command: &[f64], reference: &[f64]) {
        let _ = self.filter.correct(y);
        let nx = y.len();
        let model = self.filter.disturbance_model();
        if model == DisturbanceModel::Input {
            self.offset.copy_from_slice(self.filter.disturbance());
        }
        for ((p, u), d) in self.u_prev.iter_mut().zip(last_command).zip(&self.offset) {
            *p = u + d;
        }
        if model == DisturbanceModel::Output {
            let r = &mut self.reference[..reference.len()];
            r.copy_from_slice(reference);
            let d = self.filter.disturbance();
            for step in r.chunks_exact_mut(nx) {
                for (j, dj) in d.iter().enumerate() {
                    step[2 * j] -= dj;
                }
            }
        }
    }

    /// What the solve is given: the estimated state, the reference (`reference`, the one
    /// given to `begin_cycle`, shifted for an output disturbance), the previous input
    /// (shifted for an input disturbance) and `first_step_scale`; the solver's input bounds
    /// are shifted here.
    pub(crate) fn solve_input<'a>(
        &'a self,
        solver: &mut dyn MpcSolver,
        reference: &'a [f64],
        first_step_scale: f64,
    ) -> Result<MpcInput<'a>, SolverError> {
        let reference = match self.filter.disturbance_model() {
            DisturbanceModel::Input => {
                solver.set_input_offset(&self.offset)?;
                reference
            }
            DisturbanceModel::Output => &self.reference[..reference.len()],
            DisturbanceModel::None => reference,
        };
        Ok(MpcInput {
            x0: self.filter.state(),
            reference,
            u_prev: &self.u_prev,
            first_step_scale,
            input_reference: &[],
        })
    }

    /// The plan as commands: `v_k − d̂` for an input disturbance, else as planned.
    pub(crate) fn commands<'a>(&'a mut self, planned: &'a [f64]) -> &'a [f64] {
        if self.filter.disturbance_model() != DisturbanceModel::Input
            || planned.len() != self.plan.len()
        {
            return planned;
        }
        let nu = self.offset.len();
        for (k, (c, v)) in self.plan.iter_mut().zip(planned).enumerate() {
            *c = v - self.offset[k % nu];
        }
        &self.plan
    }

    /// The linearisation point of an `at_state` model: `x̂` and `u₋₁ + d̂`.
    pub(crate) fn linearization_point(&self) -> (&[f64], &[f64]) {
        (self.filter.state(), &self.u_prev)
    }

    /// The time update with the command just written, by `stage` when the prediction model
    /// is time-varying. No allocation.
    pub(crate) fn end_cycle(&mut self, command: &[f64], stage: Option<Stage<'_>>) {
        let _ = self.filter.predict(command, stage);
    }

    /// The diagnostics code of the disturbance model (0 none, 1 input, 2 output).
    pub(crate) fn model_code(&self) -> f64 {
        match self.filter.disturbance_model() {
            DisturbanceModel::None => 0.0,
            DisturbanceModel::Input => 1.0,
            DisturbanceModel::Output => 2.0,
        }
    }
}
