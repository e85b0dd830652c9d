//! [`RiccatiMpc`]: the structured solver behind the framework's [`MpcSolver`] trait.

use crate::constraints::Constraints;
use crate::das::{Engine, Limits, Member};
use crate::riccati::{Riccati, StageWeights};
use mpc_condense::general::{slack_penalties, StageCosts};
use mpc_condense::grid::{GridModel, PredictionGrid};
use mpc_condense::weights::terminal_weight;
/// Why [`RiccatiMpc::new`] refused: the spec, weights or model (naming the parameter), or the
/// Riccati recursion (a stage's input Hessian not positive definite). The QP formulations'
/// error, so a builder maps both the same way.
pub use mpc_condense::BuildError;
use mpc_traits::error::{ConfigError, SolverError};
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::{
    MpcDims, MpcInput, MpcOutcome, MpcSolver, MpcSpec, WarmStart, WeightTuner, WeightUpdate,
    Weights,
};
use mpc_traits::solver::{QpSettings, SolveInfo, SolverStatus};
use mpc_traits::terms::GeneralTerms;
use std::sync::Arc;
use std::time::Instant;

/// The backend name (the `solver` parameter's value that selects this solver).
pub const NAME: &str = "riccati";

/// The MPC problem of [`mpc_traits::mpc`] solved on its stage structure: a dual active set
/// whose products by `H⁻¹` are Riccati solves (see the crate docs). Built once at configure;
/// [`MpcSolver::solve`], [`MpcSolver::apply_weights`] and [`MpcSolver::update_model`] never
/// allocate.
pub struct RiccatiMpc {
    /// The `dt` model (for the DARE terminal weight of a retune).
    model: Arc<dyn ModelBase>,
    grid: PredictionGrid,
    dims: MpcDims,
    limits: Limits,
    lqr: Riccati,
    /// Time-varying only: where stages offered ahead of the next model
    /// ([`MpcSolver::offer_stages`]) are factored while the solves use `lqr`; the
    /// [`MpcSolver::update_model`] that brings them swaps the two.
    next: Option<Riccati>,
    /// The lowest stage of the offers made since the last hand-over, when they form one run
    /// down from stage `N − 1` (each offer ending where the last began); `None` otherwise.
    offered_from: Option<usize>,
    /// The last [`MpcSolver::update_general`] changed the recursion's dense blocks: general
    /// terms that change every cycle (a stage-terms provider) make every stage stale again
    /// before the next solve, so a model update or an offer then only copies its stages and
    /// the factorisation waits for the next general update (or solve), instead of being done
    /// twice.
    blocks_change: bool,
    /// The rows, over the solver's copy of the spec (weights and general terms in force).
    cons: Constraints,
    engine: Engine,
    /// `P_N`, `nx · nx` row-major (not doubled).
    terminal: Vec<f64>,
    /// Stage weights in the recursion's `½`-form.
    wq: Vec<f64>,
    wr: Vec<f64>,
    ws: Vec<f64>,
    wterm: Vec<f64>,
    /// The output cost expanded per stage (`None` without one).
    costs: Option<StageCosts>,
    /// The full rate weight `S_full` (`nu · nu`, row-major), if any.
    rate_full: Option<Vec<f64>>,
    /// The recursion's dense blocks as last handed to it (`general_blocks`; empty when
    /// absent), kept to write new values in place.
    s_full_blocks: Vec<f64>,
    cost_blocks: Vec<f64>,
    /// `(l1, l2)` of every slack, `N · n_soft + n_soft_terminal`.
    penalties: Vec<(f64, f64)>,
    /// Whether the diagonal `Q` and `P_N` track the reference (else they weigh `x` itself).
    tracks: bool,
    /// The cycle's reference, `N · reference_dim`.
    reference: Vec<f64>,
    /// The cycle's input reference `ū₀ … ū_{N−1}`, `N · nu`.
    input_reference: Vec<f64>,
    reference_preview: bool,
    previous: Vec<(Member, f64)>,
    mapped: Vec<(Member, f64)>,
    have_prev: bool,
    last_failed: bool,
    inputs: Vec<f64>,
    slacks: Vec<f64>,
    states: Vec<f64>,
}

impl std::fmt::Debug for RiccatiMpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RiccatiMpc")
            .field("dims", &self.dims)
            .field("grid", &self.grid)
            .finish()
    }
}

fn not_pd(stage: usize) -> SolverError {
    SolverError::InvalidData(format!(
        "Riccati recursion: the input Hessian of stage {stage} is not positive definite (a non-finite model or weight)"
    ))
}

/// `P_N` of `spec` for `weights`, row-major.
fn terminal_rows(
    model: &dyn ModelBase,
    spec: &MpcSpec,
    weights: &Weights,
    out: &mut [f64],
) -> Result<(), ConfigError> {
    let pn = terminal_weight(model, spec.horizon, spec.terminal, weights)?;
    let nx = model.nx();
    for i in 0..nx {
        for j in 0..nx {
            out[i * nx + j] = pn[(i, j)];
        }
    }
    Ok(())
}

