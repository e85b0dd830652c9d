//! The MPC problem, independent of how it is turned into a QP, and the [`MpcSolver`] trait the
//! controller talks to.
//!
//! # The problem solved every cycle
//!
//! Given the measured state `x₀`, the last applied input `u₋₁`, the time `T` since it was
//! applied (the control period) and references `r₁ … r_N`:
//!
//! ```text
//! min  Σ_{k=1..N} (x_k − r_k)ᵀ Q (x_k − r_k)  +  (x_N − r_N)ᵀ P_N (x_N − r_N)
//!    + Σ_{k=0..N−1} [ u_kᵀ R u_k + Δu_kᵀ S Δu_k ]  +  ρ₁ Σ ε  +  ρ₂ Σ ε²
//! s.t. x_{k+1} = A_k x_k + B_k u_k + c_k                      k = 0..N−1
//!      x_lo[i] ≤ x_k[i] ≤ x_hi[i]                 hard i,     k = 1..N
//!      x_lo[i] − ε_{k,i} ≤ x_k[i] ≤ x_hi[i] + ε_{k,i},  ε ≥ 0   soft i,  k = 1..N
//!      u_lo ≤ u_k ≤ u_hi                                       k = 0..N−1
//!      σ·Δ_lo ≤ u_0 − u_{−1} ≤ σ·Δ_hi,   σ = T/dt
//!      Δ_lo ≤ u_k − u_{k−1} ≤ Δ_hi                             k = 1..N−1
//! ```
//!
//! with `Δu_k = u_k − u_{k−1}`. `Δ = rate·dt` bounds the change over one prediction step; the
//! first change spans the time between the last applied command and this one, so its bound is
//! `rate·T = σ·Δ` ([`MpcInput::first_step_scale`], [`MpcSpec::rate_interval`]). At `T = dt`,
//! `σ = 1` and every row is the same. No ½ factors: the cost is exactly as written (the QP's
//! `½ zᵀPz` therefore carries `P = 2·(…)`). Reported objectives are this full cost, constants
//! (`rᵀQr` terms) included, so that formulations can be compared directly.
//!
//! An OCP-structured backend (e.g. a Riccati interior point) can implement [`MpcSolver`]
//! straight from an [`MpcSpec`] and a model, without going through a QP.

use crate::check::check_interval;
use crate::error::{ConfigError, SolverError};
use crate::solver::SolveInfo;
pub use crate::terms::GeneralTerms;
use std::time::Duration;

/// Diagonal weights; the live-retunable part of the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Weights {
    /// State weight diagonal (length nx).
    pub q: Vec<f64>,
    /// Input weight diagonal (length nu).
    pub r: Vec<f64>,
    /// Input-rate weight diagonal (length nu).
    pub s: Vec<f64>,
}

impl Weights {
    /// Checks lengths and that every weight is finite and ≥ 0 (`R` > 0 is not required when
    /// `S` or the dynamics make the QP strictly convex, but a fully zero `R` and `S` is refused).
    /// Returns the first problem as a [`ConfigError`] naming `weights.q`, `weights.r` or
    /// `weights.s` (with the index). `O(nx + nu)`; allocates only an error's text.
    pub fn validate(&self, nx: usize, nu: usize) -> Result<(), ConfigError> {
        for (field, v, len) in [
            ("weights.q", &self.q, nx),
            ("weights.r", &self.r, nu),
            ("weights.s", &self.s, nu),
        ] {
            if v.len() != len {
                return Err(ConfigError::new(
                    field,
                    format!(
                        "expected {len} values (one per {}), got {}",
                        if field == "weights.q" {
                            "state"
                        } else {
                            "input"
                        },
                        v.len()
                    ),
                ));
            }
            if let Some(i) = v.iter().position(|w| !(w.is_finite() && *w >= 0.0)) {
                return Err(ConfigError::new(
                    format!("{field}[{i}]"),
                    format!("weights must be finite and ≥ 0, got {}", v[i]),
                ));
            }
        }
        for j in 0..nu {
            if self.r[j] == 0.0 && self.s[j] == 0.0 {
                return Err(ConfigError::new(
                    format!("weights.r[{j}]"),
                    "the input weight and the rate weight are both 0 for this input: the QP would not be strictly convex",
                ));
            }
        }
        Ok(())
    }
}

