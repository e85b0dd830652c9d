//! The reference channel (`~/reference` in ROS terms, a `std_msgs/Float64MultiArray`).
//!
//! A [`ReferenceWriter`] lives on a non-real-time thread (a ROS subscription callback, a
//! trajectory generator). [`write`](ReferenceWriter::write) validates the message and publishes
//! it into a wait-free triple buffer; `update()` picks up the latest one at the start of its
//! cycle without blocking or allocating. A rejected message changes nothing — the last good
//! reference stays in force — and the error says why, for the caller to log.
//!
//! Accepted shapes (step-major), with `nr` values per step — `nx` for a state reference (in
//! the model's state order), the output-space dimension with an output-space reference
//! (`C_data` with `output_reference: outputs`):
//!
//! - `nr` values: a setpoint, used for every step of the horizon;
//! - `N·nr` values: a trajectory `r₁ … r_N` over the horizon, `r_k` the setpoint for the
//!   prediction grid's time `t_k` after the cycle that uses it: `t₁ = T` (the expected
//!   period), `t_k = T + (k−1)·dt` (docs/formulation.md; `k·dt` when the loop runs at
//!   `1/dt`). A publisher that samples a trajectory samples it at these times. With
//!   `reference_preview: false` only its first setpoint `r₁` is used, for every step (the
//!   message is still accepted, so a publisher need not know the setting).
//!
//! Every value must be finite.
//!
//! At `on_activate` the reference is reset to the current state, or its outputs (the
//! controller holds where the robot is); a message written before activation is discarded
//! then. A reference written after a joint trajectory replaces it (module
//! [`trajectory`](crate::trajectory): the newer wins).

use crate::shared::lock;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use thiserror::Error;
use triple_buffer::{Input, Output};

/// Why a reference message was rejected. The last good reference stays in force.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ReferenceError {
    /// The controller is not configured, so the expected size is not known.
    #[error("reference rejected: the controller is not configured yet (nx and N are unknown)")]
    NotConfigured,
    /// Neither `nr` nor `N·nr` values (`nr`: the values per step, module docs).
    #[error("reference rejected: expected {nx} values (a setpoint, nx = {nx}) or {trajectory} values (a trajectory, N = {horizon} steps × nx = {nx}), got {got}; the last good reference stays in force")]
    WrongLength {
        /// Values received.
        got: usize,
        /// Values per step (`nr`: nx for a state reference).
        nx: usize,
        /// Horizon N.
        horizon: usize,
        /// `N·nr`.
        trajectory: usize,
    },
    /// A NaN or infinite value.
    #[error("reference rejected: value {index} (step {step}, state {state}) is not finite ({value}); the last good reference stays in force")]
    NonFinite {
        /// Index in the message.
        index: usize,
        /// Step of the horizon (`index / nr`).
        step: usize,
        /// Index within the step (`index % nr`: the state index for a state reference).
        state: usize,
        /// The value.
        value: f64,
    },
}

/// One slot of the triple buffer: `len` valid values out of `N·nx` preallocated.
#[derive(Debug, Clone)]
pub(crate) struct ReferenceSlot {
    /// Write order, shared with the trajectory channel: the newer of the two wins.
    pub(crate) seq: u64,
    pub(crate) len: usize,
    pub(crate) data: Vec<f64>,
}

/// The writer's end, installed at configure, removed at cleanup.
pub(crate) struct ReferenceSession {
    nx: usize,
    horizon: usize,
    input: Input<ReferenceSlot>,
    sequence: Arc<AtomicU64>,
}

pub(crate) type ReferenceShared = Arc<Mutex<Option<ReferenceSession>>>;

/// Creates the buffer for `nx` states and horizon `horizon`; returns the writer's end (to be
/// installed in the shared slot) and the reader's end (owned by the real-time side).
pub(crate) fn channel(
    nx: usize,
    horizon: usize,
    sequence: Arc<AtomicU64>,
) -> (ReferenceSession, Output<ReferenceSlot>) {
    let initial = ReferenceSlot {
        seq: 0,
        len: 0,
        data: vec![0.0; nx * horizon],
    };
    let (input, output) = triple_buffer::triple_buffer(&initial);
    let session = ReferenceSession {
        nx,
        horizon,
        input,
        sequence,
    };
    (session, output)
}

