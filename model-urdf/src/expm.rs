//! Allocation-free exact zero-order hold: the matrix exponential of the augmented matrix by
//! scaling and squaring with a Padé approximant, on storage allocated once.
//!
//! [`zoh_discretize`](crate::zoh_discretize) calls nalgebra's `exp()`, which allocates every
//! intermediate (and whose products go through `matrixmultiply`, which allocates packing
//! buffers). [`ZohDiscretizer`] computes the same `(A_d, B_d, c_d)` in preallocated buffers,
//! for a time-varying model that re-discretises every stage of every cycle.
//!
//! ## Structure
//!
//! With `W = [B c]` (`nx × (nu + 1)`), the augmented matrix of [`crate::zoh`] is
//! `M = [[A, W], [0, 0]] dt`. Every polynomial or rational function of `M` keeps the form
//!
//! ```text
//!   ⎡ X  Y  ⎤        ⎡ X₁ Y₁ ⎤ ⎡ X₂ Y₂ ⎤   ⎡ X₁X₂  X₁Y₂ + α₂Y₁ ⎤
//!   ⎣ 0  αI ⎦ ,      ⎣ 0 α₁I ⎦ ⎣ 0 α₂I ⎦ = ⎣ 0     α₁α₂ I      ⎦ ,
//! ```
//!
//! so only the top block row `T = [X Y]` (`nx × (nx + nu + 1)`) and the scalar `α` are
//! stored, and a product costs `nx² (nx + nu + 1)` multiply–adds instead of
//! `(nx + nu + 1)³`. The result is `[Φ Ψ] = [e^{A dt}, Γ W]`; squaring it is
//! `[Φ, Ψ]² = [Φ², ΦΨ + Ψ]`.
//!
//! The products keep blocks of up to 8 rows × 2 columns of the output in registers; the
//! solve of the approximant transposes its `nx + nu + 1` right-hand sides and substitutes
//! by row operations on contiguous rows. Both give every entry the same operations in the
//! same order as the plain loops, so the result does not depend on the blocking.
//!
//! Not exploited: a mechanism's `A` has unit rows (`q̇ᵢ` is the rate of `qᵢ`), so in the
//! order `[q; q̇]` every product with `M` on the left is half a product (its upper half is a
//! scaled copy); on 6- and 7-joint arms the halves fill the register blocks less well, and
//! reordering in and out costs more than it saves.
//!
//! ## Approximant
//!
//! The diagonal Padé approximant `r_m(X) = q_m(X)⁻¹ p_m(X)` of degree `m ∈ {3, 5, 7, 9, 13}`,
//! evaluated as in Higham (2005), *The scaling and squaring method for the matrix exponential
//! revisited*: `U` = the odd part, `V` = the even part, `p_m = V + U`, `q_m = V − U`, with the
//! even powers `M², M⁴, M⁶ (, M⁸)` formed once (degree 13 needs six products, degree 9 five).
//! Both `p_m(M)` and `q_m(M)` have the bottom block `b₀ I`, so the solve `q_m F = p_m` is one
//! `nx × nx` LU factorisation of `V₁₁ − U₁₁` applied to `[V₁₁ + U₁₁, 2 U₁₂]` (the `V₁₂` terms
//! cancel exactly).
//!
//! Padé rather than Taylor: for the same backward error, degree 13 Padé is accurate up to
//! `‖X‖₁ ≤ θ₁₃ = 5.37` with six products and one small solve; Taylor reaches only `θ₁₈ ≈ 1.09`
//! with about eight products (Paterson–Stockmeyer), so a stiff arm (‖A dt‖ ≈ 146 for the xArm7
//! at 10 ms) would need two more squarings on top of the extra products.
//!
//! ## Scaling rule and error bound
//!
//! Let `ν = ‖A dt‖₁` (largest column sum). The smallest `m ∈ {3, 5, 7, 9}` with `ν ≤ θ_m` is
//! used without scaling; otherwise `m = 13` and `s = ⌈log₂(ν / θ₁₃)⌉` squarings, with
//!
//! ```text
//!   θ₃ = 1.50e-2,  θ₅ = 2.54e-1,  θ₇ = 9.50e-1,  θ₉ = 2.10,  θ₁₃ = 5.37      (Higham 2005).
//! ```
//!
//! At `‖2⁻ˢ A dt‖₁ ≤ θ_m`, in exact arithmetic `r_m(2⁻ˢ A dt)^{2ˢ} = e^{A dt + ΔA}` with `ΔA` a
//! function of `A` (so commuting with it) and `‖ΔA‖₁ ≤ u ‖A dt‖₁`, `u = 2⁻⁵³`: the `Φ` block is
//! the exact exponential of a matrix within unit roundoff of `A dt`.
//!
//! The scaling is taken from `‖A dt‖` **alone**, not from the augmented matrix's norm: the
//! `Ψ` block of `r_m(M)` is `g(A dt) W dt` with `g(z) = (r_m(z) − 1)/z`, while the exact one is
//! `φ₁(z) = (e^z − 1)/z`. Writing `r_m(z) = e^{z + h(z)}`, `g − φ₁ ≈ e^z h(z)/z`, and
//! `‖h(X) X⁻¹‖ ≤ Σₖ |hₖ| ‖X‖^{k−1} ≤ u` is exactly the condition that defines `θ_m`. So `Ψ`
//! has relative error about `u ‖Φ‖` whatever `W` is. Scaling by the augmented norm would add
//! `log₂(‖W‖/‖A‖)` needless squarings when the drift column is large (gravity through a
//! 10⁻⁴ kg m² link gives `‖c dt‖` in the thousands), and each squaring adds rounding.
//!
//! Rounding errors of the evaluation are modest because `q_m(X)` is well conditioned for
//! `‖X‖ ≤ θ_m` (Higham 2005, §3); the squarings of a stable, stiff `A` (eigenvalues far in the
//! left half-plane, `‖Φ‖ ≲ 1`) do not amplify them. The tests hold the result to nalgebra's
//! `exp()` (Al-Mohy and Higham's 2009 variant) on UR5, xArm7, Z1 and the RRBot to 10⁻¹⁰
//! relative; the refinements of that variant (norms of powers, to save a squaring on
//! non-normal matrices) are not needed for that.

