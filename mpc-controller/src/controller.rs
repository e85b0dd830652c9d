//! [`MpcController`]: the lifecycle and the real-time `update()`.

use crate::backends::{DefaultSolverBuilder, SolverBuilder};
use crate::cycle::{CommandSource, ControllerStats, CycleReport, FallbackReason};
use crate::error::{ControllerError, UpdateError};
use crate::estimator::runtime::EstimatorRuntime;
use crate::fallback::{CommandLimits, FallbackPlan};
use crate::input_reference::ModelInputReference;
use crate::interfaces::{InterfaceConfiguration, LoanedInterfaces};
use crate::lifecycle::{AllowedStates, LifecycleState, ReturnType};
use crate::reference::{self, ReferenceShared, ReferenceSlot, ReferenceWriter};
use crate::relinearize::Relinearization;
use crate::retune_slot::RetuneReader;
use crate::shared::lock;
use crate::stage_terms::{self, StageTermsRuntime};
use crate::telemetry::{self, DiagnosticsPublisher, DiagnosticsReader, DiagnosticsShared};
use crate::trajectory::runtime::TrajectoryRuntime;
use crate::trajectory::{self, TrajectoryHandle, TrajectoryShared};
use crate::tuning::{self, ParamSharedRef, ParameterHandle, StateMirror};
use mpc_config::config::parameter_error;
use mpc_config::config::{InputReference, MpcConfig};
use mpc_config::params::{ParamValue, Parameters};
use mpc_diagnostics::{Diagnostics, TailField};
use mpc_traits::model::{Linearizer, ModelBase};
use mpc_traits::mpc::{
    plan_age_steps, MpcDims, MpcInput, MpcSolver, WarmStart, WeightUpdate, Weights,
};
use mpc_traits::solver::SolveInfo;
use mpc_traits::terms::{StagePoint, StageTerms};
use mpc_traits::{ConfigError, SolverError};
use std::sync::atomic::AtomicU64;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use triple_buffer::Output;

use LifecycleState as S;

/// The ros2_control-shaped MPC controller. See the [crate docs](crate) for the lifecycle, the
/// threading model and the real-time guarantees.
pub struct MpcController {
    state: LifecycleState,
    state_mirror: StateMirror,
    params: ParamSharedRef,
    references: ReferenceShared,
    trajectories: TrajectoryShared,
    /// Write order of references and trajectories (the newer wins).
    sequence: Arc<AtomicU64>,
    diagnostics_shared: DiagnosticsShared,
    model: Option<Arc<dyn ModelBase>>,
    /// For a time-varying prediction model; moved into the runtime while configured.
    linearizer: Option<Box<dyn Linearizer>>,
    /// General terms that change every cycle; moved into the runtime while configured.
    stage_terms: Option<Box<dyn StageTerms>>,
    builder: Box<dyn SolverBuilder>,
    expected_period: Option<Duration>,
    rt: Option<Box<Runtime>>,
}

impl std::fmt::Debug for MpcController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MpcController")
            .field("state", &self.state)
            .field("model_in_code", &self.model.is_some())
            .field("backend", &self.rt.as_ref().map(|r| r.solver.backend()))
            .finish()
    }
}

impl Default for MpcController {
    fn default() -> Self {
        Self::new()
    }
}

/// Everything that exists from configure to cleanup. Allocated once at configure.
struct Runtime {
    config: MpcConfig,
    /// The prediction model (on steps of `dt`), kept to rebuild the solver for a new period.
    model: Arc<dyn ModelBase>,
    dims: MpcDims,
    solver: Box<dyn MpcSolver>,
    /// The time-varying prediction model (`prediction_model` ≠ fixed).
    relin: Option<Relinearization>,
    /// General terms computed every cycle (`MpcController::set_stage_terms`).
    stage_terms: Option<StageTermsRuntime>,
    /// Whether the solver's plan is that of a usable solve (what a stage-terms provider may
    /// linearise along).
    plan_usable: bool,
    /// The state and disturbance estimator (`estimator: kalman`).
    estimator: Option<EstimatorRuntime>,
    /// Weights retuned on a non-real-time thread, as the solver's update.
    weights_rx: RetuneReader<WeightUpdate>,
    reference_rx: Output<ReferenceSlot>,
    /// The write order of the last reference taken.
    reference_seq: u64,
    /// Joint trajectories (`None`: this configuration takes none).
    trajectory: Option<TrajectoryRuntime>,
    /// `input_reference: model`: the feed-forward `R` weighs the inputs around.
    input_reference: Option<ModelInputReference>,
    diagnostics_tx: DiagnosticsPublisher,
    diagnostics: Diagnostics,
    state_interfaces: InterfaceConfiguration,
    command_interfaces: InterfaceConfiguration,
    x: Vec<f64>,
    /// The reference in force: `reference_len` (nr or N·nr, nr = `dims.reference_dim`) of
    /// N·nr preallocated values.
    reference: Vec<f64>,
    reference_len: usize,
    /// `nx` zeros for the diagnostics' state reference when the reference is in output space.
    zero_state_reference: Option<Vec<f64>>,
    last_command: Vec<f64>,
    command: Vec<f64>,
    plan: FallbackPlan,
    limits: CommandLimits,
    expected_period: Duration,
    cycle: u64,
    /// Cycles in a row without a usable solve (fallback commands), for
    /// `max_consecutive_failures`.
    failed_in_a_row: u64,
    last: Option<CycleReport>,
    stats: ControllerStats,
}

/// µs as f64.
fn micros(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

/// Solver-provided numbers that are not finite are written as −1 ("not available"), so the
/// diagnostics stream never carries NaN.
fn finite_or_unavailable(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        -1.0
    }
}

impl Runtime {
    /// Length of the reference slice handed to the solver: the whole trajectory with
    /// preview, else its first setpoint (`reference_dim` values: a state, or the outputs'
    /// reference; see the reference module docs).
    fn reference_len_for_solve(&self) -> usize {
        if self.config.reference_preview {
            self.reference_len
        } else {
            self.dims.reference_dim
        }
    }

    /// Applies a pending retune, if any. No allocation.
    fn apply_pending_weights(&mut self) -> bool {
        let Some(update) = self.weights_rx.take() else {
            return false;
        };
        match self.solver.apply_weights(update) {
            Ok(()) => {
                self.stats.retunes_applied += 1;
                true
            }
            Err(_) => {
                self.stats.retune_errors += 1;
                false
            }
        }
    }

    /// Picks up a pending reference, if any. No allocation.
    fn take_pending_reference(&mut self) -> bool {
        if !self.reference_rx.update() {
            return false;
        }
        let slot = self.reference_rx.output_buffer();
        if slot.len == 0 {
            return false;
        }
        self.reference[..slot.len].copy_from_slice(&slot.data[..slot.len]);
        self.reference_len = slot.len;
        self.reference_seq = slot.seq;
        self.stats.references_received += 1;
        true
    }

    /// Writes the fallback command into `self.command`: the next plan step, else hold, both
    /// projected onto the admissible set.
    fn fallback(&mut self) -> CommandSource {
        let first_interval = self.config.first_interval_steps();
        match self
            .plan
            .next_input(self.limits.first_step_scale, first_interval)
        {
            Some((k, u)) => {
                self.limits
                    .project(u, &self.last_command, &mut self.command);
                CommandSource::PlanStep(k)
            }
            None => {
                self.limits
                    .project(&self.last_command, &self.last_command, &mut self.command);
                CommandSource::Hold
            }
        }
    }

