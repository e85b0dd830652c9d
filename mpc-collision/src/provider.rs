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
        })
    }

    /// The linearizer (scene, model, settings).
    pub fn linearizer(&self) -> &CollisionLinearizer {
        &self.linearizer
    }

    /// The linearizer, to move obstacles between cycles (allocation-free).
    pub fn linearizer_mut(&mut self) -> &mut CollisionLinearizer {
        &mut self.linearizer
    }

    /// The time of the next cycle's start (s, the obstacles' clock): advanced by the period
    /// each cycle.
    pub fn time(&self) -> f64 {
        self.now
    }

    /// Sets the clock (s), e.g. after obstacles were given new positions at "now".
    pub fn set_time(&mut self, now: f64) {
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
        let nx = 2 * self.q.len();
        let stages = rows.g.values().len();
        if rows.lower.values().len() != stages
            || rows.h.as_ref().is_some_and(|h| h.values().len() != stages)
            || (!at.plan_states.is_empty() && at.plan_states.len() != stages * nx)
        {
            return Err(StageError::Terms {
                what: "the general rows must be given once per stage (GeneralTerms::per_stage)",
            });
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
            let t = self.now + self.period + k as f64 * self.dt;
            self.linearizer.linearize(&self.q, t)?;
            let hk = h.as_mut().map(|h| &mut h[k]);
            self.linearizer
                .write_rows(&self.q, &mut g[k], hk, &mut lower[k])?;
        }
        Ok(())
    }
}

impl StageTerms for CollisionStageTerms {
    /// [`write_stages`](CollisionStageTerms::write_stages) into the terms' general rows, then
    /// the clock advances by the period (also on failure). A failure (kept in
    /// [`last_error`](CollisionStageTerms::last_error)) makes the cycle fall back.
    fn update(&mut self, at: &StagePoint<'_>, terms: &mut GeneralTerms) -> Result<(), ModelError> {
        let result = match terms.rows.as_mut() {
            Some(rows) => self.write_stages(at, rows),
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