use crate::error::LinearizeError;
use crate::zoh::check_sampling_time;
use mpc_traits::model::StageMut;
use mpc_traits::ModelError;
use nalgebra::{DMatrix, DVector};

/// The Padé degrees used without scaling, with the largest `‖A dt‖₁` each is accurate for.
const UNSCALED: [(u32, f64); 4] = [
    (3, 1.495_585_217_958_292e-2),
    (5, 2.539_398_330_063_23e-1),
    (7, 9.504_178_996_162_932e-1),
    (9, 2.097_847_961_257_068e0),
];
/// The largest `‖A dt‖₁` the degree-13 approximant is accurate for; beyond it, scale.
const THETA_13: f64 = 5.371_920_351_148_152;
/// Beyond `2⁶⁴ θ₁₃ ≈ 10²⁰` the exponential is refused rather than squared for ever.
const MAX_SQUARINGS: u32 = 64;

/// Coefficients `b₀ … b_m` of the degree-`m` diagonal Padé approximant of `eᶻ`.
const PADE_3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
const PADE_5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
const PADE_7: [f64; 8] = [
    17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
];
const PADE_9: [f64; 10] = [
    17643225600.0,
    8821612800.0,
    2075673600.0,
    302702400.0,
    30270240.0,
    2162160.0,
    110880.0,
    3960.0,
    90.0,
    1.0,
];
const PADE_13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];

/// How one exponential was computed: the Padé degree and the number of squarings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExpmScaling {
    /// Degree `m` of the Padé approximant (3, 5, 7, 9 or 13).
    pub degree: u32,
    /// Number of squarings `s` (the argument was scaled by `2⁻ˢ`).
    pub squarings: u32,
}

