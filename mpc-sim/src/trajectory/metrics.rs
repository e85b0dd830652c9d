//! How well a run followed its trajectory: measured at each cycle's start against the
//! [`Schedule`] (the trajectory sampled at the same instant), the same way for the MPC and
//! for the baselines.

use super::plan::Schedule;
use crate::record::RunLog;
use crate::scenario::Scenario;

/// The figures of one controller's run of the `trajectory` scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingMetrics {
    /// Which controller.
    pub controller: String,
    /// Cycles measured.
    pub cycles: usize,
    /// RMS over every cycle and joint of `q_d(t) − q(t)` (rad or m).
    pub position_rms: f64,
    /// The largest `|q_d(t) − q(t)|` of any cycle and joint (rad or m).
    pub peak_error: f64,
    /// The largest `|q_d − q|` of any joint at the last cycle.
    pub final_error: f64,
    /// The largest `|q̇_d − q̇|` of any joint at the last cycle.
    pub final_velocity_error: f64,
    /// RMS over every cycle and joint of the effort the drives applied (N·m or N).
    pub effort_rms: f64,
    /// Commands (per joint and cycle) beyond the drive's effort limit, cut by the plant.
    pub effort_limit_cuts: u64,
    /// Cycles × joints whose speed exceeded the URDF velocity limit.
    pub velocity_violations: u64,
    /// Cycles × joints outside the URDF position limits.
    pub position_violations: u64,
    /// The controller's compute time of every cycle (s), for its median and tail.
    pub update_times: Vec<f64>,
}

impl TrackingMetrics {
    /// Measures the run `log` of `scenario` (its joints' URDF limits) against `schedule`.
    /// `effort_limit_cuts` is the plant's count; `update_times` the controller's compute
    /// times (kept). No allocation beyond the name, `O(cycles · joints)`; panics if `log` or
    /// `schedule` has fewer joints than the scenario's arm.
    pub fn of(
        controller: &str,
        scenario: &Scenario,
        schedule: &Schedule,
        log: &RunLog,
        effort_limit_cuts: u64,
        update_times: Vec<f64>,
    ) -> Self {
        let joints = &scenario.robot.model.chain().joints;
        let n = joints.len();
        let mut m = Self {
            controller: controller.to_string(),
            cycles: log.len(),
            position_rms: 0.0,
            peak_error: 0.0,
            final_error: 0.0,
            final_velocity_error: 0.0,
            effort_rms: 0.0,
            effort_limit_cuts,
            velocity_violations: 0,
            position_violations: 0,
            update_times,
        };
        let (mut sq, mut se) = (0.0, 0.0);
        for (k, &t_ns) in log.times_ns().iter().enumerate() {
            let t = t_ns as f64 * 1e-9;
            let (q, v, effort) = log.joint_state(k);
            for j in 0..n {
                let d = schedule.sample(t, j);
                let e = d.q - q[j];
                sq += e * e;
                se += effort[j] * effort[j];
                m.peak_error = m.peak_error.max(e.abs());
                if k + 1 == log.len() {
                    m.final_error = m.final_error.max(e.abs());
                    m.final_velocity_error = m.final_velocity_error.max((d.v - v[j]).abs());
                }
                let limits = &joints[j].limits;
                m.velocity_violations += limits.velocity.is_some_and(|l| v[j].abs() > l) as u64;
                let below = limits.lower.is_some_and(|l| q[j] < l);
                m.position_violations += (below || limits.upper.is_some_and(|u| q[j] > u)) as u64;
            }
        }
        let count = (log.len() * n).max(1) as f64;
        m.position_rms = (sq / count).sqrt();
        m.effort_rms = (se / count).sqrt();
        m
    }
}
