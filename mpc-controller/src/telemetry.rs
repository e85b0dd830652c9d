//! Wait-free access to the latest diagnostics from a non-real-time thread (the ROS 2 node's
//! `~/diagnostics` publisher, a logger).
//!
//! Every `update()` copies its [`Diagnostics`](mpc_diagnostics::Diagnostics) array into
//! the back slot of a triple buffer and publishes it (a `copy_from_slice` and an atomic swap).
//! A [`DiagnosticsReader`] sees the latest published cycle. It is a "latest value" channel: a
//! reader slower than the control loop skips cycles (the cycle index field, `j+8`, tells how
//! many). A loop that needs every cycle (bag recording in the simulation) reads
//! [`MpcController::diagnostics`](crate::MpcController::diagnostics) on the control thread
//! instead.

use crate::shared::lock;
use mpc_diagnostics::DiagnosticsLayout;
use std::sync::{Arc, Mutex};
use triple_buffer::{Input, Output};

/// One slot: the array and whether any cycle was published into it.
#[derive(Debug, Clone)]
pub(crate) struct DiagnosticsSlot {
    published: bool,
    data: Vec<f64>,
}

pub(crate) struct DiagnosticsSession {
    layout: DiagnosticsLayout,
    output: Output<DiagnosticsSlot>,
}

pub(crate) type DiagnosticsShared = Arc<Mutex<Option<DiagnosticsSession>>>;

/// The real-time end: owned by the controller, never locked.
pub(crate) struct DiagnosticsPublisher {
    input: Input<DiagnosticsSlot>,
}

impl DiagnosticsPublisher {
    /// Copies `data` (the full array, same length as at configure) and publishes it.
    pub(crate) fn publish(&mut self, data: &[f64]) {
        let slot = self.input.input_buffer_mut();
        slot.data.copy_from_slice(data);
        slot.published = true;
        self.input.publish();
    }
}

/// Creates the buffer for `layout`: the reader's session and the real-time publisher.
pub(crate) fn channel(layout: DiagnosticsLayout) -> (DiagnosticsSession, DiagnosticsPublisher) {
    let initial = DiagnosticsSlot {
        published: false,
        data: vec![0.0; layout.len()],
    };
    let (input, output) = triple_buffer::triple_buffer(&initial);
    (
        DiagnosticsSession { layout, output },
        DiagnosticsPublisher { input },
    )
}

/// The non-real-time reader of the latest diagnostics. Cheap to clone; clones share one read
/// cursor (so [`read_new`](Self::read_new) reports a cycle to only one of them). Valid for
/// the controller's whole life: after a reconfiguration it reads the new configuration's
/// array (check [`layout`](Self::layout)).
#[derive(Clone)]
pub struct DiagnosticsReader {
    shared: DiagnosticsShared,
}

impl std::fmt::Debug for DiagnosticsReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DiagnosticsReader")
            .field("layout", &self.layout())
            .finish()
    }
}

impl DiagnosticsReader {
    pub(crate) fn new(shared: DiagnosticsShared) -> Self {
        Self { shared }
    }

    /// The layout of the current configuration, `None` when not configured. Takes the
    /// reader's lock.
    pub fn layout(&self) -> Option<DiagnosticsLayout> {
        lock(&self.shared).as_ref().map(|s| s.layout)
    }

    /// Calls `f` with the latest published array; `None` before the first cycle after
    /// configure (or when not configured). Never waits for `update()`; `f` runs under the
    /// reader's lock (shared with its clones and the lifecycle calls), so keep it short.
    /// Allocates nothing itself.
    pub fn read_latest<R>(&self, f: impl FnOnce(&[f64]) -> R) -> Option<R> {
        let mut g = lock(&self.shared);
        let s = g.as_mut()?;
        s.output.update();
        let slot = s.output.output_buffer();
        slot.published.then(|| f(&slot.data))
    }

    /// Like [`read_latest`](Self::read_latest), but only when a cycle was published since
    /// the last read through this reader (or its clones). Same costs.
    pub fn read_new<R>(&self, f: impl FnOnce(&[f64]) -> R) -> Option<R> {
        let mut g = lock(&self.shared);
        let s = g.as_mut()?;
        if !s.output.update() {
            return None;
        }
        let slot = s.output.output_buffer();
        slot.published.then(|| f(&slot.data))
    }

    /// A copy of the latest array (allocates; convenience for non-real-time code), `None` as
    /// for [`read_latest`](Self::read_latest).
    pub fn latest(&self) -> Option<Vec<f64>> {
        self.read_latest(<[f64]>::to_vec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reader_sees_latest_and_new_only_once() {
        let shared: DiagnosticsShared = Arc::new(Mutex::new(None));
        let reader = DiagnosticsReader::new(shared.clone());
        assert_eq!(reader.latest(), None);
        let layout = DiagnosticsLayout::new(1, 1);
        let (session, mut publisher) = channel(layout);
        *shared.lock().unwrap() = Some(session);
        assert_eq!(reader.layout(), Some(layout));
        assert_eq!(reader.latest(), None, "nothing published yet");
        let mut a = vec![0.0; layout.len()];
        a[0] = 1.0;
        publisher.publish(&a);
        a[0] = 2.0;
        publisher.publish(&a);
        assert_eq!(reader.read_new(|d| d[0]), Some(2.0));
        assert_eq!(reader.read_new(|d| d[0]), None);
        assert_eq!(reader.read_latest(|d| d[0]), Some(2.0));
    }
}