impl ExpmScaling {
    /// The rule of the [module docs](self) for `ν = ‖A dt‖₁`; `None` if `ν` is not finite or
    /// would need more than 64 squarings.
    pub fn for_norm(norm: f64) -> Option<Self> {
        if !norm.is_finite() {
            return None;
        }
        if let Some(&(degree, _)) = UNSCALED.iter().find(|(_, theta)| norm <= *theta) {
            return Some(Self {
                degree,
                squarings: 0,
            });
        }
        let squarings = (norm / THETA_13).log2().ceil().max(0.0) as u32;
        (squarings <= MAX_SQUARINGS).then_some(Self {
            degree: 13,
            squarings,
        })
    }
}

/// Exact zero-order-hold discretisation of `ẋ = A x + B u + c` for fixed `nx`, `nu`, without
/// allocating after [`new`](Self::new): the same `(A_d, B_d, c_d)` as
/// [`zoh_discretize`](crate::zoh_discretize), written into a [`StageMut`].
///
/// ```
/// use model_urdf::ZohDiscretizer;
/// use mpc_traits::model::{LtvModel, ModelBase};
/// use nalgebra::{dmatrix, dvector};
/// // A stiff first-order lag ẋ = −1000 x + 1000 u over 10 ms: ‖A dt‖ = 10, one squaring.
/// let mut zoh = ZohDiscretizer::new(1, 1);
/// let mut stages = LtvModel::zeros(1, 1, 1).unwrap();
/// let (a, b, c) = (dmatrix![-1000.0], dmatrix![1000.0], dvector![0.0]);
/// let scaling = zoh.discretize(&a, &b, &c, 0.01, stages.stage_mut(0)).unwrap();
/// assert_eq!((scaling.degree, scaling.squarings), (13, 1));
/// let decay = (-10.0f64).exp();
/// assert!((stages.stage(0).a[(0, 0)] - decay).abs() < 1e-16);
/// assert!((stages.stage(0).b[(0, 0)] - (1.0 - decay)).abs() < 1e-15);
/// ```
#[derive(Debug, Clone)]
pub struct ZohDiscretizer {
    nx: usize,
    nu: usize,
    /// Top block row `[A B c] dt / 2ˢ` of the scaled augmented matrix.
    m1: DMatrix<f64>,
    /// Top block rows of `M², M⁴, M⁶, M⁸` (their bottom blocks are zero).
    even: [DMatrix<f64>; 4],
    /// The odd part `U` of the approximant (bottom block 0).
    u: DMatrix<f64>,
    /// The even part `V` (bottom block `b₀ I`).
    v: DMatrix<f64>,
    /// Scratch for products and squarings.
    scratch: DMatrix<f64>,
    /// The result `[Φ Ψ]` (bottom block `I`).
    f: DMatrix<f64>,
    /// LU factors of `V₁₁ − U₁₁` and their row interchanges.
    lu: DMatrix<f64>,
    pivots: Vec<usize>,
}

impl ZohDiscretizer {
    /// Storage for `nx` states and `nu` inputs (allocates `O(nx (nx + nu))`, once).
    pub fn new(nx: usize, nu: usize) -> Self {
        let top = DMatrix::zeros(nx, nx + nu + 1);
        Self {
            nx,
            nu,
            m1: top.clone(),
            even: std::array::from_fn(|_| top.clone()),
            u: top.clone(),
            v: top.clone(),
            scratch: top.clone(),
            f: top,
            lu: DMatrix::zeros(nx, nx),
            pivots: vec![0; nx],
        }
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.nu
    }