impl RiccatiMpc {
    /// Builds the solver for `model` (steps of `dt`) and `spec` on `grid` (first interval =
    /// the control period; stage 0 is resampled to it unless `time_varying`, whose first
    /// [`update_model`](MpcSolver::update_model) brings it). `settings`: `max_iter`,
    /// `eps_abs` (primal feasibility tolerance) and `time_limit` are used.
    ///
    /// Refused ([`BuildError`]) for a spec that does not validate against the model's sizes
    /// (naming the field), a model that cannot be resampled to the grid, a terminal weight
    /// that cannot be computed (`dare` without a solution), and a stage whose input Hessian
    /// is not positive definite. Allocates everything the cycles use
    /// ([`footprint`](crate::footprint::footprint) gives the sizes); cost: one factorisation,
    /// `O(N·(nx + nu)³)`, and one homogeneous solve per constraint row for its norm,
    /// `O(m·N·(nx + nu)²)` for `m` rows.
    pub fn new(
        model: Arc<dyn ModelBase>,
        spec: &MpcSpec,
        grid: PredictionGrid,
        settings: &QpSettings,
        time_varying: bool,
    ) -> Result<Self, BuildError> {
        let (nx, nu, h) = (model.nx(), model.nu(), spec.horizon);
        spec.validate(nx, nu)?;
        let staged = GridModel::for_build(model.as_ref(), grid, time_varying)?;
        let mut terminal = vec![0.0; nx * nx];
        terminal_rows(model.as_ref(), spec, &spec.weights, &mut terminal)?;
        let mut lqr = Riccati::new(nx, nu, h);
        lqr.set_model(&staged);
        let costs = StageCosts::new(spec, &grid, nx, nu);
        let rate_full = spec.general.rate_weight.as_ref().map(|m| {
            let mut v = vec![0.0; nu * nu];
            row_major_into(m, &mut v);
            v
        });
        let mut s_full_blocks = vec![0.0; if rate_full.is_some() { h * nu * nu } else { 0 }];
        let n1 = nx + nu;
        let mut cost_blocks = vec![
            0.0;
            if costs.is_some() {
                (h + 1) * n1 * n1
            } else {
                0
            }
        ];
        general_blocks(
            (nx, nu, h),
            &grid,
            (costs.as_ref(), rate_full.as_deref()),
            (&mut s_full_blocks, &mut cost_blocks),
        );
        lqr.set_blocks(nonempty(&s_full_blocks), nonempty(&cost_blocks));
        let cons = Constraints::new(spec.clone(), nx, nu);
        let (step, term) = slack_penalties(spec);
        let penalties: Vec<(f64, f64)> = (0..h)
            .flat_map(|_| step.iter().copied())
            .chain(term.iter().copied())
            .map(|(l1, l2)| (l1, l2.max(f64::MIN_POSITIVE)))
            .collect();
        let engine = Engine::new(&cons, &penalties);
        let cap = Engine::capacity(&cons);
        let cons_len = cons.len();
        let mut s = Self {
            dims: spec.dims(nx, nu),
            limits: Limits {
                primal_tol: settings.eps_abs,
                max_iter: settings.max_iter,
                time_limit: settings.time_limit,
            },
            model,
            grid,
            next: time_varying.then(|| lqr.clone()),
            offered_from: None,
            blocks_change: false,
            lqr,
            cons,
            engine,
            terminal,
            wq: vec![0.0; (h + 1) * nx],
            wr: vec![0.0; h * nu],
            ws: vec![0.0; h * nu],
            wterm: vec![0.0; nx * nx],
            costs,
            rate_full,
            s_full_blocks,
            cost_blocks,
            penalties,
            tracks: spec.state_tracks_reference(),
            reference: vec![0.0; h * spec.reference_dim(nx)],
            input_reference: vec![0.0; h * nu],
            reference_preview: true,
            previous: Vec::with_capacity(cap),
            // A new stage takes all members of one old stage, and two new stages can take the
            // same old one: up to one entry per constraint, never more (no push allocates).
            mapped: Vec::with_capacity(cons_len),
            have_prev: false,
            last_failed: false,
            inputs: vec![0.0; h * nu],
            slacks: vec![0.0; spec.dims(nx, nu).slack_len()],
            states: vec![0.0; h * nx],
        };
        s.refactor_weights().map_err(BuildError::Solver)?;
        s.engine.compute_norms(&mut s.lqr, &s.cons);
        Ok(s)
    }

    /// With `false`, a trajectory reference uses only its first setpoint for every step.
    /// Default `true`. `O(1)`; in force from the next solve.
    pub fn set_reference_preview(&mut self, on: bool) {
        self.reference_preview = on;
    }

    /// The weights in the recursion's form, then the factorisation. No allocation.
    fn refactor_weights(&mut self) -> Result<(), SolverError> {
        let (nx, nu, h) = (self.dims.nx, self.dims.nu, self.dims.horizon);
        let w = &self.cons.spec().weights;
        self.wq[..nx].fill(0.0);
        for k in 0..h {
            let sq = 2.0 * self.grid.stage_scale(k);
            for i in 0..nx {
                self.wq[(k + 1) * nx + i] = sq * w.q[i];
            }
            let sm = 2.0 * self.grid.move_weight_scale(k);
            for j in 0..nu {
                self.wr[k * nu + j] = sq * w.r[j];
                self.ws[k * nu + j] = sm * w.s[j];
            }
        }
        for (d, t) in self.wterm.iter_mut().zip(&self.terminal) {
            *d = 2.0 * t;
        }
        let weights = StageWeights {
            q: &self.wq,
            r: &self.wr,
            s: &self.ws,
            terminal: &self.wterm,
        };
        self.lqr.set_weights(&weights);
        // The offered stages' factors were of the old weights: the next offer (or the
        // update) refactors `next` from its last stage down, once.
        if let Some(next) = self.next.as_mut() {
            next.set_weights(&weights);
        }
        self.lqr.factor().map_err(|e| not_pd(e.stage))
    }

