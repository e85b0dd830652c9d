//! Dense row-major rows that remember where their non-zeros are.
//!
//! Each row keeps its values densely (so dot products are contiguous and
//! vectorise) plus a short list of segments `[start, end)` covering its non-zeros;
//! zero gaps shorter than [`MERGE_GAP`] are folded into a segment because a few
//! wasted multiplications are cheaper than another loop. Condensed MPC rows are
//! typically one dense run over the inputs plus one slack entry: two segments.

use crate::linalg::{axpy, dot};

/// Gaps of fewer zeros than this do not split a segment.
const MERGE_GAP: usize = 8;

/// `rows × cols` row-major values with per-row non-zero segments.
#[derive(Debug, Clone)]
pub(crate) struct SegmentedRows {
    cols: usize,
    values: Vec<f64>,
    /// Segments of row `r` are `segs[ptr[r]..ptr[r + 1]]`.
    ptr: Vec<usize>,
    segs: Vec<(u32, u32)>,
}

impl SegmentedRows {
    /// Zero rows. The segment storage is reserved for the worst case (segments are
    /// separated by at least [`MERGE_GAP`] zeros), so re-indexing after a value update
    /// never allocates.
    pub(crate) fn new(rows: usize, cols: usize) -> Self {
        let max_per_row = cols.div_ceil(MERGE_GAP + 1);
        Self {
            cols,
            values: vec![0.0; rows * cols],
            ptr: vec![0; rows + 1],
            segs: Vec::with_capacity(rows * max_per_row),
        }
    }

    /// Mutable dense values (row-major); call [`Self::index`] after writing.
    pub(crate) fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// Dense values of row `r`.
    #[inline]
    pub(crate) fn row(&self, r: usize) -> &[f64] {
        &self.values[r * self.cols..(r + 1) * self.cols]
    }

    /// Segments of row `r`.
    #[inline]
    pub(crate) fn segments(&self, r: usize) -> &[(u32, u32)] {
        &self.segs[self.ptr[r]..self.ptr[r + 1]]
    }

    /// Rebuilds the segment lists from the values (exact zeros are structural).
    /// Reuses the segment storage, reserved for the worst case by [`Self::new`]: no
    /// allocation.
    pub(crate) fn index(&mut self) {
        self.segs.clear();
        let rows = self.ptr.len() - 1;
        for r in 0..rows {
            let row = &self.values[r * self.cols..(r + 1) * self.cols];
            let mut open: Option<(usize, usize)> = None;
            for (j, &v) in row.iter().enumerate() {
                if v == 0.0 {
                    continue;
                }
                open = match open {
                    Some((s, e)) if j - e < MERGE_GAP => Some((s, j + 1)),
                    Some((s, e)) => {
                        self.segs.push((s as u32, e as u32));
                        Some((j, j + 1))
                    }
                    None => Some((j, j + 1)),
                };
            }
            if let Some((s, e)) = open {
                self.segs.push((s as u32, e as u32));
            }
            self.ptr[r + 1] = self.segs.len();
        }
    }

    /// `out[r] = row_r · x` for every row: one pass over the values and segments,
    /// without per-row call overhead (rows are short, so that overhead dominates).
    pub(crate) fn mul_vec(&self, x: &[f64], out: &mut [f64]) {
        let cols = self.cols;
        let x = &x[..cols];
        for ((o, w), row) in out
            .iter_mut()
            .zip(self.ptr.windows(2))
            .zip(self.values.chunks_exact(cols.max(1)))
        {
            let mut s = 0.0;
            for &(a, b) in &self.segs[w[0]..w[1]] {
                let (a, b) = (a as usize, b as usize);
                s += dot(&row[a..b], &x[a..b]);
            }
            *o = s;
        }
    }

    /// `y += alpha · row_r`.
    #[inline]
    pub(crate) fn axpy_into(&self, alpha: f64, r: usize, y: &mut [f64]) {
        let row = self.row(r);
        for &(a, b) in self.segments(r) {
            let (a, b) = (a as usize, b as usize);
            axpy(alpha, &row[a..b], &mut y[a..b]);
        }
    }

    /// `row_r · row_s` over the intersection of their segments (two-pointer merge).
    #[inline]
    pub(crate) fn dot_rows(&self, r: usize, s: usize) -> f64 {
        let (x, y) = (self.row(r), self.row(s));
        let (sx, sy) = (self.segments(r), self.segments(s));
        let (mut i, mut j) = (0, 0);
        let mut acc = 0.0;
        while i < sx.len() && j < sy.len() {
            let lo = sx[i].0.max(sy[j].0) as usize;
            let hi = sx[i].1.min(sy[j].1) as usize;
            if lo < hi {
                acc += dot(&x[lo..hi], &y[lo..hi]);
            }
            if sx[i].1 < sy[j].1 {
                i += 1;
            } else {
                j += 1;
            }
        }
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_and_products_match_dense() {
        let cols = 30;
        let mut rows = SegmentedRows::new(3, cols);
        let v = rows.values_mut();
        for j in 0..cols {
            v[j] = if j < 5 || j == 20 {
                j as f64 + 1.0
            } else {
                0.0
            };
            v[cols + j] = if (3..12).contains(&j) || j == 29 {
                0.5 * j as f64
            } else {
                0.0
            };
        }
        rows.index();
        assert_eq!(rows.segments(0), &[(0, 5), (20, 21)]);
        assert_eq!(rows.segments(1), &[(3, 12), (29, 30)]);
        assert!(rows.segments(2).is_empty());
        let dense = |r: usize, s: usize| -> f64 {
            (0..cols).map(|j| rows.row(r)[j] * rows.row(s)[j]).sum()
        };
        for (r, s) in [(0, 0), (0, 1), (1, 0), (1, 1), (0, 2)] {
            assert!((rows.dot_rows(r, s) - dense(r, s)).abs() < 1e-12);
        }
        let x: Vec<f64> = (0..cols).map(|j| (j as f64).sin()).collect();
        let mut out = vec![0.0; 3];
        rows.mul_vec(&x, &mut out);
        for (r, o) in out.iter().enumerate() {
            let naive: f64 = (0..cols).map(|j| rows.row(r)[j] * x[j]).sum();
            assert!((o - naive).abs() < 1e-12);
        }
        let mut y = vec![1.0; cols];
        rows.axpy_into(2.0, 0, &mut y);
        assert_eq!(y[4], 11.0);
        assert_eq!(y[20], 43.0);
        assert_eq!(y[10], 1.0);
    }
}