    /// One control cycle. Never allocates, never locks.
    fn cycle(
        &mut self,
        start: Instant,
        time: Duration,
        io: LoanedInterfaces<'_>,
    ) -> Result<CycleReport, UpdateError> {
        let nu = self.dims.nu;
        let retune_applied = self.apply_pending_weights();
        let reference_updated = self.take_pending_reference();
        if io.command.len() != nu {
            self.stats.faults += 1;
            return Err(UpdateError::InterfaceLength {
                which: "command",
                expected: nu,
                got: io.command.len(),
            });
        }
        let (mut fault, mut reason) = match self.read_state(io.state) {
            Ok(()) => (None, None),
            Err((fault, reason)) => (Some(fault), Some(reason)),
        };
        if fault.is_none() {
            self.follow_trajectory(time, reference_updated);
        }
        self.estimate(fault.is_none());
        let mut solved = SolveSummary::not_solved();
        let mut usable = None;
        if fault.is_none() {
            match self
                .problem_for_this_cycle(retune_applied)
                .and_then(|()| self.solve_for_command(&mut solved))
            {
                Ok(src) => usable = Some(src),
                Err(FallbackReason::SolverMisuse) => {
                    fault = Some(UpdateError::SolverMisuse);
                    reason = Some(FallbackReason::SolverMisuse);
                }
                Err(why) => reason = Some(why),
            }
        }
        self.plan_usable = usable.is_some();
        let source = self.command_source(usable);
        if fault.is_none() {
            fault = self.consecutive_failures_fault();
        }
        // Final write: `self.command` is finite and inside the admissible set by construction.
        io.command.copy_from_slice(&self.command);
        self.last_command.copy_from_slice(&self.command);
        let feedback_time = start.elapsed();
        if let Some(est) = self.estimator.as_mut() {
            let stage = self.relin.as_ref().map(|r| r.stages().stage(0));
            est.end_cycle(&self.command, stage);
        }
        let preparation_time = self.prepare_next_cycle(usable.is_some());

        self.write_diagnostics(&solved, source);
        let d = &mut self.diagnostics;
        d.set(TailField::FeedbackTimeUs, micros(feedback_time));
        d.set(TailField::PreparationTimeUs, micros(preparation_time));
        let compute_time = start.elapsed();
        let deadline_missed = self.publish_diagnostics(compute_time);
        let report = CycleReport {
            cycle_index: self.cycle,
            source,
            fallback_reason: if source.is_fallback() { reason } else { None },
            status: solved.info.status,
            warm_start: solved.warm_start,
            compute_time,
            feedback_time,
            preparation_time,
            deadline_missed,
            retune_applied,
            reference_updated,
        };
        self.count_cycle(report, fault.is_some());
        match fault {
            Some(e) => Err(e),
            None => Ok(report),
        }
    }

    /// The problem of this cycle: its prediction model (time-varying ones) and then its
    /// general terms (a stage-terms provider). No allocation.
    fn problem_for_this_cycle(&mut self, retune_applied: bool) -> Result<(), FallbackReason> {
        self.model_for_this_cycle(retune_applied)?;
        let Some(st) = self.stage_terms.as_mut() else {
            return Ok(());
        };
        let (x0, u_prev) = match self.estimator.as_ref() {
            Some(est) => est.linearization_point(),
            None => (&self.x[..], &self.last_command[..]),
        };
        let (states, inputs) = if self.plan_usable {
            (self.solver.predicted_states(), self.solver.inputs())
        } else {
            (&[][..], &[][..])
        };
        let at = StagePoint {
            x0,
            u_prev,
            plan_states: states,
            plan_inputs: inputs,
            age: plan_age_steps(self.limits.first_step_scale),
            keep_later_stages: self.plan_usable
                && self.relin.as_ref().is_some_and(|r| r.later_stages_kept()),
        };
        // The plan is the solver's own storage: the provider reads it, then the solver takes
        // what it wrote.
        st.compute(&at)?;
        st.hand_over(self.solver.as_mut())
    }

    /// Joint trajectories: takes a new one (or a cancel), stops them for a newer raw
    /// reference, and samples the one in force onto the prediction grid as the reference.
    /// No allocation.
    fn follow_trajectory(&mut self, time: Duration, reference_updated: bool) {
        let Some(tr) = self.trajectory.as_mut() else {
            return;
        };
        let t = time.as_secs_f64();
        tr.pickup(t, &self.x, &self.reference);
        if reference_updated && self.reference_seq > tr.last_seq() {
            tr.stop();
        }
        if !tr.in_force() {
            tr.publish_idle(t, &self.x, &self.reference);
            return;
        }
        let (first, dt, horizon) = (
            self.config.control_period,
            self.config.dt,
            self.dims.horizon,
        );
        tr.track(t, &self.x, &mut self.reference, horizon, |k| {
            first + k as f64 * dt
        });
        self.reference_len = self.dims.nx * horizon;
    }

    /// Installs this cycle's prediction model when it is time-varying: linearised at the
    /// measured state, unless it was prepared along the last plan; re-condensed after a
    /// retune (the tuner's Hessian is the configured model's). No allocation.
    fn model_for_this_cycle(&mut self, retune_applied: bool) -> Result<(), FallbackReason> {
        let Some(relin) = self.relin.as_mut() else {
            return Ok(());
        };
        if !relin.is_prepared() {
            let (x, u) = match self.estimator.as_ref() {
                Some(est) => est.linearization_point(),
                None => (&self.x[..], &self.last_command[..]),
            };
            relin
                .linearize_at(x, u)
                .map_err(|_| FallbackReason::ModelUpdate)?;
        } else if !retune_applied {
            return Ok(());
        }
        self.solver
            .update_model(relin.stages())
            .map_err(|_| FallbackReason::ModelUpdate)
    }

    /// `along_plan`, after the command is written: linearises along the plan just solved —
    /// every stage, or with `relinearize: per_step_batched | per_step` at a rate where the
    /// plan ages less than half a step per cycle, stage 0 and a window of the later stages
    /// (module `relinearize`; `per_step_batched` offers each window to the solver as it is
    /// linearised) — and hands the stages to the solver for the next cycle (nothing of it
    /// needs the next measurement). Without a usable plan, or on a failure, the next cycle
    /// linearises at its state instead. Returns the time it took. No allocation.
    fn prepare_next_cycle(&mut self, solved: bool) -> Duration {
        let start = Instant::now();
        let Some(relin) = self.relin.as_mut() else {
            return Duration::ZERO;
        };
        if !relin.prepares_along_plan() {
            return Duration::ZERO;
        }
        let x_now = match self.estimator.as_ref() {
            Some(est) => est.filter.state(),
            None => &self.x[..],
        };
        let prepared = solved
            && relin
                .linearize_along(x_now, self.solver.predicted_states(), self.solver.inputs())
                .is_ok()
            && relin
                .staged_window()
                .is_none_or(|(staging, window)| self.solver.offer_stages(staging, window).is_ok())
            && self.solver.update_model(relin.stages()).is_ok();
        if !prepared {
            relin.invalidate();
        }
        start.elapsed()
    }

    /// `along_plan`, at activation (not real time): the first cycle's model prepared as every
    /// later cycle's is — linearised at the initial state, a plan solved from it (to the
    /// reference in force: hold the initial state), and the stages linearised along that
    /// plan — so that the first `update()` is the feedback alone, like every other, instead
    /// of a linearisation, a factorisation of the whole horizon and a cold solve. Only the
    /// prepared stages and the solver's warm start remain: the plan is neither applied nor
    /// kept for the fallback. If any step fails, the first cycle linearises at its state.
    /// No allocation with an allocation-free solver.
    fn prepare_at_activation(&mut self) {
        let along_plan = self.relin.as_ref().is_some_and(|r| r.prepares_along_plan());
        if !along_plan {
            return;
        }
        let reference_len = self.reference_len_for_solve();
        if let Some(est) = self.estimator.as_mut() {
            // x̂ = x after the reset: the correction by the same x changes nothing; it sets
            // the shifted previous input and reference the solve reads.
            est.begin_cycle(
                &self.x,
                &self.last_command,
                &self.reference[..reference_len],
            );
        }
        let mut solved = SolveSummary::not_solved();
        let ok = self.problem_for_this_cycle(false).is_ok()
            && self.solve_for_command(&mut solved).is_ok();
        self.plan_usable = ok;
        self.command.copy_from_slice(&self.last_command);
        self.plan.clear();
        self.prepare_next_cycle(ok);
    }

