//! The command guard and the fallback plan: what is written when a solve cannot be used, and
//! the final check every command goes through.
//!
//! # The admissible set
//!
//! With `u₋₁` the last *applied* command, one control period `T` ago, the command of this
//! cycle must lie in
//!
//! ```text
//! C = [u_lo, u_hi] ∩ [u₋₁ + σ·Δ_lo, u₋₁ + σ·Δ_hi]    (per input, σ·Δ = rate · T, σ = T/dt)
//! ```
//!
//! the same interval as the QP's first rate row (both come from
//! [`MpcSpec::rate_interval`] with the same σ, which the controller also hands the solver as
//! [`MpcInput::first_step_scale`](mpc_traits::mpc::MpcInput::first_step_scale)). It is never
//! empty: `u₋₁ ∈ [u_lo, u_hi]` (checked at activation, kept by induction) and
//! `Δ_lo ≤ 0 ≤ Δ_hi` (checked at configure).
//!
//! # Fallback
//!
//! When the solve is neither optimal nor an acceptable approximation, the controller applies,
//! in order of preference: the input of the last good plan meant for now (step
//! `k = 1 + ⌊(c−1)·T/dt⌋` after `c` failed periods: `u₁`, then `u₂`, … as failures continue),
//! else, once the plan is exhausted or without one, the last applied command (hold). Either
//! is projected onto `C`, so it respects the input and rate limits relative to the command
//! actually applied.
//!
//! # Final guard
//!
//! A solution that is used (optimal or approximate) may miss a bound by solver tolerance; it
//! is accepted when every input is finite and within `tol` of `C` (tol = `approx_primal_tol`,
//! the residual we already accept), then projected exactly onto `C`. Anything further out is
//! treated as a failed solve. So no NaN and no out-of-limit effort is ever written.

use mpc_traits::mpc::MpcSpec;

/// Per-input limits of the command.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CommandLimits {
    pub(crate) lower: Vec<f64>,
    pub(crate) upper: Vec<f64>,
    /// Bounds of `u − u₋₁` over one control period: `rate · T`.
    pub(crate) delta_lower: Vec<f64>,
    pub(crate) delta_upper: Vec<f64>,
    /// `σ = T/dt`, the scale that turned the spec's per-step `Δ` into the two vectors above.
    pub(crate) first_step_scale: f64,
}

impl CommandLimits {
    /// The limits of a loop whose period is `first_step_scale · dt` (allocates: configure
    /// time only).
    pub(crate) fn new(spec: &MpcSpec, first_step_scale: f64) -> Self {
        let (delta_lower, delta_upper) = (0..spec.delta_lower.len())
            .map(|j| spec.rate_interval(j, 0, first_step_scale))
            .unzip();
        Self {
            lower: spec.input_lower.clone(),
            upper: spec.input_upper.clone(),
            delta_lower,
            delta_upper,
            first_step_scale,
        }
    }

    /// The interval of `C` for input `j` given the last applied command.
    fn interval(&self, j: usize, last: f64) -> (f64, f64) {
        let lo = self.lower[j].max(last + self.delta_lower[j]);
        let hi = self.upper[j].min(last + self.delta_upper[j]);
        // `last` is inside [lower, upper] by induction, so lo ≤ hi; guard anyway so a broken
        // invariant degrades to the input limits rather than an inverted interval.
        if lo <= hi {
            (lo, hi)
        } else {
            (self.lower[j], self.upper[j])
        }
    }

    /// True when every `u[j]` is finite and within `tol` of `C`.
    pub(crate) fn admits(&self, u: &[f64], last: &[f64], tol: f64) -> bool {
        u.iter().enumerate().all(|(j, &v)| {
            let (lo, hi) = self.interval(j, last[j]);
            v.is_finite() && v >= lo - tol && v <= hi + tol
        })
    }

