//! The closed loop: plant, hardware component, controller manager, controller, reference and
//! recording, on one simulated clock.
//!
//! ```text
//! for each controller cycle k, t = k·T (T = 1 / update_rate):
//!     --realtime: sleep until the wall clock reaches start + k·T
//!     reference writer  ← sine at t (nx values), or at the grid times t + T + i·dt,
//!                         i = 0..N−1 (N·nx values); with a hook, the hook's writes instead
//!     hardware.read()   → controller.update(t, T) → hardware.write()   (controller manager)
//!     record diagnostics, reference, joint state at t
//!     T / h physics steps of the plant, h = 1 / physics_rate, effort held
//! ```
//!
//! Everything is built and allocated in [`Simulation::new`]; a cycle ([`Simulation::step`])
//! allocates nothing (a hook's own writes aside) and takes no lock another thread holds (the
//! reference writer's lock is taken on this same thread, so it is never contended — the
//! write is made here, not on a separate publisher thread, so that runs are reproducible
//! cycle for cycle).
//!
//! In `--realtime` mode each cycle is paced to the wall clock on an absolute schedule, so a
//! cycle that overruns its period is a real miss ([`RunSummary::loop_overruns`]), on top of
//! the controller's own deadline flag (its compute time against the period).

pub use crate::attachments::{Attachments, CycleHook};
pub use crate::error::SimError;
use crate::hardware::HardwareReturn;
use crate::hardware::SimulatedSystem;
use crate::manager::{ControllerManager, ManagerCycle};
use crate::plant::{Plant, PlantError};
use crate::prediction::{prediction_model, LinearizedModel};
use crate::record::RunLog;
use crate::reference::SineReference;
use crate::scenario::Scenario;
use crate::settings::{InitialEffort, PredictionModel};
use crate::urdf_check::check_config;
use model_urdf::validate::has_errors;
use model_urdf::{Finding, RigidBodyModel};
use mpc_config::config::MpcConfig;
use mpc_config::params::ParamValue;
use mpc_controller::{ControllerError, MpcController, ReferenceWriter};
use mpc_traits::terms::StageTerms;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Progress shared with a non-real-time thread (the progress bar): cycles done so far.
#[derive(Debug, Default)]
pub struct Progress {
    done: AtomicU64,
}

impl Progress {
    /// Cycles completed.
    pub fn cycles_done(&self) -> u64 {
        self.done.load(Ordering::Relaxed)
    }

    /// Sets the cycles completed (by the loop that runs them).
    pub fn set(&self, cycles: u64) {
        self.done.store(cycles, Ordering::Relaxed);
    }
}

/// Counters of one run, beyond the controller's own.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunSummary {
    /// Controller cycles run.
    pub cycles: u64,
    /// Cycles whose command was an optimal solution.
    pub optimal: u64,
    /// Cycles whose command was an approximate solution (flagged).
    pub approximate: u64,
    /// Cycles whose command was a fallback (hold flag).
    pub holds: u64,
    /// Cycles whose compute time exceeded the period (the controller's deadline flag).
    pub deadline_misses: u64,
    /// `update()` calls that returned an error.
    pub update_errors: u64,
    /// Hardware `read`/`write` calls that failed.
    pub hardware_errors: u64,
    /// Commands cut at the drive limit by the plant (counted per joint and write).
    pub saturations: u64,
    /// Arrivals of a joint at a joint stop (the URDF position limits).
    pub stop_hits: u64,
    /// `--realtime`: cycles whose work ended after the next cycle's scheduled start.
    pub loop_overruns: u64,
    /// `--realtime`: the largest delay between a cycle's scheduled and actual start.
    pub max_wake_latency: Duration,
    /// Wall-clock time of the loop.
    pub wall_time: Duration,
    /// Simulated time (s).
    pub sim_time: f64,
    /// Largest |q| reached by any joint (rad): did the arm fall?
    pub max_abs_position: f64,
    /// RMS over all cycles and joints of `q_ref(t) − q(t)`, reference and position at the
    /// same time `t`. (The diagnostics' tracking error, which mpc-report's RMS uses, compares
    /// the state with the *first reference of the horizon*: with a preview that is
    /// `q_ref(t + T)`, one control period ahead — the prediction grid's `t₁`.) NaN for a run
    /// with a [`CycleHook`], which has no sine reference to compare with.
    pub aligned_position_rms: f64,
    /// Largest change of the applied effort between two cycles divided by the period
    /// (N·m/s), over all joints: what the drive saw, to compare with `input_rate_*`.
    pub max_effort_rate: f64,
    /// Whether every recorded value is finite.
    pub all_finite: bool,
    /// Whether the loop was paced to the wall clock.
    pub realtime: bool,
}

