//! The general linear-quadratic terms of the MPC problem beyond diagonal weights and boxes: an
//! output cost with full weights, general constraint rows, a terminal set, a full rate weight
//! and soft rows with their own penalties ([`GeneralTerms`], the field
//! [`MpcSpec::general`](crate::mpc::MpcSpec::general)).
//!
//! # Stages
//!
//! Stage `k = 0 … N−1` is the input `u_k` and the state it leads to, `x_{k+1}` — the pairing
//! every other term of [`MpcSpec`](crate::mpc::MpcSpec) already uses (the state cost and the
//! reference `r_{k+1}` on `x_{k+1}`, the input cost on `u_k`, the grid's stage scale `w_k`).
//! `x₀` is measured, so nothing on it is a decision; `x_N` is the last stage's state, and the
//! terminal terms act on it too. (acados pairs `x_k` with `u_k`; its stage `k` output
//! `V_x x_k + V_u u_k` is, here, `C_{k−1} x_k` in stage `k−1` plus `D_k u_k` in stage `k`.)
//!
//! # The cost added
//!
//! ```text
//!   Σ_{k=0..N−1} w_k (C_k x_{k+1} + D_k u_k − ŷ_k)ᵀ W_k (C_k x_{k+1} + D_k u_k − ŷ_k)
//! +              (C_N x_N − ŷ_N)ᵀ W_N (C_N x_N − ŷ_N)                      (terminal output)
//! + Σ_{k=0..N−1} v_k Δu_kᵀ S_full Δu_k                                     (full rate weight)
//! ```
//!
//! with the project's convention (no ½: the cost is exactly as written) and the grid's stage
//! and move weights `w_k`, `v_k` ([`MpcSpec`](crate::mpc::MpcSpec)). The output reference
//! `ŷ_k` comes from the cycle's reference `r_{k+1}` ([`ReferenceSpace`]): `C_k r_{k+1}` when
//! the reference is a state (full state weights as the special case `C = [I; 0]`,
//! `D = [0; I]`, `W = [[Q, M], [Mᵀ, R]]`), or `[r_{k+1}; 0]` when it is in output space.
//!
//! An output may be affine, `C_k x_{k+1} + D_k u_k + e_k` ([`OutputCost::offset`]): a
//! nonlinear output linearised at a planned state `x̄`, `h(x) ≈ h(x̄) + C (x − x̄)`, has
//! `e = h(x̄) − C x̄`. Since `(C x + D u + e − ŷ)` is `(C x + D u − (ŷ − e))`, the offset is
//! the reference shifted by `−e_k` ([`OutputCost::shift_reference`]), which the solvers apply
//! to their expanded reference; nothing else in them knows about it.
//!
//! # The rows added
//!
//! ```text
//!   lower_k ≤ G_k x_{k+1} + H_k u_k ≤ upper_k        k = 0 … N−1   (general rows)
//!   lower_N ≤ G_N x_N ≤ upper_N                                    (terminal set)
//! ```
//!
//! A soft row `i` ([`SoftRow`]) gets one slack `ε ≥ 0` per stage, shared by its two sides
//! (`lower − ε ≤ row ≤ upper + ε`), and adds `l1·ε + l2·ε²` to the cost. A hard row that
//! cannot be met makes the problem infeasible (a typed status), never relaxed.
//!
//! # Values that change every cycle
//!
//! The structure is fixed when a solver is built; the values (`C_k`, `D_k`, `W_k`, `e_k`, `G_k`,
//! `H_k`, the bounds, `G_N`, `S_full`) can be replaced before every solve
//! ([`MpcSolver::update_general`](crate::mpc::MpcSolver::update_general), checked by
//! [`GeneralTerms::check_update`]), computed by a [`StageTerms`] provider — outputs and rows
//! linearised along the plan, as the prediction model is. Several providers, each writing
//! its own outputs and row ranges, are one provider as a [`StageTermsStack`].

use crate::error::ConfigError;
use nalgebra::{DMatrix, DVector};

mod stack;
mod update;

pub use stack::StageTermsStack;
pub use update::{StagePoint, StageTerms};

/// A value given once for every stage, or once per stage (`N` values).
#[derive(Debug, Clone, PartialEq)]
pub struct PerStage<T> {
    values: Vec<T>,
}

impl<T> PerStage<T> {
    /// The same value at every stage.
    pub fn same(value: T) -> Self {
        Self {
            values: vec![value],
        }
    }

