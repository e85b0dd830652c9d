//! The data that only changes with `H` or `A`: the Cholesky factor, `R⁻¹ = L⁻ᵀ`,
//! the transformed constraint rows and a sparse copy of `A`.
//!
//! With `H = L Lᵀ = Rᵀ R` and the change of variables `u = R z + R⁻ᵀ f`, the QP
//! becomes a least-distance problem `min ½‖u‖²` whose constraint rows are
//!
//! * `m_k = e_kᵀ R⁻¹`, row `k` of the upper triangular `R⁻¹`, for the bound on `z_k`;
//! * `m_{n+i} = a_iᵀ R⁻¹` for general row `i`.
//!
//! Both live in one `(n + m) × n` row-major array, bounds first, so the rest of the
//! solver treats a constraint as an index `c`. Each row also stores the segments of its
//! non-zero entries: the bound rows are triangular (row `k` starts at column `k`) and
//! in MPC problems many rows are shorter still (slack columns decoupled in `H`), so
//! dot products run over the overlap of the segments only.

use crate::linalg::{axpy, cholesky_in_place, diagonal_tail_start, inverse_transpose_of_lower};
use crate::rows::SegmentedRows;

pub(crate) use crate::linalg::NotPositiveDefinite;

/// Factor of `H` and the transformed constraint rows.
#[derive(Debug, Clone)]
pub(crate) struct Transform {
    n: usize,
    m: usize,
    /// Cholesky factor `L`, row-major, lower.
    l: Vec<f64>,
    /// Transformed rows; the first `n` form `R⁻¹` (upper triangular).
    rows: SegmentedRows,
    /// `‖m_c‖²`.
    norm_sq: Vec<f64>,
    /// `1 / ‖m_c‖` (1 for a zero row), used to rank violations by distance in `u`-space.
    inv_norm: Vec<f64>,
    /// A copy of `A` with its non-zero segments, for evaluating `A z`.
    a: SegmentedRows,
    /// `H` with its non-zero segments, for the optional stationarity residual.
    h: SegmentedRows,
    /// `G = T Tᵀ`, all pairwise products of transformed rows (symmetric), when it fits
    /// the memory budget: Gram entries become loads and the primal iterate a sum of
    /// sparse columns of `G`.
    gram: Option<SegmentedRows>,
    /// Whether the Gram cache is in use: switched off (storage kept, so nothing is freed on
    /// the real-time path) once the matrices change every cycle, where its `(n + m)²/2`
    /// products per refactor cost more than the loads save.
    gram_enabled: bool,
}

impl Transform {
    /// Allocates storage for `n` variables and `m` rows (values set by [`Self::refactor`]),
    /// with the Gram cache if `(n + m)²` doubles fit in `gram_budget_bytes`.
    pub(crate) fn new(n: usize, m: usize, gram_budget_bytes: usize) -> Self {
        let k = n + m;
        let gram_bytes = k
            .saturating_mul(k)
            .saturating_mul(std::mem::size_of::<f64>());
        Self {
            n,
            m,
            l: vec![0.0; n * n],
            rows: SegmentedRows::new(n + m, n),
            norm_sq: vec![0.0; n + m],
            inv_norm: vec![1.0; n + m],
            a: SegmentedRows::new(m, n),
            h: SegmentedRows::new(n, n),
            gram: (gram_bytes <= gram_budget_bytes).then(|| SegmentedRows::new(k, k)),
            gram_enabled: true,
        }
    }

    /// Number of variables.
    pub(crate) fn n(&self) -> usize {
        self.n
    }

    /// Whether the Gram matrix of all constraints is cached.
    pub(crate) fn has_gram_cache(&self) -> bool {
        self.gram.is_some() && self.gram_enabled
    }

    /// Stops using the Gram cache (for matrices that change every cycle). Takes effect at
    /// once; no allocation or deallocation.
    pub(crate) fn disable_gram_cache(&mut self) {
        self.gram_enabled = false;
    }

    /// `v −= alpha · G[:, c]` (a column of `G`, read as a row by symmetry).
    #[inline]
    pub(crate) fn sub_gram_column(&self, alpha: f64, c: usize, v: &mut [f64]) {
        if let (Some(g), true) = (&self.gram, self.gram_enabled) {
            g.axpy_into(-alpha, c, v);
        }
    }

