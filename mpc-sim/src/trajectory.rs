//! The `trajectory` scenario on any URDF arm: planner-like joint trajectories handed to the
//! MPC controller as a planner hands them to joint_trajectory_controller — several waypoints
//! with velocities and accelerations (quintic splines), replaced once mid-way by a new
//! trajectory, then cancelled near the end — and the same samples followed by PID
//! baselines on the same plant, for the comparison.
//!
//! ```text
//! t = 0        the first trajectory (start time 0 = now) from rest at q₀
//! t_r − lead   the replacement is sent, stamped t_r: it replaces the rest of the first from t_r
//! t_c          cancel (optional): hold the positions measured then, at rest
//! end + settle the run ends
//! ```
//!
//! The waypoints, their timing and derivatives come from the arm's limits and start pose
//! ([`plan`](mod@plan) says how). The loop is the simulator's ([`Simulation`]: the URDF plant
//! by RK4, the simulated ros2_control hardware, the controller manager) with the scenario as its
//! [`CycleHook`], the controller the scenario's, fed through
//! `MpcController::trajectory_handle()` instead of a reference; the scenario's sine
//! reference is not used. Each cycle records the desired state the controller published in
//! its feedback (the trajectory sampled at the cycle's time) as the reference message, and
//! the plant's state as the joint state, so the bag ([`crate::record`]) holds desired and
//! actual at the same instant; [`metrics`] measures a run against the [`plan::Schedule`], the
//! trajectory sampled independently of the controller.
//!
//! ```no_run
//! use mpc_sim::arm::load;
//! use mpc_sim::scenario::{Overrides, Scenario};
//! use mpc_sim::settings::PredictionModel;
//! use mpc_sim::trajectory::{TrajectoryRun, TrajectorySettings};
//! let robot = load("ur5_robot.urdf".as_ref(), &Default::default()).unwrap().shared();
//! let over = Overrides {
//!     rate: Some(1000.0),
//!     prediction_model: Some(PredictionModel::AlongPlan),
//!     ..Default::default()
//! };
//! let scenario = Scenario::defaults(&robot, "trajectory", &over).unwrap();
//! let mut run = TrajectoryRun::new(scenario, &TrajectorySettings::default()).unwrap();
//! let summary = run.run().unwrap();
//! println!("{:?}, RMS {} rad", run.outcome(), run.metrics().position_rms);
//! # let _ = summary;
//! ```

pub mod baseline;
pub mod metrics;
pub mod plan;

use crate::attachments::{Attachments, CycleHook};
use crate::manager::ControllerManager;
use crate::record::RunLog;
use crate::scenario::Scenario;
use crate::sim::{RunSummary, SimError, Simulation};
use metrics::TrackingMetrics;
use mpc_controller::trajectory::{
    JointTolerance, JointTrajectory, TrajectoryHandle, TrajectoryId, TrajectoryOutcome,
    TrajectoryTolerances,
};
use mpc_controller::{MpcController, ReferenceWriter};
use plan::{PlanError, PlannedTrajectories, Schedule};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

/// The settings of a `trajectory` run (the waypoints' derivation is in [`plan`](mod@plan)).
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectorySettings {
    /// Waypoints of each trajectory (≥ 1).
    pub waypoints: usize,
    /// The fraction of the arm's default amplitude ([`crate::arm::amplitudes_around`]) the
    /// waypoints span, in (0, 1] (an arm whose drives cannot hold it 0.3 rad away from its
    /// start, as the RRBot upright, takes less).
    pub amplitude_scale: f64,
    /// The fraction of each joint's URDF velocity limit a segment's rest-to-rest peak
    /// speed may reach, in (0, 1].
    pub velocity_scale: f64,
    /// The shortest segment (s).
    pub min_segment: f64,
    /// When the replacement starts, as a fraction of the first trajectory's duration, in (0, 1).
    pub replace_fraction: f64,
    /// How long before its start the replacement is sent (s).
    pub replace_lead: f64,
    /// When the cancel is sent, as a fraction of the replacement's duration, in (0, 1);
    /// `None`: no cancel (the replacement runs to its end and its outcome is decided by the
    /// goal tolerance).
    pub cancel_fraction: Option<f64>,
    /// Simulated time after the replacement's last point (s).
    pub settle: f64,
    /// The goal tolerance on every joint's position (rad or m; 0 or −1: none, as in
    /// `control_msgs/JointTolerance`; another negative value is refused when the run is
    /// planned, naming the field).
    pub goal_position_tolerance: f64,
    /// The goal tolerance on every joint's velocity (rad/s or m/s; 0: none, as for the
    /// position).
    pub goal_velocity_tolerance: f64,
    /// How long after the last point the goal tolerance may still be outside (s; 0 = no
    /// limit; in [0, 86400], refused otherwise when the run is planned).
    pub goal_time: f64,
}

