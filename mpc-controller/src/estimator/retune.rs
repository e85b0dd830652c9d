//! Retuning the filter's noise covariances while configured: the gain is recomputed on the
//! caller's thread and handed to `update()` through a triple buffer, as new weights are.

use super::{row_major, EstimatorModel};
use mpc_config::estimator::NoiseCovariances;
use mpc_traits::ConfigError;
use triple_buffer::{Input, Output};

/// One slot of the gain triple buffer.
#[derive(Debug, Clone)]
pub(crate) struct GainSlot {
    pub(crate) revision: u64,
    /// Row-major `(nx + n_d) × nx`.
    pub(crate) gain: Vec<f64>,
}

/// The non-real-time end: the model the gain is designed for and the covariances in force.
pub(crate) struct GainSession {
    model: EstimatorModel,
    noise: NoiseCovariances,
    input: Input<GainSlot>,
    revision: u64,
}

/// The retune channel for a configured filter of `model` whose gain (`gain`, row-major) was
/// designed for `noise`.
pub(crate) fn channel(
    model: EstimatorModel,
    noise: NoiseCovariances,
    gain: Vec<f64>,
) -> (GainSession, Output<GainSlot>) {
    let (input, output) = triple_buffer::triple_buffer(&GainSlot { revision: 0, gain });
    (
        GainSession {
            model,
            noise,
            input,
            revision: 0,
        },
        output,
    )
}

impl GainSession {
    /// Sets noise parameter `name` to `value` (checked as at configure), designs the new
    /// gain and publishes it. On `Err` nothing changed.
    pub(crate) fn retune(&mut self, name: &str, value: &[f64]) -> Result<(), ConfigError> {
        let noise = self.noise.with(name, value)?;
        let gain = row_major(&self.model.gain(&noise)?.gain);
        let slot = self.input.input_buffer_mut();
        slot.gain.copy_from_slice(&gain);
        self.revision += 1;
        slot.revision = self.revision;
        self.input.publish();
        self.noise = noise;
        Ok(())
    }

    /// The covariances in force (the configured ones before any retune).
    pub(crate) fn noise(&self) -> &NoiseCovariances {
        &self.noise
    }
}