    /// Writes the projection of `candidate` onto `C` into `out`; a non-finite candidate entry
    /// is replaced by the last command (projected too).
    pub(crate) fn project(&self, candidate: &[f64], last: &[f64], out: &mut [f64]) {
        for j in 0..out.len() {
            let (lo, hi) = self.interval(j, last[j]);
            let v = if candidate[j].is_finite() {
                candidate[j]
            } else {
                last[j]
            };
            // max/min rather than `clamp`, which panics on an inverted or NaN interval; the
            // result is in [lo, hi] whenever lo ≤ hi, and never NaN (lo, hi are finite here).
            out[j] = v.max(lo).min(hi);
        }
    }
}

/// The last good plan `u₀ … u_{N−1}` (step k meant for `[t_k, t_{k+1})` after the cycle that
/// computed it, on the prediction grid `t₀ = 0`, `t₁ = T₀`, `t_k = T₀ + (k−1)·dt` whose first
/// interval `T₀` is the control period) and how many fallback cycles have used it since.
#[derive(Debug, Clone)]
pub(crate) struct FallbackPlan {
    nu: usize,
    plan: Vec<f64>,
    /// Control periods since the plan was computed (0 = the cycle that stored it).
    periods: u64,
    valid: bool,
}

impl FallbackPlan {
    pub(crate) fn new(nu: usize, horizon: usize) -> Self {
        Self {
            nu,
            plan: vec![0.0; nu * horizon],
            periods: 0,
            valid: false,
        }
    }

    /// Forgets the plan (activation).
    pub(crate) fn clear(&mut self) {
        self.valid = false;
    }

    /// Stores a good plan whose `u₀` is being applied now. A plan with a non-finite value is
    /// not stored (the previous one is forgotten instead).
    pub(crate) fn store(&mut self, inputs: &[f64]) {
        if inputs.len() == self.plan.len() && inputs.iter().all(|v| v.is_finite()) {
            self.plan.copy_from_slice(inputs);
            self.periods = 0;
            self.valid = true;
        } else {
            self.valid = false;
        }
    }

