//! The in-process baseline the MPC is compared with: joint_trajectory_controller's law for
//! an `effort` command interface, per joint (its documentation's `gains` section),
//!
//! ```text
//! u = k_ff q̇_d + τ_d + k_p e + k_i Σ e T + k_d (q̇_d − q̇),   e = q_d − q
//! ```
//!
//! with the error at the cycle's time `t` and the feed-forward terms from the trajectory
//! sampled at `t + T` (JTC's "command for the next cycle"), the integral clamped at `±i_clamp`
//! (control_toolbox's PID, legacy anti-windup), `k_ff = 0` (JTC's default), and `τ_d` the
//! trajectory's effort: none ([`FeedForward::None`], JTC with a planner that sends no
//! efforts), the URDF's gravity torques `g(q_d)` ([`FeedForward::Gravity`]) or its inverse
//! dynamics `M(q_d) q̈_d + C(q_d, q̇_d) q̇_d + g(q_d) + D q̇_d`
//! ([`FeedForward::InverseDynamics`]), evaluated at every cycle's sample — at least as good
//! as JTC's linear interpolation of efforts given at the waypoints. The command is cut at the
//! URDF effort limit by the plant, the same drive limit the MPC's input bounds hold.
//!
//! JTC's documentation gives the law, not gains. [`pid_gains`] places the closed loop of
//! each joint's inertia `m_j = M_jj(q₀)` at a triple pole `−ω` (`m s³ + k_d s² + k_p s + k_i
//! = m (s + ω)³`: `k_p = 3 m ω²`, `k_d = 3 m ω`, `k_i = m ω³`), the textbook choice for a
//! PID on a double integrator, with `ω = 2π ·` the bandwidth ([`BANDWIDTH_HZ`] by default)
//! and the integral clamped at the effort limit.
//!
//! This is the law running in the simulator's own loop, not ros2_controllers' controller
//! inside a controller manager.

use super::metrics::TrackingMetrics;
use super::plan::{PlannedTrajectories, Schedule};
use super::{start_positions, TrajectoryRunError};
use crate::hardware::SimulatedSystem;
use crate::record::RunLog;
use crate::scenario::Scenario;
use crate::sim::{hold_initial_effort, initial_plant, SimError};
use model_urdf::{DynamicsError, RigidBodyModel};
use nalgebra::DMatrix;
use std::f64::consts::TAU;
use std::time::{Duration, Instant};

/// The closed-loop bandwidth of [`pid_gains`] (Hz): a hundredth of a 1 kHz loop's rate
/// (`ω T = 0.06`). At 100 Hz (`ω T = 0.63`) the discrete loop is near its edge and its
/// commands chatter at the effort limit: take 3 Hz or less there.
pub const BANDWIDTH_HZ: f64 = 10.0;

/// The feed-forward effort `τ_d` the trajectory carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeedForward {
    /// None: the PID alone.
    None,
    /// The URDF's gravity torques at the desired positions.
    Gravity,
    /// The URDF's inverse dynamics at the desired positions, velocities, accelerations.
    InverseDynamics,
}

impl FeedForward {
    /// A short name for tables (`PID`, `PID + gravity FF`, `PID + inverse-dynamics FF`).
    pub fn label(self) -> &'static str {
        match self {
            FeedForward::None => "PID",
            FeedForward::Gravity => "PID + gravity FF",
            FeedForward::InverseDynamics => "PID + inverse-dynamics FF",
        }
    }
}

/// One joint's PID gains, as JTC's `gains.<joint>` (`ff_velocity_scale` 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// `p` (N·m/rad).
    pub p: f64,
    /// `i` (N·m/(rad·s)).
    pub i: f64,
    /// `d` (N·m·s/rad).
    pub d: f64,
    /// `i_clamp` (N·m): the integral term stays within `±i_clamp`.
    pub i_clamp: f64,
}

/// The gains of the [module docs](self) for every joint of `model` at `q0`, with the integral
/// clamped at each joint's effort limit (`effort_limits`; a joint past its end: unclamped).
/// Refuses a `q0` the mass matrix refuses (wrong length, not finite). Allocates, one mass
/// matrix.
pub fn pid_gains(
    model: &RigidBodyModel,
    q0: &[f64],
    effort_limits: &[f64],
    bandwidth_hz: f64,
) -> Result<Vec<PidGains>, DynamicsError> {
    let n = model.dof();
    let mut ws = model.workspace();
    let mut m = DMatrix::zeros(n, n);
    model.mass_matrix(&mut ws, q0, &mut m)?;
    let w = TAU * bandwidth_hz;
    Ok((0..n)
        .map(|j| {
            let mj = m[(j, j)];
            PidGains {
                p: 3.0 * mj * w * w,
                i: mj * w * w * w,
                d: 3.0 * mj * w,
                i_clamp: effort_limits.get(j).copied().unwrap_or(f64::INFINITY),
            }
        })
        .collect())
}

/// The per-joint PID of the [module docs](self), with its feed-forward; buffers allocated at
/// construction, [`command`](Self::command) allocates nothing.
pub struct JointPid {
    gains: Vec<PidGains>,
    feed_forward: FeedForward,
    model: RigidBodyModel,
    ws: model_urdf::DynamicsWorkspace,
    integral: Vec<f64>,
    q_d: Vec<f64>,
    v_d: Vec<f64>,
    a_d: Vec<f64>,
    tau: Vec<f64>,
}