impl RunSummary {
    /// Counts one manager cycle `mc` of `manager`: its command source (optimal,
    /// approximate, held — an update error whose cycle fell back counts as a hold too),
    /// deadline misses, update and hardware errors, and the largest joint position so far.
    /// No allocation.
    pub(crate) fn count_cycle(&mut self, mc: &ManagerCycle, manager: &ControllerManager) {
        self.cycles += 1;
        match &mc.controller {
            Ok(report) => {
                match report.source {
                    mpc_controller::CommandSource::Optimal => self.optimal += 1,
                    mpc_controller::CommandSource::Approximate => self.approximate += 1,
                    _ => self.holds += 1,
                }
                self.deadline_misses += report.deadline_missed as u64;
            }
            Err(_) => {
                self.update_errors += 1;
                if let Some(r) = manager.controller().last_cycle() {
                    self.holds += r.source.is_fallback() as u64;
                }
            }
        }
        self.hardware_errors +=
            (mc.read != HardwareReturn::Ok) as u64 + (mc.write != HardwareReturn::Ok) as u64;
        for q in manager.hardware().plant().position() {
            self.max_abs_position = self.max_abs_position.max(q.abs());
        }
    }
}

/// The whole closed loop of one scenario.
pub struct Simulation {
    scenario: Scenario,
    manager: ControllerManager,
    writer: ReferenceWriter,
    reference: SineReference,
    hook: Option<Box<dyn CycleHook>>,
    prediction: LinearizedModel,
    warnings: Vec<Finding>,
    log: RunLog,
    period: Duration,
    period_ns: u64,
    physics_steps: u64,
    /// The external torque of `sim.plant.disturbance` at the current cycle.
    external: Vec<f64>,
    cycle: u64,
    total_cycles: u64,
    summary: RunSummary,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("scenario", &self.scenario.name)
            .field("cycle", &self.cycle)
            .field("total_cycles", &self.total_cycles)
            .finish()
    }
}

fn controller_err(call: &'static str) -> impl FnOnce(ControllerError) -> SimError {
    move |error| SimError::Controller { call, error }
}

/// A scenario's controller, configured (not yet active), with what it was built from.
pub struct ConfiguredController {
    /// The controller: initialised, parameters set, prediction model given, expected period
    /// set to the scenario's control period, configured.
    pub controller: MpcController,
    /// The prediction model it was given.
    pub prediction: LinearizedModel,
    /// Warnings of the configuration check against the URDF (errors are refused).
    pub warnings: Vec<Finding>,
    /// The robot the plant is built from.
    pub robot: RigidBodyModel,
}

/// Builds the controller of a scenario as both the simulation and `rrbot live`'s controller
/// node run it: checks the configuration against the URDF, linearises the prediction model,
/// sets the parameters and the expected period, and configures. Refuses a configuration the
/// URDF check finds errors in ([`SimError::Validation`], every finding), a linearisation that
/// fails ([`SimError::Model`]) and any lifecycle call the controller refuses
/// ([`SimError::Controller`], naming the call). Allocates (setup time): one linearisation and
/// matrix exponential, and the controller's own buffers.
pub fn configured_controller(scenario: &Scenario) -> Result<ConfiguredController, SimError> {
    configured_controller_with(scenario, None)
}

