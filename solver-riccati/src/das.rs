//! The dual active-set iteration (DAQP's, see `solver-activeset`) with every product by
//! `H⁻¹` done by a Riccati solve ([`crate::riccati`]) instead of a dense factor.
//!
//! The primal variables are the inputs `U` and the slacks `ε`; `H` is the Hessian of the
//! MPC cost in them (the states are eliminated by the dynamics, as in the condensed form,
//! but never formed). For a working set `W` with multipliers `λ` the primal iterate is one
//! Riccati solve, `z(λ) = argmin ½ zᵀHz + (f + A_Wᵀλ)ᵀz`, and the Gram matrix
//! `M = A_W H⁻¹ A_Wᵀ` grows by one column per entering constraint `c`, from the backward
//! sweep alone of one homogeneous solve: the sweep for the right-hand side `a_c` meets the
//! gradient `g_k` at stage `k` and half-solves it, `w_k(c) = L_k⁻¹ g_k` (`L_k` the Cholesky
//! factor of the stage's input Hessian). Dynamic programming gives the value of
//! `min ½ zᵀHz + a_cᵀz` as `−½ aᵀ H⁻¹ a = −½ Σ_k ‖w_k‖²`, and the sweep is linear in `a`,
//! so `M_jc = a_jᵀ H⁻¹ a_c = Σ_k w_k(j)·w_k(c)`. A row local to stage `s` has `w_k = 0` for
//! `k > s`: the sweep runs from `s` down, the product over the stages both rows reach, and
//! each member keeps its `w` (no forward sweep, no state trajectory per column).
//!
//! **Slacks without slack bounds.** A soft row `x − ε ≤ hi` shares its slack with no other
//! member (its lower twin cannot be active at the same time). Its slack is either *fixed*
//! (`ε = 0`, the bound `ε ≥ 0` active: the row acts as a hard row) or *free* (`ε` a
//! variable: `H⁻¹` gains `1/(2ρ₂)` on the row's diagonal). Stationarity in `ε` gives the
//! bound's multiplier `μ = ρ₁ − |λ|`, so a fixed slack needs `|λ| ≤ ρ₁`, a free one
//! `|λ| ≥ ρ₁` (then `ε = (|λ| − ρ₁)/(2ρ₂) ≥ 0`). `ρ₁`, `ρ₂` are the penalties of the row's
//! own slack (the state slacks share `slack_rho_1/2`, a soft general or terminal row has
//! its own `l1`, `l2`). These are two more sign conditions on `λ`:
//! a dual step that reaches `|λ| = ρ₁` switches the row's mode (it is re-entered with the
//! other geometry) instead of dropping it. The `N·n_soft` slack bounds, almost all active,
//! thus never enter the factor, whose size is the number of *rows* in `W`.

use crate::constraints::{dot, Constraints};
use crate::riccati::{Riccati, SolveData, Trajectory};
use mpc_traits::mpc::MpcSpec;
use mpc_traits::solver::SolverStatus;
use solver_activeset::ldl::WorkingSetLdl;
use std::borrow::Borrow;
use std::time::{Duration, Instant};

/// Which bound a member holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Side {
    Lower,
    Upper,
    Equal,
}

impl Side {
    fn sign(self) -> f64 {
        match self {
            Side::Lower => -1.0,
            Side::Upper => 1.0,
            Side::Equal => 0.0,
        }
    }
}

/// A constraint in the working set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Member {
    pub(crate) id: usize,
    pub(crate) side: Side,
    /// A soft row whose slack is free (`|λ| ≥ ρ₁`).
    pub(crate) free: bool,
}

/// Tolerances and budget of one solve.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Limits {
    pub(crate) primal_tol: f64,
    pub(crate) max_iter: u32,
    pub(crate) time_limit: Option<Duration>,
}

/// What stopped a dual step early.
#[derive(Debug, Clone, Copy)]
enum Block {
    Drop(usize),
    Switch(usize),
}