    /// The estimator's part before the solve: a retuned gain, and the measurement update
    /// with the state just read (when it was valid; else the prediction stands, and the
    /// time update after the command goes on from it). No allocation.
    fn estimate(&mut self, measured: bool) {
        let reference_len = self.reference_len_for_solve();
        let Some(est) = self.estimator.as_mut() else {
            return;
        };
        est.apply_pending_gain();
        if measured {
            est.begin_cycle(
                &self.x,
                &self.last_command,
                &self.reference[..reference_len],
            );
        } else {
            est.filter.skip_correction();
        }
    }

    /// Copies the state interfaces into `self.x`; a slice of the wrong length or a
    /// non-finite value is a fault (and the reason for the fallback command).
    fn read_state(&mut self, state: &[f64]) -> Result<(), (UpdateError, FallbackReason)> {
        let nx = self.dims.nx;
        if state.len() != nx {
            let fault = UpdateError::InterfaceLength {
                which: "state",
                expected: nx,
                got: state.len(),
            };
            return Err((fault, FallbackReason::StateLength));
        }
        self.x.copy_from_slice(state);
        match self.x.iter().position(|v| !v.is_finite()) {
            Some(index) => Err((
                UpdateError::NonFiniteState { index },
                FallbackReason::NonFiniteState,
            )),
            None => Ok(()),
        }
    }

    /// Solves for the state in `self.x` and, when the solution may be applied, writes its
    /// `u₀` (projected) into `self.command` and keeps the plan. `solved` gets what the
    /// solver reported. `Err(SolverMisuse)` means the solver refused the input.
    fn solve_for_command(
        &mut self,
        solved: &mut SolveSummary,
    ) -> Result<CommandSource, FallbackReason> {
        let reference_len = self.reference_len_for_solve();
        // The same σ as the command guard's: the QP's first rate row and the guard bound the
        // same interval.
        let first_step_scale = self.limits.first_step_scale;
        let mut input = match self.estimator.as_ref() {
            Some(est) => est
                .solve_input(
                    self.solver.as_mut(),
                    &self.reference[..reference_len],
                    first_step_scale,
                )
                .map_err(|_| FallbackReason::SolverMisuse)?,
            None => MpcInput {
                x0: &self.x,
                reference: &self.reference[..reference_len],
                u_prev: &self.last_command,
                first_step_scale,
                input_reference: &[],
            },
        };
        if let Some(ir) = self.input_reference.as_mut() {
            // The stages this cycle's solve predicts with (time-varying ones as installed).
            let model: &dyn ModelBase = match self.relin.as_ref() {
                Some(relin) => relin.stages(),
                None => self.model.as_ref(),
            };
            input.input_reference = ir.compute(model, input.reference, first_step_scale);
        }
        let outcome = self
            .solver
            .solve(&input)
            .map_err(|_| FallbackReason::SolverMisuse)?;
        solved.info = outcome.info;
        solved.cost = outcome.cost;
        solved.refresh = outcome.refresh_time;
        solved.warm_start = Some(outcome.warm_start);
        self.accept_solution(&outcome.info)
    }

    /// Whether the last solve's `u₀` may be applied: optimal, or an early stop within the
    /// approximate tolerances, finite and admissible. If so it is projected into
    /// `self.command` and the plan is stored for the fallback.
    fn accept_solution(&mut self, info: &SolveInfo) -> Result<CommandSource, FallbackReason> {
        let (nu, approx) = (self.dims.nu, self.config.approximate);
        let source = if info.status.is_optimal() {
            CommandSource::Optimal
        } else if info.status.is_early_stop()
            && info.primal_residual <= approx.primal_tol
            && info.dual_residual <= approx.dual_tol
        {
            // NaN residuals fail both comparisons.
            CommandSource::Approximate
        } else {
            return Err(FallbackReason::Solver(info.status));
        };
        let inputs = match self.estimator.as_mut() {
            Some(est) => est.commands(self.solver.inputs()),
            None => self.solver.inputs(),
        };
        let u0 = &inputs[..nu.min(inputs.len())];
        if u0.len() != nu || u0.iter().any(|v| !v.is_finite()) {
            return Err(FallbackReason::NonFiniteSolution);
        }
        if !self
            .limits
            .admits(u0, &self.last_command, approx.primal_tol)
        {
            return Err(FallbackReason::OutsideLimits);
        }
        self.limits
            .project(u0, &self.last_command, &mut self.command);
        self.plan.store(inputs);
        Ok(source)
    }

    /// The source of this cycle's command: the solve's, or else the fallback's (which it
    /// writes into `self.command`); counts consecutive failures.
    fn command_source(&mut self, usable: Option<CommandSource>) -> CommandSource {
        match usable {
            Some(s) => {
                self.failed_in_a_row = 0;
                s
            }
            None => {
                self.failed_in_a_row += 1;
                self.fallback()
            }
        }
    }

    /// The fault of `max_consecutive_failures`, once that many cycles in a row failed.
    fn consecutive_failures_fault(&self) -> Option<UpdateError> {
        let limit = self.config.max_consecutive_failures?;
        (self.failed_in_a_row >= u64::from(limit)).then_some(UpdateError::ConsecutiveFailures {
            count: self.failed_in_a_row,
            limit,
        })
    }

    /// Fills the diagnostics of this cycle, all but the timing fields.
    fn write_diagnostics(&mut self, solved: &SolveSummary, source: CommandSource) {
        let nx = self.dims.nx;
        let info = &solved.info;
        let d = &mut self.diagnostics;
        d.set_solver(
            micros(info.solve_time),
            info.iterations,
            info.status.is_optimal(),
        );
        // With an output-space reference the state fields track 0 (the zeros kept for it).
        let state_reference = match &self.zero_state_reference {
            None => &self.reference[..nx],
            Some(zeros) => zeros,
        };
        d.set_tracking(&self.x, state_reference);
        d.set_control(&self.command);
        if let Some(est) = self.estimator.as_ref() {
            d.set_estimate(
                est.model_code(),
                est.filter.state(),
                est.filter.disturbance(),
            );
        }
        d.set(TailField::Objective, finite_or_unavailable(solved.cost));
        d.set(TailField::SetupTimeUs, micros(solved.refresh));
        d.set(TailField::NativeStatus, info.native_status as f64);
        d.set(
            TailField::PrimalResidual,
            finite_or_unavailable(info.primal_residual),
        );
        d.set(
            TailField::DualResidual,
            finite_or_unavailable(info.dual_residual),
        );
        d.set_flag(
            TailField::ApproximateFlag,
            source == CommandSource::Approximate,
        );
        d.set_flag(TailField::HoldFlag, source.is_fallback());
        d.set(TailField::CycleIndex, self.cycle as f64);
        if source.is_fallback() {
            d.set_slacks(&[]);
        } else {
            d.set_slacks(self.solver.slacks());
            for f in [
                TailField::MaxSlack,
                TailField::SlackL1,
                TailField::ActiveSlacks,
            ] {
                let v = d.get(f);
                d.set(f, finite_or_unavailable(v));
            }
        }
    }

    /// Adds the cycle's compute time and deadline flag (the deadline is the control period
    /// `T`) to the diagnostics and publishes them. Returns whether the deadline was missed.
    fn publish_diagnostics(&mut self, compute_time: Duration) -> bool {
        let deadline_missed = compute_time > self.expected_period;
        let d = &mut self.diagnostics;
        d.set(TailField::CycleTimeUs, micros(compute_time));
        d.set_flag(TailField::DeadlineMissed, deadline_missed);
        self.diagnostics_tx.publish(self.diagnostics.as_slice());
        deadline_missed
    }

