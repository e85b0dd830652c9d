//! [`ClarabelSolver`]: set up once, update values in place, solve.

use crate::layout::ConeLayout;
use crate::settings::clarabel_settings;
use crate::status::map_status;
use clarabel::algebra::CscMatrix as ClarabelCsc;
use clarabel::solver::{DefaultSolver, IPSolver};
use mpc_traits::kkt::KktScratch;
use mpc_traits::qp::{check_bounds, QpBounds, QpProblem};
use mpc_traits::solver::{
    check_values, check_warm_start, DualWarmStart, QpSettings, QpSolver, SolveInfo,
};
use mpc_traits::SolverError;
use std::time::{Duration, Instant};

const BACKEND: &str = "clarabel";

/// The Clarabel backend: a [`QpSolver`] over Clarabel's interior point method.
///
/// See the [crate docs](crate) for how bounds become cones, the status mapping, the dual
/// sign convention and the cost of each call.
pub struct ClarabelSolver {
    inner: DefaultSolver<f64>,
    layout: ConeLayout,
    /// The problem with its current values, unscaled: for residuals and the objective.
    data: QpProblem,
    /// Clarabel's right-hand side `b`, rewritten on every bound update.
    b: Vec<f64>,
    /// Values of Clarabel's stacked `A_c`, rewritten on every constraint-matrix update.
    a_c_values: Vec<f64>,
    primal: Vec<f64>,
    dual_bounds: Vec<f64>,
    dual_rows: Vec<f64>,
    scratch: KktScratch,
    /// Time spent in setup / updates since the last solve.
    pending_setup: Duration,
    last: SolveInfo,
}

impl ClarabelSolver {
    /// Validates `problem` and `settings` and builds the solver (allocates; call once).
    ///
    /// The sparsity of `P` and `A`, which bound sides are infinite and which bounds are
    /// equalities are fixed from here on; see [`QpSolver::update_bounds`].
    ///
    /// Refused with what [`QpProblem::validate`] and [`QpSettings::validate`] refuse (naming
    /// the field), and with [`SolverError::Setup`] when Clarabel refuses the data or the
    /// settings. Allocates (setup time), as the crate docs' *Cost* says.
    pub fn setup(problem: &QpProblem, settings: &QpSettings) -> Result<Self, SolverError> {
        let start = Instant::now();
        problem.validate()?;
        let clarabel_settings = clarabel_settings(settings)?;
        let (n, m) = (problem.n(), problem.m());
        let (layout, a_c) = ConeLayout::new(problem);
        let mut b = vec![0.0; layout.n_cone_rows()];
        layout.fill_b(problem.bounds(), &mut b);
        let p = ClarabelCsc::new(
            n,
            n,
            problem.p.colptr.clone(),
            problem.p.rowval.clone(),
            problem.p.nzval.clone(),
        );
        let inner =
            DefaultSolver::new(&p, &problem.q, &a_c, &b, &layout.cones(), clarabel_settings)
                .map_err(|e| SolverError::Setup {
                    backend: BACKEND,
                    message: e.to_string(),
                })?;
        Ok(Self {
            inner,
            layout,
            data: problem.clone(),
            b,
            a_c_values: a_c.nzval,
            primal: vec![0.0; n],
            dual_bounds: vec![0.0; n],
            dual_rows: vec![0.0; m],
            scratch: KktScratch::new(n, m),
            pending_setup: start.elapsed(),
            last: SolveInfo::default(),
        })
    }

    /// The outcome of the last solve ([`SolveInfo::default`] before the first one). `O(1)`.
    pub fn last_info(&self) -> &SolveInfo {
        &self.last
    }

    /// The problem with the values currently loaded (after all updates). `O(1)`.
    pub fn problem(&self) -> &QpProblem {
        &self.data
    }

    fn update_error(e: clarabel::solver::DataUpdateError) -> SolverError {
        // Only reachable if Clarabel changed the structure despite presolve and zero-dropping
        // being off; reported rather than unwrapped.
        SolverError::Setup {
            backend: BACKEND,
            message: format!("data update refused: {e}"),
        }
    }
}

/// Registered as `clarabel` (the `solver` parameter); `setup` is [`ClarabelSolver::setup`].
impl mpc_traits::solver::QpBackend for ClarabelSolver {
    const NAME: &'static str = BACKEND;

    fn setup(problem: &QpProblem, settings: &QpSettings) -> Result<Self, SolverError> {
        ClarabelSolver::setup(problem, settings)
    }
}