/// The working set, its factor and every buffer of the iteration (sized once).
#[derive(Debug, Clone)]
pub(crate) struct Engine {
    pub(crate) members: Vec<Member>,
    pub(crate) lambda: Vec<f64>,
    lambda_star: Vec<f64>,
    ldl: WorkingSetLdl,
    gram: Vec<f64>,
    dir: Vec<f64>,
    /// Member position + 1 per constraint id (0 = not a member).
    position: Vec<usize>,
    /// Rows set aside for this solve (rounding noise on a dependent row).
    ignored: Vec<bool>,
    /// `‖a_c‖_{H⁻¹}` per constraint: violations are compared as distances.
    pub(crate) norms: Vec<f64>,
    /// The L1 and L2 penalty of every slack (`N · ns + nst`, in the slacks' order).
    rho1: Vec<f64>,
    rho2: Vec<f64>,
    /// The cycle's linear terms on the states (without multipliers).
    pub(crate) f_q: Vec<f64>,
    /// The cycle's linear terms on the inputs, `N · nu` (zero without an output cost's
    /// feedthrough: `u₋₁` enters through the augmented start state `x̃₀`).
    pub(crate) f_r: Vec<f64>,
    q: Vec<f64>,
    r: Vec<f64>,
    el: Vec<f64>,
    /// The unconstrained minimiser, the iterate and a homogeneous response.
    unc: Trajectory,
    pub(crate) z: Trajectory,
    pub(crate) eps: Vec<f64>,
    /// Half-solved gradients ([`Riccati::half_solve`]), `N · nu` per slot: one slot per
    /// member (`slot`), the free ones in `free`; a row of stage `s` fills stages `0 ..= s`.
    w: Vec<f64>,
    /// Per member (in the members' order), its slot in `w`.
    slot: Vec<usize>,
    free: Vec<usize>,
    /// The entering row's `w` (stages `0 ..= its stage`).
    w_new: Vec<f64>,
    /// The constraint `w_new` was last computed for: a dependent row re-entered along a dual
    /// ray reuses it instead of another Riccati sweep.
    w_of: Option<usize>,
    zero_e: Vec<f64>,
    pub(crate) x0: Vec<f64>,
    pub(crate) u_prev: Vec<f64>,
}

/// The outcome of [`Engine::solve`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Outcome {
    pub(crate) status: SolverStatus,
    pub(crate) iterations: u32,
    pub(crate) primal_residual: f64,
}

const SINGULAR_TOL: f64 = 1e-11;
/// The warm start's stricter test: a mapped member whose pivot is below this fraction of its
/// diagonal is left out. It is only a guess at the working set, and a nearly dependent
/// member re-entered there can give multipliers of ~1e19 at the first step (seen on the
/// xArm7 folding into its base, 150 self-collision rows mapped), ending the solve, where
/// leaving it out costs at most the iteration that adds it back if it is violated.
const WARM_SINGULAR_TOL: f64 = 1e-8;
/// Ray components below this fraction of the largest are rounding (as in `solver-activeset`).
const RAY_TOL: f64 = 1e-12;
/// Violations up to this multiple of `primal_tol` on a dependent row are rounding.
const RESIDUAL_FACTOR: f64 = 1e3;
/// Multipliers beyond this come from nearly dependent rows of a problem the iteration cannot
/// solve, not from a solution: on a feasible problem `|λ|` is of the order of a violation times
/// a weight, many decades below. An infeasible one whose rows are nearly dependent drives them
/// to ~1e17 and can then cycle between zero-length steps (seen: a soft row switching its
/// slack's mode back and forth), so the iteration stops there instead.
const LAMBDA_CAP: f64 = 1e14;