impl Default for TrajectorySettings {
    fn default() -> Self {
        Self {
            waypoints: 4,
            amplitude_scale: 1.0,
            velocity_scale: 0.5,
            min_segment: 0.5,
            replace_fraction: 0.5,
            replace_lead: 0.1,
            cancel_fraction: Some(0.8),
            settle: 0.5,
            goal_position_tolerance: 0.005,
            goal_velocity_tolerance: 0.05,
            goal_time: 0.5,
        }
    }
}

/// Why a `trajectory` run could not be built or run.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryRunError {
    /// The plan's settings or start.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The simulation (controller, plant, hardware), or the controller refusing a
    /// trajectory or the cancel ([`SimError::Trajectory`]).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The scenario's run would be longer than one run may record.
    #[error("the trajectories last {seconds:.1} s: {cycles} cycles at {rate} Hz are more than one run records ({max:.0})")]
    TooLong {
        /// Seconds of the whole run.
        seconds: f64,
        /// Cycles.
        cycles: u64,
        /// The update rate.
        rate: f64,
        /// The limit.
        max: f64,
    },
}

/// The start positions `q₀` of a scenario (its `sim.initial_state`'s positions). Allocates.
pub fn start_positions(scenario: &Scenario) -> Vec<f64> {
    scenario
        .sim
        .initial_state
        .iter()
        .step_by(2)
        .copied()
        .collect()
}

/// The goal tolerances of `settings` on every joint of `names` (no path tolerances).
/// Allocates; no panic (a negative or NaN `goal_time` counts as 0, one too long for a
/// [`Duration`] as the longest; the plan refuses both, naming it).
pub fn goal_tolerances(names: &[String], settings: &TrajectorySettings) -> TrajectoryTolerances {
    TrajectoryTolerances {
        path: Vec::new(),
        goal: names
            .iter()
            .map(|name| JointTolerance {
                name: name.clone(),
                position: settings.goal_position_tolerance,
                velocity: settings.goal_velocity_tolerance,
                acceleration: 0.0,
            })
            .collect(),
        goal_time: Duration::try_from_secs_f64(settings.goal_time.max(0.0))
            .unwrap_or(Duration::MAX),
    }
}

/// The scenario's plan and its run length: the scenario with `sim.duration` set to the
/// replacement's end plus [`TrajectorySettings::settle`]. Refuses a start not at rest
/// ([`PlanError::NotAtRest`]), settings out of range ([`PlanError::Setting`], naming the
/// field) and a run of more than [`MAX_CYCLES`](crate::scenario::MAX_CYCLES) cycles
/// ([`TrajectoryRunError::TooLong`]). Allocates the two trajectories.
pub fn planned_scenario(
    mut scenario: Scenario,
    settings: &TrajectorySettings,
) -> Result<(Scenario, PlannedTrajectories), TrajectoryRunError> {
    let velocities = scenario.sim.initial_state.iter().skip(1).step_by(2);
    if let Some((joint, &velocity)) = velocities.enumerate().find(|(_, v)| **v != 0.0) {
        return Err(PlanError::NotAtRest { joint, velocity }.into());
    }
    let chain = scenario.robot.model.chain();
    let planned = plan::plan(chain, &start_positions(&scenario), settings)?;
    if !(settings.settle.is_finite() && settings.settle >= 0.0) {
        return Err(PlanError::Setting {
            field: "settle",
            message: format!(
                "must be a finite number of seconds ≥ 0, got {}",
                settings.settle
            ),
        }
        .into());
    }
    let seconds = planned.end.as_secs_f64() + settings.settle;
    let cycles = (seconds * scenario.update_rate).round();
    if cycles > crate::scenario::MAX_CYCLES {
        return Err(TrajectoryRunError::TooLong {
            seconds,
            cycles: cycles as u64,
            rate: scenario.update_rate,
            max: crate::scenario::MAX_CYCLES,
        });
    }
    scenario.sim.duration = seconds;
    Ok((scenario, planned))
}