impl QpSolver for ClarabelSolver {
    fn backend(&self) -> &'static str {
        BACKEND
    }

    fn dimensions(&self) -> (usize, usize) {
        (self.data.n(), self.data.m())
    }

    fn update_linear_term(&mut self, q: &[f64]) -> Result<(), SolverError> {
        let start = Instant::now();
        check_values("q", q, self.data.n())?;
        self.data.q.copy_from_slice(q);
        self.inner
            .update_q(&self.data.q)
            .map_err(Self::update_error)?;
        self.pending_setup += start.elapsed();
        Ok(())
    }

    /// Replaces the bounds. Finite sides must stay finite and infinite ones infinite; an
    /// equality (`l = u` at setup) must stay an equality, while an interval may narrow to one.
    /// Refused, nothing changed, for wrong lengths ([`SolverError::Dimension`]) and bad
    /// values or another shape ([`SolverError::InvalidData`] naming the entry). No
    /// allocation; `O(n + m)`.
    fn update_bounds(&mut self, bounds: QpBounds<'_>) -> Result<(), SolverError> {
        let start = Instant::now();
        check_bounds(bounds, self.data.n(), self.data.m())?;
        self.layout.check_shape(bounds)?;
        self.data.lb.copy_from_slice(bounds.lb);
        self.data.ub.copy_from_slice(bounds.ub);
        self.data.l.copy_from_slice(bounds.l);
        self.data.u.copy_from_slice(bounds.u);
        self.layout.fill_b(bounds, &mut self.b);
        self.inner.update_b(&self.b).map_err(Self::update_error)?;
        self.pending_setup += start.elapsed();
        Ok(())
    }

    /// Replaces the values of `P` in place (no new solver object; Clarabel keeps its symbolic
    /// factorisation and refactors numerically at the next solve). Convexity is not re-checked:
    /// a non-PSD `P` shows up as a failed solve. Refused, nothing changed, for a wrong length
    /// or a value that is not finite (naming `P values`). No allocation; `O(nnz(P))`.
    fn update_hessian(&mut self, p_values: &[f64]) -> Result<(), SolverError> {
        let start = Instant::now();
        check_values("P values", p_values, self.data.p.nnz())?;
        self.data.p.nzval.copy_from_slice(p_values);
        self.inner
            .update_P(&self.data.p.nzval)
            .map_err(Self::update_error)?;
        self.pending_setup += start.elapsed();
        Ok(())
    }

    fn update_constraint_matrix(&mut self, a_values: &[f64]) -> Result<(), SolverError> {
        let start = Instant::now();
        check_values("A values", a_values, self.data.a.nnz())?;
        self.data.a.nzval.copy_from_slice(a_values);
        self.layout.fill_a_values(a_values, &mut self.a_c_values);
        self.inner
            .update_A(&self.a_c_values)
            .map_err(Self::update_error)?;
        self.pending_setup += start.elapsed();
        Ok(())
    }

    /// Checked (lengths, finite values) and then ignored: Clarabel's interior point method
    /// always starts from its own central point.
    fn warm_start(
        &mut self,
        primal: &[f64],
        dual: Option<DualWarmStart<'_>>,
    ) -> Result<(), SolverError> {
        let (n, m) = self.dimensions();
        check_warm_start(primal, dual, n, m)
    }

    /// Nothing to forget: every Clarabel solve is a cold start.
    fn cold_start(&mut self) {}

    fn solve(&mut self) -> SolveInfo {
        let start = Instant::now();
        self.inner.solve();
        let solve_time = start.elapsed();

        let solution = &self.inner.solution;
        let (status, native_status) = map_status(solution.status);
        let mut info = SolveInfo {
            status,
            native_status,
            iterations: solution.iterations,
            setup_time: std::mem::take(&mut self.pending_setup),
            solve_time,
            ..SolveInfo::default()
        };
        if status.is_infeasible() {
            // Clarabel's iterate is then an infeasibility certificate, not a point to use.
            self.primal.fill(f64::NAN);
            self.dual_bounds.fill(f64::NAN);
            self.dual_rows.fill(f64::NAN);
        } else {
            self.primal.copy_from_slice(&solution.x);
            self.layout
                .fold_duals(&solution.z, &mut self.dual_bounds, &mut self.dual_rows);
            let r = self.data.kkt_residuals_with(
                &self.primal,
                &self.dual_bounds,
                &self.dual_rows,
                &mut self.scratch,
            );
            info.objective = r.objective;
            info.primal_residual = r.primal;
            info.dual_residual = r.dual;
        }
        self.last = info;
        info
    }

    fn primal(&self) -> &[f64] {
        &self.primal
    }

    fn dual_bounds(&self) -> &[f64] {
        &self.dual_bounds
    }

    fn dual_rows(&self) -> &[f64] {
        &self.dual_rows
    }

    /// Always true: Clarabel allocates work vectors inside `solve()`.
    fn allocates_in_solve(&self) -> bool {
        true
    }
}

impl std::fmt::Debug for ClarabelSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (n, m) = self.dimensions();
        f.debug_struct("ClarabelSolver")
            .field("n", &n)
            .field("m", &m)
            .field("cone_rows", &self.layout.n_cone_rows())
            .field("last", &self.last)
            .finish_non_exhaustive()
    }
}
