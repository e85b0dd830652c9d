//! Stage-major blocks of variables or rows, and how they shift along the horizon.
//!
//! Both formulations lay out their variables and their constraint rows as blocks of `per_step`
//! entries repeated for each of `steps` prediction steps (`U` is a block of `nu` per step, `ε`
//! one of `n_soft`, the rate rows one of `nu`, …). The warm start moves every block on its own:
//! step `k` of the new guess is step `k+s` of the previous solution (`s` the number of
//! prediction steps the plan has aged, usually one), and the last step repeats.
//! Shifting the whole vector by one offset would push, say, slacks into inputs (and a NaN
//! slack into every following warm start).

/// A block of `per_step × steps` consecutive entries starting at `start`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Block {
    /// First index.
    pub start: usize,
    /// Entries per step.
    pub per_step: usize,
    /// Number of steps.
    pub steps: usize,
}

impl Block {
    /// One past the last index.
    pub fn end(&self) -> usize {
        self.start + self.per_step * self.steps
    }
}

/// A vector made of consecutive [`Block`]s.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct BlockLayout {
    blocks: Vec<Block>,
}

impl BlockLayout {
    /// An empty layout.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a block and returns it.
    pub fn push(&mut self, per_step: usize, steps: usize) -> Block {
        let start = self.len();
        let b = Block {
            start,
            per_step,
            steps,
        };
        self.blocks.push(b);
        b
    }

    /// Total length.
    pub fn len(&self) -> usize {
        self.blocks.last().map_or(0, Block::end)
    }

    /// True when there are no entries.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The blocks.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// Writes into `out` the previous vector `prev` advanced `steps` steps, block by block:
    /// step `k` of each block takes step `min(k + steps, last)`, so the last step repeats
    /// (`steps = 0` copies). Returns `false` (and leaves `out` partially written) if any value
    /// is not finite. No allocation; `O(len)`. Panics if `prev` or `out` is shorter than
    /// [`len`](Self::len).
    pub fn shift_into(&self, prev: &[f64], out: &mut [f64], steps: usize) -> bool {
        self.shift_into_from(prev, out, steps, steps)
    }

    /// [`shift_into`](Self::shift_into) where step 0 takes step `first_from` and step `k ≥ 1`
    /// step `k + steps` (each capped at the last): on a grid whose first interval is shorter
    /// than the others, the new step 0 lies inside the old step 1 whatever the age
    /// ([`PredictionGrid::warm_source_of_first`](crate::grid::PredictionGrid::warm_source_of_first)).
    /// Returns, costs and panics as `shift_into`.
    pub fn shift_into_from(
        &self,
        prev: &[f64],
        out: &mut [f64],
        first_from: usize,
        steps: usize,
    ) -> bool {
        for b in &self.blocks {
            let p = b.per_step;
            for k in 0..b.steps {
                let from = if k == 0 {
                    first_from
                } else {
                    k.saturating_add(steps)
                };
                let src = from.min(b.steps - 1);
                for i in 0..p {
                    let v = prev[b.start + src * p + i];
                    if !v.is_finite() {
                        return false;
                    }
                    out[b.start + k * p + i] = v;
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_block_shifts_on_its_own() {
        let mut l = BlockLayout::new();
        l.push(2, 3); // U: u0 u1 u2 (nu = 2)
        l.push(1, 3); // ε: e0 e1 e2
        let prev = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 10.0, 20.0, 30.0];
        let mut out = [0.0; 9];
        assert!(l.shift_into(&prev, &mut out, 1));
        assert_eq!(out, [2.0, 2.5, 3.0, 3.5, 3.0, 3.5, 20.0, 30.0, 30.0]);
    }

    #[test]
    fn zero_steps_copy_and_long_shifts_repeat_the_last_step() {
        let mut l = BlockLayout::new();
        l.push(1, 3);
        l.push(2, 2);
        let prev = [1.0, 2.0, 3.0, 10.0, 11.0, 20.0, 21.0];
        let mut out = [0.0; 7];
        assert!(l.shift_into(&prev, &mut out, 0));
        assert_eq!(out, prev);
        assert!(l.shift_into(&prev, &mut out, 2));
        assert_eq!(out, [3.0, 3.0, 3.0, 20.0, 21.0, 20.0, 21.0]);
        assert!(l.shift_into(&prev, &mut out, usize::MAX));
        assert_eq!(out, [3.0, 3.0, 3.0, 20.0, 21.0, 20.0, 21.0]);
    }

    #[test]
    fn on_a_short_first_interval_step_zero_takes_the_old_step_one() {
        let mut l = BlockLayout::new();
        l.push(1, 4);
        let prev = [0.0, 1.0, 2.0, 3.0];
        let mut out = [9.0; 4];
        // 1 kHz with dt = 10 ms: the plan aged 0 steps, but its step 0 (1 ms) is over.
        assert!(l.shift_into_from(&prev, &mut out, 1, 0));
        assert_eq!(out, [1.0, 1.0, 2.0, 3.0]);
        assert!(l.shift_into_from(&prev, &mut out, 1, 1));
        assert_eq!(out, [1.0, 2.0, 3.0, 3.0]);
    }

    #[test]
    fn a_non_finite_value_refuses_the_shift() {
        let mut l = BlockLayout::new();
        l.push(1, 2);
        let mut out = [0.0; 2];
        assert!(!l.shift_into(&[1.0, f64::NAN], &mut out, 1));
    }
}
