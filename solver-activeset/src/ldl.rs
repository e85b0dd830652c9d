//! The `LDLᵀ` factorisation of the working-set Gram matrix `M_W M_Wᵀ`, kept up to
//! date by appending a row (a constraint enters) and by a rank-one update of the
//! trailing block (a constraint leaves).
//!
//! Storage is one preallocated `(cap+1) × cap` row-major array for the unit lower
//! factor `L` (row `i` uses its first `i` entries, the diagonal ones are implicit) and
//! a vector for `D`. Nothing here allocates after [`WorkingSetLdl::new`].
//!
//! The factorisation also owns the right-hand side `r = −b̃_W` of the working-set
//! subproblem and its forward substitution `y = L⁻¹ r` (as DAQP does): appending a
//! row extends `y` by one entry and removing row `k` recomputes `y` from `k` on, so
//! each subproblem solve is only the back substitution `λ* = L⁻ᵀ D⁻¹ y`.
//!
//! Public because it is independent of how the Gram entries are computed: the structured
//! solver of `solver-riccati` keeps its working set in it too, with entries from Riccati
//! solves instead of transformed rows.

use crate::linalg::dot;

/// The appended row would make `M_W M_Wᵀ` (numerically) singular: the new
/// constraint's transformed row lies in the span of the rows already in the working set.
///
/// The factor is left unchanged, but the would-be row `l = D⁻¹ L⁻¹ g` stays in the
/// scratch row, so [`WorkingSetLdl::singular_direction`] can recover the coefficients
/// `c` of that linear combination.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Singular;

/// Unit lower triangular `L` and diagonal `D` with `L D Lᵀ = M_W M_Wᵀ`.
#[derive(Debug, Clone)]
pub struct WorkingSetLdl {
    cap: usize,
    len: usize,
    l: Vec<f64>,
    d: Vec<f64>,
    /// Right-hand side per row.
    r: Vec<f64>,
    /// `L⁻¹ r`.
    y: Vec<f64>,
}

impl WorkingSetLdl {
    /// Room for up to `cap` rows (plus one scratch row for the singular test). Allocates
    /// `(cap + 1)·cap + 3·(cap + 1)` values, the only allocation of this type.
    pub fn new(cap: usize) -> Self {
        Self {
            cap,
            len: 0,
            l: vec![0.0; (cap + 1) * cap.max(1)],
            d: vec![0.0; cap + 1],
            r: vec![0.0; cap + 1],
            y: vec![0.0; cap + 1],
        }
    }

    /// Number of constraints in the factorisation.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Drops every row (the working set becomes empty). `O(1)`.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    #[cfg(test)]
    fn row(&self, i: usize) -> &[f64] {
        &self.l[i * self.cap..i * self.cap + i]
    }

    /// Right-hand sides, one per row; call [`Self::refresh_forward`] after writing.
    pub(crate) fn rhs_mut(&mut self) -> &mut [f64] {
        &mut self.r[..self.len]
    }

    /// Recomputes `y = L⁻¹ r` from row `from` on.
    pub(crate) fn refresh_forward(&mut self, from: usize) {
        for i in from..self.len {
            let s = dot(&self.l[i * self.cap..i * self.cap + i], &self.y[..i]);
            self.y[i] = self.r[i] - s;
        }
    }

    /// Computes the would-be new row for a constraint whose Gram entries with the
    /// current rows are `g` (length `len`) and whose squared norm is `gamma`, without
    /// committing it: `L D l = g` into the scratch row, and returns the pivot
    /// `d = γ − lᵀ D l`, the squared distance of the new row from the span of the
    /// working set. [`Self::commit`] appends it; [`Self::singular_direction`] reads it.
    ///
    /// `d` comes from a cancellation, so its absolute error grows with the condition
    /// of `L D Lᵀ`; the caller re-measures small pivots directly (see the workspace).
    /// No allocation; `O(len²)`. Panics if `g` is shorter than `len` or the factor holds
    /// `cap + 1` rows (a commit past [`is_full`](Self::is_full)).
    pub fn stage(&mut self, g: &[f64], gamma: f64) -> f64 {
        let n = self.len;
        debug_assert_eq!(g.len(), n);
        let cap = self.cap;
        let (head, tail) = self.l.split_at_mut(n * cap);
        let new = &mut tail[..n];
        // Forward substitution w = L⁻¹ g (written into the new row), then l = D⁻¹ w.
        for i in 0..n {
            let li = &head[i * cap..i * cap + i];
            new[i] = g[i] - dot(li, &new[..i]);
        }
        let mut pivot = gamma;
        for i in 0..n {
            let wi = new[i];
            let li = wi / self.d[i];
            pivot -= wi * li;
            new[i] = li;
        }
        pivot
    }