    /// Counts the finished cycle in the statistics and keeps its report.
    fn count_cycle(&mut self, report: CycleReport, fault: bool) {
        self.cycle += 1;
        let st = &mut self.stats;
        st.cycles += 1;
        match report.source {
            CommandSource::Optimal => st.optimal += 1,
            CommandSource::Approximate => st.approximate += 1,
            _ => st.fallbacks += 1,
        }
        st.deadline_misses += report.deadline_missed as u64;
        st.faults += fault as u64;
        self.last = Some(report);
    }
}

/// What the solve of a cycle reported (defaults when there was no solve).
struct SolveSummary {
    info: SolveInfo,
    cost: f64,
    refresh: Duration,
    warm_start: Option<WarmStart>,
}

impl SolveSummary {
    fn not_solved() -> Self {
        Self {
            info: SolveInfo::default(),
            cost: f64::NAN,
            refresh: Duration::ZERO,
            warm_start: None,
        }
    }
}

impl MpcController {
    /// A controller in the `Uninitialized` state, with the default solver builder
    /// ([`DefaultSolverBuilder`]). Allocates the shared slots of the handles (small, fixed).
    pub fn new() -> Self {
        let (params, state_mirror) = tuning::new_shared();
        Self {
            state: S::Uninitialized,
            state_mirror,
            params,
            references: Arc::new(Mutex::new(None)),
            trajectories: Arc::new(Mutex::new(None)),
            sequence: Arc::default(),
            diagnostics_shared: Arc::new(Mutex::new(None)),
            model: None,
            linearizer: None,
            stage_terms: None,
            builder: Box::new(DefaultSolverBuilder),
            expected_period: None,
            rt: None,
        }
    }

    /// The lifecycle state.
    pub fn state(&self) -> LifecycleState {
        self.state
    }

    fn require(
        &self,
        call: &'static str,
        allowed: &'static [LifecycleState],
    ) -> Result<(), ControllerError> {
        if allowed.contains(&self.state) {
            Ok(())
        } else {
            Err(ControllerError::WrongState {
                call,
                current: self.state,
                required: AllowedStates(allowed),
            })
        }
    }

    /// Records the new state; lock-free (an atomic mirror for the handles).
    fn set_state(&mut self, state: LifecycleState) {
        self.state = state;
        self.state_mirror.set(state);
    }

    /// Removes the configured runtime and the non-RT ends of its buffers.
    fn release(&mut self) {
        if let Some(rt) = self.rt.take() {
            if let Some(relin) = rt.relin {
                self.linearizer = Some(relin.into_linearizer());
            }
            if let Some(st) = rt.stage_terms {
                self.stage_terms = Some(st.into_provider());
            }
        }
        *lock(&self.references) = None;
        *lock(&self.trajectories) = None;
        *lock(&self.diagnostics_shared) = None;
        let mut shared = lock(&self.params);
        shared.session = None;
        shared.estimator = None;
    }

    // ---------------------------------------------------------------- lifecycle

    /// Declares every parameter of [`PARAMETERS`](mpc_config::params::PARAMETERS) with its
    /// default. `Uninitialized → Unconfigured`; refused in any other state
    /// ([`ControllerError::WrongState`]). Allocates the parameter table.
    pub fn on_init(&mut self) -> Result<(), ControllerError> {
        self.require("on_init", &[S::Uninitialized])?;
        lock(&self.params).params = Parameters::with_defaults();
        self.set_state(S::Unconfigured);
        Ok(())
    }

    /// Reads and validates the parameters, builds the model, the solver and every buffer.
    /// `Unconfigured → Inactive`; on error the controller stays unconfigured with nothing
    /// allocated.
    ///
    /// The model is the one given with [`set_model`](Self::set_model) if any, else the one in
    /// `A_data`/`B_data`/`c_data`; giving both is an error (naming `A_data`), as is giving
    /// neither. With joints named, nx must be 2·joints and nu must be joints, each named once
    /// (naming `joints`).
    ///
    /// Refused: [`ControllerError::WrongState`] when not unconfigured;
    /// [`ControllerError::Config`] naming the parameter for an invalid value, a model that
    /// does not fit `Q_diag`/`R_diag`, a solver name the builder does not know (`solver`), a
    /// configuration over `max_solver_memory_mb` (naming `prediction_horizon`), a
    /// time-varying `prediction_model` without a fitting linearizer, a stage-terms provider
    /// the configuration cannot serve ([`set_stage_terms`](Self::set_stage_terms)), an
    /// estimator that cannot be designed; [`ControllerError::Solver`] when the backend cannot
    /// be built or is not compiled in.
    ///
    /// Allocates everything the cycle needs (configure time). Holds the parameter lock
    /// throughout, so a [`ParameterHandle`] call waits for it.
    pub fn on_configure(&mut self) -> Result<(), ControllerError> {
        self.require("on_configure", &[S::Unconfigured])?;
        // Held for the whole configure so that no parameter changes between the snapshot and
        // the installation of the retune session.
        let mut shared = lock(&self.params);
        let mut config = MpcConfig::from_parameters(&shared.params)?;
        let expected_period = self
            .expected_period
            .unwrap_or_else(|| Duration::from_secs_f64(config.dt));
        // The first interval of the prediction grid is the control period.
        config.control_period = expected_period.as_secs_f64();
        let model: Arc<dyn ModelBase> = match (&self.model, &config.model) {
            (Some(_), Some(_)) => {
                return Err(ConfigError::new(
                    "A_data",
                    "a model was supplied in code (set_model); leave A_data, B_data and c_data empty",
                )
                .into())
            }
            (Some(m), None) => m.clone(),
            (None, Some(lti)) => Arc::new(lti.clone()),
            (None, None) => {
                return Err(ConfigError::new(
                    "A_data",
                    "no model: give A_data and B_data (row-major), or supply a model in code with set_model",
                )
                .into())
            }
        };
        config.check_model_size(model.nx(), model.nu())?;
        let (nx, nu, horizon) = (config.nx(), config.nu(), config.spec.horizon);
        check_joints(&config.joints, nx, nu)?;
        if self.stage_terms.is_some() {
            stage_terms::prepare_spec(&mut config.spec)?;
        }

        let solver = build_solver(self.builder.as_ref(), &model, &config)?;
        let (estimator, gain_session) =
            EstimatorRuntime::build(&config, model.as_ref(), solver.as_ref(), None)?.unzip();
        let relin = relinearization(&mut self.linearizer, &config, solver.as_ref())?;
        let dims = solver.dims();
        let (tune_session, weights_rx) = tuning::channel(solver.tuner(), solver.weights().clone());
        let nr = config.spec.reference_dim(nx);
        let (reference_session, reference_rx) =
            reference::channel(nr, horizon, self.sequence.clone());
        let (trajectory_session, trajectory_ends) = trajectory::channel(
            &config.joints,
            config.trajectory,
            trajectories_unavailable(&config),
            self.sequence.clone(),
        );
        let trajectory = trajectory_ends
            .map(|ends| TrajectoryRuntime::new(config.joints.len(), &config.trajectory, ends));
        let diagnostics = if estimator.is_some() {
            Diagnostics::with_estimate(nx, nu)
        } else {
            Diagnostics::new(nx, nu)
        };
        let (diagnostics_session, diagnostics_tx) = telemetry::channel(diagnostics.layout());
        let limits = CommandLimits::new(&config.spec, config.first_step_scale(expected_period));
        let stage_terms = match self.stage_terms.take() {
            Some(p) => match StageTermsRuntime::new(p, &config.spec, solver.as_ref()) {
                Ok(st) => Some(st),
                Err((p, e)) => {
                    // A refused configure keeps what was given in code: the provider, and
                    // the linearizer the re-linearisation had taken.
                    self.stage_terms = Some(p);
                    self.linearizer = relin.map(Relinearization::into_linearizer);
                    return Err(e.into());
                }
            },
            None => None,
        };
        let rt = Runtime {
            model,
            dims,
            solver,
            relin,
            stage_terms,
            plan_usable: false,
            estimator,
            weights_rx,
            reference_rx,
            reference_seq: 0,
            trajectory,
            input_reference: (config.input_reference == InputReference::Model)
                .then(|| ModelInputReference::new(nx, nu, horizon)),
            diagnostics_tx,
            diagnostics,
            state_interfaces: InterfaceConfiguration::states(&config.joints),
            command_interfaces: InterfaceConfiguration::commands(&config.joints),
            x: vec![0.0; nx],
            reference: vec![0.0; nr * horizon],
            reference_len: nr,
            zero_state_reference: (!config.spec.state_tracks_reference()).then(|| vec![0.0; nx]),
            last_command: vec![0.0; nu],
            command: vec![0.0; nu],
            plan: FallbackPlan::new(nu, horizon),
            limits,
            expected_period,
            cycle: 0,
            failed_in_a_row: 0,
            last: None,
            stats: ControllerStats::default(),
            config,
        };
        shared.session = Some(tune_session);
        shared.estimator = gain_session;
        drop(shared);
        *lock(&self.references) = Some(reference_session);
        *lock(&self.trajectories) = Some(trajectory_session);
        *lock(&self.diagnostics_shared) = Some(diagnostics_session);
        self.rt = Some(Box::new(rt));
        self.set_state(S::Inactive);
        Ok(())
    }

