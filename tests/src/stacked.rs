//! An independent reference for the whole MPC problem: the QP over
//! `z = [x₁ … x_N, u₀ … u_{N−1}, slacks]`, built with dense matrices straight from the cost and
//! the rows as the docs write them (`mpc_traits::mpc`, `mpc_traits::terms`,
//! docs/formulation.md), and solved by Clarabel called directly.
//!
//! Nothing here goes through `mpc-condense`'s formulations or its expansion of the general
//! terms (`mpc_condense::general`): the point is a second code path that the solvers can be
//! checked against. What it takes from elsewhere is only what is not being checked: the model
//! stages on the prediction grid (the caller's; [`Stacked::lti`] resamples stage 0 with
//! `mpc_condense::grid::resample_stage`) and the terminal weight `P_N`
//! (`mpc_condense::weights::terminal_weight`, for `dare`). The grid's scales are computed
//! here from docs/formulation.md: stage weights `w₀ = σ`, `w_k = 1`; move weights
//! `v₀ = 1/σ`, `v₁ = 2/(1+σ)`, `v_k = 1`; rate rows `σ'·Δ` for the first move (`σ'` the
//! cycle's `first_step_scale`), `(1+σ)/2·Δ` for the second.
//!
//! The cost, exactly (no ½; `ŷ` the output reference, `r̂` the state cost's reference: `r`
//! for a state-space reference, 0 for an output-space one):
//!
//! ```text
//!   Σ_{k=0..N−1} w_k (x_{k+1} − r̂_{k+1})ᵀ Q (x_{k+1} − r̂_{k+1}) + (x_N − r̂_N)ᵀ P_N (x_N − r̂_N)
//! + Σ_{k=0..N−1} [ w_k u_kᵀ R u_k + v_k Δu_kᵀ (S + S_full) Δu_k ]
//! + Σ_{k=0..N−1} w_k (C_k x_{k+1} + D_k u_k − ŷ_k)ᵀ W_k (…) + (C_N x_N − ŷ_N)ᵀ W_N (…)
//! + ρ₁ Σ ε + ρ₂ Σ ε²   (soft state bounds)   + Σ (l1 ε + l2 ε²)   (soft rows)
//! ```
//!
//! [`Stacked::cost`] evaluates it term by term for any plan (also a solver's), apart from the
//! assembled QP, and [`Stacked::violation`] measures how far a plan is from the rows.

use mpc_condense::grid::resample_stage;
use mpc_condense::weights::terminal_weight;
use mpc_condense::PredictionGrid;
use mpc_traits::error::ConfigError;
use mpc_traits::model::LtiModel;
use mpc_traits::mpc::MpcSpec;
use mpc_traits::terms::{ReferenceSpace, SoftRow};
use nalgebra::{DMatrix, DVector};

/// One stage of the model on the prediction grid: `x_{k+1} = A x_k + B u_k + c`.
#[derive(Debug, Clone)]
pub struct StageModel {
    /// `A_k`.
    pub a: DMatrix<f64>,
    /// `B_k`.
    pub b: DMatrix<f64>,
    /// `c_k`.
    pub c: DVector<f64>,
}

/// One cycle's problem, ready to be stacked.
#[derive(Debug, Clone)]
pub struct Stacked {
    /// Everything but the model.
    pub spec: MpcSpec,
    /// The `N` stages on the prediction grid (stage 0 spans the first interval).
    pub stages: Vec<StageModel>,
    /// The terminal weight `P_N`.
    pub p_n: DMatrix<f64>,
    /// The grid's σ = `T/dt` (stage and move weights, the second rate row).
    pub grid_sigma: f64,
    /// The cycle's `first_step_scale` σ' (the first rate row).
    pub first_step_scale: f64,
    /// Measured state.
    pub x0: Vec<f64>,
    /// Last applied input.
    pub u_prev: Vec<f64>,
    /// The reference of every step, `N · reference_dim` (expanded).
    pub reference: Vec<f64>,
}

/// How the reference solve ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Clarabel's `Solved`.
    Solved,
    /// Clarabel's `PrimalInfeasible` or `AlmostPrimalInfeasible`.
    Infeasible,
    /// Anything else (Clarabel's status, printed).
    Failed(String),
}

