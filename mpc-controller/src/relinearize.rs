//! The time-varying prediction model (`prediction_model: at_state | along_plan`): where each
//! stage is linearised, the storage of the stages, and when it runs.
//!
//! # Where each stage is linearised
//!
//! The solver's prediction grid has stage 0 over the control period `T` and the later stages
//! over `dt` (docs/formulation.md); each stage is discretised over its own interval by the
//! user's [`Linearizer`].
//!
//! - `at_state`: every stage about the measured state `x` and the last applied command
//!   `u₋₁`, in the cycle, before the solve (it needs the measurement).
//! - `along_plan`: stage `k` about the point `j(k)` of the plan just solved, shifted to the
//!   next cycle: `j(0) = max(1, a)`, `j(k) = k + a` with `a` the steps the plan will have
//!   aged by then ([`MpcInput::plan_age_steps`](mpc_traits::mpc::MpcInput::plan_age_steps):
//!   1 at `T = dt`, 0 at 1 kHz with `dt = 10 ms`) — state `x_j` (the prediction; `x_N` past the
//!   end) and input `u_j` (`u_{N−1}` past the end). Nothing of it depends on the next
//!   measurement, so it runs right after the command is written (the *preparation*), and the
//!   next cycle's *feedback* — from reading the state to writing the command — is the QP
//!   refresh and solve alone. When there is no usable plan (the first cycle, a failed solve)
//!   the cycle falls back to `at_state` for that cycle.
//!
//! # Which stages `along_plan` refreshes (`relinearize`)
//!
//! A stage's linearisation point moves with the plan, which ages by `T/dt` steps per cycle.
//! When it ages by at least half a step (`a = round(T/dt) ≥ 1`, e.g. `T = dt`), every point
//! has moved to another plan point and every stage is re-linearised every cycle, as with
//! `relinearize: every_cycle`. When it ages by less (`a = 0`, e.g. 1 kHz with `dt = 10 ms`:
//! 0.1 step per cycle), re-linearising every stage every cycle repeats nearly the same work
//! `dt/T` times per step. `per_step` then refreshes
//!
//! - stage 0 every cycle (it spans the coming period `T` from the plan's next point, and it
//!   is the stage the command depends on most), and
//! - a rotating window of `B = ⌈(N−1) / ⌊dt/T⌋⌉` of the stages `1 … N−1`,
//!
//! so that each later stage is re-linearised at least once every `⌊dt/T⌋` cycles — at least
//! once per `dt` of elapsed time, the time in which its point moves by one step of the plan
//! (at 1 kHz, `dt = 10 ms`, `N = 20`: `B = 2`, every stage at least every 10 cycles). That is
//! the same rate per unit of the plan's motion as `every_cycle` at `T = dt`: the refresh is
//! consistent across control rates. The stages not refreshed keep their last linearisation
//! (about a point at most `dt` older); a solver that refactors only what changed (the
//! riccati solver) then redoes its recursion from the highest refreshed stage down only.
//! Every stage is re-linearised at the first preparation after an `at_state` cycle (the
//! first cycle, a failed solve: [`Relinearization::invalidate`]) and after a new control
//! period.
//!
//! `per_step_batched` (the default) refreshes the same stages at the same rate, but the
//! windows are consecutive from the end (`N−B … N−1`, `N−2B … N−B−1`, …, the last of a
//! sweep, ending at stage 1, possibly shorter), linearised into a staging copy, and stages
//! `1 … N−1` are copied into the solver's stages together when a sweep is complete; stage 0
//! goes over every cycle. Each window is also offered to the solver as it is linearised
//! (`MpcSolver::offer_stages`): the riccati solver factors it into a second copy of its
//! factorisation (a backward recursion, hence the order), so that the cycle completing the
//! sweep factors stage 0 alone, as every other cycle does, instead of the whole horizon. A later
//! stage's point is then up to about `2 dt` old when used, instead of `dt`. Where `per_step`
//! refreshes every stage at once (after an `at_state` cycle, a new period), the sweep
//! restarts instead, and the stages linearised at the state serve until it completes: no
//! cycle re-linearises the whole horizon, so none costs much more than another.
//!
//! Everything here is allocation-free after construction.

use mpc_config::config::{PredictionModel, Relinearize};
use mpc_traits::model::{Linearizer, LtvModel, ModelBase};
use mpc_traits::ModelError;

