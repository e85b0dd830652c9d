//! Several [`StageTerms`] providers as one: each writes its own part of the general terms
//! (a task's outputs and rows, a collision provider's rows), in the order given.

use super::update::{StagePoint, StageTerms};
use super::GeneralTerms;
use crate::error::ModelError;

/// Providers called one after the other on the same general terms, as one provider for
/// `MpcController::set_stage_terms`. Each must keep to its own outputs and row ranges
/// (e.g. a task's outputs `0..6` and its Cartesian row `0`, collision rows `1..9`): the stack
/// does not check that they are disjoint, and a later provider overwrites what an earlier
/// one wrote in the same place. The first error ends the cycle's update (the controller then
/// falls back and the solver keeps the last values); the providers after it are not called.
/// No allocation per cycle beyond the providers' own.
///
/// ```
/// use mpc_traits::terms::{GeneralRows, GeneralTerms, PerStage, StagePoint, StageTerms, StageTermsStack};
/// use mpc_traits::ModelError;
/// use nalgebra::dmatrix;
/// /// Writes `value` as the upper bound of `row` at every stage.
/// struct Bound { row: usize, value: f64 }
/// impl StageTerms for Bound {
///     fn update(&mut self, _: &StagePoint<'_>, terms: &mut GeneralTerms) -> Result<(), ModelError> {
///         for upper in terms.rows.as_mut().unwrap().upper.values_mut() {
///             upper[self.row] = self.value;
///         }
///         Ok(())
///     }
/// }
/// let mut terms = GeneralTerms {
///     rows: Some(GeneralRows {
///         g: PerStage::same(dmatrix![1.0, 0.0; 0.0, 1.0]),
///         h: None,
///         lower: PerStage::same(vec![f64::NEG_INFINITY; 2]),
///         upper: PerStage::each(vec![vec![0.0, 0.0]; 3]),
///         soft: vec![],
///     }),
///     ..Default::default()
/// };
/// let mut stack = StageTermsStack::new()
///     .with(Box::new(Bound { row: 0, value: 1.0 }))
///     .with(Box::new(Bound { row: 1, value: 2.0 }));
/// let at = StagePoint { x0: &[0.0, 0.0], u_prev: &[0.0], plan_states: &[], plan_inputs: &[], age: 0, keep_later_stages: false };
/// stack.update(&at, &mut terms).unwrap();
/// assert_eq!(terms.rows.unwrap().upper.at(2), &vec![1.0, 2.0]);
/// ```
#[derive(Default)]
pub struct StageTermsStack {
    providers: Vec<Box<dyn StageTerms>>,
}

impl std::fmt::Debug for StageTermsStack {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StageTermsStack")
            .field("providers", &self.providers.len())
            .finish()
    }
}

impl StageTermsStack {
    /// An empty stack (its update changes nothing).
    pub fn new() -> Self {
        Self::default()
    }

    /// The stack with `provider` called after those already in it. Allocates (setup time).
    pub fn with(mut self, provider: Box<dyn StageTerms>) -> Self {
        self.providers.push(provider);
        self
    }

    /// Adds `provider` after those already in it. Allocates (setup time).
    pub fn push(&mut self, provider: Box<dyn StageTerms>) {
        self.providers.push(provider);
    }

    /// How many providers the stack calls.
    pub fn len(&self) -> usize {
        self.providers.len()
    }

    /// True when the stack calls none.
    pub fn is_empty(&self) -> bool {
        self.providers.is_empty()
    }
}

impl StageTerms for StageTermsStack {
    /// Each provider's update in order; the first error is returned and the rest are not
    /// called.
    fn update(&mut self, at: &StagePoint<'_>, terms: &mut GeneralTerms) -> Result<(), ModelError> {
        for p in &mut self.providers {
            p.update(at, terms)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terms::{GeneralRows, PerStage};
    use nalgebra::dmatrix;

    struct Writes(usize, f64);
    impl StageTerms for Writes {
        fn update(&mut self, _: &StagePoint<'_>, t: &mut GeneralTerms) -> Result<(), ModelError> {
            t.rows.as_mut().unwrap().upper.values_mut()[0][self.0] = self.1;
            Ok(())
        }
    }
    struct Fails;
    impl StageTerms for Fails {
        fn update(&mut self, _: &StagePoint<'_>, _: &mut GeneralTerms) -> Result<(), ModelError> {
            Err(ModelError::Linearization { what: "test" })
        }
    }

    fn terms() -> GeneralTerms {
        GeneralTerms {
            rows: Some(GeneralRows {
                g: PerStage::same(dmatrix![1.0; 1.0]),
                h: None,
                lower: PerStage::same(vec![f64::NEG_INFINITY; 2]),
                upper: PerStage::each(vec![vec![0.0, 0.0]]),
                soft: vec![],
            }),
            ..Default::default()
        }
    }

    const AT: StagePoint<'static> = StagePoint {
        x0: &[0.0],
        u_prev: &[0.0],
        plan_states: &[],
        plan_inputs: &[],
        age: 0,
        keep_later_stages: false,
    };

    #[test]
    fn each_provider_writes_its_rows_in_order_and_the_first_error_stops_the_rest() {
        let mut t = terms();
        let mut s = StageTermsStack::new()
            .with(Box::new(Writes(0, 1.0)))
            .with(Box::new(Writes(1, 2.0)));
        s.update(&AT, &mut t).unwrap();
        assert_eq!(t.rows.as_ref().unwrap().upper.at(0), &vec![1.0, 2.0]);
        // A later provider writing the same row wins.
        s.push(Box::new(Writes(0, 3.0)));
        s.update(&AT, &mut t).unwrap();
        assert_eq!(t.rows.as_ref().unwrap().upper.at(0), &vec![3.0, 2.0]);
        let mut t = terms();
        let mut s = StageTermsStack::new()
            .with(Box::new(Fails))
            .with(Box::new(Writes(1, 2.0)));
        assert!(s.update(&AT, &mut t).is_err());
        assert_eq!(t.rows.as_ref().unwrap().upper.at(0), &vec![0.0, 0.0]);
        assert_eq!((s.len(), StageTermsStack::new().is_empty()), (2, true));
    }
}