/// Terminal weight `P_N`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TerminalCost {
    /// `P_N = 0`.
    None,
    /// `P_N = factor · Q`.
    ScaledQ(f64),
    /// `P_N = P_∞ − Q` where `P_∞` solves the discrete algebraic Riccati equation of
    /// `(A, B, Q, R)`, so that `Q + P_N = P_∞`: the cost-to-go of the unconstrained infinite
    /// horizon LQR. Requires an LTI model.
    Dare,
}

/// Penalty of the soft-constraint slacks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlackPenalty {
    /// Linear weight ρ₁ (`slack_rho_1`): exact penalty when larger than the constraint's dual.
    pub rho1: f64,
    /// Quadratic weight ρ₂ (`slack_rho_2`): keeps the QP strictly convex in ε.
    pub rho2: f64,
}

/// Everything but the model that defines the MPC problem.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcSpec {
    /// Prediction horizon N.
    pub horizon: usize,
    /// Stage weights.
    pub weights: Weights,
    /// Terminal weight.
    pub terminal: TerminalCost,
    /// State lower bounds (length nx; `-inf` = none).
    pub state_lower: Vec<f64>,
    /// State upper bounds (length nx; `+inf` = none).
    pub state_upper: Vec<f64>,
    /// State indices whose bounds are soft (each gets one slack per step).
    pub soft_indices: Vec<usize>,
    /// Slack penalty.
    pub slack: SlackPenalty,
    /// Input lower bounds (length nu).
    pub input_lower: Vec<f64>,
    /// Input upper bounds (length nu).
    pub input_upper: Vec<f64>,
    /// Lower bound of `u_k − u_{k−1}` per prediction step (length nu; `rate·dt`). The first
    /// change, `u_0 − u_{−1}`, is scaled by [`MpcInput::first_step_scale`]: see
    /// [`rate_interval`](Self::rate_interval).
    pub delta_lower: Vec<f64>,
    /// Upper bound of `u_k − u_{k−1}` per prediction step (length nu; `rate·dt`).
    pub delta_upper: Vec<f64>,
    /// The general terms ([`crate::terms`]): an output cost with full weights, general rows,
    /// a terminal set, a full rate weight, soft rows. `GeneralTerms::default()` (none) is
    /// the problem above alone.
    pub general: GeneralTerms,
}

impl MpcSpec {
    /// Slacks per step: one per soft state index ([`soft_indices`](Self::soft_indices)),
    /// then one per soft general row ([`GeneralTerms::soft_rows`]).
    pub fn n_soft(&self) -> usize {
        self.soft_indices.len() + self.general.soft_rows().len()
    }

    /// Slacks of the soft terminal rows ([`GeneralTerms::soft_terminal_rows`]), after the
    /// `N · n_soft` per-step slacks.
    pub fn n_soft_terminal(&self) -> usize {
        self.general.soft_terminal_rows().len()
    }

    /// Reference values per step: `nx` (a state), or the output-space dimension of the
    /// output cost ([`crate::terms::ReferenceSpace`]).
    pub fn reference_dim(&self, nx: usize) -> usize {
        self.general
            .output
            .as_ref()
            .map_or(nx, |o| o.reference_dim(nx))
    }

    /// True when the diagonal state weight and `P_N` track the reference (a state-space
    /// reference); false when the reference is in output space and they weigh `x` itself.
    pub fn state_tracks_reference(&self) -> bool {
        !matches!(
            self.general.output.as_ref().map(|o| o.reference),
            Some(crate::terms::ReferenceSpace::Outputs { .. })
        )
    }

    /// The sizes of this problem for a model of `nx` states and `nu` inputs.
    pub fn dims(&self, nx: usize, nu: usize) -> MpcDims {
        MpcDims {
            nx,
            nu,
            horizon: self.horizon,
            n_soft: self.n_soft(),
            n_soft_terminal: self.n_soft_terminal(),
            reference_dim: self.reference_dim(nx),
        }
    }