/// [`configured_controller`] with a provider of the general terms' values, given to the
/// controller before it configures (`MpcController::set_stage_terms`: the scenario's
/// parameters fix the outputs' and rows' structure, the provider rewrites their values every
/// cycle; compose several with `mpc_traits::terms::StageTermsStack`). Refused as configure
/// refuses it (no general terms configured, a solver that cannot take new values).
pub fn configured_controller_with(
    scenario: &Scenario,
    stage_terms: Option<Box<dyn StageTerms>>,
) -> Result<ConfiguredController, SimError> {
    let robot = scenario.robot.model.clone();
    let config = &scenario.config;
    let warnings = check_config(robot.chain(), config);
    if has_errors(&warnings) {
        return Err(SimError::Validation { findings: warnings });
    }
    let mut controller = MpcController::new();
    controller.on_init().map_err(controller_err("on_init"))?;
    controller
        .set_parameters(scenario.parameters.clone())
        .map_err(controller_err("set_parameters"))?;
    let prediction = give_prediction_model(&mut controller, &robot, scenario, config)?;
    if let Some(provider) = stage_terms {
        controller
            .set_stage_terms(provider)
            .map_err(controller_err("set_stage_terms"))?;
    }
    controller
        .set_expected_period(Duration::from_nanos(scenario.period_ns()))
        .map_err(controller_err("set_expected_period"))?;
    controller
        .on_configure()
        .map_err(controller_err("on_configure"))?;
    Ok(ConfiguredController {
        controller,
        prediction,
        warnings,
        robot,
    })
}

/// Gives the controller (initialised, parameters set, not configured) its prediction model
/// for `sim.prediction_model.kind` — the one place the kind is wired — and returns the
/// linearisation at `linearize_at` (the whole model for `fixed`; for the time-varying kinds,
/// the configured model, which a `dare` terminal weight is computed for).
///
/// The time-varying kinds set the controller's `prediction_model` parameter and hand it the
/// URDF model's allocation-free linearizer (`model_urdf::UrdfLinearizer`), which
/// re-linearises and discretises every stage each cycle.
fn give_prediction_model(
    controller: &mut MpcController,
    robot: &RigidBodyModel,
    scenario: &Scenario,
    config: &MpcConfig,
) -> Result<LinearizedModel, SimError> {
    let settings = &scenario.sim.prediction_model;
    let prediction = prediction_model(robot, settings, config.dt)?;
    controller
        .set_model(Box::new(prediction.model.clone()))
        .map_err(controller_err("set_model"))?;
    if settings.kind != PredictionModel::Fixed {
        let name = ParamValue::String(settings.kind.name().to_string());
        controller
            .set_parameter("prediction_model", name)
            .map_err(controller_err("set_parameter"))?;
        controller
            .set_linearizer(Box::new(robot.linearizer()))
            .map_err(controller_err("set_linearizer"))?;
    }
    Ok(prediction)
}

/// The plant of a scenario at its initial state (`sim.initial_state`, interleaved
/// `[q₁, q̇₁, q₂, q̇₂]`), stepped at its physics rate: `robot` with `sim.plant`'s model
/// differences applied ([`PlantErrors::apply`](crate::realism::PlantErrors::apply)), zero
/// effort, no external torque yet. Refuses what [`Plant::new`] refuses and a model the
/// differences make invalid ([`SimError::Plant`]). Allocates (setup time).
pub fn initial_plant(robot: RigidBodyModel, scenario: &Scenario) -> Result<Plant, SimError> {
    // The plant's truth: the URDF's model with `sim.plant`'s differences (the controller's
    // prediction model was derived from the URDF's before).
    let robot = scenario
        .sim
        .plant
        .apply(&robot)
        .map_err(|e| SimError::Plant(PlantError::Dynamics(e)))?;
    let x0 = &scenario.sim.initial_state;
    let q0: Vec<f64> = x0.iter().step_by(2).copied().collect();
    let qd0: Vec<f64> = x0.iter().skip(1).step_by(2).copied().collect();
    let physics_dt = scenario.physics_step_ns() as f64 * 1e-9;
    Ok(Plant::new(robot, physics_dt, &q0, &qd0)?)
}

