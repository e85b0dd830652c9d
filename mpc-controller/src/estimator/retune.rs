//! Retuning the filter's noise covariances while configured: the gain is recomputed on the
//! caller's thread and handed to `update()` through a retune slot, as new weights are.

use super::{row_major, EstimatorModel};
use crate::retune_slot::{retune_slot, RetuneReader, RetuneWriter};
use mpc_config::estimator::NoiseCovariances;
use mpc_traits::ConfigError;

/// The non-real-time end: the model the gain is designed for and the covariances in force.
pub(crate) struct GainSession {
    model: EstimatorModel,
    noise: NoiseCovariances,
    /// The gain, row-major `(nx + n_d) × nx`.
    gain: RetuneWriter<Vec<f64>>,
}

/// The retune channel for a configured filter of `model` whose gain (`gain`, row-major) was
/// designed for `noise`.
pub(crate) fn channel(
    model: EstimatorModel,
    noise: NoiseCovariances,
    gain: Vec<f64>,
) -> (GainSession, RetuneReader<Vec<f64>>) {
    let (gain, reader) = retune_slot(gain);
    (GainSession { model, noise, gain }, reader)
}

impl GainSession {
    /// Sets noise parameter `name` to `value` (checked as at configure), designs the new
    /// gain and publishes it. On `Err` nothing changed.
    pub(crate) fn retune(&mut self, name: &str, value: &[f64]) -> Result<(), ConfigError> {
        let noise = self.noise.with(name, value)?;
        let gain = row_major(&self.model.gain(&noise)?.gain);
        self.gain.publish_with(|slot| {
            slot.copy_from_slice(&gain);
            Ok::<_, ConfigError>(())
        })?;
        self.noise = noise;
        Ok(())
    }

    /// The covariances in force (the configured ones before any retune).
    pub(crate) fn noise(&self) -> &NoiseCovariances {
        &self.noise
    }
}
