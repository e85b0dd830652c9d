//! General terms whose values change every cycle ([`StageTerms`]): the provider, the working
//! copy it writes into, and the hand-over to the solver before each solve.
//!
//! At configure the configured general terms (`C_data`, `G_data`, … or an `MpcSpec` in code)
//! fix the structure; every per-stage value is given once per stage so that the provider can
//! set each stage on its own ([`GeneralTerms::per_stage`]). In each cycle, after the model
//! for the cycle is installed and before the solve, the provider writes the cycle's values
//! into the working copy — it sees the state, `u₋₁` and the last usable plan, shifted by the
//! steps it has aged — and the solver takes them
//! ([`MpcSolver::update_general`](mpc_traits::mpc::MpcSolver::update_general)). A provider
//! error or a refusal makes the cycle fall back ([`FallbackReason::StageTerms`]) with the
//! solver's values unchanged. Everything here is allocation-free after configure.

use crate::cycle::FallbackReason;
use mpc_traits::mpc::{MpcSolver, MpcSpec};
use mpc_traits::terms::{GeneralTerms, StagePoint, StageTerms};
use mpc_traits::ConfigError;

/// The provider and the terms it writes, from configure to cleanup.
pub(crate) struct StageTermsRuntime {
    provider: Box<dyn StageTerms>,
    terms: GeneralTerms,
}

/// Prepares `spec` for a provider (every per-stage value once per stage) and checks that
/// there are general terms for it to update. Allocates (configure).
pub(crate) fn prepare_spec(spec: &mut MpcSpec) -> Result<(), ConfigError> {
    if spec.general.is_empty() {
        return Err(ConfigError::new(
            "G_data",
            "stage terms were supplied in code (set_stage_terms) but no general terms are configured: give the outputs (C_data, W_data) or rows (G_data, constraint_lower, constraint_upper) whose values it updates, to fix their structure",
        ));
    }
    spec.general = spec.general.per_stage(spec.horizon);
    Ok(())
}

impl StageTermsRuntime {
    /// The runtime for `provider` and a solver built from `spec` (prepared by
    /// [`prepare_spec`]); refused when the solver cannot take new values. Allocates
    /// (configure).
    pub(crate) fn new(
        provider: Box<dyn StageTerms>,
        spec: &MpcSpec,
        solver: &dyn MpcSolver,
    ) -> Result<Self, (Box<dyn StageTerms>, ConfigError)> {
        if !solver.supports_general_update() {
            let e = ConfigError::new(
                "formulation",
                format!(
                    "stage terms that change every cycle (set_stage_terms) need a solver that takes new general-term values: `{}` on this formulation does not (use solver: riccati, or formulation: sparse)",
                    solver.backend()
                ),
            );
            return Err((provider, e));
        }
        Ok(Self {
            provider,
            terms: spec.general.clone(),
        })
    }

    /// The provider back (cleanup).
    pub(crate) fn into_provider(self) -> Box<dyn StageTerms> {
        self.provider
    }

    /// This cycle's values, computed by the provider at `at` into the working copy. No
    /// allocation (the provider's contract).
    pub(crate) fn compute(&mut self, at: &StagePoint<'_>) -> Result<(), FallbackReason> {
        self.provider
            .update(at, &mut self.terms)
            .map_err(|_| FallbackReason::StageTerms)
    }

    /// Hands the values [`compute`](Self::compute)d to `solver`. No allocation.
    pub(crate) fn hand_over(&self, solver: &mut dyn MpcSolver) -> Result<(), FallbackReason> {
        solver
            .update_general(&self.terms)
            .map_err(|_| FallbackReason::StageTerms)
    }
}