impl Engine {
    /// Buffers for `cons` (room for `cap` members); `penalties` the `(l1, l2)` of every slack
    /// (`N · ns + nst`, `l2 > 0`).
    pub(crate) fn new(cons: &Constraints, penalties: &[(f64, f64)]) -> Self {
        let (nx, nu, h) = (cons.nx, cons.nu, cons.horizon);
        let ne = h * cons.ns + cons.nst;
        assert_eq!(penalties.len(), ne, "one penalty per slack");
        let cap = Self::capacity(cons);
        Self {
            members: Vec::with_capacity(cap),
            lambda: Vec::with_capacity(cap),
            lambda_star: vec![0.0; cap + 1],
            ldl: WorkingSetLdl::new(cap),
            gram: vec![0.0; cap + 1],
            dir: vec![0.0; cap + 1],
            position: vec![0; cons.len()],
            ignored: vec![false; cons.len()],
            norms: vec![1.0; cons.len()],
            rho1: penalties.iter().map(|p| p.0).collect(),
            rho2: penalties.iter().map(|p| p.1).collect(),
            f_q: vec![0.0; (h + 1) * nx],
            f_r: vec![0.0; h * nu],
            q: vec![0.0; (h + 1) * nx],
            r: vec![0.0; h * nu],
            el: vec![0.0; ne],
            unc: Trajectory::new(nx, nu, h),
            z: Trajectory::new(nx, nu, h),
            eps: vec![0.0; ne],
            w: vec![0.0; cap * h * nu],
            slot: Vec::with_capacity(cap),
            free: (0..cap).rev().collect(),
            w_new: vec![0.0; h * nu],
            w_of: None,
            zero_e: vec![0.0; ne],
            x0: vec![0.0; nx],
            u_prev: vec![0.0; nu],
        }
    }

    /// Room for members: at most one per row, and no more independent rows than primal
    /// variables (`N·nu` inputs, plus one slack per free soft row).
    pub(crate) fn capacity<S: Borrow<MpcSpec>>(cons: &Constraints<S>) -> usize {
        cons.len()
            .min(cons.horizon * (cons.nu + cons.ns) + cons.nst)
            .max(1)
    }

    /// `‖a_c‖_{H⁻¹}` of every row with a fixed slack (at configure).
    pub(crate) fn compute_norms(&mut self, lqr: &mut Riccati, cons: &Constraints) {
        self.w_of = None; // the factor may be new
        for id in 0..cons.len() {
            let reach = self.half_solve(lqr, cons, id);
            let v = dot(&self.w_new[..reach], &self.w_new[..reach]);
            self.norms[id] = if v.is_finite() && v > 0.0 {
                v.sqrt()
            } else {
                1.0
            };
        }
    }

    /// `w` of row `id` ([module docs](self)) into `w_new`; returns how many of its values
    /// are filled (`(stage + 1) · nu`, zero beyond). Nothing to do when `w_new` already holds
    /// it.
    fn half_solve(&mut self, lqr: &mut Riccati, cons: &Constraints, id: usize) -> usize {
        let last = cons.stage_of(id);
        let reach = (last + 1) * cons.nu;
        if self.w_of == Some(id) {
            return reach;
        }
        self.w_of = Some(id);
        self.q.fill(0.0);
        self.r.fill(0.0);
        cons.inject(id, 1.0, &mut self.q, &mut self.r, &mut self.el);
        lqr.half_solve(&self.q, &self.r, last, &mut self.w_new);
        reach
    }

    /// Member `j`'s `w`, its filled part.
    fn w_of_member(&self, j: usize, cons: &Constraints) -> &[f64] {
        let len = cons.horizon * cons.nu;
        let reach = (cons.stage_of(self.members[j].id) + 1) * cons.nu;
        let start = self.slot[j] * len;
        &self.w[start..start + reach]
    }

    /// Slack `s`'s `ε` at the unconstrained minimiser (free).
    fn eps_unc(&self, s: usize) -> f64 {
        -self.rho1[s] / (2.0 * self.rho2[s])
    }

    /// The L1 penalty of `id`'s slack (`id` soft).
    fn rho1_of(&self, cons: &Constraints, id: usize) -> f64 {
        cons.slack_of(id).map_or(0.0, |(s, _)| self.rho1[s])
    }

    fn bound(cons: &Constraints, m: Member) -> f64 {
        match m.side {
            Side::Upper => cons.hi[m.id],
            Side::Lower | Side::Equal => cons.lo[m.id],
        }
    }

    /// The subproblem's right-hand side for `m`: `a_mᵀ z_unc − β_m`.
    fn rhs(&self, cons: &Constraints, m: Member) -> f64 {
        let mut val = cons.value(m.id, &self.unc.u, &self.unc.x, &self.zero_e);
        if m.free {
            if let Some((s, coef)) = cons.slack_of(m.id) {
                val += coef * self.eps_unc(s);
            }
        }
        val - Self::bound(cons, m)
    }

