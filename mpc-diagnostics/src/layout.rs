//! The self-describing diagnostics array published every cycle.
//!
//! The first two entries give `nx` and `nu`, so a reader can locate every other field without
//! knowing the model:
//!
//! | index | field |
//! |---|---|
//! | 0 | nx |
//! | 1 | nu |
//! | 2 | solve time, µs |
//! | 3 | solver iterations |
//! | 4 | solved flag (1 = optimal) |
//! | 5 .. 5+nx | state x |
//! | 5+nx .. 5+2nx | reference r (first step of the horizon) |
//! | 5+2nx .. 5+3nx | tracking error r − x |
//! | 5+3nx .. 5+3nx+nu | control input applied |
//! | j = 5+3nx+nu | objective |
//! | j+1 | setup time, µs |
//! | j+2 | total cycle time, µs |
//! | j+3 | native solver status code |
//! | j+4 | primal residual |
//! | j+5 | dual residual |
//! | j+6 | approximate flag (solution used although not optimal) |
//! | j+7 | hold flag (fallback command applied) |
//! | j+8 | cycle index |
//! | j+9 | deadline-missed flag |
//! | j+10 | max slack |
//! | j+11 | slack L1 norm |
//! | j+12 | number of slacks > 1e-6 |
//! | j+13 | feedback time, µs: from reading the state to writing the command |
//! | j+14 | preparation time, µs: after the command, the next cycle's model (`along_plan`) |
//!
//!
//! Total length `5 + 3nx + nu + 15`; for nx = 4, nu = 2 that is 34 values. Fields are only
//! ever appended: an array with 13 tail fields (without the feedback and preparation times,
//! 32 values for the RRBot) is still read ([`DiagnosticsLayout::from_array`]), and
//! [`DiagnosticsLayout::has`] says which fields it carries.
//!
//! A controller with a state estimator (`estimator: kalman`) appends its estimate
//! ([`DiagnosticsLayout::with_estimate`], 41 values for the RRBot):
//!
//! | index | field |
//! |---|---|
//! | j+15 | disturbance model: 0 none, 1 input, 2 output |
//! | j+16 .. j+16+nx | estimated state x̂ (given to the MPC, velocities filtered) |
//! | j+16+nx .. j+16+nx+nu | estimated disturbance d̂ (see below) |
//!
//! The disturbance is an effort per input (input model), an offset per joint position (output
//! model), or 0 (none).
//!
//! Length `5 + 3nx + nu + 16 + nx + nu`; the three lengths for one `(nx, nu)` differ, so
//! [`DiagnosticsLayout::from_array`] tells them apart and [`DiagnosticsLayout::has_estimate`]
//! says whether the block is there.

use crate::error::DiagnosticsError;

/// Threshold above which a slack counts as active in the diagnostics (`j+12`).
pub const SLACK_ACTIVE_THRESHOLD: f64 = 1e-6;

/// Number of trailing scalar fields after the control input block.
const TAIL_FIELDS: usize = 15;

/// Tail fields of the first layout, before the feedback and preparation times were appended.
const TAIL_FIELDS_V1: usize = 13;

/// Tail fields of an array with the estimator block (the disturbance model code), which is
/// followed by the estimated state (nx) and disturbance (nu).
const TAIL_FIELDS_ESTIMATE: usize = 16;

/// Index arithmetic of the diagnostics array for given `nx`, `nu`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DiagnosticsLayout {
    nx: usize,
    nu: usize,
    /// Tail fields present: [`TAIL_FIELDS`], [`TAIL_FIELDS_V1`] for an older array, or
    /// [`TAIL_FIELDS_ESTIMATE`] with the estimator's block after them.
    tail_fields: usize,
}