/// Puts the drives' effort before the first command: `sim.initial_effort` (zero: nothing
/// is done; or the static hold `g(q(0))`, of the plant's own model, written to the command
/// interfaces and applied). Refuses a hold that cannot be computed or is not finite
/// ([`SimError::Plant`]). Allocates one vector for the hold.
pub fn hold_initial_effort(hw: &mut SimulatedSystem, scenario: &Scenario) -> Result<(), SimError> {
    if scenario.sim.initial_effort == InitialEffort::Zero {
        return Ok(());
    }
    let hold = hw
        .plant()
        .model()
        .static_hold(hw.plant().position())
        .map_err(|e| SimError::Plant(PlantError::Dynamics(e)))?;
    hw.command_values_mut().copy_from_slice(hold.as_slice());
    match hw.write(Duration::ZERO, Duration::ZERO) {
        crate::hardware::HardwareReturn::Ok => Ok(()),
        crate::hardware::HardwareReturn::Error => Err(SimError::Plant(PlantError::BadValue {
            what: "sim.initial_effort",
            message: "the static hold at the initial positions is not finite".into(),
        })),
    }
}

/// Largest change of the recorded effort between two consecutive log entries divided by the
/// time between them (N·m/s), over all joints; 0 for fewer than two entries. No allocation,
/// `O(entries · joints)`.
pub fn max_effort_rate(log: &RunLog) -> f64 {
    let t = log.times_ns();
    let mut max = 0.0f64;
    for k in 1..log.len() {
        let dt = (t[k].saturating_sub(t[k - 1])) as f64 * 1e-9;
        if dt <= 0.0 {
            continue;
        }
        let (_, _, e0) = log.joint_state(k - 1);
        let (_, _, e1) = log.joint_state(k);
        for (a, b) in e0.iter().zip(e1) {
            max = max.max((b - a).abs() / dt);
        }
    }
    max
}

/// RMS over all log entries and joints of `q_ref(t) − q(t)`, the reference sampled at each
/// entry's own time; 0 for an empty log. Allocates one state vector, `O(entries · joints)`;
/// panics if the log has more joints than `reference`.
pub fn aligned_position_rms(log: &RunLog, reference: &SineReference) -> f64 {
    let mut r = vec![0.0; reference.nx()];
    let (mut sum, mut count) = (0.0, 0usize);
    for (k, &t) in log.times_ns().iter().enumerate() {
        reference.sample(t as f64 * 1e-9, &mut r);
        let (q, _, _) = log.joint_state(k);
        for (j, qj) in q.iter().enumerate() {
            sum += (r[2 * j] - qj).powi(2);
            count += 1;
        }
    }
    if count == 0 {
        0.0
    } else {
        (sum / count as f64).sqrt()
    }
}

/// The largest recording buffer one run may allocate.
const MAX_LOG_BYTES: usize = 4 << 30;

impl Simulation {
    /// Builds the plant, the hardware, the prediction model and the controller (configured and
    /// activated from the initial state), and sizes every buffer for the whole run. A
    /// scenario with a task (`sim.task`, [`crate::task`]) gets the task's attachments
    /// ([`crate::task::task_attachments`], refusing what it refuses, [`SimError::Task`]).
    /// Otherwise refuses as [`with_attachments`](Self::with_attachments).
    pub fn new(scenario: Scenario) -> Result<Self, SimError> {
        let attachments = crate::task::task_attachments(&scenario)?;
        Self::with_attachments(scenario, attachments)
    }