    /// Stages `m` against the members; appends it with multiplier `lambda0` unless the new
    /// row is dependent (`Err`, the staged row kept for the singular direction).
    fn add(
        &mut self,
        lqr: &mut Riccati,
        cons: &Constraints,
        m: Member,
        lambda0: f64,
    ) -> Result<(), ()> {
        self.add_unless_below(lqr, cons, m, lambda0, SINGULAR_TOL)
    }

    /// [`add`](Self::add) with the pivot test at `singular` (a fraction of the diagonal).
    fn add_unless_below(
        &mut self,
        lqr: &mut Riccati,
        cons: &Constraints,
        m: Member,
        lambda0: f64,
        singular: f64,
    ) -> Result<(), ()> {
        let reach = self.half_solve(lqr, cons, m.id);
        let len = self.members.len();
        for j in 0..len {
            let wj = self.w_of_member(j, cons);
            let common = wj.len().min(reach);
            self.gram[j] = dot(&wj[..common], &self.w_new[..common]);
        }
        let mut gamma = dot(&self.w_new[..reach], &self.w_new[..reach]);
        if m.free {
            if let Some((s, _)) = cons.slack_of(m.id) {
                gamma += 1.0 / (2.0 * self.rho2[s]);
            }
        }
        let pivot = self.ldl.stage(&self.gram[..len], gamma);
        if self.ldl.is_full() || !pivot.is_finite() || pivot <= singular * gamma.max(1e-300) {
            return Err(());
        }
        let rhs = self.rhs(cons, m);
        self.ldl.commit(pivot, rhs);
        let slot = self
            .free
            .pop()
            .expect("a slot per member: the factor was not full");
        let width = cons.horizon * cons.nu;
        self.w[slot * width..slot * width + reach].copy_from_slice(&self.w_new[..reach]);
        self.slot.push(slot);
        self.members.push(m);
        self.lambda.push(lambda0);
        self.position[m.id] = len + 1;
        Ok(())
    }

    fn remove(&mut self, i: usize) {
        self.ldl.remove(i);
        let gone = self.members.remove(i);
        self.free.push(self.slot.remove(i));
        self.lambda.remove(i);
        self.position[gone.id] = 0;
        for (j, m) in self.members.iter().enumerate().skip(i) {
            self.position[m.id] = j + 1;
        }
    }

    /// Drops member `i` for good: the working set's span shrank, so rows set aside as
    /// dependent may be independent now and are looked at again.
    fn drop_member(&mut self, i: usize) {
        self.remove(i);
        self.ignored.fill(false);
    }

    /// `Solved` if the final iterate keeps every row within `RESIDUAL_FACTOR · primal_tol`
    /// (the threshold below which a dependent row is set aside as rounding), else
    /// `NumericalError`. Members hold their bounds only as accurately as `λ` is known: on an
    /// infeasible, ill-conditioned problem the multipliers can grow to ~1e17 through nearly
    /// dependent rows, and the iterate they give is cancellation noise (seen: 0.8 rad over a
    /// hard state bound, while the condensed active set and Clarabel said infeasible).
    fn certified(primal_residual: f64, limits: Limits) -> SolverStatus {
        if primal_residual <= RESIDUAL_FACTOR * limits.primal_tol {
            SolverStatus::Solved
        } else {
            SolverStatus::NumericalError
        }
    }

    /// Re-enters member `i` with its slack in the other mode, keeping its multiplier.
    fn switch_mode(&mut self, lqr: &mut Riccati, cons: &Constraints, i: usize) {
        let (m, l) = (self.members[i], self.lambda[i]);
        self.remove(i);
        let flipped = Member { free: !m.free, ..m };
        // A fixed row that is dependent on the others is left out (rare: the free row was
        // independent only through its slack).
        let _ = self.add(lqr, cons, flipped, l);
    }