/// Named scalar fields of the diagnostics tail (after the control input block).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TailField {
    /// QP objective (full MPC cost, constants included).
    Objective = 0,
    /// Setup / refresh time, µs.
    SetupTimeUs = 1,
    /// Total cycle compute time, µs.
    CycleTimeUs = 2,
    /// Backend-native status code.
    NativeStatus = 3,
    /// Primal residual reported by the backend.
    PrimalResidual = 4,
    /// Dual residual reported by the backend.
    DualResidual = 5,
    /// 1 when a non-optimal but acceptable solution was used.
    ApproximateFlag = 6,
    /// 1 when the fallback (hold) command was applied.
    HoldFlag = 7,
    /// Cycle counter since activation.
    CycleIndex = 8,
    /// 1 when the cycle's compute time exceeded the period.
    DeadlineMissed = 9,
    /// Largest slack value.
    MaxSlack = 10,
    /// Sum of slack values.
    SlackL1 = 11,
    /// Number of slacks above [`SLACK_ACTIVE_THRESHOLD`].
    ActiveSlacks = 12,
    /// From the start of the cycle to the command written, µs: the state-to-command latency.
    FeedbackTimeUs = 13,
    /// After the command was written, preparing the next cycle's prediction model
    /// (`prediction_model: along_plan`: linearisation along the plan, condensing,
    /// factorisation), µs; 0 otherwise.
    PreparationTimeUs = 14,
    /// The estimator's disturbance model: 0 none, 1 input, 2 output (only in arrays
    /// [`with_estimate`](DiagnosticsLayout::with_estimate)).
    DisturbanceModel = 15,
}

impl DiagnosticsLayout {
    /// Index of nx.
    pub const NX: usize = 0;
    /// Index of nu.
    pub const NU: usize = 1;
    /// Index of the solve time (µs).
    pub const SOLVE_TIME_US: usize = 2;
    /// Index of the iteration count.
    pub const ITERATIONS: usize = 3;
    /// Index of the solved (optimal) flag.
    pub const SOLVED: usize = 4;
    /// First index of the state block.
    pub const STATE: usize = 5;

    /// Layout for a model with `nx` states and `nu` inputs.
    pub const fn new(nx: usize, nu: usize) -> Self {
        Self {
            nx,
            nu,
            tail_fields: TAIL_FIELDS,
        }
    }

    /// Layout of a controller with a state estimator: the layout of [`new`](Self::new)
    /// followed by the disturbance model code, the estimated state and the estimated
    /// disturbance (module docs).
    pub const fn with_estimate(nx: usize, nu: usize) -> Self {
        Self {
            nx,
            nu,
            tail_fields: TAIL_FIELDS_ESTIMATE,
        }
    }

    /// True when arrays of this layout carry `field` (false for the fields appended after an
    /// older array was written, and for the estimator's when there is no estimator).
    pub const fn has(&self, field: TailField) -> bool {
        (field as usize) < self.tail_fields
    }

    /// True when the array carries the estimator's block.
    pub const fn has_estimate(&self) -> bool {
        self.tail_fields == TAIL_FIELDS_ESTIMATE
    }

    /// Range of the estimated state (empty without the estimator's block).
    pub const fn estimated_state(&self) -> std::ops::Range<usize> {
        let s = self.tail_start() + TAIL_FIELDS_ESTIMATE;
        if self.has_estimate() {
            s..s + self.nx
        } else {
            s..s
        }
    }

    /// Range of the estimated disturbance, nu values (empty without the estimator's block).
    pub const fn disturbance(&self) -> std::ops::Range<usize> {
        let s = self.tail_start() + TAIL_FIELDS_ESTIMATE + self.nx;
        if self.has_estimate() {
            s..s + self.nu
        } else {
            s..s
        }
    }

    /// Reads the layout from a received array, checking that its length matches its own header.
    ///
    /// The length picks the variant: 13 tail fields, 15, or 16 with the estimator's block (the
    /// three lengths differ for one `(nx, nu)`). O(1), no allocation.
    ///
    /// # Errors
    ///
    /// [`DiagnosticsError::TooShort`] under two entries; [`DiagnosticsError::BadHeader`] when
    /// `data[0]` (nx) or `data[1]` (nu) is not a finite non-negative integer below 10⁶;
    /// [`DiagnosticsError::LengthMismatch`] (nx, nu, expected length of the 15-field layout,
    /// length received) when the length is none of the three.
    pub fn from_array(data: &[f64]) -> Result<Self, DiagnosticsError> {
        if data.len() < 2 {
            return Err(DiagnosticsError::TooShort { len: data.len() });
        }
        let (nx, nu) = (data[0], data[1]);
        let valid = |v: f64| v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < 1e6;
        if !valid(nx) || !valid(nu) {
            return Err(DiagnosticsError::BadHeader { nx, nu });
        }
        let mut layout = Self::new(nx as usize, nu as usize);
        if data.len() + TAIL_FIELDS - TAIL_FIELDS_V1 == layout.len() {
            layout.tail_fields = TAIL_FIELDS_V1;
        } else if data.len() == Self::with_estimate(layout.nx, layout.nu).len() {
            layout.tail_fields = TAIL_FIELDS_ESTIMATE;
        }
        if layout.len() != data.len() {
            return Err(DiagnosticsError::LengthMismatch {
                nx: layout.nx,
                nu: layout.nu,
                expected: layout.len(),
                got: data.len(),
            });
        }
        Ok(layout)
    }