    /// [`new`](Self::new) with `attachments` instead of the scenario's own: a stage-terms
    /// provider given to the controller before it configures, and a hook attached to the
    /// activated controller, then called before every update in place of the sine reference
    /// (whose message is then not recorded; the hook's is) and after it.
    ///
    /// Refuses what [`configured_controller_with`] and [`initial_plant`] refuse, an initial
    /// effort that cannot be held ([`hold_initial_effort`]), a controller the manager cannot
    /// attach ([`SimError::Manager`]) or that refuses to activate ([`SimError::Controller`]),
    /// a hook's `attach` error, and a run whose recording would exceed 4 GiB
    /// ([`SimError::TooLong`]). Allocates (setup time): the recording for every cycle,
    /// `O(cycles · (diagnostics + reference + 3 · joints))` values.
    pub fn with_attachments(
        scenario: Scenario,
        attachments: Attachments,
    ) -> Result<Self, SimError> {
        let Attachments {
            stage_terms,
            mut hook,
        } = attachments;
        let ConfiguredController {
            controller,
            prediction,
            warnings: findings,
            robot,
        } = configured_controller_with(&scenario, stage_terms)?;
        let config = &scenario.config;
        let mut hardware = SimulatedSystem::new(initial_plant(robot, &scenario)?)
            .with_sensors(&scenario.sim.sensors);
        hold_initial_effort(&mut hardware, &scenario)?;
        let period_ns = scenario.period_ns();
        let period = Duration::from_nanos(period_ns);
        let mut manager = ControllerManager::new(hardware, controller)?;
        manager.activate().map_err(controller_err("on_activate"))?;
        let writer = manager.controller().reference_writer();
        if let Some(hook) = hook.as_mut() {
            hook.attach(manager.controller())?;
        }

        let reference = SineReference::on_grid(
            scenario.sim.reference.clone(),
            std::time::Duration::from_nanos(scenario.period_ns()).as_secs_f64(),
            config.dt,
            config.spec.horizon,
        );
        let diag_len = manager
            .controller()
            .diagnostics()
            .map(|d| d.as_slice().len())
            .unwrap_or(0);
        let total_cycles = scenario.cycles();
        let joints = manager.hardware().joint_names();
        let ref_len = hook
            .as_ref()
            .map_or(reference.message_len(), |h| h.reference_len());
        let bytes = RunLog::bytes_for(joints.len(), diag_len, ref_len, total_cycles as usize);
        if bytes > MAX_LOG_BYTES {
            return Err(SimError::TooLong {
                cycles: total_cycles,
                gib: bytes as f64 / (1u64 << 30) as f64,
            });
        }
        let log = RunLog::with_capacity(
            joints,
            config.nx(),
            diag_len,
            ref_len,
            total_cycles as usize,
        );
        let dof = manager.hardware().plant().dof();
        Ok(Self {
            external: vec![0.0; dof],
            physics_steps: scenario.physics_steps_per_cycle(),
            warnings: findings,
            scenario,
            manager,
            writer,
            reference,
            hook,
            prediction,
            log,
            period,
            period_ns,
            cycle: 0,
            total_cycles,
            summary: RunSummary::default(),
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Warnings of the configuration check against the URDF (errors stop [`new`](Self::new)).
    pub fn warnings(&self) -> &[Finding] {
        &self.warnings
    }

    /// The prediction model the controller uses.
    pub fn prediction(&self) -> &LinearizedModel {
        &self.prediction
    }

    /// The controller manager (hardware and controller).
    pub fn manager(&self) -> &ControllerManager {
        &self.manager
    }

    /// The recorded cycles.
    pub fn log(&self) -> &RunLog {
        &self.log
    }

    /// Cycles in the whole run.
    pub fn total_cycles(&self) -> u64 {
        self.total_cycles
    }

    /// True when every cycle of the run has been stepped.
    pub fn finished(&self) -> bool {
        self.cycle >= self.total_cycles
    }

    /// The counters so far, with the aligned RMS and the effort rate computed over the log
    /// ([`aligned_position_rms`], [`max_effort_rate`]): `O(cycles · joints)`, one small
    /// allocation.
    pub fn summary(&self) -> RunSummary {
        let mut s = self.summary;
        s.saturations = self.manager.hardware().plant().saturations();
        s.stop_hits = self.manager.hardware().plant().stop_hits();
        s.all_finite = self.log.all_finite();
        // With a hook the sine was not the reference: there is no joint reference to compare.
        s.aligned_position_rms = match self.hook {
            None => aligned_position_rms(&self.log, &self.reference),
            Some(_) => f64::NAN,
        };
        s.max_effort_rate = max_effort_rate(&self.log);
        s
    }

    /// One controller cycle and the physics up to the next. Allocates nothing (a hook's own
    /// writes aside). Fails on a hook's error, a reference the controller's writer refuses
    /// ([`SimError::Reference`]) and a physics step that fails ([`SimError::Plant`]); a failed
    /// `update()` or hardware call is counted ([`RunSummary`]), not an error. After the last
    /// cycle ([`finished`](Self::finished)) the log is full: further steps run unrecorded.
    pub fn step(&mut self) -> Result<(), SimError> {
        let t_ns = self.cycle * self.period_ns;
        let t = Duration::from_nanos(t_ns);
        let now = t_ns as f64 * 1e-9;
        match self.hook.as_mut() {
            Some(hook) => hook.before_update(now, self.period.as_secs_f64(), &self.writer)?,
            None => self.writer.write(self.reference.message(now))?,
        }
        self.scenario
            .sim
            .plant
            .disturbance_at(t_ns as f64 * 1e-9, &mut self.external);
        self.manager
            .hardware_mut()
            .plant_mut()
            .set_external_effort(&self.external)?;
        let mc = self.manager.update(t, self.period);

        self.summary.count_cycle(&mc, &self.manager);
        if let Some(hook) = self.hook.as_mut() {
            hook.after_update(&self.manager);
        }
        let plant = self.manager.hardware().plant();
        let diag = self
            .manager
            .controller()
            .diagnostics()
            .map(|d| d.as_slice())
            .unwrap_or(&[]);
        // The state recorded is the plant's true state at the cycle start (what the
        // controller read, unless `sim.sensors` delays, quantises or adds noise to it: the
        // diagnostics carry what it read).
        let sent = match self.hook.as_ref() {
            Some(hook) => hook.reference(),
            None => self.reference.last_message(),
        };
        self.log.push(
            t_ns,
            diag,
            sent,
            plant.position(),
            plant.velocity(),
            plant.effort(),
        );

        let hw = self.manager.hardware_mut();
        for _ in 0..self.physics_steps {
            hw.advance()?;
        }
        self.cycle += 1;
        self.summary.sim_time = self.cycle as f64 * self.period_ns as f64 * 1e-9;
        Ok(())
    }

    /// Runs every remaining cycle, paced to the wall clock when `realtime` (then it takes the
    /// remaining simulated time), reporting progress through `progress`, and returns the
    /// [`summary`](Self::summary). Stops at the first error of [`step`](Self::step); the
    /// counters so far stay in [`summary`](Self::summary). Cost: the remaining cycles of one
    /// simulation of `sim.duration` at the update rate, each with its physics steps.
    pub fn run(
        &mut self,
        realtime: bool,
        progress: Option<&Arc<Progress>>,
    ) -> Result<RunSummary, SimError> {
        self.summary.realtime = realtime;
        let start = Instant::now();
        let first = self.cycle;
        while !self.finished() {
            if realtime {
                let k = self.cycle - first;
                let scheduled = start + Duration::from_nanos(self.period_ns * k);
                let now = Instant::now();
                if now < scheduled {
                    std::thread::sleep(scheduled - now);
                }
                let late = Instant::now().saturating_duration_since(scheduled);
                self.summary.max_wake_latency = self.summary.max_wake_latency.max(late);
                self.step()?;
                if Instant::now() > scheduled + self.period {
                    self.summary.loop_overruns += 1;
                }
            } else {
                self.step()?;
            }
            if let Some(p) = progress {
                p.set(self.cycle);
            }
        }
        self.summary.wall_time = start.elapsed();
        Ok(self.summary())
    }
}