    /// Writes `A_d = e^{A dt}`, `B_d = Γ B`, `c_d = Γ c` (`Γ = ∫₀^dt e^{A s} ds`) into `out`
    /// and returns the degree and squarings used.
    ///
    /// Refuses, without allocating (an `Err` leaves `out` unspecified): a `dt` that is not
    /// positive and finite ([`LinearizeError::InvalidSamplingTime`]); a shape other than `A`
    /// `nx × nx`, `B` `nx × nu`, `c` `nx` and `out` alike ([`ModelError::Shape`] naming the
    /// matrix, as [`LinearizeError::Model`]); a non-finite entry ([`ModelError::NonFinite`]
    /// with its row and column); a `‖A dt‖₁` that would need more than 64 squarings
    /// ([`LinearizeError::ExponentialOutOfRange`]); a singular Padé denominator or a
    /// non-finite result ([`LinearizeError::NonFiniteExponential`]).
    ///
    /// Cost `O((p + s) nx² (nx + nu + 1))`: `p ≤ 6` products for the approximant, one
    /// `nx × nx` LU factorisation and its solve, and `s` squarings ([`ExpmScaling`]).
    pub fn discretize(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DVector<f64>,
        dt: f64,
        out: StageMut<'_>,
    ) -> Result<ExpmScaling, LinearizeError> {
        check_sampling_time(dt)?;
        self.check_shapes(a, b, c, &out)?;
        let norm = one_norm(a) * dt;
        let scaling = ExpmScaling::for_norm(norm).ok_or(if norm.is_finite() {
            LinearizeError::ExponentialOutOfRange { norm, dt }
        } else {
            first_non_finite("A", a).unwrap_or(LinearizeError::NonFiniteExponential { dt })
        })?;
        self.load(a, b, c, dt * 0.5f64.powi(scaling.squarings as i32))?;
        self.exponential(scaling, dt)?;
        let (nx, nu) = (self.nx, self.nu);
        out.a.copy_from(&self.f.columns(0, nx));
        out.b.copy_from(&self.f.columns(nx, nu));
        out.c.copy_from(&self.f.column(nx + nu));
        Ok(scaling)
    }

    /// The approximant, the solve and the squarings, from `m1` into `f`.
    fn exponential(&mut self, scaling: ExpmScaling, dt: f64) -> Result<(), LinearizeError> {
        match scaling.degree {
            13 => self.pade_13_parts(),
            3 => self.pade_parts(&PADE_3),
            5 => self.pade_parts(&PADE_5),
            7 => self.pade_parts(&PADE_7),
            _ => self.pade_parts(&PADE_9),
        }
        self.solve()
            .ok_or(LinearizeError::NonFiniteExponential { dt })?;
        for _ in 0..scaling.squarings {
            mul_top(&self.f, &self.f, 1.0, &mut self.scratch);
            std::mem::swap(&mut self.f, &mut self.scratch);
        }
        if !all_finite(self.f.as_slice()) {
            return Err(LinearizeError::NonFiniteExponential { dt });
        }
        Ok(())
    }

    fn check_shapes(
        &self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DVector<f64>,
        out: &StageMut<'_>,
    ) -> Result<(), LinearizeError> {
        let (nx, nu) = (self.nx, self.nu);
        for (name, shape, expected) in [
            ("A", a.shape(), (nx, nx)),
            ("B", b.shape(), (nx, nu)),
            ("c", c.shape(), (nx, 1)),
            ("out.a", out.a.shape(), (nx, nx)),
            ("out.b", out.b.shape(), (nx, nu)),
            ("out.c", out.c.shape(), (nx, 1)),
        ] {
            if shape != expected {
                return Err(ModelError::Shape {
                    name,
                    expected_rows: expected.0,
                    expected_cols: expected.1,
                    rows: shape.0,
                    cols: shape.1,
                }
                .into());
            }
        }
        Ok(())
    }

    /// `m1 = [A B c] h`, refusing non-finite entries.
    fn load(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DVector<f64>,
        h: f64,
    ) -> Result<(), LinearizeError> {
        check_finite(a, b, c)?;
        let nx = self.nx;
        let (m_a, rest) = self.m1.as_mut_slice().split_at_mut(nx * nx);
        let (m_b, m_c) = rest.split_at_mut(nx * self.nu);
        for (dst, src) in [
            (m_a, a.as_slice()),
            (m_b, b.as_slice()),
            (m_c, c.as_slice()),
        ] {
            for (d, x) in dst.iter_mut().zip(src) {
                *d = x * h;
            }
        }
        Ok(())
    }