    /// One value per stage (`values.len()` must be the horizon: checked by
    /// [`MpcSpec::validate`](crate::mpc::MpcSpec::validate)).
    pub fn each(values: Vec<T>) -> Self {
        Self { values }
    }

    /// The value at stage `k` (the shared one, or the `k`-th). Panics only past the stored
    /// stages of a per-stage value (a validated spec never does).
    pub fn at(&self, k: usize) -> &T {
        &self.values[if self.values.len() == 1 { 0 } else { k }]
    }

    /// Every stored value (one when shared).
    pub fn values(&self) -> &[T] {
        &self.values
    }

    /// Every stored value, to be replaced in place (sizes are the caller's to keep).
    pub fn values_mut(&mut self) -> &mut [T] {
        &mut self.values
    }

    /// True when one value serves every stage.
    pub fn is_shared(&self) -> bool {
        self.values.len() == 1
    }

    /// Checks the count (1 or `horizon`), then `check` on every value with its stage
    /// (`None` when shared) for the error's field name.
    fn validate(
        &self,
        field: &str,
        horizon: usize,
        mut check: impl FnMut(&T, String) -> Result<(), ConfigError>,
    ) -> Result<(), ConfigError> {
        let n = self.values.len();
        if n != 1 && n != horizon {
            return Err(ConfigError::new(
                field,
                format!("expected 1 value (every stage) or {horizon} (one per stage), got {n}"),
            ));
        }
        for (k, v) in self.values.iter().enumerate() {
            let name = if n == 1 {
                field.to_string()
            } else {
                format!("{field}[stage {k}]")
            };
            check(v, name)?;
        }
        Ok(())
    }
}

/// What the cycle's reference is, when an output cost is configured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceSpace {
    /// The reference is a state (`nx` per stage, as without outputs): `ŷ_k = C_k r_{k+1}`,
    /// and the diagonal state weight tracks `r` as before.
    States,
    /// The reference is in output space, `dim` values per stage: `ŷ_k = [r_{k+1}; 0]` (the
    /// first `dim` outputs track it, the others track 0), and the diagonal state weight
    /// weighs `x` itself (its reference is 0). `dim ≤ ny`, and `dim ≤` the terminal outputs.
    Outputs {
        /// Reference values per stage.
        dim: usize,
    },
}

/// The terminal output cost `(C_N x_N − ŷ_N)ᵀ W_N (C_N x_N − ŷ_N)`.
#[derive(Debug, Clone, PartialEq)]
pub struct TerminalOutput {
    /// `C_N` (`ny_N × nx`).
    pub c: DMatrix<f64>,
    /// `W_N` (`ny_N × ny_N`, symmetric positive semidefinite).
    pub w: DMatrix<f64>,
}

/// The output cost of the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
pub struct OutputCost {
    /// `C_k` (`ny × nx`) on `x_{k+1}`.
    pub c: PerStage<DMatrix<f64>>,
    /// `D_k` (`ny × nu`) on `u_k`; `None`: no feedthrough (`D = 0`).
    pub d: Option<PerStage<DMatrix<f64>>>,
    /// `W_k` (`ny × ny`, symmetric positive semidefinite).
    pub w: PerStage<DMatrix<f64>>,
    /// What the cycle's reference is.
    pub reference: ReferenceSpace,
    /// The terminal output cost, if any (beside the terminal weight `P_N`).
    pub terminal: Option<TerminalOutput>,
    /// The affine offset `e_k` of the outputs that track the reference (`dim` values per
    /// stage, [`ReferenceSpace::Outputs`]): those outputs are `C_k x_{k+1} + D_k u_k + e_k`
    /// (the outputs past `dim`, which track 0, have none). A linearised output
    /// `h(x) ≈ h(x̄) + C (x − x̄)` has `e = h(x̄) − C x̄`. `None`: no offset (`e = 0`). Then
    /// `(C x + D u + e − r)ᵀW(…)` is the cost of tracking `r − e`, which is how every solver
    /// takes it ([`shift_reference`](Self::shift_reference)). The terminal output's first
    /// `dim` outputs take the last stage's offset (they track the same `r_N`).
    pub offset: Option<PerStage<DVector<f64>>>,
}