    /// Starts controlling from `initial_state` (nx values, the state interfaces in order),
    /// which becomes the reference until one is written, and `current_command` (nu values)
    /// as `u₋₁` for the rate constraint — `None` means 0. `Inactive → Active`.
    ///
    /// Refused (staying inactive): [`ControllerError::WrongState`] when not inactive;
    /// [`ControllerError::Length`] / [`ControllerError::NonFinite`] (naming `initial_state`
    /// or `current_command`) for a slice of the wrong length or a value that is not finite;
    /// [`ControllerError::Config`] (naming `state_lower[i]`) when the state violates a
    /// **hard** state bound (the first QP would be infeasible);
    /// [`ControllerError::CommandOutOfLimits`] when `u₋₁` is outside the input limits (it is
    /// never clamped). A weight retune made while inactive is applied now; a reference or
    /// trajectory written while inactive is discarded. With an output-space reference the
    /// reference is the outputs at `initial_state`.
    ///
    /// With `prediction_model: along_plan` it also prepares the first cycle (linearises at
    /// `initial_state`, solves once and linearises along that plan, without applying it), so
    /// that the first [`update`](Self::update) costs what every later one does; that takes
    /// one linearisation and factorisation of the whole horizon and a cold solve. Otherwise
    /// `O(nx + nu)` checks and copies besides the solver's `reset`. Takes no lock and, when
    /// it succeeds, allocates nothing (but for the activation's solve with a solver whose
    /// solve allocates: Clarabel, OSQP with `polish`): a node may call it (and
    /// [`on_deactivate`](Self::on_deactivate)) from its real-time thread.
    pub fn on_activate(
        &mut self,
        initial_state: &[f64],
        current_command: Option<&[f64]>,
    ) -> Result<(), ControllerError> {
        self.require("on_activate", &[S::Inactive])?;
        let Some(rt) = self.rt.as_mut() else {
            return Err(ControllerError::WrongState {
                call: "on_activate",
                current: self.state,
                required: AllowedStates(&[S::Inactive]),
            });
        };
        let (nx, nu) = (rt.dims.nx, rt.dims.nu);
        check_values("initial_state", initial_state, nx)?;
        rt.config.check_initial_state(initial_state)?;
        let zeros = [0.0; 0];
        let u = current_command.unwrap_or(&zeros);
        if current_command.is_some() {
            check_values("current_command", u, nu)?;
        }
        for j in 0..nu {
            let value = u.get(j).copied().unwrap_or(0.0);
            let (lower, upper) = (rt.limits.lower[j], rt.limits.upper[j]);
            if !(lower..=upper).contains(&value) {
                return Err(ControllerError::CommandOutOfLimits {
                    index: j,
                    value,
                    lower,
                    upper,
                });
            }
            rt.last_command[j] = value;
            rt.command[j] = value;
        }
        rt.apply_pending_weights();
        rt.reference_rx.update(); // discard a reference written while inactive
        if let Some(tr) = rt.trajectory.as_mut() {
            tr.reset(); // and a trajectory
        }
        hold_reference(
            &rt.config.spec,
            initial_state,
            &rt.last_command,
            &mut rt.reference,
        );
        rt.reference_len = rt.dims.reference_dim;
        rt.x.copy_from_slice(initial_state);
        if let Some(est) = rt.estimator.as_mut() {
            est.reset(initial_state);
        }
        rt.plan.clear();
        rt.solver.reset();
        if let Some(relin) = rt.relin.as_mut() {
            relin.invalidate();
        }
        rt.prepare_at_activation();
        rt.cycle = 0;
        rt.failed_in_a_row = 0;
        rt.last = None;
        rt.stats = ControllerStats::default();
        rt.diagnostics.set_tracking(initial_state, initial_state);
        rt.diagnostics.set_control(&rt.last_command);
        self.set_state(S::Active);
        Ok(())
    }

    /// Stops controlling. `Active → Inactive` ([`ControllerError::WrongState`] otherwise).
    /// Nothing is written to the command interfaces: the hardware keeps the last command, as
    /// in ros2_control. No allocation, no lock.
    pub fn on_deactivate(&mut self) -> Result<(), ControllerError> {
        self.require("on_deactivate", &[S::Active])?;
        self.set_state(S::Inactive);
        Ok(())
    }

    /// Frees the solver and the buffers; parameters, a model, linearizer and stage-terms
    /// provider given in code are kept. `Inactive → Unconfigured`
    /// ([`ControllerError::WrongState`] otherwise). Deallocates and takes the handles' locks:
    /// not real-time.
    pub fn on_cleanup(&mut self) -> Result<(), ControllerError> {
        self.require("on_cleanup", &[S::Inactive])?;
        self.release();
        self.set_state(S::Unconfigured);
        Ok(())
    }

    /// Error processing: frees everything as cleanup does (parameters are kept) and returns
    /// to `Unconfigured`, from `Unconfigured`, `Inactive` or `Active`
    /// ([`ControllerError::WrongState`] otherwise). Not real-time, as cleanup.
    pub fn on_error(&mut self) -> Result<(), ControllerError> {
        self.require("on_error", &[S::Unconfigured, S::Inactive, S::Active])?;
        self.release();
        self.set_state(S::Unconfigured);
        Ok(())
    }

    /// Frees the solver and the buffers; every later lifecycle call and parameter change is
    /// refused. From `Unconfigured`, `Inactive` or `Active` to `Finalized`
    /// ([`ControllerError::WrongState`] otherwise). Not real-time, as cleanup.
    pub fn on_shutdown(&mut self) -> Result<(), ControllerError> {
        self.require("on_shutdown", &[S::Unconfigured, S::Inactive, S::Active])?;
        self.release();
        self.set_state(S::Finalized);
        Ok(())
    }

    // ---------------------------------------------------------------- real time