/// The reference's answer.
#[derive(Debug, Clone)]
pub struct Solution {
    /// How the solve ended.
    pub status: Status,
    /// `u₀ … u_{N−1}`, step-major.
    pub u: Vec<f64>,
    /// `x₁ … x_N`, step-major.
    pub x: Vec<f64>,
    /// `N · n_soft` step-major (soft states, then soft general rows), then the terminal ones.
    pub slacks: Vec<f64>,
    /// The full MPC cost of the plan ([`Stacked::cost`]), constants included.
    pub objective: f64,
}

/// `J(z) = zᵀ H z + fᵀ z + c₀` (no ½) and the rows `A_eq z = b_eq`, `A_in z ≤ b_in`.
#[derive(Debug, Clone)]
pub struct StackedQp {
    /// Quadratic part (symmetric).
    pub h: DMatrix<f64>,
    /// Linear part.
    pub f: DVector<f64>,
    /// Constant.
    pub c0: f64,
    /// Equality rows (the dynamics).
    pub a_eq: DMatrix<f64>,
    /// Their right-hand sides.
    pub b_eq: DVector<f64>,
    /// Inequality rows, every finite bound one row `a·z ≤ b`.
    pub a_in: DMatrix<f64>,
    /// Their right-hand sides.
    pub b_in: DVector<f64>,
}

/// Accumulates `J` from residual terms `scale · (M z − m)ᵀ W (M z − m)`.
struct Quad {
    h: DMatrix<f64>,
    f: DVector<f64>,
    c0: f64,
}

impl Quad {
    /// Adds `scale·(M z − m)ᵀ W (M z − m)` where `M z = Σ blocks_i · z[offset_i ..]`.
    fn add(&mut self, blocks: &[(usize, &DMatrix<f64>)], m: &DVector<f64>, w: &DMatrix<f64>) {
        let nz = self.f.len();
        let mut big = DMatrix::zeros(m.len(), nz);
        for (off, b) in blocks {
            let mut view = big.view_mut((0, *off), (b.nrows(), b.ncols()));
            view += *b;
        }
        let wm = w * &big;
        self.h += big.transpose() * &wm;
        self.f -= wm.transpose() * m * 2.0;
        self.c0 += (m.transpose() * w * m)[(0, 0)];
    }
}

/// Collects inequality rows `a·z ≤ b`.
struct Rows {
    nz: usize,
    a: Vec<DVector<f64>>,
    b: Vec<f64>,
}

impl Rows {
    /// `lo ≤ Σ coef·z[i] (± slack) ≤ hi`: the finite sides, a slack `ε` (index) widening both.
    fn interval(&mut self, terms: &[(usize, f64)], lo: f64, hi: f64, slack: Option<usize>) {
        let mut row = DVector::zeros(self.nz);
        for &(i, v) in terms {
            row[i] += v;
        }
        if hi.is_finite() {
            let mut r = row.clone();
            if let Some(s) = slack {
                r[s] -= 1.0;
            }
            self.a.push(r);
            self.b.push(hi);
        }
        if lo.is_finite() {
            let mut r = -row;
            if let Some(s) = slack {
                r[s] -= 1.0;
            }
            self.a.push(r);
            self.b.push(-lo);
        }
    }
}

fn diag(v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_diagonal(&DVector::from_column_slice(v))
}

impl Stacked {
    /// An LTI model (steps of `dt`) on `grid`: stage 0 resampled to the first interval when
    /// the grid is not uniform, `P_N` from `mpc_condense::weights::terminal_weight` on the
    /// `dt` model. `reference` is one setpoint or `N` of them (`reference_dim` each).
    pub fn lti(
        model: &LtiModel,
        spec: &MpcSpec,
        grid: PredictionGrid,
        x0: &[f64],
        u_prev: &[f64],
        reference: &[f64],
        first_step_scale: f64,
    ) -> Result<Self, ConfigError> {
        let n = spec.horizon;
        let mut stages = vec![
            StageModel {
                a: model.a().clone(),
                b: model.b().clone(),
                c: model.c().clone(),
            };
            n
        ];
        if !grid.is_uniform() {
            let (a, b, c) =
                resample_stage(model.a(), model.b(), model.c(), grid.first_interval_steps())?;
            stages[0] = StageModel { a, b, c };
        }
        let p_n = terminal_weight(model, n, spec.terminal, &spec.weights)?;
        Ok(Self::staged(
            spec,
            stages,
            p_n,
            grid.first_interval_steps(),
            x0,
            u_prev,
            reference,
            first_step_scale,
        ))
    }