impl OutputCost {
    /// Outputs `y = C x_{k+1}` (no feedthrough) tracking an output-space reference of all `ny`
    /// outputs with weight `W`, the same at every stage, no terminal output cost.
    pub fn tracking(c: DMatrix<f64>, w: DMatrix<f64>) -> Self {
        let ny = c.nrows();
        Self {
            d: None,
            c: PerStage::same(c),
            w: PerStage::same(w),
            reference: ReferenceSpace::Outputs { dim: ny },
            terminal: None,
            offset: None,
        }
    }

    /// Outputs per stage (`ny`: the rows of `C`).
    pub fn ny(&self) -> usize {
        self.c.at(0).nrows()
    }

    /// Writes the first `out.len()` outputs of stage `k`, `C_k x + D_k u + e_k`, into `out` (a
    /// controller holding where it is takes this as its output-space reference). No
    /// allocation; `out.len() ≤ ny`, `x` and `u` of the model's sizes.
    pub fn output_at(&self, k: usize, x: &[f64], u: &[f64], out: &mut [f64]) {
        let c = self.c.at(k);
        for (i, y) in out.iter_mut().enumerate() {
            *y = (0..c.ncols()).map(|j| c[(i, j)] * x[j]).sum();
            if let Some(d) = &self.d {
                let d = d.at(k);
                *y += (0..d.ncols()).map(|j| d[(i, j)] * u[j]).sum::<f64>();
            }
            if let Some(e) = self.offset.as_ref().and_then(|e| e.at(k).get(i)) {
                *y += e;
            }
        }
    }

    /// Subtracts each stage's offset from its reference: `r_{k+1} ← r_{k+1} − e_k` in the
    /// expanded reference `reference` (`N · dim` values, step-major, as
    /// [`MpcInput::expand_reference`](crate::mpc::MpcInput::expand_reference) writes it).
    /// The cost of tracking the shifted reference with `e = 0` is the cost with the offset,
    /// so a solver calls this once after expanding the reference and needs nothing else.
    /// Nothing happens without an offset. No allocation; `O(N·dim)`.
    pub fn shift_reference(&self, reference: &mut [f64]) {
        let Some(e) = &self.offset else {
            return;
        };
        let dim = e.at(0).len();
        for (k, r) in reference.chunks_exact_mut(dim).enumerate() {
            for (ri, ei) in r.iter_mut().zip(e.at(k).iter()) {
                *ri -= ei;
            }
        }
    }

    /// Reference values per stage this cost expects (`nx` for [`ReferenceSpace::States`]).
    pub fn reference_dim(&self, nx: usize) -> usize {
        match self.reference {
            ReferenceSpace::States => nx,
            ReferenceSpace::Outputs { dim } => dim,
        }
    }
}

/// A soft row: its index and its slack penalty `l1·ε + l2·ε²` (per stage).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoftRow {
    /// Row index (into the general rows, or into the terminal set).
    pub row: usize,
    /// Linear weight (`≥ 0`; exact penalty when above the row's multiplier).
    pub l1: f64,
    /// Quadratic weight (`> 0`; keeps the QP strictly convex in the slack).
    pub l2: f64,
}

/// General rows `lower_k ≤ G_k x_{k+1} + H_k u_k ≤ upper_k`, `nc` per stage.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralRows {
    /// `G_k` (`nc × nx`).
    pub g: PerStage<DMatrix<f64>>,
    /// `H_k` (`nc × nu`); `None`: rows on the state alone (`H = 0`).
    pub h: Option<PerStage<DMatrix<f64>>>,
    /// Lower bounds (`nc`; `-inf` = none).
    pub lower: PerStage<Vec<f64>>,
    /// Upper bounds (`nc`; `+inf` = none).
    pub upper: PerStage<Vec<f64>>,
    /// The soft rows (each index once).
    pub soft: Vec<SoftRow>,
}

impl GeneralRows {
    /// Rows per stage.
    pub fn nc(&self) -> usize {
        self.g.at(0).nrows()
    }
}

/// The terminal set `lower ≤ G_N x_N ≤ upper`.
#[derive(Debug, Clone, PartialEq)]
pub struct TerminalSet {
    /// `G_N` (`nt × nx`).
    pub g: DMatrix<f64>,
    /// Lower bounds (`nt`).
    pub lower: Vec<f64>,
    /// Upper bounds (`nt`).
    pub upper: Vec<f64>,
    /// The soft rows (each index once).
    pub soft: Vec<SoftRow>,
}