/// What the hook hands the run: outcomes, the cancel, the compute times.
#[derive(Debug)]
struct Shared {
    outcomes: (Option<TrajectoryOutcome>, Option<TrajectoryOutcome>),
    /// The cancel's time (s), once sent and not yet taken into the run's schedule.
    cancel: Option<f64>,
    /// The positions measured at the cancel.
    hold: Vec<f64>,
    /// The controller's compute time of the cycles not yet taken by the run (s).
    update_times: Vec<f64>,
}

/// Locks `shared`, whose holder cannot leave it broken (it only copies values in).
fn lock(shared: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    shared.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The scenario in the loop ([`CycleHook`]): before an update the writes due at the cycle's
/// time — the first trajectory, the replacement, the cancel — on the loop's thread, as a
/// planner's (they validate and copy there, as an action server's thread would); after it
/// the desired state the controller published (the reference recorded) and its outcomes.
struct TrajectoryHook {
    /// The controller's handle (from [`CycleHook::attach`]).
    handle: Option<TrajectoryHandle>,
    planned: PlannedTrajectories,
    tolerances: TrajectoryTolerances,
    ids: (Option<TrajectoryId>, Option<TrajectoryId>),
    cancelled: bool,
    /// The cancel sent before this cycle's update (its time, s), for its hold positions.
    cancel_sent: Option<f64>,
    /// When the writes of this cycle were done: the update's wall time without a report.
    written: Instant,
    desired: Vec<f64>,
    shared: Arc<Mutex<Shared>>,
}

impl TrajectoryHook {
    /// The writes due at `t`.
    fn send(&mut self, handle: &TrajectoryHandle, t: Duration) -> Result<(), SimError> {
        let refused = |what| move |error| SimError::Trajectory { what, error };
        if self.ids.0.is_none() {
            let id = handle
                .set_trajectory_with_tolerances(&self.planned.first, &self.tolerances)
                .map_err(refused("the first trajectory"))?;
            self.ids.0 = Some(id);
        }
        if self.ids.1.is_none() && t >= self.planned.send_replacement_at {
            let id = handle
                .set_trajectory_with_tolerances(&self.planned.replacement, &self.tolerances)
                .map_err(refused("the replacement"))?;
            self.ids.1 = Some(id);
        }
        if !self.cancelled && self.planned.cancel_at.is_some_and(|c| t >= c) {
            handle.cancel().map_err(refused("the cancel"))?;
            self.cancel_sent = Some(t.as_secs_f64());
            self.cancelled = true;
        }
        Ok(())
    }
}

impl CycleHook for TrajectoryHook {
    fn attach(&mut self, controller: &MpcController) -> Result<(), SimError> {
        self.handle = Some(controller.trajectory_handle());
        Ok(())
    }

    fn reference_len(&self) -> usize {
        self.desired.len()
    }

    fn before_update(&mut self, t: f64, _: f64, _: &ReferenceWriter) -> Result<(), SimError> {
        // The loop's clock is whole nanoseconds (`t` is `k·T` of them, in seconds).
        let t = Duration::from_nanos((t * 1e9).round() as u64);
        if let Some(handle) = self.handle.take() {
            let sent = self.send(&handle, t);
            self.handle = Some(handle);
            sent?;
        }
        self.written = Instant::now();
        Ok(())
    }

    fn after_update(&mut self, manager: &ControllerManager) {
        let wall = self.written.elapsed();
        let report = manager.controller().last_cycle();
        let mut shared = lock(&self.shared);
        let shared = &mut *shared;
        let time = report.map_or(wall, |r| r.compute_time);
        shared.update_times.push(time.as_secs_f64());
        if let Some(t) = self.cancel_sent.take() {
            shared.cancel = Some(t);
            let measured = manager.hardware().plant().position();
            for (h, q) in shared.hold.iter_mut().zip(measured) {
                *h = *q;
            }
        }
        let (desired, ids, outcomes) = (&mut self.desired, self.ids, &mut shared.outcomes);
        let Some(handle) = self.handle.as_ref() else {
            return;
        };
        handle.with_feedback(|f| {
            for j in 0..desired.len() / 2 {
                desired[2 * j] = f.desired_positions[j];
                desired[2 * j + 1] = f.desired_velocities[j];
            }
            if let Some((id, outcome)) = f.last_outcome {
                if Some(id) == ids.0 {
                    outcomes.0 = Some(outcome);
                } else if Some(id) == ids.1 {
                    outcomes.1 = Some(outcome);
                }
            }
        });
    }

    fn reference(&self) -> &[f64] {
        &self.desired
    }
}

/// The MPC's closed loop of the `trajectory` scenario (see the [module docs](self)): the
/// simulator's loop ([`Simulation::with_attachments`]) with the scenario as its hook.
pub struct TrajectoryRun {
    sim: Simulation,
    planned: PlannedTrajectories,
    schedule: Schedule,
    shared: Arc<Mutex<Shared>>,
    outcomes: (Option<TrajectoryOutcome>, Option<TrajectoryOutcome>),
    /// The controller's compute time of every cycle (s).
    update_times: Vec<f64>,
}

impl std::fmt::Debug for TrajectoryRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TrajectoryRun")
            .field("sim", &self.sim)
            .finish_non_exhaustive()
    }
}