    /// Whether another row fits (`len ≥ cap`). `O(1)`.
    pub fn is_full(&self) -> bool {
        self.len >= self.cap
    }

    /// Appends the staged row with pivot `pivot` (> 0) and right-hand side `rhs`. The caller
    /// checks [`is_full`](Self::is_full) and the pivot first (debug builds assert both). No
    /// allocation; `O(len)`.
    pub fn commit(&mut self, pivot: f64, rhs: f64) {
        let n = self.len;
        let cap = self.cap;
        debug_assert!(n < cap && pivot > 0.0);
        self.d[n] = pivot;
        self.r[n] = rhs;
        self.y[n] = rhs - dot(&self.l[n * cap..n * cap + n], &self.y[..n]);
        self.len = n + 1;
    }

    /// [`Self::stage`] then [`Self::commit`] if the pivot exceeds `tol · γ`.
    #[cfg(test)]
    pub(crate) fn try_append(
        &mut self,
        g: &[f64],
        gamma: f64,
        tol: f64,
        rhs: f64,
    ) -> Result<(), Singular> {
        let pivot = self.stage(g, gamma);
        if self.is_full() || !pivot.is_finite() || pivot <= tol * gamma {
            return Err(Singular);
        }
        self.commit(pivot, rhs);
        Ok(())
    }

    /// For the staged row: `c` (length `len`) with `M_W M_Wᵀ c = M_W m_new`, i.e. the
    /// solution of `Lᵀ c = l`; `M_Wᵀ c` is the projection of `m_new` on the span of the
    /// working set (equal to `m_new` when it is dependent). No allocation; `O(len²)`.
    /// Panics if `c` is shorter than `len`.
    pub fn singular_direction(&self, c: &mut [f64]) {
        let n = self.len;
        c[..n].copy_from_slice(&self.l[n * self.cap..n * self.cap + n]);
        self.back_substitute(&mut c[..n]);
    }

    /// Solves `L D Lᵀ x = r` (the stored right-hand side) into `x[..len]`. No allocation;
    /// `O(len²)`. Panics if `x` is shorter than `len`.
    pub fn solve(&self, x: &mut [f64]) {
        let n = self.len;
        let x = &mut x[..n];
        for ((xi, yi), di) in x.iter_mut().zip(&self.y).zip(&self.d) {
            *xi = yi / di;
        }
        self.back_substitute(x);
    }

    /// Solves `L D Lᵀ x = rhs` in place (for tests; the solver uses [`Self::solve`]).
    #[cfg(test)]
    pub(crate) fn solve_in_place(&self, x: &mut [f64]) {
        let n = self.len;
        let x = &mut x[..n];
        for i in 0..n {
            let s = dot(self.row(i), &x[..i]);
            x[i] -= s;
        }
        for i in 0..n {
            x[i] /= self.d[i];
        }
        self.back_substitute(x);
    }

    /// `x ← L⁻ᵀ x` (column-oriented so that `L` is read row by row).
    fn back_substitute(&self, x: &mut [f64]) {
        let n = x.len();
        for i in (0..n).rev() {
            let xi = x[i];
            if xi != 0.0 {
                let row = &self.l[i * self.cap..i * self.cap + i];
                for (xk, lik) in x[..i].iter_mut().zip(row) {
                    *xk -= lik * xi;
                }
            }
        }
    }

