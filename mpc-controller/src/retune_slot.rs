//! The channel a live retune takes to `update()`: a value prepared on a non-real-time thread
//! (new weights' update, a redesigned Kalman gain) and picked up by the next cycle, wait-free
//! and without allocating, the latest winning when several come between two cycles.
//!
//! A triple buffer whose slots carry a revision: the writer prepares the next value in place
//! and publishes it; the reader takes a value only once, and only one newer than the last it
//! took (so a slot seen again after a buffer swap is not applied twice).

use triple_buffer::{Input, Output};

/// One slot: the value and the revision it was published as (0: the initial value).
#[derive(Debug, Clone)]
struct Revised<T> {
    revision: u64,
    value: T,
}

/// The non-real-time end.
pub(crate) struct RetuneWriter<T: Send> {
    input: Input<Revised<T>>,
    revision: u64,
}

/// The real-time end, owned by the cycle.
pub(crate) struct RetuneReader<T: Send> {
    output: Output<Revised<T>>,
    taken: u64,
}

/// A channel whose slots start as copies of `initial` (which the reader never takes: it is
/// what the cycle was built with). Allocates the three slots.
pub(crate) fn retune_slot<T: Clone + Send>(initial: T) -> (RetuneWriter<T>, RetuneReader<T>) {
    let (input, output) = triple_buffer::triple_buffer(&Revised {
        revision: 0,
        value: initial,
    });
    (
        RetuneWriter { input, revision: 0 },
        RetuneReader { output, taken: 0 },
    )
}

impl<T: Send> RetuneWriter<T> {
    /// Writes the next value in place with `fill` (which must overwrite all of it: the slot
    /// holds an older value) and publishes it. On `Err` nothing is published and the error is
    /// returned. Never waits for the reader.
    pub(crate) fn publish_with<E>(
        &mut self,
        fill: impl FnOnce(&mut T) -> Result<(), E>,
    ) -> Result<(), E> {
        let slot = self.input.input_buffer_mut();
        fill(&mut slot.value)?;
        self.revision += 1;
        slot.revision = self.revision;
        self.input.publish();
        Ok(())
    }

    /// How many values were published.
    pub(crate) fn published(&self) -> u64 {
        self.revision
    }
}

impl<T: Send> RetuneReader<T> {
    /// The newest value published since the last one taken, or `None`. Wait-free, no
    /// allocation.
    pub(crate) fn take(&mut self) -> Option<&T> {
        if !self.output.update() {
            return None;
        }
        let slot = self.output.output_buffer();
        if slot.revision <= self.taken {
            return None;
        }
        self.taken = slot.revision;
        Some(&slot.value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_latest_published_value_is_taken_once_and_a_refused_one_never() {
        let (mut w, mut r) = retune_slot(vec![0.0; 2]);
        assert_eq!(r.take(), None, "the initial value is not a retune");
        w.publish_with(|v| {
            v.copy_from_slice(&[1.0, 1.0]);
            Ok::<_, ()>(())
        })
        .unwrap();
        w.publish_with(|v| {
            v.copy_from_slice(&[2.0, 2.0]);
            Ok::<_, ()>(())
        })
        .unwrap();
        assert_eq!(w.publish_with(|_| Err("refused")), Err("refused"));
        assert_eq!(w.published(), 2);
        assert_eq!(r.take(), Some(&vec![2.0, 2.0]), "the latest wins");
        assert_eq!(r.take(), None, "taken once");
    }
}