    /// Number of states.
    pub const fn nx(&self) -> usize {
        self.nx
    }
    /// Number of inputs.
    pub const fn nu(&self) -> usize {
        self.nu
    }
    /// Total array length, `5 + 3nx + nu + 15` (`+ 13` for an array of the first layout,
    /// `+ 16 + nx + nu` with the estimator's block).
    pub const fn len(&self) -> usize {
        let block = if self.has_estimate() {
            self.nx + self.nu
        } else {
            0
        };
        5 + 3 * self.nx + self.nu + self.tail_fields + block
    }
    /// Always false: the array has at least the header and the tail.
    pub const fn is_empty(&self) -> bool {
        false
    }
    /// Range of the state block.
    pub const fn state(&self) -> std::ops::Range<usize> {
        5..5 + self.nx
    }
    /// Range of the reference block.
    pub const fn reference(&self) -> std::ops::Range<usize> {
        5 + self.nx..5 + 2 * self.nx
    }
    /// Range of the tracking-error block (reference − state).
    pub const fn tracking_error(&self) -> std::ops::Range<usize> {
        5 + 2 * self.nx..5 + 3 * self.nx
    }
    /// Range of the control input block.
    pub const fn control(&self) -> std::ops::Range<usize> {
        5 + 3 * self.nx..5 + 3 * self.nx + self.nu
    }
    /// Index `j` of the first tail field (the objective).
    pub const fn tail_start(&self) -> usize {
        5 + 3 * self.nx + self.nu
    }
    /// Index of a tail field. Not checked against [`has`](Self::has): for a field the array
    /// does not carry, the index is at or past its end.
    pub const fn tail(&self, field: TailField) -> usize {
        self.tail_start() + field as usize
    }

    /// Human-readable name of every index, e.g. `state[2]`, `objective`; `None` at or past
    /// [`len`](Self::len). Allocates the returned string.
    pub fn field_name(&self, index: usize) -> Option<String> {
        const TAIL: [&str; TAIL_FIELDS_ESTIMATE] = [
            "objective",
            "setup_time_us",
            "cycle_time_us",
            "native_status",
            "primal_residual",
            "dual_residual",
            "approximate",
            "hold",
            "cycle_index",
            "deadline_missed",
            "max_slack",
            "slack_l1",
            "active_slacks",
            "feedback_time_us",
            "preparation_time_us",
            "disturbance_model",
        ];
        let name = match index {
            0 => "nx".to_string(),
            1 => "nu".to_string(),
            2 => "solve_time_us".to_string(),
            3 => "iterations".to_string(),
            4 => "solved".to_string(),
            i if self.state().contains(&i) => format!("state[{}]", i - 5),
            i if self.reference().contains(&i) => format!("reference[{}]", i - 5 - self.nx),
            i if self.tracking_error().contains(&i) => {
                format!("tracking_error[{}]", i - 5 - 2 * self.nx)
            }
            i if self.control().contains(&i) => format!("control[{}]", i - 5 - 3 * self.nx),
            i if self.estimated_state().contains(&i) => {
                format!("estimated_state[{}]", i - self.estimated_state().start)
            }
            i if self.disturbance().contains(&i) => {
                format!("disturbance[{}]", i - self.disturbance().start)
            }
            i if i < self.len() => TAIL[i - self.tail_start()].to_string(),
            _ => return None,
        };
        Some(name)
    }
}

/// One cycle's diagnostics, preallocated once and refilled in place every cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostics {
    layout: DiagnosticsLayout,
    data: Vec<f64>,
}

