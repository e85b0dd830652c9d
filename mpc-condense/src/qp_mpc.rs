//! [`QpMpc`]: a formulation plus a QP backend, implementing [`MpcSolver`].
//!
//! Per cycle: expand the reference, refresh the QP data, hand the backend the new linear term
//! and bounds, warm start it from the previous solution shifted by the prediction steps it has
//! aged ([`MpcInput::plan_age_steps`]: one at `T = dt`, none at 1 kHz with `dt = 10 ms`),
//! each variable block and each dual row block on its own
//! ([`BlockLayout::shift_into`](crate::blocks::BlockLayout::shift_into)), solve, and extract
//! the plan. A previous solve that failed or produced a non-finite value is never used as a
//! warm start: the next solve is cold and the outcome says why ([`WarmStart`]), so a NaN in one
//! cycle's solution never reaches a following cycle's warm start.

use crate::formulation::Formulation;
use crate::grid::PredictionGrid;
use crate::quad::{dot, half_quad_upper};
use mpc_traits::error::{ConfigError, SolverError};
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::FormulationKind;
use mpc_traits::mpc::{
    MpcDims, MpcInput, MpcOutcome, MpcSolver, MpcSpec, WarmStart, WeightTuner, WeightUpdate,
    Weights,
};
use mpc_traits::qp::{QpBounds, QpProblem};
use mpc_traits::solver::{DualWarmStart, QpSolver, SolverStatus};
use std::sync::Arc;
use std::time::Instant;

/// A formulation and a backend, solving one MPC cycle at a time.
///
/// [`solve`](MpcSolver::solve) refuses an input of the wrong sizes ([`MpcInput::validate`])
/// and returns the backend's refusal of the new data; otherwise it refreshes the formulation
/// ([`Formulation::refresh`]), hands the backend the linear term and the bounds, warm starts
/// and solves. Its own work is that refresh, [`Formulation::predicted_states`] and
/// `O(nnz(P) + n + m)` (the warm start, the cost `½ zᵀPz + qᵀz`, the plan), without
/// allocating (every buffer is sized at build); the backend's work comes on top, allocating
/// or not as its [`allocates_in_solve`](MpcSolver::allocates_in_solve) says.
/// [`tuner`](MpcSolver::tuner) clones the formulation (allocates; off the real-time thread).
/// [`apply_weights`](MpcSolver::apply_weights) refuses data of another length (`weight update
/// data`) and weights of other sizes (`weights`) with [`SolverError::Dimension`], then installs
/// them ([`Formulation::apply_weights`]) and hands the backend the new Hessian values;
/// [`update_model`](MpcSolver::update_model) and [`update_general`](MpcSolver::update_general)
/// are the formulation's ([`Formulation::update_model`], [`Formulation::update_general`]),
/// then the backend's `update_matrices`. None of them allocates on this side.
pub struct QpMpc {
    model: Arc<dyn ModelBase>,
    formulation: Formulation,
    solver: Box<dyn QpSolver>,
    weights: Weights,
    reference_preview: bool,
    dims: MpcDims,
    // Buffers sized at construction.
    reference: Vec<f64>,
    z_prev: Vec<f64>,
    yb_prev: Vec<f64>,
    yr_prev: Vec<f64>,
    z_warm: Vec<f64>,
    yb_warm: Vec<f64>,
    yr_warm: Vec<f64>,
    inputs: Vec<f64>,
    slacks: Vec<f64>,
    states: Vec<f64>,
    /// The input offset of [`MpcSolver::set_input_offset`] (nu) and the variable bounds it
    /// shifts (n); `offset_active` when it is not all zeros.
    offset: Vec<f64>,
    lb_shifted: Vec<f64>,
    ub_shifted: Vec<f64>,
    offset_active: bool,
    /// The cycle's input reference `ū` (N·nu) and the linear term with its `−2σR ū` added (n;
    /// used only when `ū` is not all zeros, else the formulation's own is handed over).
    input_reference: Vec<f64>,
    q_shifted: Vec<f64>,
    /// Whether `*_prev` hold a usable previous solution.
    have_prev: bool,
    /// Whether the last solve failed (for the outcome's warm-start reason).
    last_failed: bool,
}