    /// The linear terms `−2σQ r_k` (and `−2P_N r_N`) on the states when they track the
    /// reference, and the output cost's `−2L_x r_{k+1}` on `x_{k+1}`, `−2L_u r_{k+1}` on `u_k`.
    fn linear_terms(&mut self) {
        let (nx, nu, h, nr) = (
            self.dims.nx,
            self.dims.nu,
            self.dims.horizon,
            self.dims.reference_dim,
        );
        let f_q = &mut self.engine.f_q;
        // Every entry from stage 1 on is written below; stage 0's (x₀ is measured) stays 0.
        if self.tracks {
            for k in 1..=h {
                let rk = &self.reference[(k - 1) * nx..k * nx];
                for i in 0..nx {
                    f_q[k * nx + i] = -self.wq[k * nx + i] * rk[i];
                }
            }
            let rn = &self.reference[(h - 1) * nx..];
            for i in 0..nx {
                let mut acc = 0.0;
                for j in 0..nx {
                    acc += self.wterm[i * nx + j] * rn[j];
                }
                f_q[h * nx + i] -= acc;
            }
        } else {
            f_q[nx..].fill(0.0);
        }
        // `(u − ū)ᵀ σR (u − ū)`: `−2σR ū` on each input, in the ½-form `−wr·ū`.
        let f_r = &mut self.engine.f_r;
        for ((f, w), u) in f_r.iter_mut().zip(&self.wr).zip(&self.input_reference) {
            *f = -w * u;
        }
        let Some(costs) = &self.costs else {
            return;
        };
        for k in 0..h {
            let st = costs.stage(k);
            let r = &self.reference[k * nr..(k + 1) * nr];
            for i in 0..nx {
                let mut acc = 0.0;
                for j in 0..nr {
                    acc += st.lx[(i, j)] * r[j];
                }
                f_q[(k + 1) * nx + i] -= 2.0 * acc;
            }
            for i in 0..nu {
                let mut acc = 0.0;
                for j in 0..nr {
                    acc += st.lu[(i, j)] * r[j];
                }
                f_r[k * nu + i] -= 2.0 * acc;
            }
        }
    }

    /// Maps the previous working set onto this cycle's stages (the plan aged `age` steps).
    fn map_previous(&mut self, age: usize) {
        self.mapped.clear();
        let (h, p) = (self.dims.horizon, self.cons.per_stage());
        for k in 0..h {
            let src = if k == 0 {
                self.grid.warm_source_of_first(age)
            } else {
                k.saturating_add(age)
            }
            .min(h - 1);
            for &(m, l) in &self.previous {
                if m.id / p == src && !self.cons.is_terminal(m.id) {
                    let id = k * p + m.id % p;
                    self.mapped.push((Member { id, ..m }, l));
                }
            }
        }
        // The terminal set's rows stay where they are (on `x_N` every cycle).
        for &(m, l) in &self.previous {
            if self.cons.is_terminal(m.id) {
                self.mapped.push((m, l));
            }
        }
    }

    /// The full MPC cost of the iterate (constants included).
    fn cost(&self) -> f64 {
        let (nx, nu, h, nr) = (
            self.dims.nx,
            self.dims.nu,
            self.dims.horizon,
            self.dims.reference_dim,
        );
        let w = &self.cons.spec().weights;
        let z = &self.engine.z;
        // The diagonal state weight's reference: r itself, or 0 with an output-space one.
        let target = |k: usize, i: usize| {
            if self.tracks {
                self.reference[k * nx + i]
            } else {
                0.0
            }
        };
        let mut cost = 0.0;
        for k in 0..h {
            let sq = self.grid.stage_scale(k);
            for i in 0..nx {
                let e = z.x[k * nx + i] - target(k, i);
                cost += sq * w.q[i] * e * e;
            }
            let sm = self.grid.move_weight_scale(k);
            for j in 0..nu {
                let u = z.u[k * nu + j];
                let prev = if k == 0 {
                    self.engine.u_prev[j]
                } else {
                    z.u[(k - 1) * nu + j]
                };
                let e = u - self.input_reference[k * nu + j];
                cost += sq * w.r[j] * e * e + sm * w.s[j] * (u - prev) * (u - prev);
            }
            if let Some(sf) = &self.rate_full {
                let du = |j: usize| {
                    let prev = if k == 0 {
                        self.engine.u_prev[j]
                    } else {
                        z.u[(k - 1) * nu + j]
                    };
                    z.u[k * nu + j] - prev
                };
                for i in 0..nu {
                    for j in 0..nu {
                        cost += sm * du(i) * sf[i * nu + j] * du(j);
                    }
                }
            }
            if let Some(costs) = &self.costs {
                let st = costs.stage(k);
                let x = &z.x[k * nx..(k + 1) * nx];
                let u = &z.u[k * nu..(k + 1) * nu];
                let r = &self.reference[k * nr..(k + 1) * nr];
                for i in 0..nx {
                    for j in 0..nx {
                        cost += x[i] * st.qxx[(i, j)] * x[j];
                    }
                    for j in 0..nu {
                        cost += 2.0 * x[i] * st.qxu[(i, j)] * u[j];
                    }
                    for j in 0..nr {
                        cost -= 2.0 * x[i] * st.lx[(i, j)] * r[j];
                    }
                }
                for i in 0..nu {
                    for j in 0..nu {
                        cost += u[i] * st.quu[(i, j)] * u[j];
                    }
                    for j in 0..nr {
                        cost -= 2.0 * u[i] * st.lu[(i, j)] * r[j];
                    }
                }
                for i in 0..nr {
                    for j in 0..nr {
                        cost += r[i] * st.k[(i, j)] * r[j];
                    }
                }
            }
        }
        for (e, (l1, l2)) in self.engine.eps.iter().zip(&self.penalties) {
            cost += l1 * e + l2 * e * e;
        }
        let off = (h - 1) * nx;
        for i in 0..nx {
            for j in 0..nx {
                let ei = z.x[off + i] - target(h - 1, i);
                let ej = z.x[off + j] - target(h - 1, j);
                cost += ei * self.terminal[i * nx + j] * ej;
            }
        }
        cost
    }
}