/// A linearizer and the stages it fills.
pub(crate) struct Relinearization {
    mode: PredictionModel,
    linearizer: Box<dyn Linearizer>,
    stages: LtvModel,
    /// Stage 0's interval (the control period `T`) and the later stages' (`dt`), seconds.
    first_interval: f64,
    dt: f64,
    /// The steps a plan ages between two cycles (`round(T/dt)`).
    age: usize,
    /// True when `stages` were prepared along the last plan for the coming cycle.
    prepared: bool,
    /// `relinearize`: which stages a preparation refreshes.
    refresh: Relinearize,
    /// Stages `1 … N−1` refreshed per preparation (`N − 1`: all).
    window: usize,
    /// `per_step`: the first later stage (`1 … N−1`) of the next rotating window;
    /// `per_step_batched`: the end (exclusive) of the next window, `≤ 1` when a new sweep
    /// starts from `N`.
    cursor: usize,
    /// `per_step_batched`: where the windows of later stages are linearised until a sweep
    /// of `1 … N−1` is complete and they are copied into `stages` together.
    staging: Option<LtvModel>,
    /// `per_step_batched`: the stages of `staging` the last preparation linearised.
    staged: std::ops::Range<usize>,
    /// True when the last preparation left stages `1 … N−1` as they were (a
    /// `per_step_batched` window into the staging copy, the sweep not yet complete).
    later_kept: bool,
}

/// The later stages (of `1 … horizon−1`) one preparation refreshes (module docs): all of them
/// with `every_cycle` or when the plan ages by at least half a step per cycle
/// (`age = round(T/dt) ≥ 1`), else `⌈(N−1) / ⌊dt/T⌋⌉`.
fn window_for(
    refresh: Relinearize,
    horizon: usize,
    first_interval: f64,
    dt: f64,
    age: usize,
) -> usize {
    let later = horizon.saturating_sub(1);
    if refresh == Relinearize::EveryCycle || age >= 1 || later == 0 {
        return later;
    }
    // Cycles per prediction step; the small margin keeps T = dt/10 at 10, not 9.
    let cycles = (dt / first_interval * (1.0 + 1e-9)).floor().max(1.0) as usize;
    later.div_ceil(cycles).clamp(1, later)
}

impl Relinearization {
    /// Storage for `horizon` stages; `first_interval` = `T`, `dt` the prediction step,
    /// `refresh` which stages a preparation re-linearises. Refused (the linearizer handed
    /// back with the error) when the stages cannot be sized. Allocates (configure time).
    pub(crate) fn new(
        mode: PredictionModel,
        refresh: Relinearize,
        linearizer: Box<dyn Linearizer>,
        horizon: usize,
        first_interval: f64,
        dt: f64,
    ) -> Result<Self, (Box<dyn Linearizer>, ModelError)> {
        let stages = match LtvModel::zeros(linearizer.nx(), linearizer.nu(), horizon) {
            Ok(s) => s,
            Err(e) => return Err((linearizer, e)),
        };
        let staging = match refresh {
            Relinearize::PerStepBatched => Some(stages.clone()),
            _ => None,
        };
        let age = (first_interval / dt + 0.5).floor() as usize;
        Ok(Self {
            mode,
            linearizer,
            stages,
            first_interval,
            dt,
            age,
            prepared: false,
            refresh,
            window: window_for(refresh, horizon, first_interval, dt, age),
            cursor: 1,
            staging,
            staged: 0..0,
            later_kept: false,
        })
    }

    /// A new control period `T`: stage 0's interval, the plan's age per cycle and the
    /// refresh window. Forgets a preparation.
    pub(crate) fn set_first_interval(&mut self, first_interval: f64) {
        self.first_interval = first_interval;
        self.age = (first_interval / self.dt + 0.5).floor() as usize;
        self.window = window_for(
            self.refresh,
            self.stages.len(),
            first_interval,
            self.dt,
            self.age,
        );
        self.invalidate();
    }

    /// The stages on the prediction grid, as last linearised.
    pub(crate) fn stages(&self) -> &LtvModel {
        &self.stages
    }

    /// `per_step_batched`: the staging copy and the window of it the last preparation
    /// linearised (the solver may factor that window ahead of the sweep's hand-over:
    /// `MpcSolver::offer_stages`); `None` otherwise, or when that preparation linearised
    /// nothing into it.
    pub(crate) fn staged_window(&self) -> Option<(&LtvModel, std::ops::Range<usize>)> {
        let staging = self.staging.as_ref()?;
        (!self.staged.is_empty() && self.prepared).then(|| (staging, self.staged.clone()))
    }

    /// True when the stages were prepared along the last plan (`along_plan`).
    pub(crate) fn is_prepared(&self) -> bool {
        self.prepared
    }