    /// Recomputes everything from `H` (symmetric `n × n`) and `A` (row-major `m × n`).
    ///
    /// Cost `n³/3 + nnz(A)·n/2` (and `(n + m)²/2` row products with the Gram cache);
    /// reuses storage (the segment lists are sized for the worst case: no allocation).
    pub(crate) fn refactor(&mut self, h: &[f64], a: &[f64]) -> Result<(), NotPositiveDefinite> {
        let (n, m) = (self.n, self.m);
        cholesky_in_place(n, h, &mut self.l)?;
        self.h.values_mut().copy_from_slice(h);
        self.h.index();
        self.a.values_mut().copy_from_slice(a);
        self.a.index();
        let values = self.rows.values_mut();
        let (rinv, general) = values.split_at_mut(n * n);
        // Rows from `tail` on (slacks) are diagonal in H, hence in L and R⁻¹.
        let tail = diagonal_tail_start(n, h);
        inverse_transpose_of_lower(n, tail, &self.l, rinv);
        // m_{n+i} = Σ_k a_ik · (row k of R⁻¹); row k of R⁻¹ is zero before column k, and
        // from `tail` on for k < tail (only its diagonal for k ≥ tail).
        for i in 0..m {
            let out = &mut general[i * n..(i + 1) * n];
            out.fill(0.0);
            let ai = self.a.row(i);
            for &(s, e) in self.a.segments(i) {
                for k in s as usize..e as usize {
                    if ai[k] != 0.0 {
                        let end = if k < tail { tail } else { k + 1 };
                        axpy(ai[k], &rinv[k * n + k..k * n + end], &mut out[k..end]);
                    }
                }
            }
        }
        self.rows.index();
        for c in 0..n + m {
            let nsq = self.rows.dot_rows(c, c);
            self.norm_sq[c] = nsq;
            self.inv_norm[c] = if nsq > 0.0 { 1.0 / nsq.sqrt() } else { 1.0 };
        }
        if let (Some(g), true) = (&mut self.gram, self.gram_enabled) {
            // (n+m)²/2 products over shared segments; exact zeros (disjoint rows) are
            // skipped by the segment lists of G itself.
            let k = n + m;
            let values = g.values_mut();
            for c in 0..k {
                for d in c..k {
                    let v = self.rows.dot_rows(c, d);
                    values[c * k + d] = v;
                    values[d * k + c] = v;
                }
            }
            g.index();
        }
        Ok(())
    }

    /// `m_cᵀ m_d`: a load from the Gram cache, or a product over the overlap of the
    /// two rows' non-zero segments.
    #[inline]
    pub(crate) fn gram(&self, c: usize, d: usize) -> f64 {
        match &self.gram {
            Some(g) if self.gram_enabled => g.row(c)[d],
            _ => self.rows.dot_rows(c, d),
        }
    }

    /// `‖m_c‖²`.
    #[inline]
    pub(crate) fn norm_sq(&self, c: usize) -> f64 {
        self.norm_sq[c]
    }

    /// `1 / ‖m_c‖`.
    #[inline]
    pub(crate) fn inv_norm(&self, c: usize) -> f64 {
        self.inv_norm[c]
    }

    /// `t += alpha · m_c`.
    #[inline]
    pub(crate) fn add_row(&self, alpha: f64, c: usize, t: &mut [f64]) {
        self.rows.axpy_into(alpha, c, t);
    }

    /// `out = R⁻¹ t` (`R⁻¹` upper triangular, each row over its non-zero segments).
    pub(crate) fn apply_rinv(&self, t: &[f64], out: &mut [f64]) {
        // The first n transformed rows are R⁻¹.
        self.rows.mul_vec(t, &mut out[..self.n]);
    }

    /// `out = R⁻ᵀ t` (row-oriented axpys, so `R⁻¹` is read by rows).
    pub(crate) fn apply_rinv_transpose(&self, t: &[f64], out: &mut [f64]) {
        let n = self.n;
        out[..n].fill(0.0);
        for (r, &tr) in t.iter().enumerate().take(n) {
            if tr != 0.0 {
                self.rows.axpy_into(tr, r, out);
            }
        }
    }

    /// `out = A z`.
    pub(crate) fn apply_a(&self, z: &[f64], out: &mut [f64]) {
        self.a.mul_vec(z, &mut out[..self.m]);
    }

    /// `out = H z` (over the non-zero segments of `H`: slack blocks are diagonal).
    pub(crate) fn apply_h(&self, z: &[f64], out: &mut [f64]) {
        self.h.mul_vec(z, &mut out[..self.n]);
    }

    /// `out += Aᵀ y` over the rows with `y_i ≠ 0`.
    pub(crate) fn add_a_transpose(&self, y: &[f64], out: &mut [f64]) {
        for (i, &yi) in y.iter().enumerate().take(self.m) {
            if yi != 0.0 {
                self.a.axpy_into(yi, i, out);
            }
        }
    }
}