/// The dense blocks of the recursion (`crate::riccati`'s module docs) in its `½`-form,
/// written into `s_full` and `blocks` (sized for them, empty when absent): the full rate
/// weight `2 v_k S_full` per stage, and per level `k + 1` the output cost of stage `k` on
/// `x̃_{k+1} = [x_{k+1}; u_k]`, `2 [Q_xx, Q_xu; Q_xuᵀ, Q_uu]` (grid weight and terminal
/// output included by [`StageCosts`]). No allocation.
fn general_blocks(
    (nx, nu, h): (usize, usize, usize),
    grid: &PredictionGrid,
    (costs, rate_full): (Option<&StageCosts>, Option<&[f64]>),
    (s_full, blocks): (&mut [f64], &mut [f64]),
) {
    if let Some(sf) = rate_full {
        for k in 0..h {
            let sm = 2.0 * grid.move_weight_scale(k);
            for (d, s) in s_full[k * nu * nu..(k + 1) * nu * nu].iter_mut().zip(sf) {
                *d = sm * s;
            }
        }
    }
    let n = nx + nu;
    let Some(c) = costs else {
        return;
    };
    // The stages the last refill left alone keep the blocks written for them before.
    for k in (0..h).filter(|&k| c.changed()[k]) {
        let st = c.stage(k);
        let w = &mut blocks[(k + 1) * n * n..(k + 2) * n * n];
        for i in 0..nx {
            for j in 0..nx {
                w[i * n + j] = 2.0 * st.qxx[(i, j)];
            }
            for j in 0..nu {
                w[i * n + nx + j] = 2.0 * st.qxu[(i, j)];
                w[(nx + j) * n + i] = 2.0 * st.qxu[(i, j)];
            }
        }
        for i in 0..nu {
            for j in 0..nu {
                w[(nx + i) * n + nx + j] = 2.0 * st.quu[(i, j)];
            }
        }
    }
}

/// The outcome of a solve that could not run: the recursion has no factorisation of the
/// values in force.
fn unfactored(refresh_time: std::time::Duration) -> MpcOutcome {
    MpcOutcome {
        info: SolveInfo {
            status: SolverStatus::NumericalError,
            native_status: 0,
            iterations: 0,
            objective: f64::NAN,
            primal_residual: f64::NAN,
            dual_residual: f64::NAN,
            setup_time: refresh_time,
            solve_time: std::time::Duration::ZERO,
        },
        warm_start: WarmStart::ColdAfterFailure,
        cost: f64::NAN,
        refresh_time,
    }
}

/// `m` row-major into `out`.
fn row_major_into(m: &nalgebra::DMatrix<f64>, out: &mut [f64]) {
    let nc = m.ncols();
    for i in 0..m.nrows() {
        for j in 0..nc {
            out[i * nc + j] = m[(i, j)];
        }
    }
}

/// `Some(v)` unless `v` is empty (a block that is absent).
fn nonempty(v: &[f64]) -> Option<&[f64]> {
    (!v.is_empty()).then_some(v)
}

impl RiccatiMpc {
    /// [`MpcSolver::update_general`]: new values into the spec (one copy: the rows read its
    /// matrices in place, their bounds are rewritten), then the stage blocks and the
    /// recursion's dense blocks (refactored from the highest stage whose block changed). No
    /// allocation.
    fn take_general(&mut self, terms: &GeneralTerms) -> Result<(), SolverError> {
        self.cons.take_general(terms)?;
        let g = &self.cons.spec().general;
        if let (Some(c), Some(o)) = (self.costs.as_mut(), &g.output) {
            c.refill(o, &self.grid);
        }
        if let (Some(rf), Some(m)) = (self.rate_full.as_mut(), &g.rate_weight) {
            row_major_into(m, rf);
        }
        let d = self.dims;
        general_blocks(
            (d.nx, d.nu, d.horizon),
            &self.grid,
            (self.costs.as_ref(), self.rate_full.as_deref()),
            (&mut self.s_full_blocks, &mut self.cost_blocks),
        );
        let (sf, w) = (nonempty(&self.s_full_blocks), nonempty(&self.cost_blocks));
        // Both copies of the recursion hold every block written so far: only the stages the
        // refill rewrote can differ.
        let stages = self.costs.as_ref().map(StageCosts::changed);
        let changed = self.lqr.update_blocks(sf, w, stages);
        if let Some(next) = self.next.as_mut() {
            next.update_blocks(sf, w, stages);
        }
        self.blocks_change = changed.is_some();
        self.lqr.factor().map_err(|e| not_pd(e.stage))
    }
}

impl MpcSolver for RiccatiMpc {
    fn dims(&self) -> MpcDims {
        self.dims
    }