    /// `U` and `V` of a degree `m ≤ 9` approximant (coefficients `b`, `m = b.len() − 1`).
    fn pade_parts(&mut self, b: &[f64]) {
        let powers = (b.len() - 2) / 2; // M², …, M^{m−1}
        self.form_even_powers(powers);
        let even = &self.even[..powers];
        // U = M (b₁ I + b₃ M² + b₅ M⁴ + …), V = b₀ I + b₂ M² + b₄ M⁴ + …
        set_combination(&mut self.scratch, b[1], even, |k| b[2 * k + 3]);
        mul_top(&self.m1, &self.scratch, b[1], &mut self.u);
        set_combination(&mut self.v, b[0], even, |k| b[2 * k + 2]);
    }

    /// `U` and `V` of the degree-13 approximant, with Higham's nesting (six products):
    /// `U = M [M⁶ (b₁₃M⁶ + b₁₁M⁴ + b₉M²) + b₇M⁶ + b₅M⁴ + b₃M² + b₁I]`,
    /// `V = M⁶ (b₁₂M⁶ + b₁₀M⁴ + b₈M²) + b₆M⁶ + b₄M⁴ + b₂M² + b₀I`.
    fn pade_13_parts(&mut self) {
        let b = &PADE_13;
        self.form_even_powers(3);
        let even = &self.even[..3];
        let m6 = &self.even[2];
        // The high part goes into `v` as scratch, the inner odd sum into `u`.
        set_combination(&mut self.v, 0.0, even, |k| b[2 * k + 9]);
        mul_top(m6, &self.v, 0.0, &mut self.u);
        add_combination(&mut self.u, b[1], even, |k| b[2 * k + 3]);
        mul_top(&self.m1, &self.u, b[1], &mut self.scratch);
        std::mem::swap(&mut self.u, &mut self.scratch);
        set_combination(&mut self.scratch, 0.0, even, |k| b[2 * k + 8]);
        mul_top(m6, &self.scratch, 0.0, &mut self.v);
        add_combination(&mut self.v, b[0], even, |k| b[2 * k + 2]);
    }

    /// `even[k]` = top block row of `M^{2(k+1)}` for `k < count`.
    fn form_even_powers(&mut self, count: usize) {
        mul_top(&self.m1, &self.m1, 0.0, &mut self.even[0]);
        for k in 1..count {
            let (done, rest) = self.even.split_at_mut(k);
            mul_top(&done[k - 1], &done[0], 0.0, &mut rest[0]);
        }
    }

    /// `f = q_m⁻¹ p_m = (V − U)⁻¹ (V + U)`, by the block structure: `Φ = Q₁₁⁻¹ (V₁₁ + U₁₁)`,
    /// `Ψ = Q₁₁⁻¹ (2 U₁₂)`. `None` if `Q₁₁` is singular.
    fn solve(&mut self) -> Option<()> {
        let nx = self.nx;
        let (u, v) = (self.u.as_slice(), self.v.as_slice());
        for ((q, &vi), &ui) in self.lu.as_mut_slice().iter_mut().zip(v).zip(u) {
            *q = vi - ui;
        }
        // The right-hand side [V₁₁ + U₁₁, 2 U₁₂], written transposed (row-major) for
        // lu_solve_rows.
        let w = self.f.ncols();
        let rows = &mut self.scratch.as_mut_slice()[..nx * w];
        let columns = v.chunks_exact(nx).zip(u.chunks_exact(nx)).enumerate();
        for (j, (vj, uj)) in columns {
            for (i, (&vi, &ui)) in vj.iter().zip(uj).enumerate() {
                rows[i * w + j] = if j < nx { vi + ui } else { 2.0 * ui };
            }
        }
        if !lu_factor_in_place(&mut self.lu, &mut self.pivots) {
            return None;
        }
        lu_solve_rows(&self.lu, &self.pivots, rows, w);
        for (j, column) in self.f.as_mut_slice().chunks_exact_mut(nx).enumerate() {
            for (i, x) in column.iter_mut().enumerate() {
                *x = rows[i * w + j];
            }
        }
        Some(())
    }
}