    /// One control cycle (ros2_control's `update(time, period)`): reads the state
    /// interfaces, solves, writes the command interfaces. `Error` whenever
    /// [`try_update`](Self::try_update) returns `Err` (not active, bad interface data,
    /// `max_consecutive_failures` reached, solver misuse); a failed solve is `Ok`.
    ///
    /// Real-time safe after `on_activate`: no allocation, no lock, provided the solver's
    /// solve ([`MpcSolver::allocates_in_solve`]) and a linearizer or stage-terms provider
    /// given in code allocate nothing. Cost: the solve (and that linearizer's or provider's
    /// work), plus the controller's own `O(N·(nx + nu))` copies and checks; with a joint
    /// trajectory `O(N·joints·log points)` sampling, with the estimator `O(nx·(nx + nu))`,
    /// with `input_reference: model` `O(N·nx·nu·(nx + nu))`.
    pub fn update(
        &mut self,
        time: Duration,
        period: Duration,
        io: LoanedInterfaces<'_>,
    ) -> ReturnType {
        match self.try_update(time, period, io) {
            Ok(_) => ReturnType::Ok,
            Err(_) => ReturnType::Error,
        }
    }

    /// [`update`](Self::update) with the cycle's summary or a typed error.
    ///
    /// - Wrong state ([`UpdateError::WrongState`]), or a command slice of the wrong length
    ///   ([`UpdateError::InterfaceLength`] naming `command`): `Err`, nothing written.
    /// - A state slice of the wrong length ([`UpdateError::InterfaceLength`] naming `state`)
    ///   or a non-finite state value ([`UpdateError::NonFiniteState`]): a fallback command is
    ///   written (hold flag) and `Err` is returned, so the caller learns the hardware data is
    ///   bad while the actuator still gets a safe command.
    /// - A solve that fails: the fallback command is written and flagged; this is `Ok` (it is
    ///   an expected, handled condition) — until `max_consecutive_failures` cycles in a row
    ///   failed ([`UpdateError::ConsecutiveFailures`], the fallback still written). A solver
    ///   that refuses its input is [`UpdateError::SolverMisuse`], the fallback written.
    ///
    /// Costs what [`update`](Self::update) costs; no allocation, no lock.
    ///
    /// `time` is the clock of joint trajectories (their start times, the sampling of the
    /// prediction grid at `time + T + k·dt`; module [`trajectory`](crate::trajectory)); it
    /// should increase by the period from cycle to cycle. `period` is accepted for
    /// ros2_control compatibility; the deadline is the expected period
    /// ([`set_expected_period`](Self::set_expected_period), default `dt`), compared with this
    /// call's own compute time.
    pub fn try_update(
        &mut self,
        time: Duration,
        _period: Duration,
        io: LoanedInterfaces<'_>,
    ) -> Result<CycleReport, UpdateError> {
        let start = Instant::now();
        if self.state != S::Active {
            return Err(UpdateError::WrongState {
                current: self.state,
            });
        }
        match self.rt.as_mut() {
            Some(rt) => rt.cycle(start, time, io),
            None => Err(UpdateError::WrongState {
                current: self.state,
            }),
        }
    }

    // ---------------------------------------------------------------- parameters

    /// Sets one parameter, with the rules of [`ParameterHandle::set`] (any parameter while
    /// unconfigured; only the live ones — Q/R/S, the estimator's noise covariances — while
    /// configured, applied at the next cycle); refused with [`ControllerError::Parameter`]
    /// naming it. Not real-time: takes the parameter lock, and a retune runs the solver's
    /// tuner (Hessian, DARE) or the Kalman design on the calling thread; from a control loop,
    /// use a [`ParameterHandle`] on another thread.
    pub fn set_parameter(&mut self, name: &str, value: ParamValue) -> Result<(), ControllerError> {
        Ok(lock(&self.params).set(name, value)?)
    }

    /// Replaces all parameter values with the defaults overridden by a YAML document (flat,
    /// or ros2_control's `<controller_name>: ros__parameters: {…}`; `controller_name` picks
    /// one when several are present). Only while unconfigured. Values set earlier with
    /// [`set_parameter`](Self::set_parameter) are replaced too: the file is the whole set.
    ///
    /// Refused, nothing changed: [`ControllerError::WrongState`] when not unconfigured;
    /// [`ControllerError::Config`] for YAML that does not parse, a missing or ambiguous
    /// controller section, an unknown parameter or a value of the wrong type (naming it).
    /// Values are checked against each other only at `on_configure`. Allocates.
    pub fn load_parameters_yaml(
        &mut self,
        text: &str,
        controller_name: Option<&str>,
    ) -> Result<(), ControllerError> {
        self.require("load_parameters_yaml", &[S::Unconfigured])?;
        let p = Parameters::from_yaml_str(text, controller_name)?;
        lock(&self.params).params = p;
        Ok(())
    }

    /// [`load_parameters_yaml`](Self::load_parameters_yaml) from a file; a file that cannot
    /// be read is [`ControllerError::Config`] (field `<file>`), other errors name the path.
    pub fn load_parameters_file(
        &mut self,
        path: &std::path::Path,
        controller_name: Option<&str>,
    ) -> Result<(), ControllerError> {
        self.require("load_parameters_file", &[S::Unconfigured])?;
        let p = Parameters::from_yaml_file(path, controller_name)?;
        lock(&self.params).params = p;
        Ok(())
    }

    /// Replaces all parameter values, unchecked until `on_configure`. Only while
    /// unconfigured ([`ControllerError::WrongState`] otherwise).
    pub fn set_parameters(&mut self, parameters: Parameters) -> Result<(), ControllerError> {
        self.require("set_parameters", &[S::Unconfigured])?;
        lock(&self.params).params = parameters;
        Ok(())
    }

    /// A snapshot of all parameter values (empty before `on_init`). Takes the parameter lock;
    /// allocates the copy.
    pub fn parameters(&self) -> Parameters {
        lock(&self.params).params.clone()
    }

    /// The value of one parameter: `None` before `on_init`, for an unknown name or a required
    /// parameter not set. Takes the parameter lock; allocates the copy.
    pub fn get_parameter(&self, name: &str) -> Option<ParamValue> {
        lock(&self.params).params.get(name).cloned()
    }

    // ---------------------------------------------------------------- setup

    /// Supplies the prediction model in code (e.g. linearised from a URDF); `A_data`/`B_data`
    /// must then be empty. Before configure only (else refused with
    /// [`ControllerError::WrongState`]).
    pub fn set_model(&mut self, model: Box<dyn ModelBase>) -> Result<(), ControllerError> {
        self.set_model_arc(Arc::from(model))
    }

    /// [`set_model`](Self::set_model) with a shared model.
    pub fn set_model_arc(&mut self, model: Arc<dyn ModelBase>) -> Result<(), ControllerError> {
        self.require("set_model", &[S::Uninitialized, S::Unconfigured])?;
        self.model = Some(model);
        Ok(())
    }

    /// Supplies the linearizer of a time-varying prediction model (`prediction_model:
    /// at_state | along_plan`), e.g. `model_urdf`'s for the robot's URDF: every cycle it
    /// linearises and discretises the dynamics about the measured state or along the last
    /// plan ([`Linearizer`]; docs/formulation.md says where each stage is linearised and
    /// which stages `relinearize` refreshes). The model of [`set_model`](Self::set_model) (or
    /// `A_data`) is still needed: it is the first cycle's model until the first
    /// linearisation, and the one a `dare` terminal weight is computed for. Before configure
    /// only (else refused with [`ControllerError::WrongState`]); kept across cleanup.
    pub fn set_linearizer(
        &mut self,
        linearizer: Box<dyn Linearizer>,
    ) -> Result<(), ControllerError> {
        self.require("set_linearizer", &[S::Uninitialized, S::Unconfigured])?;
        self.linearizer = Some(linearizer);
        Ok(())
    }