    fn solve(&mut self, input: &MpcInput<'_>) -> Result<MpcOutcome, SolverError> {
        input.validate(self.dims)?;
        let t0 = Instant::now();
        input.expand_reference(
            self.dims.reference_dim,
            self.reference_preview,
            &mut self.reference,
        );
        input.expand_input_reference(&mut self.input_reference);
        // The output offset is the reference shifted by −e_k (mpc_traits::terms).
        self.cons
            .spec()
            .general
            .shift_reference(&mut self.reference);
        self.linear_terms();
        self.engine.x0.copy_from_slice(input.x0);
        self.engine.u_prev.copy_from_slice(input.u_prev);
        self.cons
            .refresh_rates(&self.grid, input.u_prev, input.first_step_scale);
        // Current unless a model or general update failed to factor: then every solve is a
        // numerical error (no plan) until values that factor arrive.
        if self.lqr.factor().is_err() {
            self.have_prev = false;
            self.last_failed = true;
            return Ok(unfactored(t0.elapsed()));
        }
        self.engine.refresh_unconstrained(&mut self.lqr);
        let warm_start = if self.have_prev {
            self.map_previous(input.plan_age_steps());
            self.engine.start(&mut self.lqr, &self.cons, &self.mapped);
            WarmStart::Shifted
        } else {
            self.engine.clear();
            if self.last_failed {
                WarmStart::ColdAfterFailure
            } else {
                WarmStart::Cold
            }
        };
        let refresh_time = t0.elapsed();
        let t1 = Instant::now();
        let out = self.engine.solve(&mut self.lqr, &self.cons, self.limits);
        let solve_time = t1.elapsed();
        let z = &self.engine.z;
        let finite = z.u.iter().chain(&z.x).all(|v| v.is_finite());
        let status = if finite || out.status == SolverStatus::PrimalInfeasible {
            out.status
        } else {
            SolverStatus::NumericalError
        };
        let cost = if finite { self.cost() } else { f64::NAN };
        if finite {
            self.inputs.copy_from_slice(&z.u);
            self.states.copy_from_slice(&z.x);
            self.slacks.copy_from_slice(&self.engine.eps);
        }
        let usable = finite && (status.is_optimal() || status.is_early_stop());
        self.previous.clear();
        if usable {
            for (m, l) in self.engine.members.iter().zip(&self.engine.lambda) {
                self.previous.push((*m, *l));
            }
        }
        self.have_prev = usable;
        self.last_failed = !usable;
        Ok(MpcOutcome {
            info: SolveInfo {
                status,
                native_status: 0,
                iterations: out.iterations,
                objective: cost,
                primal_residual: out.primal_residual,
                dual_residual: 0.0,
                setup_time: refresh_time,
                solve_time,
            },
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
    }
    fn weights(&self) -> &Weights {
        &self.cons.spec().weights
    }
    fn tuner(&self) -> Box<dyn WeightTuner> {
        Box::new(Tuner {
            model: self.model.clone(),
            spec: self.cons.spec().clone(),
        })
    }
    fn apply_weights(&mut self, update: &WeightUpdate) -> Result<(), SolverError> {
        let nx = self.dims.nx;
        if update.data.len() != nx * nx {
            return Err(SolverError::Dimension {
                what: "weight update data (P_N)",
                expected: nx * nx,
                got: update.data.len(),
            });
        }
        update
            .weights
            .validate(nx, self.dims.nu)
            .map_err(|e| SolverError::InvalidData(e.to_string()))?;
        mpc_condense::weights::copy_weights(self.cons.weights_mut(), &update.weights);
        self.terminal.copy_from_slice(&update.data);
        self.refactor_weights()
    }
    fn backend(&self) -> &'static str {
        NAME
    }
    fn allocates_in_solve(&self) -> bool {
        false
    }
    fn supports_model_update(&self) -> bool {
        true
    }
    fn supports_input_offset(&self) -> bool {
        true
    }
    fn supports_general_update(&self) -> bool {
        true
    }
    /// Refactors from the highest stage whose output cost or full rate weight changed
    /// (bitwise) down to stage 0; new rows or bounds alone cost their copy,
    /// `O(N·nc·(nx + nu))`. No allocation unless refused.
    ///
    /// Terms of another structure than the build's are refused with the error of
    /// [`GeneralTerms::check_update`], nothing changed. An indefinite `W_k` that makes a
    /// stage's input Hessian lose definiteness is refused there ([`SolverError::InvalidData`]
    /// naming the stage); the new terms are then in force but unfactored, and every solve
    /// reports [`SolverStatus::NumericalError`] until terms or a model that factor arrive.
    fn update_general(&mut self, terms: &GeneralTerms) -> Result<(), SolverError> {
        self.take_general(terms)
    }
    fn set_input_offset(&mut self, offset: &[f64]) -> Result<(), SolverError> {
        mpc_traits::mpc::check_input_offset(offset, self.dims.nu)?;
        self.cons.shift_inputs(offset);
        Ok(())
    }
    /// Copies the stages and refactors only what changed: the backward recursion runs from
    /// the highest stage whose `A_k` or `B_k` differs from the last factored copy down to
    /// stage 0 (stage `k` depends on the stages after it only); a change of `c_k` alone, or
    /// none, costs the copy and comparison. The result is bit-identical to a full
    /// factorisation. No allocation.
    ///
    /// Once [`offer_stages`](MpcSolver::offer_stages) has offered every stage from `N − 1`
    /// down to stage 1, the model is set and factored in the copy that holds the offered
    /// stages' factors, so only the stages that differ from the offered ones (stage 0,
    /// typically) are factored here, and that copy becomes the one the solves use. Until
    /// then the update goes to the copy in use as without offers. The same comparison makes
    /// the result exact whatever was offered.
    ///
    /// Refused with [`SolverError::Dimension`] (`model (nx)` / `model (nu)`) for a model of
    /// other sizes, and with [`SolverError::InvalidData`] naming the stage whose input Hessian
    /// is not positive definite: then the solves report [`SolverStatus::NumericalError`]
    /// until a model that factors arrives, except at a hand-over, where the model in use
    /// stays.
    ///
    /// While general terms change the recursion's blocks every cycle (the last
    /// [`update_general`](MpcSolver::update_general) changed them), the stages are only
    /// copied: the next general update refactors every stage anyway, and factors the new
    /// model with it (or the next solve does), so a model that does not factor is reported
    /// there instead of here.
    fn update_model(&mut self, model: &dyn ModelBase) -> Result<(), SolverError> {
        mpc_condense::grid::check_model_size(model, self.dims.nx, self.dims.nu)?;
        let swept = self.offered_from.is_some_and(|lowest| lowest <= 1);
        let factor_now = !self.blocks_change;
        match self.next.as_mut() {
            Some(next) if swept => {
                self.offered_from = None;
                next.set_model(model);
                if factor_now {
                    next.factor().map_err(|e| not_pd(e.stage))?;
                }
                std::mem::swap(&mut self.lqr, next);
                Ok(())
            }
            _ => {
                self.lqr.set_model(model);
                if factor_now {
                    self.lqr.factor().map_err(|e| not_pd(e.stage))?;
                }
                Ok(())
            }
        }
    }

    /// Copies stages `stages` of `model` into the second copy of the factorisation and
    /// factors them there (down to `stages.start`, given `P` of the stage above from an
    /// earlier offer), leaving the model the solves use unchanged. Offered from the last
    /// stage down, one window per cycle, the next model's factorisation is spread over the
    /// cycles instead of falling on the one that brings it. No allocation. A solver built
    /// without `time_varying` ignores the offer; while general terms change the blocks every
    /// cycle (see [`update_model`](MpcSolver::update_model)) the offer is copied, not
    /// factored. Cost: the stale stages of that copy, from the highest down to
    /// `stages.start`, are factored, `O((nx + nu)³)` each (`stages.len()` of them for an offer
    /// right below the previous one).
    ///
    /// Refused with [`SolverError::Dimension`] for a model of other sizes or
    /// `stages.end > N`, and with [`SolverError::InvalidData`] naming a stage whose input
    /// Hessian is not positive definite (the model in use is not affected).
    fn offer_stages(
        &mut self,
        model: &dyn ModelBase,
        stages: std::ops::Range<usize>,
    ) -> Result<(), SolverError> {
        mpc_condense::grid::check_model_size(model, self.dims.nx, self.dims.nu)?;
        let Some(next) = self.next.as_mut() else {
            return Ok(());
        };
        if stages.end > self.dims.horizon {
            return Err(SolverError::Dimension {
                what: "offered stages (end)",
                expected: self.dims.horizon,
                got: stages.end,
            });
        }
        // One run from the end, each offer right below the last; anything else breaks it
        // (the offers still count: the hand-over compares every stage).
        self.offered_from = match self.offered_from {
            _ if stages.end == self.dims.horizon => Some(stages.start),
            Some(lowest) if stages.end == lowest => Some(stages.start),
            _ => None,
        };
        let lowest = stages.start;
        next.set_stages(model, stages);
        if self.blocks_change {
            return Ok(());
        }
        next.factor_down_to(lowest).map_err(|e| not_pd(e.stage))
    }
}

/// Prepares retunes off the real-time thread: validates the weights and solves the DARE.
struct Tuner {
    model: Arc<dyn ModelBase>,
    spec: MpcSpec,
}

impl WeightTuner for Tuner {
    fn new_update(&self) -> WeightUpdate {
        let nx = self.model.nx();
        WeightUpdate {
            weights: self.spec.weights.clone(),
            data: vec![0.0; nx * nx],
        }
    }