    /// True when the stages the coming cycle uses have the last cycle's stages `1 … N−1`:
    /// prepared along the plan by a `per_step_batched` window whose sweep is not complete
    /// (`StagePoint::keep_later_stages`). False after anything else, and before a
    /// preparation.
    pub(crate) fn later_stages_kept(&self) -> bool {
        self.prepared && self.later_kept
    }

    /// Forgets a preparation (activation, a failed solve): the next cycle linearises at
    /// the state.
    pub(crate) fn invalidate(&mut self) {
        self.prepared = false;
    }

    /// True for `along_plan`: the stages are prepared after the command is written.
    pub(crate) fn prepares_along_plan(&self) -> bool {
        self.mode == PredictionModel::AlongPlan
    }

    /// Takes the linearizer back (cleanup, or a configure refused after it was taken),
    /// dropping the storage.
    pub(crate) fn into_linearizer(self) -> Box<dyn Linearizer> {
        self.linearizer
    }

    /// Every stage about `(x, u)`: stage 0 over `T`, stage 1 over `dt`, copied to the rest.
    pub(crate) fn linearize_at(&mut self, x: &[f64], u: &[f64]) -> Result<(), ModelError> {
        self.invalidate();
        let (first, dt) = (self.first_interval, self.dt);
        self.linearizer
            .linearize(x, u, first, self.stages.stage_mut(0))?;
        let n = self.stages.len();
        if n > 1 {
            self.linearizer
                .linearize(x, u, dt, self.stages.stage_mut(1))?;
            self.stages.copy_stage(1, 2..n);
        }
        Ok(())
    }

    /// Stage `k` about the point `j(k)` of the plan (module docs) for the stages this
    /// preparation refreshes (module docs, `relinearize`): `x_now` is the state the plan
    /// started from, `states` its `x₁ … x_N`, `inputs` its `u₀ … u_{N−1}`. On an `Err` the
    /// next preparation refreshes every stage (`per_step_batched`: restarts its sweep).
    pub(crate) fn linearize_along(
        &mut self,
        x_now: &[f64],
        states: &[f64],
        inputs: &[f64],
    ) -> Result<(), ModelError> {
        // Not along a plan (built, linearised at the state, invalidated, a new period, a
        // failed preparation): this preparation refreshes every stage, or restarts the sweep.
        let restart = !self.prepared;
        self.prepared = false;
        self.staged = 0..0;
        self.later_kept = false;
        let plan = Plan {
            x_now,
            states,
            inputs,
        };
        let n = self.stages.len();
        let later = n - 1;
        // per_step_batched restarts its sweep instead (below): until it completes, the
        // stages keep what they hold — linearised at the state, or along an earlier plan.
        let everything = self.window >= later || (restart && self.staging.is_none());
        if everything {
            for k in 0..n {
                self.refresh(k, &plan, false)?;
            }
            self.cursor = 1;
        } else if self.staging.is_none() {
            self.refresh(0, &plan, false)?;
            for i in 0..self.window {
                self.refresh(1 + (self.cursor - 1 + i) % later, &plan, false)?;
            }
            self.cursor = 1 + (self.cursor - 1 + self.window) % later;
        } else {
            // per_step_batched: consecutive windows from stage N−1 down (the last of a
            // sweep, at stage 1, may be shorter), so that a solver can factor each window
            // as it comes (its recursion runs backwards); the sweep complete, the later
            // stages go over together. `cursor` is the end of the next window.
            if restart || self.cursor <= 1 {
                self.cursor = n;
            }
            self.refresh(0, &plan, false)?;
            let start = self.cursor.saturating_sub(self.window).max(1);
            for k in start..self.cursor {
                self.refresh(k, &plan, true)?;
            }
            self.staged = start..self.cursor;
            if start == 1 {
                self.publish_staging();
            } else {
                self.later_kept = !restart;
            }
            self.cursor = start;
        }
        self.prepared = true;
        Ok(())
    }

    /// Stage `k` about its plan point `j(k)` (module docs), over its own interval, into the
    /// stages or (`staged`) the staging copy.
    fn refresh(&mut self, k: usize, plan: &Plan<'_>, staged: bool) -> Result<(), ModelError> {
        let (j, interval) = match k {
            0 => (self.age.max(1), self.first_interval),
            _ => (k + self.age, self.dt),
        };
        let into = match (staged, self.staging.as_mut()) {
            (true, Some(staging)) => staging,
            _ => &mut self.stages,
        };
        let n = into.len();
        let (nx, nu) = (self.linearizer.nx(), self.linearizer.nu());
        let x = match j.min(n) {
            0 => plan.x_now,
            s => &plan.states[(s - 1) * nx..s * nx],
        };
        let i = j.min(n - 1);
        let u = &plan.inputs[i * nu..(i + 1) * nu];
        self.linearizer.linearize(x, u, interval, into.stage_mut(k))
    }