    /// From the stages on the grid and `P_N` as given.
    #[allow(clippy::too_many_arguments)]
    pub fn staged(
        spec: &MpcSpec,
        stages: Vec<StageModel>,
        p_n: DMatrix<f64>,
        grid_sigma: f64,
        x0: &[f64],
        u_prev: &[f64],
        reference: &[f64],
        first_step_scale: f64,
    ) -> Self {
        let nx = x0.len();
        let dim = spec.reference_dim(nx);
        let n = spec.horizon;
        let reference = if reference.len() == dim {
            reference.repeat(n)
        } else {
            assert_eq!(reference.len(), n * dim, "reference: dim or N·dim values");
            reference.to_vec()
        };
        Self {
            spec: spec.clone(),
            stages,
            p_n,
            grid_sigma,
            first_step_scale,
            x0: x0.to_vec(),
            u_prev: u_prev.to_vec(),
            reference,
        }
    }

    fn nx(&self) -> usize {
        self.x0.len()
    }
    fn nu(&self) -> usize {
        self.u_prev.len()
    }
    fn n(&self) -> usize {
        self.spec.horizon
    }

    /// Stage weight `w_k = h_k/dt`: σ for `k = 0`, else 1.
    pub fn stage_weight(&self, k: usize) -> f64 {
        if k == 0 {
            self.grid_sigma
        } else {
            1.0
        }
    }

    /// Move weight `v_k = dt/τ_k`: `1/σ`, `2/(1+σ)`, then 1.
    pub fn move_weight(&self, k: usize) -> f64 {
        match k {
            0 => 1.0 / self.grid_sigma,
            1 => 2.0 / (1.0 + self.grid_sigma),
            _ => 1.0,
        }
    }

    /// Bounds of `Δu_k[j]`: `σ'·Δ`, `(1+σ)/2·Δ`, then `Δ`.
    pub fn rate_bounds(&self, j: usize, k: usize) -> (f64, f64) {
        let s = match k {
            0 => self.first_step_scale,
            1 => 0.5 * (1.0 + self.grid_sigma),
            _ => 1.0,
        };
        (self.spec.delta_lower[j] * s, self.spec.delta_upper[j] * s)
    }

    /// The reference of step `k + 1` (`r_{k+1}`, `reference_dim` values).
    fn r(&self, k: usize) -> &[f64] {
        let dim = self.spec.reference_dim(self.nx());
        &self.reference[k * dim..(k + 1) * dim]
    }

    /// The state cost's reference at `x_{k+1}`: `r_{k+1}`, or 0 for an output-space one.
    fn state_ref(&self, k: usize) -> DVector<f64> {
        if self.spec.state_tracks_reference() {
            DVector::from_column_slice(self.r(k))
        } else {
            DVector::zeros(self.nx())
        }
    }

    /// The output reference `ŷ` for outputs `c` at `x_{k+1}` (`C r_{k+1}` or `[r_{k+1}; 0]`).
    fn output_ref(&self, k: usize, c: &DMatrix<f64>, space: ReferenceSpace) -> DVector<f64> {
        match space {
            ReferenceSpace::States => c * DVector::from_column_slice(self.r(k)),
            ReferenceSpace::Outputs { dim } => {
                let mut y = DVector::zeros(c.nrows());
                y.rows_mut(0, dim)
                    .copy_from(&DVector::from_column_slice(self.r(k)));
                y
            }
        }
    }