    fn prepare(&mut self, weights: &Weights, out: &mut WeightUpdate) -> Result<(), ConfigError> {
        weights.validate(self.model.nx(), self.model.nu())?;
        terminal_rows(self.model.as_ref(), &self.spec, weights, &mut out.data)?;
        mpc_condense::weights::copy_weights(&mut out.weights, weights);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    //! The partial refactorisation of [`MpcSolver::update_model`] against a fresh build.

    use super::*;
    use mpc_traits::conformance::SplitMix64;
    use mpc_traits::model::LtvModel;
    use mpc_traits::mpc::{SlackPenalty, TerminalCost};

    /// The conformance kit's seeded stream, uniform in `[−1, 1)`.
    struct Rng(SplitMix64);
    impl Rng {
        fn new(seed: u64) -> Self {
            Self(SplitMix64::new(seed))
        }
        fn next(&mut self) -> f64 {
            self.0.uniform(-1.0, 1.0)
        }
    }

    const NX: usize = 4;
    const NU: usize = 2;
    const N: usize = 12;

    fn spec(terminal: TerminalCost) -> MpcSpec {
        MpcSpec {
            horizon: N,
            weights: Weights {
                q: vec![10.0, 1.0, 5.0, 0.5],
                r: vec![0.1, 0.2],
                s: vec![0.05, 0.0],
            },
            terminal,
            state_lower: vec![-2.0, -1.0, -2.0, -1.0],
            state_upper: vec![2.0, 1.0, 2.0, 1.0],
            soft_indices: vec![1, 3],
            slack: SlackPenalty {
                rho1: 50.0,
                rho2: 5.0,
            },
            input_lower: vec![-1.0, -1.5],
            input_upper: vec![1.0, 1.5],
            delta_lower: vec![-0.4, -0.6],
            delta_upper: vec![0.4, 0.6],
            general: Default::default(),
        }
    }

    /// Stage `k` of `m` set to a random perturbation of a lightly damped double-integrator
    /// pair, with a random affine term.
    fn randomize(m: &mut LtvModel, k: usize, g: &mut Rng, ab: bool, c: bool) {
        let st = m.stage_mut(k);
        if ab {
            for i in 0..NX {
                for j in 0..NX {
                    let base = if i == j {
                        1.0
                    } else if j == i + 1 && i % 2 == 0 {
                        0.1
                    } else {
                        0.0
                    };
                    st.a[(i, j)] = base + 0.02 * g.next();
                }
                for j in 0..NU {
                    st.b[(i, j)] = if i / 2 == j { 0.1 } else { 0.0 } + 0.02 * g.next();
                }
            }
        }
        if c {
            for i in 0..NX {
                st.c[i] = 0.01 * g.next();
            }
        }
    }

    fn built(model: &LtvModel, terminal: TerminalCost, grid: PredictionGrid) -> RiccatiMpc {
        let settings = QpSettings {
            eps_abs: 1e-9,
            ..QpSettings::default()
        };
        RiccatiMpc::new(
            Arc::new(model.clone()),
            &spec(terminal),
            grid,
            &settings,
            true,
        )
        .unwrap()
    }

    /// Cold solves of both from the same data: the same plan to 1e-12.
    fn assert_same(a: &mut RiccatiMpc, b: &mut RiccatiMpc, g: &mut Rng, what: &str) {
        let x0: Vec<f64> = (0..NX).map(|_| 0.8 * g.next()).collect();
        let reference: Vec<f64> = (0..N * NX).map(|_| 0.5 * g.next()).collect();
        let u_prev = [0.3 * g.next(), 0.3 * g.next()];
        let input = MpcInput {
            x0: &x0,
            reference: &reference,
            u_prev: &u_prev,
            first_step_scale: 0.1,
            input_reference: &[],
        };
        a.reset();
        b.reset();
        let (oa, ob) = (a.solve(&input).unwrap(), b.solve(&input).unwrap());
        assert_eq!(oa.info.status, ob.info.status, "{what}");
        assert!(oa.info.status.is_optimal(), "{what}: {:?}", oa.info.status);
        for (name, va, vb) in [
            ("inputs", a.inputs(), b.inputs()),
            ("states", a.predicted_states(), b.predicted_states()),
            ("slacks", a.slacks(), b.slacks()),
        ] {
            for (i, (p, q)) in va.iter().zip(vb).enumerate() {
                assert!(
                    (p - q).abs() <= 1e-12 * (1.0 + q.abs()),
                    "{what}: {name}[{i}] {p} vs {q}"
                );
            }
        }
        assert!(
            (oa.cost - ob.cost).abs() <= 1e-12 * (1.0 + ob.cost.abs()),
            "{what}: cost"
        );
    }

    /// The dual active set's Gram entries from the backward sweeps alone (the half-solved
    /// gradients) equal `a_iᵀ H⁻¹ a_j` read from full homogeneous solves, for every pair of
    /// rows: state and input bounds, input rates, soft rows, the terminal stage.
    #[test]
    fn gram_entries_from_half_solves_match_full_responses() {
        let mut g = Rng::new(0x05EE_D0F6_AA11);
        let grid = PredictionGrid::with_first_interval(0.1).unwrap();
        let mut model = LtvModel::zeros(NX, NU, N).unwrap();
        for k in 0..N {
            randomize(&mut model, k, &mut g, true, true);
        }
        let mut s = built(&model, TerminalCost::ScaledQ(5.0), grid);
        s.lqr.factor().unwrap();
        let rows = s.cons.len();
        let mut worst: f64 = 0.0;
        for i in 0..rows {
            for j in 0..rows {
                let (halves, response) = s.engine.gram_entry_both_ways(&mut s.lqr, &s.cons, i, j);
                let scale = 1.0 + response.abs();
                worst = worst.max((halves - response).abs() / scale);
            }
        }
        assert!(rows > 100, "{rows} rows");
        assert!(worst < 1e-12, "largest relative difference {worst:e}");
    }

    #[test]
    fn partial_refactorisation_matches_a_fresh_build() {
        let mut g = Rng::new(0x9E37_79B9_7F4A_7C15);
        let grid = PredictionGrid::with_first_interval(0.1).unwrap();
        for terminal in [TerminalCost::None, TerminalCost::ScaledQ(5.0)] {
            let mut model = LtvModel::zeros(NX, NU, N).unwrap();
            for k in 0..N {
                randomize(&mut model, k, &mut g, true, true);
            }
            let mut incremental = built(&model, terminal, grid);
            for round in 0..40 {
                // 0: a random subset of stages (A, B and c); 1: c only; 2: stage 0 only;
                // 3: the last stage only; 4: nothing.
                let kind = round % 5;
                for k in 0..N {
                    let pick = match kind {
                        0 => g.next() < -0.4,
                        2 => k == 0,
                        3 => k == N - 1,
                        4 => false,
                        _ => true,
                    };
                    if pick {
                        randomize(&mut model, k, &mut g, kind != 1, kind <= 1);
                    }
                }
                let top = incremental.lqr.set_model(&model);
                match kind {
                    1 | 4 => assert_eq!(top, None, "round {round}: no A, B changed"),
                    2 => assert_eq!(top, Some(0), "round {round}"),
                    3 => assert_eq!(top, Some(N - 1), "round {round}"),
                    _ => {}
                }
                incremental.update_model(&model).unwrap();
                let mut fresh = built(&model, terminal, grid);
                assert_same(
                    &mut incremental,
                    &mut fresh,
                    &mut g,
                    &format!("round {round} (kind {kind})"),
                );
            }
        }
    }

    /// A fresh build of `model` with the weights `like` holds.
    fn fresh_like(model: &LtvModel, like: &RiccatiMpc, grid: PredictionGrid) -> RiccatiMpc {
        let mut fresh = built(model, TerminalCost::ScaledQ(3.0), grid);
        let mut tuner = fresh.tuner();
        let mut update = tuner.new_update();
        tuner.prepare(like.weights(), &mut update).unwrap();
        fresh.apply_weights(&update).unwrap();
        fresh
    }

    /// As `per_step_batched` drives it: every cycle the model in use gets a new stage 0 and
    /// a window of the next model is offered, from the last stage down; the sweep complete,
    /// the next model (with a new stage 0) is brought. Every plan — mid-sweep and after the
    /// hand-over — is a fresh build's, and at the hand-over only stage 0 is left to factor
    /// in the offered copy. Also with a retune between offers, an offer that the hand-over
    /// then contradicts, and a partial sweep: exact in every case.
    #[test]
    fn stages_offered_ahead_give_the_same_plan() {
        let mut g = Rng::new(0xD1B5_4A32_D192_ED03);
        let grid = PredictionGrid::with_first_interval(0.1).unwrap();
        let mut in_use = LtvModel::zeros(NX, NU, N).unwrap();
        for k in 0..N {
            randomize(&mut in_use, k, &mut g, true, true);
        }
        let mut s = built(&in_use, TerminalCost::ScaledQ(3.0), grid);
        for round in 0..12 {
            let mut next = in_use.clone();
            for k in 1..N {
                randomize(&mut next, k, &mut g, true, true);
            }
            let window = 1 + round % 3;
            let mut end = N;
            while end > 1 {
                let start = end.saturating_sub(window).max(1);
                s.offer_stages(&next, start..end).unwrap();
                end = start;
                if end == 1 {
                    break; // this cycle's update is the hand-over (below)
                }
                // The cycle's own update: stage 0 of the model in use.
                randomize(&mut in_use, 0, &mut g, true, true);
                s.update_model(&in_use).unwrap();
                if end % 2 == 0 {
                    let mut fresh = fresh_like(&in_use, &s, grid);
                    assert_same(&mut s, &mut fresh, &mut g, &format!("round {round}, {end}"));
                }
                if round == 5 && end < N / 2 {
                    // A retune mid-sweep: the offered factors are of the old weights.
                    let mut w = s.weights().clone();
                    w.q[0] *= 2.0;
                    let mut tuner = s.tuner();
                    let mut update = tuner.new_update();
                    tuner.prepare(&w, &mut update).unwrap();
                    s.apply_weights(&update).unwrap();
                }
                if round == 7 && end < N / 2 {
                    break; // a partial sweep
                }
            }
            if round % 4 == 0 {
                // Offered, then contradicted: the hand-over brings another stage 3.
                randomize(&mut next, 3, &mut g, true, false);
            }
            if round == 2 {
                // The offered copy: stage 0 (and below) stale only.
                assert_eq!(s.offered_from, Some(1));
                assert_eq!(s.next.as_ref().unwrap().stale_from(), Some(0));
            }
            randomize(&mut next, 0, &mut g, true, true);
            s.update_model(&next).unwrap();
            in_use = next;
            let mut fresh = fresh_like(&in_use, &s, grid);
            assert_same(&mut s, &mut fresh, &mut g, &format!("round {round}"));
        }
        assert!(s.offer_stages(&in_use, 0..N + 1).is_err());
    }

    /// `spec` with an output cost whose `C_k` differs per stage, drawn from `g`.
    fn with_output_cost(mut spec: MpcSpec, g: &mut Rng) -> MpcSpec {
        use mpc_traits::terms::{OutputCost, PerStage, ReferenceSpace};
        use nalgebra::DMatrix;
        let c = (0..N)
            .map(|_| DMatrix::from_fn(2, NX, |_, _| g.next()))
            .collect();
        spec.general.output = Some(OutputCost {
            offset: None,
            c: PerStage::each(c),
            d: None,
            w: PerStage::same(DMatrix::identity(2, 2) * 3.0),
            reference: ReferenceSpace::States,
            terminal: None,
        });
        spec
    }

    /// New `C_k` at every stage, as a stage-terms provider along the plan writes them.
    fn redraw_output(terms: &mut GeneralTerms, g: &mut Rng) {
        let out = terms.output.as_mut().unwrap();
        for c in out.c.values_mut() {
            c.iter_mut().for_each(|v| *v = g.next());
        }
    }

    /// With general terms that change every cycle, model updates and offers only copy and
    /// the general update factors: every plan is still a fresh build's, through offers, a
    /// hand-over and a cycle without a general update (the solve factors then).
    #[test]
    fn offers_with_general_terms_each_cycle_give_the_same_plan() {
        let mut g = Rng::new(0x5DEE_CE66_D1CE_4E5B);
        let grid = PredictionGrid::with_first_interval(0.1).unwrap();
        let settings = QpSettings {
            eps_abs: 1e-9,
            ..QpSettings::default()
        };
        let mut in_use = LtvModel::zeros(NX, NU, N).unwrap();
        for k in 0..N {
            randomize(&mut in_use, k, &mut g, true, true);
        }
        let spec = with_output_cost(spec(TerminalCost::ScaledQ(3.0)), &mut g);
        let build = |model: &LtvModel, spec: &MpcSpec| {
            RiccatiMpc::new(Arc::new(model.clone()), spec, grid, &settings, true).unwrap()
        };
        let mut s = build(&in_use, &spec);
        let mut terms = spec.general.clone();
        for round in 0..6 {
            let mut next = in_use.clone();
            for k in 1..N {
                randomize(&mut next, k, &mut g, true, true);
            }
            let mut end = N;
            while end > 1 {
                let start = end.saturating_sub(2).max(1);
                s.offer_stages(&next, start..end).unwrap();
                end = start;
                randomize(&mut in_use, 0, &mut g, true, true);
                let model = if end == 1 { &next } else { &in_use };
                s.update_model(model).unwrap();
                if end == 1 {
                    in_use = next.clone();
                }
                if !(round == 3 && end == 5) {
                    redraw_output(&mut terms, &mut g);
                    s.update_general(&terms).unwrap();
                }
                let mut fresh = build(
                    &in_use,
                    &MpcSpec {
                        general: terms.clone(),
                        ..spec.clone()
                    },
                );
                assert_same(&mut s, &mut fresh, &mut g, &format!("round {round}, {end}"));
            }
        }
    }

    #[test]
    fn a_failed_factorisation_is_redone_in_full() {
        let mut g = Rng::new(7);
        let grid = PredictionGrid::uniform();
        let mut model = LtvModel::zeros(NX, NU, N).unwrap();
        for k in 0..N {
            randomize(&mut model, k, &mut g, true, false);
        }
        let good = model.clone();
        let mut s = built(&model, TerminalCost::None, grid);
        model.stage_mut(5).b[(0, 0)] = f64::NAN;
        assert!(s.update_model(&model).is_err());
        // Back to the good stages: only stage 5 differs from the stored copy, but the
        // factors below it are stale from the failure and must be redone.
        s.update_model(&good).unwrap();
        let mut fresh = built(&good, TerminalCost::None, grid);
        assert_same(&mut s, &mut fresh, &mut g, "after a failure");
    }
}