    /// Copies the staged later stages `1 … N−1` into the stages. No allocation.
    fn publish_staging(&mut self) {
        let Some(staging) = self.staging.as_ref() else {
            return;
        };
        for k in 1..self.stages.len() {
            let (src, dst) = (staging.stage(k), self.stages.stage_mut(k));
            dst.a.copy_from(src.a);
            dst.b.copy_from(src.b);
            dst.c.copy_from(src.c);
        }
    }
}

/// The plan a preparation linearises along: the state it started from, its `x₁ … x_N` and
/// its `u₀ … u_{N−1}`.
struct Plan<'a> {
    x_now: &'a [f64],
    states: &'a [f64],
    inputs: &'a [f64],
}

#[cfg(test)]
mod tests {
    use super::*;
    use mpc_traits::model::{ModelBase, StageMut};

    /// Writes a call counter into `c[0]` and the interval into `c[1]`, so a test sees which
    /// stages a preparation refreshed and over which interval.
    struct Counting(u64);

    impl Linearizer for Counting {
        fn nx(&self) -> usize {
            2
        }
        fn nu(&self) -> usize {
            1
        }
        fn linearize(
            &mut self,
            x: &[f64],
            u: &[f64],
            dt: f64,
            out: StageMut<'_>,
        ) -> Result<(), ModelError> {
            self.0 += 1;
            out.a.fill(x[0]);
            out.b.fill(u[0]);
            out.c[0] = self.0 as f64;
            out.c[1] = dt;
            Ok(())
        }
    }

    const N: usize = 20;
    const DT: f64 = 0.01;

    fn relin(refresh: Relinearize, period: f64) -> Relinearization {
        let mode = PredictionModel::AlongPlan;
        Relinearization::new(mode, refresh, Box::new(Counting(0)), N, period, DT)
            .map_err(|(_, e)| e)
            .unwrap()
    }

    /// One preparation on a plan whose every value is `v`; returns the stages it refreshed.
    fn prepare(r: &mut Relinearization, v: f64) -> Vec<usize> {
        let before: Vec<f64> = (0..N).map(|k| r.stages().stage(k).c[0]).collect();
        let (states, inputs) = (vec![v; N * 2], vec![v; N]);
        r.linearize_along(&[v, v], &states, &inputs).unwrap();
        assert!(r.is_prepared());
        (0..N)
            .filter(|&k| r.stages().stage(k).c[0] != before[k])
            .collect()
    }