impl std::fmt::Debug for QpMpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpMpc")
            .field("formulation", &self.formulation.kind())
            .field("backend", &self.solver.backend())
            .field("dims", &self.dims)
            .finish()
    }
}

/// Errors building a [`QpMpc`].
#[derive(Debug, Clone, PartialEq)]
pub enum BuildError {
    /// The formulation refused the spec, the weights or the model (the error names the
    /// field).
    Config(ConfigError),
    /// The backend refused the QP, or its dimensions are not the QP's (`backend variables`
    /// or `backend rows`).
    Solver(SolverError),
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BuildError::Config(e) => e.fmt(f),
            BuildError::Solver(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for BuildError {}

impl From<ConfigError> for BuildError {
    fn from(e: ConfigError) -> Self {
        BuildError::Config(e)
    }
}
impl From<SolverError> for BuildError {
    fn from(e: SolverError) -> Self {
        BuildError::Solver(e)
    }
}

/// True when a status leaves an iterate worth warm starting from (if it is finite).
fn keeps_iterate(s: SolverStatus) -> bool {
    s.is_optimal() || s.is_early_stop()
}

impl QpMpc {
    /// Builds the formulation of `kind` for `model` and `spec` on the uniform grid, then the
    /// backend by calling `make_solver` with the QP (which fixes its sparsity). Refused with
    /// [`BuildError::Config`] for what [`Formulation::new`] refuses and
    /// [`BuildError::Solver`] for `make_solver`'s error or a backend whose dimensions are not
    /// the QP's. Allocates (setup time): the formulation, the backend and `O(n + m)` buffers.
    pub fn new(
        model: Arc<dyn ModelBase>,
        spec: &MpcSpec,
        kind: FormulationKind,
        make_solver: impl FnOnce(&QpProblem) -> Result<Box<dyn QpSolver>, SolverError>,
    ) -> Result<Self, BuildError> {
        Self::on_grid(model, spec, kind, PredictionGrid::uniform(), make_solver)
    }

    /// [`new`](Self::new) on `grid` ([`crate::grid`]: first interval = the control period).
    /// `model` is the `dt` model; the cached Hessian depends on the grid, so a new control
    /// period means a new `QpMpc`. Refused and allocates as [`new`](Self::new) does (the
    /// formulation's refusals are [`Formulation::on_grid`]'s).
    pub fn on_grid(
        model: Arc<dyn ModelBase>,
        spec: &MpcSpec,
        kind: FormulationKind,
        grid: PredictionGrid,
        make_solver: impl FnOnce(&QpProblem) -> Result<Box<dyn QpSolver>, SolverError>,
    ) -> Result<Self, BuildError> {
        let formulation = Formulation::on_grid(kind, model.as_ref(), spec, grid)?;
        Self::with_formulation(model, spec, formulation, make_solver)
    }

    fn with_formulation(
        model: Arc<dyn ModelBase>,
        spec: &MpcSpec,
        formulation: Formulation,
        make_solver: impl FnOnce(&QpProblem) -> Result<Box<dyn QpSolver>, SolverError>,
    ) -> Result<Self, BuildError> {
        let solver = make_solver(formulation.problem())?;
        let p = formulation.problem();
        let (n, m) = (p.n(), p.m());
        let (bn, bm) = solver.dimensions();
        if (bn, bm) != (n, m) {
            let (what, expected, got) = if bn != n {
                ("backend variables", n, bn)
            } else {
                ("backend rows", m, bm)
            };
            return Err(BuildError::Solver(SolverError::Dimension {
                what,
                expected,
                got,
            }));
        }
        let dims = formulation.dims();
        let (nx, nu, h) = (dims.nx, dims.nu, dims.horizon);
        Ok(Self {
            model,
            solver,
            weights: spec.weights.clone(),
            reference_preview: true,
            dims,
            reference: vec![0.0; dims.reference_dim * h],
            z_prev: vec![0.0; n],
            yb_prev: vec![0.0; n],
            yr_prev: vec![0.0; m],
            z_warm: vec![0.0; n],
            yb_warm: vec![0.0; n],
            yr_warm: vec![0.0; m],
            inputs: vec![0.0; nu * h],
            slacks: vec![0.0; dims.slack_len()],
            states: vec![0.0; nx * h],
            offset: vec![0.0; nu],
            lb_shifted: p.lb.clone(),
            ub_shifted: p.ub.clone(),
            offset_active: false,
            input_reference: vec![0.0; nu * h],
            q_shifted: p.q.clone(),
            have_prev: false,
            last_failed: false,
            formulation,
        })
    }

    /// [`on_grid`](Self::on_grid) for a prediction model that changes every cycle
    /// ([`MpcSolver::update_model`]): the formulation is built by
    /// [`Formulation::time_varying`]; until the first update it solves `model`'s QP. Refused
    /// and allocates as [`new`](Self::new) does (the formulation's refusals are
    /// `Formulation::time_varying`'s).
    pub fn time_varying(
        model: Arc<dyn ModelBase>,
        spec: &MpcSpec,
        kind: FormulationKind,
        grid: PredictionGrid,
        make_solver: impl FnOnce(&QpProblem) -> Result<Box<dyn QpSolver>, SolverError>,
    ) -> Result<Self, BuildError> {
        let formulation = Formulation::time_varying(kind, model.as_ref(), spec, grid)?;
        Self::with_formulation(model, spec, formulation, make_solver)
    }

    /// With `false`, a trajectory reference (`N·reference_dim` values) uses only its first
    /// setpoint for every step. Default `true`. `O(1)`.
    pub fn set_reference_preview(&mut self, on: bool) {
        self.reference_preview = on;
    }

    /// The formulation (read-only: the QP as last refreshed).
    pub fn formulation(&self) -> &Formulation {
        &self.formulation
    }

    /// The backend (read-only).
    pub fn solver(&self) -> &dyn QpSolver {
        self.solver.as_ref()
    }

    /// The variable bounds of the formulation with the input block shifted by the offset.
    fn shift_input_bounds(&mut self) {
        let p = self.formulation.problem();
        self.lb_shifted.copy_from_slice(&p.lb);
        self.ub_shifted.copy_from_slice(&p.ub);
        let nu = self.dims.nu;
        for (i, idx) in self.formulation.input_range().enumerate() {
            // ±∞ stays ±∞: which bounds are infinite is the backend's structure.
            self.lb_shifted[idx] += self.offset[i % nu];
            self.ub_shifted[idx] += self.offset[i % nu];
        }
    }

    /// Adds the input reference's terms to the formulation's linear term, into `q_shifted`:
    /// `w_k (u − ū)ᵀR(u − ū)` is the formulation's `w_k uᵀRu` plus `−2 w_k R ū` on `u_k` and the
    /// constant `w_k ūᵀRū`, which it returns. `O(n)`, no allocation.
    fn fold_input_reference(&mut self) -> f64 {
        let nu = self.dims.nu;
        let grid = self.formulation.grid();
        self.q_shifted
            .copy_from_slice(&self.formulation.problem().q);
        let mut constant = 0.0;
        for (i, idx) in self.formulation.input_range().enumerate() {
            let wr = grid.stage_scale(i / nu) * self.weights.r[i % nu];
            let u = self.input_reference[i];
            self.q_shifted[idx] -= 2.0 * wr * u;
            constant += wr * u * u;
        }
        constant
    }

    /// Chooses and installs the warm start for this cycle, the previous plan being `age`
    /// prediction steps old.
    fn install_warm_start(&mut self, age: usize) -> WarmStart {
        if !self.have_prev {
            self.solver.cold_start();
            return if self.last_failed {
                WarmStart::ColdAfterFailure
            } else {
                WarmStart::Cold
            };
        }
        let vars = self.formulation.variable_layout();
        let rows = self.formulation.row_layout();
        let first = self.formulation.grid().warm_source_of_first(age);
        let finite = vars.shift_into_from(&self.z_prev, &mut self.z_warm, first, age)
            && vars.shift_into_from(&self.yb_prev, &mut self.yb_warm, first, age)
            && rows.shift_into_from(&self.yr_prev, &mut self.yr_warm, first, age);
        if !finite {
            self.have_prev = false;
            self.solver.cold_start();
            return WarmStart::ColdAfterNonFinite;
        }
        let dual = DualWarmStart {
            bounds: &self.yb_warm,
            rows: &self.yr_warm,
        };
        match self.solver.warm_start(&self.z_warm, Some(dual)) {
            Ok(()) => WarmStart::Shifted,
            Err(_) => {
                self.solver.cold_start();
                WarmStart::ColdAfterNonFinite
            }
        }
    }
}

impl MpcSolver for QpMpc {
    fn dims(&self) -> MpcDims {
        self.dims
    }

    fn solve(&mut self, input: &MpcInput<'_>) -> Result<MpcOutcome, SolverError> {
        input.validate(self.dims)?;
        let t0 = Instant::now();
        let dim = self.dims.reference_dim;
        input.expand_reference(dim, self.reference_preview, &mut self.reference);
        // The output offset is the reference shifted by −e_k (mpc_traits::terms).
        self.formulation
            .general()
            .shift_reference(&mut self.reference);
        self.formulation.refresh(
            input.x0,
            &self.reference,
            input.u_prev,
            input.first_step_scale,
        );
        input.expand_input_reference(&mut self.input_reference);
        // The constant the input reference adds to the cost, when it is not all zeros.
        let input_reference_constant = if self.input_reference.iter().any(|&u| u != 0.0) {
            let constant = self.fold_input_reference();
            self.solver.update_linear_term(&self.q_shifted)?;
            Some(constant)
        } else {
            self.solver
                .update_linear_term(&self.formulation.problem().q)?;
            None
        };
        let p = self.formulation.problem();
        if self.offset_active {
            self.shift_input_bounds();
            let p = self.formulation.problem();
            self.solver.update_bounds(QpBounds {
                lb: &self.lb_shifted,
                ub: &self.ub_shifted,
                l: &p.l,
                u: &p.u,
            })?;
        } else {
            self.solver.update_bounds(p.bounds())?;
        }
        let warm_start = self.install_warm_start(input.plan_age_steps());
        let refresh_time = t0.elapsed();

        let mut info = self.solver.solve();
        let z = self.solver.primal();
        let finite = z.iter().all(|v| v.is_finite());
        if !finite
            && info.status != SolverStatus::PrimalInfeasible
            && info.status != SolverStatus::DualInfeasible
        {
            // A backend that claims success with a NaN in its iterate is a numerical failure.
            info.status = SolverStatus::NumericalError;
        }
        let usable = finite && keeps_iterate(info.status);
        let cost = if finite {
            let p = self.formulation.problem();
            let linear = match input_reference_constant {
                Some(constant) => dot(&self.q_shifted, z) + constant,
                None => dot(&p.q, z),
            };
            half_quad_upper(&p.p, z) + linear + self.formulation.constant()
        } else {
            f64::NAN
        };
        if finite {
            self.inputs
                .copy_from_slice(&z[self.formulation.input_range()]);
            self.slacks
                .copy_from_slice(&z[self.formulation.slack_range()]);
            self.formulation.predicted_states(z, &mut self.states);
        }
        if usable {
            self.z_prev.copy_from_slice(z);
            self.yb_prev.copy_from_slice(self.solver.dual_bounds());
            self.yr_prev.copy_from_slice(self.solver.dual_rows());
        }
        self.have_prev = usable;
        self.last_failed = !usable;
        Ok(MpcOutcome {
            info,
            warm_start,
            cost,
            refresh_time,
        })
    }

    fn inputs(&self) -> &[f64] {
        &self.inputs
    }
    fn slacks(&self) -> &[f64] {
        &self.slacks
    }
    fn predicted_states(&self) -> &[f64] {
        &self.states
    }
    fn reset(&mut self) {
        self.have_prev = false;
        self.last_failed = false;
        self.solver.cold_start();
    }
    fn weights(&self) -> &Weights {
        &self.weights
    }
    fn tuner(&self) -> Box<dyn WeightTuner> {
        Box::new(FormulationTuner {
            model: Arc::clone(&self.model),
            formulation: self.formulation.clone(),
        })
    }
    fn apply_weights(&mut self, update: &WeightUpdate) -> Result<(), SolverError> {
        if update.data.len() != self.formulation.weight_data_len() {
            return Err(SolverError::Dimension {
                what: "weight update data",
                expected: self.formulation.weight_data_len(),
                got: update.data.len(),
            });
        }
        let w = &update.weights;
        if w.q.len() != self.dims.nx || w.r.len() != self.dims.nu || w.s.len() != self.dims.nu {
            return Err(SolverError::Dimension {
                what: "weights",
                expected: self.dims.nx,
                got: w.q.len(),
            });
        }
        self.formulation.apply_weights(w, &update.data);
        self.solver
            .update_hessian(&self.formulation.problem().p.nzval)?;
        crate::weights::copy_weights(&mut self.weights, w);
        Ok(())
    }
    fn backend(&self) -> &'static str {
        self.solver.backend()
    }
    fn allocates_in_solve(&self) -> bool {
        self.solver.allocates_in_solve()
    }
    fn supports_model_update(&self) -> bool {
        self.formulation.supports_model_update()
    }
    fn supports_input_offset(&self) -> bool {
        true
    }

    fn set_input_offset(&mut self, offset: &[f64]) -> Result<(), SolverError> {
        mpc_traits::mpc::check_input_offset(offset, self.dims.nu)?;
        self.offset.copy_from_slice(offset);
        self.offset_active = offset.iter().any(|&v| v != 0.0);
        Ok(())
    }

    fn supports_general_update(&self) -> bool {
        self.formulation.supports_general_update()
    }

    fn update_general(
        &mut self,
        terms: &mpc_traits::terms::GeneralTerms,
    ) -> Result<(), SolverError> {
        self.formulation.update_general(terms)?;
        let p = self.formulation.problem();
        self.solver
            .update_matrices(Some(&p.p.nzval), Some(&p.a.nzval))
    }

    fn update_model(&mut self, model: &dyn ModelBase) -> Result<(), SolverError> {
        self.formulation.update_model(model)?;
        let p = self.formulation.problem();
        let hessian = self
            .formulation
            .model_changes_hessian()
            .then_some(p.p.nzval.as_slice());
        self.solver.update_matrices(hessian, Some(&p.a.nzval))
    }
}

/// The [`WeightTuner`] of a [`QpMpc`]: a copy of its formulation's structure that computes
/// Hessians and terminal weights off the real-time thread.
struct FormulationTuner {
    model: Arc<dyn ModelBase>,
    formulation: Formulation,
}

impl WeightTuner for FormulationTuner {
    fn new_update(&self) -> WeightUpdate {
        let d = self.formulation.dims();
        WeightUpdate {
            weights: Weights {
                q: vec![0.0; d.nx],
                r: vec![0.0; d.nu],
                s: vec![0.0; d.nu],
            },
            data: vec![0.0; self.formulation.weight_data_len()],
        }
    }

    fn prepare(&mut self, weights: &Weights, out: &mut WeightUpdate) -> Result<(), ConfigError> {
        self.formulation
            .prepare_weights(self.model.as_ref(), weights, &mut out.data)?;
        out.weights.q.clone_from(&weights.q);
        out.weights.r.clone_from(&weights.r);
        out.weights.s.clone_from(&weights.s);
        Ok(())
    }
}