    /// The plan step for the next control period, advancing one period; `None` once the plan
    /// is exhausted. `period_in_steps` is `σ = T/dt`, `first_interval` the plan's first
    /// interval in steps (`T₀/dt`). After `c ≥ 1` periods the plan is `e = c·σ` steps old: on
    /// the uniform grid (`first_interval = 1`) its step `k = ⌊e⌋` applies (at 1/dt, one step a
    /// period); on the grid of a fast loop, step `k = 1 + ⌊e − T₀/dt⌋` (at 1 kHz with
    /// dt = 10 ms, step 1 for ten periods, then step 2 …, as the plan was computed for).
    pub(crate) fn next_input(
        &mut self,
        period_in_steps: f64,
        first_interval: f64,
    ) -> Option<(usize, &[f64])> {
        if !self.valid {
            return None;
        }
        self.periods += 1;
        let elapsed = self.periods as f64 * period_in_steps;
        // A relative margin: σ comes from a period rounded to whole nanoseconds (dt = 1/30 s
        // gives σ = 0.99999999), and ⌊10 · 0.1⌋ must stay 1 despite rounding.
        let k = if first_interval == 1.0 {
            (elapsed * (1.0 + 1e-6)).floor()
        } else if elapsed < first_interval * (1.0 - 1e-6) {
            0.0
        } else {
            1.0 + ((elapsed - first_interval) * (1.0 + 1e-6) + 1e-9).floor()
        };
        if !(k.is_finite() && k >= 0.0) || (k as usize + 1) * self.nu > self.plan.len() {
            return None;
        }
        let k = k as usize;
        Some((k, &self.plan[k * self.nu..(k + 1) * self.nu]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> CommandLimits {
        CommandLimits {
            lower: vec![-3.0],
            upper: vec![3.0],
            delta_lower: vec![-0.1],
            delta_upper: vec![0.1],
            first_step_scale: 1.0,
        }
    }

    fn spec() -> MpcSpec {
        use mpc_traits::mpc::{SlackPenalty, TerminalCost, Weights};
        MpcSpec {
            horizon: 3,
            weights: Weights {
                q: vec![1.0],
                r: vec![1.0],
                s: vec![0.0],
            },
            terminal: TerminalCost::None,
            state_lower: vec![f64::NEG_INFINITY],
            state_upper: vec![f64::INFINITY],
            soft_indices: vec![],
            slack: SlackPenalty {
                rho1: 0.0,
                rho2: 1.0,
            },
            input_lower: vec![-3.0, -3.0],
            input_upper: vec![3.0, 3.0],
            // 10 N·m/s · dt = 0.01 s; the second input has no rate limit.
            delta_lower: vec![-0.1, f64::NEG_INFINITY],
            delta_upper: vec![0.1, f64::INFINITY],
            general: Default::default(),
        }
    }

    #[test]
    fn the_rate_limit_spans_one_control_period() {
        // 1 kHz with dt = 0.01: 10 N·m/s · 1 ms.
        let l = CommandLimits::new(&spec(), 0.1);
        assert!((l.delta_upper[0] - 0.01).abs() < 1e-15);
        assert!((l.delta_lower[0] + 0.01).abs() < 1e-15);
        assert_eq!(l.delta_upper[1], f64::INFINITY);
        assert_eq!(l.delta_lower[1], f64::NEG_INFINITY);
        let mut out = [0.0; 2];
        l.project(&[1.0, 1.0], &[0.0, 0.0], &mut out);
        assert!((out[0] - 0.01).abs() < 1e-15, "{out:?}");
        assert_eq!(out[1], 1.0);
        assert!(!l.admits(&[0.05, 0.0], &[0.0, 0.0], 1e-3));
        // At 1/dt the prediction step's 0.1; at 50 Hz twice that.
        let l = CommandLimits::new(&spec(), 1.0);
        assert_eq!(l, limits_2(0.1));
        assert!(l.admits(&[0.05, 0.0], &[0.0, 0.0], 0.0));
        let l = CommandLimits::new(&spec(), 2.0);
        l.project(&[1.0, 1.0], &[0.0, 0.0], &mut out);
        assert!((out[0] - 0.2).abs() < 1e-15);
    }

    fn limits_2(d: f64) -> CommandLimits {
        CommandLimits {
            lower: vec![-3.0; 2],
            upper: vec![3.0; 2],
            delta_lower: vec![-d, f64::NEG_INFINITY],
            delta_upper: vec![d, f64::INFINITY],
            first_step_scale: 1.0,
        }
    }

    #[test]
    fn projection_respects_limits_and_rate_from_the_last_command() {
        let l = limits();
        let mut out = [0.0];
        l.project(&[5.0], &[2.95], &mut out);
        assert_eq!(out[0], 3.0);
        l.project(&[-5.0], &[2.95], &mut out);
        assert!((out[0] - 2.85).abs() < 1e-12);
        l.project(&[f64::NAN], &[1.0], &mut out);
        assert_eq!(out[0], 1.0);
        assert!(l.admits(&[1.05], &[1.0], 0.0));
        assert!(!l.admits(&[1.2], &[1.0], 1e-3));
        assert!(l.admits(&[1.1005], &[1.0], 1e-3));
        assert!(!l.admits(&[f64::INFINITY], &[1.0], 1e9));
    }

    #[test]
    fn plan_steps_through_then_runs_out() {
        let mut p = FallbackPlan::new(1, 3);
        assert!(p.next_input(1.0, 1.0).is_none());
        p.store(&[1.0, 2.0, 3.0]);
        assert_eq!(p.next_input(1.0, 1.0), Some((1, &[2.0][..])));
        assert_eq!(p.next_input(1.0, 1.0), Some((2, &[3.0][..])));
        assert_eq!(p.next_input(1.0, 1.0), None);
        p.clear();
        assert_eq!(p.next_input(1.0, 1.0), None);
        p.store(&[1.0, f64::NAN, 3.0]);
        assert_eq!(p.next_input(1.0, 1.0), None);
    }

    #[test]
    fn the_plan_is_followed_in_time_whatever_the_control_rate() {
        // 1 kHz with dt = 10 ms: each plan step serves ten periods.
        let mut p = FallbackPlan::new(1, 3);
        p.store(&[1.0, 2.0, 3.0]);
        let steps: Vec<usize> = (0..29).map(|_| p.next_input(0.1, 1.0).unwrap().0).collect();
        assert_eq!(steps[..9], [0; 9]);
        assert_eq!(steps[9..19], [1; 10]);
        assert_eq!(steps[19..], [2; 10]);
        assert_eq!(p.next_input(0.1, 1.0), None);
        // σ a hair below 1 (a period rounded to whole ns): still one plan step per period.
        p.store(&[1.0, 2.0, 3.0]);
        let sigma = std::time::Duration::from_secs_f64(1.0 / 30.0).as_secs_f64() * 30.0;
        assert!(sigma < 1.0);
        assert_eq!(p.next_input(sigma, 1.0), Some((1, &[2.0][..])));
        assert_eq!(p.next_input(sigma, 1.0), Some((2, &[3.0][..])));
        // 50 Hz with dt = 10 ms: two plan steps per period.
        p.store(&[1.0, 2.0, 3.0]);
        assert_eq!(p.next_input(2.0, 1.0), Some((2, &[3.0][..])));
        assert_eq!(p.next_input(2.0, 1.0), None);
    }

    #[test]
    fn on_the_grid_of_a_fast_loop_the_plan_is_followed_from_its_step_one() {
        // 1 kHz, dt = 10 ms, first interval 1 ms: u₀ was for [0, 1 ms), u₁ for [1, 11) ms,
        // u₂ for [11, 21) ms.
        let mut p = FallbackPlan::new(1, 3);
        p.store(&[1.0, 2.0, 3.0]);
        let steps: Vec<usize> = (0..20).map(|_| p.next_input(0.1, 0.1).unwrap().0).collect();
        assert_eq!(steps[..10], [1; 10]);
        assert_eq!(steps[10..], [2; 10]);
        assert_eq!(p.next_input(0.1, 0.1), None);
        // 50 Hz with dt = 10 ms: t₁ = 20 ms, t₂ = 30 ms, t₃ = 40 ms.
        let mut p = FallbackPlan::new(1, 4);
        p.store(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(p.next_input(2.0, 2.0), Some((1, &[2.0][..])));
        assert_eq!(p.next_input(2.0, 2.0), Some((3, &[4.0][..])));
        assert_eq!(p.next_input(2.0, 2.0), None);
    }

    use proptest::prelude::*;

    fn candidate() -> impl Strategy<Value = f64> {
        prop_oneof![
            8 => -1e3..1e3f64,
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
            1 => Just(f64::NEG_INFINITY),
        ]
    }

    proptest! {
        /// Whatever the candidate (NaN and ±inf included), the projection is finite, inside
        /// the input limits and inside the rate interval around the last command.
        #[test]
        fn projection_is_always_admissible(
            lo in -10.0..0.0f64,
            width in 0.0..20.0f64,
            last_frac in 0.0..=1.0f64,
            dlo in prop_oneof![Just(f64::NEG_INFINITY), -5.0..=0.0f64],
            dhi in prop_oneof![Just(f64::INFINITY), 0.0..=5.0f64],
            c in candidate(),
        ) {
            let hi = lo + width;
            let last = lo + last_frac * width;
            let l = CommandLimits {
                lower: vec![lo],
                upper: vec![hi],
                delta_lower: vec![dlo],
                delta_upper: vec![dhi],
                first_step_scale: 1.0,
            };
            let mut out = [f64::NAN];
            l.project(&[c], &[last], &mut out);
            let u = out[0];
            prop_assert!(u.is_finite());
            prop_assert!(lo <= u && u <= hi, "{u} outside [{lo}, {hi}]");
            prop_assert!(u - last >= dlo - 1e-12 && u - last <= dhi + 1e-12);
            prop_assert!(l.admits(&out, &[last], 0.0));
            if c.is_finite() && l.admits(&[c], &[last], 0.0) {
                prop_assert_eq!(u, c, "an admissible command is not changed");
            }
        }
    }
}