    /// The unconstrained minimiser for the cycle's linear terms.
    pub(crate) fn refresh_unconstrained(&mut self, lqr: &mut Riccati) {
        let data = SolveData {
            q: &self.f_q,
            r: &self.f_r,
            start: Some((&self.x0, &self.u_prev)),
            affine: true,
            last: usize::MAX,
        };
        lqr.solve(&data, &mut self.unc);
    }

    /// Starts from `previous` (members with multipliers, already mapped to this cycle's
    /// stages), skipping any that has become dependent or nearly so (`WARM_SINGULAR_TOL`). The bounds of a general row may differ
    /// from stage to stage, so a member mapped to another stage is re-read against the
    /// bounds there: an equality that is a range there holds the side its multiplier's sign
    /// says, and a side whose bound is infinite there is left out.
    pub(crate) fn start(
        &mut self,
        lqr: &mut Riccati,
        cons: &Constraints,
        previous: &[(Member, f64)],
    ) {
        self.clear();
        for &(mut m, l) in previous {
            if m.side == Side::Equal && cons.lo[m.id] != cons.hi[m.id] {
                m.side = if l >= 0.0 { Side::Upper } else { Side::Lower };
            }
            if !Self::bound(cons, m).is_finite() {
                continue;
            }
            if self.position[m.id] == 0 && !self.ldl.is_full() {
                let _ = self.add_unless_below(lqr, cons, m, l, WARM_SINGULAR_TOL);
            }
        }
    }

    /// Empties the working set (and forgets `w_new`: the factor may have changed since).
    pub(crate) fn clear(&mut self) {
        self.w_of = None;
        for m in &self.members {
            self.position[m.id] = 0;
        }
        self.free.append(&mut self.slot);
        self.members.clear();
        self.lambda.clear();
        self.ldl.clear();
    }

    /// The primal iterate for the current multipliers.
    fn primal(&mut self, lqr: &mut Riccati, cons: &Constraints) {
        self.q.copy_from_slice(&self.f_q);
        self.r.copy_from_slice(&self.f_r);
        self.el.copy_from_slice(&self.rho1);
        for (m, &l) in self.members.iter().zip(&self.lambda) {
            cons.inject(m.id, l, &mut self.q, &mut self.r, &mut self.el);
        }
        let data = SolveData {
            q: &self.q,
            r: &self.r,
            start: Some((&self.x0, &self.u_prev)),
            affine: true,
            last: usize::MAX,
        };
        lqr.solve(&data, &mut self.z);
        self.eps.fill(0.0);
        for m in self.members.iter().filter(|m| m.free) {
            if let Some((s, _)) = cons.slack_of(m.id) {
                self.eps[s] = (-self.el[s] / (2.0 * self.rho2[s])).max(0.0);
            }
        }
    }

    /// The most violated constraint outside the working set, as (id, side, violation), and
    /// the largest bound violation of every row (members and rows set aside included: the
    /// iterate's primal residual), in one scan.
    fn most_violated(&self, cons: &Constraints, tol: f64) -> (Option<(usize, Side, f64)>, f64) {
        let mut best: Option<(usize, Side, f64)> = None;
        let mut best_score = 0.0;
        let mut worst: f64 = 0.0;
        cons.scan(|id, k, row| {
            let val = cons.value_at(k, row, &self.z.u, &self.z.x, &self.eps);
            let (lo, hi) = (cons.lo[id], cons.hi[id]);
            worst = worst.max(lo - val).max(val - hi);
            if self.position[id] != 0 || self.ignored[id] {
                return;
            }
            let (viol, side) = if val < lo - tol {
                (lo - val, if lo == hi { Side::Equal } else { Side::Lower })
            } else if val > hi + tol {
                (val - hi, if lo == hi { Side::Equal } else { Side::Upper })
            } else {
                return;
            };
            if let Some((s, _)) = cons.slack_of(id) {
                // The slack is already free for the other side of this bound.
                if self.eps[s] > 0.0 {
                    return;
                }
            }
            let score = viol / self.norms[id];
            if score > best_score {
                best_score = score;
                best = Some((id, side, viol));
            }
        });
        (best, worst)
    }

