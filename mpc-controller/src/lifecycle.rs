//! Lifecycle states and the `update()` return type (the errors of lifecycle calls are in
//! [`error`](crate::error)).
//!
//! The states are those of a ROS 2 managed node as ros2_control drives a controller, plus
//! `Uninitialized` for the time before `on_init`:
//!
//! ```text
//!  new() ──► Uninitialized ──on_init──► Unconfigured ──on_configure──► Inactive ──on_activate──► Active
//!                                          ▲   ▲                         │  ▲                      │
//!                                          │   └────────on_cleanup───────┘  └─────on_deactivate────┘
//!                                          └──────── on_error (from Unconfigured, Inactive, Active)
//!  on_shutdown (from Unconfigured, Inactive, Active) ──► Finalized
//! ```

use std::fmt;

/// Where the controller is in its lifecycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum LifecycleState {
    /// Created; `on_init` not called yet: no parameter is declared.
    Uninitialized,
    /// Parameters declared; they can be set. No model, solver or buffer exists.
    Unconfigured,
    /// Configured: model, solver and buffers allocated; not controlling.
    Inactive,
    /// Controlling: `update()` runs every cycle.
    Active,
    /// Shut down; every lifecycle call and parameter change is refused.
    Finalized,
}

impl LifecycleState {
    pub(crate) fn to_u8(self) -> u8 {
        self as u8
    }

    pub(crate) fn from_u8(v: u8) -> Self {
        match v {
            0 => Self::Uninitialized,
            1 => Self::Unconfigured,
            2 => Self::Inactive,
            3 => Self::Active,
            _ => Self::Finalized,
        }
    }

    /// The ROS 2 spelling (`unconfigured`, `inactive`, …).
    pub fn name(self) -> &'static str {
        match self {
            Self::Uninitialized => "uninitialized",
            Self::Unconfigured => "unconfigured",
            Self::Inactive => "inactive",
            Self::Active => "active",
            Self::Finalized => "finalized",
        }
    }
}

impl fmt::Display for LifecycleState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The states in which a call is allowed (for error messages: `inactive or active`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AllowedStates(pub &'static [LifecycleState]);

impl fmt::Display for AllowedStates {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(if i + 1 == self.0.len() { " or " } else { ", " })?;
            }
            write!(f, "{s}")?;
        }
        Ok(())
    }
}

/// What `update()` returns, as ros2_control's `controller_interface::return_type`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ReturnType {
    /// The cycle ran; a command was written (possibly a flagged fallback).
    Ok,
    /// The cycle could not run normally (wrong state, bad interface data, solver misuse,
    /// `max_consecutive_failures` reached). While active with a command slice of the right
    /// length, a safe fallback command was still written.
    Error,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ControllerError;

    #[test]
    fn allowed_states_read_as_a_sentence() {
        use LifecycleState::*;
        assert_eq!(AllowedStates(&[Active]).to_string(), "active");
        assert_eq!(
            AllowedStates(&[Unconfigured, Inactive, Active]).to_string(),
            "unconfigured, inactive or active"
        );
        let e = ControllerError::WrongState {
            call: "on_activate",
            current: Unconfigured,
            required: AllowedStates(&[Inactive]),
        };
        assert_eq!(
            e.to_string(),
            "`on_activate` is not allowed while the controller is unconfigured; it requires the controller to be inactive"
        );
    }
}
