//! ros2_control-shaped MPC controller: lifecycle, real-time reference buffer, live retuning,
//! diagnostics, fallback.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod backends;
mod controller;
mod cycle;
pub mod docs;
pub mod fallback;
pub mod interfaces;
pub mod lifecycle;
pub mod reference;
mod shared;
pub mod telemetry;
pub mod tuning;

pub use backends::{DefaultSolverBuilder, SolverBuilder};
pub use controller::MpcController;
pub use cycle::{CommandSource, ControllerStats, CycleReport, FallbackReason};
pub use docs::{diagnostics_reference_markdown, parameter_reference_markdown};
pub use interfaces::{InterfaceConfiguration, InterfaceConfigurationType, LoanedInterfaces};
pub use lifecycle::{ControllerError, LifecycleState, ReturnType, UpdateError};
pub use reference::{ReferenceError, ReferenceWriter};
pub use telemetry::DiagnosticsReader;
pub use tuning::{ParameterError, ParameterHandle, ParameterInfo};