    /// The dual step toward `λ*`: `None` if `λ*` is dual feasible, else the first blocking
    /// condition and its step length.
    fn blocking(&self, cons: &Constraints) -> Option<(f64, Block)> {
        let mut best: Option<(f64, Block)> = None;
        let mut consider = |a: f64, b: Block| {
            if best.is_none_or(|(ab, _)| a < ab) {
                best = Some((a.max(0.0), b));
            }
        };
        for (i, m) in self.members.iter().enumerate() {
            let s = m.side.sign();
            if s == 0.0 {
                continue;
            }
            let (mu, mus) = (s * self.lambda[i], s * self.lambda_star[i]);
            if mus < 0.0 {
                consider(mu / (mu - mus), Block::Drop(i));
            }
            if let Some((sl, _)) = cons.slack_of(m.id) {
                let rho1 = self.rho1[sl];
                if !m.free && mus > rho1 {
                    consider((rho1 - mu) / (mus - mu), Block::Switch(i));
                } else if m.free && mus < rho1 {
                    consider((mu - rho1) / (mu - mus), Block::Switch(i));
                }
            }
        }
        best
    }

    /// Runs the iteration from the current working set. No allocation.
    pub(crate) fn solve(
        &mut self,
        lqr: &mut Riccati,
        cons: &Constraints,
        limits: Limits,
    ) -> Outcome {
        let t0 = Instant::now();
        self.ignored.fill(false);
        // The factor may have changed since the last solve (a new model or weights); `start`
        // and `clear` forget `w_new` too.
        self.w_of = None;
        let mut iterations = 0u32;
        let status = loop {
            if iterations >= limits.max_iter {
                break SolverStatus::MaxIterations;
            }
            if limits.time_limit.is_some_and(|t| t0.elapsed() > t) {
                break SolverStatus::TimeLimit;
            }
            iterations += 1;
            let len = self.members.len();
            self.ldl.solve(&mut self.lambda_star[..len]);
            if self.lambda_star[..len]
                .iter()
                .any(|l| l.is_nan() || l.abs() >= LAMBDA_CAP)
            {
                self.primal(lqr, cons);
                break if self.max_violation(cons) > RESIDUAL_FACTOR * limits.primal_tol {
                    SolverStatus::PrimalInfeasible
                } else {
                    SolverStatus::NumericalError
                };
            }
            if let Some((alpha, block)) = self.blocking(cons) {
                for i in 0..len {
                    self.lambda[i] += alpha * (self.lambda_star[i] - self.lambda[i]);
                }
                match block {
                    Block::Drop(i) => self.drop_member(i),
                    Block::Switch(i) => self.switch_mode(lqr, cons, i),
                }
                continue;
            }
            self.lambda.copy_from_slice(&self.lambda_star[..len]);
            self.primal(lqr, cons);
            if self.z.u.iter().chain(&self.z.x).any(|v| !v.is_finite()) {
                break SolverStatus::NumericalError;
            }
            let (entering, primal_residual) = self.most_violated(cons, limits.primal_tol);
            let Some((id, side, viol)) = entering else {
                // The iterate is the one just computed: no final solve, no second scan.
                return Outcome {
                    status: Self::certified(primal_residual, limits),
                    iterations,
                    primal_residual,
                };
            };
            if let Err(status) = self.enter(lqr, cons, id, side, viol, limits) {
                break status;
            }
        };
        self.primal(lqr, cons);
        Outcome {
            status,
            iterations,
            primal_residual: self.max_violation(cons),
        }
    }