impl JointPid {
    /// A PID per joint of `model` with `gains` (one per joint), the integrals at zero.
    /// Allocates (setup time).
    pub fn new(model: RigidBodyModel, gains: Vec<PidGains>, feed_forward: FeedForward) -> Self {
        let n = model.dof();
        Self {
            ws: model.workspace(),
            model,
            gains,
            feed_forward,
            integral: vec![0.0; n],
            q_d: vec![0.0; n],
            v_d: vec![0.0; n],
            a_d: vec![0.0; n],
            tau: vec![0.0; n],
        }
    }

    /// The effort command at `t` for the measured state `x` (`[q₁, q̇₁, …]`) into `out`:
    /// the error against `schedule` at `t`, the feed-forward from its sample at `t + period`;
    /// the integrals advance by one `period`. Refuses what the URDF's gravity or inverse
    /// dynamics refuse. No allocation; panics if `x`, `out` or `schedule` has fewer joints
    /// than the gains.
    pub fn command(
        &mut self,
        schedule: &Schedule,
        t: f64,
        period: f64,
        x: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.gains.len();
        for j in 0..n {
            let next = schedule.sample(t + period, j);
            (self.q_d[j], self.v_d[j], self.a_d[j]) = (next.q, next.v, next.a);
        }
        match self.feed_forward {
            FeedForward::None => self.tau.fill(0.0),
            FeedForward::Gravity => {
                self.model
                    .gravity_torques(&mut self.ws, &self.q_d, &mut self.tau)?
            }
            FeedForward::InverseDynamics => self.model.inverse_dynamics(
                &mut self.ws,
                &self.q_d,
                &self.v_d,
                &self.a_d,
                &mut self.tau,
            )?,
        }
        for j in 0..n {
            let g = self.gains[j];
            let now = schedule.sample(t, j);
            let (e, e_dot) = (now.q - x[2 * j], now.v - x[2 * j + 1]);
            self.integral[j] = (self.integral[j] + g.i * period * e).clamp(-g.i_clamp, g.i_clamp);
            out[j] = self.tau[j] + g.p * e + self.integral[j] + g.d * e_dot;
        }
        Ok(())
    }
}

/// Runs the baseline `pid` on the scenario's plant (the same URDF plant with `sim.plant`'s
/// differences, sensors, drive limits, physics rate, initial effort and rate as the MPC's
/// run; no external disturbance) following `planned`, with the cancel holding the positions
/// measured then; returns its figures, named `name`. Refuses a plant that cannot be built or
/// stepped and a PID whose dynamics fail ([`TrajectoryRunError::Sim`]). Cost: one simulation
/// of the scenario's `sim.duration` at its update rate; allocates its recording up front.
pub fn run_baseline(
    name: &str,
    scenario: &Scenario,
    planned: &PlannedTrajectories,
    mut pid: JointPid,
) -> Result<TrackingMetrics, TrajectoryRunError> {
    let mut schedule = Schedule::new(planned, &start_positions(scenario));
    let robot = scenario.robot.model.clone();
    let mut hw =
        SimulatedSystem::new(initial_plant(robot, scenario)?).with_sensors(&scenario.sim.sensors);
    hold_initial_effort(&mut hw, scenario)?;
    let joints = hw.joint_names();
    let (n, nx) = (joints.len(), scenario.config.nx());
    let cycles = scenario.cycles() as usize;
    let mut log = RunLog::with_capacity(joints, nx, 0, nx, cycles);
    let period_ns = scenario.period_ns();
    let period = period_ns as f64 * 1e-9;
    let steps = scenario.physics_steps_per_cycle();
    let (mut command, mut desired) = (vec![0.0; n], vec![0.0; nx]);
    let mut times = Vec::with_capacity(cycles);
    let mut cancelled = false;
    let dynamics = |e: DynamicsError| SimError::Plant(crate::plant::PlantError::Dynamics(e));
    for k in 0..cycles as u64 {
        let t_ns = k * period_ns;
        let t = t_ns as f64 * 1e-9;
        let now = Duration::from_nanos(t_ns);
        if !cancelled && planned.cancel_at.is_some_and(|c| now >= c) {
            schedule.cancel(t, hw.plant().position());
            cancelled = true;
        }
        let _ = hw.read(now, Duration::from_nanos(period_ns));
        let started = Instant::now();
        pid.command(&schedule, t, period, hw.state_values(), &mut command)
            .map_err(dynamics)?;
        times.push(started.elapsed().as_secs_f64());
        hw.command_values_mut().copy_from_slice(&command);
        let _ = hw.write(now, Duration::from_nanos(period_ns));
        schedule.state(t, &mut desired);
        let plant = hw.plant();
        log.push(
            t_ns,
            &[],
            &desired,
            plant.position(),
            plant.velocity(),
            plant.effort(),
        );
        for _ in 0..steps {
            hw.advance().map_err(SimError::from)?;
        }
    }
    let cuts = hw.plant().saturations();
    Ok(TrackingMetrics::of(
        name, scenario, &schedule, &log, cuts, times,
    ))
}