    /// Variables: `x₁ … x_N`, `u₀ … u_{N−1}`, `N · n_soft` slacks, the terminal slacks.
    pub fn n_vars(&self) -> usize {
        let (nx, nu, n) = (self.nx(), self.nu(), self.n());
        n * (nx + nu) + n * self.spec.n_soft() + self.spec.n_soft_terminal()
    }
    /// Offset of `x_{k+1}` (stage `k`).
    fn xo(&self, k: usize) -> usize {
        k * self.nx()
    }
    /// Offset of `u_k`.
    fn uo(&self, k: usize) -> usize {
        self.n() * self.nx() + k * self.nu()
    }
    /// Offset of slack `s` of step `k`.
    fn so(&self, k: usize, s: usize) -> usize {
        self.n() * (self.nx() + self.nu()) + k * self.spec.n_soft() + s
    }
    /// Offset of terminal slack `t`.
    fn to(&self, t: usize) -> usize {
        self.n() * (self.nx() + self.nu() + self.spec.n_soft()) + t
    }

    /// The stacked QP.
    pub fn qp(&self) -> StackedQp {
        let (nx, nu, n) = (self.nx(), self.nu(), self.n());
        let nz = self.n_vars();
        let sp = &self.spec;
        let g = &sp.general;
        let mut j = Quad {
            h: DMatrix::zeros(nz, nz),
            f: DVector::zeros(nz),
            c0: 0.0,
        };
        let eye_x = DMatrix::identity(nx, nx);
        let eye_u = DMatrix::identity(nu, nu);
        let q = diag(&sp.weights.q);
        let r = diag(&sp.weights.r);
        let mut s = diag(&sp.weights.s);
        if let Some(sf) = &g.rate_weight {
            s += sf;
        }
        let u_prev = DVector::from_column_slice(&self.u_prev);
        for k in 0..n {
            let w = self.stage_weight(k);
            // State and input weights.
            j.add(&[(self.xo(k), &eye_x)], &self.state_ref(k), &(&q * w));
            j.add(&[(self.uo(k), &eye_u)], &DVector::zeros(nu), &(&r * w));
            // The move Δu_k = u_k − u_{k−1} (u₋₁ a constant).
            let sv = &s * self.move_weight(k);
            if k == 0 {
                j.add(&[(self.uo(0), &eye_u)], &u_prev, &sv);
            } else {
                let minus = -&eye_u;
                j.add(
                    &[(self.uo(k), &eye_u), (self.uo(k - 1), &minus)],
                    &DVector::zeros(nu),
                    &sv,
                );
            }
            // The output cost.
            if let Some(o) = &g.output {
                let c = o.c.at(k);
                let yhat = self.output_ref(k, c, o.reference);
                let ww = o.w.at(k) * w;
                match &o.d {
                    Some(d) => j.add(&[(self.xo(k), c), (self.uo(k), d.at(k))], &yhat, &ww),
                    None => j.add(&[(self.xo(k), c)], &yhat, &ww),
                }
            }
        }
        // Terminal weight and terminal output on x_N.
        j.add(
            &[(self.xo(n - 1), &eye_x)],
            &self.state_ref(n - 1),
            &self.p_n,
        );
        if let Some(t) = g
            .output
            .as_ref()
            .and_then(|o| o.terminal.as_ref().map(|t| (o, t)))
        {
            let (o, t) = t;
            let yhat = self.output_ref(n - 1, &t.c, o.reference);
            j.add(&[(self.xo(n - 1), &t.c)], &yhat, &t.w);
        }
        // Slacks: ρ₁ε + ρ₂ε² per soft state, l1 ε + l2 ε² per soft row.
        let soft_rows = g.soft_rows();
        let pen = |s: usize| -> (f64, f64) {
            if s < sp.soft_indices.len() {
                (sp.slack.rho1, sp.slack.rho2)
            } else {
                let SoftRow { l1, l2, .. } = soft_rows[s - sp.soft_indices.len()];
                (l1, l2)
            }
        };
        for k in 0..n {
            for si in 0..sp.n_soft() {
                let (l1, l2) = pen(si);
                let i = self.so(k, si);
                j.h[(i, i)] += l2;
                j.f[i] += l1;
            }
        }
        for (t, row) in g.soft_terminal_rows().iter().enumerate() {
            let i = self.to(t);
            j.h[(i, i)] += row.l2;
            j.f[i] += row.l1;
        }

        // Dynamics: x_{k+1} − A_k x_k − B_k u_k = c_k (x₀ known).
        let mut a_eq = DMatrix::zeros(n * nx, nz);
        let mut b_eq = DVector::zeros(n * nx);
        for (k, st) in self.stages.iter().enumerate() {
            let rows = k * nx;
            a_eq.view_mut((rows, self.xo(k)), (nx, nx))
                .copy_from(&eye_x);
            a_eq.view_mut((rows, self.uo(k)), (nx, nu))
                .copy_from(&(-&st.b));
            let mut rhs = st.c.clone();
            if k == 0 {
                rhs += &st.a * DVector::from_column_slice(&self.x0);
            } else {
                a_eq.view_mut((rows, self.xo(k - 1)), (nx, nx))
                    .copy_from(&(-&st.a));
            }
            b_eq.rows_mut(rows, nx).copy_from(&rhs);
        }

        let mut rows = Rows {
            nz,
            a: Vec::new(),
            b: Vec::new(),
        };
        for k in 0..n {
            // State boxes, hard or soft.
            for i in 0..nx {
                let soft = sp.soft_indices.iter().position(|&s| s == i);
                rows.interval(
                    &[(self.xo(k) + i, 1.0)],
                    sp.state_lower[i],
                    sp.state_upper[i],
                    soft.map(|s| self.so(k, s)),
                );
            }
            // Input boxes and rate rows.
            for jj in 0..nu {
                rows.interval(
                    &[(self.uo(k) + jj, 1.0)],
                    sp.input_lower[jj],
                    sp.input_upper[jj],
                    None,
                );
                let (lo, hi) = self.rate_bounds(jj, k);
                if k == 0 {
                    let p = self.u_prev[jj];
                    rows.interval(&[(self.uo(0) + jj, 1.0)], lo + p, hi + p, None);
                } else {
                    rows.interval(
                        &[(self.uo(k) + jj, 1.0), (self.uo(k - 1) + jj, -1.0)],
                        lo,
                        hi,
                        None,
                    );
                }
            }
            // General rows.
            if let Some(gr) = &g.rows {
                let (gm, lo, hi) = (gr.g.at(k), gr.lower.at(k), gr.upper.at(k));
                for i in 0..gr.nc() {
                    let mut terms: Vec<(usize, f64)> =
                        (0..nx).map(|c| (self.xo(k) + c, gm[(i, c)])).collect();
                    if let Some(h) = &gr.h {
                        let h = h.at(k);
                        terms.extend((0..nu).map(|c| (self.uo(k) + c, h[(i, c)])));
                    }
                    let soft = gr.soft.iter().position(|s| s.row == i);
                    let slack = soft.map(|s| self.so(k, sp.soft_indices.len() + s));
                    rows.interval(&terms, lo[i], hi[i], slack);
                }
            }
        }
        // Terminal set on x_N.
        if let Some(ts) = &g.terminal_set {
            for i in 0..ts.g.nrows() {
                let terms: Vec<(usize, f64)> = (0..nx)
                    .map(|c| (self.xo(n - 1) + c, ts.g[(i, c)]))
                    .collect();
                let soft = ts.soft.iter().position(|s| s.row == i);
                rows.interval(&terms, ts.lower[i], ts.upper[i], soft.map(|t| self.to(t)));
            }
        }
        // Slacks are non-negative.
        for i in n * (nx + nu)..nz {
            rows.interval(&[(i, 1.0)], 0.0, f64::INFINITY, None);
        }
        let m = rows.a.len();
        let mut a_in = DMatrix::zeros(m, nz);
        for (i, r) in rows.a.iter().enumerate() {
            a_in.row_mut(i).copy_from(&r.transpose());
        }
        StackedQp {
            h: (&j.h + j.h.transpose()) * 0.5,
            f: j.f,
            c0: j.c0,
            a_eq,
            b_eq,
            a_in,
            b_in: DVector::from_vec(rows.b),
        }
    }

