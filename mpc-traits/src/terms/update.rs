//! Replacing the values of the general terms every cycle: the structure check, the in-place
//! copy, and the trait of whoever computes them ([`StageTerms`]).
//!
//! A solver is built once with a [`GeneralTerms`] that fixes its structure: which terms are
//! present, their sizes, whether each value is shared by every stage or given per stage, and
//! the soft rows with their penalties. A time-varying problem — outputs and rows linearised
//! along the plan, obstacles that move — then replaces the *values* (`C_k`, `D_k`, `W_k`,
//! `G_k`, `H_k`, the bounds, the terminal set, the full rate weight) before each solve,
//! through [`MpcSolver::update_general`](crate::mpc::MpcSolver::update_general), the way
//! [`update_model`](crate::mpc::MpcSolver::update_model) replaces `A_k`, `B_k`, `c_k`.

use super::{GeneralRows, GeneralTerms, OutputCost, PerStage, TerminalSet};
use crate::check::interval_fault;
use crate::error::{ModelError, SolverError};
use nalgebra::{DMatrix, DVector};

/// What a [`StageTerms`] provider may read to compute a cycle's terms.
#[derive(Debug, Clone, Copy)]
pub struct StagePoint<'a> {
    /// The state the cycle starts from (measured or estimated), `nx`.
    pub x0: &'a [f64],
    /// The last applied command `u₋₁`, `nu`.
    pub u_prev: &'a [f64],
    /// The plan of the last usable solve: predicted states `x₁ … x_N` (`N · nx`, step-major)
    /// and inputs `u₀ … u_{N−1}` (`N · nu`); both empty when there is none (the first cycle,
    /// after a failed solve), when a provider linearises at `x0` instead.
    pub plan_states: &'a [f64],
    /// See [`plan_states`](Self::plan_states).
    pub plan_inputs: &'a [f64],
    /// Steps the plan has aged since it was solved
    /// ([`MpcInput::plan_age_steps`](crate::mpc::MpcInput::plan_age_steps)): stage `k` of this
    /// cycle is about point `k + age` of the plan.
    pub age: usize,
    /// True when the prediction model's stages `1 … N−1` are the ones of the last cycle (a
    /// `relinearize: per_step_batched` model between the hand-overs of its sweeps, which
    /// re-linearises stage 0 alone each cycle): a provider may then keep its linearisation of
    /// those stages too — refreshing only what the cycle changes, such as a moving reference
    /// folded into an offset — so that their blocks stay bitwise the same and a solver that
    /// refactors only what changed factors stage 0 alone. `false` (every cycle of any other
    /// model, and the cycle a sweep's stages take over): linearise every stage.
    pub keep_later_stages: bool,
}

impl<'a> StagePoint<'a> {
    /// The state stage `k`'s terms are linearised about, `nx` values: the plan's predicted
    /// `x_{k+1+age}` (the point stage `k`'s state `x_{k+1}` had in the plan, shifted by the
    /// steps it aged; its last state past the end), or [`x0`](Self::x0) when there is no
    /// plan. No allocation; `nx` must be the model's (a plan of another size answers `x0`).
    ///
    /// ```
    /// use mpc_traits::terms::StagePoint;
    /// let plan = [1.0, 2.0, 3.0]; // x₁, x₂, x₃ of a one-state model
    /// let at = StagePoint { x0: &[0.0], u_prev: &[0.0], plan_states: &plan, plan_inputs: &[], age: 1, keep_later_stages: false };
    /// assert_eq!(at.planned_state(0, 1), &[2.0]); // x₁ of this cycle was x₂ of the plan
    /// assert_eq!(at.planned_state(5, 1), &[3.0]); // past the end: the last
    /// let fresh = StagePoint { plan_states: &[], ..at };
    /// assert_eq!(fresh.planned_state(0, 1), &[0.0]);
    /// ```
    pub fn planned_state(&self, k: usize, nx: usize) -> &'a [f64] {
        let steps = self.plan_states.len().checked_div(nx).unwrap_or(0);
        if steps == 0 || steps * nx != self.plan_states.len() {
            return self.x0;
        }
        let j = (k + self.age).min(steps - 1);
        &self.plan_states[j * nx..(j + 1) * nx]
    }
}

