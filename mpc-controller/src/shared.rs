//! The one locking helper of the crate.
//!
//! Every `Mutex` in this crate is shared only between non-real-time parties: the handles
//! ([`ReferenceWriter`](crate::ReferenceWriter), [`ParameterHandle`](crate::ParameterHandle),
//! [`DiagnosticsReader`](crate::DiagnosticsReader)) and the controller's lifecycle calls, which
//! install and remove the wait-free buffers at configure / cleanup. `update()` never locks:
//! it owns its ends of the triple buffers directly.

use std::sync::{Mutex, MutexGuard};

/// Locks, recovering from poisoning: a panic on another (non-RT) thread must not take the
/// controller down; the protected data is always left consistent between statements.
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}