    /// Removes row and column `k`.
    ///
    /// With `L = [L₁₁ 0 0; l₂₁ᵀ 1 0; L₃₁ l₃₂ L₃₃]`, deleting the middle block row and
    /// column leaves the trailing block `L₃₃ D₃ L₃₃ᵀ + d_k l₃₂ l₃₂ᵀ`: a rank-one update
    /// with a positive weight, done stably with the Gill–Golub–Murray–Saunders
    /// recurrence (method C1), then the rows are shifted up by one. No allocation;
    /// `O((len − k)²)` for the update, `O(len·(len − k))` for the shift and the forward
    /// substitution. Panics if `k ≥ len`.
    pub fn remove(&mut self, k: usize) {
        let n = self.len;
        debug_assert!(k < n);
        let cap = self.cap;
        let mut alpha = self.d[k];
        // Rank-one update of the trailing block, with w = column k below the diagonal
        // (kept in place in column k, which is discarded afterwards).
        for j in k + 1..n {
            let p = self.l[j * cap + k];
            let dj = self.d[j];
            let d_new = dj + alpha * p * p;
            let beta = p * alpha / d_new;
            alpha = dj * alpha / d_new;
            self.d[j] = d_new;
            for r in j + 1..n {
                let wr = self.l[r * cap + k] - p * self.l[r * cap + j];
                self.l[r * cap + k] = wr;
                self.l[r * cap + j] += beta * wr;
            }
        }
        // Shift rows k+1.. up by one and drop column k.
        for i in k + 1..n {
            let src = i * cap;
            let dst = (i - 1) * cap;
            self.l.copy_within(src..src + k, dst);
            self.l.copy_within(src + k + 1..src + i, dst + k);
            self.d[i - 1] = self.d[i];
        }
        self.r.copy_within(k + 1..n, k);
        self.len = n - 1;
        self.refresh_forward(k);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gram matrix of random-ish rows, factor by appending, compare solves.
    fn rows() -> Vec<Vec<f64>> {
        vec![
            vec![1.0, 0.5, -0.3, 0.0, 2.0],
            vec![0.2, -1.0, 0.7, 1.1, 0.0],
            vec![0.0, 0.3, 1.5, -0.4, 0.6],
            vec![-0.9, 0.0, 0.1, 0.8, 0.3],
        ]
    }

    fn gram(r: &[Vec<f64>]) -> Vec<Vec<f64>> {
        r.iter()
            .map(|a| r.iter().map(|b| dot(a, b)).collect())
            .collect()
    }

    fn build(r: &[Vec<f64>]) -> WorkingSetLdl {
        let mut f = WorkingSetLdl::new(5);
        for (i, ri) in r.iter().enumerate() {
            let g: Vec<f64> = r[..i].iter().map(|b| dot(ri, b)).collect();
            f.try_append(&g, dot(ri, ri), 1e-12, 0.0).unwrap();
        }
        f
    }

    fn check_solve(f: &mut WorkingSetLdl, r: &[Vec<f64>]) {
        let g = gram(r);
        let rhs: Vec<f64> = (0..r.len()).map(|i| i as f64 + 1.0).collect();
        let mut x = rhs.clone();
        f.solve_in_place(&mut x);
        for i in 0..r.len() {
            let s: f64 = (0..r.len()).map(|j| g[i][j] * x[j]).sum();
            assert!((s - rhs[i]).abs() < 1e-10, "row {i}: {s} vs {}", rhs[i]);
        }
        // The stored right-hand side path gives the same answer.
        f.rhs_mut().copy_from_slice(&rhs);
        f.refresh_forward(0);
        let mut x2 = vec![0.0; r.len()];
        f.solve(&mut x2);
        for (a, b) in x.iter().zip(&x2) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn append_then_solve() {
        let r = rows();
        check_solve(&mut build(&r), &r);
    }

    #[test]
    fn remove_any_position() {
        for k in 0..4 {
            let mut r = rows();
            let mut f = build(&r);
            f.remove(k);
            r.remove(k);
            assert_eq!(f.len(), 3);
            check_solve(&mut f, &r);
            // And appending after a removal still works.
            let extra = vec![0.3, 0.3, -0.2, 0.1, -1.0];
            let g: Vec<f64> = r.iter().map(|b| dot(&extra, b)).collect();
            f.try_append(&g, dot(&extra, &extra), 1e-12, 0.0).unwrap();
            r.push(extra);
            check_solve(&mut f, &r);
        }
    }

    #[test]
    fn dependent_row_is_singular_with_direction() {
        let r = rows();
        let mut f = build(&r[..3]);
        // new = 2 r0 - r2
        let new: Vec<f64> = (0..5).map(|c| 2.0 * r[0][c] - r[2][c]).collect();
        let g: Vec<f64> = r[..3].iter().map(|b| dot(&new, b)).collect();
        assert_eq!(f.try_append(&g, dot(&new, &new), 1e-12, 0.0), Err(Singular));
        assert_eq!(f.len(), 3);
        let mut c = vec![0.0; 3];
        f.singular_direction(&mut c);
        assert!((c[0] - 2.0).abs() < 1e-10 && c[1].abs() < 1e-10 && (c[2] + 1.0).abs() < 1e-10);
    }
}