    /// Bounds of `u_k[j] − u_{k−1}[j]`: `[Δ_lo, Δ_hi]` between prediction steps (`k ≥ 1`),
    /// `first_step_scale · [Δ_lo, Δ_hi]` for `k = 0`, whose change spans one control period
    /// `T` rather than `dt` (`first_step_scale = T/dt`, see [`MpcInput::first_step_scale`]).
    /// The one place this scaling is written: the QP formulations and the controller's command
    /// guard both call it. Infinite bounds stay infinite (the scale is > 0).
    ///
    /// ```
    /// # use mpc_traits::mpc::*;
    /// # let spec = MpcSpec {
    /// #     horizon: 2,
    /// #     weights: Weights { q: vec![1.0], r: vec![1.0], s: vec![0.0] },
    /// #     terminal: TerminalCost::None,
    /// #     state_lower: vec![f64::NEG_INFINITY],
    /// #     state_upper: vec![f64::INFINITY],
    /// #     soft_indices: vec![],
    /// #     slack: SlackPenalty { rho1: 0.0, rho2: 1.0 },
    /// #     input_lower: vec![-3.0],
    /// #     input_upper: vec![3.0],
    /// #     delta_lower: vec![-0.1], // 10 N·m/s · dt = 0.01 s
    /// #     delta_upper: vec![0.1],
    /// #     general: Default::default(),
    /// # };
    /// // A 1 kHz loop with dt = 0.01: the first change may be 10 N·m/s · 1 ms.
    /// let (lo, hi) = spec.rate_interval(0, 0, 0.1);
    /// assert!((lo + 0.01).abs() < 1e-15 && (hi - 0.01).abs() < 1e-15);
    /// assert_eq!(spec.rate_interval(0, 1, 0.1), (-0.1, 0.1));
    /// ```
    pub fn rate_interval(&self, j: usize, k: usize, first_step_scale: f64) -> (f64, f64) {
        let (lo, hi) = (self.delta_lower[j], self.delta_upper[j]);
        if k == 0 {
            (lo * first_step_scale, hi * first_step_scale)
        } else {
            (lo, hi)
        }
    }

    /// Checks every length, interval and weight against the model size, naming the field of
    /// this struct (`weights.q[2]`, `delta_lower`, `soft_indices[0]`, `general.rows.g`; the
    /// configuration maps them to its parameter names). Returns the first problem found as a
    /// [`ConfigError`]; `Ok` means the spec is well-formed (a solver may still refuse what it
    /// cannot factor, e.g. a `dare` terminal weight without a solution). Cost: one pass over
    /// the spec's values and [`GeneralTerms::validate`](crate::terms::GeneralTerms::validate)'s
    /// checks of the general terms (configure time).
    pub fn validate(&self, nx: usize, nu: usize) -> Result<(), ConfigError> {
        if self.horizon == 0 {
            return Err(ConfigError::new("horizon", "must be at least 1"));
        }
        self.weights.validate(nx, nu)?;
        self.validate_bounds(nx, nu)?;
        self.validate_soft_indices(nx)?;
        self.validate_penalties()?;
        self.general.validate(nx, nu, self.horizon)
    }

    /// The state, input and rate intervals: lengths, order, rates containing 0, finite inputs.
    /// `O(nx + nu)`.
    fn validate_bounds(&self, nx: usize, nu: usize) -> Result<(), ConfigError> {
        check_interval(
            "state_lower",
            "state_upper",
            &self.state_lower,
            &self.state_upper,
            nx,
        )?;
        check_interval(
            "input_lower",
            "input_upper",
            &self.input_lower,
            &self.input_upper,
            nu,
        )?;
        check_interval(
            "delta_lower",
            "delta_upper",
            &self.delta_lower,
            &self.delta_upper,
            nu,
        )?;
        for (j, (lo, hi)) in self.delta_lower.iter().zip(&self.delta_upper).enumerate() {
            if *lo > 0.0 || *hi < 0.0 {
                return Err(ConfigError::new(
                    format!("delta_lower[{j}]"),
                    "the rate interval must contain 0, or holding an input would be infeasible",
                ));
            }
        }
        for (j, (lo, hi)) in self.input_lower.iter().zip(&self.input_upper).enumerate() {
            if !lo.is_finite() || !hi.is_finite() {
                return Err(ConfigError::new(
                    format!("input_lower[{j}]"),
                    "input bounds must be finite (they are what the actuator can do)",
                ));
            }
        }
        Ok(())
    }

