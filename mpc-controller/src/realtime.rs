//! Real-time scheduling of the thread that runs [`update()`](crate::MpcController::update).
//!
//! ros2_control's `controller_manager` runs its update loop under `SCHED_FIFO` (priority 50
//! by default) when the system allows it, and warns and carries on when it does not. A loop
//! built on this crate does the same with [`set_current_thread_fifo`]: call it once, at the
//! start of the control thread, before the first cycle.
//!
//! `SCHED_FIFO` needs privileges: root, `CAP_SYS_NICE`, or an `rtprio` limit in
//! `/etc/security/limits.conf` (e.g. `@realtime - rtprio 98` and the user in group `realtime`,
//! as the ros2_control documentation describes). Without them the call fails with the
//! operating system's reason and the thread keeps its normal policy.
//!
//! ```
//! use mpc_controller::realtime::{set_current_thread_fifo, RealtimeError};
//! // 0 and 100 are outside SCHED_FIFO's 1..=99: refused before asking the OS.
//! assert!(matches!(set_current_thread_fifo(0), Err(RealtimeError::Priority(0))));
//! // 50 works with privileges and fails cleanly without them.
//! match std::thread::spawn(|| set_current_thread_fifo(50)).join().unwrap() {
//!     Ok(()) => println!("SCHED_FIFO 50"),
//!     Err(e) => println!("kept the normal policy: {e}"),
//! }
//! ```

use thiserror::Error;
use thread_priority::{
    set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy, ThreadPriority,
    ThreadSchedulePolicy,
};

/// ros2_control's default real-time priority for the controller manager's thread.
pub const DEFAULT_FIFO_PRIORITY: u8 = 50;

/// Why the thread could not be made real-time.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum RealtimeError {
    /// The priority is outside `SCHED_FIFO`'s range.
    #[error("real-time priority {0} is outside 1..=99 (SCHED_FIFO)")]
    Priority(u8),
    /// The operating system refused (usually: no privileges).
    #[error(
        "SCHED_FIFO priority {priority} refused: {reason} (needs root, CAP_SYS_NICE or an rtprio \
         limit; the thread keeps its normal scheduling)"
    )]
    Refused {
        /// The priority asked for.
        priority: u8,
        /// The operating system's reason.
        reason: String,
    },
}

/// Puts the calling thread under `SCHED_FIFO` at `priority` (1..=99). Refused: a priority
/// outside that range ([`RealtimeError::Priority`], before the OS is asked), or the OS's
/// refusal ([`RealtimeError::Refused`], with its reason; the thread keeps its policy). One
/// system call; allocates only the error's reason.
pub fn set_current_thread_fifo(priority: u8) -> Result<(), RealtimeError> {
    if !(1..=99).contains(&priority) {
        return Err(RealtimeError::Priority(priority));
    }
    let value = priority
        .try_into()
        .map_err(|_| RealtimeError::Priority(priority))?;
    set_thread_priority_and_policy(
        thread_native_id(),
        ThreadPriority::Crossplatform(value),
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    )
    .map_err(|e| RealtimeError::Refused {
        priority,
        reason: match e {
            thread_priority::Error::OS(1) => "operation not permitted (EPERM)".to_string(),
            other => other.to_string(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_priorities_are_refused_before_the_os_is_asked() {
        assert_eq!(set_current_thread_fifo(0), Err(RealtimeError::Priority(0)));
        assert_eq!(
            set_current_thread_fifo(100),
            Err(RealtimeError::Priority(100))
        );
    }

    #[test]
    fn a_valid_priority_is_applied_or_refused_with_the_reason() {
        // On its own thread: the test harness's threads keep their policy.
        match std::thread::spawn(|| set_current_thread_fifo(10))
            .join()
            .unwrap()
        {
            Ok(()) => {}
            Err(RealtimeError::Refused { priority, reason }) => {
                assert_eq!(priority, 10);
                assert!(!reason.is_empty());
            }
            Err(e) => panic!("unexpected {e}"),
        }
    }
}