/// Checks a message of `nx` values per step (the `nr` of the module docs) over `horizon` steps:
/// `Ok` means it may be published. Refuses a length other than `nx` or `horizon·nx`
/// ([`ReferenceError::WrongLength`]), then the first non-finite value
/// ([`ReferenceError::NonFinite`], naming its index, step and entry). No allocation;
/// `O(values)`.
pub fn validate_reference(values: &[f64], nx: usize, horizon: usize) -> Result<(), ReferenceError> {
    let trajectory = nx * horizon;
    if values.len() != nx && values.len() != trajectory {
        return Err(ReferenceError::WrongLength {
            got: values.len(),
            nx,
            horizon,
            trajectory,
        });
    }
    if let Some(index) = values.iter().position(|v| !v.is_finite()) {
        return Err(ReferenceError::NonFinite {
            index,
            step: index / nx,
            state: index % nx,
            value: values[index],
        });
    }
    Ok(())
}

/// The non-real-time end of the reference channel. Cheap to clone; clones share one buffer
/// (writes from several threads are serialised by a lock the real-time thread never takes).
/// It stays valid across reconfigurations: it always writes to the current configuration's
/// buffer.
#[derive(Clone)]
pub struct ReferenceWriter {
    shared: ReferenceShared,
}

impl std::fmt::Debug for ReferenceWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReferenceWriter")
            .field("dims", &self.dims())
            .finish()
    }
}

impl ReferenceWriter {
    pub(crate) fn new(shared: ReferenceShared) -> Self {
        Self { shared }
    }

    /// `(nr, N)` of the current configuration (values per step: nx for a state reference;
    /// horizon), `None` when not configured. Takes the writer's lock.
    pub fn dims(&self) -> Option<(usize, usize)> {
        lock(&self.shared).as_ref().map(|s| (s.nx, s.horizon))
    }

    /// Validates and publishes a reference (see the [module docs](self) for the shapes). Takes
    /// effect at the start of the next `update()`. Refused, the last good reference staying
    /// in force: [`ReferenceError::NotConfigured`], or as [`validate_reference`]. Does not
    /// allocate; `O(N·nr)`; takes the writer's lock (shared with the writer's clones and the
    /// lifecycle calls, never with `update()`).
    pub fn write(&self, values: &[f64]) -> Result<(), ReferenceError> {
        let mut guard = lock(&self.shared);
        let session = guard.as_mut().ok_or(ReferenceError::NotConfigured)?;
        validate_reference(values, session.nx, session.horizon)?;
        let seq = session.sequence.fetch_add(1, Ordering::AcqRel) + 1;
        let slot = session.input.input_buffer_mut();
        slot.data[..values.len()].copy_from_slice(values);
        slot.len = values.len();
        slot.seq = seq;
        session.input.publish();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_shape_and_the_value() {
        assert!(validate_reference(&[0.0; 4], 4, 3).is_ok());
        assert!(validate_reference(&[0.0; 12], 4, 3).is_ok());
        let e = validate_reference(&[0.0; 5], 4, 3).unwrap_err();
        assert_eq!(
            e,
            ReferenceError::WrongLength {
                got: 5,
                nx: 4,
                horizon: 3,
                trajectory: 12
            }
        );
        assert!(e.to_string().contains("expected 4 values"));
        let mut v = [0.0; 12];
        v[6] = f64::NAN;
        match validate_reference(&v, 4, 3).unwrap_err() {
            ReferenceError::NonFinite {
                index, step, state, ..
            } => assert_eq!((index, step, state), (6, 1, 2)),
            e => panic!("unexpected {e}"),
        }
    }

    #[test]
    fn writer_before_configure_is_refused() {
        let w = ReferenceWriter::new(Arc::new(Mutex::new(None)));
        assert_eq!(w.write(&[1.0]), Err(ReferenceError::NotConfigured));
    }

    #[test]
    fn latest_write_wins() {
        let shared: ReferenceShared = Arc::new(Mutex::new(None));
        let (session, mut out) = channel(2, 2, Arc::default());
        *shared.lock().unwrap() = Some(session);
        let w = ReferenceWriter::new(shared);
        w.write(&[1.0, 2.0]).unwrap();
        w.write(&[3.0, 4.0, 5.0, 6.0]).unwrap();
        assert!(w.write(&[1.0]).is_err());
        assert!(out.update());
        let s = out.output_buffer();
        assert_eq!(&s.data[..s.len], &[3.0, 4.0, 5.0, 6.0]);
        assert!(!out.update());
    }
}