    /// `soft_indices`: in range, listed once, each with a finite bound to soften.
    fn validate_soft_indices(&self, nx: usize) -> Result<(), ConfigError> {
        let mut seen = vec![false; nx];
        for (k, &i) in self.soft_indices.iter().enumerate() {
            if i >= nx {
                return Err(ConfigError::new(
                    format!("soft_indices[{k}]"),
                    format!("state index {i} is out of range 0..{nx}"),
                ));
            }
            if seen[i] {
                return Err(ConfigError::new(
                    format!("soft_indices[{k}]"),
                    format!("state index {i} is listed twice"),
                ));
            }
            seen[i] = true;
            if !self.state_lower[i].is_finite() && !self.state_upper[i].is_finite() {
                return Err(ConfigError::new(
                    format!("soft_indices[{k}]"),
                    format!("state {i} is soft but has no finite bound to soften"),
                ));
            }
        }
        Ok(())
    }

    /// The slack penalties and the terminal cost scale.
    fn validate_penalties(&self) -> Result<(), ConfigError> {
        let SlackPenalty { rho1, rho2 } = self.slack;
        if !(rho1.is_finite() && rho1 >= 0.0) {
            return Err(ConfigError::new(
                "slack.rho1",
                format!("must be finite and ≥ 0, got {rho1}"),
            ));
        }
        if !(rho2.is_finite() && rho2 > 0.0) && self.n_soft() > 0 {
            return Err(ConfigError::new(
                "slack.rho2",
                format!("must be finite and > 0 (keeps the QP strictly convex in the slacks), got {rho2}"),
            ));
        }
        match self.terminal {
            TerminalCost::ScaledQ(f) if !(f.is_finite() && f >= 0.0) => Err(ConfigError::new(
                "terminal.scale",
                format!("must be finite and ≥ 0, got {f}"),
            )),
            _ => Ok(()),
        }
    }
}

/// Which QP formulation a QP backend is paired with (`formulation`): the problem stated over
/// the inputs alone, or over inputs and states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FormulationKind {
    /// States substituted out; `z = [U, ε]`; Hessian cached.
    Condensed,
    /// States kept as variables, dynamics as equality rows.
    Sparse,
}

impl FormulationKind {
    /// Parses `condensed | sparse`.
    pub fn parse(s: &str) -> Result<Self, ConfigError> {
        match s {
            "condensed" => Ok(Self::Condensed),
            "sparse" => Ok(Self::Sparse),
            other => Err(ConfigError::new(
                "formulation",
                format!("unknown formulation `{other}`; expected condensed | sparse"),
            )),
        }
    }
    /// The config spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::Condensed => "condensed",
            Self::Sparse => "sparse",
        }
    }
}

/// Sizes of an MPC problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MpcDims {
    /// States.
    pub nx: usize,
    /// Inputs.
    pub nu: usize,
    /// Horizon N.
    pub horizon: usize,
    /// Slacks per step.
    pub n_soft: usize,
    /// Slacks of the soft terminal rows (once, after the per-step ones).
    pub n_soft_terminal: usize,
    /// Reference values per step (`nx`, or the output-space dimension).
    pub reference_dim: usize,
}

impl MpcDims {
    /// Length of [`MpcSolver::slacks`]: `N · n_soft + n_soft_terminal`.
    pub fn slack_len(&self) -> usize {
        self.horizon * self.n_soft + self.n_soft_terminal
    }
}

