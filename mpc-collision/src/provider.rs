//! The collision rows as a per-cycle provider of the MPC problem's general rows
//! ([`StageTerms`], given to the controller with `MpcController::set_stage_terms`).
//!
//! Every cycle, stage `k`'s rows (on its state `x_{k+1}`) are linearised about the plan's
//! point for that stage ([`StagePoint::planned_state`]: the last usable plan shifted by the
//! steps it aged, else the measured state) at that point's time — `now + T + k·dt` (stage 0
//! spans the control period `T`, the later stages `dt`), so moving obstacles are where they
//! will be — and written into rows `first_row … first_row + M` of the stage's general rows.
//! Rows outside that range are left as they are: another provider (task-space rows) can own
//! them, calling [`CollisionStageTerms::write_stages`] from its own `update`.
//!
//! **Kept stages** ([`CollisionStageTerms::keeping_stages`]): when the cycle's prediction model
//! keeps its later stages ([`StagePoint::keep_later_stages`]: `along_plan` with
//! `relinearize: per_step_batched` between the hand-overs of its sweeps), a stage `k ≥ 1`
//! whose planned joint positions are within a tolerance of the ones its rows were linearised
//! at, and whose pairs were all farther than `safety + margin` apart there, keeps those rows
//! bitwise: `d + ∇d·(q − q̄')` about the earlier point `q̄'` is the same first-order model of
//! the distance, off by the curvature over the distance moved, and a row that far from its
//! bound is not active. Rows near their bound are linearised every cycle: kept ones there
//! make the active set change from cycle to cycle, several iterations a cycle where one did
//! (docs/benchmarks.md, "Task space"). Stage 0 is linearised every
//! cycle, and so is every stage while an obstacle moves (its rows are for their stage's
//! time) and in the first cycle after [`CollisionStageTerms::linearizer_mut`],
//! [`CollisionStageTerms::set_time`] or [`CollisionStageTerms::write_stages`].

use crate::error::{CollisionError, StageError};
use crate::rows::CollisionLinearizer;
use mpc_traits::terms::{GeneralRows, GeneralTerms, StagePoint, StageTerms};
use mpc_traits::ModelError;

/// The collision rows of every stage, recomputed each cycle along the plan. Allocation-free
/// after [`new`](Self::new).
///
/// ```no_run
/// # fn demo(model: model_urdf::RigidBodyModel, scene: mpc_collision::CollisionScene,
/// #         q_start: &[f64]) -> Result<(), Box<dyn std::error::Error>> {
/// use mpc_collision::{CollisionLinearizer, CollisionStageTerms, RowSettings};
/// let settings = RowSettings::default(); // 8 soft rows from row 0, d_safe = 1 cm
/// let nx = 2 * model.dof();
/// // The controller's rows (G_data, constraint_lower/upper, constraint_soft_*) are built
/// // from this template; the provider then rewrites them every cycle.
/// let _rows = settings.template(nx).into_general_rows();
/// let linearizer = CollisionLinearizer::new(model, scene, settings, q_start)?;
/// let provider = CollisionStageTerms::new(linearizer, 0.001, 0.01)?; // T = 1 ms, dt = 10 ms
/// // controller.set_stage_terms(Box::new(provider))?;
/// # let _ = provider; Ok(()) }
/// ```
#[derive(Debug, Clone)]
pub struct CollisionStageTerms {
    linearizer: CollisionLinearizer,
    period: f64,
    dt: f64,
    now: f64,
    q: Vec<f64>,
    last_error: Option<StageError>,
    keep: Option<KeptStages>,
}

/// Where each stage's rows were last linearised, for [`CollisionStageTerms::keeping_stages`].
#[derive(Debug, Clone)]
struct KeptStages {
    tolerance: f64,
    margin: f64,
    /// `N · dof` joint positions.
    at: Vec<f64>,
    /// Per stage: a pair was within `safety + margin` where it was linearised.
    near: Vec<bool>,
    /// `at` and `near` hold every stage of the last cycle, and nothing moved the scene since.
    valid: bool,
}