    /// Adds the violated constraint `id`; when its row depends on the working set, walks the
    /// dual ray first (DAQP's singular update). `Err` with the status that ends the solve.
    fn enter(
        &mut self,
        lqr: &mut Riccati,
        cons: &Constraints,
        id: usize,
        side: Side,
        viol: f64,
        limits: Limits,
    ) -> Result<(), SolverStatus> {
        let entering_sign = match side {
            Side::Equal => {
                let val = cons.value(id, &self.z.u, &self.z.x, &self.eps);
                if val > cons.hi[id] {
                    1.0
                } else {
                    -1.0
                }
            }
            s => s.sign(),
        };
        let soft = cons.slack_of(id).is_some();
        let entering_rho1 = self.rho1_of(cons, id);
        let mut member = Member {
            id,
            side,
            free: false,
        };
        let mut lambda0 = 0.0;
        for _ in 0..limits.max_iter.max(1) {
            if self.add(lqr, cons, member, lambda0).is_ok() {
                return Ok(());
            }
            let len = self.members.len();
            self.ldl.singular_direction(&mut self.dir[..len]);
            // Along the ray λ_W − t·σ·c, λ_new = σ·t the primal iterate stays put and the dual
            // objective grows: walk until a member's condition or the entering row's slack
            // bound stops it.
            let mut best: Option<(f64, Option<Block>)> = None;
            // A component at rounding level is not a direction: a step it blocks would be
            // ~1e16 long and leave multipliers whose primal iterate is cancellation noise.
            let dmax = self.dir[..len].iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if soft {
                best = Some(((entering_rho1 - entering_sign * lambda0).max(0.0), None));
            }
            for (i, m) in self.members.iter().enumerate() {
                let s = m.side.sign();
                if s == 0.0 {
                    continue;
                }
                let mu = s * self.lambda[i];
                if self.dir[i].abs() <= RAY_TOL * dmax {
                    continue;
                }
                let rate = -entering_sign * s * self.dir[i];
                let rho1 = self.rho1_of(cons, m.id);
                let mut cand = |t: f64, b: Block| {
                    if best.is_none_or(|(bt, _)| t < bt) {
                        best = Some((t.max(0.0), Some(b)));
                    }
                };
                if rate < 0.0 {
                    cand(mu / -rate, Block::Drop(i));
                    if m.free {
                        cand((mu - rho1) / -rate, Block::Switch(i));
                    }
                } else if rate > 0.0 && !m.free && cons.slack_of(m.id).is_some() {
                    cand((rho1 - mu) / rate, Block::Switch(i));
                }
            }
            let Some((t, block)) = best else {
                if viol > RESIDUAL_FACTOR * limits.primal_tol {
                    return Err(SolverStatus::PrimalInfeasible);
                }
                self.ignored[id] = true;
                return Ok(());
            };
            for i in 0..len {
                self.lambda[i] -= t * entering_sign * self.dir[i];
            }
            lambda0 += t * entering_sign;
            match block {
                None => member.free = true,
                Some(Block::Drop(i)) => self.drop_member(i),
                Some(Block::Switch(i)) => self.switch_mode(lqr, cons, i),
            }
        }
        Err(SolverStatus::MaxIterations)
    }

    /// Largest bound violation of the iterate.
    fn max_violation(&self, cons: &Constraints) -> f64 {
        let mut worst: f64 = 0.0;
        cons.scan(|id, k, row| {
            let val = cons.value_at(k, row, &self.z.u, &self.z.x, &self.eps);
            worst = worst.max(cons.lo[id] - val).max(val - cons.hi[id]);
        });
        worst
    }
}

#[cfg(test)]
impl Engine {
    /// `a_iᵀ H⁻¹ a_j` two ways: from the half-solved gradients (as the iteration forms the
    /// Gram matrix) and from a full homogeneous solve for `a_j` read at row `i` (`−a_iᵀ v`).
    pub(crate) fn gram_entry_both_ways(
        &mut self,
        lqr: &mut Riccati,
        cons: &Constraints,
        i: usize,
        j: usize,
    ) -> (f64, f64) {
        let reach_i = self.half_solve(lqr, cons, i);
        let wi = self.w_new[..reach_i].to_vec();
        let reach_j = self.half_solve(lqr, cons, j);
        let common = reach_i.min(reach_j);
        let by_halves = dot(&wi[..common], &self.w_new[..common]);
        self.q.fill(0.0);
        self.r.fill(0.0);
        cons.inject(j, 1.0, &mut self.q, &mut self.r, &mut self.el);
        let data = crate::riccati::SolveData {
            q: &self.q,
            r: &self.r,
            start: None,
            affine: false,
            last: cons.stage_of(j),
        };
        let mut v = Trajectory::new(cons.nx, cons.nu, cons.horizon);
        lqr.solve(&data, &mut v);
        let by_response = -cons.value(i, &v.u, &v.x, &self.zero_e);
        (by_halves, by_response)
    }
}
