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
//! solver treats a constraint as an index `c`. Each row also stores the range of its
//! non-zero entries: the bound rows are triangular (row `k` starts at column `k`) and
//! in MPC problems many rows are shorter still (slack columns decoupled in `H`), so
//! dot products run over the overlap of two ranges only.

use crate::linalg::{axpy, cholesky_in_place, dot, inverse_transpose_of_lower, nonzero_range};

pub(crate) use crate::linalg::NotPositiveDefinite;

/// Factor of `H` and the transformed constraint rows.
#[derive(Debug, Clone)]
pub(crate) struct Transform {
    n: usize,
    m: usize,
    /// Cholesky factor `L`, row-major, lower.
    l: Vec<f64>,
    /// Transformed rows; the first `n` form `R⁻¹` (upper triangular).
    rows: Vec<f64>,
    /// Non-zero range `[start, end)` of each transformed row.
    range: Vec<(u32, u32)>,
    /// `‖m_c‖²`.
    norm_sq: Vec<f64>,
    /// `1 / ‖m_c‖` (1 for a zero row), used to rank violations by distance in `u`-space.
    inv_norm: Vec<f64>,
    /// `A` in compressed sparse rows with exact zeros dropped, for evaluating `A z`.
    a_ptr: Vec<usize>,
    a_col: Vec<u32>,
    a_val: Vec<f64>,
}

impl Transform {
    /// Allocates storage for `n` variables and `m` rows (values set by [`Self::refactor`]).
    pub(crate) fn new(n: usize, m: usize) -> Self {
        Self {
            n,
            m,
            l: vec![0.0; n * n],
            rows: vec![0.0; (n + m) * n],
            range: vec![(0, 0); n + m],
            norm_sq: vec![0.0; n + m],
            inv_norm: vec![1.0; n + m],
            a_ptr: vec![0; m + 1],
            a_col: Vec::new(),
            a_val: Vec::new(),
        }
    }

    /// Recomputes everything from `H` (symmetric `n × n`) and `A` (row-major `m × n`).
    ///
    /// Cost `n³/3 + nnz(A)·n/2`; reuses storage (the sparse copy of `A` grows only if
    /// `A` gains non-zeros).
    pub(crate) fn refactor(&mut self, h: &[f64], a: &[f64]) -> Result<(), NotPositiveDefinite> {
        let (n, m) = (self.n, self.m);
        cholesky_in_place(n, h, &mut self.l)?;
        let (rinv, general) = self.rows.split_at_mut(n * n);
        inverse_transpose_of_lower(n, &self.l, rinv);
        // Sparse copy of A.
        self.a_col.clear();
        self.a_val.clear();
        for i in 0..m {
            for (j, &v) in a[i * n..(i + 1) * n].iter().enumerate() {
                if v != 0.0 {
                    self.a_col.push(j as u32);
                    self.a_val.push(v);
                }
            }
            self.a_ptr[i + 1] = self.a_col.len();
        }
        // m_{n+i} = Σ_k a_ik · (row k of R⁻¹); row k of R⁻¹ is zero before column k.
        for i in 0..m {
            let out = &mut general[i * n..(i + 1) * n];
            out.fill(0.0);
            for p in self.a_ptr[i]..self.a_ptr[i + 1] {
                let k = self.a_col[p] as usize;
                axpy(self.a_val[p], &rinv[k * n + k..(k + 1) * n], &mut out[k..]);
            }
        }
        for c in 0..n + m {
            let row = &self.rows[c * n..(c + 1) * n];
            let (s, e) = nonzero_range(row);
            self.range[c] = (s as u32, e as u32);
            let nsq = dot(&row[s..e], &row[s..e]);
            self.norm_sq[c] = nsq;
            self.inv_norm[c] = if nsq > 0.0 { 1.0 / nsq.sqrt() } else { 1.0 };
        }
        Ok(())
    }

    /// Number of variables.
    pub(crate) fn n(&self) -> usize {
        self.n
    }

    /// `m_cᵀ m_d`, over the overlap of the two non-zero ranges.
    #[inline]
    pub(crate) fn gram(&self, c: usize, d: usize) -> f64 {
        let n = self.n;
        let (s1, e1) = self.range[c];
        let (s2, e2) = self.range[d];
        let s = s1.max(s2) as usize;
        let e = e1.min(e2) as usize;
        if s >= e {
            return 0.0;
        }
        dot(&self.rows[c * n + s..c * n + e], &self.rows[d * n + s..d * n + e])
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
        let n = self.n;
        let (s, e) = self.range[c];
        let (s, e) = (s as usize, e as usize);
        axpy(alpha, &self.rows[c * n + s..c * n + e], &mut t[s..e]);
    }

    /// `out = R⁻¹ t` (`R⁻¹` upper triangular, each row over its non-zero range).
    pub(crate) fn apply_rinv(&self, t: &[f64], out: &mut [f64]) {
        let n = self.n;
        for (r, o) in out.iter_mut().enumerate().take(n) {
            let (s, e) = self.range[r];
            let (s, e) = (s as usize, e as usize);
            *o = if s < e {
                dot(&self.rows[r * n + s..r * n + e], &t[s..e])
            } else {
                0.0
            };
        }
    }

    /// `out = R⁻ᵀ t` (row-oriented axpys, so `R⁻¹` is read by rows).
    pub(crate) fn apply_rinv_transpose(&self, t: &[f64], out: &mut [f64]) {
        let n = self.n;
        out[..n].fill(0.0);
        for (r, &tr) in t.iter().enumerate().take(n) {
            if tr != 0.0 {
                let (s, e) = self.range[r];
                let (s, e) = (s as usize, e as usize);
                axpy(tr, &self.rows[r * n + s..r * n + e], &mut out[s..e]);
            }
        }
    }

    /// `out = A z`.
    pub(crate) fn apply_a(&self, z: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.m) {
            let (p0, p1) = (self.a_ptr[i], self.a_ptr[i + 1]);
            let mut s = 0.0;
            for p in p0..p1 {
                s += self.a_val[p] * z[self.a_col[p] as usize];
            }
            *o = s;
        }
    }

    /// `out += Aᵀ y` over the rows with `y_i ≠ 0`.
    pub(crate) fn add_a_transpose(&self, y: &[f64], out: &mut [f64]) {
        for (i, &yi) in y.iter().enumerate().take(self.m) {
            if yi != 0.0 {
                for p in self.a_ptr[i]..self.a_ptr[i + 1] {
                    out[self.a_col[p] as usize] += self.a_val[p] * yi;
                }
            }
        }
    }
}