impl CollisionStageTerms {
    /// The provider over `linearizer`, for a controller with control period `period` (`T`,
    /// s) and prediction step `dt` (s), its clock at 0 (the obstacles' time 0). Refuses a
    /// period or step that is not finite and positive, naming it. Allocates.
    pub fn new(
        linearizer: CollisionLinearizer,
        period: f64,
        dt: f64,
    ) -> Result<Self, CollisionError> {
        for (field, v) in [("period", period), ("dt", dt)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(CollisionError::InvalidArgument {
                    field,
                    reason: format!("{v} must be finite and positive (s)"),
                });
            }
        }
        let dof = linearizer.model().dof();
        Ok(Self {
            linearizer,
            period,
            dt,
            now: 0.0,
            q: vec![0.0; dof],
            last_error: None,
            keep: None,
        })
    }

    /// The provider that keeps a stage's rows while the plan keeps its later stages, the
    /// stage's planned joint positions stay within `tolerance` (rad or m, every joint) of
    /// where they were linearised, and every pair there was farther apart than the safety
    /// distance plus `margin` (m) ([module docs](self)), for a plan of `horizon` stages: the
    /// kinematics, distances and Jacobians of the kept stages are not computed again. Refuses
    /// a `horizon` of 0, and a `tolerance` or `margin` not finite and `≥ 0`, naming them. A
    /// plan of another horizon is linearised every cycle. Allocates `horizon · (dof + 1)`
    /// values.
    pub fn keeping_stages(
        mut self,
        horizon: usize,
        tolerance: f64,
        margin: f64,
    ) -> Result<Self, CollisionError> {
        if horizon == 0 {
            return Err(CollisionError::InvalidArgument {
                field: "horizon",
                reason: "must be at least 1 (stages)".into(),
            });
        }
        for (field, v, unit) in [
            ("tolerance", tolerance, "rad or m"),
            ("margin", margin, "m"),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(CollisionError::InvalidArgument {
                    field,
                    reason: format!("{v} must be finite and ≥ 0 ({unit})"),
                });
            }
        }
        self.keep = Some(KeptStages {
            tolerance,
            margin,
            at: vec![0.0; horizon * self.q.len()],
            near: vec![true; horizon],
            valid: false,
        });
        Ok(self)
    }

    /// The linearizer (scene, model, settings).
    pub fn linearizer(&self) -> &CollisionLinearizer {
        &self.linearizer
    }

    /// The linearizer, to move obstacles between cycles (allocation-free). The next cycle
    /// linearises every stage.
    pub fn linearizer_mut(&mut self) -> &mut CollisionLinearizer {
        self.forget_kept();
        &mut self.linearizer
    }

    fn forget_kept(&mut self) {
        if let Some(k) = self.keep.as_mut() {
            k.valid = false;
        }
    }

    /// The time of the next cycle's start (s, the obstacles' clock): advanced by the period
    /// each cycle.
    pub fn time(&self) -> f64 {
        self.now
    }

    /// Sets the clock (s), e.g. after obstacles were given new positions at "now". The next
    /// cycle linearises every stage.
    pub fn set_time(&mut self, now: f64) {
        self.forget_kept();
        self.now = now;
    }

    /// Why the last cycle failed, if it did (the controller sees only that it did).
    pub fn last_error(&self) -> Option<StageError> {
        self.last_error
    }

    /// Writes every stage's collision rows into `rows` (one value per stage, the controller's
    /// working copy) along `at` at the clock's time, without advancing it. Refuses rows that
    /// are shared by every stage while the plan has more, or too small for the range
    /// ([`StageError::RowStorage`]), a state of the wrong size, and what
    /// [`CollisionLinearizer::linearize`] refuses at a stage. One `linearize` and
    /// `write_rows` per stage, no allocation.
    pub fn write_stages(
        &mut self,
        at: &StagePoint<'_>,
        rows: &mut GeneralRows,
    ) -> Result<(), StageError> {
        self.forget_kept();
        self.write_stages_keeping(at, rows, false)
    }

    /// [`write_stages`](Self::write_stages), except that with `keep` (kept stages set up and
    /// valid, every obstacle still) a stage `k ≥ 1` that may keep its rows is left as it is.
    fn write_stages_keeping(
        &mut self,
        at: &StagePoint<'_>,
        rows: &mut GeneralRows,
        keep: bool,
    ) -> Result<(), StageError> {
        let dof = self.q.len();
        let nx = 2 * dof;
        let stages = rows.g.values().len();
        if rows.lower.values().len() != stages
            || rows.h.as_ref().is_some_and(|h| h.values().len() != stages)
            || (!at.plan_states.is_empty() && at.plan_states.len() != stages * nx)
        {
            return Err(StageError::Terms {
                what: "the general rows must be given once per stage (GeneralTerms::per_stage)",
            });
        }
        let still = self
            .linearizer
            .scene()
            .obstacles()
            .iter()
            .all(|o| *o.velocity() == nalgebra::Vector3::zeros());
        let safety = self.linearizer.settings().safety;
        let mut kept = self.keep.as_mut().filter(|k| k.near.len() == stages);
        let may_keep = keep && still && kept.as_ref().is_some_and(|k| k.valid);
        if let Some(k) = kept.as_mut() {
            k.valid = false; // until every stage is written
        }
        let g = rows.g.values_mut();
        let lower = rows.lower.values_mut();
        let mut h = rows.h.as_mut().map(|h| h.values_mut());
        for k in 0..stages {
            let x = at.planned_state(k, nx);
            if x.len() != nx {
                return Err(StageError::StateLength {
                    expected: nx,
                    got: x.len(),
                });
            }
            for (q, &xq) in self.q.iter_mut().zip(x.iter().step_by(2)) {
                *q = xq;
            }
            if let Some(kept) = kept.as_mut() {
                let point = &mut kept.at[k * dof..(k + 1) * dof];
                let moved = self
                    .q
                    .iter()
                    .zip(point.iter())
                    .any(|(a, b)| (a - b).abs() > kept.tolerance);
                if may_keep && k > 0 && !moved && !kept.near[k] {
                    continue;
                }
                point.copy_from_slice(&self.q);
            }
            let t = self.now + self.period + k as f64 * self.dt;
            let pairs = self.linearizer.linearize(&self.q, t)?;
            if let Some(kept) = kept.as_mut() {
                let near = safety + kept.margin;
                kept.near[k] = (0..pairs.len()).any(|i| pairs.distance(i) < near);
            }
            let hk = h.as_mut().map(|h| &mut h[k]);
            self.linearizer
                .write_rows(&self.q, &mut g[k], hk, &mut lower[k])?;
        }
        if let Some(k) = kept {
            k.valid = true;
        }
        Ok(())
    }
}

impl StageTerms for CollisionStageTerms {
    /// [`write_stages`](CollisionStageTerms::write_stages) into the terms' general rows (with
    /// [`keeping_stages`](CollisionStageTerms::keeping_stages), the stages that may keep
    /// their rows left as they are), then the clock advances by the period (also on
    /// failure). A failure (kept in
    /// [`last_error`](CollisionStageTerms::last_error)) makes the cycle fall back.
    fn update(&mut self, at: &StagePoint<'_>, terms: &mut GeneralTerms) -> Result<(), ModelError> {
        let result = match terms.rows.as_mut() {
            Some(rows) => self.write_stages_keeping(at, rows, at.keep_later_stages),
            None => Err(StageError::Terms {
                what: "no general rows are configured (build them from RowSettings::template)",
            }),
        };
        self.now += self.period;
        self.last_error = result.err();
        result.map_err(|_| ModelError::Linearization {
            what: "collision rows (CollisionStageTerms::last_error says why)",
        })
    }
}
