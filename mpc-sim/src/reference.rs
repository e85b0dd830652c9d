//! The reference the simulation sends to the controller: a sine per joint,
//!
//! ```text
//! q_ref,j(t)  = offset_j + A_j sin(2π f t)
//! q̇_ref,j(t) = A_j 2π f cos(2π f t)        (or 0, see ReferenceVelocity)
//! ```
//!
//! in the controller's interleaved state order `[q₁, q̇₁, q₂, q̇₂]`. Each cycle at time `t` it
//! is sent either as one setpoint (`nx` values, the sine at `t`) or as a preview over the
//! horizon (`N·nx` values, the sine at the prediction grid's times `t + t_k`, `k = 1..N`,
//! with `t₁ = T` (the control period) and `t_k = T + (k−1)·dt`: the times the predicted
//! states `x₁ … x_N` refer to, docs/formulation.md). At `T = dt` these are `t + k·dt`.

use crate::settings::{ReferenceSettings, ReferenceVelocity};
use std::f64::consts::TAU;

/// The sine generator and its preallocated message buffer.
#[derive(Debug, Clone)]
pub struct SineReference {
    settings: ReferenceSettings,
    /// Prediction step (s) between preview samples after the first.
    dt: f64,
    /// First interval of the grid (s): the control period `T`.
    first: f64,
    horizon: usize,
    buffer: Vec<f64>,
}

impl SineReference {
    /// A generator for `settings`, previewing `horizon` steps of `dt` when asked to (a loop
    /// running at `1/dt`; see [`on_grid`](Self::on_grid) otherwise). Allocates the message
    /// buffer.
    pub fn new(settings: ReferenceSettings, dt: f64, horizon: usize) -> Self {
        Self::on_grid(settings, dt, dt, horizon)
    }

    /// A generator whose preview samples the prediction grid of a loop with period `period`:
    /// `t + period`, then steps of `dt`. One joint per entry of `settings.amplitude`
    /// (`settings.offset` must have as many). Allocates the message buffer.
    pub fn on_grid(settings: ReferenceSettings, period: f64, dt: f64, horizon: usize) -> Self {
        let nx = 2 * settings.amplitude.len();
        let len = if settings.preview { nx * horizon } else { nx };
        Self {
            settings,
            dt,
            first: period,
            horizon,
            buffer: vec![0.0; len],
        }
    }

    /// States per step.
    pub fn nx(&self) -> usize {
        2 * self.settings.amplitude.len()
    }

    /// Length of each message: `nx` or `N·nx`.
    pub fn message_len(&self) -> usize {
        self.buffer.len()
    }

    /// The last message built by [`message`](Self::message).
    pub fn last_message(&self) -> &[f64] {
        &self.buffer
    }

    /// Writes the reference state at time `t` into `out` (`nx` values). No allocation;
    /// panics if `out` is shorter than `nx` or the offsets are fewer than the amplitudes.
    pub fn sample(&self, t: f64, out: &mut [f64]) {
        let s = &self.settings;
        let w = TAU * s.frequency;
        let (sin, cos) = (w * t).sin_cos();
        for j in 0..s.amplitude.len() {
            out[2 * j] = s.offset[j] + s.amplitude[j] * sin;
            out[2 * j + 1] = match s.velocity {
                ReferenceVelocity::Derivative => s.amplitude[j] * w * cos,
                ReferenceVelocity::Zero => 0.0,
            };
        }
    }

    /// The message for the cycle at time `t` (setpoint or preview), also kept as
    /// [`last_message`](Self::last_message). Allocates nothing; panics if the offsets are
    /// fewer than the amplitudes.
    pub fn message(&mut self, t: f64) -> &[f64] {
        let nx = self.nx();
        let mut buffer = std::mem::take(&mut self.buffer);
        if self.settings.preview {
            for k in 0..self.horizon {
                // t_{k+1} = T + k·dt; written as on the uniform grid when T = dt, so that
                // the samples are bit-identical to (k + 1)·dt there.
                let tk = if self.first == self.dt {
                    t + (k + 1) as f64 * self.dt
                } else {
                    t + self.first + k as f64 * self.dt
                };
                self.sample(tk, &mut buffer[k * nx..(k + 1) * nx]);
            }
        } else {
            self.sample(t, &mut buffer[..nx]);
        }
        self.buffer = buffer;
        &self.buffer
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(preview: bool) -> ReferenceSettings {
        ReferenceSettings {
            amplitude: vec![0.05, 0.1],
            frequency: 0.5,
            offset: vec![0.0, 0.2],
            velocity: ReferenceVelocity::Derivative,
            preview,
        }
    }

    #[test]
    fn setpoint_is_the_sine_now_and_preview_the_sine_ahead() {
        let mut r = SineReference::new(settings(false), 0.01, 20);
        assert_eq!(r.message_len(), 4);
        let m = r.message(0.5).to_vec(); // sin(π/2) = 1, cos = 0
        assert!((m[0] - 0.05).abs() < 1e-15 && m[1].abs() < 1e-12);
        assert!((m[2] - 0.3).abs() < 1e-15);
        let mut p = SineReference::new(settings(true), 0.01, 20);
        assert_eq!(p.message_len(), 80);
        let m = p.message(0.0).to_vec();
        let w = std::f64::consts::PI;
        for k in 0..20 {
            let t = (k + 1) as f64 * 0.01;
            assert!((m[4 * k] - 0.05 * (w * t).sin()).abs() < 1e-15);
            assert!((m[4 * k + 1] - 0.05 * w * (w * t).cos()).abs() < 1e-15);
        }
    }

    #[test]
    fn preview_on_a_fast_loop_samples_the_grid() {
        let mut p = SineReference::on_grid(settings(true), 0.001, 0.01, 20);
        let m = p.message(0.0).to_vec();
        let w = std::f64::consts::PI;
        for k in 0..20 {
            let t = 0.001 + k as f64 * 0.01;
            assert!((m[4 * k] - 0.05 * (w * t).sin()).abs() < 1e-15);
        }
    }
}