    /// Solves the stacked QP with Clarabel at tight tolerances; the slacks are then the exact
    /// ones its plan needs ([`slacks_for`](Self::slacks_for)) and the objective its cost.
    pub fn solve(&self) -> Solution {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{
            DefaultSettings, DefaultSolver, IPSolver, SolverStatus as Native, SupportedConeT,
        };
        let qp = self.qp();
        let nz = self.n_vars();
        let (meq, min) = (qp.a_eq.nrows(), qp.a_in.nrows());
        let csc = |m: &DMatrix<f64>, upper: bool| {
            let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
            for c in 0..m.ncols() {
                for r in 0..m.nrows() {
                    if (!upper || r <= c) && m[(r, c)] != 0.0 {
                        rowval.push(r);
                        nzval.push(m[(r, c)]);
                    }
                }
                colptr.push(rowval.len());
            }
            CscMatrix::new(m.nrows(), m.ncols(), colptr, rowval, nzval)
        };
        let p = csc(&(&qp.h * 2.0), true);
        let mut a = DMatrix::zeros(meq + min, nz);
        a.rows_mut(0, meq).copy_from(&qp.a_eq);
        a.rows_mut(meq, min).copy_from(&qp.a_in);
        let b: Vec<f64> = qp.b_eq.iter().chain(qp.b_in.iter()).copied().collect();
        let cones = [
            SupportedConeT::ZeroConeT(meq),
            SupportedConeT::NonnegativeConeT(min),
        ];
        let settings = DefaultSettings {
            verbose: false,
            max_iter: 400,
            tol_gap_abs: 1e-11,
            tol_gap_rel: 1e-11,
            tol_feas: 1e-11,
            tol_ktratio: 1e-9,
            ..DefaultSettings::default()
        };
        let mut solver =
            DefaultSolver::new(&p, qp.f.as_slice(), &csc(&a, false), &b, &cones, settings)
                .expect("the stacked QP's shapes are consistent");
        solver.solve();
        let sol = &solver.solution;
        let status = match sol.status {
            Native::Solved => Status::Solved,
            Native::PrimalInfeasible | Native::AlmostPrimalInfeasible => Status::Infeasible,
            other => Status::Failed(format!("{other:?}")),
        };
        let (nx, nu, n) = (self.nx(), self.nu(), self.n());
        let z = &sol.x;
        let x = z[..n * nx].to_vec();
        let u = z[n * nx..n * (nx + nu)].to_vec();
        // Given the plan, each slack's problem is min l1·ε + l2·ε² over ε ≥ max(0, violation):
        // its exact value. The interior point's own is only as accurate as the cost's
        // sensitivity to it, which vanishes at ε = 0 when l1 = 0 (l2·ε² below the gap).
        let slacks = self.slacks_for(&u, &x);
        debug_assert_eq!(slacks.len(), z.len() - n * (nx + nu));
        let objective = self.cost(&u, &x, &slacks);
        Solution {
            status,
            u,
            x,
            slacks,
            objective,
        }
    }