/// The general terms of the [module docs](self); all absent by default, which is the
/// problem of diagonal weights and boxes alone (the same QP, bit for bit).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GeneralTerms {
    /// The output cost.
    pub output: Option<OutputCost>,
    /// A full rate weight `S_full` (`nu × nu`, symmetric PSD), added to the diagonal `S`.
    pub rate_weight: Option<DMatrix<f64>>,
    /// General rows.
    pub rows: Option<GeneralRows>,
    /// The terminal set.
    pub terminal_set: Option<TerminalSet>,
}

impl GeneralTerms {
    /// True when no general term is present.
    pub fn is_empty(&self) -> bool {
        self.output.is_none()
            && self.rate_weight.is_none()
            && self.rows.is_none()
            && self.terminal_set.is_none()
    }

    /// The soft general rows, in slack order (empty without rows).
    pub fn soft_rows(&self) -> &[SoftRow] {
        self.rows.as_ref().map_or(&[], |r| &r.soft)
    }

    /// The soft terminal rows, in slack order (empty without a terminal set).
    pub fn soft_terminal_rows(&self) -> &[SoftRow] {
        self.terminal_set.as_ref().map_or(&[], |t| &t.soft)
    }

    /// General rows per stage (0 without).
    pub fn nc(&self) -> usize {
        self.rows.as_ref().map_or(0, GeneralRows::nc)
    }

    /// Terminal rows (0 without).
    pub fn nt(&self) -> usize {
        self.terminal_set.as_ref().map_or(0, |t| t.g.nrows())
    }

    /// [`OutputCost::shift_reference`] of the output cost, if any: what every solver does to
    /// its expanded reference so that the output offset needs nothing else. No allocation.
    pub fn shift_reference(&self, reference: &mut [f64]) {
        if let Some(o) = &self.output {
            o.shift_reference(reference);
        }
    }

    /// Checks every shape, value and index against `nx`, `nu` and `horizon`, naming the field
    /// (`general.rows.g[stage 3]`) and the shape expected: the first problem found is returned
    /// as a [`ConfigError`]. Cost: one pass over the values and a symmetric eigenvalue
    /// problem per stored `W_k` and rate weight (`O(ny³)`, `O(nu³)`; these allocate:
    /// configure time).
    pub fn validate(&self, nx: usize, nu: usize, horizon: usize) -> Result<(), ConfigError> {
        if let Some(o) = &self.output {
            validate_output(o, nx, nu, horizon)?;
        }
        if let Some(s) = &self.rate_weight {
            check_shape("general.rate_weight", s, nu, nu)?;
            check_psd("general.rate_weight", s)?;
        }
        if let Some(r) = &self.rows {
            validate_rows(r, nx, nu, horizon)?;
        }
        if let Some(t) = &self.terminal_set {
            let nt = t.g.nrows();
            check_shape("general.terminal_set.g", &t.g, nt, nx)?;
            crate::check::check_interval(
                "general.terminal_set.lower",
                "general.terminal_set.upper",
                &t.lower,
                &t.upper,
                nt,
            )?;
            check_soft("general.terminal_set.soft", &t.soft, nt)?;
        }
        Ok(())
    }
}

fn validate_output(o: &OutputCost, nx: usize, nu: usize, n: usize) -> Result<(), ConfigError> {
    let ny = o.ny();
    o.c.validate("general.output.c", n, |m, f| check_shape(&f, m, ny, nx))?;
    if let Some(d) = &o.d {
        d.validate("general.output.d", n, |m, f| check_shape(&f, m, ny, nu))?;
    }
    o.w.validate("general.output.w", n, |m, f| {
        check_shape(&f, m, ny, ny)?;
        check_psd(&f, m)
    })?;
    if let ReferenceSpace::Outputs { dim } = o.reference {
        if dim == 0 || dim > ny {
            return Err(ConfigError::new(
                "general.output.reference",
                format!(
                    "an output-space reference has 1 ..= ny = {ny} values per stage, got {dim}"
                ),
            ));
        }
    }
    if let Some(e) = &o.offset {
        validate_offset(e, o.reference, n)?;
    }
    if let Some(t) = &o.terminal {
        let nyn = t.c.nrows();
        check_shape("general.output.terminal.c", &t.c, nyn, nx)?;
        check_shape("general.output.terminal.w", &t.w, nyn, nyn)?;
        check_psd("general.output.terminal.w", &t.w)?;
        if let ReferenceSpace::Outputs { dim } = o.reference {
            if dim > nyn {
                return Err(ConfigError::new(
                    "general.output.terminal.c",
                    format!("the terminal output has {nyn} rows, fewer than the {dim} reference values it tracks"),
                ));
            }
        }
    }
    Ok(())
}

