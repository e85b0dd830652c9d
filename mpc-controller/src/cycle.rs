//! What one `update()` decided, for the caller (and tests) to inspect without parsing the
//! diagnostics array.

use mpc_traits::mpc::WarmStart;
use mpc_traits::solver::SolverStatus;
use std::time::Duration;

/// Where this cycle's command came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandSource {
    /// `u₀` of an optimal solve.
    Optimal,
    /// `u₀` of an early-stopped solve whose residuals were under `approx_primal_tol` /
    /// `approx_dual_tol` (diagnostics: approximate flag).
    Approximate,
    /// Step `k ≥ 1` of the last good plan, the one meant for now (`k = 1 + ⌊(c−1)·T/dt⌋`
    /// after `c` failed periods: `u₁` for the first `dt/T` of them when the loop runs faster
    /// than 1/dt), projected onto the limits (fallback; diagnostics: hold flag).
    PlanStep(usize),
    /// The last applied command, held (fallback once the plan is exhausted or there is none;
    /// diagnostics: hold flag).
    Hold,
}

impl CommandSource {
    /// True for the fallback sources (hold flag set).
    pub fn is_fallback(self) -> bool {
        matches!(self, Self::PlanStep(_) | Self::Hold)
    }
}

/// Why the solution was not used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FallbackReason {
    /// The solver ended with this status and the residuals did not qualify as approximate.
    Solver(SolverStatus),
    /// The solution had a NaN or infinite input.
    NonFiniteSolution,
    /// The solution's `u₀` was outside the input / rate limits by more than the tolerance.
    OutsideLimits,
    /// A state interface value was NaN or infinite (no solve ran).
    NonFiniteState,
    /// The state slice had the wrong length (no solve ran).
    StateLength,
    /// The solver (or the estimator's input offset) refused the cycle's input (no usable
    /// solve).
    SolverMisuse,
    /// The time-varying prediction model could not be linearised or installed for this
    /// cycle (no solve ran).
    ModelUpdate,
    /// The cycle's general terms could not be computed (the `StageTerms` provider failed)
    /// or the solver refused them (no solve ran).
    StageTerms,
}

/// The summary of one `update()`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleReport {
    /// Cycles since activation, from 0 (diagnostics `j+8`).
    pub cycle_index: u64,
    /// Where the command came from.
    pub source: CommandSource,
    /// Why the fallback was used (`None` when the solution was used).
    pub fallback_reason: Option<FallbackReason>,
    /// The solver's status (`Unsolved` when no solve ran).
    pub status: SolverStatus,
    /// How the solve was started (`None` when no solve ran).
    pub warm_start: Option<WarmStart>,
    /// Compute time of the whole `update()`.
    pub compute_time: Duration,
    /// From the start of `update()` to the command written: the *feedback* (with a fixed or
    /// `at_state` model, all of it but the diagnostics).
    pub feedback_time: Duration,
    /// After the command was written, the *preparation* of the next cycle's model
    /// (`along_plan`: linearisation along the plan, condensing, factorisation); zero
    /// otherwise.
    pub preparation_time: Duration,
    /// `compute_time` exceeded the expected period.
    pub deadline_missed: bool,
    /// A retune was applied at the start of this cycle.
    pub retune_applied: bool,
    /// A new reference was picked up at the start of this cycle.
    pub reference_updated: bool,
}

/// Counters since activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ControllerStats {
    /// `update()` calls that ran a cycle (including fault cycles; a call refused before the
    /// cycle — not active, a command slice of the wrong length — is not counted).
    pub cycles: u64,
    /// Cycles whose command was an optimal solution.
    pub optimal: u64,
    /// Cycles whose command was an approximate solution.
    pub approximate: u64,
    /// Cycles whose command was a fallback (plan step or hold).
    pub fallbacks: u64,
    /// Cycles that exceeded the expected period.
    pub deadline_misses: u64,
    /// `update()` calls that returned an error while active (bad interface data, solver
    /// misuse, `max_consecutive_failures` reached), a command slice of the wrong length
    /// included.
    pub faults: u64,
    /// Retunes applied.
    pub retunes_applied: u64,
    /// Retunes the solver refused at apply time (a bug in the tuner; the old weights stay).
    pub retune_errors: u64,
    /// References picked up.
    pub references_received: u64,
}