impl Diagnostics {
    /// Allocates the array for `nx` states and `nu` inputs (one `Vec` of
    /// [`DiagnosticsLayout::len`] values), header filled, everything else 0. The writers below
    /// do not allocate.
    pub fn new(nx: usize, nu: usize) -> Self {
        Self::of_layout(DiagnosticsLayout::new(nx, nu))
    }

    /// [`new`](Self::new) with the estimator's block ([`DiagnosticsLayout::with_estimate`]).
    pub fn with_estimate(nx: usize, nu: usize) -> Self {
        Self::of_layout(DiagnosticsLayout::with_estimate(nx, nu))
    }

    fn of_layout(layout: DiagnosticsLayout) -> Self {
        let (nx, nu) = (layout.nx(), layout.nu());
        let mut data = vec![0.0; layout.len()];
        data[DiagnosticsLayout::NX] = nx as f64;
        data[DiagnosticsLayout::NU] = nu as f64;
        Self { layout, data }
    }

    /// The layout.
    pub fn layout(&self) -> DiagnosticsLayout {
        self.layout
    }

    /// The whole array, as published.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// Writes the solver summary: solve time (µs), iterations, optimal flag.
    pub fn set_solver(&mut self, solve_time_us: f64, iterations: u32, solved: bool) {
        self.data[DiagnosticsLayout::SOLVE_TIME_US] = solve_time_us;
        self.data[DiagnosticsLayout::ITERATIONS] = iterations as f64;
        self.data[DiagnosticsLayout::SOLVED] = if solved { 1.0 } else { 0.0 };
    }

    /// Writes state, reference and the tracking error `reference − state`.
    ///
    /// Slices of a length other than `nx` are a programming error: only the first
    /// `min(nx, state.len(), reference.len())` entries are written, the rest keep their values.
    pub fn set_tracking(&mut self, state: &[f64], reference: &[f64]) {
        let l = self.layout;
        for i in 0..l.nx().min(state.len()).min(reference.len()) {
            self.data[l.state().start + i] = state[i];
            self.data[l.reference().start + i] = reference[i];
            self.data[l.tracking_error().start + i] = reference[i] - state[i];
        }
    }

    /// Writes the applied control input: its first `nu` values (a shorter slice leaves the
    /// remaining entries as they were).
    pub fn set_control(&mut self, u: &[f64]) {
        let r = self.layout.control();
        for (d, v) in self.data[r].iter_mut().zip(u) {
            *d = *v;
        }
    }

    /// Writes one tail field.
    ///
    /// # Panics
    ///
    /// For [`TailField::DisturbanceModel`] on an array without the estimator's block
    /// ([`new`](Self::new)).
    pub fn set(&mut self, field: TailField, value: f64) {
        let i = self.layout.tail(field);
        self.data[i] = value;
    }

    /// Writes one boolean tail field as 0/1. Panics as [`set`](Self::set).
    pub fn set_flag(&mut self, field: TailField, value: bool) {
        self.set(field, if value { 1.0 } else { 0.0 });
    }

    /// Writes the slack statistics: max (0 for an empty slice, never below 0), L1 norm and the
    /// count above [`SLACK_ACTIVE_THRESHOLD`]. O(`slacks.len()`), no allocation.
    pub fn set_slacks(&mut self, slacks: &[f64]) {
        let mut max = 0.0f64;
        let mut l1 = 0.0;
        let mut count = 0usize;
        for &s in slacks {
            max = max.max(s);
            l1 += s.abs();
            if s > SLACK_ACTIVE_THRESHOLD {
                count += 1;
            }
        }
        self.set(TailField::MaxSlack, max);
        self.set(TailField::SlackL1, l1);
        self.set(TailField::ActiveSlacks, count as f64);
    }

    /// Writes the estimator's block: the disturbance model code, the estimated state and
    /// the estimated disturbance (at most nx and nu values; missing disturbance values 0,
    /// missing state values keep theirs). Does nothing without the block.
    pub fn set_estimate(&mut self, model_code: f64, state: &[f64], disturbance: &[f64]) {
        let l = self.layout;
        if !l.has_estimate() {
            return;
        }
        self.set(TailField::DisturbanceModel, model_code);
        for (d, v) in self.data[l.estimated_state()].iter_mut().zip(state) {
            *d = *v;
        }
        let r = l.disturbance();
        for (k, d) in self.data[r].iter_mut().enumerate() {
            *d = disturbance.get(k).copied().unwrap_or(0.0);
        }
    }