/// The per-cycle data.
#[derive(Debug, Clone, Copy)]
pub struct MpcInput<'a> {
    /// Measured state, length nx.
    pub x0: &'a [f64],
    /// Either one setpoint (`reference_dim` values, used for every step: `nx` for a state,
    /// or the output-space dimension with an output cost) or a trajectory `r₁ … r_N`
    /// (N·reference_dim values, step-major), `r_k` for the prediction grid's time `t_k`
    /// (`t₁ = T`, then steps of `dt`; docs/formulation.md).
    pub reference: &'a [f64],
    /// Last applied input `u₋₁`, length nu.
    pub u_prev: &'a [f64],
    /// `T/dt`: the time between `u₋₁` and `u₀` (the control period `T`) in prediction steps.
    /// The first rate row allows `first_step_scale · [Δ_lo, Δ_hi]` ([`MpcSpec::rate_interval`]).
    /// `1.0` when the loop runs at `1/dt`; `0.1` at 1 kHz with `dt = 0.01`. Finite and > 0.
    pub first_step_scale: f64,
    /// The input reference `ū₀ … ū_{N−1}` that the diagonal input weight `R` weighs the inputs
    /// around: the stage cost is `w_k (u_k − ū_k)ᵀ R (u_k − ū_k)`. Empty: `ū = 0` (`R` weighs
    /// the input itself); `nu` values: one for every stage; `N·nu` values (step-major): one per
    /// stage. A feed-forward such as the effort that holds the reference against gravity
    /// (docs/formulation.md) lets `R` damp the input without pulling the plan off the
    /// reference. Finite.
    pub input_reference: &'a [f64],
}

/// [`MpcInput::plan_age_steps`] from the first step's scale `σ` alone, for a caller that has
/// no whole input (the controller, before a stage-terms provider linearises along the plan):
/// `σ` rounded to the nearest integer. Constant time; a NaN or negative `σ` gives 0 and a huge
/// one saturates (`validate` refuses σ ≤ 0 or not finite).
///
/// ```
/// assert_eq!(mpc_traits::mpc::plan_age_steps(0.6), 1);
/// ```
pub fn plan_age_steps(first_step_scale: f64) -> usize {
    // `as` saturates: a huge σ means "older than the horizon", which the shift handles.
    (first_step_scale + 0.5).floor() as usize
}

impl MpcInput<'_> {
    /// How many prediction steps the previous cycle's plan has aged: `σ = first_step_scale`
    /// rounded to the nearest integer. The warm start shifts the previous solution by this
    /// many steps, so that its step `k` is the plan's value nearest in time to this cycle's
    /// step `k`: one step at `T = dt`, none at 1 kHz with `dt = 10 ms` (the plan is only a
    /// tenth of a step old), two at `T = 2·dt`. Shifting one step every cycle regardless
    /// would run the guess ahead of time by `1 − σ` steps a cycle.
    ///
    /// ```
    /// # use mpc_traits::mpc::MpcInput;
    /// let at = |s| MpcInput { x0: &[], reference: &[], u_prev: &[], first_step_scale: s, input_reference: &[] };
    /// assert_eq!(at(1.0).plan_age_steps(), 1);
    /// assert_eq!(at(0.1).plan_age_steps(), 0);
    /// assert_eq!(at(0.6).plan_age_steps(), 1);
    /// assert_eq!(at(2.0).plan_age_steps(), 2);
    /// ```
    pub fn plan_age_steps(&self) -> usize {
        plan_age_steps(self.first_step_scale)
    }

    /// Writes the reference of every step `r₁ … r_N` into `out` (`horizon · dim` values, `dim`
    /// = [`MpcDims::reference_dim`]): the trajectory as given, or — for a single setpoint, or
    /// with `preview` off — its first `dim` values repeated. The one expansion every MPC
    /// solver uses. No allocation.
    pub fn expand_reference(&self, nx: usize, preview: bool, out: &mut [f64]) {
        let r = self.reference;
        if r.len() == nx || !preview {
            for step in out.chunks_exact_mut(nx) {
                step.copy_from_slice(&r[..nx]);
            }
        } else {
            out.copy_from_slice(r);
        }
    }

    /// Writes the input reference of every stage `ū₀ … ū_{N−1}` into `out` (`horizon · nu`
    /// values): zeros when [`input_reference`](Self::input_reference) is empty, its `nu` values
    /// repeated, or the trajectory as given. No allocation; the lengths must be
    /// [`validate`](Self::validate)d.
    ///
    /// ```
    /// # use mpc_traits::mpc::MpcInput;
    /// let input = MpcInput { x0: &[], reference: &[], u_prev: &[], first_step_scale: 1.0,
    ///     input_reference: &[0.5] };
    /// let mut out = [9.0; 3];
    /// input.expand_input_reference(&mut out);
    /// assert_eq!(out, [0.5; 3]);
    /// ```
    pub fn expand_input_reference(&self, out: &mut [f64]) {
        let r = self.input_reference;
        if r.is_empty() {
            out.fill(0.0);
        } else if r.len() == out.len() {
            out.copy_from_slice(r);
        } else {
            for step in out.chunks_exact_mut(r.len()) {
                step.copy_from_slice(r);
            }
        }
    }

    /// Checks lengths and finiteness against `dims`, naming the field: refused with
    /// [`SolverError::Dimension`] or [`SolverError::InvalidData`]. `O(N·(reference_dim + nu)
    /// + nx)`, no allocation unless refused.
    pub fn validate(&self, dims: MpcDims) -> Result<(), SolverError> {
        let d = |what, expected, got| SolverError::Dimension {
            what,
            expected,
            got,
        };
        if self.x0.len() != dims.nx {
            return Err(d("x0", dims.nx, self.x0.len()));
        }
        if self.u_prev.len() != dims.nu {
            return Err(d("u_prev", dims.nu, self.u_prev.len()));
        }
        let (r, dim) = (self.reference.len(), dims.reference_dim);
        if r != dim && r != dim * dims.horizon {
            return Err(d(
                "reference (one setpoint of reference_dim values, or N of them)",
                dim * dims.horizon,
                r,
            ));
        }
        let ur = self.input_reference.len();
        if ur != 0 && ur != dims.nu && ur != dims.nu * dims.horizon {
            return Err(d(
                "input_reference (empty, nu values, or N·nu of them)",
                dims.nu * dims.horizon,
                ur,
            ));
        }
        for (what, v) in [
            ("x0", self.x0),
            ("reference", self.reference),
            ("u_prev", self.u_prev),
            ("input_reference", self.input_reference),
        ] {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(SolverError::InvalidData(format!(
                    "{what}[{i}] is not finite"
                )));
            }
        }
        if !(self.first_step_scale.is_finite() && self.first_step_scale > 0.0) {
            return Err(SolverError::InvalidData(format!(
                "first_step_scale must be finite and > 0 (control period / dt), got {}",
                self.first_step_scale
            )));
        }
        Ok(())
    }
}