/// Computes the general terms of each cycle: outputs and rows linearised along the plan
/// (task-space poses, collision distances), bounds that move. Implement it for your own
/// terms and give it to the controller (`MpcController::set_stage_terms`), which calls it in
/// every cycle before the solve and hands the result to
/// [`MpcSolver::update_general`](crate::mpc::MpcSolver::update_general).
///
/// ```
/// use mpc_traits::terms::{GeneralRows, GeneralTerms, PerStage, StagePoint, StageTerms};
/// use mpc_traits::ModelError;
/// use nalgebra::dmatrix;
/// /// `x[0] ≤ 1 + 0.1·k`: a bound that opens along the horizon and with time.
/// struct Opening(f64);
/// impl StageTerms for Opening {
///     fn update(&mut self, _at: &StagePoint<'_>, terms: &mut GeneralTerms) -> Result<(), ModelError> {
///         self.0 += 0.001;
///         let rows = terms.rows.as_mut().expect("configured with rows");
///         for (k, upper) in rows.upper.values_mut().iter_mut().enumerate() {
///             upper[0] = 1.0 + 0.1 * k as f64 + self.0;
///         }
///         Ok(())
///     }
/// }
/// let mut terms = GeneralTerms {
///     rows: Some(GeneralRows {
///         g: PerStage::same(dmatrix![1.0, 0.0]),
///         h: None,
///         lower: PerStage::same(vec![f64::NEG_INFINITY]),
///         upper: PerStage::each(vec![vec![1.0]; 3]),
///         soft: vec![],
///     }),
///     ..Default::default()
/// };
/// let built = terms.clone();
/// let at = StagePoint { x0: &[0.0, 0.0], u_prev: &[0.0], plan_states: &[], plan_inputs: &[], age: 0, keep_later_stages: false };
/// Opening(0.0).update(&at, &mut terms).unwrap();
/// built.check_update(&terms).unwrap(); // same structure, new values
/// ```
pub trait StageTerms: Send {
    /// Writes this cycle's values into `terms`, which holds the structure the solver was built
    /// with and the values of the last cycle: change values only (sizes, presence, per-stage
    /// counts and soft rows stay; the solver refuses anything else). Called on the real-time
    /// thread: must not allocate or lock. An `Err` makes the cycle fall back (the solver keeps
    /// the last values).
    fn update(&mut self, at: &StagePoint<'_>, terms: &mut GeneralTerms) -> Result<(), ModelError>;
}

/// The first problem found, as the solvers report it: the field and what is wrong.
fn refuse(field: &str, stage: Option<usize>, what: impl std::fmt::Display) -> SolverError {
    let at = stage.map_or(String::new(), |k| format!("[stage {k}]"));
    SolverError::InvalidData(format!("general terms update: {field}{at}: {what}"))
}

fn same_presence<T>(field: &str, built: &Option<T>, new: &Option<T>) -> Result<(), SolverError> {
    if built.is_some() != new.is_some() {
        let (was, now) = if built.is_some() {
            ("present", "absent")
        } else {
            ("absent", "present")
        };
        return Err(refuse(
            field,
            None,
            format!("was {was} at build, is {now} (only values can change)"),
        ));
    }
    Ok(())
}

/// Same count, same shapes, every entry finite; `symmetric` also checks `m = mᵀ` to rounding.
fn check_matrices(
    field: &str,
    built: &PerStage<DMatrix<f64>>,
    new: &PerStage<DMatrix<f64>>,
    symmetric: bool,
) -> Result<(), SolverError> {
    check_count(field, built.values().len(), new.values().len())?;
    for (k, (b, m)) in built.values().iter().zip(new.values()).enumerate() {
        let stage = (!new.is_shared()).then_some(k);
        check_matrix(field, stage, b, m, symmetric)?;
    }
    Ok(())
}

fn check_count(field: &str, built: usize, new: usize) -> Result<(), SolverError> {
    if built != new {
        return Err(refuse(
            field,
            None,
            format!("{built} value(s) at build (1 = every stage), {new} now"),
        ));
    }
    Ok(())
}

fn check_matrix(
    field: &str,
    stage: Option<usize>,
    built: &DMatrix<f64>,
    new: &DMatrix<f64>,
    symmetric: bool,
) -> Result<(), SolverError> {
    if built.shape() != new.shape() {
        let ((r, c), (nr, nc)) = (built.shape(), new.shape());
        return Err(refuse(
            field,
            stage,
            format!("expected a {r} × {c} matrix, got {nr} × {nc}"),
        ));
    }
    let rows = new.nrows().max(1);
    if let Some(i) = new.iter().position(|v| !v.is_finite()) {
        return Err(refuse(
            field,
            stage,
            format!("entry ({}, {}) is not finite", i % rows, i / rows),
        ));
    }
    if symmetric {
        let scale = new.amax().max(f64::MIN_POSITIVE);
        for i in 0..new.nrows() {
            for j in 0..i {
                if (new[(i, j)] - new[(j, i)]).abs() > 1e-12 * scale {
                    return Err(refuse(
                        field,
                        stage,
                        format!("must be symmetric: entry ({i}, {j}) ≠ ({j}, {i})"),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Same counts and lengths, no NaN, `lower ≤ upper`, no interval at `+inf` or ending at `−inf`,
/// the same sides infinite and the same rows equalities as at build.
fn check_bounds(
    field: &str,
    built: (&PerStage<Vec<f64>>, &PerStage<Vec<f64>>),
    new: (&PerStage<Vec<f64>>, &PerStage<Vec<f64>>),
) -> Result<(), SolverError> {
    check_count(field, built.0.values().len(), new.0.values().len())?;
    check_count(field, built.1.values().len(), new.1.values().len())?;
    for k in 0..new.0.values().len().max(new.1.values().len()) {
        check_interval(
            field,
            k,
            (built.0.at(k), built.1.at(k)),
            (new.0.at(k), new.1.at(k)),
        )?;
    }
    Ok(())
}

fn check_interval(
    field: &str,
    k: usize,
    built: (&[f64], &[f64]),
    (lo, hi): (&[f64], &[f64]),
) -> Result<(), SolverError> {
    if lo.len() != built.0.len() || hi.len() != built.1.len() {
        return Err(refuse(
            field,
            Some(k),
            format!(
                "expected {} lower and {} upper bounds, got {} and {}",
                built.0.len(),
                built.1.len(),
                lo.len(),
                hi.len()
            ),
        ));
    }
    for (i, (&l, &h)) in lo.iter().zip(hi).enumerate() {
        if interval_fault(l, h).is_some() {
            return Err(refuse(
                field,
                Some(k),
                format!("row {i}: [{l}, {h}] is not an interval (lower ≤ upper, no NaN)"),
            ));
        }
        // A QP backend's row structure records which bounds are infinite and which rows are
        // equalities (`pattern`).
        let (bl, bh) = (built.0[i], built.1[i]);
        if l.is_finite() != bl.is_finite()
            || h.is_finite() != bh.is_finite()
            || (l == h) != (bl == bh)
        {
            return Err(refuse(
                field,
                Some(k),
                format!(
                    "row {i}: [{l}, {h}] changes which side is infinite or whether it is an equality (at build [{bl}, {bh}]); only the finite values can change"
                ),
            ));
        }
    }
    Ok(())
}

fn check_output(built: &OutputCost, new: &OutputCost) -> Result<(), SolverError> {
    check_matrices("general.output.c", &built.c, &new.c, false)?;
    same_presence("general.output.d", &built.d, &new.d)?;
    if let (Some(b), Some(n)) = (&built.d, &new.d) {
        check_matrices("general.output.d", b, n, false)?;
    }
    check_matrices("general.output.w", &built.w, &new.w, true)?;
    if built.reference != new.reference {
        return Err(refuse(
            "general.output.reference",
            None,
            "differs from the build's (only values can change)",
        ));
    }
    same_presence("general.output.offset", &built.offset, &new.offset)?;
    if let (Some(b), Some(n)) = (&built.offset, &new.offset) {
        check_offsets(b, n)?;
    }
    same_presence("general.output.terminal", &built.terminal, &new.terminal)?;
    if let (Some(b), Some(n)) = (&built.terminal, &new.terminal) {
        check_matrix("general.output.terminal.c", None, &b.c, &n.c, false)?;
        check_matrix("general.output.terminal.w", None, &b.w, &n.w, true)?;
    }
    Ok(())
}

/// Same count and lengths, every entry finite.
fn check_offsets(
    built: &PerStage<DVector<f64>>,
    new: &PerStage<DVector<f64>>,
) -> Result<(), SolverError> {
    let field = "general.output.offset";
    check_count(field, built.values().len(), new.values().len())?;
    for (k, (b, e)) in built.values().iter().zip(new.values()).enumerate() {
        let stage = (!new.is_shared()).then_some(k);
        if b.len() != e.len() {
            return Err(refuse(
                field,
                stage,
                format!("expected {} values, got {}", b.len(), e.len()),
            ));
        }
        if let Some(i) = e.iter().position(|v| !v.is_finite()) {
            return Err(refuse(field, stage, format!("entry {i} is not finite")));
        }
    }
    Ok(())
}

fn check_rows(built: &GeneralRows, new: &GeneralRows) -> Result<(), SolverError> {
    check_matrices("general.rows.g", &built.g, &new.g, false)?;
    same_presence("general.rows.h", &built.h, &new.h)?;
    if let (Some(b), Some(n)) = (&built.h, &new.h) {
        check_matrices("general.rows.h", b, n, false)?;
    }
    check_bounds(
        "general.rows.lower/upper",
        (&built.lower, &built.upper),
        (&new.lower, &new.upper),
    )?;
    if built.soft != new.soft {
        return Err(refuse(
            "general.rows.soft",
            None,
            "the soft rows and their penalties are fixed at build",
        ));
    }
    Ok(())
}

fn check_terminal_set(built: &TerminalSet, new: &TerminalSet) -> Result<(), SolverError> {
    check_matrix("general.terminal_set.g", None, &built.g, &new.g, false)?;
    check_interval(
        "general.terminal_set.lower/upper",
        0,
        (&built.lower, &built.upper),
        (&new.lower, &new.upper),
    )?;
    if built.soft != new.soft {
        return Err(refuse(
            "general.terminal_set.soft",
            None,
            "the soft rows and their penalties are fixed at build",
        ));
    }
    Ok(())
}

fn copy_matrices(into: &mut PerStage<DMatrix<f64>>, from: &PerStage<DMatrix<f64>>) {
    for (d, s) in into.values_mut().iter_mut().zip(from.values()) {
        d.copy_from(s);
    }
}

fn copy_vectors(into: &mut PerStage<Vec<f64>>, from: &PerStage<Vec<f64>>) {
    for (d, s) in into.values_mut().iter_mut().zip(from.values()) {
        d.copy_from_slice(s);
    }
}

impl GeneralTerms {
    /// Checks that `new` can replace these terms (the ones a solver was built with) for a
    /// cycle: the same terms present with the same sizes, the same per-stage counts (a value
    /// shared by every stage stays shared), the same soft rows with the same penalties and
    /// the same reference space; every value finite, every `W` symmetric, every bound an
    /// interval with the same sides infinite and the same rows equalities (`lower = upper`) as
    /// at build (a QP backend fixes both at setup). `W ⪰ 0` is not checked here (an eigenvalue problem per stage); a solver whose
    /// factorisation needs it refuses an indefinite one. No allocation unless it refuses (the
    /// message names the field and the stage). Cost: one pass over the values.
    pub fn check_update(&self, new: &GeneralTerms) -> Result<(), SolverError> {
        same_presence("general.output", &self.output, &new.output)?;
        if let (Some(b), Some(n)) = (&self.output, &new.output) {
            check_output(b, n)?;
        }
        same_presence("general.rate_weight", &self.rate_weight, &new.rate_weight)?;
        if let (Some(b), Some(n)) = (&self.rate_weight, &new.rate_weight) {
            check_matrix("general.rate_weight", None, b, n, true)?;
        }
        same_presence("general.rows", &self.rows, &new.rows)?;
        if let (Some(b), Some(n)) = (&self.rows, &new.rows) {
            check_rows(b, n)?;
        }
        same_presence(
            "general.terminal_set",
            &self.terminal_set,
            &new.terminal_set,
        )?;
        if let (Some(b), Some(n)) = (&self.terminal_set, &new.terminal_set) {
            check_terminal_set(b, n)?;
        }
        Ok(())
    }

    /// Copies every value of `new` into these terms, in place. `new` must have passed
    /// [`check_update`](Self::check_update) against them (same structure); sizes are not
    /// checked again. No allocation; `O` of the values' count.
    pub fn copy_values_from(&mut self, new: &GeneralTerms) {
        self.copy_values_except_row_matrices_from(new);
        if let (Some(d), Some(s)) = (&mut self.rows, &new.rows) {
            copy_matrices(&mut d.g, &s.g);
            if let (Some(dh), Some(sh)) = (&mut d.h, &s.h) {
                copy_matrices(dh, sh);
            }
        }
    }

    /// [`copy_values_from`](Self::copy_values_from) without the general rows' `G_k` and
    /// `H_k` (their bounds are copied): for a solver that keeps the row matrices in a layout
    /// of its own and copies them there from `new` itself, so that an update is one copy. The
    /// `G_k`, `H_k` of these terms are then no longer the ones in force. Same contract
    /// otherwise.
    pub fn copy_values_except_row_matrices_from(&mut self, new: &GeneralTerms) {
        if let (Some(d), Some(s)) = (&mut self.output, &new.output) {
            copy_matrices(&mut d.c, &s.c);
            if let (Some(dd), Some(sd)) = (&mut d.d, &s.d) {
                copy_matrices(dd, sd);
            }
            copy_matrices(&mut d.w, &s.w);
            if let (Some(de), Some(se)) = (&mut d.offset, &s.offset) {
                for (a, b) in de.values_mut().iter_mut().zip(se.values()) {
                    a.copy_from(b);
                }
            }
            if let (Some(dt), Some(st)) = (&mut d.terminal, &s.terminal) {
                dt.c.copy_from(&st.c);
                dt.w.copy_from(&st.w);
            }
        }
        if let (Some(d), Some(s)) = (&mut self.rate_weight, &new.rate_weight) {
            d.copy_from(s);
        }
        if let (Some(d), Some(s)) = (&mut self.rows, &new.rows) {
            copy_vectors(&mut d.lower, &s.lower);
            copy_vectors(&mut d.upper, &s.upper);
        }
        if let (Some(d), Some(s)) = (&mut self.terminal_set, &new.terminal_set) {
            d.g.copy_from(&s.g);
            d.lower.copy_from_slice(&s.lower);
            d.upper.copy_from_slice(&s.upper);
        }
    }

    /// These terms with every per-stage value given once per stage (`horizon` copies of a
    /// shared one), so that a [`StageTerms`] provider can set each stage on its own. The
    /// problem is the same. Allocates (configure time).
    pub fn per_stage(&self, horizon: usize) -> GeneralTerms {
        fn each<T: Clone>(v: &PerStage<T>, horizon: usize) -> PerStage<T> {
            PerStage::each((0..horizon).map(|k| v.at(k).clone()).collect())
        }
        let mut out = self.clone();
        if let Some(o) = &mut out.output {
            o.c = each(&o.c, horizon);
            o.d = o.d.as_ref().map(|d| each(d, horizon));
            o.w = each(&o.w, horizon);
            o.offset = o.offset.as_ref().map(|e| each(e, horizon));
        }
        if let Some(r) = &mut out.rows {
            r.g = each(&r.g, horizon);
            r.h = r.h.as_ref().map(|h| each(h, horizon));
            r.lower = each(&r.lower, horizon);
            r.upper = each(&r.upper, horizon);
        }
        out
    }
}