    #[test]
    fn at_t_equal_dt_every_stage_is_refreshed_every_cycle() {
        for refresh in [Relinearize::PerStep, Relinearize::EveryCycle] {
            let mut r = relin(refresh, DT);
            for cycle in 0..5 {
                assert_eq!(prepare(&mut r, cycle as f64), (0..N).collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn only_per_step_batched_keeps_the_later_stages() {
        for refresh in [Relinearize::PerStep, Relinearize::EveryCycle] {
            let mut r = relin(refresh, 0.001);
            for cycle in 0..30 {
                prepare(&mut r, cycle as f64);
                assert!(!r.later_stages_kept(), "{refresh:?}, cycle {cycle}");
            }
        }
    }

    #[test]
    fn every_cycle_refreshes_every_stage_at_1_khz() {
        let mut r = relin(Relinearize::EveryCycle, 0.001);
        for cycle in 0..12 {
            assert_eq!(prepare(&mut r, cycle as f64), (0..N).collect::<Vec<_>>());
        }
    }

    /// At 1 kHz (`T = dt/10`) and at `T = dt/3`: stage 0 every cycle over `T`, the window of
    /// `⌈(N−1)/⌊dt/T⌋⌉` later stages over `dt`, and every stage within `⌊dt/T⌋ ≤ ⌈dt/T⌉`
    /// cycles; everything after an invalidation and after a new period.
    #[test]
    fn per_step_refreshes_every_stage_within_dt() {
        for (period, window) in [(0.001, 2), (DT / 3.0, 7), (0.004, 10)] {
            let cycles_per_step = (DT / period * (1.0 + 1e-9)).floor() as usize;
            assert!(cycles_per_step <= (DT / period).ceil() as usize);
            let mut r = relin(Relinearize::PerStep, period);
            assert_eq!(
                prepare(&mut r, 0.5),
                (0..N).collect::<Vec<_>>(),
                "the first"
            );
            let mut last = [0usize; N];
            for cycle in 1..=60 {
                let done = prepare(&mut r, cycle as f64);
                assert_eq!(
                    done.len(),
                    1 + window,
                    "T = {period}, cycle {cycle}: {done:?}"
                );
                assert_eq!(done[0], 0);
                for &k in &done {
                    last[k] = cycle;
                }
                for (k, &l) in last.iter().enumerate() {
                    assert!(
                        cycle - l < cycles_per_step,
                        "T = {period}: stage {k} last refreshed at cycle {l}, now {cycle}"
                    );
                }
                let st = |k: usize| r.stages().stage(k).c[1];
                assert_eq!(st(0), period);
                assert!((1..N).all(|k| st(k) == DT));
            }
            r.invalidate();
            assert_eq!(prepare(&mut r, 100.0), (0..N).collect::<Vec<_>>());
            r.linearize_at(&[1.0, 1.0], &[1.0]).unwrap();
            assert_eq!(prepare(&mut r, 101.0), (0..N).collect::<Vec<_>>());
            assert_eq!(prepare(&mut r, 102.0).len(), 1 + window);
            r.set_first_interval(DT);
            assert_eq!(prepare(&mut r, 103.0), (0..N).collect::<Vec<_>>());
            assert_eq!(
                prepare(&mut r, 104.0),
                (0..N).collect::<Vec<_>>(),
                "T = dt now"
            );
        }
    }

    fn window_len(period: f64) -> usize {
        window_for(Relinearize::PerStepBatched, N, period, DT, 0)
    }

    /// `per_step_batched`: stage 0 every cycle; the later stages reach the stages together,
    /// once per sweep of `⌈(N−1)/window⌉ ≤ ⌊dt/T⌋` cycles, each refreshed in that sweep; a
    /// cycle at the state restarts the sweep instead of refreshing everything.
    #[test]
    fn per_step_batched_hands_the_later_stages_over_once_per_sweep() {
        for (period, window) in [(0.001, 2), (DT / 3.0, 7), (0.004, 10)] {
            let cycles_per_step = (DT / period * (1.0 + 1e-9)).floor() as usize;
            let sweep = (N - 1).div_ceil(window);
            assert!(sweep <= cycles_per_step);
            let mut r = relin(Relinearize::PerStepBatched, period);
            // As the controller's first cycle: every stage at the state.
            r.linearize_at(&[0.5, 0.5], &[0.5]).unwrap();
            let mut next_end = N;
            for cycle in 1..=3 * sweep {
                let done = prepare(&mut r, cycle as f64);
                let expected: Vec<usize> = match cycle % sweep {
                    0 => (0..N).collect(),
                    _ => vec![0],
                };
                assert_eq!(done, expected, "T = {period}, cycle {cycle}");
                // The coming cycle keeps the later stages unless the sweep just completed
                // (or restarted: the first preparation after the cycle at the state).
                let kept = cycle % sweep != 0 && cycle != 1;
                assert_eq!(r.later_stages_kept(), kept, "T = {period}, cycle {cycle}");
                // The windows offered to the solver: from the end down, each right below
                // the last, the sweep's last one ending at stage 1 — a backward recursion's
                // order, every later stage once per sweep.
                let (_, window) = r.staged_window().expect("a window every cycle");
                assert_eq!(window.end, next_end, "T = {period}, cycle {cycle}");
                assert!(window.len() <= window.end.min(window_len(period)));
                next_end = if window.start == 1 { N } else { window.start };
                assert_eq!(window.start == 1, cycle % sweep == 0, "cycle {cycle}");
                let st = |k: usize| r.stages().stage(k).c[1];
                assert_eq!(st(0), period);
                assert!((1..N).all(|k| st(k) == DT));
            }
            // Mid-sweep, a cycle at the state (a failed solve): the sweep restarts.
            assert_eq!(prepare(&mut r, 100.0), vec![0]);
            r.linearize_at(&[1.0, 1.0], &[1.0]).unwrap();
            assert!(!r.later_stages_kept(), "linearised at the state");
            for cycle in 1..sweep {
                assert_eq!(
                    prepare(&mut r, 100.0 + cycle as f64),
                    vec![0],
                    "cycle {cycle}"
                );
            }
            assert_eq!(prepare(&mut r, 200.0), (0..N).collect::<Vec<_>>());
        }
    }
}