/// How the solve was started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WarmStart {
    /// From scratch: first cycle, or after [`MpcSolver::reset`].
    Cold,
    /// From the previous solution, shifted by the steps the plan has aged
    /// ([`MpcInput::plan_age_steps`]: one at `T = dt`, none at 1 kHz with `dt = 10 ms`).
    Shifted,
    /// Cold because the previous solve failed.
    ColdAfterFailure,
    /// Cold because the shifted previous solution had a non-finite value.
    ColdAfterNonFinite,
}

/// What one MPC solve reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcOutcome {
    /// The backend's report.
    pub info: SolveInfo,
    /// How it was started.
    pub warm_start: WarmStart,
    /// Full MPC cost at the returned iterate (constants included).
    pub cost: f64,
    /// Time spent refreshing the QP data (linear term, bounds, warm start) before the solve.
    pub refresh_time: Duration,
}

/// Prepared data for a retune, built off the real-time thread by a [`WeightTuner`] and applied
/// on it by [`MpcSolver::apply_weights`] (a copy, no allocation).
#[derive(Debug, Clone, PartialEq)]
pub struct WeightUpdate {
    /// The new weights.
    pub weights: Weights,
    /// Formulation-specific derived data (Hessian values, linear-term maps, terminal weight).
    pub data: Vec<f64>,
}

/// Turns new weights into a [`WeightUpdate`]; lives on a non-real-time thread.
pub trait WeightTuner: Send {
    /// A correctly sized update buffer (allocates; call once per buffer at configure).
    fn new_update(&self) -> WeightUpdate;
    /// Validates `weights` ([`Weights::validate`], and what the structure needs: a Hessian
    /// that stays positive definite) and writes everything the solver needs into `out`, on a
    /// non-real-time thread. Refuses with a [`ConfigError`] naming the weight; `out` is then
    /// unspecified and must not be applied. No allocation with a buffer from
    /// [`new_update`](Self::new_update); costs the Hessian's rebuild (a condensed QP:
    /// `O(N²·nu²·nx)` products; riccati: `O(N)` copies).
    fn prepare(&mut self, weights: &Weights, out: &mut WeightUpdate) -> Result<(), ConfigError>;
}