/// The matrix 1-norm, the largest column sum of absolute values (NaN propagates).
fn one_norm(a: &DMatrix<f64>) -> f64 {
    let column_sums = a.as_slice().chunks_exact(a.nrows().max(1));
    column_sums
        .map(|col| col.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, |acc, s| {
            if s.is_nan() || acc.is_nan() {
                f64::NAN
            } else {
                acc.max(s)
            }
        })
}

/// The finiteness checks of [`ZohDiscretizer::discretize`]'s input, as the error naming the
/// first bad entry.
fn check_finite(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DVector<f64>,
) -> Result<(), LinearizeError> {
    if all_finite(a.as_slice()) && all_finite(b.as_slice()) && all_finite(c.as_slice()) {
        return Ok(());
    }
    for (name, m) in [("A", a), ("B", b)] {
        if let Some(e) = first_non_finite(name, m) {
            return Err(e);
        }
    }
    match c.iter().position(|x| !x.is_finite()) {
        Some(row) => Err(ModelError::NonFinite {
            name: "c",
            row,
            col: 0,
        }
        .into()),
        None => Ok(()),
    }
}

/// Whether every entry is finite, without a branch per entry: `x · 0` is `±0` for finite `x`
/// and NaN otherwise, summed in four lanes.
fn all_finite(x: &[f64]) -> bool {
    let mut lanes = [0.0; 4];
    let chunks = x.chunks_exact(4);
    let rest = chunks.remainder();
    for chunk in chunks {
        for (lane, xi) in lanes.iter_mut().zip(chunk) {
            *lane += xi * 0.0;
        }
    }
    for (lane, xi) in lanes.iter_mut().zip(rest) {
        *lane += xi * 0.0;
    }
    lanes.iter().all(|&lane| lane == 0.0)
}

/// The first non-finite entry of `m`, as the error naming it.
fn first_non_finite(name: &'static str, m: &DMatrix<f64>) -> Option<LinearizeError> {
    let k = m.as_slice().iter().position(|x| !x.is_finite())?;
    let rows = m.nrows();
    Some(
        ModelError::NonFinite {
            name,
            row: k % rows,
            col: k / rows,
        }
        .into(),
    )
}

/// `out = α I + Σₖ coefficient(k) · terms[k]`, on top block rows (`I` = `[I 0]`).
fn set_combination(
    out: &mut DMatrix<f64>,
    identity: f64,
    terms: &[DMatrix<f64>],
    coefficient: impl Fn(usize) -> f64,
) {
    out.fill(0.0);
    add_combination(out, identity, terms, coefficient);
}

/// `out += α I + Σₖ coefficient(k) · terms[k]`, on top block rows: one pass over `out`, in
/// blocks of 8 entries that stay in registers while the terms are added in turn (each
/// entry sees the same additions in the same order as term by term would).
fn add_combination(
    out: &mut DMatrix<f64>,
    identity: f64,
    terms: &[DMatrix<f64>],
    coefficient: impl Fn(usize) -> f64,
) {
    const BLOCK: usize = 8;
    let nx = out.nrows();
    debug_assert!(terms.len() <= 4, "at most M², M⁴, M⁶, M⁸");
    let mut coefficients = [0.0; 4];
    for (k, ck) in coefficients.iter_mut().take(terms.len()).enumerate() {
        *ck = coefficient(k);
    }
    let o = out.as_mut_slice();
    let (blocks, rest) = o.split_at_mut(o.len() - o.len() % BLOCK);
    for (b, block) in blocks.chunks_exact_mut(BLOCK).enumerate() {
        let mut acc: [f64; BLOCK] = (&*block).try_into().expect("a full block");
        for (term, ck) in terms.iter().zip(coefficients) {
            let t: &[f64; BLOCK] = term.as_slice()[b * BLOCK..][..BLOCK]
                .try_into()
                .expect("a full block");
            for (a, ti) in acc.iter_mut().zip(t) {
                *a += ck * ti;
            }
        }
        block.copy_from_slice(&acc);
    }
    let start = blocks.len();
    for (i, x) in rest.iter_mut().enumerate() {
        for (term, ck) in terms.iter().zip(coefficients) {
            *x += ck * term.as_slice()[start + i];
        }
    }
    for i in 0..nx {
        o[i * nx + i] += identity;
    }
}