impl TrajectoryRun {
    /// Plans the trajectories for the scenario's arm and start, builds the simulator's loop
    /// with the scenario's controller (configured, activated) on its plant, and sizes every
    /// buffer for the run (allocates them all now: the cycles between and after the two
    /// trajectory writes allocate nothing, mpc-sim's `tests/alloc_free.rs`). Refuses what
    /// [`planned_scenario`] refuses and what [`Simulation::with_attachments`] refuses; panics
    /// as [`goal_tolerances`].
    pub fn new(
        scenario: Scenario,
        settings: &TrajectorySettings,
    ) -> Result<Self, TrajectoryRunError> {
        let (scenario, planned) = planned_scenario(scenario, settings)?;
        let q0 = start_positions(&scenario);
        let cycles = scenario.cycles() as usize;
        let shared = Arc::new(Mutex::new(Shared {
            outcomes: (None, None),
            cancel: None,
            hold: vec![0.0; q0.len()],
            update_times: Vec::with_capacity(cycles),
        }));
        let hook = TrajectoryHook {
            handle: None,
            planned: planned.clone(),
            tolerances: goal_tolerances(&scenario.config.joints, settings),
            ids: (None, None),
            cancelled: false,
            cancel_sent: None,
            written: Instant::now(),
            desired: vec![0.0; scenario.config.nx()],
            shared: shared.clone(),
        };
        let attachments = Attachments {
            stage_terms: None,
            hook: Some(Box::new(hook)),
        };
        Ok(Self {
            sim: Simulation::with_attachments(scenario, attachments)?,
            schedule: Schedule::new(&planned, &q0),
            planned,
            shared,
            outcomes: (None, None),
            update_times: Vec::with_capacity(cycles),
        })
    }

    /// The scenario (its `sim.duration` the planned run's).
    pub fn scenario(&self) -> &Scenario {
        self.sim.scenario()
    }

    /// The planned trajectories.
    pub fn planned(&self) -> &PlannedTrajectories {
        &self.planned
    }

    /// What is desired when (with the cancel, once sent, at the positions measured then).
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// The recorded cycles: the reference message is the desired state of the controller's
    /// feedback.
    pub fn log(&self) -> &RunLog {
        self.sim.log()
    }

    /// The controller manager (hardware and controller).
    pub fn manager(&self) -> &ControllerManager {
        self.sim.manager()
    }

    /// True when every cycle has been stepped.
    pub fn finished(&self) -> bool {
        self.sim.finished()
    }

    /// How the first trajectory and the replacement ended (as the controller's feedback
    /// said; `None`: not yet).
    pub fn outcomes(&self) -> (Option<TrajectoryOutcome>, Option<TrajectoryOutcome>) {
        self.outcomes
    }

    /// How the replacement ended (`None`: not yet).
    pub fn outcome(&self) -> Option<TrajectoryOutcome> {
        self.outcomes.1
    }

    /// The controller's compute time of every cycle so far (s).
    pub fn update_times(&self) -> &[f64] {
        &self.update_times
    }