    /// Supplies general terms whose values change every cycle — outputs and rows linearised
    /// along the plan (task-space poses, collision distances), bounds that move
    /// ([`StageTerms`]). The configured general terms (`C_data`, `W_data`, `G_data`,
    /// `constraint_lower`/`upper`, … or a spec in code) fix the structure and the first
    /// values; configure gives every per-stage value once per stage
    /// ([`GeneralTerms::per_stage`](mpc_traits::terms::GeneralTerms::per_stage)) and refuses
    /// a configuration without general terms (naming `G_data`) or a solver that cannot take
    /// new values (naming `formulation`: the condensed form; use `solver: riccati` or
    /// `formulation: sparse`). In every cycle, after the prediction model and before the
    /// solve, the provider writes the cycle's values — seeing the state, `u₋₁` and the last
    /// usable plan — and the solver takes them without allocation
    /// ([`MpcSolver::update_general`]); a provider error or a refused value makes the cycle
    /// fall back ([`FallbackReason::StageTerms`]). Before configure only (else refused with
    /// [`ControllerError::WrongState`]); kept across cleanup.
    pub fn set_stage_terms(
        &mut self,
        provider: Box<dyn StageTerms>,
    ) -> Result<(), ControllerError> {
        self.require("set_stage_terms", &[S::Uninitialized, S::Unconfigured])?;
        self.stage_terms = Some(provider);
        Ok(())
    }

    /// Removes a model given with [`set_model`](Self::set_model). Before configure only
    /// (else refused with [`ControllerError::WrongState`]).
    pub fn clear_model(&mut self) -> Result<(), ControllerError> {
        self.require("clear_model", &[S::Uninitialized, S::Unconfigured])?;
        self.model = None;
        Ok(())
    }

    /// Removes a linearizer given with [`set_linearizer`](Self::set_linearizer), so that a
    /// later configure with `prediction_model: at_state | along_plan` is refused (naming
    /// `prediction_model`) instead of re-linearising a model that is no longer the one
    /// configured. Before configure only (else refused with [`ControllerError::WrongState`]).
    pub fn clear_linearizer(&mut self) -> Result<(), ControllerError> {
        self.require("clear_linearizer", &[S::Uninitialized, S::Unconfigured])?;
        self.linearizer = None;
        Ok(())
    }

    /// Replaces the solver builder (default: [`DefaultSolverBuilder`]). Before configure only
    /// (else refused with [`ControllerError::WrongState`]).
    pub fn set_solver_builder(
        &mut self,
        builder: Box<dyn SolverBuilder>,
    ) -> Result<(), ControllerError> {
        self.require("set_solver_builder", &[S::Uninitialized, S::Unconfigured])?;
        self.builder = builder;
        Ok(())
    }

    /// Sets the period `T` the control loop runs at. Default: `dt`. It is the deadline of each
    /// cycle, the time between two applied commands (the effort-rate limit allows `rate · T`
    /// from one command to the next: the QP's first rate row and the command guard) and the
    /// first interval of the prediction grid (docs/formulation.md: stage 0 is discretised
    /// over `T`, its cost and the first moves' `S` weighted for `T`, the reference preview
    /// sampled at `t + T, t + T + dt, …`). Set it whenever the loop does not run at `1/dt`
    /// (e.g. 1 kHz with `dt: 0.01`). Refused while active or finalized
    /// ([`ControllerError::WrongState`]), and for a zero period
    /// ([`ControllerError::Config`] naming `expected_period`).
    ///
    /// Configured (inactive), a period that changes the grid's first interval rebuilds the
    /// solver, its retune channel and the estimator on the calling thread (allocates, as
    /// configure does; the cached Hessian depends on `T`), with the weights of the latest
    /// retune; that restarts [`ParameterHandle::retunes_accepted`]. On error (the build's, as
    /// at configure) the controller keeps its previous period and solver.
    pub fn set_expected_period(&mut self, period: Duration) -> Result<(), ControllerError> {
        self.require(
            "set_expected_period",
            &[S::Uninitialized, S::Unconfigured, S::Inactive],
        )?;
        if period.is_zero() {
            return Err(ConfigError::new("expected_period", "must be > 0").into());
        }
        if let Some(rt) = self.rt.as_mut() {
            let mut config = rt.config.clone();
            config.control_period = period.as_secs_f64();
            if config.first_interval_steps() != rt.config.first_interval_steps() {
                let mut shared = lock(&self.params);
                if let Some(w) = shared.session.as_ref().map(|s| s.weights()) {
                    config.spec.weights.clone_from(w);
                }
                let solver = build_solver(self.builder.as_ref(), &rt.model, &config)?;
                let noise = shared.estimator.as_ref().map(|e| e.noise().clone());
                let estimator = EstimatorRuntime::build(
                    &config,
                    rt.model.as_ref(),
                    solver.as_ref(),
                    noise.as_ref(),
                )?;
                let (session, weights_rx) =
                    tuning::channel(solver.tuner(), solver.weights().clone());
                shared.session = Some(session);
                let (estimator, gain_session) = estimator.unzip();
                shared.estimator = gain_session;
                rt.estimator = estimator;
                rt.solver = solver;
                rt.weights_rx = weights_rx;
                if let Some(relin) = rt.relin.as_mut() {
                    relin.set_first_interval(config.control_period);
                }
            }
            rt.limits = CommandLimits::new(&config.spec, config.first_step_scale(period));
            rt.config = config;
            rt.expected_period = period;
        }
        self.expected_period = Some(period);
        Ok(())
    }

    /// The deadline in force (`None` before configure unless set).
    pub fn expected_period(&self) -> Option<Duration> {
        self.rt
            .as_ref()
            .map(|r| r.expected_period)
            .or(self.expected_period)
    }

    // ---------------------------------------------------------------- interfaces & handles

    /// The command interfaces claimed: `<joint>/effort` per joint (from the configured
    /// `joints`, or the current parameter value before configure, read under the parameter
    /// lock). Allocates the names.
    pub fn command_interface_configuration(&self) -> InterfaceConfiguration {
        match &self.rt {
            Some(rt) => rt.command_interfaces.clone(),
            None => InterfaceConfiguration::commands(&self.joints_parameter()),
        }
    }

    /// The state interfaces read: `<joint>/position, <joint>/velocity` per joint (sources as
    /// for [`command_interface_configuration`](Self::command_interface_configuration)).
    /// Allocates the names.
    pub fn state_interface_configuration(&self) -> InterfaceConfiguration {
        match &self.rt {
            Some(rt) => rt.state_interfaces.clone(),
            None => InterfaceConfiguration::states(&self.joints_parameter()),
        }
    }

    fn joints_parameter(&self) -> Vec<String> {
        match lock(&self.params).params.get("joints") {
            Some(ParamValue::StringArray(j)) => j.clone(),
            _ => Vec::new(),
        }
    }

    /// A writer for the reference channel (for a non-real-time thread). Valid for the
    /// controller's whole life; writes are refused while not configured. Cheap (an `Arc`
    /// clone).
    pub fn reference_writer(&self) -> ReferenceWriter {
        ReferenceWriter::new(self.references.clone())
    }

    /// A handle for joint trajectories (module [`trajectory`](crate::trajectory)): set,
    /// cancel, feedback, for a non-real-time thread. Valid for the controller's whole life;
    /// refused while not configured. Cheap (an `Arc` clone).
    pub fn trajectory_handle(&self) -> TrajectoryHandle {
        TrajectoryHandle::new(self.trajectories.clone())
    }

    /// [`TrajectoryHandle::set_trajectory`] on this controller's channel (not real-time:
    /// validates and copies on the calling thread).
    pub fn set_trajectory(
        &self,
        trajectory: &crate::trajectory::JointTrajectory,
    ) -> Result<crate::trajectory::TrajectoryId, crate::trajectory::TrajectoryError> {
        self.trajectory_handle().set_trajectory(trajectory)
    }