    /// The slacks a plan needs: for each soft state bound, soft general row and soft
    /// terminal row, `max(0, lower − row, row − upper)` (solvers' layout).
    pub fn slacks_for(&self, u: &[f64], x: &[f64]) -> Vec<f64> {
        let (nx, nu, n) = (self.nx(), self.nu(), self.n());
        let sp = &self.spec;
        let g = &sp.general;
        let need = |v: f64, lo: f64, hi: f64| (lo - v).max(v - hi).max(0.0);
        let mut out = Vec::with_capacity(n * sp.n_soft() + sp.n_soft_terminal());
        for k in 0..n {
            let xk = DVector::from_column_slice(&x[k * nx..(k + 1) * nx]);
            let uk = DVector::from_column_slice(&u[k * nu..(k + 1) * nu]);
            for &i in &sp.soft_indices {
                out.push(need(xk[i], sp.state_lower[i], sp.state_upper[i]));
            }
            if let Some(r) = &g.rows {
                let mut v = r.g.at(k) * &xk;
                if let Some(h) = &r.h {
                    v += h.at(k) * &uk;
                }
                for s in &r.soft {
                    out.push(need(v[s.row], r.lower.at(k)[s.row], r.upper.at(k)[s.row]));
                }
            }
        }
        if let Some(t) = &g.terminal_set {
            let v = &t.g * DVector::from_column_slice(&x[(n - 1) * nx..]);
            for s in &t.soft {
                out.push(need(v[s.row], t.lower[s.row], t.upper[s.row]));
            }
        }
        out
    }