    /// The run so far measured against the schedule ([`TrackingMetrics::of`]). Allocates (a
    /// copy of the compute times), `O(cycles · joints)`.
    pub fn metrics(&self) -> TrackingMetrics {
        let cuts = self.manager().hardware().plant().saturations();
        let times = self.update_times.clone();
        TrackingMetrics::of(
            "MPC",
            self.scenario(),
            &self.schedule,
            self.log(),
            cuts,
            times,
        )
    }

    /// The loop's counters so far ([`Simulation::summary`]), the aligned RMS against the
    /// schedule ([`metrics`](Self::metrics)'s `position_rms`). `O(cycles · joints)`.
    pub fn summary(&self) -> RunSummary {
        let mut s = self.sim.summary();
        s.aligned_position_rms = self.metrics().position_rms;
        s
    }

    /// One cycle of the loop ([`Simulation::step`], the scenario's writes before the
    /// update). Fails on a write the controller refuses or a physics error. Allocates
    /// nothing but the writes of the two trajectories.
    pub fn step(&mut self) -> Result<(), TrajectoryRunError> {
        self.sim.step()?;
        self.take_shared();
        Ok(())
    }

    /// Runs every remaining cycle (as fast as it can: [`Simulation::run`]) and returns the
    /// counters (their `wall_time` this call's loop). Fails as [`step`](Self::step) does, at
    /// the first failing cycle (what the hook noted up to it is kept). Cost: the rest of one
    /// simulation of the planned run at the scenario's update rate.
    pub fn run(&mut self) -> Result<RunSummary, TrajectoryRunError> {
        let ran = self.sim.run(false, None);
        self.take_shared();
        ran?;
        Ok(self.summary())
    }

    /// Takes what the hook noted since the last call: outcomes, the cancel into the schedule,
    /// the compute times. No allocation (the buffers are sized for the run).
    fn take_shared(&mut self) {
        let mut shared = lock(&self.shared);
        self.outcomes = shared.outcomes;
        if let Some(t) = shared.cancel.take() {
            self.schedule.cancel(t, &shared.hold);
        }
        self.update_times.append(&mut shared.update_times);
    }
}

/// One line about `t`: its points, its last point's time and its start time. Allocates.
pub fn describe(t: &JointTrajectory) -> String {
    let end = t
        .points
        .last()
        .map_or(0.0, |p| p.time_from_start.as_secs_f64());
    format!(
        "{} points over {end:.2} s from {:.2} s",
        t.points.len(),
        t.start_time.as_secs_f64()
    )
}

/// The comparison in one run: the MPC ([`TrajectoryRun`]) and the three baselines
/// ([`baseline`]: PID, PID + gravity, PID + inverse dynamics, gains [`baseline::pid_gains`]
/// at `bandwidth_hz`) each following the same planned trajectories on the same plant, in
/// that order. Returns the MPC's run (for its bag) and the four [`TrackingMetrics`], the
/// MPC's first. Refuses what [`TrajectoryRun::new`] and [`TrajectoryRun::run`] refuse, an
/// arm without effort limits, and gains or baseline runs whose dynamics fail
/// ([`SimError::Plant`]). Cost: four simulations of the planned run (the MPC's, then each
/// baseline's, [`baseline::run_baseline`]).
pub fn compare(
    scenario: Scenario,
    settings: &TrajectorySettings,
    bandwidth_hz: f64,
) -> Result<(TrajectoryRun, Vec<TrackingMetrics>), TrajectoryRunError> {
    use baseline::{pid_gains, run_baseline, FeedForward, JointPid};
    let mut mpc = TrajectoryRun::new(scenario, settings)?;
    mpc.run()?;
    let scenario = mpc.scenario().clone();
    let model = &scenario.robot.model;
    let limits = model.chain().effort_limits().map_err(SimError::from)?;
    let gains = pid_gains(model, &start_positions(&scenario), &limits, bandwidth_hz)
        .map_err(|e| SimError::Plant(crate::plant::PlantError::Dynamics(e)))?;
    let mut all = vec![mpc.metrics()];
    for ff in [
        FeedForward::None,
        FeedForward::Gravity,
        FeedForward::InverseDynamics,
    ] {
        let pid = JointPid::new(model.clone(), gains.clone(), ff);
        all.push(run_baseline(ff.label(), &scenario, mpc.planned(), pid)?);
    }
    Ok((mpc, all))
}