fn validate_offset(
    e: &PerStage<DVector<f64>>,
    reference: ReferenceSpace,
    n: usize,
) -> Result<(), ConfigError> {
    let ReferenceSpace::Outputs { dim } = reference else {
        return Err(ConfigError::new(
            "general.output.offset",
            "an offset needs an output-space reference (reference: Outputs): with a state reference the outputs track C r, which no shift of r can offset in general",
        ));
    };
    e.validate("general.output.offset", n, |v, f| {
        if v.len() != dim {
            return Err(ConfigError::new(
                f,
                format!(
                    "expected {dim} values (one per reference value), got {}",
                    v.len()
                ),
            ));
        }
        match v.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(ConfigError::new(format!("{f}[{i}]"), "is not finite")),
            None => Ok(()),
        }
    })
}

fn validate_rows(r: &GeneralRows, nx: usize, nu: usize, n: usize) -> Result<(), ConfigError> {
    let nc = r.nc();
    r.g.validate("general.rows.g", n, |m, f| check_shape(&f, m, nc, nx))?;
    if let Some(h) = &r.h {
        h.validate("general.rows.h", n, |m, f| check_shape(&f, m, nc, nu))?;
    }
    r.lower.validate("general.rows.lower", n, |v, f| {
        check_len(&f, v, nc).and_then(|_| check_not_nan(&f, v))
    })?;
    r.upper.validate("general.rows.upper", n, |v, f| {
        check_len(&f, v, nc).and_then(|_| check_not_nan(&f, v))
    })?;
    for k in 0..n {
        crate::check::check_interval(
            &format!("general.rows.lower[stage {k}]"),
            &format!("general.rows.upper[stage {k}]"),
            r.lower.at(k),
            r.upper.at(k),
            nc,
        )?;
    }
    check_soft("general.rows.soft", &r.soft, nc)
}

fn check_shape(field: &str, m: &DMatrix<f64>, rows: usize, cols: usize) -> Result<(), ConfigError> {
    if m.shape() != (rows, cols) {
        return Err(ConfigError::new(
            field,
            format!(
                "expected a {rows} × {cols} matrix, got {} × {}",
                m.nrows(),
                m.ncols()
            ),
        ));
    }
    if let Some(i) = m.iter().position(|v| !v.is_finite()) {
        return Err(ConfigError::new(
            field,
            format!(
                "entry ({}, {}) is not finite",
                i % rows.max(1),
                i / rows.max(1)
            ),
        ));
    }
    Ok(())
}

/// Symmetric (to rounding) and positive semidefinite (to rounding).
fn check_psd(field: &str, m: &DMatrix<f64>) -> Result<(), ConfigError> {
    let scale = m.amax().max(f64::MIN_POSITIVE);
    let n = m.nrows();
    for i in 0..n {
        for j in 0..i {
            if (m[(i, j)] - m[(j, i)]).abs() > 1e-12 * scale {
                return Err(ConfigError::new(
                    field,
                    format!(
                        "must be symmetric: entry ({i}, {j}) = {} but ({j}, {i}) = {}",
                        m[(i, j)],
                        m[(j, i)]
                    ),
                ));
            }
        }
    }
    if n > 0 {
        let min = m.clone().symmetric_eigen().eigenvalues.min();
        if min < -1e-10 * scale {
            return Err(ConfigError::new(
                field,
                format!("must be positive semidefinite: its smallest eigenvalue is {min}"),
            ));
        }
    }
    Ok(())
}

fn check_len(field: &str, v: &[f64], len: usize) -> Result<(), ConfigError> {
    if v.len() != len {
        return Err(ConfigError::new(
            field,
            format!("expected {len} values (one per row), got {}", v.len()),
        ));
    }
    Ok(())
}

fn check_not_nan(field: &str, v: &[f64]) -> Result<(), ConfigError> {
    match v.iter().position(|x| x.is_nan()) {
        Some(i) => Err(ConfigError::new(format!("{field}[{i}]"), "is NaN")),
        None => Ok(()),
    }
}