    /// The full MPC cost of a plan, term by term as the module docs write it (constants
    /// included), not through the assembled QP. `u`, `x` step-major; `slacks` in the solvers'
    /// layout (`N · n_soft` step-major, then the terminal ones).
    pub fn cost(&self, u: &[f64], x: &[f64], slacks: &[f64]) -> f64 {
        let (nx, nu, n) = (self.nx(), self.nu(), self.n());
        let sp = &self.spec;
        let g = &sp.general;
        let xk = |k: usize| DVector::from_column_slice(&x[k * nx..(k + 1) * nx]);
        let uk = |k: usize| DVector::from_column_slice(&u[k * nu..(k + 1) * nu]);
        let quad = |e: &DVector<f64>, w: &DMatrix<f64>| (e.transpose() * w * e)[(0, 0)];
        let q = diag(&sp.weights.q);
        let r = diag(&sp.weights.r);
        let mut s = diag(&sp.weights.s);
        if let Some(sf) = &g.rate_weight {
            s += sf;
        }
        let mut j = 0.0;
        for k in 0..n {
            let w = self.stage_weight(k);
            j += w * quad(&(xk(k) - self.state_ref(k)), &q);
            j += w * quad(&uk(k), &r);
            let prev = if k == 0 {
                DVector::from_column_slice(&self.u_prev)
            } else {
                uk(k - 1)
            };
            j += self.move_weight(k) * quad(&(uk(k) - prev), &s);
            if let Some(o) = &g.output {
                let c = o.c.at(k);
                let mut y = c * xk(k);
                if let Some(d) = &o.d {
                    y += d.at(k) * uk(k);
                }
                j += w * quad(&(y - self.output_ref(k, c, o.reference)), o.w.at(k));
            }
        }
        j += quad(&(xk(n - 1) - self.state_ref(n - 1)), &self.p_n);
        if let Some(o) = &g.output {
            if let Some(t) = &o.terminal {
                let e = &t.c * xk(n - 1) - self.output_ref(n - 1, &t.c, o.reference);
                j += quad(&e, &t.w);
            }
        }
        let ns = sp.n_soft();
        let nsi = sp.soft_indices.len();
        for k in 0..n {
            for si in 0..ns {
                let e = slacks[k * ns + si];
                let (l1, l2) = if si < nsi {
                    (sp.slack.rho1, sp.slack.rho2)
                } else {
                    let row = g.soft_rows()[si - nsi];
                    (row.l1, row.l2)
                };
                j += l1 * e + l2 * e * e;
            }
        }
        for (t, row) in g.soft_terminal_rows().iter().enumerate() {
            let e = slacks[n * ns + t];
            j += row.l1 * e + row.l2 * e * e;
        }
        j
    }

    /// The largest violation of any row by a plan: the dynamics (simulated from `x₀`), the
    /// boxes, the rate rows, the general rows and the terminal set (soft ones widened by
    /// their slacks), and negative slacks.
    pub fn violation(&self, u: &[f64], x: &[f64], slacks: &[f64]) -> f64 {
        let nz = self.n_vars();
        let mut z = Vec::with_capacity(nz);
        z.extend_from_slice(x);
        z.extend_from_slice(u);
        z.extend_from_slice(slacks);
        assert_eq!(
            z.len(),
            nz,
            "plan length: x {} u {} slacks {}",
            x.len(),
            u.len(),
            slacks.len()
        );
        let z = DVector::from_vec(z);
        let qp = self.qp();
        let eq = (&qp.a_eq * &z - &qp.b_eq).amax();
        let ineq = (&qp.a_in * &z - &qp.b_in).max().max(0.0);
        eq.max(ineq)
    }

    /// `zᵀ H z + fᵀ z + c₀` of the assembled QP at a plan (for the self-check against
    /// [`cost`](Self::cost)).
    pub fn qp_objective(&self, u: &[f64], x: &[f64], slacks: &[f64]) -> f64 {
        let qp = self.qp();
        let z = DVector::from_iterator(self.n_vars(), x.iter().chain(u).chain(slacks).copied());
        (z.transpose() * &qp.h * &z)[(0, 0)] + qp.f.dot(&z) + qp.c0
    }
}