/// The product of two structured matrices, on their top block rows: `out = [X₁X₂, X₁Y₂ +
/// α₂Y₁]` for `left = [X₁ Y₁]`, `right = [X₂ Y₂]` with bottom block `α₂ I`.
///
/// Each output column is `Σₖ right[k, j] · X₁[:, k]`, accumulated over row blocks of 8, 4, 2
/// and 1 rows and two output columns at a time held in registers (fixed-size arrays the
/// compiler keeps in vector registers), so that the inner loop loads one column block of
/// `X₁` per two multiply–adds and never reloads or stores the output.
fn mul_top(left: &DMatrix<f64>, right: &DMatrix<f64>, right_alpha: f64, out: &mut DMatrix<f64>) {
    let nx = left.nrows();
    let (l, r) = (left.as_slice(), right.as_slice());
    let width = out.ncols();
    let o = out.as_mut_slice();
    let mut j = 0;
    while j < width {
        let pair = width - j >= 2;
        let mut row = 0;
        while row < nx {
            row += match (nx - row, pair) {
                (8.., true) => block::<8, 2>(l, nx, row, r, j, o),
                (4.., true) => block::<4, 2>(l, nx, row, r, j, o),
                (2.., true) => block::<2, 2>(l, nx, row, r, j, o),
                (_, true) => block::<1, 2>(l, nx, row, r, j, o),
                (8.., false) => block::<8, 1>(l, nx, row, r, j, o),
                (4.., false) => block::<4, 1>(l, nx, row, r, j, o),
                (2.., false) => block::<2, 1>(l, nx, row, r, j, o),
                (_, false) => block::<1, 1>(l, nx, row, r, j, o),
            };
        }
        j += if pair { 2 } else { 1 };
    }
    if right_alpha != 0.0 {
        let columns = o.chunks_exact_mut(nx).zip(l.chunks_exact(nx)).skip(nx);
        for (oj, lj) in columns {
            for (oi, li) in oj.iter_mut().zip(lj) {
                *oi += right_alpha * li;
            }
        }
    }
}

/// Rows `row..row + R` of output columns `j..j + C`: `o[.., j + c] = Σₖ r[k, j + c] ·
/// l[.., k]` (`l`, `r`, `o` column-major with `nx` rows); returns `R`. The `R × C`
/// accumulators stay in registers, and each column block of `l` loaded serves `C` output
/// columns.
#[inline(always)]
fn block<const R: usize, const C: usize>(
    l: &[f64],
    nx: usize,
    row: usize,
    r: &[f64],
    j: usize,
    o: &mut [f64],
) -> usize {
    let mut acc = [[0.0; R]; C];
    let rc: [&[f64]; C] = std::array::from_fn(|c| &r[(j + c) * nx..][..nx]);
    for k in 0..nx {
        let lk: &[f64; R] = l[k * nx + row..][..R].try_into().expect("R rows in range");
        for (acc_c, r_c) in acc.iter_mut().zip(&rc) {
            let rk = r_c[k];
            for (a, li) in acc_c.iter_mut().zip(lk) {
                *a += rk * li;
            }
        }
    }
    for (c, acc_c) in acc.iter().enumerate() {
        o[(j + c) * nx + row..][..R].copy_from_slice(acc_c);
    }
    R
}

/// `P a = L U` in place with partial pivoting (unit `L` below the diagonal, `U` on and
/// above); `pivots[k]` is the row swapped with row `k` at step `k`. False on a zero or
/// non-finite pivot. On the column-major slice: the trailing update runs down contiguous
/// columns.
fn lu_factor_in_place(a: &mut DMatrix<f64>, pivots: &mut [usize]) -> bool {
    let n = a.nrows();
    let s = a.as_mut_slice();
    for k in 0..n {
        let column = &s[k * n..(k + 1) * n];
        let p = (k..n)
            .max_by(|&i, &j| column[i].abs().total_cmp(&column[j].abs()))
            .unwrap_or(k);
        pivots[k] = p;
        let pivot = column[p];
        if pivot == 0.0 || !pivot.is_finite() {
            return false;
        }
        if p != k {
            for j in 0..n {
                s.swap(j * n + k, j * n + p);
            }
        }
        let (done, trailing) = s.split_at_mut((k + 1) * n);
        let lk = &mut done[k * n + k + 1..];
        for l in lk.iter_mut() {
            *l /= pivot;
        }
        for column in trailing.chunks_exact_mut(n) {
            let akj = column[k];
            for (x, l) in column[k + 1..].iter_mut().zip(lk.iter()) {
                *x -= l * akj;
            }
        }
    }
    true
}