    /// Reads one tail field. Panics as [`set`](Self::set).
    pub fn get(&self, field: TailField) -> f64 {
        self.data[self.layout.tail(field)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rrbot_layout_has_34_fields_at_documented_indices() {
        let l = DiagnosticsLayout::new(4, 2);
        assert_eq!(l.len(), 34);
        assert_eq!(l.state(), 5..9);
        assert_eq!(l.reference(), 9..13);
        assert_eq!(l.tracking_error(), 13..17);
        assert_eq!(l.control(), 17..19);
        assert_eq!(l.tail(TailField::Objective), 19);
        assert_eq!(l.tail(TailField::ActiveSlacks), 31);
        assert_eq!(l.field_name(31).as_deref(), Some("active_slacks"));
        assert_eq!(l.tail(TailField::PreparationTimeUs), 33);
        assert_eq!(l.field_name(33).as_deref(), Some("preparation_time_us"));
        assert_eq!(l.field_name(34), None);
    }

    #[test]
    fn an_array_of_the_first_layout_is_still_read_without_the_appended_fields() {
        let d = Diagnostics::new(4, 2);
        let old = &d.as_slice()[..32];
        let l = DiagnosticsLayout::from_array(old).unwrap();
        assert_eq!(l.len(), 32);
        assert!(l.has(TailField::ActiveSlacks) && !l.has(TailField::FeedbackTimeUs));
        assert_eq!(l.field_name(31).as_deref(), Some("active_slacks"));
        assert_eq!(l.field_name(32), None);
        assert!(DiagnosticsLayout::new(4, 2).has(TailField::PreparationTimeUs));
        assert!(DiagnosticsLayout::from_array(&d.as_slice()[..31]).is_err());
    }

    #[test]
    fn the_estimator_block_is_appended_and_recognised() {
        let mut d = Diagnostics::with_estimate(4, 2);
        assert_eq!(d.as_slice().len(), 41);
        d.set_estimate(1.0, &[0.1, 0.2, 0.3, 0.4], &[0.5, -0.5]);
        let l = DiagnosticsLayout::from_array(d.as_slice()).unwrap();
        assert!(l.has_estimate() && l.has(TailField::DisturbanceModel));
        assert_eq!(l.estimated_state(), 35..39);
        assert_eq!(l.disturbance(), 39..41);
        assert_eq!(d.as_slice()[l.tail(TailField::DisturbanceModel)], 1.0);
        assert_eq!(&d.as_slice()[39..41], &[0.5, -0.5]);
        assert_eq!(l.field_name(34).as_deref(), Some("disturbance_model"));
        assert_eq!(l.field_name(36).as_deref(), Some("estimated_state[1]"));
        assert_eq!(l.field_name(40).as_deref(), Some("disturbance[1]"));
        assert_eq!(l.field_name(41), None);
        // Without the block: the 34 values of before, nothing written by set_estimate.
        let mut plain = Diagnostics::new(4, 2);
        plain.set_estimate(1.0, &[1.0; 4], &[1.0; 2]);
        let p = DiagnosticsLayout::from_array(plain.as_slice()).unwrap();
        assert!(!p.has_estimate() && !p.has(TailField::DisturbanceModel));
        assert!(p.estimated_state().is_empty() && p.disturbance().is_empty());
        assert_eq!(plain, Diagnostics::new(4, 2));
    }

    #[test]
    fn header_is_checked_against_length() {
        let d = Diagnostics::new(3, 1);
        assert_eq!(
            DiagnosticsLayout::from_array(d.as_slice()).unwrap(),
            d.layout()
        );
        assert!(DiagnosticsLayout::from_array(&d.as_slice()[..10]).is_err());
        assert!(DiagnosticsLayout::from_array(&[f64::NAN, 1.0]).is_err());
    }

    #[test]
    fn slack_statistics() {
        let mut d = Diagnostics::new(4, 2);
        d.set_slacks(&[0.0, 0.5, 1e-7, 0.25]);
        assert_eq!(d.get(TailField::MaxSlack), 0.5);
        assert!((d.get(TailField::SlackL1) - 0.7500001).abs() < 1e-12);
        assert_eq!(d.get(TailField::ActiveSlacks), 2.0);
    }
}