/// Checks an input offset for [`MpcSolver::set_input_offset`]: `nu` values, all finite. The
/// one place this check is written: every solver that implements the shift calls it.
pub fn check_input_offset(offset: &[f64], nu: usize) -> Result<(), SolverError> {
    if offset.len() != nu {
        return Err(SolverError::Dimension {
            what: "input offset",
            expected: nu,
            got: offset.len(),
        });
    }
    if let Some(i) = offset.iter().position(|v| !v.is_finite()) {
        return Err(SolverError::InvalidData(format!(
            "input offset[{i}] is not finite"
        )));
    }
    Ok(())
}

/// An MPC solver: a formulation plus a backend, or a structured solver of its own.
///
/// The controller calls every method but [`tuner`](Self::tuner) on its real-time thread after
/// configure: an implementation allocates nothing there (unless
/// [`allocates_in_solve`](Self::allocates_in_solve) says so, which the controller reports)
/// and takes no lock another thread can hold. Accessors are `O(1)` borrows of the last
/// solve's buffers.
pub trait MpcSolver: Send {
    /// Problem sizes, as built. `O(1)`.
    fn dims(&self) -> MpcDims;
    /// Solves one cycle from `input` (checked first: [`MpcInput::validate`]). Returns the
    /// outcome — status, iterations, cost, timings — with the plan readable through
    /// [`inputs`](Self::inputs), [`predicted_states`](Self::predicted_states) and
    /// [`slacks`](Self::slacks), the best iterate even when not optimal. `Err` only for
    /// misuse (lengths, non-finite input), nothing solved; a solver failure is the outcome's
    /// status. Warm-started from the last usable solve unless [`reset`](Self::reset). Cost:
    /// the backend's (riccati: `O(N·(nx + nu)²)` per iteration after its factorisation).
    fn solve(&mut self, input: &MpcInput<'_>) -> Result<MpcOutcome, SolverError>;
    /// The planned inputs `u₀ … u_{N−1}` of the last solve (nu·N, step-major).
    fn inputs(&self) -> &[f64];
    /// The slacks of the last solve: `N · n_soft` step-major, then the `n_soft_terminal`
    /// terminal ones ([`MpcDims::slack_len`]).
    fn slacks(&self) -> &[f64];
    /// Predicted states `x₁ … x_N` of the last solve (nx·N, step-major).
    fn predicted_states(&self) -> &[f64];
    /// Forgets the warm start: the next solve is cold. `O(1)`, no allocation.
    fn reset(&mut self);
    /// The weights in force (the build's, or the last applied retune). `O(1)`.
    fn weights(&self) -> &Weights;
    /// A tuner for this solver's structure, to be moved to a non-real-time thread (it
    /// validates and prepares retunes there, allocating). Called at configure; allocates.
    fn tuner(&self) -> Box<dyn WeightTuner>;
    /// Applies a retune that this solver's [`tuner`](Self::tuner) prepared; it takes effect
    /// on the next solve. Refuses (the weights in force stay) data of another length or
    /// weights of other sizes, naming them. No allocation; the cost of refactoring the
    /// Hessian (a condensed QP: `O((N·nu)³)`; riccati: one factorisation).
    fn apply_weights(&mut self, update: &WeightUpdate) -> Result<(), SolverError>;
    /// Backend name, as the registry and the diagnostics name it. `O(1)`.
    fn backend(&self) -> &'static str;
    /// True when [`solve`](Self::solve) may allocate (e.g. Clarabel's): the controller then
    /// does not claim an allocation-free update. `O(1)`.
    fn allocates_in_solve(&self) -> bool;
    /// True when [`update_model`](Self::update_model) is implemented: what a time-varying
    /// prediction model (`prediction_model: at_state | along_plan`) needs. Default: false.
    fn supports_model_update(&self) -> bool {
        false
    }
    /// Replaces the prediction model for the next solves. `model.stage(k)` is stage `k` of
    /// the solver's **prediction grid**: stage 0 spans its first interval (the control
    /// period `T`), later stages `dt` — the caller discretises each stage over its own
    /// interval. Rebuilds what depends on the model (prediction matrices, Hessian, constraint
    /// values) in preallocated storage and hands the new values to the backend without a new
    /// setup. Weights and the terminal weight stay those in force. No allocation.
    ///
    /// The default refuses: a solver that cannot take a new model says so at configure
    /// through [`supports_model_update`](Self::supports_model_update).
    fn update_model(&mut self, model: &dyn crate::model::ModelBase) -> Result<(), SolverError> {
        let _ = model;
        Err(SolverError::InvalidData(
            "this MPC solver cannot take a new prediction model (prediction_model must be fixed)"
                .into(),
        ))
    }
    /// Offers stages `stages` of the model that a later [`update_model`](Self::update_model)
    /// will bring, before it: a solver may prepare them now — the riccati solver factors them
    /// into a second copy of its factorisation — so that the update costs only the stages
    /// that differ from the offered ones. The model the solves use does not change. Offers
    /// made from the last stage down (each window below the previous one) let the backward
    /// recursion of the next model be spread over several cycles; the result of the update
    /// is the same whatever was offered. No allocation.
    ///
    /// The default ignores the offer ([`update_model`](Self::update_model) does all the
    /// work), which is always correct.
    fn offer_stages(
        &mut self,
        model: &dyn crate::model::ModelBase,
        stages: core::ops::Range<usize>,
    ) -> Result<(), SolverError> {
        let _ = (model, stages);
        Ok(())
    }
    /// True when [`update_general`](Self::update_general) is implemented: what general terms
    /// whose values change every cycle ([`StageTerms`](crate::terms::StageTerms)) need.
    /// Default: false.
    fn supports_general_update(&self) -> bool {
        false
    }
    /// Replaces the values of the general terms ([`crate::terms`]) for the next solves:
    /// `terms` has the structure the solver was built with (checked:
    /// [`GeneralTerms::check_update`](crate::terms::GeneralTerms::check_update)), with new
    /// `C_k`, `D_k`, `W_k`, `G_k`, `H_k`, bounds, terminal set or full rate weight. Rebuilds
    /// what depends on them in preallocated storage and hands the new values to the backend
    /// without a new setup; the model, the weights and the working set stay. Refused (the
    /// values in force stay) for a structure that differs or a non-finite value. No
    /// allocation.
    ///
    /// The default refuses: a solver that cannot take new values says so at configure
    /// through [`supports_general_update`](Self::supports_general_update).
    fn update_general(&mut self, terms: &crate::terms::GeneralTerms) -> Result<(), SolverError> {
        let _ = terms;
        Err(SolverError::InvalidData(
            "this MPC solver cannot take new general-term values each cycle".into(),
        ))
    }
    /// True when [`set_input_offset`](Self::set_input_offset) is implemented: what an
    /// estimated input disturbance (`estimator: kalman`, `disturbance: input`) needs.
    /// Default: false.
    fn supports_input_offset(&self) -> bool {
        false
    }
    /// Shifts the input bounds of the next solves by `offset` (nu values): the planned
    /// inputs become `v = u + offset` with `u_lo + offset ≤ v ≤ u_hi + offset`; the model,
    /// the weights and the rate rows apply to `v` unchanged. With `offset = d̂`, an estimated
    /// constant input disturbance (`x⁺ = A x + B (u + d) + c`), the QP plans the total effort
    /// `v` acting on the plant with the nominal model while the limits bound the command
    /// `u = v − d̂`: the caller passes `u_prev + d̂` as [`MpcInput::u_prev`] and applies
    /// `v₀ − d̂`. [`inputs`](Self::inputs) are `v`. Zero restores the unshifted bounds. No
    /// allocation.
    ///
    /// The default refuses: a solver that cannot shift its bounds says so at configure
    /// through [`supports_input_offset`](Self::supports_input_offset).
    fn set_input_offset(&mut self, offset: &[f64]) -> Result<(), SolverError> {
        let _ = offset;
        Err(SolverError::InvalidData(
            "this MPC solver cannot shift its input bounds (disturbance: input needs it)".into(),
        ))
    }
}