    /// A handle for reading and changing parameters from a non-real-time thread. Cheap (an
    /// `Arc` clone).
    pub fn parameter_handle(&self) -> ParameterHandle {
        ParameterHandle::new(self.params.clone(), self.state_mirror.clone())
    }

    /// A reader of the latest diagnostics, for a non-real-time thread: it never waits for
    /// `update()`. Cheap (an `Arc` clone).
    pub fn diagnostics_reader(&self) -> DiagnosticsReader {
        DiagnosticsReader::new(self.diagnostics_shared.clone())
    }

    // ---------------------------------------------------------------- inspection

    /// The validated configuration (`None` when not configured).
    pub fn config(&self) -> Option<&MpcConfig> {
        self.rt.as_ref().map(|r| &r.config)
    }

    /// The diagnostics of the last cycle (`None` when not configured): after configure all
    /// zeros but the header; `on_activate` writes the initial state (as state and reference)
    /// and `u₋₁` into it. See [`mpc_diagnostics`] for the layout.
    pub fn diagnostics(&self) -> Option<&Diagnostics> {
        self.rt.as_ref().map(|r| &r.diagnostics)
    }

    /// The summary of the last cycle since activation (`None` before the first, or when not
    /// configured).
    pub fn last_cycle(&self) -> Option<CycleReport> {
        self.rt.as_ref().and_then(|r| r.last)
    }

    /// Counters since activation (zeros when not configured).
    pub fn stats(&self) -> ControllerStats {
        self.rt.as_ref().map(|r| r.stats).unwrap_or_default()
    }

    /// The last command written (or `u₋₁` right after activation, zeros before the first;
    /// `None` when not configured).
    pub fn last_command(&self) -> Option<&[f64]> {
        self.rt.as_ref().map(|r| r.last_command.as_slice())
    }

    /// The reference in force: `reference_dim` values (a setpoint: nx for a state, the
    /// output-space dimension with outputs) or N of them (a trajectory).
    pub fn reference(&self) -> Option<&[f64]> {
        self.rt.as_ref().map(|r| &r.reference[..r.reference_len])
    }

    /// The weights the solver uses now (a retune shows here after the cycle that applied it).
    pub fn weights(&self) -> Option<&Weights> {
        self.rt.as_ref().map(|r| r.solver.weights())
    }

    /// The solver (for the plan `inputs()`, `predicted_states()`, `slacks()` of the last
    /// solve).
    pub fn solver(&self) -> Option<&dyn MpcSolver> {
        self.rt.as_ref().map(|r| r.solver.as_ref())
    }
}

/// Checks a time-varying `prediction_model` against the linearizer and the solver, and
/// moves the linearizer into its runtime storage (only when everything fits, so that a
/// failed configure keeps it).
fn relinearization(
    linearizer: &mut Option<Box<dyn Linearizer>>,
    config: &MpcConfig,
    solver: &dyn MpcSolver,
) -> Result<Option<Relinearization>, ControllerError> {
    let mode = config.prediction_model;
    if !mode.is_time_varying() {
        return Ok(None);
    }
    let field = "prediction_model";
    let Some(lin) = linearizer.as_ref() else {
        return Err(ConfigError::new(field, format!(
            "`{}` re-linearises every cycle and needs a linearizer: supply one with MpcController::set_linearizer (e.g. model_urdf's), or use `fixed`",
            mode.name()
        )).into());
    };
    if (lin.nx(), lin.nu()) != (config.nx(), config.nu()) {
        return Err(ConfigError::new(field, format!(
            "the linearizer has nx = {}, nu = {}; the configuration has nx = {}, nu = {} (Q_diag, R_diag)",
            lin.nx(), lin.nu(), config.nx(), config.nu()
        )).into());
    }
    if !solver.supports_model_update() {
        return Err(ConfigError::new(field, format!(
            "the solver built for this configuration cannot take a new model every cycle (prediction_model `{}`); the built-in formulations can, a custom SolverBuilder must build with QpMpc::time_varying",
            mode.name()
        )).into());
    }
    let lin = linearizer.take().expect("checked above");
    match Relinearization::new(
        mode,
        config.relinearize,
        lin,
        config.spec.horizon,
        config.control_period,
        config.dt,
    ) {
        Ok(r) => Ok(Some(r)),
        Err((lin, e)) => {
            *linearizer = Some(lin);
            Err(ConfigError::new(field, e.to_string()).into())
        }
    }
}

/// Builds the solver for `config` (its `control_period` fixes the prediction grid) and
/// checks its sizes against the configuration.
fn build_solver(
    builder: &dyn SolverBuilder,
    model: &Arc<dyn ModelBase>,
    config: &MpcConfig,
) -> Result<Box<dyn MpcSolver>, ControllerError> {
    // The build's own checks name the spec's fields: say the parameter's.
    let solver = builder
        .build(Arc::clone(model), config)
        .map_err(|e| match e {
            ControllerError::Config(e) => ControllerError::Config(parameter_error(e)),
            other => other,
        })?;
    let dims = solver.dims();
    let expected = config.spec.dims(config.nx(), config.nu());
    if dims != expected {
        return Err(SolverError::InvalidData(format!(
            "the solver was built with sizes {dims:?}, the configuration needs {expected:?}"
        ))
        .into());
    }
    Ok(solver)
}

fn check_values(what: &'static str, v: &[f64], len: usize) -> Result<(), ControllerError> {
    if v.len() != len {
        return Err(ControllerError::Length {
            what,
            expected: len,
            got: v.len(),
        });
    }
    if let Some(index) = v.iter().position(|x| !x.is_finite()) {
        return Err(ControllerError::NonFinite {
            what,
            index,
            value: v[index],
        });
    }
    Ok(())
}

/// The reference that holds where the robot is: the state itself, or with an output-space
/// reference the outputs of stage 0 at it (`C₀ x + D₀ u`). Writes the first
/// `reference_dim` values of `out`. No allocation.
fn hold_reference(spec: &mpc_traits::mpc::MpcSpec, x: &[f64], u: &[f64], out: &mut [f64]) {
    match spec.general.output.as_ref() {
        Some(o) if !spec.state_tracks_reference() => {
            let dim = spec.reference_dim(x.len());
            o.output_at(0, x, u, &mut out[..dim]);
        }
        _ => out[..x.len()].copy_from_slice(x),
    }
}

/// Why a configuration takes no joint trajectories (`None`: it takes them).
fn trajectories_unavailable(config: &MpcConfig) -> Option<&'static str> {
    if config.joints.is_empty() {
        Some("the controller has no joints (joints: []), so a trajectory has nothing to name")
    } else if !config.spec.state_tracks_reference() {
        Some("the reference is in output space (C_data with output_reference: outputs); trajectories set a state reference")
    } else if config.trajectory.max_points == 0 {
        Some("trajectory_max_points is 0")
    } else {
        None
    }
}

fn check_joints(joints: &[String], nx: usize, nu: usize) -> Result<(), ConfigError> {
    if joints.is_empty() {
        return Ok(());
    }
    if joints.len() != nu {
        return Err(ConfigError::new(
            "joints",
            format!(
                "{} joints claim {} effort commands, but the model has nu = {nu} inputs (R_diag)",
                joints.len(),
                joints.len()
            ),
        ));
    }
    if 2 * joints.len() != nx {
        return Err(ConfigError::new(
            "joints",
            format!(
                "each joint gives a position and a velocity state: {} joints make nx = {}, but the model has nx = {nx} (Q_diag)",
                joints.len(),
                2 * joints.len()
            ),
        ));
    }
    for (i, j) in joints.iter().enumerate() {
        if joints[..i].contains(j) {
            return Err(ConfigError::new(
                format!("joints[{i}]"),
                format!("joint `{j}` is listed twice"),
            ));
        }
    }
    Ok(())
}