/// Solves `A X = B` in place (`B` becomes `X`), from [`lu_factor_in_place`]'s factors, for
/// `B` stored **row-major** in `rows` (`n` rows of `w` entries).
///
/// The right-hand sides are many (`nx + nu + 1`) and short (`nx`), so the substitutions
/// are row operations — `xᵢ −= lᵢₖ xₖ` on whole rows of `w` contiguous entries, one
/// reciprocal per pivot — instead of one short column at a time. Every entry sees the same
/// operations in the same order as a column-by-column substitution.
fn lu_solve_rows(lu: &DMatrix<f64>, pivots: &[usize], rows: &mut [f64], w: usize) {
    let n = lu.nrows();
    let rows = &mut rows[..n * w];
    for (k, &p) in pivots.iter().enumerate() {
        if p != k {
            let (head, tail) = rows.split_at_mut(p * w);
            head[k * w..(k + 1) * w].swap_with_slice(&mut tail[..w]);
        }
    }
    let lu = lu.as_slice();
    for k in 0..n {
        let l = &lu[k * n..(k + 1) * n];
        let (head, tail) = rows.split_at_mut((k + 1) * w);
        let xk = &head[k * w..];
        for (row, &lik) in tail.chunks_exact_mut(w).zip(&l[k + 1..]) {
            for (x, y) in row.iter_mut().zip(xk) {
                *x -= lik * y;
            }
        }
    }
    for k in (0..n).rev() {
        let u = &lu[k * n..(k + 1) * n];
        let reciprocal = 1.0 / u[k];
        let (head, tail) = rows.split_at_mut(k * w);
        let xk = &mut tail[..w];
        for x in xk.iter_mut() {
            *x *= reciprocal;
        }
        for (row, &uik) in head.chunks_exact_mut(w).zip(&u[..k]) {
            for (x, y) in row.iter_mut().zip(xk.iter()) {
                *x -= uik * y;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaling_rule_follows_the_thetas() {
        let pick = |n: f64| ExpmScaling::for_norm(n).map(|s| (s.degree, s.squarings));
        assert_eq!(pick(0.0), Some((3, 0)));
        assert_eq!(pick(0.01), Some((3, 0)));
        assert_eq!(pick(0.2), Some((5, 0)));
        assert_eq!(pick(0.9), Some((7, 0)));
        assert_eq!(pick(2.0), Some((9, 0)));
        assert_eq!(pick(5.0), Some((13, 0)));
        assert_eq!(pick(146.0), Some((13, 5)));
        assert_eq!(pick(f64::NAN), None);
        assert_eq!(pick(1e30), None);
    }

    #[test]
    fn lu_solves_a_system_needing_pivots() {
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0]);
        let x = DMatrix::from_row_slice(3, 2, &[1.0, 4.0, -2.0, 0.0, 0.5, -1.0]);
        let b = &a * &x;
        let (mut lu, mut piv) = (a.clone(), vec![0; 3]);
        assert!(lu_factor_in_place(&mut lu, &mut piv));
        let mut rows: Vec<f64> = b.transpose().as_slice().to_vec();
        lu_solve_rows(&lu, &piv, &mut rows, 2);
        let solved = DMatrix::from_row_slice(3, 2, &rows);
        assert!((solved - x).abs().max() < 1e-15);
        assert!(!lu_factor_in_place(&mut DMatrix::zeros(2, 2), &mut piv));
    }
}