fn check_soft(field: &str, soft: &[SoftRow], rows: usize) -> Result<(), ConfigError> {
    let mut seen = vec![false; rows];
    for (s, row) in soft.iter().enumerate() {
        let name = format!("{field}[{s}]");
        if row.row >= rows {
            return Err(ConfigError::new(
                name,
                format!("row {} is out of range 0..{rows}", row.row),
            ));
        }
        if seen[row.row] {
            return Err(ConfigError::new(
                name,
                format!("row {} is listed twice", row.row),
            ));
        }
        seen[row.row] = true;
        if !(row.l1.is_finite() && row.l1 >= 0.0) {
            return Err(ConfigError::new(
                name,
                format!("l1 must be finite and ≥ 0, got {}", row.l1),
            ));
        }
        if !(row.l2.is_finite() && row.l2 > 0.0) {
            return Err(ConfigError::new(
                name,
                format!(
                    "l2 must be finite and > 0 (keeps the QP strictly convex), got {}",
                    row.l2
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    fn rows() -> GeneralRows {
        GeneralRows {
            g: PerStage::same(dmatrix![1.0, -1.0]),
            h: None,
            lower: PerStage::same(vec![f64::NEG_INFINITY]),
            upper: PerStage::same(vec![0.1]),
            soft: vec![SoftRow {
                row: 0,
                l1: 10.0,
                l2: 1.0,
            }],
        }
    }

    #[test]
    fn a_valid_set_of_terms_passes() {
        let t = GeneralTerms {
            output: Some(OutputCost::tracking(dmatrix![0.0, 1.0], dmatrix![2.0])),
            rows: Some(rows()),
            ..Default::default()
        };
        t.validate(2, 1, 5).unwrap();
        assert_eq!((t.nc(), t.nt(), t.soft_rows().len()), (1, 0, 1));
    }

    #[test]
    fn errors_name_the_field_and_the_shape() {
        let mut r = rows();
        r.g = PerStage::each(vec![dmatrix![1.0, -1.0]; 3]);
        let t = GeneralTerms {
            rows: Some(r),
            ..Default::default()
        };
        let e = t.validate(2, 1, 5).unwrap_err();
        assert_eq!(e.field, "general.rows.g");
        assert!(e.message.contains("1 value (every stage) or 5"), "{e:?}");

        let mut r = rows();
        r.g = PerStage::each(vec![dmatrix![1.0, -1.0], dmatrix![1.0, 0.0, 0.0]]);
        let t = GeneralTerms {
            rows: Some(r),
            ..Default::default()
        };
        let e = t.validate(2, 1, 2).unwrap_err();
        assert_eq!(e.field, "general.rows.g[stage 1]");
        assert!(e.message.contains("1 × 2"), "{e:?}");
    }

    #[test]
    fn weights_must_be_symmetric_psd() {
        let mut o = OutputCost::tracking(DMatrix::identity(2, 2), dmatrix![1.0, 2.0; 2.0, 1.0]);
        let t = |o: &OutputCost| GeneralTerms {
            output: Some(o.clone()),
            ..Default::default()
        };
        let e = t(&o).validate(2, 1, 3).unwrap_err();
        assert!(e.message.contains("semidefinite"), "{e:?}");
        o.w = PerStage::same(dmatrix![1.0, 0.5; 0.4, 1.0]);
        let e = t(&o).validate(2, 1, 3).unwrap_err();
        assert!(e.message.contains("symmetric"), "{e:?}");
    }

    #[test]
    fn soft_rows_are_checked() {
        let mut r = rows();
        r.soft.push(r.soft[0]);
        let t = GeneralTerms {
            rows: Some(r),
            ..Default::default()
        };
        assert!(t.validate(2, 1, 3).unwrap_err().message.contains("twice"));
        let mut r = rows();
        r.soft[0].l2 = 0.0;
        let t = GeneralTerms {
            rows: Some(r),
            ..Default::default()
        };
        assert_eq!(
            t.validate(2, 1, 3).unwrap_err().field,
            "general.rows.soft[0]"
        );
    }

    #[test]
    fn empty_intervals_are_refused_per_stage() {
        let mut r = rows();
        r.lower = PerStage::each(vec![vec![0.0], vec![0.5]]);
        r.upper = PerStage::same(vec![0.1]);
        let t = GeneralTerms {
            rows: Some(r),
            ..Default::default()
        };
        assert_eq!(
            t.validate(2, 1, 2).unwrap_err().field,
            "general.rows.lower[stage 1][0]"
        );
    }
}
