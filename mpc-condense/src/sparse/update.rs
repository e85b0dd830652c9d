//! New values of the general terms in the sparse form ([`SparseQp::update_general`]).

use super::{write_general_rows, SparseQp};
use crate::blocks::Block;
use mpc_traits::error::SolverError;
use mpc_traits::qp::CscMatrix;
use mpc_traits::terms::GeneralTerms;

/// The position of entry `(r, c)` in `m`'s values; the entry must be in the pattern (rows
/// are sorted within a column). `O(log nnz(column))`.
pub(super) fn csc_position(m: &CscMatrix, r: usize, c: usize) -> usize {
    let col = &m.rowval[m.colptr[c]..m.colptr[c + 1]];
    m.colptr[c]
        + col
            .binary_search(&r)
            .expect("a general term's entry lies in the pattern built for it")
}

impl SparseQp {
    /// The row blocks of the general rows of every step and of the terminal set, if any.
    pub(super) fn general_row_blocks(&self) -> Option<(Block, Block)> {
        let b = self.rows.blocks();
        self.general.as_ref().map(|_| (b[3], b[4]))
    }

    /// Takes new values of the general terms (`terms` has the structure this QP was built
    /// with: [`GeneralTerms::check_update`]). Rewrites the stage blocks, the general share of
    /// `P`'s values (the weights' share stays), the general rows' values of `A` and their
    /// bounds; the patterns, the model and the weights do not change. No allocation; cost
    /// `O(N·((nx+nu)·ny·(nx+nu+ny) + nc·(nx+nu)) + nnz(P))`. Pass the new `P` and `A` values
    /// ([`problem`](Self::problem)) to the backend. Refused, with nothing changed, when the
    /// structure differs or a value is not finite (a [`SolverError`] naming the field and
    /// the stage).
    pub fn update_general(&mut self, terms: &GeneralTerms) -> Result<(), SolverError> {
        self.spec.general.check_update(terms)?;
        self.spec.general.copy_values_from(terms);
        let Some(g) = self.general.as_mut() else {
            return Ok(()); // no general terms: nothing to replace
        };
        g.refill(&self.spec, &self.grid);
        self.write_hessian_values();
        self.write_general_row_values();
        self.write_general_bounds();
        Ok(())
    }

    /// The general rows' coefficients in `A`'s values, at the positions found at build.
    fn write_general_row_values(&mut self) {
        let (Some(g), Some(blocks)) = (&self.general, self.general_row_blocks()) else {
            return;
        };
        let idx = self.var_index();
        let a = &mut self.problem.a.nzval;
        let mut at = g.a_positions.iter();
        write_general_rows(&self.spec, g, &idx, blocks, &mut |_, _, v| {
            if let Some(&i) = at.next() {
                a[i] = v;
            }
        });
    }
}
